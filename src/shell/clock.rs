//! The node's tick, part of the I/O shell. Two clocks share the same code path:
//!
//! - **real**: an absolute `timerfd` (CLOCK_MONOTONIC, `TFD_TIMER_ABSTIME`) read through tokio's
//!   `AsyncFd`: µs resolution, no drift (`next = epoch + k·period`), and the read returns the
//!   number of expirations, so a missed tick is counted and skipped, never bunched;
//! - **virtual**: tokio's paused clock, which jumps to the next tick as soon as every task is
//!   idle: deterministic and faster than real time. Its ticks come from the run's pacer
//!   (`shell::ticks`), which every role's ticker follows.

use nix::sys::time::TimeSpec;
use nix::sys::timerfd::{
    ClockId as TimerClock, Expiration, TimerFd, TimerFlags, TimerSetTimeFlags,
};
use nix::time::{ClockId, clock_gettime};
use std::io;
use std::os::fd::{AsFd, AsRawFd, BorrowedFd, RawFd};
use std::sync::Arc;
use std::time::Duration;
use tokio::io::unix::AsyncFd;

pub use super::latency::LatencyStats;
pub use super::process::{process_cpu_s, process_rss_kb, random_u64};
use super::ticks::{Beat, Follow};

pub use crate::config::run::ClockKind;

/// The common start of every task's schedule.
#[derive(Debug, Clone, Copy)]
pub struct Epoch {
    pub tokio: tokio::time::Instant,
    /// CLOCK_MONOTONIC at the epoch, ns.
    pub mono_ns: i128,
    /// Wall-clock seconds since 1970 at the epoch (for candump timestamps on a real clock).
    pub unix_s: f64,
    pub kind: ClockKind,
}

pub(super) fn mono_ns() -> i128 {
    clock_gettime(ClockId::CLOCK_MONOTONIC)
        .map(|t| i128::from(t.tv_sec()) * 1_000_000_000 + i128::from(t.tv_nsec()))
        .unwrap_or(0)
}

impl Epoch {
    pub fn now(kind: ClockKind) -> Self {
        let unix_s = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        Self {
            tokio: tokio::time::Instant::now(),
            mono_ns: mono_ns(),
            unix_s,
            kind,
        }
    }

    /// An epoch on the tick grid of the Unix time (real clock): tick k of every process that
    /// starts so is the same instant, and its index on the grid is its freshness value
    /// (`wire::secoc`). The epoch is then up to a tick in the past, and the first tick comes
    /// within one. On the virtual clock, `now`.
    pub fn on_grid(kind: ClockKind, tick_s: f64) -> Self {
        let e = Self::now(kind);
        let tick_ns = ((tick_s * 1e9).round() as i128).max(1);
        if kind == ClockKind::Virtual {
            return e;
        }
        let unix_ns = (e.unix_s * 1e9).round() as i128;
        let back = unix_ns.rem_euclid(tick_ns);
        let tokio = u64::try_from(back)
            .ok()
            .and_then(|b| e.tokio.checked_sub(std::time::Duration::from_nanos(b)))
            .unwrap_or(e.tokio);
        Self {
            tokio,
            mono_ns: e.mono_ns - back,
            unix_s: (unix_ns - back) as f64 / 1e9,
            kind,
        }
    }

    /// The epoch's index on the Unix time's grid of `tick_s` (real clock, `on_grid`).
    pub fn grid_index(&self, tick_s: f64) -> u64 {
        (self.unix_s / tick_s).round().max(0.0) as u64
    }

    /// Seconds since the epoch on this clock.
    pub fn elapsed_s(&self) -> f64 {
        match self.kind {
            ClockKind::Virtual => self.tokio.elapsed().as_secs_f64(),
            ClockKind::Real => (mono_ns() - self.mono_ns) as f64 / 1e9,
        }
    }
}

/// Records the wake latency and lateness of tick `k` seen now, `n` ticks after the last wake.
fn record_real(
    stats: &mut LatencyStats,
    epoch: &Epoch,
    period: Duration,
    phase: Duration,
    k: u64,
    n: u64,
) {
    let due = epoch.mono_ns + period.as_nanos() as i128 * i128::from(k) + phase.as_nanos() as i128;
    let late_us = (mono_ns() - due) as f64 / 1000.0;
    stats.record(late_us);
    if late_us > period.as_secs_f64() * 0.5e6 {
        stats.late += 1;
    }
    stats.missed += n - 1;
    stats.past_period += u64::from(n > 1);
}

/// One wake-up of a role's ticker: the tick index it is for, and how it came.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wake {
    pub k: u64,
    /// The scheduled time of this tick, s since the epoch.
    pub t_s: f64,
    /// Ticks skipped since the previous wake-up.
    pub missed: u64,
    /// A tap held the task back at this tick (a stalled host): it does nothing in it, and its
    /// next tick catches up.
    pub held: bool,
}

