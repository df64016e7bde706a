//! The electronic brake control unit of one unit: eqn 1 from the commanded level and the
//! vehicle's speed, eqn 2's response, each car's demand (eqn 6), the electric request to its
//! motor cars (eqns 7-8), the blending with the TCUs' *achieved* force (eqn 9), and the cylinder
//! pressures (eqn 10). It sends UnitBrakeCommand every tick and CarBrakeStatus every 10.
//!
//! The request goes out `feedback_delay_ticks` before the feedback it brings is blended. So
//! that a rising demand is not handed to the air brake for those ticks, the EBCU requests the
//! demand of the tick it will blend at: the response's dead-time FIFO already holds it
//! (`Response::peek`). And a TCU that achieved its request to within the wire's resolution
//! (0.1 kN) is taken to have achieved it: the wire cannot tell the two apart. When the request
//! the TCU is carrying out now is below what it last reported, the lower one is blended.

use super::{
    Heartbeat, Link, NodeConfig, NodeError, NodeState, Role, RoleReport, Watched, car_status_id,
    ebcu_node, fault_bits, feedback_id, message, sum_counts, unit_command_id,
};
use crate::blending;
use crate::consist::CarKind;
use crate::curves::BrakeLevel;
use crate::dynamics::Response;
use crate::params::Model;
use crate::protocol::frame::{self, Frame, TxCounters};
use crate::protocol::{MessageDef, sig};
use std::sync::Arc;

/// ElectricBrakeFeedback.ForceAchieved's resolution.
const FEEDBACK_LSB_N: f64 = 100.0 + 1e-6;

struct MotorCar {
    /// Index within the unit.
    slot: usize,
    fb: Watched,
    achieved_n: f64,
    capacity_n: f64,
    link: Link,
}

pub struct Ebcu {
    unit: usize,
    name: String,
    model: Arc<Model>,
    first_car: usize,
    kinds: Vec<CarKind>,
    mass: Vec<f64>,
    cmd: Watched,
    motion: Watched,
    motors: Vec<MotorCar>,
    unit_msg: &'static MessageDef,
    status_msgs: Vec<&'static MessageDef>,
    response: Response,
    level: BrakeLevel,
    cmd_latched: bool,
    /// EB latched here because the BrakeCommand was lost.
    local_eb: bool,
    v_kmh: f64,
    standstill: bool,
    ticks: u64,
    demand: Vec<f64>,
    demand_ahead: Vec<f64>,
    /// The per-motor-car request sent each of the last ticks (ring by tick).
    sent: [f64; 8],
    delay: usize,
    capacity: Vec<f64>,
    request: Vec<f64>,
    electric: Vec<f64>,
    pneumatic: Vec<f64>,
    pressure: Vec<f64>,
    tx: TxCounters,
    hb: Heartbeat,
    events: Vec<String>,
    faults: u16,
}

impl Ebcu {
    /// The EBCU of `unit` (1-based).
    pub fn new(cfg: &NodeConfig, unit: usize) -> Result<Self, NodeError> {
        let c = &cfg.model.consist;
        let u = c
            .units()
            .get(unit.wrapping_sub(1))
            .ok_or_else(|| NodeError::NoSuchInstance {
                what: "unit",
                index: unit,
                consist: c.to_string(),
            })?;
        let name = format!("EBCU{unit:02}");
        let mut motors = Vec::new();
        let mut status_msgs = Vec::new();
        for (slot, car) in u.cars().enumerate() {
            status_msgs.push(message(
                car_status_id(car + 1),
                format!("CarBrakeStatus of car {}", car + 1),
            )?);
            if u.kinds.get(slot) == Some(&CarKind::Motor) {
                motors.push(MotorCar {
                    slot,
                    fb: Watched::new(
                        message(feedback_id(car + 1), format!("feedback of car {}", car + 1))?,
                        cfg,
                    ),
                    achieved_n: 0.0,
                    capacity_n: 0.0,
                    link: Link::Waiting,
                });
            }
        }
        let n = u.len();
        let m = &cfg.model;
        Ok(Self {
            unit,
            name,
            first_car: u.first,
            kinds: u.kinds.clone(),
            mass: m
                .mass_dyn_kg
                .get(u.cars())
                .map(<[f64]>::to_vec)
                .unwrap_or_default(),
            cmd: Watched::new(message(sig::brake_command::FIRST_ID, "BrakeCommand")?, cfg),
            motion: Watched::new(
                message(sig::vehicle_motion::FIRST_ID, "VehicleMotion")?,
                cfg,
            ),
            motors,
            unit_msg: message(
                unit_command_id(unit),
                format!("UnitBrakeCommand of unit {unit}"),
            )?,
            status_msgs,
            response: Response::new(cfg.tick_s, m.tau_s, m.t1_s, m.t2_s),
            level: BrakeLevel::Release,
            cmd_latched: false,
            local_eb: false,
            v_kmh: cfg.v0_kmh,
            standstill: false,
            ticks: 0,
            demand: vec![0.0; n],
            demand_ahead: vec![0.0; n],
            sent: [0.0; 8],
            delay: cfg.feedback_delay_ticks.clamp(0, 7),
            capacity: vec![0.0; n],
            request: vec![0.0; n],
            electric: vec![0.0; n],
            pneumatic: vec![0.0; n],
            pressure: vec![0.0; n],
            tx: TxCounters::default(),
            hb: Heartbeat::new(ebcu_node(unit))?,
            events: Vec::new(),
            faults: 0,
            model: cfg.model.clone(),
        })
    }

