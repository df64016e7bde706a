//! The candump -L log of every frame on the bus, written as the frames come.

use super::bus::Stamped;
use crate::wire::candump::{self, LogFrame};
use std::io::Write;
use std::path::{Path, PathBuf};

pub struct CandumpLog {
    w: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
    line: String,
    iface: String,
    /// Added to the node time of a frame: the Unix time of the epoch on a real clock.
    base_s: f64,
    error: Option<std::io::Error>,
}

impl CandumpLog {
    pub fn create(path: &Path, iface: &str, base_s: f64) -> std::io::Result<Self> {
        Ok(Self {
            w: std::io::BufWriter::new(std::fs::File::create(path)?),
            path: path.to_path_buf(),
            line: String::with_capacity(64),
            iface: iface.to_string(),
            base_s,
            error: None,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one frame; the first write error is kept for `finish`.
    pub fn write(&mut self, s: &Stamped) {
        self.line.clear();
        let t_us = ((self.base_s + s.t_s) * 1e6).round().max(0.0) as u64;
        candump::write_line(
            &mut self.line,
            &LogFrame {
                time_us: Some(t_us),
                iface: self.iface.clone(),
                id: s.frame.id,
                extended: false,
                data: s.frame.payload().to_vec(),
            },
        );
        if let Err(e) = self.w.write_all(self.line.as_bytes()) {
            self.error.get_or_insert(e);
        }
    }

    /// Flushes, and gives the first error of the whole log.
    pub fn finish(mut self) -> std::io::Result<()> {
        if let Err(e) = self.w.flush() {
            self.error.get_or_insert(e);
        }
        match self.error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
