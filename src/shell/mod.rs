//! The I/O shell of the node: bus ports (the in-process virtual bus, SocketCAN), the tick clocks
//! (real timerfd, virtual paused tokio time), one tokio task a role, the captures (candump, ASC, BLF), and the
//! orchestration of a run.
//!
//! **Architecture invariant: the shell moves frames and time, nothing else.** Every decision is
//! the roles' (`node`); a task only hands its role the frames that arrived and the tick.

mod arbiter;
pub mod atomic;
mod auth;
pub mod bus;
pub mod capture;
pub mod clock;
mod hub;
pub mod inject;
mod instruments;
mod latency;
pub mod log;

mod process;
mod realtime;
pub mod report;
pub mod run;
mod shared;
pub mod shutdown;
mod socket;
pub(crate) mod sync;
pub mod tap;
pub mod task;
mod ticks;
mod watching;
