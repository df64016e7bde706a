//! Issue 32: P(stop > D). `montecarlo --limit-m` counts the stops past each limit, with the
//! exact interval, as the draws' own file says; `montecarlo rare` (subset simulation) is seeded,
//! its shards merge into the one-process report byte for byte, a missing shard is named, and it
//! agrees with brute force where brute force can see.

mod common;

use common::{json, run};

fn study<'a>(cmd: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    let mut v = text(cmd, more);
    v.push("--json");
    v
}

fn text<'a>(cmd: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    let mut v = cmd.to_vec();
    v.extend([
        "--preset",
        "r1",
        "--level",
        "7N",
        "--v0",
        "200",
        "--study",
        "scripts/montecarlo-r1.toml",
    ]);
    v.extend(more);
    v
}

#[test]
fn the_exceedances_are_the_draws_past_the_limit_with_their_exact_interval() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("draws.csv");
    let o = out.to_str().unwrap();
    let more = [
        "--n",
        "3000",
        "--seed",
        "4",
        "--limit-m",
        "1700",
        "--limit-m",
        "1950",
        "--out",
        o,
    ];
    let j = json(&study(&["montecarlo"], &more));
    // The draws' file: a comment line naming the study, then a header, `stopped` true/false.
    let body = std::fs::read_to_string(&out).unwrap();
    let mut lines = body.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (dist, stopped) = (col("stop_distance_m"), col("stopped"));
    let rows: Vec<(bool, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[stopped] == "true", f[dist].parse().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 3000);
    for (k, limit) in [1700.0, 1950.0].iter().enumerate() {
        let e = &j["exceedance"][k];
        let past = rows.iter().filter(|(s, d)| !s || d > limit).count();
        assert_eq!(e["exceedances"], past as u64, "{e}");
        assert_eq!(e["n"], 3000);
        let (p, lo, hi) = (
            e["p"].as_f64().unwrap(),
            e["lo"].as_f64().unwrap(),
            e["hi"].as_f64().unwrap(),
        );
        assert!(past > 0 && lo < p && p < hi && hi < 1.0, "{e}");
    }
    // The text says the same, and a limit that is not a distance is refused by name.
    let text = common::ok_stdout(&text(&["montecarlo"], &more[..8]));
    assert!(
        text.contains("P(stop > 1950.0 m) = ") && text.contains("(Clopper-Pearson)"),
        "{text}"
    );
    let o = run(&study(&["montecarlo"], &["--n", "10", "--limit-m", "0"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--limit-m 0"));
}

#[test]
fn rare_shards_merge_into_the_one_process_report_byte_for_byte() {
    let d = tempfile::tempdir().unwrap();
    let more = [
        "--limit-m",
        "1950",
        "--per-level",
        "200",
        "--runs",
        "3",
        "--seed",
        "9",
    ];
    let one = common::ok_stdout(&study(&["montecarlo", "rare"], &more));
    let mut files = Vec::new();
    for i in [2, 3, 1] {
        let p = d.path().join(format!("rare{i}.json"));
        let shard = format!("{i}/3");
        let mut a = study(&["montecarlo", "rare"], &more);
        let ps = p.to_str().unwrap().to_string();
        a.extend(["--shard", &shard, "--out", &ps]);
        let part = json(&a);
        assert_eq!(part["shard_only"], true);
        assert_eq!(part["runs"], 1);
        files.push(ps);
    }
    let mut merge = vec!["montecarlo", "rare-merge", "--json"];
    merge.extend(files.iter().map(String::as_str));
    assert_eq!(common::ok_stdout(&merge), one, "byte for byte");
    let j: serde_json::Value = serde_json::from_str(&one).unwrap();
    assert_eq!(j["runs"], 3);
    let p = j["estimates"][0]["p"].as_f64().unwrap();
    // P(stop > 1950 m) is about 1e-2 by brute force (docs/montecarlo.md).
    assert!((0.006..0.016).contains(&p), "{j}");
    // A shard missing is named; another seed is another study.
    let o = run(&["montecarlo", "rare-merge", &files[0], &files[2]]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("shard 3/3 missing"), "{err}");
    let other = d.path().join("other.json");
    let mut a = study(
        &["montecarlo", "rare"],
        &[
            "--limit-m",
            "1950",
            "--per-level",
            "200",
            "--runs",
            "3",
            "--seed",
            "10",
            "--shard",
            "3/3",
        ],
    );
    a.extend(["--out", other.to_str().unwrap()]);
    json(&a);
    let o = run(&[
        "montecarlo",
        "rare-merge",
        &files[0],
        other.to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("another study"),
        "{o:?}"
    );
}

#[test]
fn rare_options_out_of_range_are_refused_by_name() {
    for (opt, v) in [("--per-level", "10"), ("--p0", "0.9"), ("--runs", "0")] {
        let o = run(&study(
            &["montecarlo", "rare"],
            &["--limit-m", "1950", opt, v],
        ));
        assert_eq!(o.status.code(), Some(2), "{opt} {v}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("{opt} {v}")), "{err}");
    }
}
