//! The bus, part of the I/O shell: one small port abstraction over our `embedded_can` frames with
//! two backends.
//!
//! - **Virtual**: in-process, with a real bus's semantics: every port sees the frames its filter
//!   takes in one global order (`hub`); a sender does not receive its own frames unless its port
//!   asks for them.
//! - **SocketCAN** (`socketcan::tokio`), on any interface (vcan0, can0).
//!
//! Sending never blocks the tick: a full transmit queue (ENOBUFS, or WouldBlock) is retried a
//! bounded number of times, then the frame is dropped and counted.

use super::hub::{End, Hub};
use super::socket::CanPort;
use super::tap::SharedTap;
use crate::wire::frame::Frame;
use serde::Serialize;
use std::collections::VecDeque;
use std::io;

/// A frame with the node-clock time it was sent (virtual) or received (SocketCAN), s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped {
    pub t_s: f64,
    pub frame: Frame,
    /// The bus port it came from (a virtual bus's; a controller does not hear itself).
    pub(super) from: usize,
}

/// Where a frame came from on the bus, and its ID: what a port's reader hands back for a
/// frame it acted on ([`Port::acted`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Origin {
    pub(super) from: usize,
    pub(super) id: u32,
}

impl Stamped {
    pub fn origin(&self) -> Origin {
        Origin {
            from: self.from,
            id: self.frame.id,
        }
    }
}

/// What a port counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct PortStats {
    pub sent: u64,
    pub received: u64,
    pub tx_retries: u64,
    pub tx_dropped: u64,
    /// Frames a slow virtual port missed (its queue overflowed).
    pub rx_lost: u64,
    pub error_frames: u64,
    pub bus_off: u64,
    /// Frames that are not classic 11-bit data frames (ignored).
    pub rx_ignored: u64,
}

impl PortStats {
    pub fn add(&mut self, o: &PortStats) {
        self.sent += o.sent;
        self.received += o.received;
        self.tx_retries += o.tx_retries;
        self.tx_dropped += o.tx_dropped;
        self.rx_lost += o.rx_lost;
        self.error_frames += o.error_frames;
        self.bus_off += o.bus_off;
        self.rx_ignored += o.rx_ignored;
    }
}

/// Retries of a full transmit queue before a frame is dropped.
pub const TX_RETRIES: u32 = 3;
/// The in-process bus, with a test's instruments on it if a run asks for them.
#[derive(Debug, Clone, Default)]
pub struct VirtualBus {
    hub: Hub,
}

impl VirtualBus {
    pub fn new() -> Self {
        Self::default()
    }

    /// A bus on which every frame sent passes through `tap`.
    pub fn tapped(tap: SharedTap) -> Self {
        Self {
            hub: Hub::tapped(tap),
        }
    }
}

enum Backend {
    Virtual {
        id: usize,
        hub: Hub,
        end: End,
        /// What the last look at the inbox took, not yet read.
        taken: VecDeque<Stamped>,
    },
    Can(CanPort),
    /// A port of the process's one socket (`shared`).
    Shared(super::shared::SharedPort),
}

pub struct Port {
    backend: Backend,
    /// The Unix time of the node clock's epoch: a SocketCAN frame's kernel stamp less this is
    /// its node time.
    epoch_unix_s: Option<f64>,
    pub stats: PortStats,
}

static NEXT_ID: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(1);

impl Port {
    /// The Unix time of the node clock's epoch, so that a SocketCAN frame is stamped with the
    /// kernel's arrival time (without it, with the time it is read).
    pub fn set_epoch_unix(&mut self, unix_s: f64) {
        self.epoch_unix_s = Some(unix_s);
        if let Backend::Shared(sh) = &self.backend {
            sh.set_epoch_unix(unix_s);
        }
    }

    /// A port on the virtual bus; with `echo` it also receives its own frames; with `ids` only
    /// those: the hub applies the filter that SocketCAN's kernel does (`CAN_RAW_FILTER`), so
    /// that both deliver the same frames.
    pub fn virtual_port(bus: &VirtualBus, echo: bool, ids: Option<&[u32]>) -> Self {
        let id = NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Self {
            backend: Backend::Virtual {
                id,
                hub: bus.hub.clone(),
                end: bus.hub.attach(id, echo, ids),
                taken: VecDeque::new(),
            },
            epoch_unix_s: None,
            stats: PortStats::default(),
        }
    }

    /// Its number on the virtual bus.
    pub fn bus_id(&self) -> Option<usize> {
        match &self.backend {
            Backend::Virtual { id, .. } => Some(*id),
            _ => None,
        }
    }

    /// Its reader acted on `s`: a virtual bus's tap keeps the ledger; a real bus has none.
    pub fn acted(&self, o: Origin) {
        if let Backend::Virtual { id, hub, .. } = &self.backend {
            hub.acted(*id, o);
        }
    }

    /// At the end of a run: whatever the virtual bus still holds back (`--shuffle-senders`)
    /// goes on it, so that this port can read it.
    pub fn release_all(&self) {
        if let Backend::Virtual { end, .. } = &self.backend {
            end.release_all();
        }
    }

    /// A socket on a SocketCAN interface (`socket::CanPort::open`), waited on for frames.
    pub fn socketcan(iface: &str, ids: Option<&[u32]>) -> io::Result<Self> {
        Ok(Self::of(Backend::Can(CanPort::open(
            iface, ids, true, false,
        )?)))
    }

