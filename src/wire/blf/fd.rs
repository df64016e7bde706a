//! BLF's CAN FD objects: CAN_FD_MESSAGE (100, what python-can writes) and CAN_FD_MESSAGE_64
//! (101, what CANoe writes), as python-can 4.6.1 lays them out.

use super::{CAN_FD_MESSAGE, CAN_MSG_EXT, FD_EDL, REMOTE_FLAG, u16_at, u32_at, u64_at};
use crate::wire::candump::LogFrame;

/// An FD object's frame (`time_of(flags, timestamp)` gives its µs); a remote one, or one of
/// no FD length, is `None`.
pub(super) fn object(b: &[u8], kind: u32, time_of: impl Fn(u32, u64) -> u64) -> Option<LogFrame> {
    let header_size = usize::from(u16_at(b, 4)?);
    let (flags, ts) = (u32_at(b, 16)?, u64_at(b, 24)?);
    let m = b.get(header_size..)?;
    // (channel, ID, FD, remote, data bytes, where the data starts)
    let (channel, id, fd, remote, valid, at) = if kind == CAN_FD_MESSAGE {
        let fd_flags = *m.get(13)?;
        let remote = m.get(2)? & REMOTE_FLAG != 0;
        let channel = u16_at(m, 0)?;
        (
            channel,
            u32_at(m, 4)?,
            fd_flags & FD_EDL != 0,
            remote,
            *m.get(14)?,
            20,
        )
    } else {
        let fd_flags = u32_at(m, 12)?;
        let channel = u16::from(*m.first()?);
        let remote = fd_flags & 0x10 != 0;
        (
            channel,
            u32_at(m, 4)?,
            fd_flags & 0x1000 != 0,
            remote,
            *m.get(2)?,
            40,
        )
    };
    let len = usize::from(valid).min(if fd { 64 } else { 8 });
    if remote || !crate::wire::frame::fd_length(len) {
        return None;
    }
    Some(LogFrame {
        time_us: Some(time_of(flags, ts)),
        iface: format!("can{}", channel.saturating_sub(1)),
        id: id & 0x1FFF_FFFF,
        extended: id & CAN_MSG_EXT != 0,
        fd,
        data: m.get(at..at + len)?.to_vec(),
    })
}
