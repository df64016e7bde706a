//! Scenarios: the file read and checked, `scenario --to-candump` (a log for canplayer), and the
//! verdicts of its expectations: a PASS or FAIL line each, and the JUnit report that CI servers
//! read (testsuite = the scenario, testcase = an expectation).

use super::InputError;
use anyhow::{Context, Result};
use clap::Args;
use emu_brake::analysis::verdict::{self, Expectation, Verdict};
use emu_brake::config::ConfigError;
use emu_brake::config::scenario::ScenarioFile;
use emu_brake::model::consist::Consist;
use emu_brake::node::driver::Driver;
use emu_brake::shell::capture::CaptureWriter;
use emu_brake::wire::candump::LogFrame;
use emu_brake::wire::frame::TxCounters;
use emu_brake::wire::sig;
use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
use std::io::Write;
use std::path::Path;
use std::path::PathBuf;
use std::time::Duration;

/// The verdicts of a run's expectations. A run that a signal ended is not judged: every
/// expectation fails as "not judged", since what it measures ran only in part (a half run's "wire
/// clean" would pass, and its stop is the safe state's).
pub fn judged(
    report: &emu_brake::shell::run::RunReport,
    expect: &[Expectation],
    first_fault_s: Option<f64>,
) -> Vec<Verdict> {
    if expect.is_empty() {
        return Vec::new();
    }
    let events = report.events();
    let ev = verdict::Evidence {
        stopped: report.stopped,
        stop_distance_m: report.stop_distance_m,
        stop_time_s: report.stop_time_s,
        e2e: &report.e2e,
        events: &events,
        first_fault_s,
        frames: &report.kept,
    };
    let verdicts = verdict::judge(expect, &ev);
    if !report.shutdown {
        return verdicts;
    }
    let t = report.node_time_s;
    let not_judged = |v: Verdict| Verdict {
        pass: false,
        measured: format!(
            "not judged: a signal ended the run at {t:.2} s (by then: {})",
            v.measured
        ),
        ..v
    };
    verdicts.into_iter().map(not_judged).collect()
}

/// Prints one line per expectation (of a run a signal ended, `interrupted`); gives whether all
/// passed.
pub fn print(verdicts: &[Verdict], interrupted: bool) -> Result<bool> {
    let mut out = std::io::stdout().lock();
    for v in verdicts {
        let tag = match (interrupted, v.pass) {
            (true, _) => "OPEN",
            (false, true) => "PASS",
            (false, false) => "FAIL",
        };
        writeln!(
            out,
            "{tag}  {}: {} (expected {})",
            v.name, v.measured, v.expected
        )?;
    }
    let failed: Vec<&str> = verdicts
        .iter()
        .filter(|v| !v.pass)
        .map(|v| v.name.as_str())
        .collect();
    if interrupted {
        writeln!(
            out,
            "verdict: NOT JUDGED, a signal ended the run before its end: {} expectations left open",
            verdicts.len()
        )?;
    } else if failed.is_empty() {
        writeln!(
            out,
            "verdict: PASS, {} of {} expectations met",
            verdicts.len(),
            verdicts.len()
        )?;
    } else {
        writeln!(
            out,
            "verdict: FAIL, {} of {} expectations not met: {}",
            failed.len(),
            verdicts.len(),
            failed.join(", ")
        )?;
    }
    Ok(failed.is_empty())
}

/// The JUnit XML of one scenario's verdicts; of a run a signal ended (`interrupted`), every
/// case is an error, not a failure: nothing was judged.
pub fn junit_xml(
    suite: &str,
    verdicts: &[Verdict],
    wall: Duration,
    interrupted: bool,
) -> Result<String> {
    let mut report = Report::new("emu-brake");
    let mut ts = TestSuite::new(suite);
    for v in verdicts {
        let status = if interrupted {
            let mut s = TestCaseStatus::non_success(NonSuccessKind::Error);
            s.set_message(v.measured.clone())
                .set_type("run interrupted");
            s
        } else if v.pass {
            TestCaseStatus::success()
        } else {
            let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
            s.set_message(format!("measured {}; expected {}", v.measured, v.expected))
                .set_type("expectation not met");
            s
        };
        let mut case = TestCase::new(v.name.as_str(), status);
        case.set_classname(suite).set_system_out(format!(
            "expected: {}\nmeasured: {}\n",
            v.expected, v.measured
        ));
        ts.add_test_case(case);
    }
    ts.set_time(wall);
    report.add_test_suite(ts);
    Ok(report.to_string()?)
}

pub fn write_junit(
    path: &Path,
    suite: &str,
    verdicts: &[Verdict],
    wall: Duration,
    interrupted: bool,
) -> Result<()> {
    let xml = junit_xml(suite, verdicts, wall, interrupted)?;
    write_whole(path, "JUnit file", xml.as_bytes())
}

/// A file of the user's naming, whole or not at all (exit 2 if it cannot be created, 1 if the
/// system fails the write).
fn write_whole(path: &Path, what: &str, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let mut f = super::output::create(path, what)?;
    f.file()
        .write_all(bytes)
        .with_context(|| format!("writing `{}`", path.display()))?;
    super::output::commit(f)
}

