//! `run` and `scenario`: the node, and a scenario as a log for canplayer.

use super::choices::{Clock, Nmt, Phases, Sockets, SyncBy, TickSource};
use super::output::{node_report_json, print_node_report, write_rows};
use super::params::{ParamArgs, resolve};
use super::{InputError, check_tick_ms, print_json};
use anyhow::Result;
use clap::Args;
use emu_brake::analysis::verdict::{self, Expectation};
use emu_brake::config::Params;
use emu_brake::node::plan::{FaultSpec, Plan, PlanError, RoleSet, StallSpec};
use emu_brake::node::scenario::Scenario;
use emu_brake::shell::clock::ClockKind;
use emu_brake::shell::options::{BusChoice, InjectLog, RunOptions};
use emu_brake::shell::run::{RunError, run_blocking};
use emu_brake::wire::babble::BabbleSpec;
use std::path::{Path, PathBuf};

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
    pub clock: Option<Clock>,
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
    #[arg(long, value_enum, default_value_t = TickSource::PerRole)]
    pub tick_source: TickSource,
    /// Real clock: `staggered` (role i of n at i/n of the tick) or `aligned` (all at its start).
    #[arg(long, value_enum, default_value_t = Phases::Staggered)]
    pub phases: Phases,
    /// With `--tick-source sync`, who sends the SYNC: `ccu` (on its timer) or `rig`.
    #[arg(long, value_enum, default_value_t = SyncBy::Ccu)]
    pub sync: SyncBy,
    /// Who starts the CANopen nodes: `master` (the CCU), `self`, or `rig` (docs/canopen.md).
    #[arg(long, value_enum, default_value_t = Nmt::Master)]
    pub nmt: Nmt,
    /// SocketCAN: `shared` (one socket for the process) or `per-role` (kernel-filtered each).
    #[arg(long, value_enum, default_value_t = Sockets::Shared)]
    pub sockets: Sockets,
    /// Virtual bus: each tick's frames in an order of their senders drawn from SEED, the same
    /// at every port (each sender's own in its order): a verdict must not depend on it.
    #[arg(long, allow_negative_numbers = true, value_name = "SEED")]
    pub shuffle_senders: Option<u64>,
    /// Real clock: the tokio worker threads the roles run on (1 to 64). One by default: a
    /// second cost a third more CPU in wakes between the two for no sharper tick (docs/bench/tick.md).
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
    #[arg(long)]
    pub rail: Option<String>,
    #[command(flatten)]
    pub train: super::train::TrainArgs,
}

fn usage(e: PlanError) -> anyhow::Error {
    InputError(e.to_string()).into()
}

fn bus_and_clock(a: &NodeArgs) -> Result<(BusChoice, ClockKind)> {
    let bus = if a.bus == "virtual" {
        BusChoice::Virtual
    } else {
        BusChoice::Iface(a.bus.clone())
    };
    let clock = match a.clock {
        None if matches!(bus, BusChoice::Virtual) => ClockKind::Virtual,
        None => ClockKind::Real,
        Some(c) => c.into(),
    };
    Ok((bus, clock))
}

/// `--inject` (candump, ASC or BLF), read through once here to refuse a bad file before the
/// run (in constant memory), and again as the run goes; its times count from its first frame,
/// as canplayer replays.
fn read_inject(path: &Path) -> Result<InjectLog> {
    let frames = emu_brake::shell::capture::CaptureReader::open(path)
        .map_err(|e| InputError(e.to_string()))?;
    let mut t0_us = None;
    let mut sendable = 0u64;
    for f in frames {
        let f = f.map_err(|e| InputError(e.to_string()))?;
        t0_us = t0_us.or(Some(f.time_us.unwrap_or(0)));
        sendable += u64::from(f.id & emu_brake::wire::candump::CAN_ERR_FLAG == 0 || !f.extended);
    }
    if sendable == 0 {
        return Err(InputError(format!(
            "--inject `{}`: no data frames in the log (error, remote and FD frames are not sent); expected frames to put on the bus",
            path.display()
        ))
        .into());
    }
    Ok(InjectLog {
        path: path.to_path_buf(),
        t0_us: t0_us.unwrap_or(0),
    })
}

