//! A frame acted on is delivered at the end of its tick, and a twin undoes it.
//!
//! **Why.** A recording replayed in phase with the sender (the same counter in the same tick),
//! or one place ahead of it, gives a place two authentic frames in one tick. Delivered on
//! arrival, whichever came first steered the receiver, and half the time that was the
//! recording's. Delivered at the end of the tick, the two meet as a conflict and neither is
//! delivered. The genuine stream pays no latency: the receiver's step comes after the tick's
//! frames anyway.

use super::schedule::Schedule;
use super::{COUNTER_MODULO, Guard, Held, RECENT, step};
use crate::wire::e2e::Class;

/// A frame acted on, and the line as it was before it (restored if a twin undoes it).
#[derive(Debug, Clone, Copy)]
pub(super) struct Settling {
    pub(super) held: Held,
    pub(super) acted: Option<Held>,
    pub(super) schedule: Schedule,
}

/// Frames acted on in a tick a receiver handles: a receiver that stalled reads several ticks'
/// frames in one batch, and a recording's frame for a place may come before the sender's.
const QUEUE: usize = 8;

/// The frames acted on and not yet delivered, oldest first: a ring, so that taking the oldest
/// moves nothing (it is done for every frame every receiver acts on).
#[derive(Debug, Clone, Default)]
pub(super) struct Queue {
    items: [Option<Settling>; QUEUE],
    head: usize,
    len: usize,
}

impl Queue {
    fn slot(&self, i: usize) -> usize {
        (self.head + i) % QUEUE
    }

    /// Adds the newest; gives the oldest if the queue was full.
    pub(super) fn push(&mut self, s: Settling) -> Option<Settling> {
        let out = if self.len == QUEUE { self.pop() } else { None };
        let at = self.slot(self.len);
        if let Some(slot) = self.items.get_mut(at) {
            *slot = Some(s);
            self.len += 1;
        }
        out
    }

    /// Takes the oldest.
    fn pop(&mut self) -> Option<Settling> {
        if self.len == 0 {
            return None;
        }
        let first = self.items.get_mut(self.head)?.take();
        self.head = (self.head + 1) % QUEUE;
        self.len -= 1;
        first
    }

    /// The i-th oldest.
    fn get_mut(&mut self, i: usize) -> Option<&mut Settling> {
        let at = self.slot(i);
        self.items.get_mut(at)?.as_mut()
    }

    fn position(&self, counter: u8) -> Option<usize> {
        (0..self.len).position(|i| {
            self.items
                .get(self.slot(i))
                .is_some_and(|s| s.is_some_and(|s| s.held.counter == counter))
        })
    }

