//! How a run learns of SIGINT and SIGTERM.
//!
//! The real clock waits for them with tokio's signal stream. The virtual clock's runtime has no
//! I/O driver (its paused clock then advances without a system call: two `epoll_wait`s a tick
//! were 14 % of a virtual stop), so there a signal sets a flag that the run's port reads after
//! every batch of frames; a virtual tick is microseconds of wall time, and a silent bus jumps to
//! the time limit at once, so the flag is read soon either way.

use signal_hook::SigId;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A flag that SIGINT and SIGTERM set for as long as it lives; dropped, it unregisters, so that
/// the runs of a campaign do not pile up handlers.
pub(super) struct SignalFlag {
    flag: Arc<AtomicBool>,
    ids: Vec<SigId>,
}

impl SignalFlag {
    /// Registers the flag; a signal whose handler cannot be set is left out (the run then stops
    /// at its standstill or time limit, as it would if the signal never came).
    pub(super) fn register() -> Self {
        let flag = Arc::new(AtomicBool::new(false));
        let ids = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM]
            .into_iter()
            .filter_map(|s| signal_hook::flag::register(s, flag.clone()).ok())
            .collect();
        Self { flag, ids }
    }

    pub(super) fn raised(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }
}

impl Drop for SignalFlag {
    fn drop(&mut self) {
        for id in self.ids.drain(..) {
            signal_hook::low_level::unregister(id);
        }
    }
}

/// Resolves at SIGINT or SIGTERM (tokio's signal driver: the real clock's runtime has I/O).
pub(super) async fn signalled() {
    let term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate());
    match term {
        Ok(mut term) => {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
        }
        Err(_) => {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}
