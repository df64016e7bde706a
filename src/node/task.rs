//! The I/O shell of the node: one tokio task per role, each a thin loop — wait for the tick,
//! hand the role the frames received before it, let it step, send what it produced. A monitor
//! (this module's own port) writes the candump log, rebuilds the per-car trace from the frames,
//! and ends the run at standstill, at the time limit, or on Ctrl-C/SIGTERM (after which every
//! role puts its safe state on the bus).

use super::driver::Driver;
use super::scenario::Scenario;
use super::{NodeConfig, NodeError, Role, RoleReport};
use crate::bus::{Port, PortStats, Stamped, VirtualBus};
use crate::clock::{ClockKind, Epoch, LatencyStats, Ticker};
use crate::consist::CarKind;
use crate::curves::BrakeLevel;
use crate::params::Model;
use crate::protocol::candump::{self, LogFrame};
use crate::protocol::frame::{self, Frame};
use crate::protocol::{MessageDef, e2e, sig};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;
use thiserror::Error;
use tokio::sync::watch;
use tracing::Instrument;

#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Node(#[from] NodeError),
    #[error("bus `{iface}`: {source}")]
    Bus {
        iface: String,
        source: std::io::Error,
    },
    #[error("candump file `{path}`: {source}")]
    Candump {
        path: String,
        source: std::io::Error,
    },
    #[error("runtime: {0}")]
    Runtime(std::io::Error),
    #[error("{0}")]
    Usage(String),
}

/// Which roles run in this process. A role left out is expected on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct RoleSet {
    pub driver: bool,
    pub ccu: bool,
    pub ebcu: bool,
    pub tcu: bool,
    pub vehicle: bool,
}

impl RoleSet {
    pub const ALL: RoleSet = RoleSet {
        driver: true,
        ccu: true,
        ebcu: true,
        tcu: true,
        vehicle: true,
    };