    /// The level this unit brakes at now.
    pub fn level_in_force(&self) -> BrakeLevel {
        if self.local_eb {
            BrakeLevel::Emergency
        } else {
            self.level
        }
    }

    pub fn eb_latched_locally(&self) -> bool {
        self.local_eb
    }

    fn unit_frame(&mut self, electric_share_kn: f64) -> Frame {
        use sig::unit_brake_command as ub;
        let mut v = [0.0; ub::SIGNALS];
        v[ub::ELECTRIC_REQUEST] = electric_share_kn;
        for (slot, p) in self.pressure.iter().enumerate().take(4) {
            if let Some(x) = v.get_mut(ub::PRESSURE_CAR1 + slot) {
                *x = *p;
            }
        }
        frame::build(self.unit_msg, &v, &mut self.tx)
    }
}

impl Role for Ebcu {
    fn name(&self) -> &str {
        &self.name
    }

    fn on_frame(&mut self, _t: f64, f: &Frame) {
        if let Some(v) = self.cmd.accept(f) {
            use sig::brake_command as bc;
            self.level = frame::level_from_code(v[bc::LEVEL]);
            self.cmd_latched = v[bc::EB_LATCHED] > 0.5;
        } else if let Some(v) = self.motion.accept(f) {
            use sig::vehicle_motion as vm;
            self.v_kmh = v[vm::SPEED];
            self.standstill = v[vm::STANDSTILL] > 0.5;
        } else if let Some(m) = self.motors.iter_mut().find(|m| m.fb.msg.id == f.id)
            && let Some(v) = m.fb.accept(f)
        {
            use sig::electric_brake_feedback as fb;
            let ok = v[fb::STATE].round() as u8 != 2;
            m.achieved_n = if ok {
                v[fb::FORCE_ACHIEVED] * 1000.0
            } else {
                0.0
            };
            m.capacity_n = if ok { v[fb::CAPACITY] * 1000.0 } else { 0.0 };
        }
    }

