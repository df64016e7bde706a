//! The run's clock tasks, part of the I/O shell: on the real clock with `--tick-source shared` the
//! process's one ticker; on the virtual clock a pacer, the run's one timer, whose ticks every
//! role follows ([`Beat`]).
//!
//! **Why the pacer.** A timer a role is a wheel entry reset, fired and woken every tick. And
//! tokio (`runtime::time::reregister`) wakes its driver whenever a timer is reset to a deadline
//! before the driver's next wake, which it learns only when it processes or parks: with a
//! driver that has I/O that wake is an eventfd write, a system call a role a tick
//! (docs/performance.md has what it cost). The pacer keeps two timers, at the next tick and the one after
//! it, so that its own reset is never before the next wake either. It wakes the roles in the
//! order they were spawned: the virtual clock stays deterministic.

use super::clock::{ClockKind, Epoch, Ticker};
use super::run::{RunError, Stop};
use crate::config::run::{RunOptions, SyncBy, TickSource};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::task::{Context, Poll, Waker};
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

/// What a role's ticker follows instead of a timer of its own.
#[derive(Clone)]
pub enum Follow {
    /// The real clock's one ticker (`--tick-source shared`): the ticks it published.
    Shared(watch::Receiver<u64>),
    /// The virtual clock's pacer.
    Paced(Arc<Beat>),
    /// The SYNC frames on the bus (`--tick-source sync`), and on SocketCAN their arrivals (on
    /// the virtual bus a frame's time is its sender's tick already).
    Sync(
        watch::Receiver<super::sync::SyncTick>,
        Option<Arc<super::sync::SyncTimeline>>,
    ),
}

/// The virtual clock's last tick, and the roles waiting for the next, a slot each.
#[derive(Default)]
pub struct Beat {
    k: AtomicU64,
    waiting: Mutex<Vec<Option<Waker>>>,
}

impl Beat {
    /// Ready once tick `k` has come; else the role in `slot` is woken when it does.
    pub(super) fn poll_tick(&self, k: u64, slot: usize, cx: &mut Context<'_>) -> Poll<()> {
        if self.k.load(Ordering::Acquire) >= k {
            return Poll::Ready(());
        }
        let mut waiting = self.waiting.lock().unwrap_or_else(PoisonError::into_inner);
        if waiting.len() <= slot {
            waiting.resize(slot + 1, None);
        }
        if let Some(w) = waiting.get_mut(slot) {
            match w {
                Some(w) if w.will_wake(cx.waker()) => {}
                _ => *w = Some(cx.waker().clone()),
            }
        }
        // Published between the first look and the lock: not missed.
        if self.k.load(Ordering::Acquire) >= k {
            return Poll::Ready(());
        }
        Poll::Pending
    }

    /// Tick `k` has come: wakes every waiting role, in slot order.
    fn publish(&self, k: u64) {
        self.k.store(k, Ordering::Release);
        let mut waiting = self.waiting.lock().unwrap_or_else(PoisonError::into_inner);
        for w in waiting.iter_mut().filter_map(Option::take) {
            w.wake();
        }
    }
}

/// The run's clock tasks: the virtual clock's pacer; on the real clock with `--tick-source
/// shared`, the one ticker that every role follows (what each role's ticker is to follow).
pub(super) fn spawn_clocks(
    opts: &RunOptions,
    epoch: Epoch,
    stop: &watch::Receiver<Stop>,
    sync: Option<super::bus::Port>,
) -> Result<Option<Follow>, RunError> {
    let tick = Duration::from_secs_f64(opts.tick_s);
    if opts.clock == ClockKind::Virtual {
        return Ok(Some(Follow::Paced(spawn_pacer(&epoch, tick))));
    }
    if let Some(port) = sync {
        let produce = opts.real.ticks == TickSource::Sync(SyncBy::Ccu);
        let tl =
            (!opts.bus.is_virtual()).then(|| Arc::new(super::sync::SyncTimeline::new(opts.tick_s)));
        return super::sync::spawn_sync(epoch, tick, stop.clone(), port, produce, tl.clone())
            .map(|rx| Some(Follow::Sync(rx, tl)));
    }
    (opts.real.ticks == TickSource::Shared)
        .then(|| spawn_clock(epoch, tick, stop.clone()).map(Follow::Shared))
        .transpose()
}

/// Publishes every tick of `tick` from `epoch` for as long as a role follows the beat: a role
/// sees the run's stop at its next tick, so the ticks go on past the stop until the last role
/// has ended.
pub(super) fn spawn_pacer(epoch: &Epoch, tick: Duration) -> Arc<Beat> {
    let start = epoch.tokio;
    let at = move |k: u32| -> Instant { start + tick * k };
    let beat = Arc::new(Beat::default());
    let ours = beat.clone();
    tokio::spawn(async move {
        let mut timers = [Box::pin(sleep_until(at(1))), Box::pin(sleep_until(at(2)))];
        let mut k = 1u32;
        loop {
            // Tick k's timer: at(1) first, then the two take turns.
            let Some(t) = timers.get_mut(((k + 1) % 2) as usize) else {
                return;
            };
            t.as_mut().await;
            if Arc::strong_count(&ours) == 1 {
                return;
            }
            ours.publish(u64::from(k));
            // Two ticks on: the other timer holds the next one meanwhile.
            t.as_mut().reset(at(k.saturating_add(2)));
            k = k.saturating_add(1);
        }
    });
    beat
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[tokio::test]
    async fn the_beat_wakes_its_followers_in_slot_order_whatever_order_they_came_in() {
        let beat = Arc::new(Beat::default());
        let seen = Arc::new(Mutex::new(Vec::new()));
        let mut tasks = Vec::new();
        for slot in [2usize, 0, 1] {
            let (beat, seen) = (beat.clone(), seen.clone());
            tasks.push(tokio::spawn(async move {
                for k in 1..=3u64 {
                    std::future::poll_fn(|cx| beat.poll_tick(k, slot, cx)).await;
                    seen.lock().unwrap().push((k, slot));
                }
            }));
        }
        for k in 1..=3 {
            // Every follower waits (none is ready before its tick is published).
            tokio::task::yield_now().await;
            assert_eq!(seen.lock().unwrap().len(), 3 * (k as usize - 1));
            beat.publish(k);
        }
        for t in tasks {
            t.await.unwrap();
        }
        let want: Vec<_> = (1..=3u64)
            .flat_map(|k| (0..3usize).map(move |s| (k, s)))
            .collect();
        assert_eq!(*seen.lock().unwrap(), want);
    }

    #[tokio::test]
    async fn a_follower_late_to_a_published_tick_does_not_wait() {
        let beat = Beat::default();
        beat.publish(5);
        // A role that stalled past ticks 3-5 takes them at once, one call a tick.
        for k in 3..=5 {
            std::future::poll_fn(|cx| beat.poll_tick(k, 0, cx)).await;
        }
    }
}
