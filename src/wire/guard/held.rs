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

/// The forged frames delivered last, so that the genuine sender's copy of one, byte for byte,
/// that comes after its delivery still shows that what was acted on is what the sender sent.
///
/// **Why.** A recording replayed a tick ahead of the sender, while the two streams are the same
/// bytes, leads it: whether the sender's copy of a place comes before the recording's frame for
/// the next place or after it is the order of one tick's frames, which neither the host (the
/// tasks' order) nor the attacker (its send time) may decide.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Delivered {
    frames: [Option<(u8, Frame)>; 2],
    next: usize,
}

impl Delivered {
    /// `h` is delivered; remembered if it was forged.
    pub(super) fn note(&mut self, h: &Held) {
        if !h.forged {
            return;
        }
        if let Some(slot) = self.frames.get_mut(self.next % 2) {
            *slot = Some((h.counter, h.frame));
        }
        self.next = (self.next + 1) % 2;
    }

    /// Whether the genuine `cand` is a forged frame delivered, byte for byte: it is then
    /// forgotten, so that one copy accounts for one frame.
    pub(super) fn claim(&mut self, cand: &Held) -> bool {
        // Almost always empty: a forged frame is rarely delivered.
        if cand.forged || self.frames.iter().all(Option::is_none) {
            return false;
        }
        let same = |s: &Option<(u8, Frame)>| *s == Some((cand.counter, cand.frame));
        let Some(slot) = self.frames.iter_mut().find(|s| same(s)) else {
            return false;
        };
        *slot = None;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::super::Guard;
    use super::super::tests::{genuine, ubc};

    /// A recording a tick ahead of the sender, byte for byte the sender's stream: the recording
    /// starts a tick before the sender, and then each tick brings the recording's place c and
    /// the sender's place c - 1, in either order.
    #[test]
    fn a_recording_a_tick_ahead_is_the_sender_whichever_comes_first_in_a_tick() {
        for recording_first in [false, true] {
            let mut g = Guard::new(ubc().e2e_data_id.unwrap(), 1, 1);
            let mut delivered = Vec::new();
            for t in 0..45u64 {
                let place = |k: u64| genuine((k % 15) as u8, 1);
                let mut frames = vec![(place(t), true)];
                if t > 0 {
                    frames.push((place(t - 1), false));
                }
                if !recording_first {
                    frames.reverse();
                }
                for (f, forged) in &frames {
                    delivered.extend(g.on_frame(ubc(), f, *forged, t, true));
                }
                while let Some(h) = g.settle() {
                    delivered.push(h);
                }
            }
            assert_eq!(g.forged_acted(), 0, "recording first: {recording_first}");
            assert!(delivered.len() >= 40, "{} delivered", delivered.len());
            let counters: Vec<u8> = delivered.iter().map(|h| h.counter).collect();
            assert!(
                counters.windows(2).all(|w| (w[1] + 15 - w[0]) % 15 == 1),
                "one place after the other: {counters:?}"
            );
        }
    }
}
