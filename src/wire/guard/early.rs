//! Frames judged by their time and their data: one that came before its place was due, and
//! one that confirms another only if that one fits between its neighbours.

use super::{Guard, Held, step};
use crate::wire::e2e::Class;
use crate::wire::{MessageDef, plausible};

impl Guard {
    /// A frame after one that came before its place was due. That one acts only when its
    /// successor comes in its own time and fits between; a frame in its time for the same
    /// place or an earlier one replaces it (a genuine sender is late, never early), and an
    /// early successor does not confirm it (a replayed recording a place or two ahead
    /// confirms only itself).
    pub(super) fn after_early(&mut self, msg: &MessageDef, p: Held, cand: Held) {
        let d = step(p.counter, cand.counter);
        if d == 0 && p.frame == cand.frame {
            return self.repeat_pending(p, cand);
        }
        if self.early(&cand) {
            self.pending = Some(p);
            self.remember(&cand);
            return self.reject(Class::Conflicting, cand.at);
        }
        if d == 1 && self.between(msg, &p, &cand) {
            return self.confirm(p, cand, 1);
        }
        self.drop_pending(p, cand, Class::Conflicting)
    }

    /// The waiting frame was not the sender's: it is counted as `class`, and `cand` is judged
    /// against the line as if it had not come.
    pub(super) fn drop_pending(&mut self, p: Held, cand: Held, class: Class) {
        self.pending_early = false;
        self.remember(&p);
        self.reject(class, p.at);
        self.in_sequence(cand)
    }

    /// Whether `cand` may follow `p` by its time: not before its place is due (the sender's
    /// schedule, which arrival jitter does not fool), or without a schedule yet, most of a
    /// cycle after `p`. The first frame of a line is confirmed by any successor not before
    /// it: on SocketCAN a receiver that woke late reads the sender's first frames in one
    /// batch, at one stamp.
    pub(super) fn in_time(&self, p: &Held, cand: &Held) -> bool {
        if self.schedule.armed() {
            !self.early(cand)
        } else if self.acted.is_none() {
            cand.at >= p.at
        } else {
            cand.at >= p.at + self.min_gap
        }
    }

    /// Whether a frame came more than half a cycle before its place after the last frame
    /// acted on was due.
    pub(super) fn early(&self, h: &Held) -> bool {
        self.acted
            .is_some_and(|a| self.schedule.early(step(a.counter, h.counter), h.at))
    }

    /// Whether the waiting frame lies between the last frame acted on and its successor
    /// ([`plausible::between`]): what closes the place a late sender left unsent.
    pub(super) fn between(&self, msg: &MessageDef, p: &Held, next: &Held) -> bool {
        self.acted.is_none_or(|a| {
            plausible::between(
                msg,
                a.frame.payload(),
                p.frame.payload(),
                next.frame.payload(),
            )
        })
    }
}
