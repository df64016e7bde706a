//! Scenarios: the file read and checked, `scenario --to-candump` (a log for canplayer), and the
//! verdicts of its expectations: a PASS or FAIL line each, and the JUnit report that CI servers
//! read (testsuite = the scenario, testcase = an expectation).

use anyhow::{Context, Result};
use clap::Args;
use emu_brake::analysis::verdict::Verdict;
use emu_brake::config::scenario::ScenarioFile;
use emu_brake::node::driver::Driver;
use emu_brake::wire::candump::{LogFrame, write_line};
use emu_brake::wire::frame::TxCounters;
use emu_brake::wire::sig;
use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
use std::io::Write;
use std::path::Path;
use std::path::PathBuf;
use std::time::Duration;

/// Prints one line per expectation; gives whether all passed.
pub fn print(verdicts: &[Verdict]) -> Result<bool> {
    let mut out = std::io::stdout().lock();
    for v in verdicts {
        let tag = if v.pass { "PASS" } else { "FAIL" };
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
    if failed.is_empty() {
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

/// The JUnit XML of one scenario's verdicts.
pub fn junit_xml(suite: &str, verdicts: &[Verdict], wall: Duration) -> Result<String> {
    let mut report = Report::new("emu-brake");
    let mut ts = TestSuite::new(suite);
    for v in verdicts {
        let status = if v.pass {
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

pub fn write_junit(path: &Path, suite: &str, verdicts: &[Verdict], wall: Duration) -> Result<()> {
    let xml = junit_xml(suite, verdicts, wall)?;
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

/// A scenario's patches of rail, which turn adhesion on (on the parameter set's line curve).
pub fn lay_patches(p: &mut emu_brake::config::Params, scenario: Option<&Path>) -> Result<()> {
    let Some(path) = scenario else { return Ok(()) };
    let patches = read_scenario(path)?.rail;
    if !patches.is_empty() {
        p.adhesion.enabled = true;
        p.adhesion.section.extend(patches);
    }
    Ok(())
}

pub fn scenario(a: ScenarioArgs) -> Result<()> {
    let s = read_scenario(&a.file)?.scenario;
    let msg = emu_brake::node::ids::message(Some(sig::driver_command::FIRST_ID), "DriverCommand")?;
    let mut tx = TxCounters::default();
    let cycle = f64::from(msg.cycle_ms) / 1000.0;
    let mut text = String::new();
    let n = (s.end_s / cycle).floor() as u64;
    for k in 0..=n {
        let t = k as f64 * cycle;
        let f = Driver::command(msg, s.at(t), &mut tx);
        write_line(
            &mut text,
            &LogFrame {
                time_us: Some((t * 1e6).round() as u64),
                iface: a.iface.clone(),
                id: f.id,
                extended: false,
                data: f.payload().to_vec(),
            },
        );
    }
    write_whole(&a.to_candump, "candump log", text.as_bytes())?;
    eprintln!(
        "wrote {} DriverCommand frames ({} ms apart) to {}",
        n + 1,
        cycle * 1000.0,
        a.to_candump.display()
    );
    Ok(())
}
