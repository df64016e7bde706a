//! One role's tokio task: wait for the tick, hand the role the frames received before it, let
//! it step, send what it produced, and log its new events.

use super::bus::{Port, PortStats, Stamped};
use super::clock::{ClockKind, Epoch, LatencyStats, Ticker};
use super::run::Stop;
use crate::node::{Received, Role, RoleReport, Tick};
use crate::wire::frame::Frame;
use std::time::Duration;
use tokio::sync::watch;

/// Once a role's task ends.
#[derive(Debug, Clone)]
pub struct TaskReport {
    pub role: RoleReport,
    pub latency: LatencyStats,
    pub port: PortStats,
    pub ticks: u64,
    pub error: Option<String>,
}

/// What a task is given besides its role and port.
pub struct TaskSetup {
    pub epoch: Epoch,
    pub tick: Duration,
    pub stop: watch::Receiver<Stop>,
    /// The role falls silent from this node time on (a fault injection).
    pub silent_at: Option<f64>,
}

struct Loop {
    role: Box<dyn Role>,
    port: Port,
    pending: Option<Stamped>,
    out: Vec<Frame>,
    logged: usize,
    bus_off_seen: u64,
    silenced: bool,
}

impl Loop {
    /// Hands over the frames sent before tick `k` (at `t`). On the virtual clock a frame stamped
    /// at this very tick waits for the next one, so that the outcome does not depend on the
    /// tasks' order.
    fn receive(&mut self, epoch: &Epoch, k: Tick, t: f64) {
        let gate = epoch.kind == ClockKind::Virtual;
        loop {
            let s = match self.pending.take() {
                Some(s) => s,
                None => match self.port.try_recv(epoch.elapsed_s()) {
                    Some(s) => s,
                    None => break,
                },
            };
            if gate && s.t_s >= t - 1e-9 {
                self.pending = Some(s);
                break;
            }
            self.role.on_frame(&Received {
                k,
                t_s: s.t_s,
                frame: s.frame,
            });
        }
        if self.port.stats.bus_off > self.bus_off_seen {
            self.bus_off_seen = self.port.stats.bus_off;
            tracing::warn!(
                t,
                "bus-off error frame: reporting BUS_ERROR in the heartbeat"
            );
            self.role.on_bus_off(k);
        }
    }

    async fn send_out(&mut self, t: f64) {
        for f in &self.out {
            self.port.send(t, *f).await;
        }
    }

    async fn step(&mut self, k: Tick, t: f64) {
        self.out.clear();
        let out = &mut self.out;
        self.role.on_tick(k, &mut |f| out.push(f));
        self.send_out(t).await;
        let events = self.role.events();
        for e in events.iter().skip(self.logged) {
            tracing::info!("{e}");
        }
        self.logged = events.len();
    }

    async fn safe_state(&mut self, t: f64) {
        self.out.clear();
        let out = &mut self.out;
        self.role.safe_state(&mut |f| out.push(f));
        self.send_out(t).await;
        tracing::info!("safe state sent");
    }
}

pub async fn role_task(role: Box<dyn Role>, port: Port, mut s: TaskSetup) -> TaskReport {
    let mut l = Loop {
        role,
        port,
        pending: None,
        out: Vec::with_capacity(256),
        logged: 0,
        bus_off_seen: 0,
        silenced: false,
    };
    let mut ticker = match Ticker::new(s.epoch, s.tick) {
        Ok(t) => t,
        Err(e) => {
            return report(
                l,
                LatencyStats::default(),
                0,
                Some(format!("tick timer: {e}")),
            );
        }
    };
    let (mut ticks, mut last_t, mut error) = (0, 0.0, None);
    loop {
        let tk = tokio::select! {
            biased;
            _ = s.stop.changed() => break,
            r = ticker.tick() => r,
        };
        let tk = match tk {
            Ok(tk) => tk,
            Err(e) => {
                error = Some(format!("tick timer: {e}"));
                break;
            }
        };
        let (k, t) = (Tick(tk.k), tk.t_s);
        last_t = t;
        ticks += 1;
        l.receive(&s.epoch, k, t);
        if s.silent_at.is_some_and(|at| t + 1e-9 >= at) {
            if !l.silenced {
                l.silenced = true;
                tracing::warn!(t, "fault injection: falls silent");
            }
            continue;
        }
        l.step(k, t).await;
        if *s.stop.borrow() != Stop::Run {
            break;
        }
    }
    if *s.stop.borrow() == Stop::Shutdown && !l.silenced {
        l.safe_state(last_t).await;
    }
    report(l, ticker.stats, ticks, error)
}

fn report(l: Loop, latency: LatencyStats, ticks: u64, error: Option<String>) -> TaskReport {
    TaskReport {
        role: l.role.report(),
        latency,
        port: l.port.stats,
        ticks,
        error,
    }
}
