//! The driver's desk: plays a scenario as DriverCommand frames at the DBC's cycle. On a rig it is
//! left out and canplayer (or a real desk) sends these frames instead.

use super::ids;
use super::role::{NodeError, Received, Role, RoleCore, RoleId, Tick};
use super::scenario::Scenario;
use crate::wire::frame::{self, Frame, TxCounters};
use crate::wire::{MessageDef, e2e, sig};

pub struct Driver {
    core: RoleCore,
    scenario: Scenario,
    msg: &'static MessageDef,
    next_s: f64,
}

impl Driver {
    pub fn new(scenario: Scenario, tick_s: f64) -> Result<Self, NodeError> {
        Ok(Self {
            core: RoleCore::new(RoleId::Driver, None, tick_s),
            scenario,
            msg: ids::message(Some(sig::driver_command::FIRST_ID), "DriverCommand")?,
            next_s: 0.0,
        })
    }

    /// The DriverCommand for time `t`, with the next alive counter of `tx`.
    pub fn frame_at(&self, t: f64, tx: &mut TxCounters) -> Frame {
        Self::command(&self.scenario, self.msg, t, tx)
    }

    fn command(scenario: &Scenario, msg: &MessageDef, t: f64, tx: &mut TxCounters) -> Frame {
        use sig::driver_command as dc;
        let (level, loop_closed) = scenario.at(t);
        let mut v = [0.0; dc::SIGNALS];
        v[dc::BRAKE_HANDLE] = frame::level_code(level);
        v[dc::EMERGENCY_LOOP] = if loop_closed {
            dc::EmergencyLoop::Closed
        } else {
            dc::EmergencyLoop::Open
        }
        .phys();
        frame::build(msg, &v, tx)
    }

    pub fn cycle_s(&self) -> f64 {
        f64::from(self.msg.cycle_ms) / 1000.0
    }
}

impl Role for Driver {
    fn core(&self) -> &RoleCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut RoleCore {
        &mut self.core
    }
    fn on_frame(&mut self, _rx: &Received) {}
    fn on_tick(&mut self, k: Tick, out: &mut dyn FnMut(Frame)) {
        let t = self.core.t_of(k);
        if t + 1e-9 >= self.next_s {
            while self.next_s <= t + 1e-9 {
                self.next_s += self.cycle_s();
            }
            out(Self::command(
                &self.scenario,
                self.msg,
                t,
                &mut self.core.tx,
            ));
        }
    }
    fn safe_state(&mut self, _out: &mut dyn FnMut(Frame)) {}
    fn e2e(&self) -> e2e::Counts {
        e2e::Counts::default()
    }
}
