//! The electronic brake control unit of one unit: eqn 1 from the commanded level and the
//! vehicle's speed, eqn 2's response, then the unit step (eqns 6-10, `model::unit::step`) with
//! the TCUs' *achieved* force. It sends UnitBrakeCommand every tick and CarBrakeStatus at the
//! DBC's tick multiple.
//!
//! The request goes out `feedback_delay_ticks` before the feedback it brings is blended. So
//! that a rising demand is not handed to the air brake for those ticks, the EBCU requests the
//! demand of the tick it will blend at: the response's dead-time FIFO already holds it
//! (`Response::peek`). And a TCU that achieved its request to within the wire's resolution
//! is taken to have achieved it: the wire cannot tell the two apart. When the request the TCU is
//! carrying out now is below what it last reported, the lower one is blended.

use super::canopen::own::{Own, UnitObjects};
use super::feedback::{self, MotorCar};
use super::formation::Place;
use super::heartbeat::Cadence;
use super::liveness::Passed;
use super::rail::RailIn;
use super::role::{NodeConfig, NodeError, Received, Role, RoleCore, RoleId, Tick, role_core};
use super::{Cause, Heartbeat, Link, NodeState, Values, Watched, fault_bits, ids, sum_counts};
use crate::model::Model;
use crate::model::consist::{CarKind, Unit};
use crate::model::curves::BrakeLevel;
use crate::model::dynamics::Response;
use crate::model::unit::{self, Electric, UnitBuffers, UnitCars, UnitCommand};
use crate::wire::frame::{self, Frame};
use crate::wire::{MessageDef, e2e, sig};
use std::sync::Arc;

pub struct Ebcu {
    core: RoleCore,
    unit: usize,
    model: Arc<Model>,
    first_car: usize,
    kinds: Vec<CarKind>,
    mass: Vec<f64>,
    cmd: Watched,
    motion: Watched,
    motors: Vec<MotorCar>,
    unit_msg: &'static MessageDef,
    /// Each car's CarBrakeStatus, and when it is due (its cycle and start delay).
    status_msgs: Vec<(&'static MessageDef, Cadence)>,
    response: Response,
    level: BrakeLevel,
    cmd_latched: bool,
    /// EB latched here because the BrakeCommand was lost.
    local_eb: bool,
    v_kmh: f64,
    standstill: bool,
    /// The tick being stepped (the catch-up steps each one that passed).
    k: u64,
    /// The per-motor-car request sent each of the last ticks (ring by tick).
    sent: feedback::Requests,
    delay: usize,
    buf: UnitBuffers,
    faults: u16,
    /// The rail's limits, when the run models adhesion.
    rail: Option<RailIn>,
}

impl Ebcu {
    /// The EBCU of `unit` (1-based), in the slot of its position.
    pub fn new(cfg: &NodeConfig, unit: usize) -> Result<Self, NodeError> {
        let place = super::formation::fixed(&cfg.model.consist)
            .get(unit.wrapping_sub(1))
            .copied();
        let place = place.ok_or_else(|| NodeError::NoSuchInstance {
            what: "unit",
            index: unit,
            consist: cfg.model.consist.to_string(),
        })?;
        Self::placed(cfg, unit, place)
    }

    /// The EBCU of the model's `unit` (1-based) at `place` on the wire.
    pub fn placed(cfg: &NodeConfig, unit: usize, place: Place) -> Result<Self, NodeError> {
        let c = &cfg.model.consist;
        let u = c
            .units()
            .get(unit.wrapping_sub(1))
            .ok_or_else(|| NodeError::NoSuchInstance {
                what: "unit",
                index: unit,
                consist: c.to_string(),
            })?;
        let mut motors = Vec::new();
        let mut status_msgs = Vec::new();
        for slot in 0..u.len() {
            let n = place.car(slot);
            let status = ids::message(ids::car_status(n), &format!("CarBrakeStatus of car {n}"))?;
            status_msgs.push((status, Cadence::of(status, cfg.tick_us())));
            if u.kinds.get(slot) == Some(&CarKind::Motor) {
                let fb = ids::message(ids::feedback(n), &format!("feedback of car {n}"))?;
                motors.push(MotorCar {
                    slot,
                    fb: Watched::new(fb, cfg),
                    achieved_n: 0.0,
                    capacity_n: 0.0,
                    link: Link::Waiting,
                });
            }
        }
        let m = &cfg.model;
        let id = RoleId::Ebcu(place.slot);
        let mut ebcu = Self {
            core: RoleCore::new(
                id,
                Some(Heartbeat::new(
                    ids::node_status(id),
                    &format!("NodeStatus of {id}"),
                    cfg,
                )?),
                cfg,
            ),
            unit: place.slot,
            first_car: place.first_car - 1,
            kinds: u.kinds.clone(),
            mass: m
                .mass_dyn_kg
                .get(u.cars())
                .map(<[f64]>::to_vec)
                .unwrap_or_default(),
            cmd: Watched::new(
                ids::message(Some(sig::brake_command::FIRST_ID), "BrakeCommand")?,
                cfg,
            ),
            motion: Watched::new(
                ids::message(Some(sig::vehicle_motion::FIRST_ID), "VehicleMotion")?,
                cfg,
            ),
            motors,
            unit_msg: ids::message(
                ids::unit_command(place.slot),
                &format!("UnitBrakeCommand of unit slot {}", place.slot),
            )?,
            status_msgs,
            response: Response::new(cfg.tick_s, m.tau_s, m.t1_s, m.t2_s),
            level: BrakeLevel::Release,
            cmd_latched: false,
            local_eb: false,
            v_kmh: cfg.v0_kmh,
            standstill: false,
            k: 0,
            sent: feedback::Requests::default(),
            delay: cfg.feedback_delay_ticks.min(feedback::LONGEST_DELAY),
            buf: UnitBuffers::new(u.len()),
            faults: 0,
            rail: RailIn::for_unit(cfg, place.slot)?,
            model: cfg.model.clone(),
        };
        ebcu.describe(u, place);
        Ok(ebcu)
    }