    fn on_tick(&mut self, t: f64, out: &mut dyn FnMut(Frame)) {
        self.ticks += 1;
        let mut faults = 0u16;
        match self.cmd.on_tick() {
            Link::Lost if !self.local_eb => {
                self.local_eb = true;
                self.events.push(format!(
                    "t={t:.2} s: BrakeCommand lost, EB latched (pneumatic only)"
                ));
            }
            Link::Fresh
                if self.local_eb
                    && self.standstill
                    && self.level == BrakeLevel::Release
                    && !self.cmd_latched =>
            {
                self.local_eb = false;
                self.events
                    .push(format!("t={t:.2} s: local EB released at standstill"));
            }
            _ => {}
        }
        if self.local_eb {
            faults |= fault_bits::COMMAND_LOST;
        }
        if self.motion.on_tick() == Link::Lost {
            faults |= fault_bits::MOTION_LOST;
        }
        for m in &mut self.motors {
            let link = m.fb.on_tick();
            if link == Link::Lost && m.link != Link::Lost {
                self.events.push(format!(
                    "t={t:.2} s: feedback of car {} lost",
                    self.first_car + m.slot + 1
                ));
            }
            m.link = link;
            if link != Link::Fresh {
                // No (valid) feedback: this motor car's electric brake counts as 0.
                m.achieved_n = 0.0;
                m.capacity_n = 0.0;
            }
            if link == Link::Lost {
                faults |= fault_bits::FEEDBACK_LOST;
            }
        }
        let level = self.level_in_force();
        let pneumatic_only = self.local_eb
            || (level == BrakeLevel::Emergency && !self.model.electric.eb_uses_electric);
        let a_ref = self.model.curves.target(level, self.v_kmh);
        let a = self.response.step(a_ref).max(0.0);
        let a_ahead = self.response.peek(self.delay, a_ref).max(0.0);
        for ((d, ahead), m) in self
            .demand
            .iter_mut()
            .zip(self.demand_ahead.iter_mut())
            .zip(&self.mass)
        {
            *d = m * a;
            *ahead = m * a_ahead;
        }
        // The request whose feedback arrives now, and the one the TCU is carrying out while this
        // tick's pneumatic command applies: when that one is lower (a neighbour failed, the
        // demand fell), the air must cover it now, not a loop delay later.
        let slot = |back: u64| self.ticks.wrapping_sub(back) as usize % 8;
        let asked = self
            .sent
            .get(slot(self.delay as u64))
            .copied()
            .unwrap_or(0.0);
        let now_asked = if self.delay >= 2 {
            self.sent.get(slot(1)).copied().unwrap_or(0.0)
        } else {
            f64::INFINITY
        };
        for c in self.capacity.iter_mut().chain(self.electric.iter_mut()) {
            *c = 0.0;
        }
        for m in &self.motors {
            if let (Some(c), Some(e)) =
                (self.capacity.get_mut(m.slot), self.electric.get_mut(m.slot))
            {
                *c = if pneumatic_only { 0.0 } else { m.capacity_n };
                // Pneumatic only: the air takes the whole demand now, not after the TCU has ramped down.
                *e = if pneumatic_only {
                    0.0
                } else if (m.achieved_n - asked).abs() <= FEEDBACK_LSB_N {
                    asked.min(now_asked)
                } else {
                    m.achieved_n.min(now_asked)
                };
            }
        }
        blending::electric_request(
            &self.kinds,
            &self.demand_ahead,
            &self.capacity,
            &mut self.request,
        );
        blending::pneumatic(
            &self.kinds,
            &self.demand,
            &self.electric,
            &mut self.pneumatic,
        );
        let braking = level.is_braking();
        for (p, f) in self.pressure.iter_mut().zip(&self.pneumatic) {
            *p = self.model.cylinder.pressure_kpa(*f, braking);
        }
        let share = self
            .motors
            .first()
            .and_then(|m| self.request.get(m.slot))
            .copied()
            .unwrap_or(0.0);
        if let Some(slot) = self.sent.get_mut(self.ticks as usize % 8) {
            *slot = share;
        }
        let f = self.unit_frame(share / 1000.0);
        out(f);
        if self.ticks % 10 == 1 {
            use sig::car_brake_status as cs;
            for (slot, msg) in self.status_msgs.iter().enumerate() {
                let mut v = [0.0; cs::SIGNALS];
                v[cs::ELECTRIC_FORCE] = self.electric.get(slot).copied().unwrap_or(0.0) / 1000.0;
                v[cs::PNEUMATIC_FORCE] = self.pneumatic.get(slot).copied().unwrap_or(0.0) / 1000.0;
                v[cs::CYLINDER_PRESSURE] = self.pressure.get(slot).copied().unwrap_or(0.0);
                v[cs::UNIT] = self.unit as f64;
                out(frame::build(msg, &v, &mut self.tx));
            }
        }
        if sum_counts(
            self.motors
                .iter()
                .map(|m| &m.fb)
                .chain([&self.cmd, &self.motion]),
        )
        .rejected()
            > 0
        {
            faults |= fault_bits::E2E_ERRORS;
        }
        self.faults = faults;
        let state = if faults & (fault_bits::COMMAND_LOST | fault_bits::FEEDBACK_LOST) != 0 {
            NodeState::Degraded
        } else {
            NodeState::Operational
        };
        self.hb.tick(t, state, faults, &mut self.tx, out);
    }

    fn safe_state(&mut self, _t: f64, out: &mut dyn FnMut(Frame)) {
        // Full emergency pressure on every car, no electric request.
        let v = self.v_kmh;
        let a = self.model.curves.target(BrakeLevel::Emergency, v);
        for ((p, m), d) in self
            .pressure
            .iter_mut()
            .zip(&self.mass)
            .zip(self.demand.iter_mut())
        {
            *d = m * a;
            *p = self.model.cylinder.pressure_kpa(*d, true);
        }
        let f = self.unit_frame(0.0);
        out(f);
        out(self
            .hb
            .frame(NodeState::SafeState, self.faults, &mut self.tx));
    }

    fn events(&self) -> &[String] {
        &self.events
    }

    fn on_bus_off(&mut self, t: f64) {
        super::report_bus_off(&mut self.hb, &mut self.events, t);
    }

    fn report(&self) -> RoleReport {
        RoleReport {
            name: self.name.clone(),
            e2e: sum_counts(
                self.motors
                    .iter()
                    .map(|m| &m.fb)
                    .chain([&self.cmd, &self.motion]),
            ),
            events: self.events.clone(),
        }
    }
}
