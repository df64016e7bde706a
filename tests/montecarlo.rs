//! `emu-brake montecarlo`: seeded draws, shards that merge into the single run's report
//! exactly, every draw reproducible from its file, and bad studies named.

mod common;

use common::{json, run, write_file};
use emu_brake::analysis::montecarlo::{Study, report, shard};
use emu_brake::config::params::{Dist, Params};
use emu_brake::config::presets;
use emu_brake::model::simulator;

const STUDY: &str = "scripts/montecarlo-r1.toml";

fn args<'a>(n: &'a str, seed: &'a str, more: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "montecarlo",
        "--preset",
        "r1",
        "--level",
        "7N",
        "--v0",
        "200",
        "--study",
        STUDY,
        "--n",
        n,
        "--seed",
        seed,
        "--json",
    ];
    v.extend(more);
    v
}

#[test]
fn the_merged_shards_are_the_single_run_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let one = json(&args("401", "5", &[]));
    let mut files = Vec::new();
    for i in [3, 1, 2] {
        let path = dir.path().join(format!("shard{i}.csv"));
        let shard = format!("{i}/3");
        let p = path.to_str().unwrap().to_string();
        let part = json(&args("401", "5", &["--shard", &shard, "--out", &p]));
        assert_eq!(part["shard_only"], true);
        files.push(p);
    }
    let mut merge = vec!["montecarlo", "merge", "--json"];
    merge.extend(files.iter().map(String::as_str));
    let merged = json(&merge);
    assert_eq!(merged["report"], one["report"], "bit for bit");
    assert_eq!(one["report"]["n"], 401);
    // A shard missing, or given twice, is said.
    let o = run(&["montecarlo", "merge", &files[0], &files[1]]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("shard 2/3 missing"), "{err}");
    let o = run(&[
        "montecarlo",
        "merge",
        &files[0],
        &files[0],
        &files[1],
        &files[2],
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("in two of the files"));
    // Another seed is another study.
    let other = dir.path().join("other.csv");
    json(&args("401", "6", &["--out", other.to_str().unwrap()]));
    let o = run(&["montecarlo", "merge", &files[0], other.to_str().unwrap()]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("another study"),
        "{o:?}"
    );
}

#[test]
fn a_seed_is_a_study_and_another_seed_another() {
    let (a, b, c) = (
        json(&args("200", "1", &[])),
        json(&args("200", "1", &[])),
        json(&args("200", "2", &[])),
    );
    assert_eq!(a["report"], b["report"]);
    assert_ne!(a["report"]["mean_m"], c["report"]["mean_m"]);
    let r = &a["report"];
    let q = |k: &str| r[k].as_f64().unwrap();
    assert!(q("p50_m") <= q("p90_m") && q("p90_m") <= q("p99_m") && q("p99_m") <= q("p999_m"));
    assert!(q("p999_m") <= r["worst"]["stop_distance_m"].as_f64().unwrap());
}

/// The library: a draw's stop is the simulator's stop of that draw's parameters, every draw
/// lies within its bounds, and a normal's sample mean is near its mean.
#[test]
fn a_draw_is_its_parameters_stop_and_within_its_bounds() {
    let mut base = presets::load("r1").unwrap();
    base.run.level = emu_brake::model::curves::BrakeLevel::Service(7);
    base.run.v0_kmh = 200.0;
    let text = std::fs::read_to_string(STUDY).unwrap();
    base.montecarlo = Params::from_toml(&text).unwrap().montecarlo;
    let study = Study {
        base: base.clone(),
        seed: 9,
        n: 2000,
    };
    let s = study.stop(17).unwrap();
    let o = simulator::run(
        &study.params(&s.draw).model().unwrap(),
        base.run.spec(),
        |_| {},
    );
    assert_eq!(s.stop_distance_m, o.stop_distance_m);
    let draws: Vec<_> = (0..2000).map(|i| study.draw(i)).collect();
    let Some(Dist::Normal { mean, min, max, .. }) = base.montecarlo.tau_s else {
        panic!()
    };
    assert!(draws.iter().all(|d| (min..=max).contains(&d.tau_s)));
    let m = draws.iter().map(|d| d.tau_s).sum::<f64>() / 2000.0;
    assert!((m - mean).abs() < 0.004, "{m}");
    assert!(
        draws
            .iter()
            .all(|d| d.mu.is_some_and(|mu| (0.10..=0.30).contains(&mu)))
    );
    // The slices cover the draws once, whatever their number.
    for k in [1, 3, 7, 2000, 2001] {
        let all: Vec<u64> = (0..k).flat_map(|i| shard(i, k, 2000)).collect();
        assert_eq!(all, (0..2000).collect::<Vec<_>>());
    }
    let samples: Vec<_> = (0..50).map(|i| study.stop(i).unwrap()).collect();
    assert_eq!(report(&samples).unwrap().n, 50);
}

#[test]
fn a_bad_study_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write_file(
        dir.path(),
        "bad.toml",
        "[montecarlo]\ntau_s = { dist = \"normal\", mean = 0.4, sd = 0, min = 0.3, max = 0.5 }\n",
    );
    let o = run(&[
        "montecarlo",
        "--preset",
        "r1",
        "--study",
        bad.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("montecarlo.tau_s.sd") && e.contains("above 0"),
        "{e}"
    );
    let o = run(&["montecarlo", "--preset", "r1"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no distributions"));
    // A draw outside what the method takes is named with its draw.
    let wide = write_file(
        dir.path(),
        "wide.toml",
        "[montecarlo]\ntau_s = { dist = \"uniform\", min = 31, max = 40 }\n",
    );
    let o = run(&[
        "montecarlo",
        "--preset",
        "r1",
        "--study",
        wide.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("draw 0") && e.contains("response.tau_s"), "{e}");
    let o = run(&[
        "montecarlo",
        "--preset",
        "r1",
        "--study",
        STUDY,
        "--shard",
        "4/3",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shard `4/3`"));
}
