//! Vector BLF logs, sans I/O: an `Encoder` that turns frames into the file's bytes, and a
//! `Decoder` fed with the file's bytes in any chunks. The layout follows python-can 4.6.1's
//! reader and writer (which follow T. Lorenz's vector_blf): a 144-byte `LOGG` header, then
//! `LOBJ` log containers of zlib-compressed objects, each CAN frame a CAN_MESSAGE object with its
//! time in ns since the header's start.
//!
//! The pitfalls, and what this module does about them:
//! - The header's start is a SYSTEMTIME, to the millisecond. The encoder takes the first frame's
//!   time cut to the millisecond, so start + offset gives back every µs.
//! - Before 1990 (a virtual clock's times from 0) the start is written as zeros, which readers
//!   take as 0: the encoder then counts offsets from 0 itself. python-can 4.6.1's writer does not:
//!   it counts from the first frame and loses that frame's time.
//! - Channels count from 1; a frame read from channel N gets the interface `canN-1`.
//! - An object may run on into the next container: the decoder keeps the tail.

use super::candump::{CAN_ERR_FLAG, LogFrame};
use super::clockdate::{self, Civil};
use flate2::write::ZlibDecoder;
use std::io::Write;
use thiserror::Error;

const HEADER_SIZE: usize = 144;
const CAN_MESSAGE: u32 = 1;
const LOG_CONTAINER: u32 = 10;
const CAN_MESSAGE2: u32 = 86;
/// CAN FD frames: what python-can writes (100) and what CANoe writes (101).
const CAN_FD_MESSAGE: u32 = 100;
const CAN_FD_MESSAGE_64: u32 = 101;
/// CAN_FD_MESSAGE's FD flags: an FD frame (EDL), with bit-rate switch.
const FD_EDL: u8 = 0x1;
const FD_BRS: u8 = 0x2;
const CAN_ERROR: u32 = 2;
const CAN_ERROR_EXT: u32 = 73;
/// The message's flags byte: a remote frame (python-can's `REMOTE_FLAG`).
const REMOTE_FLAG: u8 = 0x80;
/// A header larger than this is not believed (Vector's and python-can's are 144 bytes): a
/// size field of 0xF0000000 would otherwise be waited for, and buffered, to its end.
const MAX_HEADER: usize = 64 * 1024;
const CAN_MSG_EXT: u32 = 0x8000_0000;
const TIME_TEN_MICS: u32 = 1;
const TIME_ONE_NANS: u32 = 2;
/// Uncompressed bytes per container, as python-can and Vector's tools write them.
const CONTAINER: usize = 128 * 1024;
/// A container that inflates beyond this is refused (a zip bomb, or garbage).
const MAX_INFLATED: usize = 16 * 1024 * 1024;
/// Before 1990-01-01 a time is not a Unix time, and the start is written as zeros.
const UNIX_1990_US: u64 = 631_152_000_000_000;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum BlfError {
    #[error("BLF: not a BLF file (no LOGG signature)")]
    NotBlf,
    #[error("BLF: the file ends inside its {0}-byte header")]
    HeaderCut(usize),
    #[error("BLF: at byte {at}: {why}")]
    Bad { at: u64, why: &'static str },
    #[error("BLF: the file ends inside an object ({0} bytes left over)")]
    Truncated(usize),
}

fn u16_at(b: &[u8], i: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(i..i + 2)?.try_into().ok()?))
}
fn u32_at(b: &[u8], i: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(i..i + 4)?.try_into().ok()?))
}
fn u64_at(b: &[u8], i: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(i..i + 8)?.try_into().ok()?))
}

fn systemtime(us: Option<u64>) -> [u16; 8] {
    match us {
        Some(us) if us >= UNIX_1990_US => {
            let c = clockdate::civil(us);
            [
                c.year as u16,
                c.month as u16,
                c.weekday as u16,
                c.day as u16,
                c.hour as u16,
                c.minute as u16,
                c.second as u16,
                c.ms as u16,
            ]
        }
        _ => [0; 8],
    }
}

fn from_systemtime(s: [u16; 8]) -> u64 {
    let [year, month, weekday, day, hour, minute, second, ms] = s.map(u32::from);
    clockdate::from_civil(&Civil {
        year: i64::from(year),
        month,
        day,
        weekday,
        hour,
        minute,
        second,
        ms,
    })
    .unwrap_or(0)
}

