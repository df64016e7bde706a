//! Helpers for tests that drive the real `emu-brake` binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_emu-brake"))
}

pub fn run(args: &[&str]) -> Output {
    bin()
        .args(args)
        .output()
        .expect("the emu-brake binary runs")
}

/// Writes `text` to `name` in `dir` and gives its path: an input file for a test.
pub fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("the test's input file is written");
    path
}

pub fn ok_stdout(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "emu-brake {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).expect("utf-8 output")
}

pub fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok_stdout(args)).expect("valid JSON on stdout")
}

/// The CSV a run wrote: its header and its rows as numbers.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).expect("CSV exists");
    let header = r
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.expect("record")
                .iter()
                .map(|f| f.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

/// `simulate` of the paper's Fig. 4 train at EB from `v0` km/h, with more arguments.
pub fn paper_eb<'a>(v0: &'a str, more: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "simulate",
        "--preset",
        "paper-tm-mmt",
        "--level",
        "EB",
        "--v0",
        v0,
    ];
    a.extend_from_slice(more);
    a
}

/// The last line of `emu-brake decode`'s output that decodes message `name`.
pub fn last_decoded<'a>(decoded: &'a str, name: &str) -> &'a str {
    let needle = format!(" {name} ");
    decoded
        .lines()
        .rfind(|l| l.contains(&needle))
        .unwrap_or_else(|| panic!("no {name} in the capture"))
}

/// A run's events that are safety reactions, as "ROLE cause": all but the application, the
/// standstill and an EB latched because the handle asked for it.
pub fn safety_events(report: &serde_json::Value) -> Vec<String> {
    report["roles"]
        .as_array()
        .expect("roles")
        .iter()
        .flat_map(|r| {
            r["events"]
                .as_array()
                .expect("events")
                .iter()
                .filter(|e| e["why"] != "Handle")
                .map(move |e| format!("{} {}", r["name"], e["cause"]))
        })
        .filter(|e| {
            ![
                "brake_applied",
                "standstill",
                "train_formed",
                "train_taken",
                "eb_released",
            ]
            .iter()
            .any(|c| e.ends_with(&format!("\"{c}\"")))
        })
        .collect()
}

/// A candump/ASC/BLF capture (by `name`'s extension) in `dir` of the paper's train, 7N from
/// 120 km/h on the virtual bus, with more run options (a `--fault`).
pub fn capture_7n(dir: &Path, name: &str, more: &[&str]) -> PathBuf {
    let p = dir.join(name);
    let mut args = vec![
        "run",
        "--preset",
        "paper-tm-mmt",
        "--v0",
        "120",
        "--level",
        "7N",
        "--candump",
        p.to_str().expect("a UTF-8 path"),
    ];
    args.extend_from_slice(more);
    ok_stdout(&args);
    p
}

/// The issue 15 stop: validation-4m4t at 7N from 100 km/h.
pub const VALIDATION_7N: [&str; 6] = [
    "--preset",
    "validation-4m4t",
    "--v0",
    "100",
    "--level",
    "7N",
];

/// `cmd`, the issue 15 stop, then `more`.
pub fn validation_7n_args<'a>(cmd: &'a str, more: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![cmd];
    v.extend_from_slice(&VALIDATION_7N);
    v.extend_from_slice(more);
    v
}

/// The suite's python (`.cache/venv`, which scripts/test.sh makes from
/// tests/python/requirements.txt), or `EMU_BRAKE_PYTHON`; `with` names what the test needs of it.
pub fn python(with: &str) -> PathBuf {
    let p = std::env::var_os("EMU_BRAKE_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".cache/venv/bin/python")
        });
    assert!(
        p.exists(),
        "no python with {with} at {} (run scripts/test.sh, or set EMU_BRAKE_PYTHON)",
        p.display()
    );
    p
}

/// Every event of `role` (the report's name) with this cause.
pub fn events<'a>(j: &'a serde_json::Value, role: &str, cause: &str) -> Vec<&'a serde_json::Value> {
    (j["roles"].as_array().expect("roles").iter())
        .filter(|r| r["name"] == role)
        .flat_map(|r| r["events"].as_array().expect("events"))
        .filter(|e| e["cause"] == cause)
        .collect()
}

/// The trains the CCU formed, in order (`run --consist auto`).
pub fn formed(j: &serde_json::Value) -> Vec<String> {
    events(j, "CCU", "train_formed")
        .iter()
        .map(|e| e["consist"].as_str().unwrap().to_string())
        .collect()
}

/// The vehicle's standstills, m.
pub fn stops(j: &serde_json::Value) -> Vec<f64> {
    events(j, "vehicle", "standstill")
        .iter()
        .map(|e| e["x_m"].as_f64().unwrap())
        .collect()
}

/// `simulate`'s EB stop of `consist` from 120 km/h, m.
pub fn simulate_eb_120(consist: &str) -> f64 {
    let j = json(&[
        "simulate",
        "--consist",
        consist,
        "--v0",
        "120",
        "--level",
        "EB",
        "--json",
    ]);
    j["stop_distance_m"].as_f64().expect("a stop")
}
