//! The node's roles as pure state machines over the wire: frames and ticks go in, frames and
//! events come out. The shell's tokio tasks only move frames and ticks between these and a bus;
//! [`lockstep`] drives them the same way with no runtime at all, for tests.
//!
//! **The driving contract.** Each tick k, a role is handed every frame that arrived since tick
//! k−1 ([`Role::on_frame`], in bus order), then the tick ([`Role::on_tick`]), which sends what
//! the role produced through `out`. On shutdown, [`Role::safe_state`] sends its safe state once.
//!
//! **Architecture invariant: `node` knows nothing of tokio, SocketCAN or wall-clock time.** Time
//! arrives as a [`Tick`]; each role calls the same core as `simulate` (the EBCU the very unit
//! step, `model::unit::step`).

pub mod canopen;
pub mod ccu;
pub mod config;
pub mod coupling;
pub mod driver;
pub mod ebcu;
pub mod event;
mod feedback;
pub mod formation;
pub mod handover;
pub mod heartbeat;
pub mod ids;
pub mod inauguration;
pub mod keys;
pub mod liveness;
pub mod lockstep;
pub mod monitor;
pub mod plan;
mod rail;
pub mod report;
pub mod role;
pub mod role_core;
pub mod scenario;
pub mod tcu;
pub mod vehicle;
pub mod watched;

pub use event::{Cause, Latch, RoleEvent};
pub use heartbeat::{Heartbeat, NodeState, fault_bits};
pub use role::{
    Intrusion, NodeConfig, NodeError, Received, Role, RoleCore, RoleId, RoleReport, Tick,
};
pub use watched::{Delivered, Link, Values, Watched, sum_counts};