/// The file's bytes in, frames out. Objects that are not CAN frames are counted in `skipped`.
#[derive(Debug, Default)]
pub struct Decoder {
    raw: Vec<u8>,
    raw_pos: usize,
    /// Bytes of the file consumed before `raw`, for error positions.
    raw_base: u64,
    inner: Vec<u8>,
    inner_pos: usize,
    start_us: Option<u64>,
    /// Padding after the last object still to come (it may arrive in the next chunk).
    pad: usize,
    /// Where in the file the container that `inner` came from starts, for error positions.
    container_at: u64,
    /// The header's size once its `LOGG` and size field were read.
    header_size: Option<usize>,
    pub skipped: u64,
}

impl Decoder {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn feed(&mut self, bytes: &[u8]) {
        if self.raw_pos > 0 && self.raw_pos * 2 >= self.raw.len() {
            self.raw_base += self.raw_pos as u64;
            self.raw.drain(..self.raw_pos);
            self.raw_pos = 0;
        }
        self.raw.extend_from_slice(bytes);
    }

    /// The next frame; `Ok(None)` when more bytes are needed.
    pub fn next_frame(&mut self) -> Result<Option<LogFrame>, BlfError> {
        loop {
            if self.start_us.is_none() && !self.header()? {
                return Ok(None);
            }
            if let Some(f) = self.inner_object()? {
                return Ok(Some(f));
            }
            if !self.outer_object()? {
                return Ok(None);
            }
        }
    }

    /// At the end of the file: bytes left over mean it was cut short.
    pub fn finish(&self) -> Result<(), BlfError> {
        let left = self.raw.len() - self.raw_pos + self.inner.len() - self.inner_pos;
        match (self.start_us, left) {
            (None, _) => Err(self
                .header_size
                .map_or(BlfError::NotBlf, BlfError::HeaderCut)),
            (_, 0) => Ok(()),
            (_, n) => Err(BlfError::Truncated(n)),
        }
    }

    fn header(&mut self) -> Result<bool, BlfError> {
        let b = &self.raw[self.raw_pos..];
        if b.len() >= 4 && &b[..4] != b"LOGG" {
            return Err(BlfError::NotBlf);
        }
        let Some(size) = u32_at(b, 4).map(|s| s as usize) else {
            return Ok(false);
        };
        if !(72..=MAX_HEADER).contains(&size) {
            return Err(BlfError::Bad {
                at: 4,
                why: "a header size under 72 bytes or over 64 KiB",
            });
        }
        self.header_size = Some(size);
        if b.len() < size {
            return Ok(false);
        }
        let mut st = [0u16; 8];
        for (i, v) in st.iter_mut().enumerate() {
            *v = u16_at(b, 40 + 2 * i).unwrap_or(0);
        }
        self.start_us = Some(from_systemtime(st));
        self.raw_pos += size;
        Ok(true)
    }

    /// One top-level object: a container's contents go to the inner stream.
    fn outer_object(&mut self) -> Result<bool, BlfError> {
        let k = self.pad.min(self.raw.len() - self.raw_pos);
        self.raw_pos += k;
        self.pad -= k;
        if self.pad > 0 {
            return Ok(false);
        }
        let at = self.raw_base + self.raw_pos as u64;
        let b = &self.raw[self.raw_pos..];
        let Some((size, kind)) = object_head(b, at)? else {
            return Ok(false);
        };
        let padded = size + size % 4;
        if b.len() < size {
            return Ok(false);
        }
        let body = &b[..size];
        if kind == LOG_CONTAINER {
            let method = u16_at(body, 16).unwrap_or(0);
            let payload = body.get(32..).unwrap_or(&[]);
            let data = match method {
                0 => payload.to_vec(),
                2 => inflate(payload).ok_or(BlfError::Bad {
                    at,
                    why: "a container that does not inflate, or inflates beyond 16 MiB",
                })?,
                _ => {
                    return Err(BlfError::Bad {
                        at,
                        why: "unknown compression method",
                    });
                }
            };
            if self.inner_pos > 0 {
                self.inner.drain(..self.inner_pos);
                self.inner_pos = 0;
            }
            self.inner.extend_from_slice(&data);
            self.container_at = at;
        } else {
            // An object outside any container: read it as the inner stream would.
            self.inner.extend_from_slice(body);
        }
        let took = padded.min(b.len());
        self.pad = padded - took;
        self.raw_pos += took;
        Ok(true)
    }

