//! The capture of every frame on the bus, written as the frames come, in the format of the
//! file's extension (candump -L, ASC or BLF).

use super::bus::Stamped;
use super::capture::{CaptureError, CaptureWriter};
use crate::wire::candump::LogFrame;
use std::path::Path;

pub struct BusLog {
    w: CaptureWriter,
    frame: LogFrame,
    /// Added to the node time of a frame: the Unix time of the epoch on a real clock.
    base_s: f64,
}

impl BusLog {
    pub fn create(path: &Path, iface: &str, base_s: f64) -> Result<Self, CaptureError> {
        Ok(Self {
            w: CaptureWriter::create(path)?,
            frame: LogFrame {
                time_us: None,
                iface: iface.to_string(),
                id: 0,
                extended: false,
                fd: false,
                data: Vec::with_capacity(64),
            },
            base_s,
        })
    }

    pub fn path(&self) -> &Path {
        self.w.path()
    }

    pub fn write(&mut self, s: &Stamped) {
        let f = &mut self.frame;
        f.time_us = Some(((self.base_s + s.t_s) * 1e6).round().max(0.0) as u64);
        f.id = s.frame.id;
        f.fd = s.frame.fd;
        f.data.clear();
        f.data.extend_from_slice(s.frame.payload());
        self.w.write(&self.frame);
    }

    /// Closes the file, and gives the first error of the whole log.
    pub fn finish(self) -> std::io::Result<()> {
        self.w.finish()
    }
}
