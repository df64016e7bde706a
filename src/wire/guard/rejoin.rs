//! A sender back from a silence or restarted, and whether a counter moved on with the time.

use super::schedule::Schedule;
use super::{Guard, Held, RESYNC_QUIET_CYCLES, step};
use crate::wire::e2e::{COUNTER_MODULO, Class};

impl Guard {
    /// After a silence, a frame whose counter did not move on by as many cycles as its stamp
    /// is past the last frame acted on (± 1, mod 15) is a delayed one (EN 50159 delay): the
    /// genuine sender kept counting, and skips the counters of what it did not send. The
    /// price: a sender that restarted its counter is not taken back until it happens to fit
    /// (at most 15 cycles).
    fn stale(&self, cand: &Held) -> bool {
        match (self.silence, &self.acted) {
            (true, Some(a)) => !self.timely(a, cand),
            _ => false,
        }
    }

    /// A frame after a silence. One whose counter did not move on with the time is a delayed
    /// one, and is not remembered: a delayed stream must not re-synchronise on itself. One that
    /// did is half of a pair: the next in line, a cycle later, brings the sender back (a frame
    /// one cycle stale may fit the ± 1, and its successor in the same burst comes too soon).
    pub(super) fn rejoin(&mut self, cand: Held) {
        if self.stale(&cand) {
            self.counts.add(Class::OutOfSequence { lost: 0 });
            return;
        }
        self.silence = false;
        if self.resyncs(&cand) {
            self.rejoin = false;
            self.counts.add(Class::Ok);
            self.take(cand);
            return;
        }
        self.rejoin = true;
        self.counts.add(Class::OutOfSequence { lost: 0 });
        self.remember(&cand);
    }

    /// Whether `cand`'s counter moved on from `from`'s by as many cycles as their stamps are
    /// apart (± 1): a sender back from being late skips the counters of what it did not send.
    pub(super) fn timely(&self, from: &Held, cand: &Held) -> bool {
        if cand.at <= from.at {
            return false;
        }
        let e = ((cand.at - from.at + self.cycle / 2) / self.cycle) % u64::from(COUNTER_MODULO);
        let off = (i16::from(step(from.counter, cand.counter)) - e as i16).rem_euclid(15);
        off <= 1 || off >= 14
    }

    /// Two frames in a row, at later stamps, after a jump or a conflict: the sender restarted,
    /// lost many, or had an impostor on its place.
    pub(super) fn resyncs(&self, cand: &Held) -> bool {
        // Only a line that has gone quiet is given up: while the sender's line is alive, a
        // second sequence on its ID is an impostor's (a replayed recording), not a restart.
        let quiet = self
            .taken_at
            .is_none_or(|t| cand.at >= t + RESYNC_QUIET_CYCLES * self.cycle);
        quiet
            && self
                .recent
                .iter()
                .flatten()
                .any(|&(c, at)| step(c, cand.counter) == 1 && cand.at >= at + self.min_gap)
    }

    /// A new sequence: the sender restarted, on a phase of its own.
    pub(super) fn resync(&mut self, cand: Held) {
        self.counts.add(Class::Ok);
        self.schedule = Schedule::new(self.cycle);
        self.take(cand)
    }
}
