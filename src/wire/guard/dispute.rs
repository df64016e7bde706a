//! Two frames for one place: the places they claimed stay closed for a while; and a second
//! copy of a frame, the sign of a second source on the ID.

use super::{DISPUTE_CYCLES, Guard, Held, RECENT};
use crate::wire::e2e::Class;

impl Guard {
    pub(super) fn remember(&mut self, h: &Held) {
        self.marked = true;
        if let Some(slot) = self.recent.get_mut(self.next_recent % RECENT) {
            *slot = Some((h.counter, h.at));
        }
        self.next_recent = (self.next_recent + 1) % RECENT;
    }

    pub(super) fn is_disputed(&self, counter: u8, at: u64) -> bool {
        self.disputed
            .get(usize::from(counter))
            .copied()
            .flatten()
            .is_some_and(|t| at < t.saturating_add(DISPUTE_CYCLES * self.cycle))
    }

    /// Neither of two frames for one place is acted on; both are remembered, so that the
    /// genuine one's successor brings the sequence back.
    pub(super) fn conflict(&mut self, a: &Held, b: &Held) {
        self.marked = true;
        for c in [a.counter, b.counter] {
            if let Some(d) = self.disputed.get_mut(usize::from(c)) {
                *d = Some(b.at);
            }
        }
        self.remember(a);
        self.remember(b);
        self.reject(Class::Conflicting, b.at)
    }

    /// A second copy of a frame: a sender's counter moves on with every frame, so a second
    /// source is on the ID (a repetition, or a recording of the sender's own frames). It is
    /// not counted as foreign (the copy may be the first to come), but the ID is contested:
    /// frames wait for their successor, and a twin undoes them.
    pub(super) fn second_source(&mut self, class: Class) {
        self.counts.add(class);
        self.calm = 0;
    }
}
