//! The HIL stand-in for the train: integrates the motion (eqns 3-5) from the forces the bus says
//! are applied — each motor car's achieved electric force (TCU feedback) and each car's pneumatic
//! force from its commanded cylinder pressure (eqn 10 inverted) — and sends VehicleMotion.
//!
//! Distance and time count from the brake application: the first BrakeCommand with a level.
//! Before it the train runs at v0, as the paper's stop starts there.

use super::liveness::Passed;
use super::rail::RailOut;
use super::role::{NodeConfig, NodeError, Received, Role, RoleCore, RoleId, Tick, role_core};
use super::{
    Cause, Delivered, Heartbeat, Link, NodeState, Values, Watched, fault_bits, ids, sum_counts,
};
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
    /// In the train: a unit slot the train has (a train formed on the bus has every slot's).
    placed: bool,
}

struct MotorIn {
    car: usize,
    rx: Watched,
    achieved_n: f64,
    placed: bool,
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
    /// The wheels on the rail, when the run models adhesion.
    rail: Option<RailOut>,
    v0_kmh: f64,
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
                    placed: true,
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
                    placed: true,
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
            rail: cfg
                .model
                .adhesion
                .clone()
                .map(|a| -> Result<RailOut, NodeError> {
                    let msgs = (1..=c.units().len())
                        .map(|u| ids::message(ids::rail_adhesion(u), "RailAdhesion"))
                        .collect::<Result<Vec<_>, _>>()?;
                    Ok(RailOut::new(a, c, &cfg.model.cylinder.linear(), msgs))
                })
                .transpose()?,
            v0_kmh: cfg.v0_kmh,
        })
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
        for u in self.units.iter_mut().filter(|u| u.placed) {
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
            // The unit's cars: their masses, forces and commanded pressures zipped, so that
            // each car placed gets its force.
            let cars = u.first..u.first + u.len;
            let masses = self.model.mass_dyn_kg.get(cars.clone()).unwrap_or_default();
            let forces = self.pneumatic.get_mut(cars).unwrap_or_default();
            for ((f, m), p) in forces.iter_mut().zip(masses).zip(&u.pressure) {
                *f = if emergency {
                    m * a_eb
                } else {
                    self.model.cylinder.force_n(*p)
                };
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
        for m in self.motors.iter_mut().filter(|m| m.placed) {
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

impl UnitIn {
    fn on_command(&mut self, v: &Values) {
        use sig::unit_brake_command as ub;
        for (slot, p) in self.pressure.iter_mut().enumerate() {
            *p = v.at(ub::PRESSURE_CAR1 + slot);
        }
    }
}

impl Vehicle {
    /// The BrakeCommand, handed at tick `k`.
    fn on_command(&mut self, d: &Delivered, k: Tick) {
        let level = frame::level_from_code(d.v.at(sig::brake_command::LEVEL));
        if self.applied_at.is_none() && level != BrakeLevel::Release {
            // The tick it would have been handed at on time: a late vehicle still moves from
            // the application on.
            self.applied_at = Some(Tick(d.at.0 + 1).min(k));
            self.core.event(k, Cause::BrakeApplied { level });
        }
    }
}

impl Role for Vehicle {
    role_core!();

    fn frame(&mut self, rx: &Received) -> bool {
        let f = &rx.frame;
        if let Some(d) = self.cmd.accept(rx) {
            self.on_command(&d, rx.k);
        } else if let Some(u) = self.units.iter_mut().find(|u| u.rx.msg.id == f.id) {
            let Some(d) = u.rx.accept(rx) else {
                return false;
            };
            u.on_command(&d.v);
        } else if let Some(m) = self.motors.iter_mut().find(|m| m.rx.msg.id == f.id)
            && let Some(d) = m.rx.accept(rx)
        {
            m.achieved_n = d.v.at(sig::electric_brake_feedback::FORCE_ACHIEVED) * 1000.0;
        } else {
            return false;
        }
        true
    }

    fn step(&mut self, k: Tick, passed: Passed, out: &mut dyn FnMut(Frame)) {
        if let Some(t) = self.core.co.as_mut().and_then(|co| co.take_train()) {
            self.take_train(k, &t);
        }
        self.core.own_motion(!self.standstill);
        let _ = self.cmd.judge(&self.core.live);
        let v_kmh = self.motion.v * 3.6;
        let faults = self.pneumatic_forces(k, v_kmh) | self.electric_forces();
        if let Some(r) = &mut self.rail {
            r.take(
                v_kmh,
                self.motion.x,
                &mut self.electric,
                &mut self.pneumatic,
            );
        }
        if let Some(applied) = self.applied_at {
            // Every tick that passed since the application is integrated with the forces known
            // now, a tick at a time, as if each had come on time.
            let ticks = passed.ticks.min(k.0 + 1 - applied.0.min(k.0));
            self.integrate(k, ticks);
        }
        let f = self.motion_frame();
        out(f);
        if let Some(r) = &mut self.rail {
            r.send((k, self.core.tick_us()), passed, &mut self.core.tx, out);
        }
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

    fn receivers(&self) -> Vec<&Watched> {
        [&self.cmd]
            .into_iter()
            .chain(self.units.iter().map(|u| &u.rx))
            .chain(self.motors.iter().map(|m| &m.rx))
            .collect()
    }

    fn receivers_mut(&mut self) -> Vec<&mut Watched> {
        [&mut self.cmd]
            .into_iter()
            .chain(self.units.iter_mut().map(|u| &mut u.rx))
            .chain(self.motors.iter_mut().map(|m| &mut m.rx))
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

#[path = "vehicle/formed.rs"]
mod formed;

#[cfg(test)]
#[path = "tests/vehicle.rs"]
mod tests;
