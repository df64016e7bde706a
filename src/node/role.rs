//! What every role is: its identity, what it is built from, the trait the shell drives, and
//! the part every role shares (name, heartbeat, TX counters, events).

use super::event::{Cause, RoleEvent};
use super::heartbeat::{Heartbeat, fault_bits};
use crate::model::Model;
use crate::wire::e2e;
use crate::wire::frame::{Frame, TxCounters};
use serde::Serialize;
use std::fmt;
use std::sync::Arc;
use thiserror::Error;

/// The tick index: tick k is due k periods after the run's epoch (tick 1 is the first wake).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize)]
pub struct Tick(pub u64);

#[derive(Debug, Clone, PartialEq, Error)]
pub enum NodeError {
    #[error("the DBC has no {what}")]
    NoMessage { what: String },
    #[error("{what} {index} does not exist in consist {consist}")]
    NoSuchInstance {
        what: &'static str,
        index: usize,
        consist: String,
    },
}

/// A role of the node, by what it serves. Units and cars count from 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RoleId {
    Driver,
    Ccu,
    Ebcu(usize),
    Tcu(usize),
    Vehicle,
}

impl fmt::Display for RoleId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RoleId::Driver => f.write_str("driver"),
            RoleId::Ccu => f.write_str("CCU"),
            RoleId::Ebcu(u) => write!(f, "EBCU{u:02}"),
            RoleId::Tcu(c) => write!(f, "TCU{c:02}"),
            RoleId::Vehicle => f.write_str("vehicle"),
        }
    }
}

impl Serialize for RoleId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// The node's defaults, which `run` also offers as its options' defaults.
pub const DEFAULT_TIMEOUT_TICKS: u32 = 3;
/// Frames that may be lost in a row with the next one still acted on (AUTOSAR MaxDeltaCounter − 1).
pub const DEFAULT_MAX_LOST: u8 = 1;
/// Ticks from an EBCU's electric request to the feedback it blends with: request out at k,
/// TCU at k+1, feedback read at k+2.
pub const FEEDBACK_DELAY_TICKS: usize = 2;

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
    /// Ticks from an EBCU's electric request to the feedback it blends with.
    pub feedback_delay_ticks: usize,
}

impl NodeConfig {
    /// The node's defaults around a model, a tick and a starting speed.
    pub fn new(model: Arc<Model>, tick_s: f64, v0_kmh: f64) -> Self {
        Self {
            model,
            tick_s,
            v0_kmh,
            timeout_ticks: DEFAULT_TIMEOUT_TICKS,
            max_lost: DEFAULT_MAX_LOST,
            tcu_time_constant_s: 0.0,
            feedback_delay_ticks: FEEDBACK_DELAY_TICKS,
        }
    }

    /// Node time of tick `k`, s.
    pub fn t_of(&self, k: Tick) -> f64 {
        k.0 as f64 * self.tick_s
    }
}

/// A frame handed to a role: the tick it is handed at, and its time on the bus (sent, on the
/// virtual bus; received, on SocketCAN), s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    pub k: Tick,
    pub t_s: f64,
    pub frame: Frame,
}

/// What a role tells at the end of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoleReport {
    pub role: RoleId,
    pub e2e: e2e::Counts,
    /// State changes, with their tick: a lost command, an EB latch, a fault.
    pub events: Vec<RoleEvent>,
    /// CCU: the nodes whose heartbeat is missing at the end of the run.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub missing_at_end: Vec<RoleId>,
    /// CCU: the nodes that report FAULT at the end of the run.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faulty_at_end: Vec<RoleId>,
}

impl RoleReport {
    pub fn new(role: RoleId, e2e: e2e::Counts, events: Vec<RoleEvent>) -> Self {
        Self {
            role,
            e2e,
            events,
            missing_at_end: Vec::new(),
            faulty_at_end: Vec::new(),
        }
    }
}

