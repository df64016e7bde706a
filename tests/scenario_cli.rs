//! A rig's test on the virtual bus: scenarios that carry their expectations, the verdicts that
//! `run --scenario` prints, its exit code, and the JUnit report it writes.

mod common;
use common::*;
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scripts/scenario-{name}.toml"))
}

fn run_scenario(path: &Path, junit: &Path) -> std::process::Output {
    run(&[
        "run",
        "--preset",
        "paper-tm-mmt",
        "--v0",
        "120",
        "--scenario",
        path.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ])
}

fn junit(path: &Path) -> quick_junit::Report {
    let xml = std::fs::read_to_string(path).expect("a JUnit file");
    quick_junit::Report::deserialize_from_str(&xml).expect("JUnit XML that an XML parser reads")
}

#[test]
fn the_shipped_scenarios_pass_with_their_expectations() {
    let dir = tempfile::tempdir().unwrap();
    for (name, n) in [("4n-7n-eb", 7), ("tcu-lost", 6), ("driver-silent", 5)] {
        let xml = dir.path().join(format!("{name}.xml"));
        let o = run_scenario(&scenario(name), &xml);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{name}: {out}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(
            out.lines().filter(|l| l.starts_with("PASS  ")).count(),
            n,
            "{out}"
        );
        assert!(out.contains(&format!("verdict: PASS, {n} of {n}")), "{out}");
        let r = junit(&xml);
        assert_eq!((r.tests, r.failures, r.errors), (n, 0, 0), "{name}");
        assert_eq!(r.test_suites[0].name.as_str(), format!("scenario-{name}"));
    }
}

#[test]
fn a_wrong_expectation_fails_by_name_with_exit_1_and_a_junit_failure() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("tcu-lost")).unwrap();
    let wrong = text.replace(
        "min_m = 580.0\nmax_m = 592.0",
        "min_m = 400.0\nmax_m = 500.0",
    );
    assert_ne!(text, wrong);
    let path = dir.path().join("wrong.toml");
    std::fs::write(&path, wrong).unwrap();
    let xml = dir.path().join("wrong.xml");
    let o = run_scenario(&path, &xml);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    let fail: Vec<&str> = out.lines().filter(|l| l.starts_with("FAIL  ")).collect();
    assert_eq!(fail.len(), 1, "{out}");
    assert!(
        fail[0].contains("stop as a clean 7N stop") && fail[0].contains("586"),
        "{}",
        fail[0]
    );
    assert!(out.contains("verdict: FAIL, 1 of 6"), "{out}");
    let r = junit(&xml);
    assert_eq!((r.tests, r.failures), (6, 1));
    let failed: Vec<_> = r.test_suites[0]
        .test_cases
        .iter()
        .filter(|c| !matches!(c.status, quick_junit::TestCaseStatus::Success { .. }))
        .collect();
    assert_eq!(failed.len(), 1);
    assert_eq!(failed[0].name.as_str(), "stop as a clean 7N stop");
    let xml_text = std::fs::read_to_string(&xml).unwrap();
    assert!(
        xml_text.contains("<failure message=\"measured 586"),
        "{xml_text}"
    );
}

