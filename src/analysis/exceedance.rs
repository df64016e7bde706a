//! P(stop > D): how often a study's stops pass a limit, with an exact (Clopper–Pearson) 95 %
//! interval, and the survival curve P(stop > d) that its figure draws on a log scale. A draw
//! that did not stop within `t_max` counts as passing every limit: its distance is unknown,
//! and an exceedance is the safe guess.

use super::montecarlo::Sample;
use serde::Serialize;
use statrs::function::beta::beta_reg;

/// The intervals' confidence.
pub const CONFIDENCE: f64 = 0.95;

/// The exceedances of one limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Exceedance {
    pub limit_m: f64,
    /// Stops past the limit (and those that did not stop).
    pub exceedances: u64,
    pub n: u64,
    /// exceedances / n.
    pub p: f64,
    /// The Clopper–Pearson interval at [`CONFIDENCE`].
    pub lo: f64,
    pub hi: f64,
}

/// The exact binomial interval of `k` in `n` at [`CONFIDENCE`]: the Beta quantiles
/// (Clopper & Pearson 1934); with no exceedance at all its upper end is 1 − (α/2)^(1/n), about
/// 3.7/n.
pub fn clopper_pearson(k: u64, n: u64) -> (f64, f64) {
    let a = (1.0 - CONFIDENCE) / 2.0;
    let (kf, nf) = (k as f64, n as f64);
    let lo = match k {
        0 => 0.0,
        _ => beta_quantile(kf, nf - kf + 1.0, a),
    };
    let hi = match k >= n {
        true => 1.0,
        false => beta_quantile(kf + 1.0, nf - kf, 1.0 - a),
    };
    (lo, hi)
}

/// The `q` quantile of Beta(a, b), by bisection on its distribution function (statrs's
/// regularized incomplete beta): statrs's own `inverse_cdf` is 1e-4 off at Beta(1, 10⁶)'s
/// tail, which a one-in-a-million study reads. 200 halvings take the interval below 1e-60.
fn beta_quantile(a: f64, b: f64, q: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if beta_reg(a, b, mid) < q {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn passes(s: &Sample, limit_m: f64) -> bool {
    !s.stopped || s.stop_distance_m > limit_m
}

/// The exceedances of `limit_m` among `samples`.
pub fn of(samples: &[Sample], limit_m: f64) -> Exceedance {
    let n = samples.len() as u64;
    let k = samples.iter().filter(|s| passes(s, limit_m)).count() as u64;
    let (lo, hi) = clopper_pearson(k, n);
    Exceedance {
        limit_m,
        exceedances: k,
        n,
        p: if n == 0 {
            f64::NAN
        } else {
            k as f64 / n as f64
        },
        lo,
        hi,
    }
}

/// The survival curve of sorted stopping distances of `n` draws: (d, P(stop > d), its
/// interval) at about `points` distances evenly by rank, and as many again in the tail, the
/// k-th longest stop for k growing by 5 % (a log scale's tail is where the curve is read).
pub fn survival(sorted: &[f64], n: u64, points: usize) -> Vec<(f64, f64, f64, f64)> {
    let m = sorted.len();
    let step = (m / points.max(1)).max(1);
    // The stops that did not stop pass every distance.
    let never = n.saturating_sub(m as u64);
    let mut tail = Vec::new();
    let mut k = 1.0f64;
    while (k as usize) <= m && tail.len() < points.max(1) {
        tail.push(m - k as usize);
        k = (k * 1.05).max(k + 1.0);
    }
    let mut at: Vec<usize> = (0..m).step_by(step).chain(tail).collect();
    at.sort_unstable();
    at.dedup();
    at.into_iter()
        .filter_map(|i| {
            let d = *sorted.get(i)?;
            // Stops longer than d: past the last of the ties at d.
            let above = m - sorted.partition_point(|x| *x <= d);
            let k = above as u64 + never;
            let (lo, hi) = clopper_pearson(k, n);
            Some((d, k as f64 / n.max(1) as f64, lo, hi))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_is_the_exact_one_where_it_has_a_closed_form() {
        // k = 0: [0, 1 − 0.025^(1/n)]; k = n: [0.025^(1/n), 1].
        for n in [1u64, 10, 1000, 1_000_000] {
            let (lo, hi) = clopper_pearson(0, n);
            let want = 1.0 - 0.025f64.powf(1.0 / n as f64);
            assert_eq!(lo, 0.0);
            assert!(
                (hi - want).abs() <= 1e-9 * want,
                "n {n}: {hi} against {want}"
            );
            let (lo, hi) = clopper_pearson(n, n);
            assert!((lo - 0.025f64.powf(1.0 / n as f64)).abs() < 1e-9 && hi == 1.0);
        }
        // 10 in 1000: the interval of R's binom.test, 0.004805 to 0.018313.
        let (lo, hi) = clopper_pearson(10, 1000);
        assert!(
            (lo - 0.004_805).abs() < 2e-6 && (hi - 0.018_313).abs() < 2e-6,
            "{lo} {hi}"
        );
        // 1 in a million: 2.53e-8 to 5.57e-6.
        let (lo, hi) = clopper_pearson(1, 1_000_000);
        assert!(
            (lo / 2.532e-8 - 1.0).abs() < 1e-3 && (hi / 5.572e-6 - 1.0).abs() < 1e-3,
            "{lo} {hi}"
        );
    }

    #[test]
    fn a_stop_that_did_not_stop_passes_every_limit() {
        let s = |d: f64, stopped: bool| Sample {
            i: 0,
            draw: super::super::montecarlo::Draw {
                tau_s: 0.0,
                t1_s: 0.0,
                t2_s: 0.0,
                curve_scale: 1.0,
                mass_scale: 1.0,
                mu: None,
                gradient_permille: 0.0,
            },
            stopped,
            stop_distance_m: d,
            stop_time_s: 0.0,
        };
        let samples = [
            s(100.0, true),
            s(200.0, true),
            s(50.0, false),
            s(300.0, true),
        ];
        let e = of(&samples, 150.0);
        assert_eq!((e.exceedances, e.n, e.p), (3, 4, 0.75));
        assert_eq!(
            of(&samples, 1e9).exceedances,
            1,
            "the one that did not stop"
        );
        let curve = survival(&[100.0, 200.0, 300.0], 4, 10);
        assert_eq!(curve[0].0, 100.0);
        assert_eq!(curve[0].1, 0.75, "200, 300 and the one that did not stop");
        assert_eq!(curve.last().unwrap().1, 0.25);
        // The tail is drawn stop by stop: 10 points evenly, and the 10 longest stops each.
        let d: Vec<f64> = (0..100_000).map(f64::from).collect();
        let curve = survival(&d, 100_000, 10);
        for k in 1..=10 {
            let want = 100_000.0 - k as f64;
            assert!(curve.iter().any(|p| p.0 == want), "the {k}-th longest stop");
        }
        assert!(
            curve
                .windows(2)
                .all(|w| w[0].0 < w[1].0 && w[0].1 >= w[1].1)
        );
        assert!(curve.len() <= 20, "{} points", curve.len());
    }
}