    /// `ccu,ebcu,tcu,vehicle,driver` (any subset, any order).
    pub fn parse(s: &str) -> Result<Self, RunError> {
        let mut r = RoleSet {
            driver: false,
            ccu: false,
            ebcu: false,
            tcu: false,
            vehicle: false,
        };
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            match part.to_ascii_lowercase().as_str() {
                "driver" => r.driver = true,
                "ccu" => r.ccu = true,
                "ebcu" => r.ebcu = true,
                "tcu" => r.tcu = true,
                "vehicle" => r.vehicle = true,
                "all" => r = RoleSet::ALL,
                other => {
                    return Err(RunError::Usage(format!(
                        "--roles: unknown role `{other}`; expected a list of driver, ccu, ebcu, tcu, vehicle"
                    )));
                }
            }
        }
        Ok(r)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultRole {
    Driver,
    Ccu,
    Ebcu(usize),
    Tcu(usize),
    Vehicle,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultMode {
    /// The node stops transmitting (it still receives).
    Silent,
    /// A TCU reports FAULT and gives no electric brake.
    Fault,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultSpec {
    pub role: FaultRole,
    pub at_s: f64,
    pub mode: FaultMode,
}

impl FaultSpec {
    /// `ROLE[:INDEX]@TIME[s][:silent|:fault]`, e.g. `tcu:3@20s` (the TCU of car 3 reports FAULT
    /// from 20 s on node time), `ccu@20s` (the CCU falls silent), `ebcu:2@5s:silent`.
    /// A TCU fails as `fault` unless told `silent`; every other role falls silent.
    pub fn parse(s: &str) -> Result<Self, RunError> {
        let bad = |why: &str| {
            RunError::Usage(format!(
                "--fault `{s}`: {why}; expected ROLE[:INDEX]@TIME[s][:silent|:fault], e.g. tcu:3@20s or ccu@20s"
            ))
        };
        let (who, rest) = s.split_once('@').ok_or_else(|| bad("no `@TIME`"))?;
        let (time, mode) = match rest.split_once(':') {
            Some((t, m)) => (t, Some(m)),
            None => (rest, None),
        };
        let at_s: f64 = time
            .trim_end_matches('s')
            .parse()
            .map_err(|_| bad("the time is not a number of seconds"))?;
        if !(at_s.is_finite() && at_s >= 0.0) {
            return Err(bad("the time must be ≥ 0"));
        }
        let (name, index) = match who.split_once(':') {
            Some((n, i)) => (
                n,
                Some(
                    i.parse::<usize>()
                        .map_err(|_| bad("the index is not a number"))?,
                ),
            ),
            None => (who, None),
        };
        let role = match (name.to_ascii_lowercase().as_str(), index) {
            ("driver", None) => FaultRole::Driver,
            ("ccu", None) => FaultRole::Ccu,
            ("vehicle", None) => FaultRole::Vehicle,
            ("ebcu", Some(u)) if u >= 1 => FaultRole::Ebcu(u),
            ("tcu", Some(c)) if c >= 1 => FaultRole::Tcu(c),
            ("ebcu" | "tcu", _) => {
                return Err(bad(
                    "ebcu and tcu need an index (unit or car number, from 1)",
                ));
            }
            _ => return Err(bad("unknown role")),
        };
        let mode = match (mode, role) {
            (Some("silent"), _) => FaultMode::Silent,
            (Some("fault"), FaultRole::Tcu(_)) => FaultMode::Fault,
            (Some("fault"), _) => {
                return Err(bad("only a TCU can report FAULT; other roles fall silent"));
            }
            (Some(_), _) => return Err(bad("the mode is `silent` or `fault`")),
            (None, FaultRole::Tcu(_)) => FaultMode::Fault,
            (None, _) => FaultMode::Silent,
        };
        Ok(Self { role, at_s, mode })
    }
}

/// How to run the node.
#[derive(Debug, Clone)]
pub enum BusChoice {
    Virtual,
    Iface(String),
}

#[derive(Debug, Clone)]
pub struct RunOptions {
    pub bus: BusChoice,
    pub roles: RoleSet,
    /// Units whose EBCU and TCUs run here (1-based); `None` = all.
    pub units: Option<Vec<usize>>,
    pub tick_s: f64,
    pub clock: ClockKind,
    pub scenario: Scenario,
    pub v0_kmh: f64,
    pub t_max_s: f64,
    /// How long to keep running after standstill, s.
    pub hold_s: f64,
    pub faults: Vec<FaultSpec>,
    /// Frames to put on the bus at their log time (s since the start), as canplayer would.
    pub inject: Vec<LogFrame>,
    pub candump: Option<PathBuf>,
    /// The interface name written in the candump log.
    pub log_iface: String,
    pub timeout_ticks: u32,
    pub max_lost: u8,
    pub tcu_time_constant_s: f64,
    /// Real clock only: run the tick threads SCHED_FIFO at this priority, memory locked.
    pub rt_priority: Option<i32>,
}

/// Once a role's task ends.
#[derive(Debug, Clone)]
pub struct TaskReport {
    pub role: RoleReport,
    pub latency: LatencyStats,
    pub port: PortStats,
    pub ticks: u64,
    pub error: Option<String>,
}

/// The run, as the frames tell it.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub consist: String,
    pub cars: usize,
    pub stopped: bool,
    pub shutdown: bool,
    pub stop_distance_m: f64,
    pub stop_time_s: f64,
    /// Node time of the first BrakeCommand with a level (t = 0 of the trace).
    pub applied_at_s: Option<f64>,
    /// Node time at the end.
    pub node_time_s: f64,
    pub wall_s: f64,
    /// Columns as `simulate --csv`; one row per VehicleMotion frame from the application on.
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    pub latency: LatencyStats,
    pub ports: PortStats,
    pub monitor: PortStats,
    pub e2e: e2e::Counts,
    pub tasks: Vec<TaskReport>,
    pub missed_ticks: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Run,
    Finish,
    Shutdown,
}

/// Runs the node on its own tokio runtime: paused (virtual) time on one thread, or two worker
/// threads for the real clock.
pub fn run_blocking(model: Arc<Model>, opts: RunOptions) -> Result<RunReport, RunError> {
    let rt = match opts.clock {
        ClockKind::Virtual => tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .start_paused(true)
            .build(),
        ClockKind::Real => {
            let mut b = tokio::runtime::Builder::new_multi_thread();
            b.worker_threads(2).enable_all();
            if let Some(prio) = opts.rt_priority {
                realtime_setup(prio)?;
                b.on_thread_start(move || {
                    // Checked on the main thread by realtime_setup; a worker that cannot follow
                    // runs at normal priority, which the latency report shows.
                    let _ = set_fifo(prio);
                });
            }
            b.build()
        }
    }
    .map_err(RunError::Runtime)?;
    rt.block_on(run(model, opts))
}

/// A role to run, with the time it falls silent (a fault injection), if it does.
type PlannedRole = (Box<dyn Role>, Option<f64>);

/// SCHED_FIFO at `prio` for the calling thread.
fn set_fifo(prio: i32) -> std::io::Result<()> {
    let param = nix::libc::sched_param {
        sched_priority: prio,
    };
    // SAFETY: sched_setscheduler reads `param` only during the call; pid 0 is this thread.
    let r = unsafe { nix::libc::sched_setscheduler(0, nix::libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Locks memory and checks that this process may use SCHED_FIFO at `prio`, as cyclictest -m -p.
fn realtime_setup(prio: i32) -> Result<(), RunError> {
    use nix::sys::mman::{MlockAllFlags, mlockall};
    if !(1..=99).contains(&prio) {
        return Err(RunError::Usage(format!(
            "--rt-priority {prio}: expected 1 to 99"
        )));
    }
    mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE).map_err(|e| {
        RunError::Usage(format!(
            "--rt-priority: mlockall failed ({e}); it needs root or CAP_IPC_LOCK"
        ))
    })?;
    set_fifo(prio).map_err(|e| {
        RunError::Usage(format!(
            "--rt-priority {prio}: SCHED_FIFO refused ({e}); it needs root or CAP_SYS_NICE"
        ))
    })
}

fn build_roles(model: &Arc<Model>, opts: &RunOptions) -> Result<Vec<PlannedRole>, RunError> {
    let cfg = NodeConfig {
        model: model.clone(),
        tick_s: opts.tick_s,
        v0_kmh: opts.v0_kmh,
        timeout_ticks: opts.timeout_ticks,
        max_lost: opts.max_lost,
        tcu_time_constant_s: opts.tcu_time_constant_s,
        feedback_delay_ticks: 2,
    };
    let c = &model.consist;
    let silent = |r: FaultRole| {
        opts.faults
            .iter()
            .find(|f| f.role == r && f.mode == FaultMode::Silent)
            .map(|f| f.at_s)
    };
    for f in &opts.faults {
        let ok = match f.role {
            FaultRole::Ebcu(u) => u <= c.units().len(),
            FaultRole::Tcu(car) => c.kinds().get(car - 1) == Some(&CarKind::Motor),
            _ => true,
        };
        if !ok {
            return Err(RunError::Usage(format!(
                "--fault {:?}: no such unit or motor car in consist {c}",
                f.role
            )));
        }
    }
    let units: Vec<usize> = match &opts.units {
        Some(u) => {
            for &x in u {
                if x < 1 || x > c.units().len() {
                    return Err(RunError::Usage(format!(
                        "--units: unit {x} does not exist; consist {c} has units 1 to {}",
                        c.units().len()
                    )));
                }
            }
            u.clone()
        }
        None => (1..=c.units().len()).collect(),
    };
    let mut roles: Vec<PlannedRole> = Vec::new();
    if opts.roles.driver {
        roles.push((
            Box::new(Driver::new(opts.scenario.clone())?),
            silent(FaultRole::Driver),
        ));
    }
    if opts.roles.ccu {
        roles.push((
            Box::new(super::ccu::Ccu::new(&cfg)?),
            silent(FaultRole::Ccu),
        ));
    }
    for &u in &units {
        if opts.roles.ebcu {
            roles.push((
                Box::new(super::ebcu::Ebcu::new(&cfg, u)?),
                silent(FaultRole::Ebcu(u)),
            ));
        }
        if opts.roles.tcu
            && let Some(unit) = c.units().get(u - 1)
        {
            for (slot, car) in unit.cars().enumerate() {
                if unit.kinds.get(slot) == Some(&CarKind::Motor) {
                    let n = car + 1;
                    let fail = opts
                        .faults
                        .iter()
                        .find(|f| f.role == FaultRole::Tcu(n) && f.mode == FaultMode::Fault)
                        .map(|f| f.at_s);
                    roles.push((
                        Box::new(super::tcu::Tcu::new(&cfg, n, fail)?),
                        silent(FaultRole::Tcu(n)),
                    ));
                }
            }
        }
    }
    if opts.roles.vehicle {
        roles.push((
            Box::new(super::vehicle::Vehicle::new(&cfg)?),
            silent(FaultRole::Vehicle),
        ));
    }
    Ok(roles)
}

fn open_port(bus: &BusChoice, vbus: &VirtualBus, echo: bool) -> Result<Port, RunError> {
    match bus {
        BusChoice::Virtual => Ok(Port::virtual_port(vbus, echo)),
        BusChoice::Iface(i) => Port::socketcan(i).map_err(|source| RunError::Bus {
            iface: i.clone(),
            source,
        }),
    }
}

async fn role_task(
    mut role: Box<dyn Role>,
    mut port: Port,
    epoch: Epoch,
    tick: Duration,
    mut stop: watch::Receiver<Stop>,
    silent_at: Option<f64>,
) -> TaskReport {
    let mut ticker = match Ticker::new(epoch, tick) {
        Ok(t) => t,
        Err(e) => {
            return TaskReport {
                role: role.report(),
                latency: LatencyStats::default(),
                port: port.stats,
                ticks: 0,
                error: Some(format!("tick timer: {e}")),
            };
        }
    };
    let gate = epoch.kind == ClockKind::Virtual;
    let mut pending: Option<Stamped> = None;
    let mut out: Vec<Frame> = Vec::with_capacity(256);
    let mut logged = 0;
    let mut last_t = 0.0;
    let mut ticks = 0;
    let mut error = None;
    let mut silenced = false;
    let mut bus_off_seen = 0;
    loop {
        let tk = tokio::select! {
            biased;
            _ = stop.changed() => break,
            r = ticker.tick() => r,
        };
        let tk = match tk {
            Ok(tk) => tk,
            Err(e) => {
                error = Some(format!("tick timer: {e}"));
                break;
            }
        };
        let t = tk.t_s;
        last_t = t;
        ticks += 1;
        // Frames sent before this tick. On the virtual clock, a frame stamped at this very tick
        // waits for the next one, so that the outcome does not depend on the tasks' order.
        loop {
            let s = match pending.take() {
                Some(s) => s,
                None => match port.try_recv(epoch.elapsed_s()) {
                    Some(s) => s,
                    None => break,
                },
            };
            if gate && s.t_s >= t - 1e-9 {
                pending = Some(s);
                break;
            }
            role.on_frame(s.t_s, &s.frame);
        }
        if port.stats.bus_off > bus_off_seen {
            bus_off_seen = port.stats.bus_off;
            tracing::warn!(
                t,
                "bus-off error frame: reporting BUS_ERROR in the heartbeat"
            );
            role.on_bus_off(t);
        }
        if silent_at.is_some_and(|at| t + 1e-9 >= at) {
            if !silenced {
                silenced = true;
                tracing::warn!(t, "fault injection: falls silent");
            }
            continue;
        }
        out.clear();
        role.on_tick(t, &mut |f| out.push(f));
        for f in &out {
            port.send(t, *f).await;
        }
        let events = role.events();
        for e in events.iter().skip(logged) {
            tracing::info!("{e}");
        }
        logged = events.len();
        if *stop.borrow() != Stop::Run {
            break;
        }
    }
    if *stop.borrow() == Stop::Shutdown && !silenced {
        out.clear();
        role.safe_state(last_t, &mut |f| out.push(f));
        for f in &out {
            port.send(last_t, *f).await;
        }
        tracing::info!("safe state sent");
    }
    TaskReport {
        role: role.report(),
        latency: ticker.stats,
        port: port.stats,
        ticks,
        error,
    }
}

async fn shutdown_signal() {
    #[cfg(unix)]
    {
        let term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate());
        match term {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// What the monitor reconstructs from the frames it sees.
struct Monitor {
    model: Arc<Model>,
    cars: usize,
    feb_kn: Vec<f64>,
    pbc_kpa: Vec<f64>,
    level: BrakeLevel,
    applied_at: Option<f64>,
    standstill_at: Option<(f64, f64)>,
    last_v: f64,
    rows: Vec<Vec<f64>>,
    log: Option<(std::io::BufWriter<std::fs::File>, String)>,
    log_iface: String,
    log_base_s: f64,
    log_error: Option<std::io::Error>,
}

impl Monitor {
    fn valid(msg: &MessageDef, f: &Frame) -> bool {
        match msg.e2e_data_id {
            Some(id) => f.payload().first() == Some(&e2e::crc(id, f.payload())),
            None => true,
        }
    }

    fn on(&mut self, s: &Stamped) {
        if let Some((w, line)) = &mut self.log {
            line.clear();
            let t_us = ((self.log_base_s + s.t_s) * 1e6).round().max(0.0) as u64;
            candump::write_line(
                line,
                &LogFrame {
                    time_us: Some(t_us),
                    iface: self.log_iface.clone(),
                    id: s.frame.id,
                    extended: false,
                    data: s.frame.payload().to_vec(),
                },
            );
            if let Err(e) = w.write_all(line.as_bytes()) {
                self.log_error.get_or_insert(e);
            }
        }
        let f = &s.frame;
        let Some(msg) = MessageDef::by_id(f.id) else {
            return;
        };
        if !Self::valid(msg, f) {
            return;
        }
        let Some(v) = frame::values(msg, f) else {
            return;
        };
        let fam = msg.family();
        let index = |base: u32| (f.id - base) as usize;
        match fam {
            "BrakeCommand" => {
                self.level = frame::level_from_code(v[sig::brake_command::LEVEL]);
                if self.applied_at.is_none() && self.level != BrakeLevel::Release {
                    self.applied_at = Some(s.t_s);
                }
            }
            "ElectricBrakeFeedback" => {
                if let Some(x) = self
                    .feb_kn
                    .get_mut(index(sig::electric_brake_feedback::FIRST_ID))
                {
                    *x = v[sig::electric_brake_feedback::FORCE_ACHIEVED];
                }
            }
            "UnitBrakeCommand" => {
                let u = index(sig::unit_brake_command::FIRST_ID);
                if let Some(unit) = self.model.consist.units().get(u) {
                    for (slot, car) in unit.cars().enumerate() {
                        if let (Some(p), Some(x)) = (
                            v.get(sig::unit_brake_command::PRESSURE_CAR1 + slot),
                            self.pbc_kpa.get_mut(car),
                        ) {
                            *x = *p;
                        }
                    }
                }
            }
            "VehicleMotion" => self.on_motion(s.t_s, &v),
            _ => {}
        }
    }

    fn on_motion(&mut self, t: f64, v: &[f64; 8]) {
        use sig::vehicle_motion as vm;
        let Some(t0) = self.applied_at else { return };
        if self.standstill_at.is_some() || t <= t0 {
            return;
        }
        let (speed, x, a_total) = (v[vm::SPEED], v[vm::DISTANCE], v[vm::DECELERATION]);
        let fab: Vec<f64> = self
            .pbc_kpa
            .iter()
            .map(|p| self.model.cylinder.force_n(*p) / 1000.0)
            .collect();
        let total: f64 = self.feb_kn.iter().chain(&fab).sum::<f64>() * 1000.0;
        let mut row = vec![
            t - t0,
            speed,
            x,
            self.model.curves.target(self.level, self.last_v),
            total / self.model.total_mass_dyn_kg,
            a_total,
        ];
        for car in 0..self.cars {
            row.push(self.feb_kn.get(car).copied().unwrap_or(0.0));
            row.push(fab.get(car).copied().unwrap_or(0.0));
            row.push(self.pbc_kpa.get(car).copied().unwrap_or(0.0));
        }
        self.rows.push(row);
        self.last_v = speed;
        if v[vm::STANDSTILL] > 0.5 {
            self.standstill_at = Some((t, x));
        }
    }
}

/// Runs the node until standstill (plus `hold_s`), the time limit, or a shutdown signal.
pub async fn run(model: Arc<Model>, opts: RunOptions) -> Result<RunReport, RunError> {
    if opts.clock == ClockKind::Virtual && matches!(opts.bus, BusChoice::Iface(_)) {
        return Err(RunError::Usage(
            "--clock virtual runs faster than real time and needs --bus virtual; a real interface needs --clock real".into(),
        ));
    }
    let wall = std::time::Instant::now();
    let vbus = VirtualBus::new();
    let roles = build_roles(&model, &opts)?;
    let mut mon_port = open_port(&opts.bus, &vbus, true)?;
    let mut ports = Vec::new();
    for _ in &roles {
        ports.push(open_port(&opts.bus, &vbus, false)?);
    }
    let mut inject_port = open_port(&opts.bus, &vbus, false)?;
    let log = match &opts.candump {
        Some(p) => {
            let f = std::fs::File::create(p).map_err(|source| RunError::Candump {
                path: p.display().to_string(),
                source,
            })?;
            Some((std::io::BufWriter::new(f), String::with_capacity(64)))
        }
        None => None,
    };
    let epoch = Epoch::now(opts.clock);
    let tick = Duration::from_secs_f64(opts.tick_s);
    let (stop_tx, stop_rx) = watch::channel(Stop::Run);
    let mut handles = Vec::new();
    for ((role, silent_at), port) in roles.into_iter().zip(ports) {
        let span = tracing::info_span!("role", name = %role.name());
        let fut = role_task(role, port, epoch, tick, stop_rx.clone(), silent_at).instrument(span);
        handles.push(tokio::spawn(fut));
    }
    let inject = opts.inject.clone();
    let mut inject_stop = stop_rx.clone();
    let injector = tokio::spawn(async move {
        for f in &inject {
            let t = f.time_us.unwrap_or(0) as f64 / 1e6;
            tokio::select! {
                _ = inject_stop.changed() => return,
                _ = tokio::time::sleep_until(epoch.tokio + Duration::from_secs_f64(t)) => {}
            }
            if let Some(fr) = Frame::from_parts(f.id, &f.data) {
                inject_port.send(t, fr).await;
            }
        }
    });

    let cars = model.consist.cars();
    let mut mon = Monitor {
        model: model.clone(),
        cars,
        feb_kn: vec![0.0; cars],
        pbc_kpa: vec![0.0; cars],
        level: BrakeLevel::Release,
        applied_at: None,
        standstill_at: None,
        last_v: opts.v0_kmh,
        rows: Vec::new(),
        log,
        log_iface: opts.log_iface.clone(),
        log_base_s: if opts.clock == ClockKind::Real {
            epoch.unix_s
        } else {
            0.0
        },
        log_error: None,
    };
    let deadline = epoch.tokio + Duration::from_secs_f64(opts.t_max_s);
    let mut signal = std::pin::pin!(shutdown_signal());
    let mut shutdown = false;
    let mut node_time = 0.0;
    loop {
        tokio::select! {
            s = mon_port.recv(|| epoch.elapsed_s()) => {
                let Some(s) = s else { break };
                node_time = s.t_s;
                mon.on(&s);
                if mon.standstill_at.is_some_and(|(t, _)| s.t_s >= t + opts.hold_s) {
                    break;
                }
            }
            _ = tokio::time::sleep_until(deadline) => {
                tracing::warn!(t_max_s = opts.t_max_s, "time limit reached before standstill");
                break;
            }
            _ = &mut signal => {
                tracing::info!("shutdown signal: putting the safe state on the bus");
                shutdown = true;
                break;
            }
        }
    }
    let _ = stop_tx.send(if shutdown {
        Stop::Shutdown
    } else {
        Stop::Finish
    });
    let mut tasks = Vec::new();
    for h in handles {
        match h.await {
            Ok(r) => tasks.push(r),
            Err(e) => tasks.push(TaskReport {
                role: RoleReport {
                    name: "?".into(),
                    ..Default::default()
                },
                latency: LatencyStats::default(),
                port: PortStats::default(),
                ticks: 0,
                error: Some(format!("task failed: {e}")),
            }),
        }
    }
    let _ = injector.await;
    // The last frames (a safe state among them) still go to the log.
    while let Some(s) = mon_port.try_recv(epoch.elapsed_s()) {
        mon.on(&s);
    }
    if let Some((w, _)) = &mut mon.log
        && let Err(e) = w.flush()
    {
        mon.log_error.get_or_insert(e);
    }
    if let Some(e) = mon.log_error.take() {
        return Err(RunError::Candump {
            path: opts
                .candump
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            source: e,
        });
    }
    let mut latency = LatencyStats::default();
    let mut ports = PortStats::default();
    let mut e2e_total = e2e::Counts::default();
    for t in &tasks {
        latency.merge(&t.latency);
        ports.add(&t.port);
        e2e_total.merge(&t.role.e2e);
    }
    let (stopped, stop_time_s, stop_distance_m) = match mon.standstill_at {
        Some((t, x)) => (true, t - mon.applied_at.unwrap_or(0.0), x),
        None => (
            false,
            mon.rows
                .last()
                .and_then(|r| r.first())
                .copied()
                .unwrap_or(0.0),
            mon.rows
                .last()
                .and_then(|r| r.get(2))
                .copied()
                .unwrap_or(0.0),
        ),
    };
    Ok(RunReport {
        consist: model.consist.to_string(),
        cars,
        stopped,
        shutdown,
        stop_distance_m,
        stop_time_s,
        applied_at_s: mon.applied_at,
        node_time_s: node_time,
        wall_s: wall.elapsed().as_secs_f64(),
        columns: crate::simulator::csv_columns(cars),
        rows: std::mem::take(&mut mon.rows),
        missed_ticks: latency.missed,
        latency,
        ports,
        monitor: mon_port.stats,
        e2e: e2e_total,
        tasks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fault_specs() {
        let f = FaultSpec::parse("tcu:3@20s").unwrap();
        assert_eq!(
            (f.role, f.at_s, f.mode),
            (FaultRole::Tcu(3), 20.0, FaultMode::Fault)
        );
        let f = FaultSpec::parse("ccu@12.5").unwrap();
        assert_eq!((f.role, f.mode), (FaultRole::Ccu, FaultMode::Silent));
        assert_eq!(
            FaultSpec::parse("ebcu:2@5s:silent").unwrap().role,
            FaultRole::Ebcu(2)
        );
        for bad in [
            "tcu@3s",
            "ccu",
            "ccu@x",
            "vehicle@1:fault",
            "pump@1",
            "tcu:0@1",
        ] {
            assert!(FaultSpec::parse(bad).is_err(), "{bad}");
        }
        assert!(RoleSet::parse("ccu,vehicle").unwrap().vehicle);
        assert!(RoleSet::parse("ccu,pump").is_err());
    }
}
