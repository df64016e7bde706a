//! `--tick-source sync`: every role's tick is a SYNC frame on the bus (CiA 301), counted by
//! `node::canopen::sync`. With `--sync ccu` the CCU's producer, a task of this process on its
//! own timer, puts a SYNC with its counter on the bus each tick; with `--sync rig` a rig's
//! master does (python-canopen's `network.sync.start`), and owns the clock.

use super::bus::Port;
use super::clock::{Epoch, Ticker, mono_ns};
use super::run::{RunError, Stop};
use crate::node::canopen::cob;
use crate::node::canopen::sync::{SyncCount, SyncHeard};
use crate::wire::frame::Frame;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;
use tokio::sync::watch;

/// A tick of the bus: its index, and what its wake is late against (monotonic ns): the CCU's
/// SYNC's due time, or a rig's SYNC's arrival.
pub type SyncTick = (u64, i128);

/// The SYNCs' arrivals: a frame's bus time becomes SYNC time, the tick of the last SYNC that
/// came before it (and how long after it), so that a frame is stamped with the tick it was sent
/// in, whenever the rig's SYNC began.
#[derive(Debug)]
pub struct SyncTimeline {
    tick_s: f64,
    /// The last SYNCs: (arrival, s since the epoch; tick).
    recent: Mutex<VecDeque<(f64, u64)>>,
}

/// The SYNCs kept: more than a frame waits in a queue.
const KEPT: usize = 256;

impl SyncTimeline {
    pub fn new(tick_s: f64) -> Self {
        Self {
            tick_s,
            recent: Mutex::new(VecDeque::with_capacity(KEPT)),
        }
    }

    fn record(&self, t_s: f64, k: u64) {
        let mut r = self.recent.lock().unwrap_or_else(PoisonError::into_inner);
        if r.len() == KEPT {
            r.pop_front();
        }
        r.push_back((t_s, k));
    }

    /// Bus time `t_s` as SYNC time: tick k's time plus the time since SYNC k, within the tick
    /// (before the first SYNC: tick 0).
    pub fn time_of(&self, t_s: f64) -> f64 {
        let r = self.recent.lock().unwrap_or_else(PoisonError::into_inner);
        let (at, k) = r
            .iter()
            .rev()
            .find(|(at, _)| *at <= t_s)
            .copied()
            .unwrap_or((t_s, 0));
        let within = (t_s - at).clamp(0.0, self.tick_s * 0.999);
        k as f64 * self.tick_s + within
    }
}

async fn next(t: &mut Option<Ticker>) -> Option<u64> {
    match t {
        Some(t) => t.tick().await.ok().map(|tk| tk.k),
        None => std::future::pending().await,
    }
}

/// The SYNC counter's task: the ticks it publishes, which every role's ticker follows. At the
/// run's stop it publishes one tick more, so that every role, waiting for a SYNC that may
/// never come, sees the stop.
pub(super) fn spawn_sync(
    epoch: Epoch,
    tick: Duration,
    mut stop: watch::Receiver<Stop>,
    mut port: Port,
    produce: bool,
    timeline: Option<Arc<SyncTimeline>>,
) -> Result<watch::Receiver<SyncTick>, RunError> {
    let mut producer = if produce {
        Some(Ticker::new(epoch, tick).map_err(RunError::Runtime)?)
    } else {
        None
    };
    let (tx, rx) = watch::channel((0u64, 0i128));
    tokio::spawn(async move {
        let mut count = SyncCount::default();
        loop {
            tokio::select! {
                biased;
                _ = stop.changed() => {
                    let _ = tx.send((count.k() + 1, mono_ns()));
                    break;
                }
                Some(k) = next(&mut producer) => {
                    let c = SyncCount::counter_of(k);
                    if let Some(f) = Frame::from_parts(cob::SYNC, &[c]) {
                        port.send(k as f64 * tick.as_secs_f64(), f).await;
                    }
                }
                s = port.recv(|| epoch.elapsed_s()) => {
                    let Some(s) = s else { break };
                    if s.frame.id != cob::SYNC {
                        continue;
                    }
                    if let SyncHeard::Tick { k, .. } = count.on_sync(s.frame.payload()) {
                        if let Some(tl) = &timeline {
                            tl.record(s.t_s, k);
                        }
                        // The CCU's SYNC is due on its schedule, so a wake is late against that,
                        // as a timer's is (and as cyclictest's); a rig's, against its arrival.
                        let due = epoch.mono_ns + tick.as_nanos() as i128 * i128::from(k);
                        let reference = if produce { due } else { mono_ns() };
                        if tx.send((k, reference)).is_err() {
                            break;
                        }
                    }
                }
            }
        }
        tracing::info!(
            ticks = count.k(),
            lost = count.lost,
            doubled = count.doubled,
            malformed = count.malformed,
            "SYNC counted"
        );
    });
    Ok(rx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frames_arrival_becomes_the_tick_of_the_last_sync_before_it() {
        let tl = SyncTimeline::new(0.01);
        // The rig's SYNC began 1.234 s after the node's start: ticks 1, 2, 3.
        for (k, t) in [(1, 1.234), (2, 1.244), (3, 1.2545)] {
            tl.record(t, k);
        }
        let tick = |t: f64| (tl.time_of(t) / 0.01).floor() as u64;
        assert_eq!(tick(1.0), 0, "before the first SYNC");
        assert_eq!(tick(1.2341), 1);
        assert_eq!(tick(1.2439), 1);
        assert_eq!(tick(1.2441), 2);
        assert_eq!(tick(1.30), 3, "long after the last: still within its tick");
        assert!(
            tl.time_of(1.2441) < tl.time_of(1.2442),
            "order within a tick kept"
        );
    }
}
