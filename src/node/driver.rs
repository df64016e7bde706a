//! The driver's desk: plays a scenario as DriverCommand frames at the DBC's cycle. On a rig it is
//! left out and canplayer (or a real desk) sends these frames instead.

use super::ids;
use super::role::{NodeError, Received, Role, RoleCore, RoleId, Tick, role_core};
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
    role_core!();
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

#[cfg(test)]
mod tests {
    use crate::model::curves::BrakeLevel;
    use crate::node::lockstep::fixtures::{bus, config, last};
    use crate::node::plan::RoleSet;
    use crate::node::scenario::{Scenario, Step};
    use crate::wire::frame::level_code;
    use crate::wire::sig::driver_command as dc;

    #[test]
    fn the_desk_plays_its_timeline_at_the_dbc_cycle() {
        let scenario = Scenario {
            description: String::new(),
            end_s: 10.0,
            steps: vec![
                Step {
                    t_s: 0.0,
                    level: BrakeLevel::Service(4),
                    loop_closed: true,
                },
                Step {
                    t_s: 0.1,
                    level: BrakeLevel::Release,
                    loop_closed: false,
                },
            ],
        };
        let cfg = config();
        let roles = RoleSet {
            driver: true,
            ..RoleSet::NONE
        };
        let mut b = bus(&cfg, roles, scenario);
        let mut sent = Vec::new();
        for _ in 0..20 {
            b.step();
            sent.push(last(&b, dc::FIRST_ID));
        }
        // Every 20 ms on a 10 ms tick, after the first two ticks.
        let every: Vec<bool> = sent.iter().map(Option::is_some).collect();
        assert!(every[0] && every[1], "{every:?}");
        for (k, s) in every.iter().enumerate().skip(2) {
            assert_eq!(*s, k % 2 == 1, "tick {}: {every:?}", k + 1);
        }
        let v = sent[0].unwrap();
        assert_eq!(v[dc::BRAKE_HANDLE], level_code(BrakeLevel::Service(4)));
        assert_eq!(v[dc::EMERGENCY_LOOP], dc::EmergencyLoop::Closed.phys());
        let v = sent[19].unwrap();
        assert_eq!(v[dc::BRAKE_HANDLE], level_code(BrakeLevel::Release));
        assert_eq!(v[dc::EMERGENCY_LOOP], dc::EmergencyLoop::Open.phys());
    }
}
