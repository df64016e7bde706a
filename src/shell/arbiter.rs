//! A seeded order of a tick's senders on the virtual bus (`--shuffle-senders`), part of the I/O
//! shell: the frames of one tick are held back and put on the bus, at the next tick's first
//! read, sender by sender in an order the seed draws, each sender's own frames in the order it
//! sent them, the same order at every port.
//!
//! **Why.** Which of two senders' frames comes first in a tick is the tasks' order on the
//! virtual bus, and an attacker's send time on a real one. A verdict must not depend on it
//! (ARCHITECTURE): with this, a test runs the same stop in other orders and compares.

use super::bus::Stamped;

/// splitmix64's finaliser: a sender's rank in a tick.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[derive(Debug)]
pub(super) struct Stage {
    seed: u64,
    tick_us: u64,
    /// The tick of the frames held, and the frames with their sender's rank.
    tick: u64,
    held: Vec<(u64, Stamped)>,
}

impl Stage {
    pub(super) fn new(seed: u64, tick_s: f64) -> Self {
        Self {
            seed,
            tick_us: crate::wire::us_of(tick_s).max(1),
            tick: 0,
            held: Vec::new(),
        }
    }

    /// The tick a frame's stamp is in (the nearest: a virtual frame is stamped at its tick).
    fn tick_of(&self, t_s: f64) -> u64 {
        (crate::wire::us_of(t_s) + self.tick_us / 2) / self.tick_us
    }

    /// Holds a frame; first gives the frames of an earlier tick, in their order, to `put`.
    pub(super) fn hold(&mut self, s: Stamped, put: impl FnMut(Stamped)) {
        let tick = self.tick_of(s.t_s);
        if tick != self.tick {
            self.release(put);
            self.tick = tick;
        }
        let z = self.seed ^ tick.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let rank = mix(z ^ (s.from as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93));
        self.held.push((rank, s));
    }

    /// Gives the frames held to `put` if their tick is before `now_s`'s (`None`: whatever it is).
    pub(super) fn release_before(&mut self, now_s: Option<f64>, put: impl FnMut(Stamped)) {
        if now_s.is_none_or(|t| self.tick < self.tick_of(t)) {
            self.release(put);
        }
    }

    fn release(&mut self, mut put: impl FnMut(Stamped)) {
        // A stable sort: each sender's frames keep their order.
        self.held.sort_by_key(|(rank, _)| *rank);
        for (_, s) in self.held.drain(..) {
            put(s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::frame::Frame;

    fn s(from: usize, t_s: f64, n: u8) -> Stamped {
        Stamped {
            t_s,
            frame: Frame::from_parts(0x100, &[n]).unwrap(),
            from,
        }
    }

    #[test]
    fn a_tick_goes_on_the_bus_later_in_a_drawn_order_of_senders_each_in_its_own_order() {
        let mut orders = std::collections::BTreeSet::new();
        for seed in 0..16 {
            let mut st = Stage::new(seed, 0.01);
            let mut out = Vec::new();
            for (from, n) in [(1, 0), (2, 1), (1, 2), (3, 3), (2, 4)] {
                st.hold(s(from, 0.01, n), |x| out.push(x));
            }
            st.release_before(Some(0.01), |x| out.push(x));
            assert!(out.is_empty(), "nothing of the tick being sent goes out");
            st.hold(s(1, 0.02, 9), |x| out.push(x));
            let got: Vec<(usize, u8)> = out.iter().map(|x| (x.from, x.frame.data[0])).collect();
            assert_eq!(got.len(), 5);
            for from in 1..=3 {
                let own: Vec<u8> = got.iter().filter(|g| g.0 == from).map(|g| g.1).collect();
                assert!(own.windows(2).all(|w| w[0] < w[1]), "{from}: {own:?}");
            }
            orders.insert(got);
            let mut rest = Vec::new();
            st.release_before(None, |x| rest.push(x.frame.data[0]));
            assert_eq!(rest, [9], "the end of a run takes what is held");
        }
        assert!(orders.len() > 2, "the seed draws the order: {orders:?}");
    }
}
