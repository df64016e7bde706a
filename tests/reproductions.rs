//! Issue 28's reproductions, as the issue gives them, beside the contract table that holds their
//! classes (tests/contract.rs): each must now end as the contract says.

mod common;
use common::{json, run, write_file};
use std::path::Path;

fn err(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
fn out(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `run --preset paper-tm-mmt --v0 120 --level 7N` captured in every format.
fn base(dir: &Path) {
    let (log, asc, blf) = (
        dir.join("base.log"),
        dir.join("base.asc"),
        dir.join("base.blf"),
    );
    let paths = [&log, &asc, &blf].map(|p| p.to_str().unwrap().to_string());
    common::capture_7n(
        dir,
        "base.log",
        &["--candump", &paths[1], "--candump", &paths[2]],
    );
}

#[test]
fn rows_3_9_10_27_text_captures_and_diff() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    base(d);
    let p = |n: &str| format!("{}/{n}", d.display());
    write_file(d, "garbage.asc", "hello\n");
    let o = run(&["decode", &p("garbage.asc")]);
    assert_eq!(o.status.code(), Some(2), "row 3: {}", err(&o));
    let o = run(&["diff", &p("base.asc"), &p("garbage.asc")]);
    assert_eq!(o.status.code(), Some(2), "row 3: {}", err(&o));
    for t in ["1", "1,5", "-0.5"] {
        let asc = std::fs::read_to_string(p("base.asc")).unwrap();
        let bad = asc.replacen("   0.", &format!("{t} 0."), 1);
        let bad = bad.replacen(
            "\n   0.0",
            &format!("\n{t} 1  100 Rx d 3 00 00 00\n   0.0"),
            1,
        );
        write_file(d, "bad-time.asc", &bad);
        let o = run(&["decode", &p("bad-time.asc")]);
        assert_eq!(o.status.code(), Some(2), "row 3, time {t}: {}", err(&o));
    }
    // Row 9: two VehicleMotion lines swapped, their times kept: time goes back.
    let log = std::fs::read_to_string(p("base.log")).unwrap();
    let mut lines: Vec<&str> = log.lines().collect();
    let vm: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].contains(" 182#"))
        .take(2)
        .collect();
    lines.swap(vm[0], vm[1]);
    write_file(d, "swapped.log", &(lines.join("\n") + "\n"));
    let o = run(&["diff", &p("base.log"), &p("swapped.log")]);
    assert_eq!(o.status.code(), Some(2), "row 9: {}", err(&o));
    assert!(err(&o).contains("goes back"), "row 9: {}", err(&o));
    let o = run(&["monitor", "--once", &p("swapped.log")]);
    assert_eq!(o.status.code(), Some(2), "row 9: {}", err(&o));
    // Row 10: nothing compared is no verdict.
    write_file(d, "empty.log", "");
    let o = run(&["diff", &p("empty.log"), &p("empty.log")]);
    assert_eq!(o.status.code(), Some(2), "row 10: {}", out(&o));
    let o = run(&["diff", &p("base.log"), &p("base.asc"), "--from", "1000"]);
    assert_eq!(o.status.code(), Some(2), "row 10: {}", out(&o));
    // Row 27: 31 extra frames in B.
    let last = log
        .lines()
        .last()
        .unwrap()
        .split(')')
        .next()
        .unwrap()
        .trim_start_matches('(');
    let t: f64 = last.parse().unwrap();
    let extra: String = (1..=31)
        .map(|i| format!("({:.6}) vcan0 7F0#00\n", t + f64::from(i) * 0.01))
        .collect();
    write_file(d, "extra.log", &(log.clone() + &extra));
    let o = run(&["diff", &p("base.log"), &p("extra.log")]);
    assert_eq!(o.status.code(), Some(1), "row 27: {}", out(&o));
    assert!(out(&o).contains("31 only in B"), "row 27: {}", out(&o));
    // The same class: one 29-bit frame each, with other bytes.
    for (name, data) in [("x29a.log", "1122"), ("x29b.log", "3344")] {
        write_file(
            d,
            name,
            &format!("{log}({:.6}) vcan0 18FEF100#{data}\n", t + 1.0),
        );
    }
    let o = run(&["diff", &p("x29a.log"), &p("x29b.log")]);
    assert_eq!(o.status.code(), Some(1), "29-bit: {}", out(&o));
    assert!(
        out(&o).contains("0x18FEF100 (29-bit, not in the DBC).byte0"),
        "{}",
        out(&o)
    );
}

