//! What a role tells at the end of a run: its E2E counts, events, overruns, and the foreign
//! frames it saw.

use super::canopen::nmt::State;
use super::canopen::watch::WatchedNode;
use super::event::RoleEvent;
use super::role::RoleId;
use crate::wire::e2e;
use serde::Serialize;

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
    /// Ticks this role handled late, in the catch-up of a later tick.
    pub ticks_missed: u64,
    /// Of those, the ticks with no frame on the bus either: the whole host stalled.
    pub ticks_dead: u64,
    /// Runs of dead ticks.
    pub host_stalls: u64,
    /// The IDs it received foreign frames on: a MAC that fails, a stale or repeated freshness, or (the desk) a bad CRC or counter.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub intrusions: Vec<Intrusion>,
    /// Its CANopen node at the end of the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub canopen: Option<CanopenReport>,
}

/// A role's CANopen node at the end of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CanopenReport {
    pub node: u8,
    pub state: State,
    /// NMT commands that would have taken it out of operational while the train moved.
    pub nmt_refused: u64,
    /// The CCU: what it heard of the other nodes (unauthenticated, as heard).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub heard: Vec<WatchedNode>,
}

/// Foreign frames on one ID, as one receiver saw them: a babbler, an impostor, corruption.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Intrusion {
    pub id: u32,
    pub message: &'static str,
    pub frames: u64,
    /// Bus time of the first and the last, s.
    pub since_s: f64,
    pub last_s: f64,
}

impl RoleReport {
    pub fn new(role: RoleId, e2e: e2e::Counts, events: Vec<RoleEvent>) -> Self {
        Self {
            role,
            e2e,
            events,
            missing_at_end: Vec::new(),
            faulty_at_end: Vec::new(),
            ticks_missed: 0,
            ticks_dead: 0,
            host_stalls: 0,
            intrusions: Vec::new(),
            canopen: None,
        }
    }
}
