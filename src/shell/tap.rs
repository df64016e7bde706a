//! The one seam through which a test's instruments reach a run, part of the I/O shell: a man in
//! the middle, a seeded arbitration order, a host that stalls, and the bus's knowledge of who
//! really sent a frame. Without a tap, the virtual bus delivers every frame as sent and every
//! task wakes at every tick. With one, what the rest sees of it is narrow: a ticker may hand a
//! task a held tick, and a port hands the bus a receipt (`bus::Origin`) for each frame its
//! reader acted on; no instrument's type or rule is in the ports, the task loop or the roles.
//!
//! The virtual bus calls [`Tap::sent`] on every frame put on it and [`Tap::release`] before a
//! read; a role's ticker asks [`Tap::wakes`]; a port tells [`Tap::acted`] which frames its
//! reader acted on, from which the tap counts the injections acted on.

use super::bus::{Origin, Stamped};
use crate::node::Tick;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// The bus origin of what a tap made itself (no port's): port numbers start at 1.
pub const TAP_ORIGIN: usize = 0;

pub trait Tap: Send {
    /// A frame a port put on the bus: what the bus carries instead, in order, given to `put`.
    fn sent(&mut self, s: Stamped, put: &mut dyn FnMut(Stamped)) {
        put(s);
    }
    /// Before a read at node time `now_s` (`None`: the run's end): what the tap held back of
    /// earlier ticks goes on the bus.
    fn release(&mut self, _now_s: Option<f64>, _put: &mut dyn FnMut(Stamped)) {}
    /// Whether the task of role slot `slot` wakes at tick `k` (not: its host held it, and its
    /// next tick catches up).
    fn wakes(&mut self, _slot: usize, _k: Tick) -> bool {
        true
    }
    /// The reader of bus port `port` acted on the frame of `origin` (a receiver delivered it).
    fn acted(&mut self, _port: usize, _origin: Origin) {}
    /// The injected frames of a sender that runs here that the reader of `port` acted on.
    fn injected_acted(&self, _port: usize) -> u64 {
        0
    }
    /// The same, of every port.
    fn injected_acted_in_all(&self) -> u64 {
        0
    }
}

/// A tap as the run's tasks share it.
#[derive(Clone)]
pub struct SharedTap(Arc<Mutex<dyn Tap>>);

impl std::fmt::Debug for SharedTap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SharedTap(..)")
    }
}

impl SharedTap {
    /// A tap its maker keeps a typed handle on.
    pub fn of<T: Tap + 'static>(tap: Arc<Mutex<T>>) -> Self {
        Self(tap)
    }

    /// The tap; one whose holder panicked still holds whole values: go on with it.
    pub fn lock(&self) -> MutexGuard<'_, dyn Tap + 'static> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }
}
