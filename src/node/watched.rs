//! The receiver of one message: one state machine, judged in ticks.
//!
//! **A frame's check**, in order; the first that fails names it:
//! 1. *foreign* (the sender cannot have sent it; the state does not move, the frame is counted
//!    as an intrusion): not the message's length or kind; its MAC fails (`Unauthentic`); its
//!    freshness value is more than the window older than its stamp (`Stale`); or not newer
//!    than the last authentic frame's (`Replayed`: a copy);
//! 2. *the sender's, but wrong* (E2E, a fault of the sender): its CRC fails, it is implausible
//!    by the DBC, or its counter repeats or jumps further than `max_lost + 1` and the cycles
//!    its freshness says the sender skipped (a late sender skips the counters of the frames it
//!    did not send);
//! 3. *good*: authentic, fresh and in sequence.
//!
//! A message without a SecOC trailer (the desk's DriverCommand) skips the MAC and freshness
//! checks: E2E alone, which a copy passes (docs/wire.md#authentication).
//!
//! **The states** (AUTOSAR E2E's, with the timeout in the receiver's alive ticks):
//!
//! | state     | a good frame                        | a wrong frame | no data for the timeout |
//! |-----------|-------------------------------------|---------------|-------------------------|
//! | `NoData`  | `Init`, delivered                   | `Invalid`     | stays (not armed)       |
//! | `Init`    | `Valid`, delivered                  | `Invalid`     | `Lost`                  |
//! | `Valid`   | `Valid`, delivered                  | `Invalid`     | `Lost`                  |
//! | `Invalid` | `Valid` at the [`RECOVER`]th in a row, delivered; else `Invalid` | `Invalid` | `Lost` |
//! | `Lost`    | `Init`, delivered (any counter)     | `Lost`        | `Lost`                  |
//!
//! **Invariants:** a foreign frame changes neither the state nor what the role holds; only a
//! delivered frame is data, and the timeout counts from the last one (a busy line is no life);
//! the state depends only on the frames and the alive ticks, never on a clock.

use super::keys;
use super::liveness::Liveness;
use super::role::{NodeConfig, Received, Tick};
use crate::wire::secoc::{AuthError, Authenticator, Freshness};
use crate::wire::{MessageDef, codec, e2e, plausible};

/// Good frames in a row that bring an `Invalid` source back.
pub const RECOVER: u32 = 2;

/// The receiver's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Nothing from the sender yet: its timeout is not armed.
    NoData,
    /// One good frame, first or first after a loss: delivered, its counter the baseline.
    Init,
    Valid,
    /// The sender's frames fail E2E: not delivered until [`RECOVER`] good ones in a row.
    Invalid {
        good: u32,
    },
    /// No data for the timeout.
    Lost,
}

/// What a role makes of its source: waiting for it, fresh, or lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Link {
    Waiting,
    Fresh,
    Lost,
}

impl State {
    pub fn link(self) -> Link {
        match self {
            State::NoData => Link::Waiting,
            State::Lost => Link::Lost,
            _ => Link::Fresh,
        }
    }
}

/// A frame to act on: its values, and its stamp.
#[derive(Debug, Clone, Copy)]
pub struct Delivered {
    pub v: Values,
    pub at: Tick,
}

/// A delivered frame's signals, decoded as they are read: most handlers read one or two of a
/// message's (a TCU one of UnitBrakeCommand's seven).
#[derive(Debug, Clone, Copy)]
pub struct Values {
    word: u64,
    msg: &'static MessageDef,
}

impl Values {
    /// Signal `k`'s physical value (0 past the message's signals).
    pub fn at(&self, k: usize) -> f64 {
        self.msg
            .signals
            .get(k)
            .map_or(0.0, |s| codec::phys_in(self.word, s))
    }
}

/// The frames on an ID that its sender cannot have sent, and when (stamps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Foreign {
    pub frames: u64,
    pub first: Option<Tick>,
    pub last: Tick,
}

