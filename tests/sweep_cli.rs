//! `emu-brake sweep` and the EN 14531 cross-check, through the real binary.

mod common;
use common::*;

#[test]
fn a_sweep_writes_one_row_per_stop_and_progress_lines_off_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid.csv");
    let o = run(&[
        "sweep",
        "--preset",
        "r3",
        "--consists",
        "TMM+M+M+MMT,TM+MT",
        "--levels",
        "5N..7N,EB",
        "--v0",
        "100:300:50",
        "--load",
        "AW0,AW2,3.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().collect();
    // No bar off a terminal: the start line, a line at each tenth, the closing line.
    assert!(
        lines[0].starts_with("sweep: 120 stops (2 consists × 4 levels × 5 speeds × 3 loads)"),
        "{err}"
    );
    let progress = lines
        .iter()
        .filter(|l| l.contains(" of 120 stops done"))
        .count();
    assert_eq!(progress, 9, "{err}");
    assert!(lines.last().unwrap().contains("120 stops in"), "{err}");
    assert!(
        !err.contains('\r') && !err.contains('\u{1b}'),
        "no bar: {err}"
    );
    let (h, rows) = {
        let mut r = csv::Reader::from_path(&out).unwrap();
        let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        (h, rows)
    };
    assert_eq!(rows.len(), 2 * 4 * 5 * 3);
    assert_eq!(h.len(), 9 + 2 * 8);
    assert!(h.contains(&"peak_pbc_car8_kpa".to_string()));
    // Every stop ended, and a 4-car consist leaves cars 5-8 empty.
    for r in &rows {
        assert_eq!(&r[5], "true");
        if &r[0] == "TM+MT" {
            assert_eq!(&r[13], "");
        }
    }
    // Higher levels stop shorter, speed for speed.
    let dist = |level: &str, v0: &str| -> f64 {
        rows.iter()
            .find(|r| &r[0] == "TMM+M+M+MMT" && &r[1] == level && &r[2] == v0 && &r[3] == "AW0")
            .unwrap()[6]
            .parse()
            .unwrap()
    };
    assert!(dist("EB", "300") < dist("7N", "300") && dist("7N", "300") < dist("5N", "300"));
}

#[test]
fn a_bad_entry_stops_the_sweep_before_the_first_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never.csv");
    for (args, needle) in [
        (vec!["--consists", "TM+MT,TMX"], "TMX"),
        (vec!["--consists", "TM", "--levels", "1N..7N,9N"], "9N"),
        (vec!["--consists", "TM", "--load", "AW0,AW7"], "AW7"),
        (vec!["--consists", "TM", "--v0", "100:50:10"], "--v0"),
    ] {
        let mut full = vec!["sweep", "--out", out.to_str().unwrap()];
        full.extend(args);
        let o = run(&full);
        assert_eq!(o.status.code(), Some(2), "{full:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(needle),
            "{full:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // The start line comes once the whole grid is known good, right before the first stop.
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("sweep: "), "a stop ran: {err}");
        assert!(!out.exists(), "nothing was written");
    }
}

#[test]
fn simulate_gives_the_en14531_mean_value_figures() {
    let j = json(&["simulate", "--preset", "paper-tm-mmt", "--json"]);
    let e = &j["en14531"];
    assert!(
        (e["te_s"].as_f64().unwrap() - 1.3).abs() < 1e-12,
        "te = τ + T1 + T2"
    );
    let ae = e["ae_mps2"].as_f64().unwrap();
    let s = e["stop_distance_m"].as_f64().unwrap();
    let v0 = 300.0 / 3.6;
    assert!((s - (v0 * 1.3 + v0 * v0 / (2.0 * ae))).abs() < 1e-6);
    let step = j["stop_distance_m"].as_f64().unwrap();
    let diff = e["step_vs_mean_pct"].as_f64().unwrap();
    assert!((diff - (step - s) / s * 100.0).abs() < 1e-9);
    // The two methods agree to within a few per cent for this stop (measured −0.45 %; the mean
    // value method lumps the changeover's fade and the response into te).
    assert!(diff.abs() < 3.0, "{diff} %");
    let text = ok_stdout(&["simulate", "--preset", "paper-tm-mmt"]);
    assert!(text.contains("EN 14531-1 mean value: te 1.30 s"), "{text}");
}

/// Issue 32: a sweep's shards (a Slurm array's tasks) merge into the one-process CSV byte for
/// byte; a missing shard, one given twice, or one of another grid is named.
#[test]
fn a_sweeps_shards_merge_into_the_one_process_csv_byte_for_byte() {
    let d = tempfile::tempdir().unwrap();
    let grid = [
        "sweep",
        "--consists",
        "TM+MMT,TM",
        "--levels",
        "4N,EB",
        "--v0",
        "60:140:20",
    ];
    let one = ok_stdout(&grid);
    let mut files = Vec::new();
    for i in [4, 2, 1, 3] {
        let p = d.path().join(format!("s{i}.csv"));
        let shard = format!("{i}/4");
        let ps = p.to_str().unwrap().to_string();
        let mut a = grid.to_vec();
        a.extend(["--shard", &shard, "--out", &ps]);
        let o = run(&a);
        assert!(o.status.success(), "{o:?}");
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("# emu-brake sweep grid "), "{text}");
        files.push(ps);
    }
    let mut merge = vec!["sweep", "merge"];
    merge.extend(files.iter().map(String::as_str));
    assert_eq!(ok_stdout(&merge), one, "byte for byte");
    let o = run(&["sweep", "merge", &files[0], &files[1], &files[3]]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("shard 1/4 missing"), "{err}");
    let o = run(&[
        "sweep", "merge", &files[0], &files[0], &files[1], &files[2], &files[3],
    ]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("in two of the files"),
        "{o:?}"
    );
    let other = d.path().join("other.csv");
    let mut a = grid.to_vec();
    a[6] = "60:160:20";
    a.extend(["--shard", "1/4", "--out", other.to_str().unwrap()]);
    assert!(run(&a).status.success());
    let o = run(&[
        "sweep",
        "merge",
        other.to_str().unwrap(),
        &files[0],
        &files[1],
        &files[3],
    ]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("another grid"),
        "{o:?}"
    );
}
