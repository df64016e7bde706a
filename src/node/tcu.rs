//! The traction converter of one motor car: gives the electric brake its unit's EBCU asks for,
//! up to its characteristic at the current speed (constant force, then constant power, faded out
//! at the changeover), through an optional first-order response, and feeds back what it achieved
//! and what it could give.

use super::{
    Heartbeat, Link, NodeConfig, NodeError, NodeState, Role, RoleReport, Watched, fault_bits,
    feedback_id, message, sum_counts, tcu_node, unit_command_id,
};
use crate::consist::CarKind;
use crate::dynamics::lag_gain;
use crate::protocol::frame::{self, Frame, TxCounters};
use crate::protocol::{MessageDef, sig};
use crate::traction::ElectricBrake;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Ok,
    Derated,
    Fault,
    Off,
}

pub struct Tcu {
    name: String,
    electric: ElectricBrake,
    request_rx: Watched,
    motion: Watched,
    msg: &'static MessageDef,
    request_n: f64,
    v_kmh: f64,
    achieved_n: f64,
    alpha: f64,
    /// The converter fails (reports FAULT, gives nothing) from this time on.
    fail_at_s: Option<f64>,
    state: State,
    tx: TxCounters,
    hb: Heartbeat,
    events: Vec<String>,
}

impl Tcu {
    /// The TCU of car `car` (1-based), which must be a motor car.
    pub fn new(cfg: &NodeConfig, car: usize, fail_at_s: Option<f64>) -> Result<Self, NodeError> {
        let c = &cfg.model.consist;
        let unit = c.unit_of(car.wrapping_sub(1));
        let (Some(unit), Some(CarKind::Motor)) = (unit, c.kinds().get(car.wrapping_sub(1))) else {
            return Err(NodeError::NoSuchInstance {
                what: "motor car",
                index: car,
                consist: c.to_string(),
            });
        };
        Ok(Self {
            name: format!("TCU{car:02}"),
            electric: cfg.model.electric,
            request_rx: Watched::new(message(unit_command_id(unit + 1), "UnitBrakeCommand")?, cfg),
            motion: Watched::new(
                message(sig::vehicle_motion::FIRST_ID, "VehicleMotion")?,
                cfg,
            ),
            msg: message(
                feedback_id(car),
                format!("ElectricBrakeFeedback of car {car}"),
            )?,
            request_n: 0.0,
            v_kmh: cfg.v0_kmh,
            achieved_n: 0.0,
            alpha: lag_gain(cfg.tick_s, cfg.tcu_time_constant_s),
            fail_at_s,
            state: State::Off,
            tx: TxCounters::default(),
            hb: Heartbeat::new(tcu_node(car))?,
            events: Vec::new(),
        })
    }

    fn feedback(&mut self, capacity_n: f64) -> Frame {
        use sig::electric_brake_feedback as fb;
        let mut v = [0.0; fb::SIGNALS];
        v[fb::FORCE_ACHIEVED] = self.achieved_n / 1000.0;
        v[fb::CAPACITY] = capacity_n / 1000.0;
        v[fb::STATE] = match self.state {
            State::Ok => 0.0,
            State::Derated => 1.0,
            State::Fault => 2.0,
            State::Off => 3.0,
        };
        frame::build(self.msg, &v, &mut self.tx)
    }
}

impl Role for Tcu {
    fn name(&self) -> &str {
        &self.name
    }

    fn on_frame(&mut self, _t: f64, f: &Frame) {
        if let Some(v) = self.request_rx.accept(f) {
            self.request_n = v[sig::unit_brake_command::ELECTRIC_REQUEST].max(0.0) * 1000.0;
        } else if let Some(v) = self.motion.accept(f) {
            self.v_kmh = v[sig::vehicle_motion::SPEED];
        }
    }

    fn on_tick(&mut self, t: f64, out: &mut dyn FnMut(Frame)) {
        let link = self.request_rx.on_tick();
        let _ = self.motion.on_tick();
        let failed = self.fail_at_s.is_some_and(|f| t + 1e-9 >= f);
        let capacity = if failed {
            0.0
        } else {
            self.electric.capacity_n(self.v_kmh / 3.6)
        };
        let new_state = if failed {
            State::Fault
        } else if link != Link::Fresh {
            // No request (yet, or lost for the timeout): the electric brake is off.
            State::Off
        } else if self.request_n > capacity + 1.0 {
            State::Derated
        } else {
            State::Ok
        };
        let failed_now = new_state == State::Fault && self.state != State::Fault;
        let lost_now = link == Link::Lost && new_state == State::Off && self.state != State::Off;
        if failed_now || lost_now {
            let why = if failed_now {
                "converter FAULT"
            } else {
                "request lost, electric brake off"
            };
            self.events.push(format!("t={t:.2} s: {why}"));
        }
        self.state = new_state;
        let target = match self.state {
            State::Ok | State::Derated => self.request_n.min(capacity),
            State::Fault | State::Off => 0.0,
        };
        // A failed converter gives nothing at once; a healthy one follows its response.
        self.achieved_n = if failed {
            0.0
        } else {
            self.achieved_n + self.alpha * (target - self.achieved_n)
        };
        let f = self.feedback(capacity);
        out(f);
        let (state, bits) = match self.state {
            State::Fault => (NodeState::Fault, 0),
            _ if link == Link::Lost => (NodeState::Degraded, fault_bits::REQUEST_LOST),
            _ => (NodeState::Operational, 0),
        };
        self.hb.tick(t, state, bits, &mut self.tx, out);
    }

    fn safe_state(&mut self, _t: f64, out: &mut dyn FnMut(Frame)) {
        self.achieved_n = 0.0;
        self.state = State::Off;
        let f = self.feedback(0.0);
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
            name: self.name.clone(),
            e2e: sum_counts([&self.request_rx, &self.motion]),
            events: self.events.clone(),
        }
    }
}