    /// Its unit's self-description in its dictionary (0x2200), which the CCU reads.
    fn describe(&mut self, u: &Unit, place: Place) {
        if let Some(co) = &mut self.core.co {
            co.describe(Own::Unit(UnitObjects::of(&u.kinds, place, &self.mass)));
        }
    }

    /// The level this unit brakes at now.
    pub fn level_in_force(&self) -> BrakeLevel {
        if self.local_eb {
            BrakeLevel::Emergency
        } else {
            self.level
        }
    }

    fn unit_frame(&mut self, electric_share_kn: f64) -> Frame {
        use sig::unit_brake_command as ub;
        let mut v = [0.0; ub::SIGNALS];
        v[ub::ELECTRIC_REQUEST] = electric_share_kn;
        for (slot, p) in self.buf.pressure.iter().enumerate().take(4) {
            if let Some(x) = v.get_mut(ub::PRESSURE_CAR1 + slot) {
                *x = *p;
            }
        }
        frame::build(self.unit_msg, &v, &mut self.core.tx)
    }

    /// The command's link: latches EB when it is lost, releases it at standstill.
    fn watch_command(&mut self, k: Tick) {
        match self.cmd.judge(&self.core.live) {
            Link::Lost if !self.local_eb => {
                self.local_eb = true;
                self.core.event(k, Cause::CommandLost);
            }
            Link::Fresh
                if self.local_eb
                    && self.standstill
                    && self.level == BrakeLevel::Release
                    && !self.cmd_latched =>
            {
                self.local_eb = false;
                self.core.event(k, Cause::LocalEbReleased);
            }
            _ => {}
        }
    }

    /// The feedback links; a motor car without (valid) feedback counts as giving nothing.
    fn watch_feedback(&mut self, k: Tick) -> u16 {
        let mut faults = 0;
        for m in &mut self.motors {
            let link = m.fb.judge(&self.core.live);
            if link == Link::Lost && m.link != Link::Lost {
                let car = self.first_car + m.slot + 1;
                self.core.event(k, Cause::FeedbackLost { car });
            }
            m.link = link;
            if link != Link::Fresh {
                m.achieved_n = 0.0;
                m.capacity_n = 0.0;
            }
            if link == Link::Lost {
                faults |= fault_bits::FEEDBACK_LOST;
            }
        }
        faults
    }

    /// Eqns 1-2, then the unit step; returns each motor car's electric request, N.
    fn blend(&mut self) -> f64 {
        let level = self.level_in_force();
        let pneumatic_only = self.local_eb || self.model.electric.pneumatic_only(level);
        let a_ref = self.model.curves.target(level, self.v_kmh);
        let a = self.response.step(a_ref).max(0.0);
        let a_ahead = self.response.peek(self.delay, a_ref).max(0.0);
        feedback::achieved(
            &self.motors,
            &self.sent,
            (self.k, self.delay),
            pneumatic_only,
            &mut self.buf,
        );
        let cmd = UnitCommand {
            a,
            a_ahead,
            braking: level.is_braking(),
        };
        let cars = UnitCars {
            kinds: &self.kinds,
            mass_kg: &self.mass,
        };
        let law = self.model.cylinder.linear();
        unit::step(cars, cmd, Electric::Given, &law, self.buf.all());
        let cap = match &mut self.rail {
            Some(r) => r.apply(&self.kinds, &mut self.buf, &law, cmd.braking),
            None => f64::INFINITY,
        };
        self.motors
            .first()
            .and_then(|m| self.buf.request.get(m.slot))
            .copied()
            .unwrap_or(0.0)
            .min(cap)
    }