    /// Takes the i-th oldest and every newer one, oldest first.
    fn split_off(&mut self, i: usize, mut each: impl FnMut(Settling)) {
        for j in i..self.len {
            let at = self.slot(j);
            if let Some(l) = self.items.get_mut(at).and_then(Option::take) {
                each(l);
            }
        }
        self.len = self.len.min(i);
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl Guard {
    /// Acts on `h`: the line moves on to it now, and it is delivered at the end of its tick,
    /// unless a twin undoes it first ([`settle`]). A receiver that fell behind further than
    /// the queue holds is handed the oldest now.
    pub(super) fn act(&mut self, h: Held) {
        let before = Settling {
            held: h,
            acted: self.acted,
            schedule: self.schedule,
        };
        self.acts += 1;
        if let Some(s) = self.settling.push(before) {
            self.delivered.note(&s.held);
            self.ready = Some(s.held);
        }
        // The line is established again: what was remembered before it is stale.
        if self.marked {
            self.recent = [None; RECENT];
            self.disputed = [None; COUNTER_MODULO as usize];
            self.marked = false;
        }
        self.pending_early = false;
        self.schedule
            .on_act(self.acted.map(|a| step(a.counter, h.counter)), h.at);
        if h.forged {
            self.forged_acted += 1;
        }
        self.acted = Some(h);
    }

    /// The end of the tick in which the caller's frames came: the oldest frame acted on that
    /// no twin undid, to act on now. Call it until it gives `None`, once a tick, after the
    /// tick's frames and before the step that uses them.
    pub fn settle(&mut self) -> Option<Held> {
        let h = self.settling.pop()?.held;
        self.delivered.note(&h);
        Some(h)
    }

    /// Whether a frame acted on waits for the end of its tick.
    pub fn settling(&self) -> bool {
        !self.settling.is_empty()
    }

    /// Whether `cand` is for the place of a frame still settling: the same frame again (a
    /// repeat), or other data (a twin: one of the two is not the sender's, so neither is
    /// delivered, nor any frame acted on after it, whose places are disputed too; the line
    /// goes back to where it was before it).
    pub(super) fn twin(&mut self, cand: &Held) -> bool {
        let Some(i) = self.settling.position(cand.counter) else {
            return false;
        };
        let newest = i + 1 == self.settling.len;
        let Some(s) = self.settling.get_mut(i) else {
            return false;
        };
        if s.held.frame == cand.frame {
            // The sender's own frame, byte for byte, after a copy: what is delivered is what
            // the sender sent.
            if s.held.forged && !cand.forged {
                self.forged_acted = self.forged_acted.saturating_sub(1);
                s.held.forged = false;
                if newest {
                    self.acted = Some(s.held);
                }
            }
            self.second_source(Class::Repeated);
            return true;
        }
        let first = *s;
        let (forged_acted, disputed) = (&mut self.forged_acted, &mut self.disputed);
        self.settling.split_off(i, |l| {
            *forged_acted = forged_acted.saturating_sub(u64::from(l.held.forged));
            if let Some(d) = disputed.get_mut(usize::from(l.held.counter)) {
                *d = Some(cand.at);
            }
        });
        self.acted = first.acted;
        self.schedule = first.schedule;
        self.conflict(&first.held, cand);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{genuine, started, ubc};
    use crate::wire::frame::Frame;
    use crate::wire::guard::Guard;

    fn tick(g: &mut Guard, frames: &[(Frame, bool)], at: u64) -> Vec<(u8, bool)> {
        let mut out: Vec<_> = frames
            .iter()
            .filter_map(|(f, forged)| g.on_frame(ubc(), f, *forged, at, true))
            .collect();
        out.extend(std::iter::from_fn(|| g.settle()));
        out.iter().map(|h| (h.counter, h.forged)).collect()
    }

    #[test]
    fn twins_in_one_tick_are_neither_delivered_whichever_comes_first() {
        for forged_first in [false, true] {
            let mut g = started(2, 102);
            let mut frames = [(genuine(3, 1), false), (genuine(3, 9), true)];
            if forged_first {
                frames.reverse();
            }
            assert_eq!(
                tick(&mut g, &frames, 103),
                [],
                "forged first: {forged_first}"
            );
            assert_eq!(g.forged_acted(), 0);
            assert_eq!(g.counts().conflicting, 1);
            // The line is where it was: the sender's next frame follows its last one.
            assert_eq!(g.last_acted().map(|f| f.data[1] & 15), Some(2));
        }
    }

    #[test]
    fn a_copy_first_and_the_sender_after_it_in_one_tick_is_the_sender() {
        let mut g = started(2, 102);
        let f = genuine(3, 1);
        assert_eq!(tick(&mut g, &[(f, true), (f, false)], 103), [(3, false)]);
        assert_eq!(g.forged_acted(), 0);
    }

    /// A recording one place ahead of the sender that took the line while the ID was
    /// contested: its frame confirmed by its own successor is undone by the sender's frame for
    /// the same place, in the tick of the confirmation.
    #[test]
    fn a_confirmation_is_undone_by_a_twin_in_its_tick() {
        let mut g = started(2, 102);
        let mut bad = genuine(3, 1);
        bad.data[0] ^= 1;
        assert_eq!(tick(&mut g, &[(bad, true), (genuine(3, 5), true)], 103), []);
        assert!(g.contested());
        // The recording's 4 confirms its 3; the sender's 3 comes in the same tick.
        let frames = [(genuine(4, 5), true), (genuine(3, 2), false)];
        assert_eq!(tick(&mut g, &frames, 104), []);
        assert_eq!(g.forged_acted(), 0);
    }

    /// A receiver that stalled reads three ticks in one batch, a recording's frames for them
    /// first (its sender did not stall) or last: a twin undoes its frame and every frame acted
    /// on after it, and their places stay closed.
    #[test]
    fn a_batch_of_ticks_after_a_stall_delivers_nothing_of_two_streams() {
        for forged_first in [true, false] {
            let mut g = started(2, 102);
            let mut frames: Vec<(u64, Frame, bool)> = Vec::new();
            for (c, at) in [(3, 103), (4, 104), (5, 105)] {
                frames.push((at, genuine(c, 9), true));
            }
            for (c, at) in [(3, 103), (4, 104), (5, 105)] {
                frames.push((at, genuine(c, 1), false));
            }
            if !forged_first {
                frames.rotate_left(3);
            }
            let mut out: Vec<_> = frames
                .iter()
                .filter_map(|(at, f, forged)| g.on_frame(ubc(), f, *forged, *at, true))
                .collect();
            out.extend(std::iter::from_fn(|| g.settle()));
            assert!(out.is_empty(), "forged first {forged_first}: {out:?}");
            assert_eq!(g.forged_acted(), 0);
        }
    }
}
