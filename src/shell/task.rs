//! One role's tokio task: wait for the tick, hand the role the frames received before it, let
//! it step, send what it produced, and log its new events. It can also be made late on purpose
//! (`--stall`, `--miss-ticks`): a late task neither reads nor ticks, as on a host that stalls,
//! and its next tick catches up.

use super::bus::{Port, PortStats, Stamped};
use super::clock::{ClockKind, Epoch, LatencyStats, Ticker};
use super::run::Stop;
use super::ticks::Follow;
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

/// Seeded lateness: each tick is missed with probability `p`, never more than `max_run` in a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jitter {
    pub p: f64,
    pub seed: u64,
    pub max_run: u32,
}

/// splitmix64: a tiny, well-known generator, enough to draw missed ticks reproducibly.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// When a role's task is late on purpose.
#[derive(Debug, Clone, Default)]
pub struct Lateness {
    /// Ticks missed: `[from, to)`.
    pub stalls: Vec<(Tick, Tick)>,
    pub jitter: Option<Jitter>,
    state: u64,
    run: u32,
}

impl Lateness {
    pub fn new(stalls: Vec<(Tick, Tick)>, jitter: Option<Jitter>, stream: u64) -> Self {
        let state = jitter.map_or(0, |j| j.seed ^ stream.wrapping_mul(0xD6E8_FEB8_6659_FD93));
        Self {
            stalls,
            jitter,
            state,
            run: 0,
        }
    }

    /// Whether tick `k` is missed.
    fn misses(&mut self, k: Tick) -> bool {
        if self.stalls.iter().any(|(a, b)| k >= *a && k < *b) {
            return true;
        }
        let Some(j) = self.jitter else { return false };
        let draw = (splitmix(&mut self.state) >> 11) as f64 / (1u64 << 53) as f64;
        let miss = draw < j.p && self.run < j.max_run;
        self.run = if miss { self.run + 1 } else { 0 };
        miss
    }
}

/// What a task is given besides its role and port.
pub struct TaskSetup {
    pub epoch: Epoch,
    pub tick: Duration,
    pub stop: watch::Receiver<Stop>,
    /// The role falls silent from this tick on (a fault injection).
    pub silent_at: Option<Tick>,
    /// A clock task of the run to follow (the virtual clock's pacer, or the real clock's one
    /// ticker with `--tick-source shared`) as `slot`, instead of a timer of the task's own.
    pub follow: Option<(Follow, usize)>,
    /// Its timer's offset in the tick (`--phases staggered`).
    pub phase: Duration,
    pub lateness: Lateness,
}

struct Loop {
    role: Box<dyn Role>,
    port: Port,
    pending: Option<Stamped>,
    out: Vec<Frame>,
    logged: usize,
    bus_off_seen: u64,
    silenced: bool,
    tick_us: u64,
}

impl Loop {
    /// The tick a frame is stamped with: its sender's on the virtual bus (stamped at its tick's
    /// time), the one it arrived in on SocketCAN, never after the tick being handled.
    fn stamp(&self, epoch: &Epoch, us: u64, k: Tick) -> Tick {
        let at = match epoch.kind {
            ClockKind::Virtual => (us + self.tick_us / 2) / self.tick_us,
            ClockKind::Real => us / self.tick_us,
        };
        Tick(at.min(k.0))
    }

    /// Hands over the frames received before tick `k`: a frame stamped at this very tick (sent
    /// in it, on the virtual bus; arrived since its start, on SocketCAN) waits for the next
    /// one, so that the outcome does not depend on the tasks' order (on the real clock, on
    /// which of two tasks woken at one instant ran first).
    fn receive(&mut self, epoch: &Epoch, k: Tick) {
        loop {
            let s = match self.pending.take() {
                Some(s) => s,
                None => match self.port.try_recv(|| epoch.elapsed_s()) {
                    Some(s) => s,
                    None => break,
                },
            };
            let t_us = crate::wire::us_of(s.t_s);
            let at = self.stamp(epoch, t_us, Tick(u64::MAX));
            if at >= k {
                self.pending = Some(s);
                break;
            }
            let at = at.min(k);
            self.role.on_frame(&Received {
                k,
                at,
                frame: s.frame,
                forged: s.forged,
            });
        }
        if self.port.stats.bus_off > self.bus_off_seen {
            self.bus_off_seen = self.port.stats.bus_off;
            tracing::warn!(
                k = k.0,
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
        self.role.on_safe_state(&mut |f| out.push(f));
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
        tick_us: (s.tick.as_micros() as u64).max(1),
    };
    let ticker = match s.follow.take() {
        Some((f, slot)) => Ok(Ticker::following(s.epoch, s.tick, f, slot)),
        None => Ticker::with_phase(s.epoch, s.tick, s.phase),
    };
    let mut ticker = match ticker {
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
        // The stop is seen at the next tick, which always comes: a `changed()` raced against
        // the timer registered a waiter on the stop every tick of every role.
        let tk = ticker.tick().await;
        if *s.stop.borrow() != Stop::Run {
            break;
        }
        let tk = match tk {
            Ok(tk) => tk,
            Err(e) => {
                error = Some(format!("tick timer: {e}"));
                break;
            }
        };
        let k = Tick(tk.k);
        if s.lateness.misses(k) {
            ticker.stats.missed += 1;
            continue;
        }
        (last_t, ticks) = (tk.t_s, ticks + 1);
        l.receive(&s.epoch, k);
        if s.silent_at.is_some_and(|at| k >= at) {
            if !l.silenced {
                l.silenced = true;
                tracing::info!(
                    k = k.0,
                    "falls silent as planned (a --fault, or the driver at the timeline's end)"
                );
            }
            continue;
        }
        l.step(k, tk.t_s).await;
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