/// The part every role shares: who it is, its heartbeat, its alive counters and its events.
#[derive(Debug, Clone)]
pub struct RoleCore {
    pub id: RoleId,
    pub tx: TxCounters,
    pub hb: Option<Heartbeat>,
    pub events: Vec<RoleEvent>,
    tick_s: f64,
}

impl RoleCore {
    /// A role that sends the heartbeat `hb` (none for the driver's desk).
    pub fn new(id: RoleId, hb: Option<Heartbeat>, tick_s: f64) -> Self {
        Self {
            id,
            tx: TxCounters::default(),
            hb,
            events: Vec::new(),
            tick_s,
        }
    }

    /// Node time of tick `k`, s.
    pub fn t_of(&self, k: Tick) -> f64 {
        k.0 as f64 * self.tick_s
    }

    /// Records a state change at tick `k`.
    pub fn event(&mut self, k: Tick, cause: Cause) {
        self.events.push(RoleEvent {
            k,
            t_s: self.t_of(k),
            role: self.id,
            cause,
        });
    }

    /// Sends the heartbeat if it is due at `t`.
    pub fn heartbeat(
        &mut self,
        t: f64,
        state: super::NodeState,
        faults: u16,
        out: &mut dyn FnMut(Frame),
    ) {
        if let Some(hb) = &mut self.hb {
            hb.tick(t, state, faults, &mut self.tx, out);
        }
    }

    /// The SAFE_STATE heartbeat, at once.
    pub fn safe_heartbeat(&mut self, faults: u16, out: &mut dyn FnMut(Frame)) {
        if let Some(hb) = &self.hb {
            out(hb.frame(super::NodeState::SafeState, faults, &mut self.tx));
        }
    }

    /// The reaction to a bus-off: hold BUS_ERROR (and so DEGRADED) in the heartbeat, and say when.
    pub fn bus_off(&mut self, k: Tick) {
        if let Some(hb) = &mut self.hb {
            hb.flag(fault_bits::BUS_ERROR);
        }
        self.event(k, Cause::BusOff);
    }
}

/// The `core`/`core_mut` pair of a role whose shared part is its field `core`.
macro_rules! role_core {
    () => {
        fn core(&self) -> &$crate::node::RoleCore {
            &self.core
        }
        fn core_mut(&mut self) -> &mut $crate::node::RoleCore {
            &mut self.core
        }
    };
}
pub(crate) use role_core;

/// A role: the pure logic of one node. The shell hands it, each tick, every frame that arrived
/// since the last (`on_frame`), then the tick (`on_tick`), and sends what it produced.
pub trait Role: Send {
    fn core(&self) -> &RoleCore;
    fn core_mut(&mut self) -> &mut RoleCore;
    /// A frame from the bus, before the tick it is handed at.
    fn on_frame(&mut self, rx: &Received);
    /// Tick `k`: the role's control step, sending its frames.
    fn on_tick(&mut self, k: Tick, out: &mut dyn FnMut(Frame));
    /// On shutdown: put the role's safe state on the bus.
    fn safe_state(&mut self, out: &mut dyn FnMut(Frame));
    /// Every receiver's E2E counts, added up.
    fn e2e(&self) -> e2e::Counts;

    fn id(&self) -> RoleId {
        self.core().id
    }
    /// The state changes so far (the shell logs new ones as they come, without copying).
    fn events(&self) -> &[RoleEvent] {
        &self.core().events
    }
    /// The role's port saw the controller go bus-off (an error frame): the role reports itself
    /// degraded with the BUS_ERROR fault bit from now on. Its frames go on: on a real controller
    /// they cannot leave, and every receiver's timeout then brings its own safe reaction.
    fn on_bus_off(&mut self, k: Tick) {
        self.core_mut().bus_off(k);
    }
    fn report(&self) -> RoleReport {
        RoleReport::new(self.id(), self.e2e(), self.events().to_vec())
    }
}
