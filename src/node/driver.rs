//! The driver's desk: plays a scenario as DriverCommand frames at the DBC's cycle. On a rig it is
//! left out and canplayer (or a real desk) sends these frames instead.

use super::heartbeat::Cadence;
use super::ids;
use super::liveness::Passed;
use super::role::{NodeConfig, NodeError, Received, Role, RoleCore, RoleId, Tick, role_core};
use super::scenario::Scenario;
use super::watched::Watched;
use crate::model::curves::BrakeLevel;
use crate::wire::frame::{self, Frame, TxCounters};
use crate::wire::{MessageDef, e2e, sig};

pub struct Driver {
    core: RoleCore,
    scenario: Scenario,
    /// The tick each of the scenario's steps takes effect at.
    step_ticks: Vec<Tick>,
    msg: &'static MessageDef,
    every: Cadence,
    /// The motion, which a desk shows the driver, and which holds its node operational while
    /// the train moves (an NMT stop waits for standstill).
    motion: Watched,
}

impl Driver {
    pub fn new(scenario: Scenario, cfg: &NodeConfig) -> Result<Self, NodeError> {
        // The authenticated desk; a rig's desk (canplayer) sends the plain DriverCommand.
        let msg = ids::message(
            Some(sig::driver_command_auth::FIRST_ID),
            "DriverCommandAuth",
        )?;
        Ok(Self {
            core: RoleCore::new(RoleId::Driver, None, cfg),
            step_ticks: scenario.steps.iter().map(|s| cfg.tick_at(s.t_s)).collect(),
            scenario,
            every: Cadence::of(msg, cfg.tick_us()),
            msg,
            motion: Watched::new(
                ids::message(Some(sig::vehicle_motion::FIRST_ID), "VehicleMotion")?,
                cfg,
            ),
        })
    }

    /// The handle and loop at tick `k`: the last step that has taken effect.
    fn at_tick(&self, k: Tick) -> (BrakeLevel, bool) {
        self.scenario
            .steps
            .iter()
            .zip(&self.step_ticks)
            .take_while(|(_, at)| **at <= k)
            .last()
            .map_or((BrakeLevel::Release, true), |(s, _)| {
                (s.level, s.loop_closed)
            })
    }

    /// The DriverCommand of a handle and loop, with the next alive counter of `tx`.
    pub fn command(msg: &MessageDef, now: (BrakeLevel, bool), tx: &mut TxCounters) -> Frame {
        use sig::driver_command as dc;
        let (level, loop_closed) = now;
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
}

impl Role for Driver {
    role_core!();
    fn frame(&mut self, rx: &Received) -> bool {
        use sig::vehicle_motion as vm;
        let Some(d) = self.motion.accept(rx) else {
            return false;
        };
        let still = vm::Standstill::from_phys(d.v.at(vm::STANDSTILL));
        let moving = still != Some(vm::Standstill::Standstill);
        self.core.heard_motion(rx.at, moving);
        true
    }
    fn receivers(&self) -> Vec<&Watched> {
        vec![&self.motion]
    }
    fn receivers_mut(&mut self) -> Vec<&mut Watched> {
        vec![&mut self.motion]
    }
    fn step(&mut self, k: Tick, passed: Passed, out: &mut dyn FnMut(Frame)) {
        let _ = self.motion.judge(&self.core.live);
        if self.every.due(k, passed) {
            let now = self.at_tick(k);
            out(Self::command(self.msg, now, &mut self.core.tx));
        }
    }
    fn safe_state(&mut self, _out: &mut dyn FnMut(Frame)) {}
    fn e2e(&self) -> e2e::Counts {
        self.motion.counts()
    }
}

#[cfg(test)]
mod tests {
    use crate::model::curves::BrakeLevel;
    use crate::node::lockstep::fixtures::{bus, config, last};
    use crate::node::plan::RoleSet;
    use crate::node::scenario::{Scenario, Setting};
    use crate::wire::frame::level_code;
    use crate::wire::sig::driver_command as dc;

    #[test]
    fn the_desk_plays_its_timeline_at_the_dbc_cycle() {
        let scenario = Scenario {
            description: String::new(),
            end_s: 10.0,
            steps: vec![
                Setting {
                    t_s: 0.0,
                    level: BrakeLevel::Service(4),
                    loop_closed: true,
                },
                Setting {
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
            sent.push(last(&b, crate::wire::sig::driver_command_auth::FIRST_ID));
        }
        // Every 20 ms on a 10 ms tick: ticks 1, 3, 5, …
        let every: Vec<bool> = sent.iter().map(Option::is_some).collect();
        for (i, s) in every.iter().enumerate() {
            assert_eq!(*s, i % 2 == 0, "tick {}: {every:?}", i + 1);
        }
        let v = sent[0].unwrap();
        assert_eq!(v[dc::BRAKE_HANDLE], level_code(BrakeLevel::Service(4)));
        assert_eq!(v[dc::EMERGENCY_LOOP], dc::EmergencyLoop::Closed.phys());
        let v = sent[18].unwrap();
        assert_eq!(v[dc::BRAKE_HANDLE], level_code(BrakeLevel::Release));
        assert_eq!(v[dc::EMERGENCY_LOOP], dc::EmergencyLoop::Open.phys());
    }
}
