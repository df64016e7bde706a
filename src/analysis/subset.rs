//! Rare exceedances without brute force: subset simulation (Au & Beck 2001, "Estimation of
//! small failure probabilities in high dimensions by subset simulation"). The study's drawn
//! parameters are the quantiles of independent standard normals (`montecarlo::at_normal`), and
//! P(stop > D) is a product of conditional probabilities p0 of nested events {stop > b_j}, each
//! level's samples grown from the last level's longest p0·N stops by Markov chains (the
//! component-wise Metropolis sampler of the paper, unit spread). A run is seeded and its chains
//! are each seeded from (seed, run, level, chain), so it is the same on any number of threads;
//! runs are independent, which is what shards (`--runs`, `--shard`).
//!
//! Its c.o.v. is the paper's: δ² = Σ_j (1 − p_j)/(p_j N)·(1 + γ_j), γ_j from the correlation
//! of the indicator along the chains (eqs 27-29), the levels taken as independent (so δ is a
//! lower bound). The interval is lognormal with that c.o.v.; several runs give one from their
//! own spread instead (`combine`).

use super::montecarlo::{DIMS, MonteCarloError, Sample, Study, mix};

#[cfg(test)]
mod tests;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How a run goes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Stops per level (N).
    pub per_level: usize,
    /// The conditional probability of each level (p0).
    pub p0: f64,
    /// Levels at most, the first included.
    pub max_levels: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            per_level: 2000,
            p0: 0.1,
            max_levels: 12,
        }
    }
}

/// One level: the threshold its longest p0·N stops pass, and its share of the c.o.v.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Level {
    pub threshold_m: f64,
    pub cov: f64,
    pub stops: u64,
}

/// P(stop > limit) by one run, or by several combined.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub limit_m: f64,
    pub p: f64,
    /// Its coefficient of variation (one run: the paper's δ; runs combined: their spread's).
    pub cov: f64,
    /// The 95 % interval.
    pub lo: f64,
    pub hi: f64,
}

/// One run of subset simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    pub run: u64,
    pub stops: u64,
    pub levels: Vec<Level>,
    pub estimates: Vec<Estimate>,
}

/// A level's samples, chain by chain (a chain's states in order).
struct Population {
    z: Vec<[f64; DIMS]>,
    g: Vec<f64>,
    /// Each chain's length; level 0 is N chains of one.
    chains: Vec<usize>,
}

/// The performance: the stopping distance, infinite for a draw that did not stop.
fn g_of(s: &Sample) -> f64 {
    if s.stopped {
        s.stop_distance_m
    } else {
        f64::INFINITY
    }
}

/// A standard normal by Box–Muller.
fn normal(rng: &mut fastrand::Rng) -> f64 {
    let (u1, u2) = (1.0 - rng.f64(), rng.f64());
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// What a run evaluates: the performance of a point of the standard normal space (the stop
/// of the study's draw there), and which of its dimensions are drawn.
pub struct Performance<'a> {
    pub g: &'a (dyn Fn(&[f64; DIMS]) -> Result<f64, MonteCarloError> + Sync),
    pub drawn: [bool; DIMS],
}

/// γ of the indicator {g > b} along the chains (Au & Beck eqs 27-29).
fn gamma(pop: &Population, b: f64, p: f64) -> f64 {
    let n = pop.g.len() as f64;
    let longest = pop.chains.iter().copied().max().unwrap_or(1);
    let r0 = p * (1.0 - p);
    if longest < 2 || r0 <= 0.0 {
        return 0.0;
    }
    let mut gamma = 0.0;
    for k in 1..longest {
        let (mut sum, mut pairs, mut at) = (0.0, 0usize, 0usize);
        for &len in &pop.chains {
            let chain = pop.g.get(at..at + len).unwrap_or(&[]);
            for w in chain.windows(k + 1) {
                let (a, c) = (w.first().copied(), w.last().copied());
                sum += f64::from(u8::from(a > Some(b) && c > Some(b)));
                pairs += 1;
            }
            at += len;
        }
        let rk = sum / pairs.max(1) as f64 - p * p;
        gamma += 2.0 * (1.0 - k as f64 * pop.chains.len() as f64 / n) * rk / r0;
    }
    gamma.max(0.0)
}

