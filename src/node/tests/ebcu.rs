//! Unit tests of the EBCU, on the lockstep bus and on its own.

use super::*;
use crate::node::lockstep::Lockstep;
use crate::node::lockstep::fixtures::{bus, config, last};
use crate::node::plan::RoleSet;
use crate::node::scenario::Scenario;
use sig::car_brake_status as cs;
use sig::unit_brake_command as ub;

// The plan's order for TM+MMT: driver, CCU, EBCU01, TCU02, EBCU02, TCU03, TCU04, vehicle.
const CCU: usize = 1;
const EBCU01: usize = 2;
const TCU03: usize = 5;
const EBCU02: usize = 4;

fn train_at(level: BrakeLevel, ticks: u64) -> Lockstep {
    let mut b = bus(&config(), RoleSet::ALL, Scenario::constant(level, 600.0));
    b.run(ticks);
    b
}

/// Each car's electric and pneumatic force of a unit, kN, from its last CarBrakeStatus.
fn unit_force(b: &mut Lockstep, cars: std::ops::Range<usize>) -> Vec<(f64, f64)> {
    let mut seen = vec![None; cars.len()];
    for _ in 0..cs::TICK_MULTIPLE {
        b.step();
        for (slot, car) in cars.clone().enumerate() {
            if let Some(v) = last(b, cs::IDS[car]) {
                seen[slot] = Some((v[cs::ELECTRIC_FORCE], v[cs::PNEUMATIC_FORCE]));
            }
        }
    }
    seen.into_iter()
        .map(|s| s.expect("a CarBrakeStatus"))
        .collect()
}

#[test]
fn a_lost_brake_command_latches_eb_here_on_air_alone() {
    let mut b = train_at(BrakeLevel::Service(7), 1000);
    let before = last(&b, ub::IDS[0]).unwrap();
    assert!(before[ub::ELECTRIC_REQUEST] > 10.0, "{before:?}");
    let mut latched = None;
    for _ in 0..6 {
        b.step_with(|to, s| !(to == EBCU01 && s.from == Some(CCU)));
        if latched.is_none()
            && b.roles[EBCU01]
                .events()
                .iter()
                .any(|e| e.cause == Cause::CommandLost)
        {
            latched = Some(b.tick());
        }
    }
    let k = latched.expect("EB latched in EBCU01").0;
    // The last BrakeCommand was sent at tick 999: lost once silent for more than 3 ticks (the
    // timeout), at the 4th, 1003. A sender that misses 2 ticks in a row is not lost.
    assert_eq!(k, 1003);
    let cut = last(&b, ub::IDS[0]).unwrap();
    let other = last(&b, ub::IDS[1]).unwrap();
    assert_eq!(cut[ub::ELECTRIC_REQUEST], 0.0, "pneumatic only: {cut:?}");
    assert!(
        cut[ub::PRESSURE_CAR2] > before[ub::PRESSURE_CAR2] + 50.0,
        "{cut:?}"
    );
    assert!(
        other[ub::ELECTRIC_REQUEST] > 10.0,
        "EBCU02 still blends: {other:?}"
    );
    assert!(b.roles[EBCU02].events().is_empty());
}

#[test]
fn a_lost_feedback_hands_that_car_to_the_air_and_the_unit_total_holds() {
    let mut b = train_at(BrakeLevel::Service(7), 1000);
    let sum = |f: &[(f64, f64)]| f.iter().map(|(e, p)| e + p).sum::<f64>();
    let before = unit_force(&mut b, 2..5);
    assert!(before[0].0 > 10.0, "car 3 brakes electrically: {before:?}");
    for _ in 0..5 {
        b.step_with(|to, s| !(to == EBCU02 && s.from == Some(TCU03)));
    }
    let lost = b.roles[EBCU02]
        .events()
        .iter()
        .map(|e| e.cause.clone())
        .collect::<Vec<_>>();
    assert_eq!(lost, vec![Cause::FeedbackLost { car: 3 }]);
    let mut after = before.clone();
    for _ in 0..3 {
        let mut cut =
            |to: usize, s: &crate::node::lockstep::Sent| !(to == EBCU02 && s.from == Some(TCU03));
        for _ in 0..cs::TICK_MULTIPLE {
            b.step_with(&mut cut);
            for (slot, car) in (2..5).enumerate() {
                if let Some(v) = last(&b, cs::IDS[car]) {
                    after[slot] = (v[cs::ELECTRIC_FORCE], v[cs::PNEUMATIC_FORCE]);
                }
            }
        }
    }
    assert_eq!(after[0].0, 0.0, "car 3 counts as giving nothing: {after:?}");
    assert!(after[0].1 > before[0].1, "car 3's air covers it: {after:?}");
    // The demand at 7N changes slowly with speed: the unit's total holds within 2 %.
    assert!(
        (sum(&after) - sum(&before)).abs() < 0.02 * sum(&before),
        "{before:?} → {after:?}"
    );
}

