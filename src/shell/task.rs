//! One role's tokio task: wait for the tick, and drive the role through the node's contract
//! (`node::handover`): the frames received before the tick, its step, what it sends to the
//! bus; then log its new events. What a test does to it comes through a tap (`shell::tap`): a
//! tick its ticker says was held (a stalled host) does nothing, and its port hands the bus a
//! receipt of the frames the role acted on; that is all the task sees of one.

use super::bus::{Origin, Port, PortStats};
use super::clock::{ClockKind, Epoch, LatencyStats, Ticker};
use super::run::Stop;
use super::sync::SyncTimeline;
use super::tap::SharedTap;
use super::ticks::Follow;
use crate::node::handover::{Handover, Inlet, Stamping};
use crate::node::{Role, RoleReport, Tick};
use crate::wire::frame::Frame;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::watch;

/// Once a role's task ends.
#[derive(Debug, Clone)]
pub struct TaskReport {
    pub role: RoleReport,
    pub latency: LatencyStats,
    pub port: PortStats,
    pub ticks: u64,
    /// Its port's number on the virtual bus (the tap's ledger is by port).
    pub bus_id: Option<usize>,
    /// Injected frames of a sender that runs here that it acted on (`None`: a real bus).
    pub forged_acted: Option<u64>,
    pub error: Option<TaskFailure>,
}

/// Why a role's task ended before the run did.
#[derive(Debug, Clone, thiserror::Error)]
pub enum TaskFailure {
    /// Its timer failed (a real clock's timerfd).
    #[error("tick timer: {0}")]
    Timer(std::sync::Arc<std::io::Error>),
    /// It panicked or was cancelled: tokio's account of it.
    #[error("task failed: {0}")]
    Died(String),
}

/// A port read at a tick, as the contract reads a bus.
struct PortInlet<'a> {
    port: &'a mut Port,
    epoch: &'a Epoch,
    /// `--tick-source sync`: bus time as SYNC time.
    sync: Option<&'a SyncTimeline>,
    /// The bus-off count the role was last told of.
    bus_off_seen: &'a mut u64,
}

impl Inlet for PortInlet<'_> {
    type Token = Origin;
    fn next(&mut self) -> Option<(u64, Frame, Origin)> {
        let epoch = self.epoch;
        let s = self.port.try_recv(|| epoch.elapsed_s())?;
        let t_s = self.sync.map_or(s.t_s, |tl| tl.time_of(s.t_s));
        Some((crate::wire::us_of(t_s), s.frame, s.origin()))
    }
    fn acted(&mut self, o: Origin) {
        self.port.acted(o);
    }
    fn bus_off(&mut self) -> bool {
        if self.port.stats.bus_off <= *self.bus_off_seen {
            return false;
        }
        *self.bus_off_seen = self.port.stats.bus_off;
        tracing::warn!("bus-off error frame: reporting BUS_ERROR in the heartbeat");
        true
    }
}

/// What a task is given besides its role and port.
pub struct TaskSetup {
    pub epoch: Epoch,
    pub tick: Duration,
    pub stop: watch::Receiver<Stop>,
    /// A clock task of the run to follow (the virtual clock's pacer, or the real clock's one
    /// ticker with `--tick-source shared`) as `slot`, instead of a timer of the task's own.
    pub follow: Option<(Follow, usize)>,
    /// Its timer's offset in the tick (`--phases staggered`).
    pub phase: Duration,
    /// A test's tap on its ticks, as role slot `.1`.
    pub gate: Option<(SharedTap, usize)>,
}

struct Loop {
    role: Box<dyn Role>,
    port: Port,
    handover: Handover<Origin>,
    sync: Option<Arc<SyncTimeline>>,
    out: Vec<Frame>,
    logged: usize,
    bus_off_seen: u64,
}

impl Loop {
    /// Tick `k`: the frames before it, the step, the frames it sent on the bus.
    async fn step(&mut self, epoch: &Epoch, k: Tick, t: f64) {
        self.out.clear();
        let out = &mut self.out;
        let mut bus = PortInlet {
            port: &mut self.port,
            epoch,
            sync: self.sync.as_deref(),
            bus_off_seen: &mut self.bus_off_seen,
        };
        self.handover
            .tick(self.role.as_mut(), k, &mut bus, &mut |f| out.push(f));
        self.send_out(t).await;
        let events = self.role.events();
        for e in events.iter().skip(self.logged) {
            tracing::info!("{e}");
        }
        self.logged = events.len();
    }

    async fn send_out(&mut self, t: f64) {
        for f in &self.out {
            self.port.send(t, *f).await;
        }
    }

    async fn safe_state(&mut self, t: f64) {
        self.out.clear();
        let out = &mut self.out;
        self.role.on_safe_state(&mut |f| out.push(f));
        if !self.out.is_empty() {
            self.send_out(t).await;
            tracing::info!("safe state sent");
        }
    }
}

pub async fn role_task(role: Box<dyn Role>, port: Port, mut s: TaskSetup) -> TaskReport {
    let tick_us = (s.tick.as_micros() as u64).max(1);
    let stamping = match s.epoch.kind {
        ClockKind::Virtual => Stamping::sender_ticks(tick_us),
        ClockKind::Real => Stamping::arrival(tick_us),
    };
    let mut l = Loop {
        role,
        port,
        handover: Handover::new(stamping),
        sync: match &s.follow {
            Some((Follow::Sync(_, tl), _)) => tl.clone(),
            _ => None,
        },
        out: Vec::with_capacity(256),
        logged: 0,
        bus_off_seen: 0,
    };
    let ticker = match s.follow.take() {
        Some((f, slot)) => Ok(Ticker::following(s.epoch, s.tick, f, slot)),
        None => Ticker::with_phase(s.epoch, s.tick, s.phase),
    };
    let mut ticker = match ticker {
        Ok(t) => match s.gate.take() {
            Some((tap, slot)) => t.gated(tap, slot),
            None => t,
        },
        Err(e) => {
            let error = Some(TaskFailure::Timer(e.into()));
            return report(l, LatencyStats::default(), 0, error);
        }
    };
    let (mut ticks, mut last_t, mut error) = (0, 0.0, None);
    loop {
        // The stop is seen at the next tick, which always comes: a `changed()` raced against
        // the timer would register a waiter on the stop every tick of every role.
        let tk = ticker.tick().await;
        if *s.stop.borrow() != Stop::Run {
            break;
        }
        let tk = match tk {
            Ok(tk) => tk,
            Err(e) => {
                error = Some(TaskFailure::Timer(e.into()));
                break;
            }
        };
        if tk.held {
            continue;
        }
        (last_t, ticks) = (tk.t_s, ticks + 1);
        l.step(&s.epoch, Tick(tk.k), tk.t_s).await;
        if *s.stop.borrow() != Stop::Run {
            break;
        }
    }
    if *s.stop.borrow() == Stop::Shutdown {
        l.safe_state(last_t).await;
    }
    report(l, ticker.stats, ticks, error)
}

fn report(l: Loop, latency: LatencyStats, ticks: u64, error: Option<TaskFailure>) -> TaskReport {
    TaskReport {
        role: l.role.report(),
        latency,
        bus_id: l.port.bus_id(),
        forged_acted: None,
        port: l.port.stats,
        ticks,
        error,
    }
}