/// A point of the standard-normal space and its stop distance.
type State = ([f64; DIMS], f64);
/// A chain's states and the stops it ran.
type Chain = (Vec<State>, u64);

/// One chain of `len` states from `seed`, each state's stop past `b` (modified Metropolis).
fn chain(
    perf: &Performance,
    start: State,
    b: f64,
    len: usize,
    rng_seed: u64,
) -> Result<Chain, MonteCarloError> {
    let mut rng = fastrand::Rng::with_seed(rng_seed);
    let mut states = Vec::with_capacity(len);
    let (mut x, mut gx) = start;
    let mut stops = 0;
    states.push((x, gx));
    for _ in 1..len {
        let mut cand = x;
        for k in (0..DIMS).filter(|k| perf.drawn.get(*k) == Some(&true)) {
            let xi = x[k] + normal(&mut rng);
            let ratio = (-(xi * xi - x[k] * x[k]) / 2.0).exp();
            if rng.f64() < ratio.min(1.0) {
                cand[k] = xi;
            }
        }
        if cand != x {
            let gc = (perf.g)(&cand)?;
            stops += 1;
            if gc > b {
                (x, gx) = (cand, gc);
            }
        }
        states.push((x, gx));
    }
    Ok((states, stops))
}

/// The estimate of P(g > limit) at a level whose probability so far is `p_before` and whose
/// c.o.v.² so far is `cov2`.
fn estimate(pop: &Population, limit_m: f64, p_before: f64, cov2: f64) -> Estimate {
    let n = pop.g.len() as f64;
    let pl = pop.g.iter().filter(|g| **g > limit_m).count() as f64 / n;
    let cov2 = cov2 + (1.0 - pl) / (pl * n) * (1.0 + gamma(pop, limit_m, pl));
    let p = p_before * pl;
    lognormal(limit_m, p, cov2.sqrt(), 1.96)
}

/// The 95 % interval of an estimate of c.o.v. `cov`, lognormal, at the quantile `q` (1.96).
fn lognormal(limit_m: f64, p: f64, cov: f64, q: f64) -> Estimate {
    let s = (1.0 + cov * cov).ln().sqrt();
    let (lo, hi) = if p > 0.0 && s.is_finite() {
        (p * (-q * s).exp(), p * (q * s).exp())
    } else {
        (0.0, f64::NAN)
    };
    Estimate {
        limit_m,
        p,
        cov,
        lo,
        hi: hi.min(1.0),
    }
}

/// One run of subset simulation: its settings, the limits, the study's seed, the run's index,
/// and what to call with each batch of stops done (the progress bar).
pub struct Job<'a> {
    pub set: &'a Settings,
    pub limits: &'a [f64],
    pub seed: u64,
    pub run: u64,
    pub done: &'a (dyn Fn(u64) + Sync),
}

/// A run on a study: levels until the threshold passes every limit.
pub fn run(study: &Study, job: &Job<'_>) -> Result<Run, MonteCarloError> {
    let g = |z: &[f64; DIMS]| study.stop_of(0, study.draw_at(z)).map(|s| g_of(&s));
    let perf = Performance {
        g: &g,
        drawn: study.drawn(),
    };
    run_on(&perf, job)
}

