//! The HIL stand-in for the train: integrates the motion (eqns 3-5) from the forces the bus says
//! are applied — each motor car's achieved electric force (TCU feedback) and each car's pneumatic
//! force from its commanded cylinder pressure (eqn 10 inverted) — and sends VehicleMotion.
//!
//! Distance and time count from the brake application: the first BrakeCommand with a level.
//! Before it the train runs at v0, as the paper's stop starts there.

use super::{
    Heartbeat, Link, NodeConfig, NodeError, NodeState, Role, RoleReport, VEHICLE_NODE, Watched,
    fault_bits, feedback_id, message, sum_counts, unit_command_id,
};
use crate::consist::CarKind;
use crate::curves::BrakeLevel;
use crate::dynamics::{Advance, Motion};
use crate::params::Model;
use crate::protocol::frame::{self, Frame, TxCounters};
use crate::protocol::{MessageDef, sig};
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
    model: Arc<Model>,
    cmd: Watched,
    units: Vec<UnitIn>,
    motors: Vec<MotorIn>,
    msg: &'static MessageDef,
    timeout_ticks: u32,
    motion: Motion,
    applied_at: Option<f64>,
    ticks_applied: u32,
    last_t: f64,
    tick_s: f64,
    a_total: f64,
    standstill: bool,
    electric: Vec<f64>,
    pneumatic: Vec<f64>,
    tx: TxCounters,
    hb: Heartbeat,
    events: Vec<String>,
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
                    rx: Watched::new(message(unit_command_id(i + 1), "UnitBrakeCommand")?, cfg),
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
                    rx: Watched::new(message(feedback_id(i + 1), "ElectricBrakeFeedback")?, cfg),
                    achieved_n: 0.0,
                })
            })
            .collect::<Result<Vec<_>, NodeError>>()?;
        Ok(Self {
            model: cfg.model.clone(),
            cmd: Watched::new(message(sig::brake_command::FIRST_ID, "BrakeCommand")?, cfg),
            units,
            motors,
            msg: message(sig::vehicle_motion::FIRST_ID, "VehicleMotion")?,
            timeout_ticks: cfg.timeout_ticks,
            motion: Motion::new(cfg.v0_kmh / 3.6),
            applied_at: None,
            ticks_applied: 0,
            last_t: 0.0,
            tick_s: cfg.tick_s,
            a_total: 0.0,
            standstill: false,
            electric: vec![0.0; c.cars()],
            pneumatic: vec![0.0; c.cars()],
            tx: TxCounters::default(),
            hb: Heartbeat::new(VEHICLE_NODE)?,
            events: Vec::new(),
        })
    }

    /// When the brake was applied (the vehicle's t = 0), s on the node's clock.
    pub fn applied_at(&self) -> Option<f64> {
        self.applied_at
    }

    fn motion_frame(&mut self) -> Frame {
        use sig::vehicle_motion as vm;
        let mut v = [0.0; vm::SIGNALS];
        v[vm::SPEED] = self.motion.v * 3.6;
        v[vm::DISTANCE] = self.motion.x;
        v[vm::DECELERATION] = self.a_total;
        v[vm::STANDSTILL] = if self.standstill { 1.0 } else { 0.0 };
        frame::build(self.msg, &v, &mut self.tx)
    }
}

impl Role for Vehicle {
    fn name(&self) -> &str {
        "vehicle"
    }

