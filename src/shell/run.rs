//! A run of the node: its ports, one task a role, frame injection, the monitor (this module's
//! own port) feeding the captures and the trace builder, and the end of the run at
//! standstill, at the time limit, or on Ctrl-C/SIGTERM (after which every role puts its safe
//! state on the bus).

use super::bus::{Port, PortStats, VirtualBus};
use super::clock::{ClockKind, Epoch, LatencyStats};
use super::instruments::{instruments, ledger};
use super::log::BusLog;
pub use super::report::RunReport;
use super::shared::SharedSocket;
use super::tap::SharedTap;
use super::task::{TaskReport, TaskSetup, role_task};
use super::watching::Watching;
use crate::config::run::{BusChoice, Checked, Phases, RunOptions, Sockets};
use crate::model::Model;
use crate::node::canopen::cob;
use crate::node::monitor::Monitor;
use crate::node::plan::PlanError;
use crate::node::{NodeError, RoleId, RoleReport};
use crate::wire::e2e;
use std::sync::{Arc, Mutex, PoisonError};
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
    #[error("capture file `{path}`: {source}")]
    CaptureWrite {
        path: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    Capture(#[from] super::capture::CaptureError),
    #[error("runtime: {0}")]
    Runtime(std::io::Error),
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error(transparent)]
    Realtime(#[from] super::realtime::RealtimeError),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    Run,
    Finish,
    Shutdown,
}

/// Runs the node on its own tokio runtime: paused (virtual) time on this thread, with no I/O
/// driver (the virtual bus needs none, and the paused clock then advances without a system
/// call; signals come through `shutdown::Listening`'s flag); the real clock
/// on this thread too with one worker (`--workers 1`, the default: no wake ever crosses to
/// another thread), or on that many worker threads.
pub fn run_blocking(model: Arc<Model>, opts: Checked) -> Result<RunReport, RunError> {
    let real = opts.real;
    let rt = match opts.clock {
        ClockKind::Virtual => tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .start_paused(true)
            .build(),
        ClockKind::Real if real.workers <= 1 => {
            if let Some(prio) = real.rt_priority {
                super::realtime::setup(prio)?;
            }
            tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
        }
        ClockKind::Real => {
            let mut b = tokio::runtime::Builder::new_multi_thread();
            b.worker_threads(real.workers.max(1)).enable_all();
            if let Some(prio) = real.rt_priority {
                super::realtime::setup(prio)?;
                b.on_thread_start(move || {
                    // Checked on the main thread by realtime::setup; a worker that cannot follow
                    // runs at normal priority, which the latency report shows.
                    let _ = super::realtime::set_fifo(prio);
                });
            }
            b.build()
        }
    }
    .map_err(RunError::Runtime)?;
    rt.block_on(run(model, opts))
}

/// A port; `waited` if its task waits for frames (the monitor), not only reads them at ticks.
fn open_port(
    bus: &BusChoice,
    vbus: &VirtualBus,
    echo: bool,
    ids: Option<&[u32]>,
    waited: bool,
) -> Result<Port, RunError> {
    let socket = if waited {
        Port::socketcan
    } else {
        Port::socketcan_polled
    };
    match bus {
        BusChoice::Virtual => Ok(Port::virtual_port(vbus, echo, ids)),
        BusChoice::Iface { name, .. } => socket(name, ids).map_err(|source| RunError::Bus {
            iface: name.clone(),
            source,
        }),
    }
}

/// A run's ports: the monitor's, each role's, the injector's.
struct Ports {
    mon: Port,
    roles: Vec<Port>,
    inject: Port,
    /// The SYNC task's (`--tick-source sync`): it sends and hears the SYNC.
    sync: Option<Port>,
}

/// The monitor sees every frame; each role only the IDs it receives (`rx`, role by role); the
/// injector nothing.
fn open_ports(
    opts: &RunOptions,
    vbus: &VirtualBus,
    rx: impl Iterator<Item = Vec<u32>>,
) -> Result<Ports, RunError> {
    let inject = open_port(&opts.bus, vbus, false, Some(&[]), false)?;
    if let BusChoice::Iface {
        name,
        sockets: Sockets::Shared,
    } = &opts.bus
    {
        let socket = SharedSocket::open(name).map_err(|source| RunError::Bus {
            iface: name.clone(),
            source,
        })?;
        let mon = Port::shared(&socket, true, None);
        let roles = rx.map(|ids| Port::shared(&socket, false, Some(&ids)));
        let sync = opts
            .sync_ticks()
            .then(|| Port::shared(&socket, true, Some(&[cob::SYNC])));
        return Ok(Ports {
            mon,
            roles: roles.collect(),
            inject,
            sync,
        });
    }
    let mon = open_port(&opts.bus, vbus, true, None, true)?;
    let roles = rx
        .map(|ids| open_port(&opts.bus, vbus, false, Some(&ids), false))
        .collect::<Result<_, _>>()?;
    let sync = opts
        .sync_ticks()
        .then(|| open_port(&opts.bus, vbus, true, Some(&[cob::SYNC]), true))
        .transpose()?;
    Ok(Ports {
        mon,
        roles,
        inject,
        sync,
    })
}

/// The captures asked for: stamped with the Unix time on a real clock.
fn open_logs(opts: &RunOptions, epoch: &Epoch) -> Result<Vec<BusLog>, RunError> {
    let base_s = if opts.clock == ClockKind::Real {
        epoch.unix_s
    } else {
        0.0
    };
    let r = &opts.record;
    r.captures
        .iter()
        .map(|p| BusLog::create(p, &r.log_iface, base_s).map_err(RunError::Capture))
        .collect()
}

type Clocks<'a> = (
    &'a watch::Receiver<Stop>,
    Option<super::ticks::Follow>,
    Option<SharedTap>,
);