/// A run of subset simulation on `perf`.
pub fn run_on(perf: &Performance, job: &Job<'_>) -> Result<Run, MonteCarloError> {
    let &Job {
        set,
        limits,
        seed,
        run,
        done,
    } = job;
    let n = set.per_level.max(10);
    let seeds = ((n as f64 * set.p0).round() as usize).clamp(1, n - 1);
    let drawn = perf.drawn;
    let base = mix(seed, run);
    let first: Vec<State> = (0..n as u64)
        .into_par_iter()
        .map(|j| {
            let mut rng = fastrand::Rng::with_seed(mix(base, j));
            let mut z = [0.0; DIMS];
            for k in (0..DIMS).filter(|k| drawn[*k]) {
                z[k] = normal(&mut rng);
            }
            let g = (perf.g)(&z)?;
            done(1);
            Ok((z, g))
        })
        .collect::<Result<_, MonteCarloError>>()?;
    let mut pop = Population {
        z: first.iter().map(|p| p.0).collect(),
        g: first.iter().map(|p| p.1).collect(),
        chains: vec![1; n],
    };
    let (mut levels, mut stops) = (Vec::new(), n as u64);
    let (mut p_before, mut cov2) = (1.0, 0.0);
    let mut estimates: Vec<Option<Estimate>> = vec![None; limits.len()];
    let highest = limits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for level in 0..set.max_levels {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|a, b| pop.g[*b].total_cmp(&pop.g[*a]).then(a.cmp(b)));
        let b = (pop.g[order[seeds - 1]] + pop.g[order[seeds]]) / 2.0;
        let last = level + 1 == set.max_levels || b >= highest || !b.is_finite();
        // A limit below this level's threshold (or any, at the last level) is estimated here.
        for (e, limit) in estimates.iter_mut().zip(limits) {
            if e.is_none() && (*limit < b || last) {
                *e = Some(estimate(&pop, *limit, p_before, cov2));
            }
        }
        let p = seeds as f64 / n as f64;
        let cov = ((1.0 - p) / (p * n as f64) * (1.0 + gamma(&pop, b, p))).sqrt();
        levels.push(Level {
            threshold_m: b,
            cov,
            stops,
        });
        if last {
            break;
        }
        (p_before, cov2) = (p_before * p, cov2 + cov * cov);
        let len = n / seeds;
        let grown: Vec<Chain> = order[..seeds]
            .par_iter()
            .enumerate()
            .map(|(c, &i)| {
                // The first chains one state longer, so that the level holds N.
                let len = len + usize::from(c < n - len * seeds);
                let s = mix(mix(base, level as u64 + 1), c as u64);
                let r = chain(perf, (pop.z[i], pop.g[i]), b, len, s)?;
                done(r.1);
                Ok(r)
            })
            .collect::<Result<_, MonteCarloError>>()?;
        stops = grown.iter().map(|c| c.1).sum();
        pop = Population {
            chains: grown.iter().map(|c| c.0.len()).collect(),
            z: grown.iter().flat_map(|c| c.0.iter().map(|s| s.0)).collect(),
            g: grown.iter().flat_map(|c| c.0.iter().map(|s| s.1)).collect(),
        };
    }
    Ok(Run {
        run,
        stops: levels.iter().map(|l| l.stops).sum(),
        levels,
        estimates: estimates.into_iter().flatten().collect(),
    })
}

/// Runs combined: the mean of their estimates. Its c.o.v. is the larger of the runs' own
/// (pooled: the variance of a mean of R runs is Σ (δ_r p_r)² / R²) and their spread's (the
/// standard error over the mean), and its interval lognormal with it; with the spread's, at
/// Student's t for R − 1 degrees of freedom rather than 1.96, which a few runs need.
pub fn combine(runs: &[Run], limits: &[f64]) -> Vec<Estimate> {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let mut out = Vec::with_capacity(limits.len());
    for (k, limit) in limits.iter().enumerate() {
        let es: Vec<&Estimate> = runs.iter().filter_map(|r| r.estimates.get(k)).collect();
        if let [one] = es[..] {
            out.push(*one);
            continue;
        }
        let r = es.len() as f64;
        let mean = es.iter().map(|e| e.p).sum::<f64>() / r;
        if es.is_empty() || mean <= 0.0 {
            out.push(lognormal(*limit, 0.0, f64::NAN, 1.96));
            continue;
        }
        let within = es.iter().map(|e| (e.cov * e.p).powi(2)).sum::<f64>().sqrt() / r / mean;
        let var = es.iter().map(|e| (e.p - mean).powi(2)).sum::<f64>() / (r - 1.0);
        let spread = (var / r).sqrt() / mean;
        let t = StudentsT::new(0.0, 1.0, r - 1.0).map_or(1.96, |t| t.inverse_cdf(0.975));
        out.push(if spread >= within {
            lognormal(*limit, mean, spread, t)
        } else {
            lognormal(*limit, mean, within, 1.96)
        });
    }
    out
}
