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
    /// The last time written, µs.
    last_us: u64,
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
            last_us: 0,
        })
    }

    pub fn path(&self) -> &Path {
        self.w.path()
    }

    pub fn write(&mut self, s: &Stamped) {
        let f = &mut self.frame;
        // A frame is on the bus after the one before it: on the virtual bus a frame carries
        // its sender's tick, and a sender a tick behind another (a staggered role's last tick
        // as the run ends, or a late one) comes after frames of the next tick. Its time in the
        // log is then the one before it, never earlier: a log's times are the bus's order.
        let t = ((self.base_s + s.t_s) * 1e6).round().max(0.0) as u64;
        self.last_us = self.last_us.max(t);
        f.time_us = Some(self.last_us);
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
