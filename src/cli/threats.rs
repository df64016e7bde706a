//! `threats`: the EN 50159 campaign. Each of the seven threats against each protected message
//! family in turn, by a man in the middle on the virtual bus during a stop, then the replays of
//! recordings (`replays`); a row each: the defence that caught it, the reaction and its latency,
//! the stop against a clean one, and the forged frames acted on (the virtual bus's ledger).

use super::choices::{ClockArg, RowsArg};
use super::node::run_error;
use super::params::{ParamArgs, resolve};
use super::run_config::checked;
use super::{InputError, completed, print_json};
use anyhow::Result;
use clap::Args;
use emu_brake::config::run::RunOptions;
use emu_brake::harness::threat::{Attack, Threat};
use emu_brake::model::Model;
use emu_brake::model::consist::CarKind;
use emu_brake::node::role::DEFAULT_TIMEOUT_TICKS;
use emu_brake::node::scenario::Scenario;
use emu_brake::shell::clock::ClockKind;
use emu_brake::shell::report::RunReport;
use emu_brake::shell::run::run_blocking;
use emu_brake::wire::{MessageDef, e2e, sig};
use rayon::prelude::*;
use serde::Serialize;
use std::io::Write;
use std::sync::Arc;

#[derive(Args)]
pub struct ThreatsArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// When each attack starts, s of node time (it lasts 2 s).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub at: f64,
    /// `virtual` (the default) or `real`: the clock the campaign's runs keep, on the virtual
    /// bus either way (on the real one each stop takes its own time).
    #[arg(long, value_enum, default_value_t = ClockArg::Virtual)]
    pub clock: ClockArg,
    /// `all` (the default), `threats` (the seven threats on each family) or `replays` (the
    /// recordings of the bus replayed).
    #[arg(long, value_enum, default_value_t = RowsArg::All)]
    pub rows: RowsArg,
    /// Print the matrix as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One protected family, by the instance attacked and the message masqueraded as it.
struct Target {
    msg: &'static MessageDef,
    source: &'static MessageDef,
}

#[derive(Debug, Serialize)]
pub(super) struct Row {
    threat: &'static str,
    message: &'static str,
    /// Which checks rejected frames: counter, timeout, CRC/Data ID, plausibility, sequence.
    defences: Vec<&'static str>,
    /// Safety reactions that the clean stop does not have.
    reactions: Vec<String>,
    /// Ticks from the attack's start to the first of them.
    latency_ticks: Option<u64>,
    stop_m: f64,
    clean_m: f64,
    delta_pct: f64,
    forged_acted: u64,
}

fn msg(id: u32) -> Result<&'static MessageDef> {
    MessageDef::by_id(id).ok_or_else(|| anyhow::anyhow!("the DBC has no message {id:#x}"))
}

/// The six protected families, each at its first instance in this train, and a message of
/// the same length to masquerade as it.
fn targets(kinds: &[CarKind]) -> Result<Vec<Target>> {
    let motor = kinds.iter().position(|k| *k == CarKind::Motor).unwrap_or(0);
    let feedback = sig::electric_brake_feedback::IDS
        .get(motor)
        .copied()
        .unwrap_or(sig::electric_brake_feedback::FIRST_ID);
    let status = sig::car_brake_status::IDS
        .get(motor)
        .copied()
        .unwrap_or(sig::car_brake_status::FIRST_ID);
    let pairs = [
        (
            sig::driver_command_auth::FIRST_ID,
            sig::brake_command::FIRST_ID,
        ),
        (
            sig::brake_command::FIRST_ID,
            sig::driver_command_auth::FIRST_ID,
        ),
        (
            sig::unit_brake_command::FIRST_ID,
            sig::vehicle_motion::FIRST_ID,
        ),
        (feedback, status),
        (
            sig::vehicle_motion::FIRST_ID,
            sig::unit_brake_command::FIRST_ID,
        ),
        (sig::node_status::EBCU_IDS[0], sig::node_status::CCU_ID),
    ];
    pairs
        .iter()
        .map(|(t, s)| {
            Ok(Target {
                msg: msg(*t)?,
                source: msg(*s)?,
            })
        })
        .collect()
}

