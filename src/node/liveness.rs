//! How a receiver tells a silent sender from its own lateness, in whole ticks.
//!
//! A tick is *alive* for a role when there is evidence that the bus ran through it: the role's
//! own tick handled on time, or any frame stamped in it (by its sender's tick on the virtual bus,
//! by its arrival on SocketCAN). A source's silence is the number of alive ticks since its last
//! valid frame's stamp. So:
//! - a receiver that wakes late finds the frames that waited for it, stamped in the ticks it
//!   missed: its own stall never makes a source silent;
//! - a sender that stops while the receiver ticks on is silent one tick a tick, and lost once
//!   silent for more than N of its cycles;
//! - when the whole host stalled, nobody sent in the gap and the receiver missed those ticks:
//!   they are dead, not silent, and counted as an overrun.

use super::role::Tick;

/// The alive ticks of one role, as a running count over a window of recent ticks.
#[derive(Debug, Clone)]
pub struct Liveness {
    /// `cum[j % len]` = alive ticks up to and including tick j, for the last `len` ticks.
    cum: Vec<u64>,
    /// Ticks stamped by frames since the last tick handled (ring by tick, like `cum`).
    seen: Vec<bool>,
    last: Tick,
    /// Ticks the role missed with no frame on the bus in them: the host stalled.
    dead: u64,
    /// Ticks the role missed (late wakes), dead or not.
    missed: u64,
    /// Stalls: runs of dead ticks.
    stalls: u64,
}

/// What the tick just handled brought.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Passed {
    /// Ticks since the last one handled (1 when on time, 0 for a repeated tick).
    pub ticks: u64,
    /// Of those, the ones with no evidence of the bus at all (a host stall).
    pub dead: u64,
}

impl Liveness {
    /// A window of `window` ticks: at least the longest timeout a role judges, in ticks.
    pub fn new(window: usize) -> Self {
        let len = window.max(2);
        Self {
            cum: vec![0; len],
            seen: vec![false; len],
            last: Tick(0),
            dead: 0,
            missed: 0,
            stalls: 0,
        }
    }

    fn slot(&self, k: u64) -> usize {
        (k % self.cum.len() as u64) as usize
    }

    /// A frame stamped at tick `at` arrived (before the tick it is handed at).
    pub fn saw(&mut self, at: Tick) {
        // A stamp past the window's reach, or already counted, changes nothing.
        if at > self.last && at.0 - self.last.0 < self.cum.len() as u64 {
            let s = self.slot(at.0);
            if let Some(x) = self.seen.get_mut(s) {
                *x = true;
            }
        }
    }

    /// Tick `k` is handled: it is alive, and so is each missed tick a frame was stamped in.
    pub fn tick(&mut self, k: Tick) -> Passed {
        if k <= self.last {
            return Passed::default();
        }
        let ticks = k.0 - self.last.0;
        let mut run = 0;
        let mut dead = 0;
        let mut total = self.count(self.last);
        for j in self.last.0 + 1..=k.0 {
            let s = self.slot(j);
            let alive = j == k.0 || self.seen.get(s).copied().unwrap_or(false);
            if alive {
                total += 1;
                if run > 0 {
                    self.stalls += 1;
                    run = 0;
                }
            } else {
                dead += 1;
                run += 1;
            }
            if let Some(c) = self.cum.get_mut(s) {
                *c = total;
            }
            if let Some(x) = self.seen.get_mut(s) {
                *x = false;
            }
        }
        self.missed += ticks - 1;
        self.dead += dead;
        self.last = k;
        Passed { ticks, dead }
    }

    fn count(&self, k: Tick) -> u64 {
        self.cum.get(self.slot(k.0)).copied().unwrap_or(0)
    }

    /// Alive ticks after `since` up to the last tick handled; `u64::MAX` when `since` is older
    /// than the window (certainly longer than any timeout).
    pub fn since(&self, since: Tick) -> u64 {
        if since >= self.last {
            return 0;
        }
        if self.last.0 - since.0 >= self.cum.len() as u64 {
            return u64::MAX;
        }
        self.count(self.last) - self.count(since)
    }

    /// The role is powered on at tick `k` (a unit coupled later): the ticks before it were
    /// not its own to miss.
    pub fn power_on(&mut self, k: Tick) {
        self.last = Tick(k.0.saturating_sub(1)).max(self.last);
    }

    /// The last tick handled.
    pub fn last(&self) -> Tick {
        self.last
    }

    /// Ticks missed, ticks dead, and host stalls so far.
    pub fn overruns(&self) -> (u64, u64, u64) {
        (self.missed, self.dead, self.stalls)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_time_ticks_are_all_alive() {
        let mut l = Liveness::new(16);
        for k in 1..=40 {
            assert_eq!(l.tick(Tick(k)), Passed { ticks: 1, dead: 0 });
        }
        assert_eq!(l.since(Tick(37)), 3);
        assert_eq!(l.since(Tick(10)), u64::MAX, "older than the window");
        assert_eq!(
            l.tick(Tick(40)),
            Passed::default(),
            "a repeated tick does nothing"
        );
    }

    #[test]
    fn a_late_receiver_finds_the_bus_alive_in_the_ticks_it_missed() {
        let mut l = Liveness::new(16);
        l.tick(Tick(1));
        for j in 2..=9 {
            l.saw(Tick(j));
        }
        assert_eq!(l.tick(Tick(10)), Passed { ticks: 9, dead: 0 });
        assert_eq!(l.since(Tick(1)), 9);
        assert_eq!(l.overruns(), (8, 0, 0));
    }

    #[test]
    fn a_whole_host_stall_is_dead_time_not_silence() {
        let mut l = Liveness::new(16);
        l.tick(Tick(1));
        assert_eq!(l.tick(Tick(10)), Passed { ticks: 9, dead: 8 });
        assert_eq!(l.since(Tick(1)), 1, "only the tick handled now");
        assert_eq!(l.overruns(), (8, 8, 1));
    }
}