#[test]
fn rows_4_11_12_24_formats_frames_and_values() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = |n: &str| format!("{}/{n}", d.display());
    let root = env!("CARGO_MANIFEST_DIR");
    // Row 4: --to-candump writes the format of its extension.
    for ext in ["asc", "blf"] {
        let o = run(&[
            "scenario",
            &format!("{root}/scripts/scenario-tcu-lost.toml"),
            "--to-candump",
            &p(&format!("tl.{ext}")),
        ]);
        assert!(o.status.success(), "row 4: {}", err(&o));
        let o = run(&["decode", &p(&format!("tl.{ext}"))]);
        assert!(
            out(&o).contains("DriverCommand                   6001"),
            "row 4, .{ext}: {}",
            out(&o)
        );
    }
    // Rows 11 and 12: error frames are frames, remote frames are skipped and counted, and FD
    // frames are frames (since issue 29 the node's own are FD): one of 0 bytes is no
    // BrakeCommand.
    write_file(
        d,
        "kinds.log",
        "(1.000000) vcan0 20000004#0000000000000000\n(1.100000) vcan0 181#R\n(1.200000) vcan0 181##1\n(1.300000) vcan0 1ABCDEF0#00\n",
    );
    let o = run(&["decode", &p("kinds.log")]);
    assert!(o.status.success(), "row 12: {}", err(&o));
    assert!(
        out(&o).contains("ERRORFRAME")
            && out(&o).contains("(1 entry skipped")
            && out(&o).contains("181##1 BrakeCommand MALFORMED"),
        "rows 11-12: {}",
        out(&o)
    );
    write_file(
        d,
        "kinds.asc",
        "date Mon Dec 15 02:30:00.000 pm 2025\nbase hex timestamps absolute\n   1.000000 1  ErrorFrame\n   1.100000 1  100 Rx r\n",
    );
    let o = run(&["monitor", "--once", &p("kinds.asc")]);
    assert!(o.status.success(), "row 11: {}", err(&o));
    assert!(out(&o).contains("1 error frames"), "row 11: {}", out(&o));
    // Row 24: a value as the wire carries it, to its signal's resolution.
    base(d);
    let o = run(&["decode", &p("base.log")]);
    for v in out(&o)
        .split_whitespace()
        .filter_map(|w| w.split_once('='))
        .map(|(_, v)| v)
    {
        let decimals = v.split_once('.').map_or(0, |(_, f)| f.len());
        assert!(decimals <= 4, "row 24: {v}");
    }
}

fn study(d: &Path, body: &str) -> String {
    write_file(d, "study.toml", &format!("[montecarlo]\n{body}\n"))
        .display()
        .to_string()
}

