//! The HIL stand-in for the train: integrates the motion (eqns 3-5) from the forces the bus says
//! are applied — each motor car's achieved electric force (TCU feedback) and each car's pneumatic
//! force from its commanded cylinder pressure (eqn 10 inverted) — and sends VehicleMotion.
//!
//! Distance and time count from the brake application: the first BrakeCommand with a level.
//! Before it the train runs at v0, as the paper's stop starts there.

use super::liveness::Passed;
use super::role::{NodeConfig, NodeError, Received, Role, RoleCore, RoleId, Tick, role_core};
use super::{Cause, Heartbeat, Link, NodeState, Watched, fault_bits, ids, sum_counts};
use crate::model::Model;
use crate::model::consist::CarKind;
use crate::model::curves::BrakeLevel;
use crate::model::dynamics::{Advance, Motion};
use crate::wire::frame::{self, Frame};
use crate::wire::{MessageDef, e2e, sig};
use std::sync::Arc;

struct UnitIn {
    rx: Watched,
    first: usize,
    len: usize,
    pressure: [f64; 4],
    emergency: bool,
}

struct MotorIn {
    car: usize,
    rx: Watched,
    achieved_n: f64,
}

pub struct Vehicle {
    core: RoleCore,
    model: Arc<Model>,
    cmd: Watched,
    units: Vec<UnitIn>,
    motors: Vec<MotorIn>,
    msg: &'static MessageDef,
    timeout_ticks: u32,
    motion: Motion,
    /// The tick the brake application was handed over at: motion counts from it.
    applied_at: Option<Tick>,
    tick_s: f64,
    a_total: f64,
    standstill: bool,
    electric: Vec<f64>,
    pneumatic: Vec<f64>,
}

impl Vehicle {
    pub fn new(cfg: &NodeConfig) -> Result<Self, NodeError> {
        let c = &cfg.model.consist;
        let units = c
            .units()
            .iter()
            .enumerate()
            .map(|(i, u)| {
                Ok(UnitIn {
                    rx: Watched::new(
                        ids::message(ids::unit_command(i + 1), "UnitBrakeCommand")?,
                        cfg,
                    ),
                    first: u.first,
                    len: u.len(),
                    pressure: [0.0; 4],
                    emergency: false,
                })
            })
            .collect::<Result<Vec<_>, NodeError>>()?;
        let motors = c
            .kinds()
            .iter()
            .enumerate()
            .filter(|(_, k)| **k == CarKind::Motor)
            .map(|(i, _)| {
                Ok(MotorIn {
                    car: i,
                    rx: Watched::new(
                        ids::message(ids::feedback(i + 1), "ElectricBrakeFeedback")?,
                        cfg,
                    ),
                    achieved_n: 0.0,
                })
            })
            .collect::<Result<Vec<_>, NodeError>>()?;
        let hb = Heartbeat::new(
            ids::node_status(RoleId::Vehicle),
            "NodeStatus of the vehicle",
            cfg,
        )?;
        Ok(Self {
            core: RoleCore::new(RoleId::Vehicle, Some(hb), cfg),
            model: cfg.model.clone(),
            cmd: Watched::new(
                ids::message(Some(sig::brake_command::FIRST_ID), "BrakeCommand")?,
                cfg,
            ),
            units,
            motors,
            msg: ids::message(Some(sig::vehicle_motion::FIRST_ID), "VehicleMotion")?,
            timeout_ticks: cfg.timeout_ticks,
            motion: Motion::new(cfg.v0_kmh / 3.6),
            applied_at: None,
            tick_s: cfg.tick_s,
            a_total: 0.0,
            standstill: false,
            electric: vec![0.0; c.cars()],
            pneumatic: vec![0.0; c.cars()],
        })
    }

    /// The tick the brake was applied at (the vehicle's t = 0).
    pub fn applied_at(&self) -> Option<Tick> {
        self.applied_at
    }

    /// Speed, km/h, and distance since the application, m.
    pub fn motion(&self) -> (f64, f64) {
        (self.motion.v * 3.6, self.motion.x)
    }

    fn motion_frame(&mut self) -> Frame {
        use sig::vehicle_motion as vm;
        let mut v = [0.0; vm::SIGNALS];
        v[vm::SPEED] = self.motion.v * 3.6;
        v[vm::DISTANCE] = self.motion.x;
        v[vm::DECELERATION] = self.a_total;
        v[vm::STANDSTILL] = if self.standstill {
            vm::Standstill::Standstill
        } else {
            vm::Standstill::Moving
        }
        .phys();
        frame::build(self.msg, &v, &mut self.core.tx)
    }

