//! The verdicts on a run: what a rig's test module asks of the bus. A scenario's expectations
//! (`config::expect`) are held against the frames that were on the bus and the roles' report.
//!
//! **Every verdict is measured, never assumed:** a check that finds nothing to measure (no frame
//! of its signal, no event to time from) fails and says so.

mod judge;

pub use crate::config::expect::{
    Check, ExpectError, Expectation, Moment, Reach, SignalValue, signal_by_name, value_of,
};
pub use judge::{Evidence, judge, watched_ids};
use serde::Serialize;

/// One expectation's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    pub name: String,
    pub pass: bool,
    pub expected: String,
    pub measured: String,
}

#[cfg(test)]
mod tests;