#[test]
fn rows_5_15_16_monte_carlo_counts_only_what_it_describes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = study(
        d,
        "curve_scale = { dist = \"uniform\", min = 0.001, max = 1 }",
    );
    let o = run(&[
        "montecarlo",
        "--study",
        &s,
        "--n",
        "50",
        "--t-max",
        "120",
        "--json",
    ]);
    assert!(o.status.success(), "row 5: {}", err(&o));
    let j: serde_json::Value = serde_json::from_str(&out(&o)).unwrap();
    let r = &j["report"];
    assert!(
        r["stopped"].as_u64().unwrap() < 50,
        "row 5: the study has non-stops: {r}"
    );
    assert_eq!(r["worst"]["stopped"], true, "row 5: {r}");
    assert_eq!(r["first_not_stopped"]["stopped"], false, "row 5: {r}");
    // Row 16: an empty slice is a valid shard.
    let shard = format!("{}/s1.csv", d.display());
    let s = study(
        d,
        "mass_scale = { dist = \"uniform\", min = 1.0, max = 1.1 }",
    );
    let o = run(&[
        "montecarlo",
        "--study",
        &s,
        "--n",
        "3",
        "--shard",
        "1/4",
        "--out",
        &shard,
    ]);
    assert!(o.status.success(), "row 16: {}", err(&o));
    // Row 15: a shard edited to nan, -5, or cut mid-line.
    let full = format!("{}/all.csv", d.display());
    let o = run(&["montecarlo", "--study", &s, "--n", "3", "--out", &full]);
    assert!(o.status.success(), "{}", err(&o));
    let text = std::fs::read_to_string(&full).unwrap();
    let row = text.lines().nth(2).unwrap().to_string();
    let cells: Vec<&str> = row.split(',').collect();
    for bad in ["nan", "-5"] {
        let mut c = cells.clone();
        c[9] = bad;
        write_file(d, "bad.csv", &text.replace(&row, &c.join(",")));
        let o = run(&["montecarlo", "merge", &format!("{}/bad.csv", d.display())]);
        assert_eq!(o.status.code(), Some(2), "row 15, {bad}: {}", err(&o));
        assert!(err(&o).contains("stop_distance_m"), "row 15: {}", err(&o));
    }
    write_file(d, "cut.csv", &text[..text.len() - 9]);
    let o = run(&["montecarlo", "merge", &format!("{}/cut.csv", d.display())]);
    assert_eq!(o.status.code(), Some(2), "row 15, cut: {}", err(&o));
}

#[test]
fn rows_6_7_8_a_campaign_that_tests_nothing_is_refused() {
    // Row 6 was refused while the guards needed each sender seen 8 times before they could
    // tell a forger from it; with a MAC the receivers hold from the first frame, and an attack
    // from t = 0 (a sender that has not spoken yet) acts on no forged frame.
    let rows = json(&["threats", "--at", "0", "--json"]);
    let forged: u64 = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["forged_acted"].as_u64().unwrap())
        .sum();
    assert_eq!(forged, 0, "row 6: {rows}");
    for (args, says) in [
        (&["threats", "--level", "REL", "--v0", "100"][..], "REL"),
        (
            &["threats", "--at", "60", "--v0", "120", "--level", "7N"],
            "stops at 34",
        ),
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", out(&o));
        assert!(out(&o).is_empty(), "{args:?}: no matrix printed");
        let e = err(&o);
        assert!(e.contains(says), "{args:?}: {e}");
    }
}

#[test]
fn rows_20_29_strict_shapes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (body, says) in [
        (
            "[adhesion]\nenabled = true\ntable = [[0, 0.1, 5]]\n",
            "point 0 has 3 numbers",
        ),
        (
            "[adhesion]\nenabled = true\ncurve = \"low\"\ntable = [[0, 0.1]]\n",
            "one of curve or table",
        ),
        (
            "[adhesion]\nenabled = false\nwsp_efficiency = 5\n",
            "wsp_efficiency",
        ),
        (
            "[mass]\noverrides = [{car = 2, mass_t = 50.0}, {car = 2, mass_t = 55.0}]\n",
            "each car once",
        ),
        ("[curves]\n7N = [[0, 1.0, 2.0]]\n", "point 0 has 3 numbers"),
    ] {
        let f = write_file(d, "p.toml", body);
        let o = run(&["config", "--config", f.to_str().unwrap()]);
        // `config` checks what `simulate` would refuse.
        assert_eq!(o.status.code(), Some(2), "{body}: {}", out(&o));
        assert!(err(&o).contains(says), "{body}: {}", err(&o));
    }
    // The same class in a scenario: two faults for one role.
    let f = write_file(
        d,
        "s.toml",
        "end_s = 10.0\nfault = [\"tcu:3@2s\", \"tcu:3@5s:silent\"]\n[[step]]\nt_s = 0.0\nlevel = \"EB\"\n",
    );
    let o = run(&["run", "--scenario", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "faults: {}", out(&o));
    assert!(
        err(&o).contains("fault[1]") && err(&o).contains("one fault a role"),
        "{}",
        err(&o)
    );
}
