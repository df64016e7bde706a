//! A watched source: the E2E receiver of one message with the node's timeout rule.

use super::role::NodeConfig;
use crate::wire::frame::{self, Frame};
use crate::wire::{MessageDef, e2e};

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

/// Adds the counts of several receivers.
pub fn sum_counts<'a>(it: impl IntoIterator<Item = &'a Watched>) -> e2e::Counts {
    let mut c = e2e::Counts::default();
    for w in it {
        c.merge(&w.counts());
    }
    c
}
