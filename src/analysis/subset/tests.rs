//! Subset simulation on a problem whose answer is known: g(z) = (z₀ + z₁)/√2 is a standard
//! normal, so P(g > b) = Φ(−b) exactly (1e-2, 1e-4 and 1e-6 at the limits below).

use super::*;
use statrs::distribution::{ContinuousCDF, Normal};

fn linear(z: &[f64; DIMS]) -> Result<f64, MonteCarloError> {
    Ok((z[0] + z[1]) / std::f64::consts::SQRT_2)
}

const LIMITS: [f64; 3] = [2.326_347_874, 3.719_016_485, 4.753_424_309];

fn runs(seed: u64, count: u64, per_level: usize) -> Vec<Run> {
    let perf = Performance {
        g: &linear,
        drawn: [true, true, false, true, false, false, false],
    };
    let set = Settings {
        per_level,
        ..Settings::default()
    };
    (0..count)
        .map(|r| {
            let job = Job {
                set: &set,
                limits: &LIMITS,
                seed,
                run: r,
                done: &|_| (),
            };
            run_on(&perf, &job).unwrap()
        })
        .collect()
}

#[test]
fn the_runs_interval_holds_the_exact_probability_at_1e_2_1e_4_and_1e_6() {
    let all = runs(3, 12, 1000);
    let exact = Normal::standard();
    for e in combine(&all, &LIMITS) {
        let p = exact.cdf(-e.limit_m);
        assert!(e.lo <= p && p <= e.hi, "{e:?} against {p:e}");
        assert!(
            (e.p / p).ln().abs() < 0.5f64.ln().abs(),
            "{e:?} against {p:e}"
        );
        assert!(e.cov < 0.3, "{e:?}");
    }
    // Orders of magnitude fewer than 1e8: N a level, and 0.9 N more each level after the first.
    let stops: u64 = all.iter().map(|r| r.stops).sum::<u64>() / all.len() as u64;
    assert!(stops < 7000, "{stops} stops a run");
}

#[test]
fn a_run_is_its_seed_and_run_alone_on_any_number_of_threads() {
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| runs(7, 2, 300));
    let b = two.install(|| runs(7, 2, 300));
    assert_eq!(a, b);
    assert_ne!(a, runs(8, 2, 300));
    // A run of a study is the same whether it runs alone or after others (a shard's runs).
    assert_eq!(a[1], runs(7, 2, 300)[1]);
}

#[test]
fn each_runs_own_interval_mostly_holds_the_exact_probability() {
    // Each run's lognormal interval from the paper's δ: about 95 % of them should hold it; a
    // δ that understates the spread (the levels' correlation left out) shows as fewer.
    let all = runs(11, 40, 500);
    let exact = Normal::standard().cdf(-LIMITS[1]);
    let held = all
        .iter()
        .filter(|r| r.estimates[1].lo <= exact && exact <= r.estimates[1].hi)
        .count();
    assert!(
        held >= 32,
        "{held} of 40 runs' intervals hold P = {exact:e}"
    );
}

#[test]
fn runs_combined_take_the_larger_of_their_own_and_their_spreads_cov() {
    let e = |p: f64, cov: f64| Estimate {
        limit_m: 1.0,
        p,
        cov,
        lo: 0.0,
        hi: 1.0,
    };
    let r = |p, cov| Run {
        run: 0,
        stops: 1,
        levels: Vec::new(),
        estimates: vec![e(p, cov)],
    };
    // Two runs that agree: their own δ (0.2 each, 0.2/√2 pooled) is the c.o.v.
    let c = combine(&[r(1e-4, 0.2), r(1e-4, 0.2)], &[1.0]);
    assert!((c[0].cov - 0.2 / 2f64.sqrt()).abs() < 1e-12, "{c:?}");
    // Two that do not: the spread's (|p1 − p2|/2 over the mean).
    let c = combine(&[r(1e-4, 0.01), r(3e-4, 0.01)], &[1.0]);
    assert!(
        (c[0].p - 2e-4).abs() < 1e-18 && (c[0].cov - 0.5).abs() < 1e-12,
        "{c:?}"
    );
    assert!(c[0].lo > 0.0 && c[0].hi > 2e-4);
    // One run: its own estimate.
    assert_eq!(combine(&[r(1e-4, 0.2)], &[1.0])[0], e(1e-4, 0.2));
}
