//! Progress of a long batch of stops (`sweep`, `montecarlo`).

/// Progress of `n` stops: a bar on a terminal; elsewhere a line at every tenth, so that a log
/// of a long sweep shows it is alive.
pub(super) struct Progress {
    what: &'static str,
    pub(super) bar: indicatif::ProgressBar,
    n: usize,
    done: std::sync::atomic::AtomicUsize,
    t0: std::time::Instant,
    /// Off a terminal: the last progress line, ms after the start.
    said_ms: std::sync::atomic::AtomicU64,
    warned: std::sync::atomic::AtomicBool,
}

impl Progress {
    pub(super) fn new(what: &'static str, n: usize) -> Self {
        use std::io::IsTerminal;
        let bar = if std::io::stderr().is_terminal() {
            let b = indicatif::ProgressBar::new(n as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} stops, {per_sec}, {eta} left",
            ) {
                b.set_style(style);
            }
            b
        } else {
            indicatif::ProgressBar::hidden()
        };
        Self {
            what,
            bar,
            n,
            done: std::sync::atomic::AtomicUsize::new(0),
            t0: std::time::Instant::now(),
            said_ms: std::sync::atomic::AtomicU64::new(0),
            warned: std::sync::atomic::AtomicBool::new(false),
        }
    }

    /// One stop done. Off a terminal, a line every tenth of the grid or every 30 s, with the
    /// time left; on or off one, a warning once the stops turn out to need more than ten minutes.
    pub(super) fn inc(&self) {
        use std::sync::atomic::Ordering::Relaxed;
        self.bar.inc(1);
        let done = self.done.fetch_add(1, Relaxed) + 1;
        let ms = self.t0.elapsed().as_millis() as u64;
        let left_s = (self.n - done.min(self.n)) as f64 * ms as f64 / 1e3 / done as f64;
        if ms > 2_000 && left_s > 600.0 && !self.warned.swap(true, Relaxed) {
            self.bar.suspend(|| {
                eprintln!(
                    "{}: WARNING: at {:.0} stops/s these {} stops take about {:.1} h more; Ctrl-C stops it",
                    self.what,
                    done as f64 * 1e3 / ms as f64,
                    self.n,
                    left_s / 3_600.0
                )
            });
        }
        let tenth = self.n.div_ceil(10).max(1);
        let due = done.is_multiple_of(tenth) || ms >= self.said_ms.load(Relaxed) + 30_000;
        if self.bar.is_hidden() && due && done < self.n {
            self.said_ms.store(ms, Relaxed);
            eprintln!(
                "{}: {done} of {} stops done, about {left_s:.0} s left",
                self.what, self.n
            );
        }
    }
}