#[test]
fn a_bad_expectation_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(
        dir.path(),
        "bad.toml",
        "end_s = 5.0\n[[step]]\nt_s = 0.0\nlevel = \"EB\"\n[[expect]]\nkind = \"signal\"\nsignal = \"BrakeCommand.Levle\"\nequals = \"EB\"\n",
    );
    let o = run(&["run", "--scenario", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("expect[0]") && err.contains("Levle") && err.contains("Level"),
        "{err}"
    );
    let o = run(&["run", "--junit", dir.path().join("x.xml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--junit"));
}

#[test]
fn a_scenario_ends_where_its_log_ends() {
    // The desk falls silent at end_s in `run --scenario`, as a log of it replayed with --inject
    // does: both latch EB for the driver's loss.
    let dir = tempfile::tempdir().unwrap();
    let s = scenario("driver-silent");
    let log = dir.path().join("desk.log");
    ok_stdout(&[
        "scenario",
        s.to_str().unwrap(),
        "--to-candump",
        log.to_str().unwrap(),
    ]);
    let base = ["run", "--preset", "paper-tm-mmt", "--v0", "120", "--json"];
    let a = json(&[&base[..], &["--scenario", s.to_str().unwrap()]].concat());
    let b = json(
        &[
            &base[..],
            &[
                "--roles",
                "ccu,ebcu,tcu,vehicle",
                "--inject",
                log.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    for r in [&a, &b] {
        let ev = safety_events(r);
        assert!(ev.iter().any(|e| e.contains("driver_lost")), "{ev:?}");
    }
    let (da, db) = (
        a["stop_distance_m"].as_f64().unwrap(),
        b["stop_distance_m"].as_f64().unwrap(),
    );
    assert!((da - db).abs() < 0.01 * da, "{da} vs {db}");
}

#[test]
fn a_long_timeline_becomes_a_log_step_for_step() {
    // Issue 15: 16 000 steps took more than 60 s (a scan of the steps for every frame).
    let d = tempfile::tempdir().unwrap();
    let mut toml = String::from("description = \"16 000 steps\"\nend_s = 330.0\n");
    let names = ["REL", "3N", "7N"];
    for i in 0..16_000 {
        toml.push_str(&format!(
            "[[step]]\nt_s = {:.2}\nlevel = \"{}\"\n",
            i as f64 * 0.02,
            names[i % 3]
        ));
    }
    let s = d.path().join("long.toml");
    std::fs::write(&s, toml).unwrap();
    let log = d.path().join("long.log");
    common::ok_stdout(&[
        "scenario",
        s.to_str().unwrap(),
        "--to-candump",
        log.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(text.lines().count(), 16_501);
    // Frame i is 20 ms after frame i−1, and carries step i's level (handle code 0, 3, 7).
    let decoded = common::ok_stdout(&["decode", log.to_str().unwrap()]);
    let handles: Vec<&str> = decoded
        .lines()
        .filter(|l| l.contains("BrakeHandle="))
        .take(6)
        .map(|l| {
            l.split("BrakeHandle=")
                .nth(1)
                .unwrap()
                .split_whitespace()
                .next()
                .unwrap()
        })
        .collect();
    assert_eq!(
        handles,
        ["REL", "3N", "7N", "REL", "3N", "7N"],
        "{decoded:.400}"
    );
}

/// A rig's job killed mid-scenario (SIGTERM at 1.5 s of a 34 s stop, on the real clock): no
/// expectation is judged on the part that ran. Before, the stop's expectations failed but "wire
/// clean" and "no safety reaction" passed on the half run, in the JUnit a CI server reads.
#[test]
fn a_scenario_run_a_signal_ends_is_not_judged() {
    let dir = tempfile::tempdir().unwrap();
    let xml = dir.path().join("cut.xml");
    let path = scenario("4n-7n-eb");
    let child = common::bin()
        .args([
            "run",
            "--preset",
            "paper-tm-mmt",
            "--v0",
            "120",
            "--clock",
            "real",
        ])
        .args(["--scenario", path.to_str().unwrap()])
        .args(["--junit", xml.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let mut kill = std::process::Command::new("kill");
    let pid = child.id().to_string();
    assert!(kill.args(["-TERM", &pid]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(130), "{out}");
    assert!(out.contains("verdict: NOT JUDGED"), "{out}");
    assert!(!out.lines().any(|l| l.starts_with("PASS  ")), "{out}");
    let r = junit(&xml);
    assert!(r.tests > 0);
    assert_eq!((r.failures, r.errors), (0, r.tests), "every case an error");
}

#[test]
fn a_scenario_runs_the_train_it_names_and_refuses_another() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario("4n-7n-eb");
    // No --preset, no --v0: the scenario's [train] gives them, and its expectations hold.
    let o = run(&["run", "--scenario", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    for (flag, value, key) in [("--v0", "300", "v0_kmh"), ("--preset", "r1", "preset")] {
        let o = run(&["run", flag, value, "--scenario", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag}: {err}");
        assert!(
            err.contains(flag) && err.contains(&format!("[train] {key}")),
            "{err}"
        );
    }
    let _ = dir;
}
