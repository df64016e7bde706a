//! The campaign's replay rows (issue 29): what a recording of the bus does, where no frame can
//! be forged without the key. Each is a run of the campaign's stop on the virtual bus:
//!
//! - **this run's recording, 1, 2 or 3 ticks late**: the man in the middle records every frame
//!   on every ID as the bus goes and sends each again that much later, from `--at`, for 2 s;
//! - **the same, with a sender stalled**: the vehicle stalls 200 ms in the middle of it, so
//!   that the recording plays into a silence;
//! - **another run's capture, in phase from the first tick**: a clean run's capture injected at
//!   its own times, before and as every sender first speaks (another session);
//! - **a masquerader without the key**: the capture of a run under another master key and the
//!   same session, in phase.

use super::node::run_error;
use super::run_config::checked;
use super::threats::{Row, row_of};
use super::{InputError, completed};
use anyhow::Result;
use emu_brake::config::run::{InjectLog, RunOptions};
use emu_brake::harness::lateness::StallSpec;
use emu_brake::harness::threat::{Attack, Threat};
use emu_brake::model::Model;
use emu_brake::node::RoleId;
use emu_brake::node::keys::Keys;
use emu_brake::shell::capture::CaptureReader;
use emu_brake::shell::report::RunReport;
use emu_brake::shell::run::run_blocking;
use emu_brake::wire::secoc::Key;
use std::path::Path;
use std::sync::Arc;

/// The session the masquerader's run and its target share (the key is what differs).
const SHARED_SESSION: u64 = 0x5EC0C;

/// A man in the middle replaying the whole bus `ticks` late from `at_s`, for 2 s.
fn replay(at_s: f64, tick_s: f64, ticks: u64) -> Attack {
    let from_us = (at_s * 1e6).round() as u64;
    Attack {
        threat: Threat::Replay,
        target: 0,
        from_us,
        until_us: from_us + 2_000_000,
        source: 0,
        delay_us: ticks * (tick_s * 1e6).round() as u64,
        seed: 1,
    }
}

/// A clean run's capture to `path`, `keys` and `session` as given; the capture to inject in
/// phase: its first frame (its sender's first tick) at the first tick of the run it goes into
/// (on the real clock a capture's times are Unix times).
fn record(
    model: &Arc<Model>,
    mut o: RunOptions,
    path: &Path,
    keys: Keys,
    session: Option<u64>,
) -> Result<InjectLog> {
    let tick_us = (o.tick_s * 1e6).round() as u64;
    o.record.captures = vec![path.to_path_buf()];
    o.keys = keys;
    o.session = session;
    let r = run_blocking(model.clone(), checked(o)?).map_err(run_error)?;
    completed(r, || format!("the recording {}", path.display()))?;
    let first = CaptureReader::open(path)
        .map_err(|e| InputError(e.to_string()))?
        .next()
        .and_then(Result::ok)
        .and_then(|f| f.time_us)
        .ok_or_else(|| InputError(format!("the recording {}: no frame", path.display())))?;
    Ok(InjectLog {
        path: path.to_path_buf(),
        t0_us: first.saturating_sub(tick_us),
    })
}

fn judged(
    model: &Arc<Model>,
    o: RunOptions,
    what: &'static str,
    clean: &RunReport,
    (from_s, tick_s): (f64, f64),
) -> Result<Row> {
    let r = run_blocking(model.clone(), checked(o)?).map_err(run_error)?;
    let r = completed(r, || format!("the run of {what}"))?;
    Ok(row_of(what, "every ID", from_s, &r, clean, tick_s))
}

/// The replay rows, each judged against `clean`; `base` is the campaign's clean run's options.
pub(super) fn rows(
    model: &Arc<Model>,
    base: &RunOptions,
    clean: &RunReport,
    at_s: f64,
) -> Result<Vec<Row>> {
    let tick_s = base.tick_s;
    let dir = tempfile::tempdir()
        .map_err(|e| InputError(format!("a folder for the campaign's recordings: {e}")))?;
    let mut rows = Vec::new();
    let late = [
        "replay, 1 tick late",
        "replay, 2 ticks late",
        "replay, 3 ticks late",
    ];
    for (d, what) in (1..=3).zip(late) {
        let mut o = base.clone();
        o.harness.attack = Some(replay(at_s, tick_s, d));
        rows.push(judged(model, o, what, clean, (at_s, tick_s))?);
    }
    let mut o = base.clone();
    o.harness.attack = Some(replay(at_s, tick_s, 1));
    o.harness.stalls = vec![StallSpec {
        who: Some(RoleId::Vehicle),
        at_s: at_s + 0.5,
        ms: 200.0,
    }];
    let what = "replay, 1 tick late, the vehicle stalled 200 ms";
    rows.push(judged(model, o, what, clean, (at_s, tick_s))?);
    let other = dir.path().join("other-run.log");
    let mut o = base.clone();
    o.harness.inject = Some(record(model, base.clone(), &other, Keys::demo(), None)?);
    let what = "another run's capture, in phase from the first tick";
    rows.push(judged(model, o, what, clean, (0.0, tick_s))?);
    let keyless = dir.path().join("other-key.log");
    let other_key = Keys::new(Some(Key([0x5A; 16])), Vec::new());
    let mut o = base.clone();
    o.session = Some(SHARED_SESSION);
    let shared = Some(SHARED_SESSION);
    o.harness.inject = Some(record(model, base.clone(), &keyless, other_key, shared)?);
    let what = "a masquerader without the key (same session), in phase";
    rows.push(judged(model, o, what, clean, (0.0, tick_s))?);
    Ok(rows)
}