/// One task a role, each in its span.
fn spawn_roles(
    opts: &RunOptions,
    epoch: Epoch,
    roles: Vec<Box<dyn crate::node::Role>>,
    ports: Vec<Port>,
    (stop, follow, gate): Clocks<'_>,
) -> Vec<(RoleId, tokio::task::JoinHandle<TaskReport>)> {
    let n = roles.len() as u32;
    let tick = Duration::from_secs_f64(opts.tick_s);
    let mut handles = Vec::new();
    for (i, (role, port)) in roles.into_iter().zip(ports).enumerate() {
        if let Some(k) = role.core().silence() {
            tracing::info!(role = %role.id(), k = k.0, "falls silent at this tick as planned (a --fault, or the desk at its timeline's end)");
        }
        let phase = if opts.real.phases == Phases::Staggered {
            tick * i as u32 / n.max(1)
        } else {
            Duration::ZERO
        };
        let span = tracing::info_span!("role", name = %role.id());
        let setup = TaskSetup {
            epoch,
            tick,
            stop: stop.clone(),
            follow: follow.clone().map(|f| (f, i)),
            phase,
            gate: gate.clone().map(|t| (t, i)),
        };
        let id = role.id();
        handles.push((
            id,
            tokio::spawn(role_task(role, port, setup).instrument(span)),
        ));
    }
    handles
}