/// What one frame came to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FrameCheck {
    Foreign(e2e::Class),
    Wrong(e2e::Class),
    Good { lost: u8 },
}

#[derive(Debug, Clone)]
pub struct Watched {
    pub msg: &'static MessageDef,
    verifier: Option<Authenticator>,
    fresh: Freshness,
    window: u64,
    data_id: u16,
    max_lost: u8,
    /// The sender's cycle, ticks.
    cycle: u64,
    state: State,
    /// The last authentic frame's counter, freshness value and stamp.
    counter: Option<u8>,
    freshness: Option<u64>,
    counted_at: Option<Tick>,
    /// The stamp the timeout counts from: the last frame delivered, or the first frame.
    since: Option<Tick>,
    /// Silent for more than this many alive ticks: lost.
    timeout: u64,
    counts: e2e::Counts,
    foreign: Foreign,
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

    /// A new timeout: `timeout_ticks` of the message's cycles (a parameter written by SDO).
    pub fn retime(&mut self, timeout_ticks: u32) {
        self.timeout = u64::from(timeout_ticks).saturating_mul(self.cycle).max(1);
    }

    /// Ticks without a frame before the source counts as lost (its RPDO's deadline).
    pub fn deadline_ticks(&self) -> u64 {
        self.timeout
    }