    /// A SocketCAN socket for a port that is only read with [`Port::try_recv`] at its ticks,
    /// never waited on (a role's): it wakes no thread when a frame reaches it.
    pub fn socketcan_polled(iface: &str, ids: Option<&[u32]>) -> io::Result<Self> {
        Ok(Self::of(Backend::Can(CanPort::open(
            iface, ids, false, false,
        )?)))
    }

    /// A port of the process's one socket: the frames it reads that `ids` take (all without).
    pub(super) fn shared(
        socket: &super::shared::SharedSocket,
        echo: bool,
        ids: Option<&[u32]>,
    ) -> Self {
        let id = NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Self::of(Backend::Shared(socket.port(id, echo, ids)))
    }

    fn of(backend: Backend) -> Self {
        Self {
            backend,
            epoch_unix_s: None,
            stats: PortStats::default(),
        }
    }

    /// Sends a frame stamped `t_s`, retrying a full queue at most `TX_RETRIES` times.
    pub async fn send(&mut self, t_s: f64, f: Frame) {
        match &mut self.backend {
            Backend::Virtual { id, hub, .. } => {
                hub.deliver(Stamped {
                    t_s,
                    frame: f,
                    from: *id,
                });
                self.stats.sent += 1;
            }
            Backend::Can(s) => super::socket::send(s, &f, &mut self.stats).await,
            Backend::Shared(sh) => sh.send(&f, &mut self.stats).await,
        }
    }

    /// The next frame already received, without waiting. `now` stamps SocketCAN frames (only
    /// they read the clock: a virtual frame carries its send time).
    pub fn try_recv(&mut self, now: impl Fn() -> f64) -> Option<Stamped> {
        loop {
            match &mut self.backend {
                Backend::Virtual { end, taken, .. } => {
                    return next_virtual(end, taken, &mut self.stats, &now);
                }
                Backend::Can(s) => match s.try_read() {
                    Ok((f, arrived)) => {
                        let at = super::socket::Arrival::new(arrived, self.epoch_unix_s, &now);
                        if let Some(s) = at.stamp(f, &mut self.stats) {
                            return Some(s);
                        }
                    }
                    Err(_) => return None,
                },
                Backend::Shared(sh) => return sh.try_recv(&now, &mut self.stats),
            }
        }
    }

    /// Waits for the next frame. `now` stamps SocketCAN frames at reception.
    pub async fn recv(&mut self, now: impl Fn() -> f64) -> Option<Stamped> {
        loop {
            match &mut self.backend {
                Backend::Virtual { end, taken, .. } => {
                    match next_virtual(end, taken, &mut self.stats, &now) {
                        Some(s) => return Some(s),
                        None => end.ready().await,
                    }
                }
                Backend::Can(s) => match s.read().await {
                    Ok((f, arrived)) => {
                        let at = super::socket::Arrival::new(arrived, self.epoch_unix_s, &now);
                        if let Some(s) = at.stamp(f, &mut self.stats) {
                            return Some(s);
                        }
                    }
                    Err(_) => return None,
                },
                Backend::Shared(sh) => return sh.recv(&now, &mut self.stats).await,
            }
        }
    }
}

/// The next frame of a virtual port: from what it last took from its inbox, or a new batch.
pub(super) fn next_virtual(
    end: &End,
    taken: &mut VecDeque<Stamped>,
    stats: &mut PortStats,
    now: &impl Fn() -> f64,
) -> Option<Stamped> {
    if taken.is_empty() {
        // What a shuffling hub held of earlier ticks goes on the bus first (`arbiter`).
        end.release_held(now);
        stats.rx_lost += end.take_all(taken);
    }
    let s = taken.pop_front();
    stats.received += u64::from(s.is_some());
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(id: u32) -> Frame {
        Frame::from_parts(id, &[1, 2]).unwrap()
    }

    #[tokio::test]
    async fn every_other_port_sees_every_frame_in_one_order() {
        let bus = VirtualBus::new();
        let mut a = Port::virtual_port(&bus, false, None);
        let mut b = Port::virtual_port(&bus, false, None);
        let mut c = Port::virtual_port(&bus, true, None);
        let mut d = Port::virtual_port(&bus, false, Some(&[3, 9]));
        a.send(0.0, f(1)).await;
        b.send(0.0, f(2)).await;
        a.send(0.0, f(3)).await;
        let ids = |p: &mut Port| {
            std::iter::from_fn(|| p.try_recv(|| 0.0))
                .map(|s| s.frame.id)
                .collect::<Vec<_>>()
        };
        assert_eq!(ids(&mut a), vec![2]);
        assert_eq!(ids(&mut b), vec![1, 3]);
        assert_eq!(ids(&mut c), vec![1, 2, 3]);
        assert_eq!(ids(&mut d), vec![3], "a filtered port gets only its IDs");
        assert_eq!(d.stats.received, 1);
        assert_eq!(a.stats.sent, 2);
    }

    #[test]
    fn socketcan_is_refused_cleanly_without_can_in_the_kernel() {
        // Here (no AF_CAN) this is an error, not a panic; on a CAN host, no such interface.
        assert!(Port::socketcan("emu-no-such0", None).is_err());
        assert!(super::super::shared::SharedSocket::open("emu-no-such0").is_err());
    }
}
