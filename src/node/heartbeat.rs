//! The heartbeat every node sends at the DBC's NodeStatus cycle, and its fault bits.

use super::ids;
use super::liveness::Passed;
use super::role::{NodeConfig, NodeError, Tick};
use crate::wire::MessageDef;
use crate::wire::frame::{self, Frame, TxCounters};
use crate::wire::sig::node_status as ns;

/// `NodeStatus.State`, the DBC's value table.
pub use crate::wire::sig::node_status::State as NodeState;

/// `NodeStatus.FaultBits`, as the DBC's comment on the signal lists them.
pub mod fault_bits {
    pub const COMMAND_LOST: u16 = 1 << 0;
    pub const FEEDBACK_LOST: u16 = 1 << 1;
    pub const REQUEST_LOST: u16 = 1 << 2;
    pub const MOTION_LOST: u16 = 1 << 3;
    pub const E2E_ERRORS: u16 = 1 << 4;
    pub const TICK_OVERRUN: u16 = 1 << 5;
    pub const BUS_ERROR: u16 = 1 << 6;
    pub const NODE_MISSING: u16 = 1 << 7;
}

/// A role's heartbeat, at the DBC's cycle.
#[derive(Debug, Clone)]
pub struct Heartbeat {
    msg: &'static MessageDef,
    every: Cadence,
    /// Faults the shell reports (a bus-off), held in every later heartbeat.
    sticky: u16,
}

/// Something sent every `n` ticks, `phase` ticks late: at ticks 1 + phase, 1 + phase + n, …
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cadence(pub u64, pub u64);

impl Cadence {
    /// A message's cadence at a tick of `tick_us`: its cycle in ticks (`EmuTickMultiple`, or
    /// `GenMsgCycleTime` in ticks) and its `GenMsgStartDelayTime` in ticks, within the cycle.
    pub fn of(msg: &MessageDef, tick_us: u64) -> Self {
        let tick_us = tick_us.max(1);
        let delay_us = u64::from(msg.start_delay_ms) * 1000;
        let (n, phase) = match msg.tick_multiple {
            // A tick-driven message's times are written at the default 10 ms tick.
            0 => (
                (u64::from(msg.cycle_ms) * 1000).div_ceil(tick_us).max(1),
                (delay_us + tick_us / 2) / tick_us,
            ),
            n => (u64::from(n), delay_us / 10_000),
        };
        Self(n, phase % n)
    }
}

impl Cadence {
    /// Whether a tick of the cadence is in the `passed.ticks` ticks up to `k`: a late tick
    /// still sends what fell due while it was late, once.
    pub fn due(self, k: Tick, passed: Passed) -> bool {
        self.count(k, passed) > 0
    }

    /// How many ticks of the cadence are in the `passed.ticks` ticks up to `k`.
    pub fn count(self, k: Tick, passed: Passed) -> u64 {
        let n = self.0.max(1);
        let upto = |x: u64| if x == 0 { 0 } else { (x - 1) / n + 1 };
        let at = |x: u64| upto(x.saturating_sub(self.1));
        at(k.0) - at(k.0.saturating_sub(passed.ticks))
    }
}

impl Heartbeat {
    /// The heartbeat of the node whose NodeStatus has ID `id`.
    pub fn new(id: Option<u32>, what: &str, cfg: &NodeConfig) -> Result<Self, NodeError> {
        let msg = ids::message(id, what)?;
        Ok(Self {
            msg,
            every: Cadence::of(msg, cfg.tick_us()),
            sticky: 0,
        })
    }

    pub fn due(&self, k: Tick, passed: Passed) -> bool {
        self.every.due(k, passed)
    }

    /// Holds `bits` in every heartbeat from now on.
    pub fn flag(&mut self, bits: u16) {
        self.sticky |= bits;
    }

    pub fn frame(&self, state: NodeState, faults: u16, tx: &mut TxCounters) -> Frame {
        let mut v = [0.0; ns::SIGNALS];
        let faults = faults | self.sticky;
        let state = if self.sticky != 0 && state == NodeState::Operational {
            NodeState::Degraded
        } else {
            state
        };
        v[ns::STATE] = state.phys();
        v[ns::FAULT_BITS] = f64::from(faults);
        frame::build(self.msg, &v, tx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::sig;

    #[test]
    fn a_cadence_starts_at_its_dbc_start_delay_whatever_the_tick() {
        let m = |id| MessageDef::by_id(id).unwrap();
        let (status, car9) = (sig::node_status::CCU_ID, sig::car_brake_status::IDS[8]);
        // NodeStatus_CCU: 100 ms, 30 ms late; CarBrakeStatus_09: every 10 ticks, 80 ms late at
        // the default tick; BrakeCommand: every tick.
        assert_eq!(Cadence::of(m(status), 10_000), Cadence(10, 3));
        assert_eq!(Cadence::of(m(status), 1_000), Cadence(100, 30));
        assert_eq!(Cadence::of(m(car9), 10_000), Cadence(10, 8));
        assert_eq!(Cadence::of(m(car9), 1_000), Cadence(10, 8));
        assert_eq!(
            Cadence::of(m(sig::brake_command::FIRST_ID), 10_000),
            Cadence(1, 0)
        );
        let c = Cadence::of(m(status), 10_000);
        let due: Vec<u64> = (1..=30)
            .filter(|k| c.due(Tick(*k), Passed { ticks: 1, dead: 0 }))
            .collect();
        assert_eq!(due, vec![4, 14, 24]);
    }

    #[test]
    fn a_cadence_sends_once_for_every_late_tick_that_crossed_it() {
        let c = Cadence(10, 0);
        let on_time = |k| c.due(Tick(k), Passed { ticks: 1, dead: 0 });
        let due: Vec<u64> = (1..=31).filter(|k| on_time(*k)).collect();
        assert_eq!(due, vec![1, 11, 21, 31]);
        assert!(
            c.due(Tick(25), Passed { ticks: 6, dead: 0 }),
            "21 fell in 20..=25"
        );
        assert!(!c.due(Tick(30), Passed { ticks: 5, dead: 0 }));
        assert!(
            c.due(Tick(45), Passed { ticks: 30, dead: 0 }),
            "once, for 21, 31 and 41"
        );
    }

    #[test]
    fn a_flagged_fault_holds_in_every_later_heartbeat() {
        let id = Some(ns::CCU_ID);
        let cfg = crate::node::lockstep::fixtures::config();
        let mut hb = Heartbeat::new(id, "NodeStatus of the CCU", &cfg).unwrap();
        let mut tx = TxCounters::default();
        let msg = MessageDef::by_id(ns::CCU_ID).unwrap();
        let read = |f: &Frame| frame::values(msg, f).unwrap();
        let v = read(&hb.frame(NodeState::Operational, 0, &mut tx));
        assert_eq!(
            (v[ns::STATE], v[ns::FAULT_BITS]),
            (NodeState::Operational.phys(), 0.0)
        );
        hb.flag(fault_bits::BUS_ERROR);
        for _ in 0..3 {
            let v = read(&hb.frame(NodeState::Operational, fault_bits::E2E_ERRORS, &mut tx));
            assert_eq!(v[ns::STATE], NodeState::Degraded.phys());
            assert_eq!(
                v[ns::FAULT_BITS] as u16,
                fault_bits::BUS_ERROR | fault_bits::E2E_ERRORS
            );
        }
    }
}
