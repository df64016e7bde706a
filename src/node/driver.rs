//! The driver's desk: plays a scenario as DriverCommand frames at the DBC's cycle. On a rig it is
//! left out and canplayer (or a real desk) sends these frames instead.

use super::scenario::Scenario;
use super::{NodeError, Role, RoleReport, message};
use crate::protocol::frame::{self, Frame, TxCounters};
use crate::protocol::{MessageDef, sig};

pub struct Driver {
    scenario: Scenario,
    msg: &'static MessageDef,
    next_s: f64,
    tx: TxCounters,
}

impl Driver {
    pub fn new(scenario: Scenario) -> Result<Self, NodeError> {
        Ok(Self {
            scenario,
            msg: message(sig::driver_command::FIRST_ID, "DriverCommand")?,
            next_s: 0.0,
            tx: TxCounters::default(),
        })
    }

    /// The DriverCommand for time `t`.
    pub fn frame_at(&mut self, t: f64) -> Frame {
        use sig::driver_command as dc;
        let (level, loop_closed) = self.scenario.at(t);
        let mut v = [0.0; dc::SIGNALS];
        v[dc::BRAKE_HANDLE] = frame::level_code(level);
        v[dc::EMERGENCY_LOOP] = if loop_closed { 1.0 } else { 0.0 };
        frame::build(self.msg, &v, &mut self.tx)
    }

    pub fn cycle_s(&self) -> f64 {
        f64::from(self.msg.cycle_ms) / 1000.0
    }
}

impl Role for Driver {
    fn name(&self) -> &str {
        "driver"
    }
    fn on_frame(&mut self, _t: f64, _f: &Frame) {}
    fn on_tick(&mut self, t: f64, out: &mut dyn FnMut(Frame)) {
        if t + 1e-9 >= self.next_s {
            while self.next_s <= t + 1e-9 {
                self.next_s += self.cycle_s();
            }
            out(self.frame_at(t));
        }
    }
    fn safe_state(&mut self, _t: f64, _out: &mut dyn FnMut(Frame)) {}
    fn events(&self) -> &[String] {
        &[]
    }
    fn report(&self) -> RoleReport {
        RoleReport {
            name: "driver".into(),
            ..Default::default()
        }
    }
}
