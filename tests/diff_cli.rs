//! `emu-brake diff`: two captures compared signal by signal, on runs of the real binary.

mod common;
use common::*;
use std::path::Path;

/// The capture's path as the text `diff` takes.
fn capture(dir: &Path, name: &str, more: &[&str]) -> String {
    capture_7n(dir, name, more).to_string_lossy().into_owned()
}

#[test]
fn two_runs_of_the_same_stop_are_identical_in_every_format() {
    let d = tempfile::tempdir().unwrap();
    let a = capture(d.path(), "a.log", &[]);
    for b in ["b.log", "b.asc", "b.blf"] {
        let b = capture(d.path(), b, &[]);
        let o = run(&["diff", &a, &b]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{b}: {out}");
        assert!(out.contains("summary: identical within tolerance"), "{out}");
    }
}

#[test]
fn a_tcu_fault_is_named_first_then_the_units_pressures() {
    let d = tempfile::tempdir().unwrap();
    let clean = capture(d.path(), "clean.log", &[]);
    let fault = capture(d.path(), "fault.blf", &["--fault", "tcu:3@20s"]);
    let o = run(&["diff", &clean, &fault, "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["within_tolerance"], false);
    let names: Vec<&str> = r["signals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["signal"].as_str().unwrap())
        .collect();
    assert!(
        names[0].starts_with("ElectricBrakeFeedback_03."),
        "{names:?}"
    );
    let first_t = r["signals"][0]["first"][0].as_f64().unwrap();
    assert!((19.9..=20.05).contains(&first_t), "{first_t}");
    let pressures = names[..10]
        .iter()
        .filter(|n| n.starts_with("UnitBrakeCommand_02.PressureCar"))
        .count();
    assert!(pressures >= 3, "{names:?}");
    // Nothing moves before the fault.
    let o = run(&["diff", &clean, &fault, "--to", "19.9"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // A tolerance wide enough for every signal, and the unpaired frames still tell.
    let o = run(&["diff", &clean, &fault, "--tolerance", "*=1000"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        out.contains("only in A") && !out.contains("ElectricBrakeFeedback_03.ForceAchieved"),
        "{out}"
    );
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let d = tempfile::tempdir().unwrap();
    let a = capture(d.path(), "a.log", &[]);
    let junk = d.path().join("junk.log");
    std::fs::write(&junk, "hello world\n").unwrap();
    let bin = d.path().join("x.blf");
    std::fs::write(&bin, "not a blf").unwrap();
    let zero = d.path().join("long.asc");
    std::fs::write(&zero, vec![b'0'; 10_000]).unwrap();
    for (args, says) in [
        (vec!["diff", &a, "/nonexistent.log"], "cannot open"),
        (vec!["diff", &a, "a.pcap"], "extension"),
        (vec!["diff", &a, junk.to_str().unwrap()], "line 1"),
        (vec!["diff", &a, bin.to_str().unwrap()], "not a BLF"),
        (vec!["diff", &a, zero.to_str().unwrap()], "longer than"),
        (
            vec!["diff", &a, &a, "--tolerance", "Nope=1"],
            "no such signal",
        ),
        (vec!["diff", &a, &a, "--tolerance", "Speed"], "SIGNAL=VALUE"),
        (vec!["diff", &a, &a, "--tolerance", "Speed=-1"], "≥ 0"),
        (
            vec!["diff", &a, &a, "--time-tolerance", "nan"],
            "time-tolerance",
        ),
        (
            vec!["diff", &a, &a, "--from", "5", "--to", "1"],
            "from < to",
        ),
    ] {
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