#[derive(Args)]
pub struct ScenarioArgs {
    /// The timeline (TOML): `end_s` and `[[step]]`s of `t_s` and `level`.
    pub file: PathBuf,
    /// The candump -L log to write.
    #[arg(long)]
    pub to_candump: PathBuf,
    /// The interface name in the log.
    #[arg(long, default_value = "vcan0")]
    pub iface: String,
}

pub fn read_scenario(path: &Path) -> Result<ScenarioFile> {
    let text = super::params::read_bounded(path, "scenario")?;
    emu_brake::config::scenario::parse_file(&text)
        .with_context(|| format!("in scenario `{}`", path.display()))
}

/// The run's parameters: the command line's, with the scenario's `[train]` filled in. A command
/// line that gives another preset, file, consist or speed than the train's is refused, naming
/// both: the expectations were written for that train.
pub fn with_train(
    a: &super::params::ParamArgs,
    scenario: Option<(&Path, &ScenarioFile)>,
) -> Result<super::params::ParamArgs> {
    let Some((path, Some(t))) = scenario.map(|(p, f)| (p, f.train.as_ref())) else {
        return Ok(a.clone());
    };
    let mut out = a.clone();
    let clash = |flag: &str, given: String, key: &str, train: String| -> anyhow::Error {
        InputError(format!(
            "{flag} {given} contradicts the scenario `{}`'s [train] {key} = {train}; leave {flag} out or give the same",
            path.display()
        ))
        .into()
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let config = t.config.as_ref().map(|c| dir.join(c));
    match (&a.preset, &a.config, &t.preset, &config) {
        (Some(g), _, Some(p), _) if g != p => {
            return Err(clash("--preset", g.clone(), "preset", format!("{p:?}")));
        }
        (Some(g), _, None, Some(c)) => {
            return Err(clash(
                "--preset",
                g.clone(),
                "config",
                format!("{:?}", c.display()),
            ));
        }
        (_, Some(g), Some(p), _) => {
            return Err(clash(
                "--config",
                g.display().to_string(),
                "preset",
                format!("{p:?}"),
            ));
        }
        (_, Some(g), _, Some(c))
            if std::fs::canonicalize(g).ok() != std::fs::canonicalize(c).ok() =>
        {
            return Err(clash(
                "--config",
                g.display().to_string(),
                "config",
                format!("{:?}", c.display()),
            ));
        }
        _ => {}
    }
    if a.preset.is_none() && a.config.is_none() {
        out.preset = t.preset.clone();
        out.config = config;
    }
    check_consist(a.consist.as_deref(), t, &out, &clash)?;
    out.consist = out.consist.or(t.consist.clone());
    if let (Some(g), Some(v)) = (a.v0, t.v0_kmh)
        && g != v
    {
        return Err(clash("--v0", g.to_string(), "v0_kmh", v.to_string()));
    }
    out.v0 = out.v0.or(t.v0_kmh);
    Ok(out)
}

/// `--consist` against the train's consist: its own, or its parameter set's; compared as
/// trains, not strings.
fn check_consist(
    given: Option<&str>,
    t: &emu_brake::config::scenario::Train,
    out: &super::params::ParamArgs,
    clash: &dyn Fn(&str, String, &str, String) -> anyhow::Error,
) -> Result<()> {
    let Some(g) = given else { return Ok(()) };
    let train = match &t.consist {
        Some(c) => c.clone(),
        None => super::params::base_params(
            out.preset.as_deref(),
            out.config.as_deref(),
            "paper-tm-mmt",
        )?
        .consist
        .to_string(),
    };
    let code = |c: &str| Consist::parse(c).map(|c| c.code());
    if code(g).map_err(ConfigError::from)? != code(&train).map_err(ConfigError::from)? {
        return Err(clash(
            "--consist",
            g.to_string(),
            "consist (or its parameter set's)",
            format!("{train:?}"),
        ));
    }
    Ok(())
}

pub fn scenario(a: ScenarioArgs) -> Result<()> {
    super::outputs::check(&[super::outputs::capture("--to-candump", &a.to_candump)])?;
    let s = read_scenario(&a.file)?.scenario;
    let msg = emu_brake::node::ids::message(Some(sig::driver_command::FIRST_ID), "DriverCommand")?;
    let mut tx = TxCounters::default();
    let cycle = f64::from(msg.cycle_ms) / 1000.0;
    // The log in the format of its extension, as `run --candump` writes it.
    let mut w = CaptureWriter::create(&a.to_candump).map_err(|e| InputError(e.to_string()))?;
    let n = (s.end_s / cycle).floor() as u64;
    for k in 0..=n {
        let t = k as f64 * cycle;
        let f = Driver::command(msg, s.at(t), &mut tx);
        w.write(&LogFrame {
            time_us: Some((t * 1e6).round() as u64),
            iface: a.iface.clone(),
            id: f.id,
            extended: false,
            fd: f.fd,
            data: f.payload().to_vec(),
        });
    }
    w.finish()
        .with_context(|| format!("writing `{}`", a.to_candump.display()))?;
    eprintln!(
        "wrote {} DriverCommand frames ({} ms apart) to {}",
        n + 1,
        cycle * 1000.0,
        a.to_candump.display()
    );
    Ok(())
}
