//! The files and reports the commands write: the per-step CSV, the node's report in text and
//! JSON.

use super::InputError;
use anyhow::{Context, Result};
use emu_brake::model::Model;
use emu_brake::model::simulator::{self, Outcome, RunSpec};
use emu_brake::node::canopen::{State, role_of_node};
use emu_brake::shell::atomic::AtomicFile;
use emu_brake::shell::run::RunReport;
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// An output file of the user's choosing, written whole or not at all (`shell::atomic`): a
/// path that cannot be created is the user's error (exit 2), a write that fails the system's
/// (exit 1), each naming the file.
pub fn create(path: &Path, what: &str) -> Result<AtomicFile> {
    create_with_suffix(path, what, ".tmp")
}

/// As `create`, its temporary file ending in `suffix` (a plot's backend goes by it).
pub fn create_with_suffix(path: &Path, what: &str, suffix: &str) -> Result<AtomicFile> {
    AtomicFile::create_with_suffix(path, suffix)
        .map_err(|e| InputError(format!("cannot create {what} `{}`: {e}", path.display())).into())
}

/// Puts the file under its name (its writer flushed and dropped before).
pub fn commit(file: AtomicFile) -> Result<()> {
    let name = file.path().display().to_string();
    file.commit().with_context(|| format!("writing `{name}`"))
}

pub fn write_csv(model: &Model, spec: RunSpec, path: &Path) -> Result<Outcome> {
    let mut file = create(path, "CSV file")?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file.file()));
    w.write_record(simulator::csv_columns_of(model))?;
    let mut err: Option<csv::Error> = None;
    let mut row: Vec<f64> = Vec::new();
    let outcome = simulator::run(model, spec, |s| {
        if err.is_some() {
            return;
        }
        s.csv_row(&mut row);
        if let Err(e) = w.write_record(row.iter().map(|x| emu_brake::wire::tidy(*x).to_string())) {
            err = Some(e);
        }
    });
    if let Some(e) = err {
        return Err(e).with_context(|| format!("writing `{}`", path.display()));
    }
    w.flush()
        .with_context(|| format!("writing `{}`", path.display()))?;
    drop(w);
    commit(file)?;
    Ok(outcome)
}

pub fn write_rows(path: &Path, columns: &[String], rows: &[Vec<f64>]) -> Result<()> {
    let mut file = create(path, "CSV file")?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file.file()));
    let written = (|| -> Result<()> {
        w.write_record(columns)?;
        for r in rows {
            w.write_record(r.iter().map(|x| emu_brake::wire::tidy(*x).to_string()))?;
        }
        Ok(w.flush()?)
    })();
    written.with_context(|| format!("writing `{}`", path.display()))?;
    drop(w);
    commit(file)
}

/// Every step of a run as `simulate --csv` rows.
pub fn trace_rows(model: &Model, spec: RunSpec) -> (Outcome, Vec<Vec<f64>>) {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let o = simulator::run(model, spec, |s| {
        let mut r = Vec::new();
        s.csv_row(&mut r);
        rows.push(r);
    });
    (o, rows)
}

pub fn node_report_json(r: &RunReport) -> serde_json::Value {
    let roles: Vec<_> = r
        .tasks
        .iter()
        .map(|t| {
            json!({
                "name": t.role.role,
                "ticks": t.ticks,
                "late_ticks": t.latency.late,
                "missed_ticks": t.latency.missed,
                "dead_ticks": t.role.ticks_dead,
                "host_stalls": t.role.host_stalls,
                "e2e": t.role.e2e,
                "events": t.role.events,
                "missing_at_end": t.role.missing_at_end,
                "faulty_at_end": t.role.faulty_at_end,
                "forged_acted": t.forged_acted,
                "intrusions": t.role.intrusions,
                "canopen": t.role.canopen,
                "port": t.port,
                "error": t.error.as_ref().map(ToString::to_string),
            })
        })
        .collect();
    json!({
        "consist": r.consist,
        "stopped": r.stopped,
        "shutdown": r.shutdown,
        "stop_distance_m": r.stop_distance_m,
        "stop_time_s": r.stop_time_s,
        "applied_at_s": r.applied_at_s,
        "node_time_s": r.node_time_s,
        "wall_s": r.wall_s,
        "cpu_s": r.cpu_s,
        "rss_kb": { "start": r.rss_kb.0, "end": r.rss_kb.1 },
        "injected": r.injected,
        "cpu_ms_per_node_s": 1000.0 * r.cpu_s / r.node_time_s.max(1e-9),
        "latency_us": {
            "p50": r.latency.quantile(0.5),
            "p99": r.latency.quantile(0.99),
            "max": r.latency.max_us,
            "ticks": r.latency.count,
            "wakes_past_period": r.latency.past_period,
        },
        "latency_hist_us": r.latency.sparse(),
        "missed_ticks": r.missed_ticks,
        "late_ticks": r.late_ticks,
        "kept_real_time": r.kept_real_time(),
        "frames": { "sent": r.ports.sent, "received": r.ports.received, "tx_retries": r.ports.tx_retries,
                    "tx_dropped": r.ports.tx_dropped, "rx_lost": r.ports.rx_lost,
                    "error_frames": r.ports.error_frames, "bus_off": r.ports.bus_off,
                    "on_bus": r.monitor.received },
        "e2e_rejections": {
            "repeated": r.e2e.repeated,
            "out_of_sequence": r.e2e.out_of_sequence,
            "lost_frames": r.e2e.lost_frames,
            "crc_or_data_id": r.e2e.crc_or_data_id,
            "implausible": r.e2e.implausible,
            "unauthentic": r.e2e.unauthentic,
            "stale": r.e2e.stale,
            "timed_out": r.e2e.timed_out,
        },
        "e2e_ok": r.e2e.ok,
        "forged_acted": r.forged_acted,
        "intrusions": r.intrusions,
        "roles": roles,
    })
}

