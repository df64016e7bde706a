//! What a guard hands its caller, and what it tells of the foreign frames it saw.

use crate::wire::frame::Frame;

/// A frame the guard may act on, with what its caller said about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Held {
    pub counter: u8,
    pub frame: Frame,
    /// The bus's knowledge: this frame did not come from the message's genuine sender.
    pub forged: bool,
    /// The caller's stamp (a tick, or µs).
    pub at: u64,
    /// The counter of the frame on whose arrival it was acted on: itself, or while contested
    /// its successor. A receiver that catches up acts on it as of that frame's tick.
    pub by: u8,
}

/// The frames on this ID that were not the genuine sender's, as far as the guard can tell.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Foreign {
    pub frames: u64,
    pub first: Option<u64>,
    pub last: u64,
}