fn attack(threat: Threat, t: &Target, at_s: f64, tick_s: f64, seed: u64) -> Attack {
    let cycle_us = (t.msg.cycle_at(tick_s * 1e3) * 1e3).round() as u64;
    let timeout_us = u64::from(DEFAULT_TIMEOUT_TICKS) * cycle_us;
    let from_us = (at_s * 1e6).round() as u64;
    // Deletion: a burst past the timeout; the others for 2 s.
    let len_us = match threat {
        Threat::Deletion => timeout_us + 2 * cycle_us,
        _ => 2_000_000,
    };
    Attack {
        threat,
        target: t.msg.id,
        from_us,
        until_us: from_us + len_us,
        source: t.source.id,
        delay_us: timeout_us + 3 * cycle_us,
        seed,
    }
}

/// The checks whose counts rose over the clean run's: `sequence` is a freshness value not
/// newer than the last (or, on the desk, a counter), `freshness` one older than the window.
fn defences(c: &e2e::Counts, clean: &e2e::Counts) -> Vec<&'static str> {
    let rose = |a: u64, b: u64| a > b;
    [
        (
            rose(
                c.repeated + c.out_of_sequence,
                clean.repeated + clean.out_of_sequence,
            ),
            "sequence",
        ),
        (rose(c.timed_out, clean.timed_out), "timeout"),
        (rose(c.crc_or_data_id, clean.crc_or_data_id), "CRC/Data ID"),
        (rose(c.implausible, clean.implausible), "plausibility"),
        (rose(c.unauthentic, clean.unauthentic), "MAC"),
        (rose(c.stale, clean.stale), "freshness"),
    ]
    .into_iter()
    .filter_map(|(on, name)| on.then_some(name))
    .collect()
}

/// A row: the run `r` of `what` on `message`, its attack from `from_s`, against `clean`.
pub(super) fn row_of(
    what: &'static str,
    message: &'static str,
    from_s: f64,
    r: &RunReport,
    clean: &RunReport,
    tick_s: f64,
) -> Row {
    let base: Vec<String> = clean
        .events()
        .iter()
        .filter(|e| e.cause.is_safety())
        .map(|e| format!("{} {}", e.role, e.cause.name()))
        .collect();
    let new: Vec<_> = r
        .events()
        .into_iter()
        .filter(|e| {
            e.cause.is_safety() && !base.contains(&format!("{} {}", e.role, e.cause.name()))
        })
        .collect();
    let mut reactions: Vec<String> = new
        .iter()
        .map(|e| format!("{} {}", e.role, e.cause.name()))
        .collect();
    reactions.dedup();
    Row {
        threat: what,
        message,
        defences: defences(&r.e2e, &clean.e2e),
        latency_ticks: new
            .first()
            .map(|e| ((e.t_s - from_s).max(0.0) / tick_s).round() as u64),
        reactions,
        stop_m: r.stop_distance_m,
        clean_m: clean.stop_distance_m,
        delta_pct: 100.0 * (r.stop_distance_m - clean.stop_distance_m) / clean.stop_distance_m,
        // A threat run is on the virtual bus, which always knows; were it not to, the
        // campaign fails rather than pass on a figure nobody measured.
        forged_acted: r.forged_acted.unwrap_or(u64::MAX),
    }
}

pub fn threats(a: ThreatsArgs) -> Result<()> {
    let p = resolve(&a.params)?;
    if !(a.at.is_finite() && a.at >= 0.0 && a.at + 2.0 < p.run.t_max_s) {
        return Err(InputError(format!(
            "--at {}: expected 0 s or later, with 2 s of attack before --t-max {} s",
            a.at, p.run.t_max_s
        ))
        .into());
    }
    let (threat_rows, replay_rows) = (a.rows != RowsArg::Replays, a.rows != RowsArg::Threats);
    let clock: ClockKind = a.clock.into();
    let model = Arc::new(p.model()?);
    let tick_s = 0.01;
    let targets = targets(model.consist.kinds())?;
    check_campaign(&p)?;
    let options = |attack: Option<Attack>| {
        let mut o = RunOptions::virtual_run(
            Scenario::constant(p.run.level, p.run.t_max_s),
            tick_s,
            p.run.v0_kmh,
            p.run.t_max_s,
        );
        o.harness.attack = attack;
        o.clock = clock;
        o
    };
    let clean = clean_stop(&model, options(None), p.run.t_max_s, a.at)?;
    let progress = !a.json && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let threats = if threat_rows { &Threat::ALL[..] } else { &[] };
    let cells: Vec<(usize, Threat, usize, &Target)> = threats
        .iter()
        .enumerate()
        .flat_map(|(i, &th)| targets.iter().enumerate().map(move |(j, t)| (i, th, j, t)))
        .collect();
    // Each row is a run of its own on the virtual clock (the same whichever thread runs it): on
    // every core, in the matrix's order.
    let done = std::sync::atomic::AtomicUsize::new(0);
    let mut rows = cells
        .par_iter()
        .map(|&(i, threat, j, t)| {
            let att = attack(threat, t, a.at, tick_s, (i * 16 + j) as u64 + 1);
            let r = run_blocking(model.clone(), checked(options(Some(att)))?).map_err(run_error)?;
            let r = completed(r, || {
                format!("the run of {} on {}", threat.name(), t.msg.name)
            })?;
            let from_s = att.from_us as f64 / 1e6;
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if progress {
                eprint!("\rthreats: {n} of {}", cells.len());
            }
            Ok(row_of(
                threat.name(),
                t.msg.name,
                from_s,
                &r,
                &clean,
                tick_s,
            ))
        })
        .collect::<Result<Vec<Row>>>()?;
    if replay_rows {
        rows.extend(super::replays::rows(&model, &options(None), &clean, a.at)?);
    }
    if a.json {
        print_json(&rows)?;
        let forged = total_forged(&rows);
        if forged > 0 {
            anyhow::bail!("{forged} forged frames were acted on: a forged frame steered the train");
        }
        return Ok(());
    }
    if progress {
        eprintln!();
    }
    print_matrix(&rows, &clean)
}

