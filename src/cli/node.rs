//! `run`: the node's options as clap reads them, the run, and its report and verdicts.

use super::choices::{ClockArg, NmtArg, PhasesArg, RailArg, SocketsArg, SyncByArg, TickSourceArg};
use super::output::{node_report_json, print_node_report, write_rows};
use super::params::ParamArgs;
use super::run_config::{Format, Realtime, RunConfig};
use super::{InputError, print_json};
use anyhow::Result;
use clap::Args;
use emu_brake::shell::run::{RunError, run_blocking};
use std::path::PathBuf;

#[derive(Args)]
pub struct NodeArgs {
    /// `virtual` (in-process) or a SocketCAN interface (vcan0, can0).
    #[arg(long, default_value = "virtual")]
    pub bus: String,
    /// The roles to run here, e.g. `ccu,vehicle`; the others are expected on the bus.
    /// Default: all (driver, ccu, ebcu, tcu, vehicle).
    #[arg(long)]
    pub roles: Option<String>,
    /// The units whose EBCU and TCUs run here, e.g. `1,2`. Default: all.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub units: Option<Vec<usize>>,
    /// The tick, ms (1 to 100).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub tick_ms: f64,
    /// `real` or `virtual`. Default: virtual on the virtual bus, real on an interface.
    #[arg(long, value_enum)]
    pub clock: Option<ClockArg>,
    /// The driver's timeline (TOML), with its faults and expectations. Default: the run's level
    /// from t = 0.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Write the scenario's verdicts as a JUnit XML report (needs --scenario with [[expect]]s).
    #[arg(long)]
    pub junit: Option<PathBuf>,
    /// Frames to put on the bus at their log times (candump -L, ASC or BLF), as canplayer would.
    #[arg(long)]
    pub inject: Option<PathBuf>,
    /// A babbling idiot, MESSAGE[:RATE][@FROM], e.g. BrakeCommand:1000@2s (a DBC message or an
    /// 11-bit ID; 1 000 frames/s from 0 s by default). Repeatable.
    #[arg(long)]
    pub babble: Vec<String>,
    /// The babblers' seed (babbler i uses SEED + i).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1)]
    pub babble_seed: u64,
    /// Fail a role: ROLE[:INDEX]@TIME[s][:silent|:fault], e.g. tcu:3@20s, ccu@20s. Repeatable.
    #[arg(long)]
    pub fault: Vec<String>,
    /// Write every frame on the bus to this capture; the extension gives the format: .log
    /// (candump -L), .asc (Vector ASC) or .blf (Vector BLF). Repeatable: `--candump run.log
    /// --candump run.blf` writes both of the same run.
    #[arg(long)]
    pub candump: Vec<PathBuf>,
    /// The interface name in a candump log. Default: the bus's, `vcan0` for the virtual bus.
    #[arg(long)]
    pub log_iface: Option<String>,
    /// The per-step trace from the frames (the columns of `simulate --csv`).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Ticks without a valid frame before a source counts as lost.
    #[arg(long, allow_negative_numbers = true, default_value_t = emu_brake::node::role::DEFAULT_TIMEOUT_TICKS)]
    pub timeout_ticks: u32,
    /// The TCUs' first-order response time constant, s.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub tcu_tau: f64,
    /// Keep running this long after standstill, s.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.5)]
    pub hold: f64,
    /// Real clock: run the tick threads SCHED_FIFO at this priority with memory locked
    /// (needs root or CAP_SYS_NICE and CAP_IPC_LOCK), as `cyclictest -m -p`.
    #[arg(long, allow_negative_numbers = true)]
    pub rt_priority: Option<i32>,
    /// Make a role (or `all`) miss its ticks for a while, as on a host that stalls:
    /// ROLE[:INDEX]@TIME[s]:MS, e.g. ccu@5s:100, all@5s:100. Repeatable.
    #[arg(long)]
    pub stall: Vec<String>,
    /// Make every role miss this share of its ticks at random (0 to 0.5), seeded: P[:SEED];
    /// never more in a row than one less than --timeout-ticks.
    #[arg(long, allow_negative_numbers = true)]
    pub miss_ticks: Option<String>,
    /// Exit 1 if any tick was missed: the run did not keep real time.
    #[arg(long)]
    pub require_realtime: bool,
    /// Real clock: `per-role` (a timer each), `shared` (one for the process), or `sync` (SYNC).
    #[arg(long, value_enum, default_value_t = TickSourceArg::PerRole)]
    pub tick_source: TickSourceArg,
    /// Real clock: `staggered` (role i of n at i/n of the tick) or `aligned` (all at its start).
    #[arg(long, value_enum, default_value_t = PhasesArg::Staggered)]
    pub phases: PhasesArg,
    /// With `--tick-source sync`, who sends the SYNC: `ccu` (on its timer) or `rig`.
    #[arg(long, value_enum, default_value_t = SyncByArg::Ccu)]
    pub sync: SyncByArg,
    /// Who starts the CANopen nodes: `master` (the CCU), `self`, or `rig` (docs/canopen.md).
    #[arg(long, value_enum, default_value_t = NmtArg::Master)]
    pub nmt: NmtArg,
    /// SocketCAN: `shared` (one socket for the process) or `per-role` (kernel-filtered each).
    #[arg(long, value_enum, default_value_t = SocketsArg::Shared)]
    pub sockets: SocketsArg,
    /// Virtual bus: each tick's frames in an order of their senders drawn from SEED, the same
    /// at every port (each sender's own in its order): a verdict must not depend on it.
    #[arg(long, allow_negative_numbers = true, value_name = "SEED")]
    pub shuffle_senders: Option<u64>,
    /// Real clock: the tokio worker threads the roles run on (1 to 64). One by default: a
    /// second costs CPU in wakes between the two for no sharper tick (docs/bench/tick.md).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1)]
    pub workers: usize,
    /// The senders' AES-128 keys (TOML: `master`, `[keys]` by sender; docs/wire.md#keys).
    /// Default: the built-in demo key, which is public (a warning on an interface).
    #[arg(long)]
    pub key_file: Option<PathBuf>,
    /// The session in every frame's MAC, 1 to 16 hex digits: drawn at start-up on the virtual
    /// clock, 0 on the real one (its ticks are the Unix time's); give one to make a virtual
    /// run's capture byte for byte the same again.
    #[arg(long, allow_hyphen_values = true)]
    pub session: Option<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    #[command(flatten)]
    pub node: NodeArgs,
    /// Brake on a rail of limited adhesion: `dry`, `wet` or `low` (the vehicle limits each
    /// car's force and sends RailAdhesion; the EBCUs blend within it; docs/adhesion.md).
    #[arg(long, value_enum, ignore_case = true)]
    pub rail: Option<RailArg>,
    #[command(flatten)]
    pub train: super::train::TrainArgs,
}

