//! When the genuine sender's frames can come: one a cycle, never before their time.
//!
//! A sender is late, never early: its frame for a place in the sequence leaves at that place's
//! tick or after it, and the receiver stamps it on arrival, later still. So the earliest stamp
//! seen for a place, carried on by whole cycles, bounds every later genuine frame from below.
//! A frame that comes more than half a cycle before its place is due is not the sender's on its
//! cadence: a recording replayed one or two places ahead, or a random frame that guessed the
//! counter. It is held and never acted on while its place's own frame may still come.

use super::super::e2e::COUNTER_MODULO;

#[derive(Debug, Clone, Copy)]
pub(super) struct Schedule {
    cycle: u64,
    /// The earliest stamp at which the place of the last frame acted on could have come.
    reference: Option<u64>,
    /// Frames acted on since the sequence began: the phase is judged only once it stands on
    /// [`ARMED_AFTER`] of them, because a receiver that stalled as the sender started stamps
    /// its first frames together and late.
    acted: u32,
}

/// Frames acted on before a frame is judged early.
pub const ARMED_AFTER: u32 = 8;

impl Schedule {
    pub(super) fn new(cycle: u64) -> Self {
        Self {
            cycle: cycle.max(1),
            reference: None,
            acted: 0,
        }
    }

    /// When the place `d` after the last frame acted on is due.
    fn due(&self, d: u8) -> Option<u64> {
        self.reference
            .map(|r| r.saturating_add(u64::from(d).saturating_mul(self.cycle)))
    }

    /// Whether a frame for the place `d` on, stamped `at`, came more than half a cycle before
    /// the sender could have sent it.
    pub(super) fn early(&self, d: u8, at: u64) -> bool {
        self.armed()
            && self
                .due(d)
                .is_some_and(|due| at.saturating_add(self.cycle / 2) < due)
    }

    /// Whether the phase stands on enough frames to judge one early.
    pub(super) fn armed(&self) -> bool {
        self.acted >= ARMED_AFTER
    }

    /// A frame `d` places on (`None`: a new sequence) is acted on at `at`. A frame that came
    /// before its place was due moves the phase earlier; one that came late leaves it, after
    /// counting the whole turns of the counter that a long gap hides.
    pub(super) fn on_act(&mut self, d: Option<u8>, at: u64) {
        let turn = u64::from(COUNTER_MODULO) * self.cycle;
        let ideal = match d.and_then(|d| self.due(d)) {
            Some(due) if at > due => due + (at - due + self.cycle / 2) / turn * turn,
            Some(due) => due,
            None => at,
        };
        self.reference = Some(ideal.min(at));
        self.acted = self.acted.saturating_add(1);
    }
}

#[cfg(test)]
mod tests {
    use super::super::Guard;
    use super::super::tests::{feed_at, genuine, ubc};
    use super::*;

    #[test]
    fn a_late_frame_keeps_the_phase_and_an_early_one_is_seen() {
        let mut s = Schedule::new(100);
        assert!(!s.early(1, 0), "no phase yet");
        for k in 0..ARMED_AFTER {
            s.on_act(Some(1), u64::from(k) * 100 + 300);
        }
        s.on_act(Some(1), 1_000);
        s.on_act(Some(1), 1_180); // 80 late: the next place is due at 1 200
        assert!(!s.early(1, 1_160), "40 before its time is jitter");
        assert!(
            s.early(1, 1_140),
            "60 before: not the sender on its cadence"
        );
        assert!(s.early(2, 1_200), "a replay one place ahead");
        s.on_act(Some(1), 1_190); // 10 early: the phase moves
        assert!(s.early(1, 1_239) && !s.early(1, 1_240));
    }

    #[test]
    fn a_long_gap_counts_the_turns_of_the_counter() {
        let mut s = Schedule::new(10);
        for k in 0..=ARMED_AFTER {
            s.on_act(Some(1), u64::from(k) * 10);
        }
        s.on_act(Some(1), 80);
        s.on_act(None, 0);
        // 3 places on by the counter, 33 cycles on by the time (two turns of 15), 4 late.
        s.on_act(Some(3), 334);
        assert!(!s.early(1, 340) && s.early(1, 334));
    }

    #[test]
    fn a_first_frame_that_came_late_does_not_make_the_sender_early_for_ever() {
        // A receiver that stalled as the sender started reads its first three frames at once,
        // 2.5 cycles late; the rest come on time. Every frame is acted on at once.
        let mut g = Guard::new(ubc().e2e_data_id.unwrap(), 1, 100);
        let (mut last_act, mut last_heard) = (0u64, 0u64);
        for i in 0..200u64 {
            let at = (i * 100).max(250);
            let before = g.in_line();
            if feed_at(&mut g, &genuine((i % 15) as u8, 10), false, at).is_some() {
                assert_eq!(last_act + u64::from(i > 0), i);
                last_act = i;
            }
            if g.in_line() > before {
                assert!(i - last_heard <= 1, "{i}: last heard {last_heard}");
                last_heard = i;
            }
        }
        assert_eq!(last_act, 199);
        assert_eq!(g.forged_acted(), 0);
    }
}
