//! The monitor's watchdog: crossterm's `poll` spins forever on a terminal that hung up (its
//! tmux or ssh went away), and a signal's flag is then never read. A thread of its own watches
//! the terminal (POLLHUP on standard output) and the signal flag, and ends the process.

use nix::poll::{PollFd, PollFlags, PollTimeout, poll};
use std::os::fd::AsFd;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Whether the terminal on standard output hung up.
fn hung_up() -> bool {
    let out = std::io::stdout();
    let mut fds = [PollFd::new(out.as_fd(), PollFlags::empty())];
    match poll(&mut fds, PollTimeout::ZERO) {
        Ok(_) => fds[0].revents().is_some_and(|r| {
            r.intersects(PollFlags::POLLHUP | PollFlags::POLLERR | PollFlags::POLLNVAL)
        }),
        Err(_) => false,
    }
}

/// Ends the process when the terminal is gone, or when a signal was not acted on within half a
/// second (the main loop stuck in crossterm). `done` is set by the main loop when it left.
pub fn spawn(signal: Arc<AtomicBool>, done: Arc<AtomicBool>) {
    std::thread::spawn(move || {
        let mut signalled_for = 0;
        loop {
            std::thread::sleep(Duration::from_millis(100));
            if done.load(Ordering::Relaxed) {
                return;
            }
            if hung_up() {
                std::process::exit(1);
            }
            if signal.load(Ordering::Relaxed) {
                signalled_for += 1;
                if signalled_for >= 5 {
                    ratatui::restore();
                    std::process::exit(0);
                }
            }
        }
    });
}
