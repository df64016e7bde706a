//! A watched source: the E2E receiver of one message with the node's timeout rule, judged in
//! the receiver's alive ticks ([`Liveness`]).
//!
//! **The rule.** A source is lost when no valid frame of it has been stamped for more than N of
//! its cycles of alive ticks (N = `--timeout-ticks`; a cycle is a tick for the tick-driven
//! messages, the DBC's cycle time for the others). It is armed by its first valid frame.

use super::liveness::Liveness;
use super::role::{NodeConfig, Received, Tick};
use crate::wire::frame;
use crate::wire::guard::{Foreign, Guard, Held};
use crate::wire::{MessageDef, codec, e2e};

/// Whether a watched source is sending.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Link {
    /// Nothing valid received yet: the source has not started (its timeout is not armed).
    Waiting,
    Fresh,
    /// No valid frame for the timeout.
    Lost,
}

/// A frame to act on: its values, and the tick stamped on the frame that let it act (its own,
/// or while the ID is contested its successor's): a receiver on time acts on it at the next.
#[derive(Debug, Clone, Copy)]
pub struct Delivered {
    pub v: Values,
    pub at: Tick,
}

impl Delivered {
    /// `None` for a frame not of the message's length (or a message of more than 8 signals).
    fn of(msg: &'static MessageDef, f: &frame::Frame, at: Tick) -> Option<Self> {
        if !msg.fits(f) || msg.signals.len() > SLOTS {
            return None;
        }
        Some(Self {
            v: Values {
                word: codec::word(f.payload()),
                msg,
            },
            at,
        })
    }
}

/// The most signals a message of the node has.
const SLOTS: usize = 8;

/// A delivered frame's signals, decoded as they are read: most handlers read one or two of a
/// message's (a TCU one of UnitBrakeCommand's seven), and decoding them all was a twentieth of
/// a virtual stop.
#[derive(Debug, Clone, Copy)]
pub struct Values {
    word: u64,
    msg: &'static MessageDef,
}

impl Values {
    /// Signal `k`'s physical value (0 past the message's signals, as the decoded array was).
    pub fn at(&self, k: usize) -> f64 {
        self.msg
            .signals
            .get(k)
            .map_or(0.0, |s| codec::phys_in(self.word, s))
    }
}

#[derive(Debug, Clone)]
pub struct Watched {
    pub msg: &'static MessageDef,
    guard: Guard,
    /// The stamp of the last frame acted on, and of the one waiting for its successor.
    acted: Option<Tick>,
    waiting: Option<Tick>,
    /// The tick each place in the sequence was last taken into the line at, by counter: a
    /// frame delivered is stamped with the tick of the frame that let it act (`Held::by`).
    taken: [Tick; e2e::COUNTER_MODULO as usize],
    /// The stamp of the last frame delivered (its values reached the role); before the first,
    /// of the first sign of life.
    fed: Option<Tick>,
    /// Silent for more than this many alive ticks: lost.
    timeout: u64,
    /// The sender's cycle, ticks: a contested ID delivers a frame a cycle late.
    cycle: u64,
    lost: bool,
    timed_out: u64,
}

impl Watched {
    /// A message sent every tick: lost after more than `timeout_ticks` ticks without one.
    pub fn new(msg: &'static MessageDef, cfg: &NodeConfig) -> Self {
        Self::with_timeout(msg, cfg, u64::from(cfg.timeout_ticks), 1)
    }

    /// A message with a cycle of its own (the DBC's): lost after more than `timeout_ticks` of
    /// *its* cycles.
    pub fn per_cycle(msg: &'static MessageDef, cfg: &NodeConfig) -> Self {
        let cycle = cfg.cycle_ticks(msg.cycle_ms);
        Self::with_timeout(
            msg,
            cfg,
            u64::from(cfg.timeout_ticks).saturating_mul(cycle),
            cycle,
        )
    }

    fn with_timeout(msg: &'static MessageDef, cfg: &NodeConfig, ticks: u64, cycle: u64) -> Self {
        let cycle_us = cycle.saturating_mul(cfg.tick_us());
        Self {
            msg,
            guard: Guard::new(msg.e2e_data_id.unwrap_or(0), cfg.max_lost, cycle_us),
            acted: None,
            waiting: None,
            taken: [Tick(0); e2e::COUNTER_MODULO as usize],
            fed: None,
            timeout: ticks.max(1),
            cycle: cycle.max(1),
            lost: false,
            timed_out: 0,
        }
    }