/// The campaign's clean stop, refused if it does not stop in time or stops before the attack
/// ends.
fn clean_stop(model: &Arc<Model>, o: RunOptions, t_max_s: f64, at: f64) -> Result<RunReport> {
    let clean = run_blocking(model.clone(), checked(o)?).map_err(run_error)?;
    let clean = completed(clean, || "the clean stop".into())?;
    if !clean.stopped {
        return Err(InputError(format!(
            "the clean run does not stop within --t-max {} s: the campaign judges each threat by its stop; expected a --t-max the stop fits in",
            t_max_s
        ))
        .into());
    }
    if at + 2.0 > clean.stop_time_s {
        return Err(InputError(format!(
            "--at {}: the clean run stops at {:.2} s, and the 2 s attack must end by then; expected --at {:.2} or earlier",
            at,
            clean.stop_time_s,
            clean.stop_time_s - 2.0
        ))
        .into());
    }
    Ok(clean)
}

/// The forged frames acted on in all rows; a row that could not say (`u64::MAX`) keeps the
/// total at `u64::MAX` rather than wrap it to a pass.
fn total_forged(rows: &[Row]) -> u64 {
    rows.iter()
        .fold(0u64, |all, r| all.saturating_add(r.forged_acted))
}

/// A campaign that could test nothing is refused: a level that does not stop. (An attack from
/// the first tick is a campaign like any other: every frame is authenticated from the first.)
fn check_campaign(p: &emu_brake::config::Params) -> Result<()> {
    if p.run.level == emu_brake::model::curves::BrakeLevel::Release {
        return Err(InputError(
            "--level REL: the campaign judges each threat by its stop, and REL does not stop; expected 1N to 7N or EB".into(),
        )
        .into());
    }
    Ok(())
}

fn print_matrix(rows: &[Row], clean: &RunReport) -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "EN 50159 threats, each 2 s long from the attack start, against a clean stop of {:.1} m",
        clean.stop_distance_m
    )?;
    writeln!(
        out,
        "| threat | message | caught by | reaction (latency, ticks) | stop, m (Δ %) | forged acted on |"
    )?;
    writeln!(out, "| --- | --- | --- | --- | --- | --- |")?;
    for r in rows {
        let reaction = match (&r.reactions[..], r.latency_ticks) {
            ([], _) => "none".to_string(),
            (x, Some(l)) => format!("{} ({l})", x.join(", ")),
            (x, None) => x.join(", "),
        };
        let caught = if r.defences.is_empty() {
            "-".to_string()
        } else {
            r.defences.join(", ")
        };
        writeln!(
            out,
            "| {} | {} | {caught} | {reaction} | {:.1} ({:+.2}) | {} |",
            r.threat, r.message, r.stop_m, r.delta_pct, r.forged_acted
        )?;
    }
    let forged = total_forged(rows);
    writeln!(out, "forged frames acted on, in all: {forged}")?;
    if forged > 0 {
        anyhow::bail!("{forged} forged frames were acted on: a forged frame steered the train");
    }
    Ok(())
}