/// Runs the node until standstill (plus `hold_s`), the time limit, or a shutdown signal.
pub async fn run(model: Arc<Model>, opts: Checked) -> Result<RunReport, RunError> {
    let opts: &RunOptions = &opts;
    // From here to the end, a signal puts the safe state on the bus instead of ending the
    // process (the roles' last frames and the drain are part of the run).
    let listening = super::shutdown::Listening::start();
    let wall = std::time::Instant::now();
    let cpu0 = super::clock::process_cpu_s();
    let rss0 = super::clock::process_rss_kb();
    let epoch = Epoch::on_grid(opts.clock, opts.tick_s);
    let cfg = super::auth::node_config(&model, opts, &epoch);
    let roles = opts.plan.build(&cfg)?;
    let ins = instruments(&cfg, opts, &roles).map(|i| Arc::new(Mutex::new(i)));
    let tap = ins.clone().map(SharedTap::of);
    let vbus = tap.clone().map_or_else(VirtualBus::new, VirtualBus::tapped);
    let Ports {
        mon: mut mon_port,
        roles: mut ports,
        inject: inject_port,
        sync: sync_port,
    } = open_ports(opts, &vbus, roles.iter().map(|r| r.rx_ids()))?;
    if let (Some(i), Some(id)) = (&ins, inject_port.bus_id()) {
        i.lock()
            .unwrap_or_else(PoisonError::into_inner)
            .injectors
            .push(id);
    }
    for p in ports.iter_mut().chain([&mut mon_port]) {
        p.set_epoch_unix(epoch.unix_s);
    }
    let logs = open_logs(opts, &epoch)?;
    let (stop_tx, stop_rx) = watch::channel(Stop::Run);
    let follow = super::ticks::spawn_clocks(opts, epoch, &stop_rx, sync_port)?;
    let gate = tap.clone().filter(|_| {
        ins.as_ref()
            .is_some_and(|i| i.lock().is_ok_and(|i| !i.late.is_empty()))
    });
    let handles = spawn_roles(opts, epoch, roles, ports, (&stop_rx, follow.clone(), gate));
    let sync = match &follow {
        Some(super::ticks::Follow::Sync(_, tl)) => tl.clone(),
        _ => None,
    };
    // The pacer ticks for as long as a role follows it.
    drop(follow);
    let injector = super::inject::spawn_injector(opts, inject_port, epoch, stop_rx.clone());
    let mut w = Watching {
        mon: Monitor::new(&cfg),
        logs,
        port: mon_port,
        shutdown: false,
        node_time: 0.0,
        keep_ids: opts.record.keep_ids.clone(),
        kept: Vec::new(),
        sync,
    };
    let (limits, seen) = ((opts.t_max_s, opts.hold_s), listening.seen());
    let mut w = tokio::spawn(async move {
        w.until_the_end(epoch, limits, seen).await;
        w
    })
    .await
    .map_err(|e| RunError::Runtime(std::io::Error::other(format!("monitor task: {e}"))))?;
    let _ = stop_tx.send(if w.shutdown {
        Stop::Shutdown
    } else {
        Stop::Finish
    });
    let mut tasks = Vec::new();
    for (id, h) in handles {
        tasks.push(h.await.unwrap_or_else(|e| failed_task(id, &e)));
    }
    let injected = injector.await.unwrap_or_default();
    w.drain(epoch)?;
    let forged = ledger(opts, tap.as_ref(), &mut tasks);
    let mut r = super::report::assemble(&model, w, tasks, wall.elapsed().as_secs_f64());
    r.forged_acted = forged;
    r.cpu_s = super::clock::process_cpu_s() - cpu0;
    r.rss_kb = (rss0, super::clock::process_rss_kb());
    r.injected = injected;
    Ok(r)
}

/// The report of a task that panicked or was cancelled: the role it ran, and why.
fn failed_task(id: RoleId, e: &tokio::task::JoinError) -> TaskReport {
    TaskReport {
        role: RoleReport::new(id, e2e::Counts::default(), Vec::new()),
        latency: LatencyStats::default(),
        port: PortStats::default(),
        ticks: 0,
        bus_id: None,
        forged_acted: None,
        error: Some(super::task::TaskFailure::Died(e.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_task_that_panicked_is_reported_as_its_own_role_with_why() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        let e = rt
            .block_on(async { tokio::spawn(async { panic!("boom") }).await })
            .unwrap_err();
        let r = failed_task(RoleId::Tcu(3), &e);
        assert_eq!(r.role.role, RoleId::Tcu(3));
        let why = r.error.map(|e| e.to_string()).unwrap_or_default();
        assert!(
            why.starts_with("task failed: task ") && why.contains("panicked"),
            "{why}"
        );
    }
}
