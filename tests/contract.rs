//! One contract for every input and output (issue 28), checked by one table. Every reader, every
//! writer and every numeric option of the binary has a row; each row runs against the shared
//! corpus of its kind, and each outcome must be the documented one:
//! - exit 2 for a bad input or a bad output path, exit 1 for a failed write (/dev/full), 0 only
//!   where the row says the case is valid;
//! - on an error, one line on stderr, `error: …`, naming the file (or the option) it is about;
//! - no panic, and memory bounded (each run under a 2 GiB address-space limit);
//! - nothing half-written: a failed run leaves no output and no temporary file behind.
//!
//! A new command or option ships with a row here.

mod common;
#[path = "contract/complete.rs"]
mod complete;
#[path = "contract/corpus.rs"]
mod corpus;
use corpus::capture_case;
#[path = "contract/numbers.rs"]
mod numbers;
#[path = "contract/table.rs"]
mod table;
use std::path::{Path, PathBuf};
use std::process::Command;
use table::*;

struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs the binary under a 2 GiB address-space limit: a size field believed is an abort.
fn emu(args: &[String], dir: &Path) -> Outcome {
    let bin = env!("CARGO_BIN_EXE_emu-brake");
    let o = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2097152; exec \"$0\" \"$@\"")
        .arg(bin)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh runs");
    Outcome {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

/// An error's documented shape: exit `code`, one `error:` line naming `what`, no panic.
fn assert_error(row: &str, case: &str, o: &Outcome, code: i32, what: &str) {
    let lines: Vec<&str> = o.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(
        !o.stderr.contains("panicked"),
        "{row} / {case}: a panic: {}",
        o.stderr
    );
    assert_eq!(
        o.code,
        Some(code),
        "{row} / {case}: exit {:?}: {}",
        o.code,
        o.stderr
    );
    let last = lines.last().copied().unwrap_or("");
    assert!(
        last.starts_with("error: "),
        "{row} / {case}: no error line: {}",
        o.stderr
    );
    assert!(
        last.contains(what),
        "{row} / {case}: the error does not name `{what}`: {last}"
    );
    let errors = lines.iter().filter(|l| l.starts_with("error")).count();
    assert_eq!(errors, 1, "{row} / {case}: one error line: {}", o.stderr);
}

fn fill(args: &[&str], input: &Path, dir: &Path) -> Vec<String> {
    let out = dir.join("out");
    let _ = std::fs::create_dir_all(&out);
    args.iter()
        .map(|a| {
            a.replace("{}", &input.display().to_string())
                .replace("OUT", &out.display().to_string())
        })
        .collect()
}

/// Only the files a test laid remain: no output and no temporary file from a failed run.
fn assert_nothing_written(row: &str, case: &str, dir: &Path, before: &[PathBuf]) {
    let now = listing(dir);
    let new: Vec<_> = now.iter().filter(|p| !before.contains(p)).collect();
    assert!(new.is_empty(), "{row} / {case}: left behind {new:?}");
}

fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            v.extend(listing(&p));
        }
        v.push(p);
    }
    v.sort();
    v
}

#[test]
fn every_reader_keeps_the_contract_on_every_case() {
    let dir = tempfile::tempdir().unwrap();
    for r in READERS {
        for (case, text) in CAPTURE_CASES {
            let input = capture_case(dir.path(), case, text, r.ext);
            let before = listing(dir.path());
            let o = emu(&fill(r.args, &input, dir.path()), dir.path());
            if r.valid.contains(case) {
                assert_eq!(o.code, Some(0), "{} / {case}: {}", r.name, o.stderr);
                // Each kind as the contract reads it: the error frame shown, the remote frame
                // counted as skipped, the FD and 29-bit frames decoded as not in the DBC.
                if *case == FRAME_KINDS && r.name.starts_with("decode") && r.ext != "blf" {
                    let shown = ["ERRORFRAME", "(1 entry skipped", "UNKNOWN", "7F1##1"];
                    for s in shown {
                        assert!(
                            o.stdout.contains(s),
                            "{} / {case}: no `{s}`: {}",
                            r.name,
                            o.stdout
                        );
                    }
                }
            } else {
                let name = input.file_name().unwrap().to_string_lossy().into_owned();
                assert_error(r.name, case, &o, 2, &name);
                assert_nothing_written(r.name, case, dir.path(), &before);
            }
            std::fs::remove_file(&input).unwrap();
        }
    }
}

#[test]
fn every_text_reader_keeps_the_contract_on_every_case() {
    let dir = tempfile::tempdir().unwrap();
    for r in TEXT_READERS {
        for (case, text) in TEXT_CASES {
            let input = dir
                .path()
                .join(format!("{}.{}", case.replace(' ', "_"), r.ext));
            std::fs::write(&input, text).unwrap();
            let before = listing(dir.path());
            let o = emu(&fill(r.args, &input, dir.path()), dir.path());
            if r.valid.contains(case) {
                assert_eq!(o.code, Some(0), "{} / {case}: {}", r.name, o.stderr);
                continue;
            }
            let name = input.file_name().unwrap().to_string_lossy().into_owned();
            assert_error(r.name, case, &o, 2, &name);
            assert_nothing_written(r.name, case, dir.path(), &before);
        }
    }
}