    fn with_timeout(msg: &'static MessageDef, cfg: &NodeConfig, ticks: u64, cycle: u64) -> Self {
        Self {
            msg,
            verifier: keys::verifier(msg, &cfg.model, &cfg.auth),
            fresh: cfg.auth.fresh,
            window: cfg.auth.window,
            data_id: msg.e2e_data_id.unwrap_or(0),
            max_lost: cfg.max_lost,
            cycle: cycle.max(1),
            state: State::NoData,
            counter: None,
            freshness: None,
            counted_at: None,
            since: None,
            timeout: ticks.max(1),
            counts: e2e::Counts::default(),
            foreign: Foreign::default(),
        }
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// The frame's values if it is this source's and is delivered.
    #[inline]
    pub fn accept(&mut self, rx: &Received) -> Option<Delivered> {
        // A role offers each frame to its sources in turn: most are not this one's.
        if rx.frame.id != self.msg.id {
            return None;
        }
        let check = self.check(rx);
        let deliver = self.transition(check, rx.at);
        if !deliver {
            return None;
        }
        self.since = Some(self.since.map_or(rx.at, |s| s.max(rx.at)));
        Some(Delivered {
            v: Values {
                word: codec::word(rx.frame.payload()),
                msg: self.msg,
            },
            at: rx.at,
        })
    }

    fn check(&mut self, rx: &Received) -> FrameCheck {
        let f = &rx.frame;
        if !self.msg.fits(f) {
            return FrameCheck::Foreign(e2e::Class::Implausible);
        }
        // The ticks since the sender's last frame: by its freshness where it has one, by the
        // stamps on the desk's. Its counter skipped the cycles it did not send in them.
        let elapsed = match &mut self.verifier {
            Some(a) => match a.verify(self.msg, self.fresh, rx.at.0, self.window, f) {
                Err(AuthError::Stale) => return FrameCheck::Foreign(e2e::Class::Stale),
                Err(_) => return FrameCheck::Foreign(e2e::Class::Unauthentic),
                Ok(fv) if self.freshness.is_some_and(|l| fv <= l) => {
                    return FrameCheck::Foreign(e2e::Class::Repeated);
                }
                Ok(fv) => self.freshness.replace(fv).map_or(0, |l| fv - l),
            },
            None => self.counted_at.map_or(0, |l| rx.at.0.saturating_sub(l.0)),
        };
        let skipped = (elapsed / self.cycle).saturating_sub(1);
        let data = self.msg.data_of(f.payload());
        if self.msg.e2e_data_id.is_none() {
            return FrameCheck::Good { lost: 0 };
        }
        let (Some(&crc), Some(&b1)) = (data.first(), data.get(1)) else {
            return FrameCheck::Foreign(e2e::Class::CrcOrDataId);
        };
        let counter = b1 & 0x0F;
        if crc != e2e::crc(self.data_id, data) || counter >= e2e::COUNTER_MODULO {
            return self.wrong_or_foreign(e2e::Class::CrcOrDataId);
        }
        if plausible::check(self.msg, f.payload()).is_err() {
            return self.wrong_or_foreign(e2e::Class::Implausible);
        }
        // From no data or a loss, any counter starts the sequence again.
        let d = match self.counter {
            Some(last) if !matches!(self.state, State::NoData | State::Lost) => {
                (counter + e2e::COUNTER_MODULO - last) % e2e::COUNTER_MODULO
            }
            _ => 1,
        };
        let allowed = u64::from(self.max_lost) + skipped;
        let check = match d {
            // Fifteen cycles or more skipped: the counter has come round, any value is right.
            _ if skipped + 1 >= u64::from(e2e::COUNTER_MODULO) => FrameCheck::Good { lost: 0 },
            0 => self.wrong_or_foreign(e2e::Class::Repeated),
            d if u64::from(d - 1) <= allowed => FrameCheck::Good {
                lost: (u64::from(d - 1).saturating_sub(skipped)) as u8,
            },
            d => self.wrong_or_foreign(e2e::Class::OutOfSequence { lost: d - 1 }),
        };
        // Only the sender's frames move the baseline: an impostor on the desk's ID (no MAC)
        // must not drag it along.
        if !matches!(check, FrameCheck::Foreign(_)) {
            self.counter = Some(counter);
            self.counted_at = Some(rx.at);
        }
        check
    }

    /// A frame failing E2E is its sender's fault when it is authentic; without a MAC (the
    /// desk) anyone may have sent it, and it is foreign.
    fn wrong_or_foreign(&self, c: e2e::Class) -> FrameCheck {
        if self.verifier.is_some() {
            FrameCheck::Wrong(c)
        } else {
            FrameCheck::Foreign(c)
        }
    }

    /// The state table's row for one frame: whether it is delivered.
    fn transition(&mut self, check: FrameCheck, at: Tick) -> bool {
        let class = match check {
            FrameCheck::Foreign(c) | FrameCheck::Wrong(c) => c,
            FrameCheck::Good { lost: 0 } => e2e::Class::Ok,
            FrameCheck::Good { lost } => e2e::Class::OutOfSequence { lost },
        };
        self.counts.add(class);
        let (next, deliver) = match (check, self.state) {
            (FrameCheck::Foreign(_), s) => {
                self.foreign.frames += 1;
                self.foreign.first.get_or_insert(at);
                self.foreign.last = at;
                (s, false)
            }
            (FrameCheck::Wrong(_), State::Lost) => (State::Lost, false),
            (FrameCheck::Wrong(_), _) => (State::Invalid { good: 0 }, false),
            (FrameCheck::Good { .. }, State::NoData | State::Lost) => (State::Init, true),
            (FrameCheck::Good { .. }, State::Init | State::Valid) => (State::Valid, true),
            (FrameCheck::Good { .. }, State::Invalid { good }) if good + 1 >= RECOVER => {
                (State::Valid, true)
            }
            (FrameCheck::Good { .. }, State::Invalid { good }) => {
                (State::Invalid { good: good + 1 }, false)
            }
        };
        if !matches!(check, FrameCheck::Foreign(_)) {
            self.since.get_or_insert(at);
        }
        self.state = next;
        deliver
    }

    /// Judged once a tick, after the tick's frames: the timeout's column of the table.
    pub fn judge(&mut self, live: &Liveness) -> Link {
        if let Some(since) = self.since
            && self.state != State::Lost
            && live.since(since) > self.timeout
        {
            self.state = State::Lost;
            self.counts.timed_out += 1;
        }
        self.state.link()
    }

    /// The E2E counts, with the times this source was lost.
    pub fn counts(&self) -> e2e::Counts {
        self.counts
    }

    /// The frames on this ID that were not its sender's.
    pub fn foreign(&self) -> Foreign {
        self.foreign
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
