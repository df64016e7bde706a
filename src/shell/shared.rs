//! The process's one SocketCAN socket, part of the I/O shell: what it reads goes to the ports
//! (each role's, the monitor's) through the hub of the virtual bus, by the same filters.
//!
//! **Why.** With a socket a role, the kernel queues, stamps and copies a frame once for every
//! role that takes it, and each role reads it with a system call, and once more to find its
//! socket empty: most of the node's CPU in the icount guest (docs/bench/guest.md). With one
//! socket a frame crosses the kernel once for the process (its own frames too:
//! `CAN_RAW_RECV_OWN_MSGS`, as the monitor must see them), stamped by the kernel on arrival.

use super::bus::{PortStats, Stamped, next_virtual};
use super::hub::{End, Hub};
use super::socket::{Arrival, CanPort};
use crate::wire::frame::Frame;
use std::collections::VecDeque;
use std::io;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, PoisonError};

struct Inner {
    sock: CanPort,
    hub: Hub,
    epoch_unix_s: OnceLock<f64>,
    /// What the socket counted (error frames, bus-offs, frames ignored), which every port
    /// reports as its own socket did; its lock also keeps one reader at a time, because two
    /// threads' reads handed on in the other order would reorder the bus.
    seen: Mutex<PortStats>,
}

/// The process's one socket on an interface.
#[derive(Clone)]
pub(super) struct SharedSocket(Arc<Inner>);

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl SharedSocket {
    /// Every frame on `iface`, its own included, waited on by the ports that wait.
    pub(super) fn open(iface: &str) -> io::Result<Self> {
        Ok(Self(Arc::new(Inner {
            sock: CanPort::open(iface, None, true, true)?,
            hub: Hub::default(),
            epoch_unix_s: OnceLock::new(),
            seen: Mutex::new(PortStats::default()),
        })))
    }

    pub(super) fn port(&self, id: usize, echo: bool, ids: Option<&[u32]>) -> SharedPort {
        SharedPort {
            socket: self.clone(),
            end: self.0.hub.attach(id, echo, ids),
            taken: VecDeque::new(),
        }
    }
}

/// A port's share of the socket: the frames its filter takes, in the socket's order.
pub(super) struct SharedPort {
    socket: SharedSocket,
    end: End,
    taken: VecDeque<Stamped>,
}

impl SharedPort {
    pub(super) fn set_epoch_unix(&self, unix_s: f64) {
        // Every port of a run has the same epoch: the first to set it sets it.
        let _ = self.socket.0.epoch_unix_s.set(unix_s);
    }

    pub(super) async fn send(&self, f: &Frame, stats: &mut PortStats) {
        super::socket::send(&self.socket.0.sock, f, stats).await;
    }

    /// Hands every frame the socket holds to the ports that take it, and this port the
    /// socket's counts.
    fn drain(&self, now: &impl Fn() -> f64, stats: &mut PortStats) {
        let inner = &self.socket.0;
        let mut seen = lock(&inner.seen);
        let epoch = inner.epoch_unix_s.get().copied();
        while let Ok((f, arrived)) = inner.sock.try_read() {
            if let Some(s) = Arrival::new(arrived, epoch, now).stamp(f, &mut seen) {
                inner.hub.deliver(s);
            }
        }
        stats.error_frames = seen.error_frames;
        stats.bus_off = seen.bus_off;
        stats.rx_ignored = seen.rx_ignored;
    }

    /// The next frame for this port, reading the socket first when none is left: a role that
    /// reads at its tick gets every frame the kernel has, whoever read the socket last.
    pub(super) fn try_recv(
        &mut self,
        now: &impl Fn() -> f64,
        stats: &mut PortStats,
    ) -> Option<Stamped> {
        if self.taken.is_empty() {
            self.drain(now, stats);
        }
        next_virtual(&self.end, &mut self.taken, stats, now)
    }

    /// Waits for the next frame: one the socket brings, or one another port's read put here.
    pub(super) async fn recv(
        &mut self,
        now: &impl Fn() -> f64,
        stats: &mut PortStats,
    ) -> Option<Stamped> {
        loop {
            if let Some(s) = self.try_recv(now, stats) {
                return Some(s);
            }
            let sock = &self.socket.0.sock;
            tokio::select! {
                () = self.end.ready() => {}
                r = sock.readable() => r.ok()?,
            }
        }
    }
}
