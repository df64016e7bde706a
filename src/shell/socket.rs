//! A SocketCAN socket for a port, part of the I/O shell: kernel-side filters, error frames, and
//! each frame's arrival time as the kernel stamped it (`SO_TIMESTAMPNS`).
//!
//! **Why the kernel's stamp.** A frame read at a role's tick was stamped with the time it was
//! read, so the guards judged a sender's timing by the receiver's wake-ups: a receiver that
//! ran before its sender in one tick and after it in the next read two of its frames at once,
//! a cycle's gap squeezed to microseconds, and took them for a recording (on one worker thread
//! in the guest, 11 228 genuine frames rejected and a command lost in a 24-car stop). The
//! arrival time is the bus's, whoever reads it when.

use super::bus::{PortStats, Stamped, TX_RETRIES};
use crate::wire::frame::Frame;
use std::io;
use std::time::SystemTime;
use tokio::io::unix::AsyncFd;

/// A CAN FD socket: it reads and writes classic frames and the authenticated FD ones (an
/// interface must allow them: `ip link set vcan0 mtu 72`).
type Raw = socketcan::CanFdSocket;
type Any = socketcan::CanAnyFrame;

enum Sock {
    /// Waited on (the monitor): registered with the runtime's reactor.
    Waited(AsyncFd<Raw>),
    /// Read only at its task's ticks (a role): not registered, so a frame that reaches it wakes
    /// no thread (registered, it woke the I/O driver for a readiness nobody waited for).
    Polled(Raw),
}

/// What the process's one socket may hold before the kernel drops frames, bytes: a socket a role
/// held its own 200 kB (about 250 frames); one socket holds every role's frames, and a host that
/// stalls the process for a few ticks of a long train must not fill it.
const SHARED_RCVBUF: usize = 8 << 20;

pub(super) struct CanPort {
    sock: Sock,
}

/// A kernel stamp as Unix seconds.
fn unix_s(t: Option<SystemTime>) -> Option<f64> {
    t?.duration_since(SystemTime::UNIX_EPOCH)
        .ok()
        .map(|d| d.as_secs_f64())
}

impl CanPort {
    /// A socket on `iface`, with error frames enabled, and with `ids` only those data frames,
    /// filtered in the kernel; `waited` if its task waits for frames rather than reading them
    /// at ticks; with `own` it reads its own frames too (the process's one socket). Loopback
    /// stays on (the kernel default), so other sockets on this host see our frames.
    pub(super) fn open(
        iface: &str,
        ids: Option<&[u32]>,
        waited: bool,
        own: bool,
    ) -> io::Result<Self> {
        use socketcan::{Socket, SocketOptions};
        let s = Raw::open(iface)?;
        s.set_nonblocking(true)?;
        s.set_recv_timestamp(true)?;
        if own {
            s.set_recv_own_msgs(true)?;
            use nix::sys::socket::{setsockopt, sockopt};
            // Past net.core.rmem_max only with CAP_NET_ADMIN; without it, as far as allowed.
            if setsockopt(&s, sockopt::RcvBufForce, &SHARED_RCVBUF).is_err() {
                let _ = setsockopt(&s, sockopt::RcvBuf, &SHARED_RCVBUF);
            }
        }
        filter(&s, ids)?;
        let sock = if waited {
            // SAFETY: the socket owns its fd, which stays open, and is the same fd, for as long
            // as the AsyncFd that owns the socket lives.
            let a = unsafe { AsyncFd::register_with_interest(s, tokio::io::Interest::READABLE) }
                .map_err(|e| io::Error::other(e.to_string()))?;
            Sock::Waited(a)
        } else {
            Sock::Polled(s)
        };
        Ok(Self { sock })
    }

    fn socket(&self) -> &Raw {
        match &self.sock {
            Sock::Waited(a) => a.get_ref(),
            Sock::Polled(s) => s,
        }
    }

    /// Writes a frame without waiting (`WouldBlock` or ENOBUFS when the queue is full).
    pub(super) fn write(&self, f: &Any) -> io::Result<()> {
        socketcan::Socket::write_frame(self.socket(), f)
    }

    /// A frame already received, with its arrival in Unix seconds where the kernel stamped it;
    /// `WouldBlock` when none is waiting.
    pub(super) fn try_read(&self) -> io::Result<(Any, Option<f64>)> {
        let (f, ts) = socketcan::Socket::read_frame_with_timestamps(self.socket())?;
        Ok((f, unix_s(ts.socket)))
    }

    /// Waits until the socket may hold a frame (a waited one; a polled one never wakes), and
    /// forgets the readiness: the caller reads until `WouldBlock` after this.
    pub(super) async fn readable(&self) -> io::Result<()> {
        match &self.sock {
            Sock::Waited(a) => {
                a.readable().await?.clear_ready();
                Ok(())
            }
            Sock::Polled(_) => std::future::pending().await,
        }
    }

