//! A Monte-Carlo study of stopping distances: N stops, each with parameters drawn from the
//! `[montecarlo]` distributions, seeded so that draw i is the same whichever machine, shard or
//! thread runs it. A shard is a slice of the draws' indices; a report comes from the samples in
//! index order, so the merge of a study's shards is the single run's report, bit for bit.

use crate::config::ConfigError;
use crate::config::params::{Dist, MonteCarloParams, Params};
use crate::model::simulator;
use rayon::prelude::*;
use serde::Serialize;

/// What a study is: the parameter set, its distributions, the seed and the number of draws.
#[derive(Debug, Clone)]
pub struct Study {
    pub base: Params,
    pub seed: u64,
    pub n: u64,
}

/// One draw's parameters; those the study does not draw keep the set's values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Draw {
    pub tau_s: f64,
    pub t1_s: f64,
    pub t2_s: f64,
    pub curve_scale: f64,
    pub mass_scale: f64,
    /// `None`: the set's own adhesion (off unless it turns it on).
    pub mu: Option<f64>,
    pub gradient_permille: f64,
}

/// One stop of the study.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    pub i: u64,
    pub draw: Draw,
    pub stopped: bool,
    pub stop_distance_m: f64,
    pub stop_time_s: f64,
}

/// The stopping distances' statistics over the draws that stopped, and the worst stop with its
/// draw. A draw that ran to `t_max` has no stopping distance: it is counted in
/// `n - stopped`, and the first of them is named, but no statistic includes its distance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub n: u64,
    pub stopped: u64,
    /// The first draw (by index) that did not stop within `t_max`.
    pub first_not_stopped: Option<Sample>,
    pub mean_m: f64,
    pub sd_m: f64,
    pub p50_m: f64,
    pub p90_m: f64,
    pub p99_m: f64,
    pub p999_m: f64,
    pub worst: Sample,
}

/// The i-th of k slices of n draws: `[n·i/k, n·(i+1)/k)`.
pub fn shard(i: u64, k: u64, n: u64) -> std::ops::Range<u64> {
    let at = |j: u64| (u128::from(n) * u128::from(j) / u128::from(k.max(1))) as u64;
    at(i)..at(i + 1)
}