fn plan(p: &Params, a: &NodeArgs) -> Result<(Plan, Vec<Expectation>)> {
    let roles = match &a.roles {
        Some(r) => RoleSet::parse(r).map_err(usage)?,
        None => RoleSet::ALL,
    };
    if roles == RoleSet::NONE {
        return Err(InputError(format!(
            "--roles `{}`: no role; expected a list of driver, ccu, ebcu, tcu, vehicle",
            a.roles.as_deref().unwrap_or("")
        ))
        .into());
    }
    if let Some(units) = &a.units
        && let Some(u) = units
            .iter()
            .enumerate()
            .find_map(|(i, u)| units[..i].contains(u).then_some(u))
    {
        return Err(InputError(format!(
            "--units: unit {u} is listed twice; a unit's EBCU runs once"
        ))
        .into());
    }
    let (scenario, mut faults, expect) = match &a.scenario {
        Some(path) => {
            let f = super::scenario::read_scenario(path)?;
            (f.scenario, f.faults, f.expect)
        }
        None => (
            Scenario::constant(p.run.level, p.run.t_max_s),
            Vec::new(),
            Vec::new(),
        ),
    };
    if a.junit.is_some() && expect.is_empty() {
        return Err(InputError(
            "--junit: no expectation to report; give a --scenario with [[expect]] entries".into(),
        )
        .into());
    }
    for f in &a.fault {
        faults.push(FaultSpec::parse(f).map_err(usage)?);
    }
    let plan = Plan {
        roles,
        units: a.units.clone(),
        scenario,
        faults,
        train: Default::default(),
    };
    Ok((plan, expect))
}

fn babblers(a: &NodeArgs) -> Result<Vec<BabbleSpec>> {
    a.babble
        .iter()
        .map(|b| BabbleSpec::parse(b).map_err(|e| InputError(e.to_string()).into()))
        .collect()
}

/// The run's options, and the scenario's expectations to judge it by.
pub fn node_options(p: &Params, a: &NodeArgs) -> Result<(RunOptions, Vec<Expectation>)> {
    check_tick_ms(a.tick_ms)?;
    if !(0.0..=10.0).contains(&a.tcu_tau) {
        return Err(InputError(format!("--tcu-tau {}: expected 0 to 10 s", a.tcu_tau)).into());
    }
    if a.timeout_ticks == 0 {
        return Err(InputError("--timeout-ticks 0: expected at least 1".into()).into());
    }
    let (bus, clock) = bus_and_clock(a)?;
    let inject = a.inject.as_deref().map(read_inject).transpose()?;
    let (plan, expect) = plan(p, a)?;
    let tick_s = a.tick_ms / 1000.0;
    let mut o = RunOptions::virtual_run(plan.scenario.clone(), tick_s, p.run.v0_kmh, p.run.t_max_s);
    o.plan = plan;
    if let Some(i) = &a.log_iface
        && (i.is_empty() || i.len() > 15 || !i.chars().all(|c| c.is_ascii_graphic() && c != '#'))
    {
        return Err(InputError(format!(
            "--log-iface `{i}`: expected an interface name of 1 to 15 printable characters without spaces or '#' (a candump log's field)"
        ))
        .into());
    }
    o.log_iface = a.log_iface.clone().unwrap_or_else(|| match &bus {
        BusChoice::Virtual => "vcan0".into(),
        BusChoice::Iface(i) => i.clone(),
    });
    o.bus = bus;
    o.clock = clock;
    if !(a.hold.is_finite() && (0.0..=60.0).contains(&a.hold)) {
        return Err(InputError(format!("--hold {}: expected 0 to 60 s", a.hold)).into());
    }
    o.hold_s = a.hold;
    o.inject = inject;
    o.babblers = babblers(a)?;
    o.babble_seed = a.babble_seed;
    o.captures = a.candump.clone();
    o.timeout_ticks = a.timeout_ticks;
    o.tcu_time_constant_s = a.tcu_tau;
    if let Some(p) = a.rt_priority.filter(|p| !(1..=99).contains(p)) {
        return Err(InputError(format!(
            "--rt-priority {p}: expected 1 to 99 (SCHED_FIFO's range)"
        ))
        .into());
    }
    o.rt_priority = a.rt_priority;
    o.stalls = a
        .stall
        .iter()
        .map(|x| StallSpec::parse(x).map_err(usage))
        .collect::<Result<Vec<_>>>()?;
    o.miss_ticks = a
        .miss_ticks
        .as_deref()
        .map(super::node_values::parse_miss_ticks)
        .transpose()?;
    o.require_realtime = a.require_realtime;
    (o.shared_tick, o.sync_tick) = match a.tick_source {
        TickSource::PerRole => (false, false),
        TickSource::Shared => (true, false),
        TickSource::Sync => (false, true),
    };
    o.sync_by_ccu = a.sync == SyncBy::Ccu;
    o.shared_socket = a.sockets == Sockets::Shared;
    o.shuffle_senders = a.shuffle_senders;
    if !(1..=64).contains(&a.workers) {
        return Err(InputError(format!("--workers {}: expected 1 to 64", a.workers)).into());
    }
    o.workers = a.workers;
    o.keep_ids = if expect.is_empty() {
        Vec::new()
    } else {
        verdict::watched_ids(&expect)
    };
    o.staggered = a.phases == Phases::Staggered;
    o.nmt = a.nmt.into();
    o.keys = super::node_values::keys(a.key_file.as_deref())?;
    o.session = super::node_values::session(a.session.as_deref())?;
    Ok((o, expect))
}