/// The files a writer row refers to besides its output: a study, a scenario, a capture.
fn lay_inputs(dir: &Path) {
    let study = "[montecarlo]\nmass_scale = { dist = \"uniform\", min = 1.0, max = 1.1 }\n";
    std::fs::write(dir.join("study.toml"), study).unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::copy(
        format!("{root}/scripts/scenario-tcu-lost.toml"),
        dir.join("s.toml"),
    )
    .unwrap();
    let o = emu(
        &[
            "run".into(),
            "--t-max".into(),
            "2".into(),
            "--candump".into(),
            "base.log".into(),
        ],
        dir,
    );
    assert_eq!(o.code, Some(0), "{}", o.stderr);
}

fn writer_args(w: &Writer, out: &str, dir: &Path) -> Vec<String> {
    let d = dir.display().to_string();
    w.args
        .iter()
        .map(|a| {
            a.replace("{}", out)
                .replace("STUDY", &format!("{d}/study.toml"))
                .replace("SCENARIO", &format!("{d}/s.toml"))
        })
        .collect()
}

#[test]
fn every_writer_checks_its_path_before_the_work_and_fails_by_the_rule() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    lay_inputs(d);
    std::fs::create_dir(d.join("folder")).unwrap();
    for w in WRITERS {
        let long_ok = format!("{}.{}", "n".repeat(254 - w.ext.len()), w.ext);
        let long_bad = format!("{}.{}", "n".repeat(255 - w.ext.len()), w.ext);
        let bad_cases: [(&str, String, i32, &str); 4] = [
            (
                "a folder",
                d.join("folder").display().to_string(),
                2,
                "folder",
            ),
            (
                "a missing folder",
                d.join("no/x").display().to_string() + "." + w.ext,
                2,
                "no/x",
            ),
            (
                "a 256-byte name",
                d.join(&long_bad).display().to_string(),
                2,
                "at most 255",
            ),
            ("/dev/full", "/dev/full".into(), 1, "/dev/full"),
        ];
        for (case, out, code, what) in &bad_cases {
            let before = listing(d);
            let o = emu(&writer_args(w, out, d), d);
            assert_error(w.name, case, &o, *code, what);
            assert_nothing_written(w.name, case, d, &before);
            // Refused before the work: no result was printed first.
            if *code == 2 {
                assert!(
                    o.stdout.is_empty(),
                    "{} / {case}: worked first: {}",
                    w.name,
                    o.stdout
                );
            }
        }
        let ok = d.join(&long_ok);
        let o = emu(&writer_args(w, &ok.display().to_string(), d), d);
        assert_eq!(
            o.code,
            Some(0),
            "{} / a 255-byte name: {}",
            w.name,
            o.stderr
        );
        assert!(ok.is_file(), "{} / a 255-byte name: no file", w.name);
        std::fs::remove_file(&ok).unwrap();
        // A capture's and a figure's format is their extension's; a CSV's and a JUnit file's is not.
        if ["log", "asc", "blf", "png", "svg"].contains(&w.ext) {
            let before = listing(d);
            let wrong = d.join("x.jpg").display().to_string();
            let o = emu(&writer_args(w, &wrong, d), d);
            assert_error(w.name, "a wrong extension", &o, 2, "x.jpg");
            assert_nothing_written(w.name, "a wrong extension", d, &before);
        }
    }
}

#[test]
fn two_outputs_on_one_path_are_refused_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    lay_inputs(d);
    for args in [
        &["run", "--candump", "a.log", "--csv", "a.log"][..],
        &["run", "--candump", "a.log", "--candump", "./a.log"],
        &[
            "montecarlo",
            "--n",
            "2",
            "--study",
            "study.toml",
            "--out",
            "o.png",
            "--plot",
            "o.png",
        ],
        &[
            "simulate",
            "--rail",
            "low",
            "--csv",
            "o.png",
            "--adhesion-plot",
            "o.png",
        ],
    ] {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        let before = listing(d);
        let o = emu(&args, d);
        assert_error(&args.join(" "), "one path", &o, 2, "the same file");
        assert_nothing_written(&args.join(" "), "one path", d, &before);
    }
}

#[test]
fn every_numeric_option_refuses_what_is_not_a_number_in_range() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    lay_inputs(d);
    for (flag, args) in NUMBERS {
        for v in BAD_NUMBERS {
            let a: Vec<String> = args
                .iter()
                .map(|a| {
                    a.replace("{}", v)
                        .replace("STUDY", "study.toml")
                        .replace("BASE", "base.log")
                })
                .collect();
            // A value clap cannot parse is its usage error (exit 2, naming the option too).
            let o = emu(&a, d);
            assert!(!o.stderr.contains("panicked"), "{a:?}: {}", o.stderr);
            assert_eq!(
                o.code,
                Some(2),
                "{a:?} = {v}: exit {:?}: {}",
                o.code,
                o.stderr
            );
            // The error line itself names it (clap's usage lines below it do not count).
            let line = o
                .stderr
                .lines()
                .find(|l| l.starts_with("error"))
                .unwrap_or("");
            let named = flag.split('|').any(|f| line.contains(f));
            assert!(named, "{a:?}: the error does not name {flag}: {}", o.stderr);
        }
    }
}
