//! The run's own port: every frame on the bus goes to the captures and the trace builder, until
//! the standstill has been held, the time limit, or a shutdown signal.

use super::bus::Port;
use super::clock::{ClockKind, Epoch};
use super::log::BusLog;
use super::run::RunError;
use super::shutdown::{SignalSeen, signalled};
use crate::node::monitor::Monitor;
use crate::wire::frame::Frame;
use std::time::Duration;

/// What the monitor saw by the end.
pub(super) struct Watching {
    pub(super) mon: Monitor,
    pub(super) logs: Vec<BusLog>,
    pub(super) port: Port,
    pub(super) shutdown: bool,
    pub(super) node_time: f64,
    pub(super) keep_ids: Vec<u32>,
    pub(super) kept: Vec<(f64, Frame)>,
    /// `--tick-source sync`: the monitor's time is SYNC time (the captures keep the bus's).
    pub(super) sync: Option<std::sync::Arc<super::sync::SyncTimeline>>,
}

impl Watching {
    /// A frame; its node time.
    fn on(&mut self, s: &super::bus::Stamped) -> f64 {
        for log in &mut self.logs {
            log.write(s);
        }
        let t = self.sync.as_ref().map_or(s.t_s, |tl| tl.time_of(s.t_s));
        self.node_time = t;
        if self.mon.on(t, &s.frame) {
            self.port.acted(s.origin());
        }
        if self.keep_ids.contains(&s.frame.id) {
            self.kept.push((t, s.frame));
        }
        t
    }

    /// The last frames (a safe state among them) still go to the log, which is then closed.
    pub(super) fn drain(&mut self, epoch: Epoch) -> Result<(), RunError> {
        self.port.release_all();
        while let Some(s) = self.port.try_recv(|| epoch.elapsed_s()) {
            self.on(&s);
        }
        self.mon.settle();
        for log in std::mem::take(&mut self.logs) {
            let path = log.path().display().to_string();
            log.finish()
                .map_err(|source| RunError::CaptureWrite { path, source })?;
        }
        Ok(())
    }

    /// Until standstill plus the hold, the time limit, or a signal.
    /// Runs as a task of the runtime, not on the thread that blocks on the run, which a frame
    /// would wake across a futex at every role's send; and it reads what is waiting in one go.
    pub(super) async fn until_the_end(
        &mut self,
        epoch: Epoch,
        (t_max_s, hold_s): (f64, f64),
        seen: SignalSeen,
    ) {
        // One timer for the whole run: a `sleep_until` made anew in the loop would register
        // and drop a timer entry at every wake.
        let deadline = tokio::time::sleep_until(epoch.tokio + Duration::from_secs_f64(t_max_s));
        let mut deadline = std::pin::pin!(deadline);
        // The virtual clock's runtime has no signal driver: the run's flag, read after every
        // batch, is all it has (and on the real clock it holds a signal that came before
        // tokio's stream was set up).
        let real = epoch.kind == ClockKind::Real;
        let mut signal = std::pin::pin!(async move {
            if real {
                signalled().await
            } else {
                std::future::pending().await
            }
        });
        loop {
            // In a fixed order: the time limit and a signal first, so that a bus that never
            // falls quiet cannot starve them, and no random draw (tokio's default) a wake.
            tokio::select! {
                biased;
                _ = &mut deadline => {
                    tracing::warn!(t_max_s, "time limit reached before standstill");
                    break;
                }
                _ = &mut signal => return self.shut_down(),
                s = self.port.recv(|| epoch.elapsed_s()) => {
                    let Some(s) = s else { break };
                    if self.held_to_the_end(&s, hold_s) {
                        break;
                    }
                    while let Some(s) = self.port.try_recv(|| epoch.elapsed_s()) {
                        if self.held_to_the_end(&s, hold_s) {
                            return;
                        }
                    }
                    if seen.raised() {
                        return self.shut_down();
                    }
                }
            }
        }
    }

    fn shut_down(&mut self) {
        tracing::info!("shutdown signal: putting the safe state on the bus");
        self.shutdown = true;
    }
}

impl Watching {
    /// Takes a frame; whether the standstill the train stands at has now been held for `hold_s`.
    fn held_to_the_end(&mut self, s: &super::bus::Stamped, hold_s: f64) -> bool {
        let now = self.on(s);
        self.mon.held(now, hold_s)
    }
}