/// `AsyncFd` wants `AsRawFd`, which nix's TimerFd only offers as `AsFd`.
struct Timer(TimerFd);

impl AsRawFd for Timer {
    fn as_raw_fd(&self) -> RawFd {
        self.0.as_fd().as_raw_fd()
    }
}

impl AsFd for Timer {
    fn as_fd(&self) -> BorrowedFd<'_> {
        self.0.as_fd()
    }
}

enum Inner {
    Real(AsyncFd<Timer>),
    /// Ticks handed out by one clock task of the process (`--tick-source shared`).
    Shared(tokio::sync::watch::Receiver<u64>),
    /// The virtual clock's pacer, whose beat this ticker's `slot` follows.
    Paced(Arc<Beat>, usize),
    /// The bus's SYNC frames (`--tick-source sync`), as the SYNC task counted them.
    Sync(tokio::sync::watch::Receiver<super::sync::SyncTick>),
}

pub struct Ticker {
    epoch: Epoch,
    period: Duration,
    /// Each tick k is due at epoch + k·period + phase (real clock only).
    phase: Duration,
    k: u64,
    inner: Inner,
    pub stats: LatencyStats,
    /// A tap that holds this task back at some ticks (a stalled host), as role slot `.1`.
    gate: Option<(super::tap::SharedTap, usize)>,
}

impl Ticker {
    pub fn new(epoch: Epoch, period: Duration) -> io::Result<Self> {
        Self::with_phase(epoch, period, Duration::ZERO)
    }

    /// A real ticker whose ticks come `phase` after the schedule's. The virtual clock's ticks
    /// come from the run's pacer ([`Self::following`]).
    pub fn with_phase(epoch: Epoch, period: Duration, phase: Duration) -> io::Result<Self> {
        let inner = match epoch.kind {
            ClockKind::Virtual => {
                return Err(io::Error::other(
                    "the virtual clock's ticks come from the run's pacer (shell::ticks), not a timer of a role's own",
                ));
            }
            ClockKind::Real => {
                let fd = TimerFd::new(
                    TimerClock::CLOCK_MONOTONIC,
                    TimerFlags::TFD_NONBLOCK | TimerFlags::TFD_CLOEXEC,
                )?;
                let first = epoch.mono_ns + period.as_nanos() as i128 + phase.as_nanos() as i128;
                let first = TimeSpec::new(
                    (first / 1_000_000_000) as i64,
                    (first % 1_000_000_000) as i64,
                );
                fd.set(
                    Expiration::IntervalDelayed(first, TimeSpec::from_duration(period)),
                    TimerSetTimeFlags::TFD_TIMER_ABSTIME,
                )?;
                // SAFETY: `Timer` owns the timerfd's OwnedFd, which stays open, and is the same fd,
                // for as long as the AsyncFd that owns the Timer lives.
                let afd = unsafe {
                    AsyncFd::register_with_interest(Timer(fd), tokio::io::Interest::READABLE)
                }
                .map_err(|e| io::Error::other(e.to_string()))?;
                Inner::Real(afd)
            }
        };
        Ok(Self {
            epoch,
            period,
            phase,
            k: 0,
            inner,
            stats: LatencyStats::default(),
            gate: None,
        })
    }

    /// A ticker that follows a clock task of the run: the real clock's one ticker (its `k`: one
    /// timer for every role instead of one each), or the virtual clock's pacer, as `slot`.
    pub fn following(epoch: Epoch, period: Duration, follow: Follow, slot: usize) -> Self {
        Self {
            epoch,
            period,
            k: 0,
            phase: Duration::ZERO,
            inner: match follow {
                Follow::Shared(rx) => Inner::Shared(rx),
                Follow::Paced(beat) => Inner::Paced(beat, slot),
                Follow::Sync(rx, _) => Inner::Sync(rx),
            },
            stats: LatencyStats::default(),
            gate: None,
        }
    }

    fn t_of(&self, k: u64) -> f64 {
        k as f64 * self.period.as_secs_f64()
    }

    /// This ticker with the ticks `tap` holds role slot `slot` back at missed, as a host that
    /// stalls misses them: its next tick catches up.
    pub fn gated(self, tap: super::tap::SharedTap, slot: usize) -> Self {
        Self {
            gate: Some((tap, slot)),
            ..self
        }
    }

    /// Waits for the next tick; one a tap holds the task back at comes `held`, so that the
    /// task still sees a stop in it.
    pub async fn tick(&mut self) -> io::Result<Wake> {
        let mut tk = self.next_tick().await?;
        if let Some((tap, slot)) = &self.gate
            && !tap.lock().wakes(*slot, crate::node::Tick(tk.k))
        {
            self.stats.missed += 1;
            tk.held = true;
        }
        Ok(tk)
    }

