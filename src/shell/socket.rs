//! A SocketCAN socket for a port, part of the I/O shell: kernel-side filters, error frames, and
//! each frame's arrival time as the kernel stamped it (`SO_TIMESTAMPNS`).
//!
//! **Why the kernel's stamp.** A frame read at a role's tick was stamped with the time it was
//! read, so the guards judged a sender's timing by the receiver's wake-ups: a receiver that
//! ran before its sender in one tick and after it in the next read two of its frames at once,
//! a cycle's gap squeezed to microseconds, and took them for a recording (on one worker thread
//! in the guest, 11 228 genuine frames rejected and a command lost in a 24-car stop). The
//! arrival time is the bus's, whoever reads it when.

use std::io;
use std::time::SystemTime;
use tokio::io::unix::AsyncFd;

enum Sock {
    /// Waited on (the monitor): registered with the runtime's reactor.
    Waited(AsyncFd<socketcan::CanSocket>),
    /// Read only at its task's ticks (a role): not registered, so a frame that reaches it wakes
    /// no thread (registered, it woke the I/O driver for a readiness nobody waited for).
    Polled(socketcan::CanSocket),
}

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
    /// at ticks. Loopback stays on (the kernel default), so other sockets on this host, the
    /// monitor among them, see our frames.
    pub(super) fn open(iface: &str, ids: Option<&[u32]>, waited: bool) -> io::Result<Self> {
        use socketcan::{Socket, SocketOptions};
        let s = socketcan::CanSocket::open(iface)?;
        s.set_nonblocking(true)?;
        s.set_recv_timestamp(true)?;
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

    fn socket(&self) -> &socketcan::CanSocket {
        match &self.sock {
            Sock::Waited(a) => a.get_ref(),
            Sock::Polled(s) => s,
        }
    }

    /// Writes a frame without waiting (`WouldBlock` or ENOBUFS when the queue is full).
    pub(super) fn write(&self, f: &socketcan::CanFrame) -> io::Result<()> {
        socketcan::Socket::write_frame(self.socket(), f)
    }

    /// A frame already received, with its arrival in Unix seconds where the kernel stamped it;
    /// `WouldBlock` when none is waiting.
    pub(super) fn try_read(&self) -> io::Result<(socketcan::CanFrame, Option<f64>)> {
        let (f, ts) = socketcan::Socket::read_frame_with_timestamps(self.socket())?;
        Ok((f, unix_s(ts.socket)))
    }

    /// The next frame, waiting for it if the socket is waited on (a polled one gives
    /// `WouldBlock` at once).
    pub(super) async fn read(&self) -> io::Result<(socketcan::CanFrame, Option<f64>)> {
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
