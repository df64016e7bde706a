//! Lateness on purpose: the ticks a role misses, as on a host that stalls (`--stall`) or one
//! that misses ticks at random (`--miss-ticks`). Pure: the shell's tap asks it, tick by tick.

use crate::node::{NodeConfig, RoleId, Tick};

/// A role (or every role: `who` is `None`) that misses its ticks for a while, as on a host that
/// stalls: `ROLE[:INDEX]@TIME[s]:MS` or `all@TIME[s]:MS`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StallSpec {
    pub who: Option<RoleId>,
    pub at_s: f64,
    pub ms: f64,
}

impl StallSpec {
    /// Whether this stall holds `role`.
    pub fn holds(&self, role: RoleId) -> bool {
        self.who.is_none_or(|w| w == role)
    }
}

/// Seeded lateness: each tick is missed with probability `p`, never more than `max_run` in a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jitter {
    pub p: f64,
    pub seed: u64,
    pub max_run: u32,
}

/// splitmix64: a tiny, well-known generator, enough to draw missed ticks reproducibly.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// When a role's task is late on purpose.
#[derive(Debug, Clone, Default)]
pub struct Lateness {
    /// Ticks missed: `[from, to)`.
    pub stalls: Vec<(Tick, Tick)>,
    pub jitter: Option<Jitter>,
    state: u64,
    run: u32,
}

impl Lateness {
    pub fn new(stalls: Vec<(Tick, Tick)>, jitter: Option<Jitter>, stream: u64) -> Self {
        let state = jitter.map_or(0, |j| j.seed ^ stream.wrapping_mul(0xD6E8_FEB8_6659_FD93));
        Self {
            stalls,
            jitter,
            state,
            run: 0,
        }
    }

    /// A role's: the stalls that hold it, and the seeded jitter (`miss_ticks`: probability,
    /// seed), each role's its own stream of it.
    pub fn of_role(
        cfg: &NodeConfig,
        role: RoleId,
        stream: u64,
        stalls: &[StallSpec],
        miss_ticks: Option<(f64, u64)>,
    ) -> Self {
        let stalls = (stalls.iter().filter(|s| s.holds(role)))
            .map(|s| (cfg.tick_at(s.at_s), cfg.tick_at(s.at_s + s.ms / 1000.0)))
            .collect();
        let jitter = miss_ticks.map(|(p, seed)| Jitter {
            p,
            seed,
            // Never as many in a row as the timeout: that would be a sender silent for N cycles.
            max_run: cfg.timeout_ticks.saturating_sub(1),
        });
        Self::new(stalls, jitter, stream)
    }

    /// Whether tick `k` is missed.
    pub fn misses(&mut self, k: Tick) -> bool {
        if self.stalls.iter().any(|(a, b)| k >= *a && k < *b) {
            return true;
        }
        let Some(j) = self.jitter else { return false };
        let draw = (splitmix(&mut self.state) >> 11) as f64 / (1u64 << 53) as f64;
        let miss = draw < j.p && self.run < j.max_run;
        self.run = if miss { self.run + 1 } else { 0 };
        miss
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stall_misses_its_window_and_jitter_never_more_than_its_run() {
        let mut l = Lateness::new(vec![(Tick(3), Tick(5))], None, 0);
        let missed: Vec<u64> = (0..8).filter(|&k| l.misses(Tick(k))).collect();
        assert_eq!(missed, [3, 4]);
        let j = Jitter {
            p: 0.5,
            seed: 7,
            max_run: 2,
        };
        let (mut a, mut b) = (
            Lateness::new(Vec::new(), Some(j), 1),
            Lateness::new(Vec::new(), Some(j), 1),
        );
        let da: Vec<bool> = (0..1000).map(|k| a.misses(Tick(k))).collect();
        let db: Vec<bool> = (0..1000).map(|k| b.misses(Tick(k))).collect();
        assert_eq!(da, db, "a seed gives the same ticks");
        assert!(
            da.windows(3).all(|w| !w.iter().all(|m| *m)),
            "at most 2 in a row"
        );
        let n = da.iter().filter(|m| **m).count();
        assert!(
            (300..=500).contains(&n),
            "{n} of 1000 missed at p = 0.5 capped at 2 in a row"
        );
        let stall = StallSpec {
            who: Some(RoleId::Ccu),
            at_s: 1.0,
            ms: 10.0,
        };
        assert!(stall.holds(RoleId::Ccu) && !stall.holds(RoleId::Vehicle));
    }
}