/// A run's error: a usage error exits 2 like every input error.
pub fn run_error(e: RunError) -> anyhow::Error {
    match &e {
        RunError::Usage(m) => InputError(m.clone()).into(),
        RunError::Capture(c) => InputError(c.to_string()).into(),
        // The interface the user named cannot be opened (none such, or not CAN).
        RunError::Bus { .. } => InputError(e.to_string()).into(),
        _ => e.into(),
    }
}

pub fn node_run(a: RunArgs) -> Result<()> {
    super::outputs::for_run(&a.node, a.params.config.as_deref())?;
    if a.params.level.is_some() && a.node.scenario.is_some() {
        return Err(InputError(
            "--level and --scenario: the scenario's steps give the level; leave out --level".into(),
        )
        .into());
    }
    let mut params = super::scenario::with_train(&a.params, a.node.scenario.as_deref())?;
    let auto = super::train::take_auto(&mut params, &a)?;
    let mut p = super::simulate::with_rail(resolve(&params)?, a.rail.as_deref())?;
    super::scenario::lay_patches(&mut p, a.node.scenario.as_deref())?;
    let model = std::sync::Arc::new(p.model()?);
    emu_brake::config::wirefit::check(&model, p.run.spec())
        .map_err(emu_brake::config::ConfigError::from)?;
    let (mut opts, expect) = node_options(&p, &a.node)?;
    let scenario = a.node.scenario.as_deref();
    opts.plan.train = super::train::train_plan(&a.train, auto, &p.consist, scenario)?;
    let first_fault_s = opts.plan.faults.iter().map(|f| f.at_s).reduce(f64::min);
    let report = run_blocking(model, opts).map_err(run_error)?;
    if let Some(path) = &a.node.csv {
        write_rows(path, &report.columns, &report.rows)?;
    }
    let verdicts = super::scenario::judged(&report, &expect, first_fault_s);
    if a.node.json {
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
    if a.node.require_realtime
        && let Some(w) = report.realtime_warning()
    {
        anyhow::bail!("--require-realtime: {w}");
    }
    if let (Some(path), Some(file)) = (&a.node.junit, &a.node.scenario) {
        let suite = file
            .file_stem()
            .map_or("scenario".into(), |s| s.to_string_lossy());
        let wall = std::time::Duration::from_secs_f64(report.wall_s.max(0.0));
        super::scenario::write_junit(path, &suite, &verdicts, wall, report.shutdown)?;
    }
    if report.shutdown && !verdicts.is_empty() {
        return Err(super::Interrupted("the scenario's run".into()).into());
    }
    if verdicts.iter().any(|v| !v.pass) {
        anyhow::bail!("the scenario's expectations were not all met (see the FAIL verdicts)");
    }
    Ok(())
}
