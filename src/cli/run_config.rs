//! `run`'s options from low to high, in ripgrep's style: the command line as clap parsed it
//! ([`RunArgs`]) becomes one [`RunConfig`], each value checked as it is read and the
//! combinations checked once (`RunOptions::checked`); the run then takes it as it is. The
//! scenario file is read here, once.

use super::InputError;
use super::choices::TickSourceArg;
use super::node::{NodeArgs, RunArgs};
use super::params::resolve;
use anyhow::Result;
use emu_brake::analysis::verdict::{self, Expectation};
use emu_brake::config::Params;
use emu_brake::config::run::{self as opts, BusChoice, Checked, InjectLog, RunOptions};
use emu_brake::config::scenario::ScenarioFile;
use emu_brake::model::Model;
use emu_brake::node::plan::{Plan, RoleSet};
use emu_brake::node::scenario::Scenario;
use emu_brake::shell::clock::ClockKind;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// How the report is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Text,
    Json,
}

/// Whether a run that missed a tick fails (`--require-realtime`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Realtime {
    Reported,
    Required,
}

/// Where the run's results go besides the report.
#[derive(Debug, Clone)]
pub struct Outputs {
    pub csv: Option<PathBuf>,
    /// The JUnit report's path and its suite's name (the scenario's file stem).
    pub junit: Option<(PathBuf, String)>,
    pub format: Format,
    pub realtime: Realtime,
}

/// Everything `run` needs, checked.
pub struct RunConfig {
    pub model: Arc<Model>,
    pub options: Checked,
    /// The scenario's expectations the run is judged by.
    pub expect: Vec<Expectation>,
    /// The first planned fault, s: the verdicts say which expectation came after it.
    pub first_fault_s: Option<f64>,
    pub outputs: Outputs,
}

impl RunConfig {
    pub fn from_args(a: &RunArgs) -> Result<RunConfig> {
        super::outputs::for_run(&a.node, a.params.config.as_deref())?;
        if a.params.level.is_some() && a.node.scenario.is_some() {
            return Err(InputError(
                "--level and --scenario: the scenario's steps give the level; leave out --level"
                    .into(),
            )
            .into());
        }
        let file = match a.node.scenario.as_deref() {
            Some(path) => Some((path, super::scenario::read_scenario(path)?)),
            None => None,
        };
        let file = file.as_ref().map(|(p, f)| (*p, f));
        let mut params = super::scenario::with_train(&a.params, file)?;
        let formation = super::train::formation_of(&mut params, a)?;
        let mut p = resolve(&params)?;
        if let Some(r) = a.rail {
            p.adhesion.on_rail(r.into());
        }
        if let Some((_, f)) = file {
            p.adhesion.lay(&f.rail);
        }
        let model = Arc::new(p.model()?);
        emu_brake::config::wirefit::check(&model, p.run.spec())
            .map_err(emu_brake::config::ConfigError::from)?;
        let (mut o, expect) = node_options(&p, &a.node, file.map(|f| f.1))?;
        o.plan.train =
            super::train::train_plan(&a.train, formation, &p.consist, file.map(|f| f.1))?;
        let first_fault_s = o.plan.faults.iter().map(|f| f.at_s).reduce(f64::min);
        let options = checked(o)?;
        Ok(RunConfig {
            model,
            options,
            expect,
            first_fault_s,
            outputs: outputs(&a.node),
        })
    }
}

fn outputs(a: &NodeArgs) -> Outputs {
    let suite = |file: &Path| {
        file.file_stem()
            .map_or("scenario".into(), |s| s.to_string_lossy().into_owned())
    };
    Outputs {
        csv: a.csv.clone(),
        junit: a.junit.clone().zip(a.scenario.as_deref().map(suite)),
        format: if a.json { Format::Json } else { Format::Text },
        realtime: match a.require_realtime {
            true => Realtime::Required,
            false => Realtime::Reported,
        },
    }
}

fn bus_and_clock(a: &NodeArgs) -> (BusChoice, ClockKind) {
    let bus = if a.bus == "virtual" {
        BusChoice::Virtual
    } else {
        BusChoice::Iface {
            name: a.bus.clone(),
            sockets: a.sockets.into(),
        }
    };
    let clock = match a.clock {
        None if bus.is_virtual() => ClockKind::Virtual,
        None => ClockKind::Real,
        Some(c) => c.into(),
    };
    (bus, clock)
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

/// `--roles`: `ccu,ebcu,tcu,vehicle,driver` (any subset, any order, or `all`).
fn roles(s: &str) -> Result<RoleSet> {
    let mut r = RoleSet::NONE;
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        match part.to_ascii_lowercase().as_str() {
            "driver" => r.driver = true,
            "ccu" => r.ccu = true,
            "ebcu" => r.ebcu = true,
            "tcu" => r.tcu = true,
            "vehicle" => r.vehicle = true,
            "all" => r = RoleSet::ALL,
            other => {
                return Err(InputError(format!(
                    "--roles: unknown role `{other}`; expected a list of driver, ccu, ebcu, tcu, vehicle"
                ))
                .into());
            }
        }
    }
    if r == RoleSet::NONE {
        return Err(InputError(format!(
            "--roles `{s}`: no role; expected a list of driver, ccu, ebcu, tcu, vehicle"
        ))
        .into());
    }
    Ok(r)
}

