//! `--tick-source sync`: every role's tick is a SYNC frame on the bus (CiA 301), counted by
//! `node::canopen::sync`. With `--sync ccu` the CCU's producer, a task of this process on its
//! own timer, puts a SYNC with its counter on the bus each tick; with `--sync rig` a rig's
//! master does (python-canopen's `network.sync.start`), and owns the clock.

use super::bus::Port;
use super::clock::{Epoch, Ticker, mono_ns};
use super::run::{RunError, Stop};
use crate::node::canopen::cob;
use crate::node::canopen::sync::{SyncCount, SyncStep};
use crate::wire::frame::Frame;
use std::time::Duration;
use tokio::sync::watch;

/// A tick of the bus: its index, and when its SYNC arrived (monotonic ns).
pub type SyncTick = (u64, i128);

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
                    if let SyncStep::Tick { k, .. } = count.on_sync(s.frame.payload())
                        && tx.send((k, mono_ns())).is_err()
                    {
                        break;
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