    /// The next frame, waiting for it if the socket is waited on (a polled one gives
    /// `WouldBlock` at once).
    pub(super) async fn read(&self) -> io::Result<(Any, Option<f64>)> {
        let Sock::Waited(a) = &self.sock else {
            return self.try_read();
        };
        loop {
            let mut ready = a.readable().await?;
            match ready.try_io(|s| socketcan::Socket::read_frame_with_timestamps(s.get_ref())) {
                Ok(r) => return r.map(|(f, ts)| (f, unix_s(ts.socket))),
                Err(_would_block) => continue,
            }
        }
    }
}

/// Error frames on (bus-off and controller problems reach the roles), and with `ids` only those
/// data frames.
fn filter(s: &impl socketcan::SocketOptions, ids: Option<&[u32]>) -> io::Result<()> {
    use nix::libc::{CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_SFF_MASK};
    s.set_error_filter_accept_all()?;
    if let Some(ids) = ids {
        // The whole 11-bit ID, and no extended or remote frame that shares its bits.
        let mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
        let filters: Vec<(u32, u32)> = ids.iter().map(|id| (*id, mask)).collect();
        if filters.is_empty() {
            s.set_filter_drop_all()?;
        } else {
            s.set_filters(&filters)?;
        }
    }
    Ok(())
}

/// Sends a frame, retrying a full queue (`WouldBlock`, ENOBUFS) at most `TX_RETRIES` times.
pub(super) async fn send(s: &CanPort, f: &Frame, stats: &mut PortStats) {
    let Some(frame) = to_socketcan(f) else {
        stats.tx_dropped += 1;
        return;
    };
    for attempt in 0..=TX_RETRIES {
        match s.write(&frame) {
            Ok(()) => {
                stats.sent += 1;
                return;
            }
            Err(e)
                if e.kind() == io::ErrorKind::WouldBlock
                    || e.raw_os_error() == Some(nix::libc::ENOBUFS) =>
            {
                if attempt < TX_RETRIES {
                    stats.tx_retries += 1;
                    tokio::task::yield_now().await;
                }
            }
            Err(_) => break,
        }
    }
    stats.tx_dropped += 1;
}

/// An FD frame goes with bit-rate switching (its data phase at the data bit rate).
fn to_socketcan(f: &Frame) -> Option<Any> {
    use embedded_can::Frame as _;
    let id = embedded_can::StandardId::new(f.id as u16)?;
    if f.fd {
        let fd = socketcan::CanFdFrame::with_flags(id, f.payload(), socketcan::id::FdFlags::BRS)?;
        return Some(Any::Fd(fd));
    }
    socketcan::CanDataFrame::new(id, f.payload()).map(Any::Normal)
}

/// When a SocketCAN frame arrived, in node time.
pub(super) struct Arrival(f64);

impl Arrival {
    /// The kernel's stamp in node time, never later than now (a wall clock stepped forward does
    /// not date a frame in the future), or now where the kernel gave none or the epoch is not
    /// known.
    pub(super) fn new(
        arrived_unix_s: Option<f64>,
        epoch_unix_s: Option<f64>,
        now: &impl Fn() -> f64,
    ) -> Self {
        let now = now();
        Self(match (arrived_unix_s, epoch_unix_s) {
            (Some(a), Some(e)) => (a - e).clamp(0.0, now.max(0.0)),
            _ => now,
        })
    }

    /// The frame as a port hands it on, counted in `stats`: an 11-bit data frame, classic or
    /// FD; error frames (bus-off among them), extended and remote frames are only counted.
    pub(super) fn stamp(self, f: Any, stats: &mut PortStats) -> Option<Stamped> {
        use embedded_can::Frame as _;
        let standard = |id: embedded_can::Id, stats: &mut PortStats| match id {
            embedded_can::Id::Standard(id) => {
                stats.received += 1;
                Some(u32::from(id.as_raw()))
            }
            embedded_can::Id::Extended(_) => {
                stats.rx_ignored += 1;
                None
            }
        };
        let frame = match f {
            Any::Normal(d) => Frame::from_parts(standard(d.id(), stats)?, d.data()),
            Any::Fd(d) => Frame::fd(standard(d.id(), stats)?, d.data()),
            Any::Error(e) => {
                stats.error_frames += 1;
                let error = e.into_error();
                if error
                    .causes()
                    .any(|c| matches!(c, socketcan::ErrorCause::BusOff))
                {
                    stats.bus_off += 1;
                }
                None
            }
            Any::Remote(_) => {
                stats.rx_ignored += 1;
                None
            }
        }?;
        Some(Stamped {
            t_s: self.0,
            frame,
            from: 0,
        })
    }
}