fn e2e_line(c: &emu_brake::wire::e2e::Counts) -> String {
    format!(
        "E2E: ok {}, rejected: repeated {}, out of sequence {} ({} frames lost), CRC/Data ID {}, implausible {}, unauthentic {}, stale {}, timeouts {}",
        c.ok,
        c.repeated,
        c.out_of_sequence,
        c.lost_frames,
        c.crc_or_data_id,
        c.implausible,
        c.unauthentic,
        c.stale,
        c.timed_out
    )
}

/// The nodes' NMT states at the end, and the emergencies the CCU heard.
fn canopen_lines(r: &RunReport) -> Vec<String> {
    let nodes: Vec<_> = r
        .tasks
        .iter()
        .filter_map(|t| t.role.canopen.as_ref())
        .collect();
    if nodes.is_empty() {
        return Vec::new();
    }
    let not_op: Vec<String> = r
        .tasks
        .iter()
        .filter_map(|t| Some((t.role.role, t.role.canopen.as_ref()?)))
        .filter(|(_, c)| c.state != State::Operational)
        .map(|(role, c)| format!("{role} (node {}) {:?}", c.node, c.state))
        .collect();
    let mut out = vec![if not_op.is_empty() {
        format!(
            "CANopen: all {} nodes here operational at the end",
            nodes.len()
        )
    } else {
        format!("CANopen: NOT OPERATIONAL at the end: {}", not_op.join(", "))
    }];
    for c in &nodes {
        for h in c.heard.iter().filter(|h| h.emergencies > 0) {
            let role =
                role_of_node(h.node).map_or_else(|| format!("node {}", h.node), |r| r.to_string());
            out.push(format!(
                "CANopen: EMCY heard from {role} (node {}): {} frames, the last 0x{:04X} (unauthenticated)",
                h.node,
                h.emergencies,
                h.last_emcy.unwrap_or(0)
            ));
        }
    }
    out
}

pub fn print_node_report(r: &RunReport) -> Result<()> {
    let mut out = std::io::stdout().lock();
    if r.stopped {
        writeln!(
            out,
            "node: stopped in {:.1} m, {:.2} s after the brake application",
            r.stop_distance_m, r.stop_time_s
        )?;
    } else if r.shutdown {
        writeln!(
            out,
            "node: shut down on a signal at {:.1} m; safe state sent",
            r.stop_distance_m
        )?;
    } else {
        writeln!(
            out,
            "node: NOT STOPPED by the time limit, at {:.1} m",
            r.stop_distance_m
        )?;
    }
    writeln!(
        out,
        "tick wake latency: p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs over {} ticks; missed ticks {}",
        r.latency.quantile(0.5),
        r.latency.quantile(0.99),
        r.latency.max_us,
        r.latency.count,
        r.missed_ticks
    )?;
    writeln!(
        out,
        "frames: sent {}, received {}, on the bus {}, tx retries {}, tx dropped {}, rx lost {}, error frames {}",
        r.ports.sent,
        r.ports.received,
        r.monitor.received,
        r.ports.tx_retries,
        r.ports.tx_dropped,
        r.ports.rx_lost,
        r.ports.error_frames
    )?;
    writeln!(out, "{}", e2e_line(&r.e2e))?;
    for l in r.intrusion_lines() {
        writeln!(out, "{l}")?;
    }
    if let Some(w) = r.realtime_warning() {
        writeln!(out, "{w}")?;
    }
    for l in canopen_lines(r) {
        writeln!(out, "{l}")?;
    }
    for t in &r.tasks {
        let name = t.role.role;
        let (late, missed) = (t.latency.late, t.latency.missed);
        if late + missed > 0 {
            writeln!(
                out,
                "  {name}: timing: {} ticks, {late} late, {missed} missed ({} with the whole bus silent, in {} host stalls)",
                t.ticks, t.role.ticks_dead, t.role.host_stalls
            )?;
        }
        for e in &t.role.events {
            writeln!(out, "  {name}: {e}")?;
        }
        for node in &t.role.missing_at_end {
            writeln!(out, "  {name}: at the end: node {node} missing")?;
        }
        for node in &t.role.faulty_at_end {
            writeln!(out, "  {name}: at the end: node {node} faulty")?;
        }
        if let Some(e) = &t.error {
            writeln!(out, "  {name}: ERROR {e}")?;
        }
    }
    Ok(())
}