    fn send_car_status(&mut self, k: Tick, passed: Passed, out: &mut dyn FnMut(Frame)) {
        use sig::car_brake_status as cs;
        let b = &self.buf;
        // A car's status a message: each car's buffers and its message are zipped, so no car
        // goes without its figures. Without adhesion no car is held.
        let held = self.rail.as_ref().map_or(&[false; 4], |r| &r.held);
        let cars = (b.electric.iter().zip(&b.pneumatic)).zip(b.pressure.iter().zip(held));
        for ((msg, every), ((e, p), (pbc, held))) in self.status_msgs.iter().zip(cars) {
            if !every.due(k, passed) {
                continue;
            }
            let mut v = [0.0; cs::SIGNALS];
            v[cs::ELECTRIC_FORCE] = e / 1000.0;
            v[cs::PNEUMATIC_FORCE] = p / 1000.0;
            v[cs::CYLINDER_PRESSURE] = *pbc;
            v[cs::UNIT] = self.unit as f64;
            v[cs::SLIDE] = f64::from(u8::from(*held));
            out(frame::build(msg, &v, &mut self.core.tx));
        }
    }
}

impl Ebcu {
    fn on_command(&mut self, v: &Values) {
        use sig::brake_command as bc;
        self.level = frame::level_from_code(v.at(bc::LEVEL));
        self.cmd_latched =
            bc::EbLatched::from_phys(v.at(bc::EB_LATCHED)) == Some(bc::EbLatched::Yes);
    }

    fn on_motion(&mut self, v: &Values) {
        use sig::vehicle_motion as vm;
        self.v_kmh = v.at(vm::SPEED);
        self.standstill =
            vm::Standstill::from_phys(v.at(vm::STANDSTILL)) == Some(vm::Standstill::Standstill);
    }
}

impl Role for Ebcu {
    role_core!();

    fn frame(&mut self, rx: &Received) -> bool {
        let f = &rx.frame;
        if let Some(d) = self.cmd.accept(rx) {
            self.on_command(&d.v);
        } else if let Some(d) = self.motion.accept(rx) {
            self.on_motion(&d.v);
            self.core.heard_motion(rx.at, !self.standstill);
        } else if let Some(m) = self.motors.iter_mut().find(|m| m.fb.msg.id == f.id) {
            let Some(d) = m.fb.accept(rx) else {
                return false;
            };
            m.on_feedback(&d.v);
        } else if let Some(r) = &mut self.rail
            && let Some(d) = r.rx.accept(rx)
        {
            r.on_frame(&d.v);
        } else {
            return false;
        }
        true
    }

    fn step(&mut self, k: Tick, passed: Passed, out: &mut dyn FnMut(Frame)) {
        let mut faults = 0u16;
        self.watch_command(k);
        if self.local_eb {
            faults |= fault_bits::COMMAND_LOST;
        }
        if self.motion.judge(&self.core.live) == Link::Lost {
            faults |= fault_bits::MOTION_LOST;
        }
        faults |= self.watch_feedback(k);
        // Every tick that passed steps the response and records its request, as if each had
        // come on time with what is known now; only tick k's command goes on the bus.
        let mut share = 0.0;
        for j in k.0 + 1 - passed.ticks..=k.0 {
            self.k = j;
            share = self.blend();
            self.sent.set(j, share);
        }
        let f = self.unit_frame(share / 1000.0);
        out(f);
        self.send_car_status(k, passed, out);
        if self.e2e().rejected() > 0 {
            faults |= fault_bits::E2E_ERRORS;
        }
        self.faults = faults;
        let state = if faults & (fault_bits::COMMAND_LOST | fault_bits::FEEDBACK_LOST) != 0 {
            NodeState::Degraded
        } else {
            NodeState::Operational
        };
        self.core.heartbeat(k, passed, state, faults, out);
    }

    fn safe_state(&mut self, out: &mut dyn FnMut(Frame)) {
        // Full emergency pressure on every car, no electric request.
        let a = self.model.curves.target(BrakeLevel::Emergency, self.v_kmh);
        let law = self.model.cylinder.linear();
        unit::demand(&self.mass, a, &mut self.buf.demand);
        for (p, d) in self.buf.pressure.iter_mut().zip(&self.buf.demand) {
            *p = law.at(*d, true);
        }
        let f = self.unit_frame(0.0);
        out(f);
        self.core.safe_heartbeat(self.faults, out);
    }

    fn receivers(&self) -> Vec<&Watched> {
        [&self.cmd, &self.motion]
            .into_iter()
            .chain(self.motors.iter().map(|m| &m.fb))
            .chain(self.rail.as_ref().map(|r| &r.rx))
            .collect()
    }

    fn receivers_mut(&mut self) -> Vec<&mut Watched> {
        [&mut self.cmd, &mut self.motion]
            .into_iter()
            .chain(self.motors.iter_mut().map(|m| &mut m.fb))
            .chain(self.rail.as_mut().map(|r| &mut r.rx))
            .collect()
    }

    fn e2e(&self) -> e2e::Counts {
        sum_counts(
            self.motors
                .iter()
                .map(|m| &m.fb)
                .chain([&self.cmd, &self.motion])
                .chain(self.rail.as_ref().map(|r| &r.rx)),
        )
    }
}

#[cfg(test)]
#[path = "tests/ebcu.rs"]
mod tests;