/// A run's error: a usage error exits 2 like every input error.
pub fn run_error(e: RunError) -> anyhow::Error {
    use emu_brake::node::plan::PlanError;
    match &e {
        RunError::Plan(PlanError::Fault { .. }) => InputError(format!("--fault {e}")).into(),
        RunError::Plan(PlanError::NotHere(_)) => {
            InputError(format!("--fault {e} (see --roles and --units)")).into()
        }
        RunError::Plan(PlanError::Units(_)) => InputError(format!("--units: {e}")).into(),
        RunError::Plan(PlanError::Unplaced { .. }) | RunError::Realtime(_) => {
            InputError(e.to_string()).into()
        }
        RunError::Capture(c) => InputError(c.to_string()).into(),
        // The interface the user named cannot be opened (none such, or not CAN).
        RunError::Bus { .. } => InputError(e.to_string()).into(),
        _ => e.into(),
    }
}

pub fn node_run(a: RunArgs) -> Result<()> {
    let RunConfig {
        model,
        options,
        expect,
        first_fault_s,
        outputs,
    } = RunConfig::from_args(&a)?;
    let report = run_blocking(model, options).map_err(run_error)?;
    if let Some(path) = &outputs.csv {
        write_rows(path, &report.columns, &report.rows)?;
    }
    let verdicts = super::scenario::judged(&report, &expect, first_fault_s);
    if outputs.format == Format::Json {
        let mut j = node_report_json(&report);
        if !expect.is_empty() {
            j["verdicts"] = serde_json::to_value(&verdicts)?;
        }
        print_json(&j)?;
    } else {
        print_node_report(&report)?;
        if !expect.is_empty() {
            super::scenario::print(&verdicts, report.shutdown)?;
        }
    }
    if report.tasks.iter().any(|t| t.error.is_some()) {
        anyhow::bail!("a role failed (see its ERROR line)");
    }
    if outputs.realtime == Realtime::Required
        && let Some(w) = report.realtime_warning()
    {
        anyhow::bail!("--require-realtime: {w}");
    }
    if let Some((path, suite)) = &outputs.junit {
        let wall = std::time::Duration::from_secs_f64(report.wall_s.max(0.0));
        super::scenario::write_junit(path, suite, &verdicts, wall, report.shutdown)?;
    }
    if report.shutdown && !verdicts.is_empty() {
        return Err(super::Interrupted("the scenario's run".into()).into());
    }
    if verdicts.iter().any(|v| !v.pass) {
        anyhow::bail!("the scenario's expectations were not all met (see the FAIL verdicts)");
    }
    Ok(())
}