    fn inner_object(&mut self) -> Result<Option<LogFrame>, BlfError> {
        loop {
            let b = &self.inner[self.inner_pos..];
            // Padding between objects: the next `LOBJ` is within 8 bytes, as python-can finds it.
            let skip = (0..b.len().min(8)).find(|&i| b[i..].starts_with(b"LOBJ"));
            let Some(skip) = skip else {
                if b.len() >= 8 {
                    return Err(BlfError::Bad {
                        at: self.container_at,
                        why: "no object where one should start, inside the container here",
                    });
                }
                return Ok(None);
            };
            let b = &b[skip..];
            let Some((size, kind)) = object_head(b, self.container_at)? else {
                return Ok(None);
            };
            if b.len() < size {
                return Ok(None);
            }
            let frame = self.can_object(&b[..size], kind);
            self.inner_pos += skip + size;
            match frame {
                Some(f) => return Ok(Some(f)),
                None => self.skipped += 1,
            }
        }
    }

    fn can_object(&self, b: &[u8], kind: u32) -> Option<LogFrame> {
        if kind == CAN_ERROR || kind == CAN_ERROR_EXT {
            return self.error_object(b);
        }
        if kind == CAN_FD_MESSAGE || kind == CAN_FD_MESSAGE_64 {
            return fd::object(b, kind, |flags, ts| self.time_of(flags, ts));
        }
        if kind != CAN_MESSAGE && kind != CAN_MESSAGE2 {
            return None;
        }
        let header_size = usize::from(u16_at(b, 4)?);
        let version = u16_at(b, 6)?;
        let flags = u32_at(b, 16)?;
        let ts = u64_at(b, 24)?;
        if version != 1 && version != 2 {
            return None;
        }
        let m = b.get(header_size..)?;
        let channel = u16_at(m, 0)?;
        if m.get(2)? & REMOTE_FLAG != 0 {
            return None;
        }
        let dlc = usize::from(*m.get(3)?).min(8);
        let id = u32_at(m, 4)?;
        let data = m.get(8..8 + dlc)?.to_vec();
        Some(LogFrame {
            time_us: Some(self.time_of(flags, ts)),
            iface: format!("can{}", channel.saturating_sub(1)),
            id: id & 0x1FFF_FFFF,
            extended: id & CAN_MSG_EXT != 0,
            fd: false,
            data,
        })
    }

    fn time_of(&self, flags: u32, ts: u64) -> u64 {
        let us = if flags == TIME_TEN_MICS {
            ts.saturating_mul(10)
        } else {
            ts.saturating_add(500) / 1000
        };
        self.start_us.unwrap_or(0).saturating_add(us)
    }

    /// An error frame, as candump writes one: the error flag in a 29-bit ID, 8 bytes.
    fn error_object(&self, b: &[u8]) -> Option<LogFrame> {
        let header_size = usize::from(u16_at(b, 4)?);
        let m = b.get(header_size..)?;
        Some(LogFrame {
            time_us: Some(self.time_of(u32_at(b, 16)?, u64_at(b, 24)?)),
            iface: format!("can{}", u16_at(m, 0)?.saturating_sub(1)),
            id: CAN_ERR_FLAG,
            extended: true,
            fd: false,
            data: vec![0; 8],
        })
    }
}

/// `LOBJ`, header size, version, object size, type: the size and type, `None` if incomplete.
fn object_head(b: &[u8], at: u64) -> Result<Option<(usize, u32)>, BlfError> {
    if b.len() < 16 {
        return Ok(None);
    }
    if &b[..4] != b"LOBJ" {
        return Err(BlfError::Bad {
            at,
            why: "no LOBJ signature",
        });
    }
    let size = u32_at(b, 8).unwrap_or(0) as usize;
    let kind = u32_at(b, 12).unwrap_or(0);
    if !(16..=MAX_INFLATED).contains(&size) {
        return Err(BlfError::Bad {
            at,
            why: "an object size under 16 bytes or over 16 MiB",
        });
    }
    Ok(Some((size, kind)))
}

/// Inflates in slices, so that a container that would grow beyond the limit stops early.
fn inflate(z: &[u8]) -> Option<Vec<u8>> {
    let mut d = ZlibDecoder::new(Vec::new());
    for chunk in z.chunks(4096) {
        d.write_all(chunk).ok()?;
        if d.get_ref().len() > MAX_INFLATED {
            return None;
        }
    }
    d.finish().ok()
}

mod encoder;
mod fd;
#[cfg(test)]
mod tests;

pub use encoder::Encoder;