fn plan(p: &Params, a: &NodeArgs, file: Option<&ScenarioFile>) -> Result<(Plan, Vec<Expectation>)> {
    let roles = a.roles.as_deref().map_or(Ok(RoleSet::ALL), roles)?;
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
    let (scenario, mut faults, expect) = match file {
        Some(f) => (f.scenario.clone(), f.faults.clone(), f.expect.clone()),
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
        let spec = emu_brake::config::grammar::fault(f);
        faults.push(spec.map_err(|e| InputError(format!("--fault {e}")))?);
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

/// The node's numbers, each in its range.
fn check_numbers(a: &NodeArgs) -> Result<()> {
    super::check_tick_ms(a.tick_ms)?;
    let bad = |s: String| -> Result<()> { Err(InputError(s).into()) };
    if !(0.0..=10.0).contains(&a.tcu_tau) {
        return bad(format!("--tcu-tau {}: expected 0 to 10 s", a.tcu_tau));
    }
    if a.timeout_ticks == 0 {
        return bad("--timeout-ticks 0: expected at least 1".into());
    }
    if !(a.hold.is_finite() && (0.0..=60.0).contains(&a.hold)) {
        return bad(format!("--hold {}: expected 0 to 60 s", a.hold));
    }
    if let Some(i) = &a.log_iface
        && (i.is_empty() || i.len() > 15 || !i.chars().all(|c| c.is_ascii_graphic() && c != '#'))
    {
        return bad(format!(
            "--log-iface `{i}`: expected an interface name of 1 to 15 printable characters without spaces or '#' (a candump log's field)"
        ));
    }
    Ok(())
}

fn harness(a: &NodeArgs) -> Result<opts::Harness> {
    let babblers = (a.babble.iter())
        .map(|b| {
            emu_brake::config::grammar::babble(b)
                .map_err(|e| InputError(format!("--babble {e}")).into())
        })
        .collect::<Result<_>>()?;
    let stalls = (a.stall.iter())
        .map(|x| {
            emu_brake::config::grammar::stall(x)
                .map_err(|e| InputError(format!("--stall {e}")).into())
        })
        .collect::<Result<_>>()?;
    Ok(opts::Harness {
        inject: a.inject.as_deref().map(read_inject).transpose()?,
        babblers,
        babble_seed: a.babble_seed,
        attack: None,
        stalls,
        miss_ticks: (a.miss_ticks.as_deref())
            .map(super::node_values::parse_miss_ticks)
            .transpose()?,
        shuffle_senders: a.shuffle_senders,
    })
}

fn real_clock(a: &NodeArgs) -> opts::RealClock {
    opts::RealClock {
        ticks: match a.tick_source {
            TickSourceArg::PerRole => opts::TickSource::PerRole,
            TickSourceArg::Shared => opts::TickSource::Shared,
            TickSourceArg::Sync => opts::TickSource::Sync(a.sync.into()),
        },
        phases: a.phases.into(),
        workers: a.workers,
        rt_priority: a.rt_priority,
    }
}

/// The run's options, and the scenario's expectations to judge it by.
fn node_options(
    p: &Params,
    a: &NodeArgs,
    file: Option<&ScenarioFile>,
) -> Result<(RunOptions, Vec<Expectation>)> {
    check_numbers(a)?;
    let (bus, clock) = bus_and_clock(a);
    let harness = harness(a)?;
    let (plan, expect) = plan(p, a, file)?;
    let tick_s = a.tick_ms / 1000.0;
    let mut o = RunOptions::virtual_run(plan.scenario.clone(), tick_s, p.run.v0_kmh, p.run.t_max_s);
    o.plan = plan;
    o.record = opts::Record {
        captures: a.candump.clone(),
        log_iface: a.log_iface.clone().unwrap_or_else(|| match &bus {
            BusChoice::Virtual => "vcan0".into(),
            BusChoice::Iface { name, .. } => name.clone(),
        }),
        keep_ids: match expect.is_empty() {
            true => Vec::new(),
            false => verdict::watched_ids(&expect),
        },
    };
    (o.bus, o.clock, o.real, o.harness) = (bus, clock, real_clock(a), harness);
    o.hold_s = a.hold;
    o.timeout_ticks = a.timeout_ticks;
    o.tcu_time_constant_s = a.tcu_tau;
    o.nmt = a.nmt.into();
    o.keys = super::node_values::keys(a.key_file.as_deref())?;
    o.session = super::node_values::session(a.session.as_deref())?;
    Ok((o, expect))
}

/// Options a campaign built: checked as `run`'s are.
pub fn checked(o: RunOptions) -> Result<Checked> {
    o.checked().map_err(|e| InputError(e.to_string()).into())
}
