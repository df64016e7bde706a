//! SYNC as the tick (`--tick-source sync`): the tick index from the SYNC frames a node hears.
//! Pure: a SYNC's data in, the tick out.
//!
//! | SYNC | the tick |
//! | --- | --- |
//! | the first, counter c | tick c (every node that hears it agrees on the index) |
//! | counter one on (c + 1, 1 after the overflow) | the next tick |
//! | counter n on | n ticks on: the n − 1 lost are missed ticks, stepped over by the next |
//! | the same counter again (doubled) | none: ignored, counted |
//! | no counter (0 bytes, python-canopen's `sync.start`) | the next tick; a lost one is not seen |
//! | a counter of 0 or past the overflow, or 2+ bytes | none: malformed, counted |
//!
//! A late SYNC is a late tick: the roles catch up as on their own timers. No SYNC is no tick:
//! the rig owns the clock and may step the node one SYNC at a time.

/// The SYNC counter's overflow (0x1019): the counter runs 1..=240.
pub const OVERFLOW: u8 = 240;

/// What one SYNC did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SyncHeard {
    /// Tick `k`, `lost` SYNCs after the last one heard.
    Tick {
        k: u64,
        lost: u64,
    },
    /// The last SYNC again.
    Doubled,
    Malformed,
}

/// The tick index the SYNCs have counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SyncCount {
    k: u64,
    last: Option<u8>,
    pub doubled: u64,
    pub malformed: u64,
    pub lost: u64,
}

impl SyncCount {
    pub fn k(&self) -> u64 {
        self.k
    }

    pub fn on_sync(&mut self, data: &[u8]) -> SyncHeard {
        // The counter's distance from the last SYNC, in ticks.
        let gap = match (data, self.last) {
            ([], _) => 1,
            ([c], _) if *c == 0 || *c > OVERFLOW => return self.malformed(),
            ([c], None) => {
                self.last = Some(*c);
                self.k = u64::from(*c);
                return SyncHeard::Tick { k: self.k, lost: 0 };
            }
            ([c], Some(l)) => {
                let gap =
                    (u16::from(*c) + u16::from(OVERFLOW) - u16::from(l)) % u16::from(OVERFLOW);
                if gap == 0 {
                    self.doubled += 1;
                    return SyncHeard::Doubled;
                }
                self.last = Some(*c);
                u64::from(gap)
            }
            _ => return self.malformed(),
        };
        self.k += gap;
        self.lost += gap - 1;
        SyncHeard::Tick {
            k: self.k,
            lost: gap - 1,
        }
    }

    fn malformed(&mut self) -> SyncHeard {
        self.malformed += 1;
        SyncHeard::Malformed
    }

    /// The counter a producer puts in the SYNC of tick `k` (k ≥ 1).
    pub fn counter_of(k: u64) -> u8 {
        ((k.saturating_sub(1) % u64::from(OVERFLOW)) + 1) as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tick(k: u64, lost: u64) -> SyncHeard {
        SyncHeard::Tick { k, lost }
    }

    #[test]
    fn every_row_of_the_table() {
        let mut s = SyncCount::default();
        assert_eq!(s.on_sync(&[5]), tick(5, 0), "the first: its counter");
        assert_eq!(s.on_sync(&[6]), tick(6, 0));
        assert_eq!(s.on_sync(&[6]), SyncHeard::Doubled);
        assert_eq!(s.on_sync(&[9]), tick(9, 2), "two lost");
        assert_eq!(s.on_sync(&[]), tick(10, 0), "no counter: the next");
        assert_eq!(s.on_sync(&[0]), SyncHeard::Malformed);
        assert_eq!(s.on_sync(&[241]), SyncHeard::Malformed);
        assert_eq!(s.on_sync(&[1, 2]), SyncHeard::Malformed);
        assert_eq!((s.doubled, s.malformed, s.lost), (1, 3, 2));
    }

    #[test]
    fn the_index_runs_on_past_the_overflow_and_the_producers_counter_matches_it() {
        let mut s = SyncCount::default();
        for k in 1..=1000u64 {
            assert_eq!(s.on_sync(&[SyncCount::counter_of(k)]), tick(k, 0));
        }
        assert_eq!(SyncCount::counter_of(240), 240);
        assert_eq!(SyncCount::counter_of(241), 1);
        let mut s = SyncCount::default();
        s.on_sync(&[239]);
        assert_eq!(
            s.on_sync(&[2]),
            tick(242, 2),
            "239 → 2 across the overflow: 240, 1 lost"
        );
    }
}
