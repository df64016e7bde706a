//! The node's roles as pure state machines: frames and time go in, frames come out. The tokio
//! tasks in `node::task` only move frames and ticks between these and a bus.
//!
//! Each role calls the same core as `simulate`: `curves`, `dynamics`, `traction`, `blending`,
//! `cylinder`.

pub mod ccu;
pub mod driver;
pub mod ebcu;
pub mod scenario;
pub mod task;
pub mod tcu;
pub mod vehicle;

use crate::params::Model;
use crate::protocol::frame::{self, Frame};
use crate::protocol::{MessageDef, e2e, sig};
use serde::Serialize;
use std::sync::Arc;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum NodeError {
    #[error("the DBC has no message with ID 0x{id:03X} ({what})")]
    NoMessage { id: u32, what: String },
    #[error("{what} {index} does not exist in consist {consist}")]
    NoSuchInstance {
        what: &'static str,
        index: usize,
        consist: String,
    },
}

/// What every role is built from.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    pub model: Arc<Model>,
    /// The tick, s.
    pub tick_s: f64,
    pub v0_kmh: f64,
    /// Ticks without a valid frame before a receiver declares its source lost.
    pub timeout_ticks: u32,
    /// Frames that may be lost in a row and the next one still acted on.
    pub max_lost: u8,
    /// The TCUs' first-order response time constant, s (0 = immediate).
    pub tcu_time_constant_s: f64,
    /// Ticks from an EBCU's electric request to the feedback it blends with: 2 when the TCU
    /// runs on the same tick (request out at k, TCU at k+1, feedback read at k+2).
    pub feedback_delay_ticks: usize,
}

/// The node ids of the heartbeats (`NodeStatus_X` is 0x700 + id).
pub const CCU_NODE: u32 = 0x01;
pub const VEHICLE_NODE: u32 = 0x02;
pub fn ebcu_node(unit: usize) -> u32 {
    0x10 + unit as u32 - 1
}
pub fn tcu_node(car: usize) -> u32 {
    0x20 + car as u32 - 1
}

pub fn message(id: u32, what: impl Into<String>) -> Result<&'static MessageDef, NodeError> {
    MessageDef::by_id(id).ok_or_else(|| NodeError::NoMessage {
        id,
        what: what.into(),
    })
}

pub fn unit_command_id(unit: usize) -> u32 {
    sig::unit_brake_command::FIRST_ID + unit as u32 - 1
}
pub fn feedback_id(car: usize) -> u32 {
    sig::electric_brake_feedback::FIRST_ID + car as u32 - 1
}
pub fn car_status_id(car: usize) -> u32 {
    sig::car_brake_status::FIRST_ID + car as u32 - 1
}
pub fn node_status_id(node: u32) -> u32 {
    0x700 + node
}

/// The node states of `NodeStatus.State`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum NodeState {
    Boot = 0,
    Operational = 1,
    Degraded = 2,
    SafeState = 3,
    Fault = 4,
}

/// `NodeStatus.FaultBits`.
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

/// A role's heartbeat, every 100 ms (the DBC's cycle).
#[derive(Debug, Clone)]
pub struct Heartbeat {
    msg: &'static MessageDef,
    next_s: f64,
    /// Faults the shell reports (a bus-off), held in every later heartbeat.
    sticky: u16,
}