/// splitmix64: draw i's generator is seeded from (seed, i) alone.
pub(crate) fn mix(seed: u64, i: u64) -> u64 {
    let mut z = seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A value of `d`: a normal by Box–Muller, drawn again until within its bounds (after 64
/// tries, clamped: only a distribution whose bounds hold almost none of it gets there).
fn sample(d: &Dist, rng: &mut fastrand::Rng) -> f64 {
    match *d {
        Dist::Uniform { min, max } => min + (max - min) * rng.f64(),
        Dist::Normal { mean, sd, min, max } => {
            let mut x = mean;
            for _ in 0..64 {
                let (u1, u2) = (1.0 - rng.f64(), rng.f64());
                x = mean + sd * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                if (min..=max).contains(&x) {
                    return x;
                }
            }
            x.clamp(min, max)
        }
    }
}

/// The parameters a study may draw (`MonteCarloParams::named`): the dimensions of the space
/// the rare-event estimator walks in.
pub const DIMS: usize = 7;

/// The value of `d` at a standard normal `z`: its quantile at Φ(z) (a bounded normal's within
/// its bounds), so that z ~ N(0, 1) gives a value of `d`.
pub fn at_normal(d: &Dist, z: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    let n = Normal::standard();
    let u = n.cdf(z);
    match *d {
        Dist::Uniform { min, max } => (min + (max - min) * u).clamp(min, max),
        Dist::Normal { mean, sd, min, max } => {
            let (a, b) = (n.cdf((min - mean) / sd), n.cdf((max - mean) / sd));
            (mean + sd * n.inverse_cdf(a + u * (b - a))).clamp(min, max)
        }
    }
}

impl Study {
    /// Draw i, each parameter from its own stream so that adding a distribution to the study
    /// leaves the others' values as they were.
    pub fn draw(&self, i: u64) -> Draw {
        self.draw_with(&|k, d| {
            let mut rng = fastrand::Rng::with_seed(mix(mix(self.seed, i), k as u64 + 1));
            sample(d, &mut rng)
        })
    }

    /// The draw at the point `z` of the standard normal space (a coordinate a parameter).
    pub fn draw_at(&self, z: &[f64; DIMS]) -> Draw {
        self.draw_with(&|k, d| at_normal(d, z.get(k).copied().unwrap_or(0.0)))
    }

    /// Which of the `DIMS` parameters the study draws.
    pub fn drawn(&self) -> [bool; DIMS] {
        self.base.montecarlo.named().map(|(_, d)| d.is_some())
    }

    fn draw_with(&self, of: &dyn Fn(usize, &Dist) -> f64) -> Draw {
        let mc: &MonteCarloParams = &self.base.montecarlo;
        let p = &self.base;
        let named = mc.named();
        let value = |k: usize, given: f64| -> f64 {
            match named.get(k) {
                Some((_, Some(d))) => of(k, d),
                _ => given,
            }
        };
        Draw {
            tau_s: value(0, p.response.tau_s),
            t1_s: value(1, p.response.t1_s),
            t2_s: value(2, p.response.t2_s),
            curve_scale: value(3, 1.0),
            mass_scale: value(4, 1.0),
            mu: mc.mu.is_some().then(|| value(5, 0.0)),
            gradient_permille: value(6, p.resistance.gradient_permille),
        }
    }

    /// The parameter set of a draw.
    pub fn params(&self, d: &Draw) -> Params {
        let mut p = self.base.clone();
        p.response.tau_s = d.tau_s;
        p.response.t1_s = d.t1_s;
        p.response.t2_s = d.t2_s;
        p.curves.scale(d.curve_scale);
        p.mass.motor_t *= d.mass_scale;
        p.mass.trailer_t *= d.mass_scale;
        for o in &mut p.mass.overrides {
            o.mass_t *= d.mass_scale;
        }
        if let Some(mu) = d.mu {
            p.adhesion.enabled = true;
            p.adhesion.table = Some(crate::model::curves::Curve(vec![[0.0, mu]]));
            p.adhesion.curve = None;
        }
        if self.base.montecarlo.gradient_permille.is_some() {
            p.resistance.gradient_permille = d.gradient_permille;
            p.resistance.gradient_profile.clear();
        }
        p
    }

    /// The study's identity, for a merge to check that its shards belong together: FNV-1a
    /// over the parameter set (distributions included), the seed and the number of draws.
    pub fn fingerprint(&self) -> u64 {
        let text = serde_json::to_string(&self.base).unwrap_or_default();
        let mut h: u64 = 0xCBF2_9CE4_8422_2325;
        let bytes = text
            .bytes()
            .chain(self.seed.to_le_bytes())
            .chain(self.n.to_le_bytes());
        for b in bytes {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3);
        }
        h
    }

    /// Stop i.
    pub fn stop(&self, i: u64) -> Result<Sample, MonteCarloError> {
        self.stop_of(i, self.draw(i))
    }

    /// The stop of `draw`, numbered `i`.
    pub fn stop_of(&self, i: u64, draw: Draw) -> Result<Sample, MonteCarloError> {
        let model = self
            .params(&draw)
            .model()
            .map_err(|source| MonteCarloError::Draw { i, source })?;
        let o = simulator::run(&model, self.base.run.spec(), |_| {});
        Ok(Sample {
            i,
            draw,
            stopped: o.stopped,
            stop_distance_m: o.stop_distance_m,
            stop_time_s: o.stop_time_s,
        })
    }

    /// The stops of `range` on every core, in index order; `done` after each.
    pub fn run(
        &self,
        range: std::ops::Range<u64>,
        done: &(dyn Fn() + Sync),
    ) -> Result<Vec<Sample>, MonteCarloError> {
        range
            .into_par_iter()
            .map(|i| {
                let s = self.stop(i);
                done();
                s
            })
            .collect()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum MonteCarloError {
    #[error("draw {i}: {source}")]
    Draw { i: u64, source: ConfigError },
}

/// The nearest-rank q-quantile of sorted values.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len().max(1));
    sorted.get(rank - 1).copied().unwrap_or(f64::NAN)
}

/// The report of samples in index order (`None` when none stopped). The sums run in that
/// order, so the same samples give the same figures to the last bit however they were computed.
pub fn report(samples: &[Sample]) -> Option<Report> {
    let stops = || samples.iter().filter(|s| s.stopped);
    let worst = *stops().max_by(|a, b| a.stop_distance_m.total_cmp(&b.stop_distance_m))?;
    let n = stops().count() as f64;
    let mean = stops().map(|s| s.stop_distance_m).sum::<f64>() / n;
    let var = stops()
        .map(|s| (s.stop_distance_m - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0).max(1.0);
    let mut d: Vec<f64> = stops().map(|s| s.stop_distance_m).collect();
    d.sort_by(f64::total_cmp);
    Some(Report {
        n: samples.len() as u64,
        stopped: d.len() as u64,
        first_not_stopped: samples.iter().find(|s| !s.stopped).copied(),
        mean_m: mean,
        sd_m: var.sqrt(),
        p50_m: quantile(&d, 0.5),
        p90_m: quantile(&d, 0.9),
        p99_m: quantile(&d, 0.99),
        p999_m: quantile(&d, 0.999),
        worst,
    })
}