    /// Each car's pneumatic force from its unit's command; emergency pressure where it is lost.
    fn pneumatic_forces(&mut self, k: Tick, v_kmh: f64) -> u16 {
        let mut faults = 0;
        // Ticks of motion so far, this one included.
        let moving = self.applied_at.map_or(0, |a| k.0 + 1 - a.0.min(k.0));
        let a_eb = self.model.curves.target(BrakeLevel::Emergency, v_kmh);
        for u in &mut self.units {
            let link = u.rx.judge(&self.core.live);
            // Lost, or never heard of since the application: emergency pressure on its cars.
            let emergency = link == Link::Lost
                || (link == Link::Waiting && moving > u64::from(self.timeout_ticks));
            if emergency != u.emergency {
                let first_car = u.first + 1;
                self.core.event(
                    k,
                    Cause::UnitCommandLost {
                        first_car,
                        lost: emergency,
                    },
                );
                u.emergency = emergency;
            }
            if emergency {
                faults |= fault_bits::COMMAND_LOST;
            }
            for slot in 0..u.len {
                let car = u.first + slot;
                let f = if emergency {
                    self.model.mass_dyn_kg.get(car).copied().unwrap_or(0.0) * a_eb
                } else {
                    let p = u.pressure.get(slot).copied().unwrap_or(0.0);
                    self.model.cylinder.force_n(p)
                };
                if let Some(p) = self.pneumatic.get_mut(car) {
                    *p = f;
                }
            }
        }
        faults
    }

    /// Eqns 3-5 over `ticks` ticks of the tick, with the forces of this tick.
    fn integrate(&mut self, k: Tick, ticks: u64) {
        let force: f64 = self.electric.iter().chain(&self.pneumatic).sum();
        let m = self.model.total_mass_dyn_kg;
        for _ in 0..ticks {
            if self.standstill {
                return;
            }
            let v_kmh = self.motion.v * 3.6;
            self.a_total = force / m + self.model.resistance.decel(v_kmh, self.motion.x, m);
            if let Advance::Stopped { .. } = self.motion.advance(self.a_total, self.tick_s) {
                self.standstill = true;
                let x_m = self.motion.x;
                self.core.event(k, Cause::Standstill { x_m });
            }
        }
    }

    fn electric_forces(&mut self) -> u16 {
        let mut faults = 0;
        for m in &mut self.motors {
            let link = m.rx.judge(&self.core.live);
            if link != Link::Fresh {
                m.achieved_n = 0.0;
                if link == Link::Lost {
                    faults |= fault_bits::FEEDBACK_LOST;
                }
            }
            if let Some(e) = self.electric.get_mut(m.car) {
                *e = m.achieved_n;
            }
        }
        faults
    }
}

impl Role for Vehicle {
    role_core!();

    fn frame(&mut self, rx: &Received) {
        let f = &rx.frame;
        if let Some(v) = self.cmd.accept(rx) {
            let level = frame::level_from_code(v[sig::brake_command::LEVEL]);
            if self.applied_at.is_none() && level != BrakeLevel::Release {
                // The tick it would have been handed at on time: a late vehicle still moves
                // from the application on.
                self.applied_at = Some(Tick(rx.at.0 + 1).min(rx.k));
                self.core.event(rx.k, Cause::BrakeApplied { level });
            }
        } else if let Some(u) = self.units.iter_mut().find(|u| u.rx.msg.id == f.id) {
            if let Some(v) = u.rx.accept(rx) {
                use sig::unit_brake_command as ub;
                for (slot, p) in u.pressure.iter_mut().enumerate() {
                    *p = v.get(ub::PRESSURE_CAR1 + slot).copied().unwrap_or(0.0);
                }
            }
        } else if let Some(m) = self.motors.iter_mut().find(|m| m.rx.msg.id == f.id)
            && let Some(v) = m.rx.accept(rx)
        {
            m.achieved_n = v[sig::electric_brake_feedback::FORCE_ACHIEVED] * 1000.0;
        }
    }

    fn step(&mut self, k: Tick, passed: Passed, out: &mut dyn FnMut(Frame)) {
        let _ = self.cmd.judge(&self.core.live);
        let v_kmh = self.motion.v * 3.6;
        let faults = self.pneumatic_forces(k, v_kmh) | self.electric_forces();
        if let Some(applied) = self.applied_at {
            // Every tick that passed since the application is integrated with the forces known
            // now, a tick at a time, as if each had come on time.
            let ticks = passed.ticks.min(k.0 + 1 - applied.0.min(k.0));
            self.integrate(k, ticks);
        }
        let f = self.motion_frame();
        out(f);
        let state = if faults != 0 {
            NodeState::Degraded
        } else {
            NodeState::Operational
        };
        self.core.heartbeat(k, passed, state, faults, out);
    }

    fn safe_state(&mut self, out: &mut dyn FnMut(Frame)) {
        let f = self.motion_frame();
        out(f);
        self.core.safe_heartbeat(0, out);
    }

    fn rx_ids(&self) -> Vec<u32> {
        [&self.cmd]
            .into_iter()
            .chain(self.units.iter().map(|u| &u.rx))
            .chain(self.motors.iter().map(|m| &m.rx))
            .map(|w| w.msg.id)
            .collect()
    }

    fn e2e(&self) -> e2e::Counts {
        sum_counts(
            [&self.cmd]
                .into_iter()
                .chain(self.units.iter().map(|u| &u.rx))
                .chain(self.motors.iter().map(|m| &m.rx)),
        )
    }
}

#[cfg(test)]
mod tests {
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
        let causes: Vec<Cause> = b.roles[VEHICLE].events().iter().map(|e| e.cause).collect();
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
        let causes: Vec<Cause> = b.roles[VEHICLE].events().iter().map(|e| e.cause).collect();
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
                let rx = Received {
                    k,
                    at: Tick(i - 1),
                    frame: f,
                };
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
}
