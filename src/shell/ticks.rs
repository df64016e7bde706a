//! The run's clock tasks, part of the I/O shell: on the real clock with `--tick-source shared` the
//! process's one ticker; on the virtual clock a pacer, two timers at the next tick and the one
//! after it, kept in tokio's timer wheel for the whole run.
//!
//! **Why the pacer.** tokio (1.54, `runtime::time::reregister`) wakes its driver, an eventfd write,
//! whenever a timer is reset to a deadline before the driver's next wake, and it learns that wake
//! only when it processes or parks. Each role resets its timer to the next tick just after the
//! wheel fired the last one, when the next wake is far off, so every role's tick cost a system
//! call: 23 424 of them for one stop of paper-tm-mmt, most of a virtual run's wall time on a VM.
//! With a pacer timer already at the next tick, the roles' resets are not before the next wake and
//! wake nothing. The roles' timers, their deadlines and their order are untouched: the run is the
//! same to the bit.

use super::clock::{ClockKind, Epoch, Ticker};
use super::options::RunOptions;
use super::run::{RunError, Stop};
use std::time::Duration;
use tokio::sync::watch;
use tokio::time::{Instant, sleep_until};

/// The process's one clock task: a real ticker whose ticks every role's task follows.
fn spawn_clock(
    epoch: Epoch,
    tick: Duration,
    mut stop: watch::Receiver<Stop>,
) -> Result<watch::Receiver<u64>, RunError> {
    let mut ticker = Ticker::new(epoch, tick).map_err(RunError::Runtime)?;
    let (tx, rx) = watch::channel(0u64);
    tokio::spawn(async move {
        loop {
            let tk = tokio::select! {
                biased;
                _ = stop.changed() => return,
                r = ticker.tick() => r,
            };
            match tk {
                Ok(tk) if tx.send(tk.k).is_ok() => {}
                _ => return,
            }
        }
    });
    Ok(rx)
}

/// The run's clock tasks: the virtual clock's pacer; on the real clock with `--tick-source
/// shared`, the one ticker that every role follows (its ticks, handed back).
pub(super) fn spawn_clocks(
    opts: &RunOptions,
    epoch: Epoch,
    stop: &watch::Receiver<Stop>,
) -> Result<Option<watch::Receiver<u64>>, RunError> {
    let tick = Duration::from_secs_f64(opts.tick_s);
    if opts.clock == ClockKind::Virtual {
        spawn_pacer(&epoch, tick, stop.clone());
    }
    (opts.shared_tick && opts.clock == ClockKind::Real)
        .then(|| spawn_clock(epoch, tick, stop.clone()))
        .transpose()
}

/// Keeps a timer at each of the next two ticks of `tick` from `epoch` until the run stops.
fn spawn_pacer(epoch: &Epoch, tick: Duration, mut stop: watch::Receiver<Stop>) {
    let start = epoch.tokio;
    let at = move |k: u32| -> Instant { start + tick * k };
    tokio::spawn(async move {
        let mut timers = [Box::pin(sleep_until(at(1))), Box::pin(sleep_until(at(2)))];
        let mut k = 1u32;
        loop {
            let Some(t) = timers.get_mut((k % 2) as usize) else {
                return;
            };
            tokio::select! {
                biased;
                _ = stop.changed() => return,
                () = t.as_mut() => {}
            }
            // Two ticks on: the other timer holds the next one meanwhile.
            t.as_mut().reset(at(k.saturating_add(2)));
            k = k.saturating_add(1);
        }
    });
}
