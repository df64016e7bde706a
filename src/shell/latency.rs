//! Wake latencies of a run's ticks: a fixed histogram, so that recording never allocates.

/// Wake latencies in µs: a fixed histogram, so recording never allocates.
#[derive(Debug, Clone)]
pub struct LatencyStats {
    buckets: Vec<u64>,
    /// Buckets below this may hold wakes; none above. Merging and reading stop here: the
    /// histogram is 160 kB a task, and reading its untouched pages mapped each of them, 350
    /// page faults a run that mostly woke at 0 µs (the virtual clock).
    used: usize,
    pub count: u64,
    pub max_us: f64,
    /// Ticks missed: expired while the task was late, and handled in the catch-up of a later one.
    pub missed: u64,
    /// Ticks woken later than half a period.
    pub late: u64,
    /// Wakes later than a whole period, which found the next tick due too: what cyclictest
    /// counts as a wake later than one period (it skips the periods it slept through, as the
    /// timer's expiration count does here), whereas `missed` counts every tick skipped.
    pub past_period: u64,
}

const BUCKETS: usize = 20_001;

impl Default for LatencyStats {
    fn default() -> Self {
        Self {
            buckets: vec![0; BUCKETS],
            used: 0,
            count: 0,
            max_us: 0.0,
            missed: 0,
            late: 0,
            past_period: 0,
        }
    }
}

impl LatencyStats {
    fn in_use(&self) -> &[u64] {
        self.buckets.get(..self.used).unwrap_or(&self.buckets)
    }

    pub fn record(&mut self, us: f64) {
        let i = (us.max(0.0) as usize).min(BUCKETS - 1);
        if let Some(b) = self.buckets.get_mut(i) {
            *b += 1;
            self.used = self.used.max(i + 1);
        }
        self.count += 1;
        self.max_us = self.max_us.max(us);
    }

    pub fn merge(&mut self, o: &LatencyStats) {
        let theirs = o.buckets.get(..o.used).unwrap_or(&o.buckets);
        for (a, b) in self.buckets.iter_mut().zip(theirs) {
            *a += b;
        }
        self.used = self.used.max(o.used);
        self.count += o.count;
        self.max_us = self.max_us.max(o.max_us);
        self.missed += o.missed;
        self.late += o.late;
        self.past_period += o.past_period;
    }

    /// The histogram's non-empty buckets: (µs, wakes).
    pub fn sparse(&self) -> Vec<(usize, u64)> {
        self.in_use()
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(us, c)| (us, *c))
            .collect()
    }

    /// The q-quantile (0..1), µs, to the µs bucket (the last bucket is ≥ 20 ms).
    pub fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let target = (q * self.count as f64).ceil().max(1.0) as u64;
        let mut acc = 0;
        for (i, b) in self.in_use().iter().enumerate() {
            acc += b;
            if acc >= target {
                return i as f64;
            }
        }
        self.max_us
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_and_merge() {
        let mut a = LatencyStats::default();
        for us in 1..=100 {
            a.record(f64::from(us));
        }
        assert_eq!(
            (a.quantile(0.5), a.quantile(0.99), a.max_us),
            (50.0, 99.0, 100.0)
        );
        let mut b = LatencyStats::default();
        b.record(30_000.0);
        b.missed = 2;
        a.merge(&b);
        assert_eq!((a.count, a.missed, a.max_us), (101, 2, 30_000.0));
        assert_eq!(
            a.quantile(1.0),
            (BUCKETS - 1) as f64,
            "the last bucket holds ≥ 20 ms"
        );
    }
}
