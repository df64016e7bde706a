//! The BLF writer: CAN_MESSAGE (classic) and CAN_FD_MESSAGE (FD) objects in zlib-compressed log containers of 128 KiB.

use super::{
    CAN_FD_MESSAGE, CAN_MESSAGE, CAN_MSG_EXT, CONTAINER, FD_BRS, FD_EDL, HEADER_SIZE,
    LOG_CONTAINER, TIME_ONE_NANS, UNIX_1990_US, systemtime,
};
use crate::wire::candump::LogFrame;
use flate2::Compression;
use flate2::write::ZlibEncoder;
use std::io::Write;

/// Frames in, the file's bytes out: `header()` first (a placeholder), then what `push` and
/// `finish` give, then the header that `finish` returns written over the placeholder.
#[derive(Debug, Default)]
pub struct Encoder {
    start_us: Option<u64>,
    stop_us: Option<u64>,
    objects: Vec<u8>,
    count: u32,
    uncompressed: u64,
    written: u64,
}

impl Encoder {
    pub fn new() -> Self {
        Self {
            uncompressed: HEADER_SIZE as u64,
            written: HEADER_SIZE as u64,
            ..Self::default()
        }
    }

    pub fn header(&self) -> [u8; HEADER_SIZE] {
        let mut h = [0u8; HEADER_SIZE];
        h[..4].copy_from_slice(b"LOGG");
        h[4..8].copy_from_slice(&(HEADER_SIZE as u32).to_le_bytes());
        // Application 5 and BLF version 2.6.8.1: python-can's values, which Vector's tools open.
        h[8..16].copy_from_slice(&[5, 0, 0, 0, 2, 6, 8, 1]);
        h[16..24].copy_from_slice(&self.written.to_le_bytes());
        h[24..32].copy_from_slice(&self.uncompressed.to_le_bytes());
        h[32..36].copy_from_slice(&self.count.to_le_bytes());
        let times = systemtime(self.start_us)
            .into_iter()
            .chain(systemtime(self.stop_us));
        for (i, v) in times.enumerate() {
            let at = 40 + 2 * i;
            h[at..at + 2].copy_from_slice(&v.to_le_bytes());
        }
        h
    }

    pub fn push(&mut self, f: &LogFrame, out: &mut Vec<u8>) {
        let t = f.time_us.unwrap_or(0);
        let start = *self.start_us.get_or_insert(if t >= UNIX_1990_US {
            t / 1000 * 1000
        } else {
            0
        });
        self.stop_us = Some(t);
        let ns = t.saturating_sub(start).saturating_mul(1000);
        if f.fd {
            self.push_fd(f, ns);
        } else {
            self.push_classic(f, ns);
        }
        self.count += 1;
        if self.objects.len() >= CONTAINER {
            self.flush(out);
        }
    }

    /// An object's header (v1, 32 bytes) of `size` bytes in all.
    fn head(&mut self, kind: u32, size: u32, ns: u64) {
        let o = &mut self.objects;
        o.extend_from_slice(b"LOBJ");
        o.extend_from_slice(&32u16.to_le_bytes());
        o.extend_from_slice(&1u16.to_le_bytes());
        o.extend_from_slice(&size.to_le_bytes());
        o.extend_from_slice(&kind.to_le_bytes());
        o.extend_from_slice(&TIME_ONE_NANS.to_le_bytes());
        o.extend_from_slice(&[0; 4]);
        o.extend_from_slice(&ns.to_le_bytes());
    }

    /// A CAN_FD_MESSAGE, as python-can writes it: received, bit-rate switched, 64 data bytes.
    fn push_fd(&mut self, f: &LogFrame, ns: u64) {
        self.head(CAN_FD_MESSAGE, 32 + 84, ns);
        let o = &mut self.objects;
        o.extend_from_slice(&1u16.to_le_bytes());
        o.push(0);
        o.push(super::super::frame::fd_dlc(f.data.len()));
        let id = if f.extended { f.id | CAN_MSG_EXT } else { f.id };
        o.extend_from_slice(&id.to_le_bytes());
        o.extend_from_slice(&[0; 4]);
        o.push(0);
        o.push(FD_EDL | FD_BRS);
        o.push(f.data.len().min(64) as u8);
        o.extend_from_slice(&[0; 5]);
        let mut data = [0u8; 64];
        for (d, s) in data.iter_mut().zip(&f.data) {
            *d = *s;
        }
        o.extend_from_slice(&data);
    }

    fn push_classic(&mut self, f: &LogFrame, ns: u64) {
        self.head(CAN_MESSAGE, 48, ns);
        let o = &mut self.objects;
        o.extend_from_slice(&1u16.to_le_bytes());
        // Flags 0: received (python-can's is_rx), not remote.
        o.push(0);
        o.push(f.data.len().min(8) as u8);
        let id = if f.extended { f.id | CAN_MSG_EXT } else { f.id };
        o.extend_from_slice(&id.to_le_bytes());
        let mut data = [0u8; 8];
        for (d, s) in data.iter_mut().zip(&f.data) {
            *d = *s;
        }
        o.extend_from_slice(&data);
    }

    fn flush(&mut self, out: &mut Vec<u8>) {
        while !self.objects.is_empty() {
            let n = self.objects.len().min(CONTAINER);
            let chunk: Vec<u8> = self.objects.drain(..n).collect();
            let mut z = ZlibEncoder::new(Vec::new(), Compression::default());
            // Writing into a Vec cannot fail.
            let _ = z.write_all(&chunk);
            let data = z.finish().unwrap_or_default();
            let size = 32 + data.len();
            out.extend_from_slice(b"LOBJ");
            out.extend_from_slice(&16u16.to_le_bytes());
            out.extend_from_slice(&1u16.to_le_bytes());
            out.extend_from_slice(&(size as u32).to_le_bytes());
            out.extend_from_slice(&LOG_CONTAINER.to_le_bytes());
            out.extend_from_slice(&2u16.to_le_bytes());
            out.extend_from_slice(&[0; 6]);
            out.extend_from_slice(&(n as u32).to_le_bytes());
            out.extend_from_slice(&[0; 4]);
            out.extend_from_slice(&data);
            out.extend(std::iter::repeat_n(0u8, size % 4));
            self.written += (size + size % 4) as u64;
            self.uncompressed += 32 + n as u64;
        }
    }

    /// The last container into `out`; gives the final header for the file's first 144 bytes.
    pub fn finish(&mut self, out: &mut Vec<u8>) -> [u8; HEADER_SIZE] {
        self.flush(out);
        self.header()
    }
}