impl Heartbeat {
    pub fn new(node: u32) -> Result<Self, NodeError> {
        Ok(Self {
            msg: message(
                node_status_id(node),
                format!("NodeStatus of node 0x{node:02X}"),
            )?,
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
    pub fn frame(&self, state: NodeState, faults: u16, tx: &mut frame::TxCounters) -> Frame {
        use sig::node_status as ns;
        let mut v = [0.0; ns::SIGNALS];
        let faults = faults | self.sticky;
        let state = if self.sticky != 0 && state == NodeState::Operational {
            NodeState::Degraded
        } else {
            state
        };
        v[ns::STATE] = state as u8 as f64;
        v[ns::FAULT_BITS] = f64::from(faults);
        frame::build(self.msg, &v, tx)
    }
    /// Sends the heartbeat if it is due.
    pub fn tick(
        &mut self,
        t: f64,
        state: NodeState,
        faults: u16,
        tx: &mut frame::TxCounters,
        out: &mut dyn FnMut(Frame),
    ) {
        if self.due(t) {
            out(self.frame(state, faults, tx));
        }
    }
}

/// Every role's reaction to a bus-off: hold BUS_ERROR (and so DEGRADED) in its heartbeat, and
/// say when.
pub fn report_bus_off(hb: &mut Heartbeat, events: &mut Vec<String>, t: f64) {
    hb.flag(fault_bits::BUS_ERROR);
    events.push(format!("t={t:.2} s: bus-off reported by the controller"));
}

/// Whether a watched source is sending.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Link {
    /// Nothing valid received yet: the source has not started (its timeout is not armed).
    Waiting,
    Fresh,
    /// No valid frame for the timeout.
    Lost,
}

/// An E2E receiver with the node's timeout rule: armed by the first valid frame.
#[derive(Debug, Clone)]
pub struct Watched {
    pub msg: &'static MessageDef,
    rx: e2e::Receiver,
    seen: bool,
}

impl Watched {
    /// A message sent every tick: lost after `timeout_ticks` ticks without a valid frame.
    pub fn new(msg: &'static MessageDef, cfg: &NodeConfig) -> Self {
        Self::with_timeout(msg, cfg, cfg.timeout_ticks)
    }

    /// A message with a cycle of its own (the DBC's): lost after `timeout_ticks` of *its* cycles.
    pub fn per_cycle(msg: &'static MessageDef, cfg: &NodeConfig) -> Self {
        let cycle_ticks = (f64::from(msg.cycle_ms) / 1000.0 / cfg.tick_s)
            .ceil()
            .max(1.0) as u32;
        Self::with_timeout(msg, cfg, cfg.timeout_ticks.saturating_mul(cycle_ticks))
    }

    pub fn with_timeout(msg: &'static MessageDef, cfg: &NodeConfig, ticks: u32) -> Self {
        Self {
            msg,
            rx: e2e::Receiver::new(msg.e2e_data_id.unwrap_or(0), cfg.max_lost, ticks.max(1)),
            seen: false,
        }
    }
    /// The frame's values if it may be acted on.
    pub fn accept(&mut self, f: &Frame) -> Option<[f64; 8]> {
        if f.id != self.msg.id {
            return None;
        }
        if self.msg.e2e_data_id.is_some() && !self.rx.on_frame(f.payload()).accept {
            return None;
        }
        let v = frame::values(self.msg, f)?;
        self.seen = true;
        Some(v)
    }
    /// Once a tick, after the tick's frames.
    pub fn on_tick(&mut self) -> Link {
        if !self.seen {
            return Link::Waiting;
        }
        if self.rx.on_cycle() {
            Link::Lost
        } else {
            Link::Fresh
        }
    }
    pub fn counts(&self) -> e2e::Counts {
        self.rx.counts()
    }
}

/// What a role tells at the end of a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RoleReport {
    pub name: String,
    pub e2e: e2e::Counts,
    /// State changes, with their time: a lost command, an EB latch, a fault.
    pub events: Vec<String>,
}

/// A role: the pure logic of one node.
pub trait Role: Send {
    fn name(&self) -> &str;
    /// A frame from the bus, received before the tick at `t` (s).
    fn on_frame(&mut self, t: f64, f: &Frame);
    /// The tick at `t` (s): the role's control step, sending its frames.
    fn on_tick(&mut self, t: f64, out: &mut dyn FnMut(Frame));
    /// On shutdown: put the role's safe state on the bus.
    fn safe_state(&mut self, t: f64, out: &mut dyn FnMut(Frame));
    fn report(&self) -> RoleReport;
    /// The state changes so far (the shell logs new ones as they come, without copying).
    fn events(&self) -> &[String];
    /// The role's port saw the controller go bus-off (an error frame): the role reports itself
    /// degraded with the BUS_ERROR fault bit from now on. Its frames go on: on a real controller
    /// they cannot leave, and every receiver's timeout then brings its own safe reaction.
    fn on_bus_off(&mut self, _t: f64) {}
}

/// Adds the counts of several receivers.
pub fn sum_counts<'a>(it: impl IntoIterator<Item = &'a Watched>) -> e2e::Counts {
    let mut c = e2e::Counts::default();
    for w in it {
        c.merge(&w.counts());
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flagged_fault_holds_in_every_later_heartbeat() {
        let mut hb = Heartbeat::new(CCU_NODE).unwrap();
        let mut tx = frame::TxCounters::default();
        let msg = MessageDef::by_id(node_status_id(CCU_NODE)).unwrap();
        let read = |f: &Frame| frame::values(msg, f).unwrap();
        let v = read(&hb.frame(NodeState::Operational, 0, &mut tx));
        assert_eq!(
            (v[sig::node_status::STATE], v[sig::node_status::FAULT_BITS]),
            (1.0, 0.0)
        );
        hb.flag(fault_bits::BUS_ERROR);
        for _ in 0..3 {
            let v = read(&hb.frame(NodeState::Operational, fault_bits::E2E_ERRORS, &mut tx));
            assert_eq!(v[sig::node_status::STATE], NodeState::Degraded as u8 as f64);
            assert_eq!(
                v[sig::node_status::FAULT_BITS] as u16,
                fault_bits::BUS_ERROR | fault_bits::E2E_ERRORS
            );
        }
    }
}
