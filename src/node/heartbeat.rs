//! The heartbeat every node sends at the DBC's NodeStatus cycle, and its fault bits.

use super::ids;
use super::role::NodeError;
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
    next_s: f64,
    /// Faults the shell reports (a bus-off), held in every later heartbeat.
    sticky: u16,
}

impl Heartbeat {
    /// The heartbeat of the node whose NodeStatus has ID `id`.
    pub fn new(id: Option<u32>, what: &str) -> Result<Self, NodeError> {
        Ok(Self {
            msg: ids::message(id, what)?,
            next_s: 0.0,
            sticky: 0,
        })
    }

    pub fn due(&mut self, t: f64) -> bool {
        if t + 1e-9 >= self.next_s {
            let cycle = f64::from(self.msg.cycle_ms) / 1000.0;
            while self.next_s <= t + 1e-9 {
                self.next_s += cycle;
            }
            true
        } else {
            false
        }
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

    /// Sends the heartbeat if it is due.
    pub fn tick(
        &mut self,
        t: f64,
        state: NodeState,
        faults: u16,
        tx: &mut TxCounters,
        out: &mut dyn FnMut(Frame),
    ) {
        if self.due(t) {
            out(self.frame(state, faults, tx));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flagged_fault_holds_in_every_later_heartbeat() {
        let id = Some(ns::CCU_ID);
        let mut hb = Heartbeat::new(id, "NodeStatus of the CCU").unwrap();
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
