//! How a run learns of SIGINT and SIGTERM, and what they do outside one.
//!
//! A run listens from its start to its end ([`Listening`]): a signal sets a flag that the run's
//! port reads after every batch of frames, and on the real clock tokio's signal stream also wakes
//! it at once. The virtual clock's runtime has no I/O driver (its paused clock then advances
//! without a system call, where a driver would poll twice a tick), so there the flag is all; a virtual tick is microseconds of wall time, and a silent bus jumps to the time
//! limit at once, so the flag is read soon either way.
//!
//! **Outside a run a signal ends the process.** A handler, once installed, stays (neither
//! signal-hook nor tokio can put the old one back safely), so after a campaign's first run
//! (`threats`) a Ctrl-C between two runs did nothing, and one during a run ended only that run:
//! the campaign went on and printed the interrupted stop as a threat's outcome. So while no run
//! listens, the signal's default action is emulated: the process ends, as if no handler were
//! there.

use signal_hook::SigId;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

const SIGNALS: [i32; 2] = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM];

/// The runs listening now, the flag that is true while there are none (the condition of the
/// default action, registered once for the process), and whether a signal ever came.
struct Outside {
    runs: Mutex<usize>,
    idle: Arc<AtomicBool>,
    ever: Arc<AtomicBool>,
}

static OUTSIDE: OnceLock<Outside> = OnceLock::new();

fn outside() -> &'static Outside {
    OUTSIDE.get_or_init(|| {
        let (idle, ever) = (
            Arc::new(AtomicBool::new(true)),
            Arc::new(AtomicBool::new(false)),
        );
        for s in SIGNALS {
            // A signal whose handler cannot be set keeps the default action anyway.
            let _ = signal_hook::flag::register(s, ever.clone());
            let _ = signal_hook::flag::register_conditional_default(s, idle.clone());
        }
        Outside {
            runs: Mutex::new(0),
            idle,
            ever,
        }
    })
}

/// Whether SIGINT or SIGTERM came to a run of this process: also one that came as a run was
/// ending, after its port had stopped reading (the run then ended as it would have), which a
/// campaign must not take for a whole run either.
pub fn interrupted() -> bool {
    // Not `outside()`: asking must not install the handlers.
    OUTSIDE.get().is_some_and(|o| o.ever.load(Ordering::SeqCst))
}

/// A run listens for SIGINT and SIGTERM for as long as this lives: a flag they set; dropped,
/// it unregisters (so that a campaign's runs do not pile up handlers), and once no run listens
/// a signal ends the process again.
pub(super) struct Listening {
    seen: SignalSeen,
    ids: Vec<SigId>,
}

impl Listening {
    /// The flag is registered before the default action is held off, so that a signal at any
    /// moment either ends the process or is seen by the run.
    pub(super) fn start() -> Self {
        let flag = Arc::new(AtomicBool::new(false));
        let ids = SIGNALS
            .into_iter()
            .filter_map(|s| signal_hook::flag::register(s, flag.clone()).ok())
            .collect();
        let o = outside();
        let mut runs = o.runs.lock().unwrap_or_else(PoisonError::into_inner);
        *runs += 1;
        o.idle.store(false, Ordering::SeqCst);
        Self {
            seen: SignalSeen(flag),
            ids,
        }
    }

    /// What the run's port reads: whether a signal came since the run began.
    pub(super) fn seen(&self) -> SignalSeen {
        self.seen.clone()
    }
}

/// Whether SIGINT or SIGTERM came since the run began (a run's [`Listening`]).
#[derive(Clone)]
pub(super) struct SignalSeen(Arc<AtomicBool>);

impl SignalSeen {
    pub(super) fn raised(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

impl Drop for Listening {
    fn drop(&mut self) {
        let o = outside();
        {
            let mut runs = o.runs.lock().unwrap_or_else(PoisonError::into_inner);
            *runs = runs.saturating_sub(1);
            if *runs == 0 {
                o.idle.store(true, Ordering::SeqCst);
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use signal_hook::consts::SIGINT;
    use std::os::unix::process::ExitStatusExt;

    const CASE: &str = "EMU_BRAKE_SIGNAL_CASE";
    const NAME: &str =
        "shell::shutdown::tests::a_signal_is_the_runs_while_it_listens_and_ends_the_process_after";

    /// Each case in a child process of the test binary: a signal's default action ends the
    /// process it comes to.
    #[test]
    fn a_signal_is_the_runs_while_it_listens_and_ends_the_process_after() {
        if let Ok(case) = std::env::var(CASE) {
            return child(&case);
        }
        let run = |case: &str| {
            let exe = std::env::current_exe().unwrap();
            let args = ["--exact", NAME, "--test-threads=1"];
            std::process::Command::new(exe)
                .args(args)
                .env(CASE, case)
                .output()
                .unwrap()
        };
        let during = run("during");
        assert!(during.status.success(), "{during:?}");
        let after = run("after");
        assert_eq!(after.status.signal(), Some(SIGINT), "{after:?}");
    }

    fn child(case: &str) {
        let run = Listening::start();
        let seen = run.seen();
        if case == "after" {
            drop(run);
        }
        assert!(!interrupted());
        signal_hook::low_level::raise(SIGINT).unwrap();
        assert!(seen.raised(), "the run's flag is set while it listens");
        assert!(interrupted(), "and the process's");
        assert_eq!(
            case, "during",
            "the process outlived a signal after the run"
        );
    }
}
