//! Unit tests of the vehicle, on the lockstep bus and on its own.

use super::*;
use crate::config::Params;
use crate::model::simulator;
use crate::node::lockstep::fixtures::{bus, config, last};
use crate::node::plan::RoleSet;
use crate::node::scenario::Scenario;
use sig::vehicle_motion as vm;

const VEHICLE: usize = 7;

#[test]
fn the_train_stops_where_simulate_stops_it() {
    let cfg = config();
    let mut b = bus(&cfg, RoleSet::ALL, Scenario::emergency(600.0));
    let mut stop = None;
    while b.tick().0 < 10_000 && stop.is_none() {
        b.step();
        if let Some(v) = last(&b, vm::FIRST_ID)
            && v[vm::STANDSTILL] == vm::Standstill::Standstill.phys()
        {
            stop = Some(v[vm::DISTANCE]);
        }
    }
    let p = Params::default();
    let sim = simulator::run(&p.model().unwrap(), p.run.spec(), |_| {});
    let x = stop.expect("a standstill");
    // The demo's figure is +0.01 % (0.3 m of 2965 m, from the loop's one-tick delays);
    // 0.02 % leaves as much again for rounding on the wire.
    assert!(
        (x - sim.stop_distance_m).abs() < 2e-4 * sim.stop_distance_m,
        "{x} m vs {}",
        sim.stop_distance_m
    );
    let causes: Vec<Cause> = b.roles[VEHICLE]
        .events()
        .iter()
        .map(|e| e.cause.clone())
        .collect();
    assert!(matches!(
        causes.first(),
        Some(Cause::BrakeApplied {
            level: BrakeLevel::Emergency
        })
    ));
    assert!(
        matches!(causes.last(), Some(Cause::Standstill { .. })),
        "{causes:?}"
    );
}

#[test]
fn a_lost_unit_command_puts_emergency_pressure_on_its_cars() {
    let cfg = config();
    let mut b = bus(
        &cfg,
        RoleSet::ALL,
        Scenario::constant(BrakeLevel::Service(2), 600.0),
    );
    b.run(200);
    let unit1 = sig::unit_brake_command::IDS[0];
    let decel =
        |b: &crate::node::lockstep::Lockstep| last(b, vm::FIRST_ID).unwrap()[vm::DECELERATION];
    let before = decel(&b);
    for _ in 0..5 {
        b.step_with(|to, s| !(to == VEHICLE && s.frame.id == unit1));
    }
    let causes: Vec<Cause> = b.roles[VEHICLE]
        .events()
        .iter()
        .map(|e| e.cause.clone())
        .collect();
    assert!(
        causes.contains(&Cause::UnitCommandLost {
            first_car: 1,
            lost: true
        }),
        "{causes:?}"
    );
    assert!(
        decel(&b) > before + 0.2,
        "EB pressure on unit 1: {before} → {}",
        decel(&b)
    );
}

/// Every role of the train misses ticks at random (seeded), never `timeout_ticks` in a
/// row: the stop stays where the on-time train stops, and no safety reaction fires.
#[test]
fn the_train_catches_up_after_any_pattern_of_missed_ticks() {
    let cfg = config();
    let stop = |miss: f64, seed: u64| {
        let mut b = bus(
            &cfg,
            RoleSet::ALL,
            Scenario::constant(BrakeLevel::Service(7), 600.0),
        );
        let mut state = seed;
        let mut runs = [0u32; 8];
        let mut x = None;
        while b.tick().0 < 20_000 && x.is_none() {
            b.step_where(
                |i| {
                    // A small LCG is enough to draw the pattern.
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let draw = (state >> 33) as f64 / (1u64 << 31) as f64;
                    let run = &mut runs[i % 8];
                    let late = draw < miss && *run < cfg.timeout_ticks - 1;
                    *run = if late { *run + 1 } else { 0 };
                    !late
                },
                |_, _| true,
            );
            if let Some(v) = last(&b, vm::FIRST_ID)
                && v[vm::STANDSTILL] == vm::Standstill::Standstill.phys()
            {
                x = Some(v[vm::DISTANCE]);
            }
        }
        let safety = b
            .roles
            .iter()
            .flat_map(|r| r.events())
            .filter(|e| {
                !matches!(
                    e.cause,
                    Cause::BrakeApplied { .. } | Cause::Standstill { .. }
                )
            })
            .count();
        let missed: u64 = b.roles.iter().map(|r| r.report().ticks_missed).sum();
        (x.expect("a standstill"), safety, missed)
    };
    let (x0, safety, missed) = stop(0.0, 1);
    assert_eq!((safety, missed), (0, 0));
    for seed in [1, 2, 3] {
        let (x, safety, missed) = stop(0.2, seed);
        assert!(missed > 5_000, "{missed} ticks missed");
        assert_eq!(
            safety, 0,
            "seed {seed}: a safety reaction the bus did not cause"
        );
        // The bound: within 0.5 % of the on-time stop.
        assert!((x - x0).abs() < 0.005 * x0, "seed {seed}: {x} m vs {x0} m");
    }
}

/// The vehicle integrates every tick that passed: late or on time, the same forces give
/// the same motion, to the bit.
#[test]
fn a_late_vehicle_integrates_the_ticks_it_missed() {
    let cfg = config();
    let mut tx = crate::wire::frame::TxCounters::default();
    let (mut a, mut b) = (Vehicle::new(&cfg).unwrap(), Vehicle::new(&cfg).unwrap());
    let msg = |id| MessageDef::by_id(id).unwrap();
    let mut cmd = [0.0; 8];
    cmd[sig::brake_command::LEVEL] = frame::level_code(BrakeLevel::Service(7));
    let mut unit = [0.0; 8];
    for p in 0..4 {
        unit[sig::unit_brake_command::PRESSURE_CAR1 + p] = 150.0;
    }
    let mut fb = [0.0; 8];
    fb[sig::electric_brake_feedback::FORCE_ACHIEVED] = 40.0;
    let mut queued = Vec::new();
    let mut sink = |_f: Frame| {};
    for i in 1..=400u64 {
        let k = Tick(i);
        let mut frames = vec![frame::build(
            msg(sig::brake_command::FIRST_ID),
            &cmd,
            &mut tx,
        )];
        for id in &sig::unit_brake_command::IDS[..2] {
            frames.push(frame::build(msg(*id), &unit, &mut tx));
        }
        for id in &sig::electric_brake_feedback::IDS[1..4] {
            frames.push(frame::build(msg(*id), &fb, &mut tx));
        }
        for f in frames {
            let f = crate::node::lockstep::fixtures::sign_at(&cfg, i - 1, f);
            let rx = Received::at_tick(k, Tick(i - 1), f);
            a.on_frame(&rx);
            queued.push(rx);
        }
        a.on_tick(k, &mut sink);
        // B wakes every 7th tick only: far past any timeout, and no frame is lost.
        if i % 7 == 0 {
            for rx in queued.drain(..) {
                b.on_frame(&Received { k, ..rx });
            }
            b.on_tick(k, &mut sink);
            assert_eq!(a.motion().0.to_bits(), b.motion().0.to_bits(), "tick {i}");
            assert_eq!(a.motion().1.to_bits(), b.motion().1.to_bits(), "tick {i}");
        }
    }
    assert!(a.motion().1 > 10.0, "it moved: {:?}", a.motion());
}