    /// The frame to act on now, if this is this source's and the guard has one: a frame acted
    /// on is delivered at the end of its tick ([`Self::settle`]), or here when a later one
    /// ends its tick early (a receiver that fell behind reads several cycles at once). A
    /// frame taken into the line counts as a sign of life even while it waits.
    #[inline]
    pub fn accept(&mut self, rx: &Received) -> Option<Delivered> {
        // A role offers each frame to its sources in turn: most are not this one's.
        if rx.frame.id != self.msg.id {
            return None;
        }
        self.accept_own(rx)
    }

    fn accept_own(&mut self, rx: &Received) -> Option<Delivered> {
        let f = &rx.frame;
        if self.msg.e2e_data_id.is_none() {
            self.acted = Some(self.acted.map_or(rx.at, |l| l.max(rx.at)));
            self.fed = self.acted;
            return Delivered::of(self.msg, f, rx.at);
        }
        let (before, acts) = (self.guard.in_line(), self.guard.acts());
        let h = self.guard.on_frame(self.msg, f, rx.forged, rx.t_us, true);
        if self.guard.in_line() > before
            && let Some(c) = f.payload().get(1)
            && let Some(t) = self.taken.get_mut(usize::from(c & 0x0F))
        {
            *t = rx.at;
        }
        if self.guard.acts() > acts {
            self.acted = Some(self.acted.map_or(rx.at, |l| l.max(rx.at)));
        }
        if !self.guard.waiting() {
            self.waiting = None;
        } else if self.guard.in_line() > before {
            self.waiting = Some(rx.at);
        }
        if self.guard.in_line() > before {
            self.fed.get_or_insert(rx.at);
        }
        self.delivered(h?)
    }

    /// The end of the tick: the frames acted on in it, oldest first, but those a twin (another
    /// frame for the same place in the tick) undid. Called until `None`, once a tick, before the
    /// step.
    pub fn settle(&mut self) -> Option<Delivered> {
        while let Some(h) = self.guard.settle() {
            if let Some(d) = self.delivered(h) {
                return Some(d);
            }
        }
        None
    }

    fn delivered(&mut self, h: Held) -> Option<Delivered> {
        let at = self.taken.get(usize::from(h.by)).copied()?;
        self.fed = Some(self.fed.map_or(at, |l| l.max(at)));
        Delivered::of(self.msg, &h.frame, at)
    }

    /// The stamp of the sender's last sign of life: a frame acted on, or one that waits for
    /// its successor (a waiting frame that a conflict drops is no sign: a replayed stream that
    /// conflicts with the genuine one every cycle lets the source time out).
    fn last(&self) -> Option<Tick> {
        self.acted.max(self.waiting)
    }

    /// Judged once a tick, after the tick's frames.
    pub fn judge(&mut self, live: &Liveness) -> Link {
        let Some(last) = self.last() else {
            return Link::Waiting;
        };
        // Signs of life without data are no life: a replayed stream that keeps the line busy
        // (frames that wait, or act and are undone by a twin) must not hold the role on its
        // last values. (Data as new as the last sign of life is judged by the silence.)
        let stale = self
            .fed
            .is_some_and(|fed| fed < last && live.since(fed) > self.timeout + self.cycle);
        let silent = live.since(last) > self.timeout;
        // Only a silence asks a frame that comes back to show a counter moved on with it: a
        // line that stayed busy is judged as it is.
        self.guard.set_silent(silent);
        let lost = silent || stale;
        if lost && !self.lost {
            self.timed_out += 1;
        }
        self.lost = lost;
        if lost { Link::Lost } else { Link::Fresh }
    }

    /// The E2E counts, with the times this source was lost.
    pub fn counts(&self) -> e2e::Counts {
        let mut c = self.guard.counts();
        c.timed_out += self.timed_out;
        c
    }
}

impl Watched {
    /// The frames on this ID that were not its sender's (bad CRC, implausible, conflicting).
    pub fn foreign(&self) -> Foreign {
        self.guard.foreign()
    }
    /// Forged frames acted on (the bus's knowledge); must stay zero.
    pub fn forged_acted(&self) -> u64 {
        self.guard.forged_acted()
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

#[cfg(test)]
#[path = "tests/watched.rs"]
mod tests;