    fn on_frame(&mut self, t: f64, f: &Frame) {
        if let Some(v) = self.cmd.accept(f) {
            let level = frame::level_from_code(v[sig::brake_command::LEVEL]);
            if self.applied_at.is_none() && level != BrakeLevel::Release {
                self.applied_at = Some(t);
                self.events.push(format!(
                    "t={t:.2} s: brake applied ({level}), motion starts"
                ));
            }
        } else if let Some(u) = self.units.iter_mut().find(|u| u.rx.msg.id == f.id) {
            if let Some(v) = u.rx.accept(f) {
                use sig::unit_brake_command as ub;
                for (slot, p) in u.pressure.iter_mut().enumerate() {
                    *p = v.get(ub::PRESSURE_CAR1 + slot).copied().unwrap_or(0.0);
                }
            }
        } else if let Some(m) = self.motors.iter_mut().find(|m| m.rx.msg.id == f.id)
            && let Some(v) = m.rx.accept(f)
        {
            m.achieved_n = v[sig::electric_brake_feedback::FORCE_ACHIEVED] * 1000.0;
        }
    }

    fn on_tick(&mut self, t: f64, out: &mut dyn FnMut(Frame)) {
        let _ = self.cmd.on_tick();
        let mut faults = 0u16;
        let v_kmh = self.motion.v * 3.6;
        let applied = self.applied_at.is_some();
        if applied {
            self.ticks_applied = self.ticks_applied.saturating_add(1);
        }
        for u in &mut self.units {
            let link = u.rx.on_tick();
            // Lost, or never heard of since the application: emergency pressure on its cars.
            let emergency = link == Link::Lost
                || (applied && link == Link::Waiting && self.ticks_applied > self.timeout_ticks);
            if emergency != u.emergency {
                self.events.push(format!(
                    "t={t:.2} s: unit at car {} {}",
                    u.first + 1,
                    if emergency {
                        "command lost, emergency pressure"
                    } else {
                        "command back"
                    }
                ));
                u.emergency = emergency;
            }
            if emergency {
                faults |= fault_bits::COMMAND_LOST;
            }
            let a_eb = self.model.curves.target(BrakeLevel::Emergency, v_kmh);
            for slot in 0..u.len {
                let car = u.first + slot;
                let f = if emergency {
                    self.model.mass_dyn_kg.get(car).copied().unwrap_or(0.0) * a_eb
                } else {
                    self.model
                        .cylinder
                        .force_n(u.pressure.get(slot).copied().unwrap_or(0.0))
                };
                if let Some(p) = self.pneumatic.get_mut(car) {
                    *p = f;
                }
            }
        }
        for m in &mut self.motors {
            let link = m.rx.on_tick();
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
        let dt = if self.ticks_applied <= 1 {
            self.tick_s
        } else {
            t - self.last_t
        };
        self.last_t = t;
        if applied && !self.standstill {
            let force: f64 = self.electric.iter().chain(&self.pneumatic).sum();
            let m = self.model.total_mass_dyn_kg;
            self.a_total = force / m + self.model.resistance.decel(v_kmh, self.motion.x, m);
            if let Advance::Stopped { .. } = self.motion.advance(self.a_total, dt) {
                self.standstill = true;
                self.events.push(format!(
                    "t={t:.2} s: standstill after {:.1} m",
                    self.motion.x
                ));
            }
        }
        let f = self.motion_frame();
        out(f);
        let state = if faults != 0 {
            NodeState::Degraded
        } else {
            NodeState::Operational
        };
        self.hb.tick(t, state, faults, &mut self.tx, out);
    }

    fn safe_state(&mut self, _t: f64, out: &mut dyn FnMut(Frame)) {
        let f = self.motion_frame();
        out(f);
        out(self.hb.frame(NodeState::SafeState, 0, &mut self.tx));
    }

    fn events(&self) -> &[String] {
        &self.events
    }

    fn on_bus_off(&mut self, t: f64) {
        super::report_bus_off(&mut self.hb, &mut self.events, t);
    }

    fn report(&self) -> RoleReport {
        RoleReport {
            name: "vehicle".into(),
            e2e: sum_counts(
                [&self.cmd]
                    .into_iter()
                    .chain(self.units.iter().map(|u| &u.rx))
                    .chain(self.motors.iter().map(|m| &m.rx)),
            ),
            events: self.events.clone(),
        }
    }
}