/// The frames of one tick for unit 1's EBCU: the train command and the vehicle's motion.
fn inputs(tx: &mut crate::wire::frame::TxCounters, level: BrakeLevel, kmh: f64) -> [Frame; 2] {
    let bc = MessageDef::by_id(sig::brake_command::FIRST_ID).unwrap();
    let vm = MessageDef::by_id(sig::vehicle_motion::FIRST_ID).unwrap();
    let mut v = [0.0; 8];
    v[sig::brake_command::LEVEL] = frame::level_code(level);
    let c = frame::build(bc, &v, tx);
    let mut v = [0.0; 8];
    v[sig::vehicle_motion::SPEED] = kmh;
    [c, frame::build(vm, &v, tx)]
}

proptest::proptest! {
    /// A late EBCU steps its response over every tick that passed: after any pattern of
    /// missed ticks (runs of up to 12, far past the timeout: a late receiver finds the
    /// frames that waited for it) it is where the one stepped tick by tick is, to the bit,
    /// as long as its inputs held while it was late (a catch-up applies the last ones).
    #[test]
    fn missed_ticks_give_the_response_of_ticks_stepped_one_by_one(
        awake in proptest::collection::vec(proptest::bool::weighted(0.6), 200),
    ) {
        let cfg = config();
        let (mut a, mut b) = (Ebcu::new(&cfg, 1).unwrap(), Ebcu::new(&cfg, 1).unwrap());
        let mut tx = crate::wire::frame::TxCounters::default();
        let mut queued: Vec<Received> = Vec::new();
        let mut run = 0;
        let mut sink = |_f: Frame| {};
        for (i, up) in awake.iter().enumerate() {
            let k = Tick(i as u64 + 1);
            for f in inputs(&mut tx, BrakeLevel::Service(7), 150.0) {
                let rx = Received::at_tick(k, Tick(k.0 - 1), f);
                a.on_frame(&rx);
                queued.push(rx);
            }
            a.on_tick(k, &mut sink);
            // Awake through the guards' start (a first frame waits for its successor): from
            // then on the inputs hold.
            let up = *up || i < 20;
            run = if up || run == 12 { 0 } else { run + 1 };
            if run == 0 {
                for rx in queued.drain(..) {
                    b.on_frame(&Received { k, ..rx });
                }
                b.on_tick(k, &mut sink);
                proptest::prop_assert_eq!(a.response.output().to_bits(), b.response.output().to_bits());
                proptest::prop_assert_eq!(&a.buf.pressure, &b.buf.pressure);
            }
        }
        proptest::prop_assert!(b.events().is_empty(), "{:?}", b.events());
    }
}

#[test]
fn a_forged_frame_that_passes_every_check_is_counted_as_acted_on() {
    // The count must be able to say "not zero": a perfect copy of the CCU's BrakeCommand put
    // on the bus by someone else, in the original's place, is acted on.
    let mut b = train_at(BrakeLevel::Service(7), 200);
    let id = sig::brake_command::FIRST_ID;
    let copy = b
        .frames()
        .iter()
        .find(|s| s.from == Some(CCU) && s.frame.id == id)
        .map(|s| s.frame)
        .unwrap();
    assert_eq!(b.injected_acted(EBCU01), 0);
    b.inject(copy);
    b.step_with(|_, s| !(s.from == Some(CCU) && s.frame.id == id));
    assert_eq!(b.injected_acted(EBCU01), 1);
    assert_eq!(b.injected_acted(EBCU02), 1);
}