    /// The next SYNC the SYNC task counted, late against what the task gives: the CCU's
    /// SYNC's due time, or a rig's SYNC's arrival (the rig, not a schedule, sets the time).
    async fn sync_tick(&mut self) -> io::Result<Wake> {
        let Inner::Sync(rx) = &mut self.inner else {
            return Err(io::Error::other("not a SYNC ticker"));
        };
        loop {
            rx.changed()
                .await
                .map_err(|_| io::Error::other("the SYNC task stopped"))?;
            let (k, arrived) = *rx.borrow_and_update();
            if k <= self.k {
                continue;
            }
            let n = k - self.k;
            self.k = k;
            let late_us = (mono_ns() - arrived) as f64 / 1000.0;
            self.stats.record(late_us);
            self.stats.late += u64::from(late_us > self.period.as_secs_f64() * 0.5e6);
            self.stats.missed += n - 1;
            self.stats.past_period += u64::from(n > 1);
            let t_s = self.t_of(k);
            return Ok(Wake {
                k,
                t_s,
                missed: n - 1,
                held: false,
            });
        }
    }

    async fn next_tick(&mut self) -> io::Result<Wake> {
        match &mut self.inner {
            Inner::Paced(beat, slot) => {
                self.k += 1;
                let (k, slot) = (self.k, *slot);
                std::future::poll_fn(|cx| beat.poll_tick(k, slot, cx)).await;
                self.stats.record(0.0);
                Ok(Wake {
                    k,
                    t_s: self.t_of(k),
                    missed: 0,
                    held: false,
                })
            }
            Inner::Real(fd) => loop {
                let mut guard = fd.readable().await?;
                let mut buf = [0u8; 8];
                match nix::unistd::read(fd.get_ref(), &mut buf) {
                    Ok(8) => {
                        // The read took every expiration: the fd is not readable until the
                        // next, so a second read to see EAGAIN would only cost a syscall a
                        // tick. (Tokio keeps the readiness if the driver saw a newer event.)
                        guard.clear_ready();
                        let n = u64::from_ne_bytes(buf).max(1);
                        self.k += n;
                        record_real(
                            &mut self.stats,
                            &self.epoch,
                            self.period,
                            self.phase,
                            self.k,
                            n,
                        );
                        return Ok(Wake {
                            k: self.k,
                            t_s: self.t_of(self.k),
                            missed: n - 1,
                            held: false,
                        });
                    }
                    Ok(_) => continue,
                    Err(nix::errno::Errno::EAGAIN) => {
                        guard.clear_ready();
                        continue;
                    }
                    Err(e) => return Err(e.into()),
                }
            },
            Inner::Sync(_) => self.sync_tick().await,
            Inner::Shared(rx) => loop {
                rx.changed()
                    .await
                    .map_err(|_| io::Error::other("the process's clock task stopped"))?;
                let k = *rx.borrow_and_update();
                if k > self.k {
                    let n = k - self.k;
                    self.k = k;
                    record_real(&mut self.stats, &self.epoch, self.period, self.phase, k, n);
                    return Ok(Wake {
                        k,
                        t_s: self.t_of(k),
                        missed: n - 1,
                        held: false,
                    });
                }
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wake_past_a_period_counts_once_and_the_ticks_it_skipped_each() {
        let epoch = Epoch::now(ClockKind::Real);
        let (p, mut s) = (Duration::from_millis(10), LatencyStats::default());
        record_real(&mut s, &epoch, p, Duration::ZERO, 1, 1);
        // Woken once for ticks 2-4: one wake past its period, two ticks skipped.
        record_real(&mut s, &epoch, p, Duration::ZERO, 4, 3);
        assert_eq!((s.count, s.missed, s.past_period), (2, 2, 1));
        let mut all = LatencyStats::default();
        all.merge(&s);
        all.merge(&s);
        assert_eq!((all.count, all.missed, all.past_period), (4, 4, 2));
    }

    #[tokio::test(start_paused = true)]
    async fn the_virtual_clock_ticks_on_its_schedule_with_nothing_missed() {
        let epoch = Epoch::now(ClockKind::Virtual);
        let beat = super::super::ticks::spawn_pacer(&epoch, Duration::from_millis(10));
        let mut t = Ticker::following(epoch, Duration::from_millis(10), Follow::Paced(beat), 0);
        for k in 1..=5 {
            let tick = t.tick().await.unwrap();
            assert_eq!((tick.k, tick.missed), (k, 0));
            assert!((tick.t_s - k as f64 * 0.01).abs() < 1e-12);
            assert!((epoch.elapsed_s() - tick.t_s).abs() < 1e-9);
        }
    }
}
