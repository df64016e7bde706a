//! A babbling idiot: a node that sends seeded random data on one ID at a fixed rate (EN 50159's
//! insertion and masquerade, by a failed node rather than by an attacker). Pure: it gives the
//! frames and their times; the shell puts them on the bus.

use crate::wire::frame::Frame;

/// A babbler: its ID, length, rate and start (`config::grammar::babble` reads `--babble`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BabbleSpec {
    pub id: u32,
    /// Its DLC: the DBC's for a message of ours, 8 otherwise.
    pub dlc: u8,
    pub rate_hz: f64,
    pub from_s: f64,
}

/// The babbler's frames, in time order, forever.
#[derive(Debug, Clone)]
pub struct Babbler {
    spec: BabbleSpec,
    rng: fastrand::Rng,
    n: u64,
}

impl Babbler {
    pub fn new(spec: BabbleSpec, seed: u64) -> Self {
        Self {
            spec,
            rng: fastrand::Rng::with_seed(seed),
            n: 0,
        }
    }

    pub fn spec(&self) -> &BabbleSpec {
        &self.spec
    }

    /// The next frame and its node time, µs.
    pub fn next_frame(&mut self) -> (u64, Frame) {
        let t_s = self.spec.from_s + self.n as f64 / self.spec.rate_hz;
        self.n += 1;
        // Of its message's length and kind (an FD frame on an authenticated ID).
        let mut frame = Frame {
            id: self.spec.id,
            len: self.spec.dlc.min(64),
            fd: self.spec.dlc > 8,
            ..Frame::default()
        };
        let len = usize::from(frame.len);
        if let Some(d) = frame.data.get_mut(..len) {
            self.rng.fill(d);
        }
        ((t_s * 1e6).round() as u64, frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{MessageDef, sig};

    #[test]
    fn a_seed_gives_the_same_frames_at_the_rate() {
        let id = sig::vehicle_motion::FIRST_ID;
        let dlc = MessageDef::by_id(id).unwrap().dlc;
        let spec = BabbleSpec {
            id,
            dlc,
            rate_hz: 1000.0,
            from_s: 1.0,
        };
        let (mut a, mut b) = (Babbler::new(spec, 7), Babbler::new(spec, 7));
        let fa: Vec<_> = (0..100).map(|_| a.next_frame()).collect();
        let fb: Vec<_> = (0..100).map(|_| b.next_frame()).collect();
        assert_eq!(fa, fb);
        assert_eq!(fa[0].0, 1_000_000);
        assert_eq!(fa[99].0, 1_099_000);
        assert!(
            fa.iter().all(|(_, f)| f.len == 16 && f.fd),
            "VehicleMotion's FD length"
        );
        assert_ne!(fa[0].1, fa[1].1);
        let mut c = Babbler::new(spec, 8);
        assert_ne!(c.next_frame().1, fa[0].1);
    }
}
