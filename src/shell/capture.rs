//! Captures on disk: candump -L (`.log`), Vector ASC (`.asc`) and BLF (`.blf`), chosen by the
//! file's extension. The reader streams (a line, or a 64 KiB chunk, at a time), so that memory
//! stays flat for a log of any size; the writer writes frames as they come.

use crate::wire::candump::{self, LogFrame};
use crate::wire::{asc, blf};
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Seek, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The longest line a text log may have; a longer one is not a log (`/dev/zero`, a binary).
const MAX_LINE: u64 = 4096;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogFormat {
    Candump,
    Asc,
    Blf,
}

#[derive(Debug, Error)]
pub enum CaptureError {
    #[error(
        "`{path}`: the extension `{ext}` is not a log format; expected .log (candump -L), .asc (Vector ASC) or .blf (Vector BLF)"
    )]
    Extension { path: String, ext: String },
    #[error("cannot open `{path}`: {source}")]
    Open {
        path: String,
        source: std::io::Error,
    },
    #[error("reading `{path}`: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("`{path}`: {msg}")]
    Format { path: String, msg: String },
}

impl LogFormat {
    /// From the extension; `-` (standard input) is a candump log.
    pub fn from_path(path: &Path) -> Result<Self, CaptureError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "log" | "txt" | "candump" => Ok(Self::Candump),
            "asc" => Ok(Self::Asc),
            "blf" => Ok(Self::Blf),
            _ if path == Path::new("-") => Ok(Self::Candump),
            // A device or FIFO without an extension (`/dev/full`, `/dev/stdout`): candump text.
            "" if std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) => {
                Ok(Self::Candump)
            }
            _ => Err(CaptureError::Extension {
                path: path.display().to_string(),
                ext,
            }),
        }
    }
}

enum Source {
    Text {
        r: Box<dyn BufRead + Send>,
        line: String,
        n: usize,
        asc: Option<asc::Reader>,
        /// Remote and FD lines of a candump log.
        skipped: u64,
    },
    Blf {
        r: Box<dyn Read + Send>,
        d: blf::Decoder,
        chunk: Vec<u8>,
        done: bool,
    },
}

/// The frames of a capture, one at a time, in time order. Every format keeps one contract
/// (docs/testing.md, "Log formats"): classic data frames and error frames (`CAN_ERR_FLAG` in a
/// 29-bit ID, as candump writes them) come out; remote and CAN FD frames and other objects are
/// counted in `skipped`; a time that goes back, a line that is not of the format, a size field
/// beyond bounds and a cut file are errors naming the file and the place.
pub struct CaptureReader {
    path: String,
    src: Source,
    failed: bool,
    /// The frames given so far, and each interface's last time.
    frames: u64,
    last_us: Vec<(String, u64)>,
}

impl CaptureReader {
    pub fn open(path: &Path) -> Result<Self, CaptureError> {
        let format = LogFormat::from_path(path)?;
        let name = path.display().to_string();
        let input: Box<dyn Read + Send> = if path == Path::new("-") {
            Box::new(std::io::stdin())
        } else {
            Box::new(File::open(path).map_err(|source| CaptureError::Open {
                path: name.clone(),
                source,
            })?)
        };
        Ok(Self::from_reader(name, format, input))
    }

    pub fn from_reader(path: String, format: LogFormat, input: Box<dyn Read + Send>) -> Self {
        let src = match format {
            LogFormat::Blf => Source::Blf {
                r: input,
                d: blf::Decoder::new(),
                chunk: vec![0; 64 * 1024],
                done: false,
            },
            f => Source::Text {
                r: Box::new(BufReader::with_capacity(64 * 1024, input)),
                line: String::new(),
                n: 0,
                asc: (f == LogFormat::Asc).then(asc::Reader::new),
                skipped: 0,
            },
        };
        Self {
            path,
            src,
            failed: false,
            frames: 0,
            last_us: Vec::new(),
        }
    }

    /// Objects or lines that are not classic CAN frames (ASC error frames, BLF's other objects).
    pub fn skipped(&self) -> u64 {
        match &self.src {
            Source::Text { asc, skipped, .. } => asc.as_ref().map_or(*skipped, |a| a.skipped),
            Source::Blf { d, .. } => d.skipped,
        }
    }

    fn format_error(&self, msg: String) -> CaptureError {
        CaptureError::Format {
            path: self.path.clone(),
            msg,
        }
    }

    fn read_error(&self, source: std::io::Error) -> CaptureError {
        CaptureError::Read {
            path: self.path.clone(),
            source,
        }
    }

    /// Each interface's frames are in time order, as its socket stamped them: one earlier than
    /// the one before on its interface is an edited or a merged file, whose stop times and
    /// pairings would be wrong (`diff`, `monitor`). Interfaces may interleave (`candump any`).
    fn in_order(&mut self, f: LogFrame) -> Result<LogFrame, CaptureError> {
        self.frames += 1;
        let Some(t) = f.time_us else { return Ok(f) };
        let i = match self.last_us.iter().position(|(iface, _)| *iface == f.iface) {
            Some(i) => i,
            None => {
                self.last_us.push((f.iface.clone(), t));
                return Ok(f);
            }
        };
        let last = self.last_us.get(i).map_or(0, |l| l.1);
        if t < last {
            let place = match &self.src {
                Source::Text { n, .. } => format!("line {n}"),
                Source::Blf { .. } => format!("frame {}", self.frames),
            };
            return Err(self.format_error(format!(
                "{place}: the time on {} goes back from {}.{:06} s to {}.{:06} s; expected times in order",
                f.iface,
                last / 1_000_000,
                last % 1_000_000,
                t / 1_000_000,
                t % 1_000_000
            )));
        }
        if let Some(l) = self.last_us.get_mut(i) {
            l.1 = t;
        }
        Ok(f)
    }

    fn next_text(&mut self) -> Result<Option<LogFrame>, CaptureError> {
        loop {
            let Source::Text {
                r,
                line,
                n,
                asc,
                skipped,
            } = &mut self.src
            else {
                return Ok(None);
            };
            line.clear();
            let got = r.by_ref().take(MAX_LINE).read_line(line);
            *n += 1;
            let no = *n;
            match got {
                Ok(0) if asc.as_ref().is_some_and(|a| !a.dated()) => {
                    return Err(self.format_error(
                        "not an ASC log: no `date …` line (an ASC log begins with one)".into(),
                    ));
                }
                Ok(0) => return Ok(None),
                Ok(len) if len as u64 >= MAX_LINE && !line.ends_with('\n') => {
                    return Err(self.format_error(format!(
                        "line {no} is longer than {MAX_LINE} bytes: not a CAN log"
                    )));
                }
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::InvalidData => {
                    return Err(self.format_error(format!(
                        "line {no} is not text: not a candump or ASC log (a BLF under another name?)"
                    )));
                }
                Err(e) => return Err(self.read_error(e)),
            }
            let parsed = match asc {
                Some(a) => a.line(line).map_err(|e| e.to_string()),
                None => match candump::parse_entry(no, line) {
                    Ok(candump::LogLine::Frame(f)) => Ok(Some(f)),
                    Ok(candump::LogLine::Skipped) => {
                        *skipped += 1;
                        Ok(None)
                    }
                    Ok(candump::LogLine::Nothing) => Ok(None),
                    Err(e) => Err(e.to_string()),
                },
            };
            match parsed {
                Ok(Some(f)) => return Ok(Some(f)),
                Ok(None) => {}
                Err(msg) => return Err(self.format_error(msg)),
            }
        }
    }

    fn next_blf(&mut self) -> Result<Option<LogFrame>, CaptureError> {
        loop {
            let Source::Blf { r, d, chunk, done } = &mut self.src else {
                return Ok(None);
            };
            match d.next_frame() {
                Ok(Some(f)) => return Ok(Some(f)),
                Ok(None) if *done => {
                    let end = d.finish();
                    return end
                        .map(|_| None)
                        .map_err(|e| self.format_error(e.to_string()));
                }
                Ok(None) => {}
                Err(e) => return Err(self.format_error(e.to_string())),
            }
            match r.read(chunk) {
                Ok(0) => *done = true,
                Ok(k) => d.feed(chunk.get(..k).unwrap_or(&[])),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(self.read_error(e)),
            }
        }
    }
}

impl Iterator for CaptureReader {
    type Item = Result<LogFrame, CaptureError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        let r = match self.src {
            Source::Text { .. } => self.next_text(),
            Source::Blf { .. } => self.next_blf(),
        };
        let r = r.and_then(|f| f.map(|f| self.in_order(f)).transpose());
        self.failed = r.is_err();
        r.transpose()
    }
}

/// A capture being written, frame by frame; the first write error is kept for `finish`.
pub struct CaptureWriter {
    w: BufWriter<File>,
    /// The capture appears under its name only when complete (`super::atomic`).
    file: super::atomic::AtomicFile,
    path: PathBuf,
    format: LogFormat,
    text: String,
    bytes: Vec<u8>,
    asc_start: Option<u64>,
    blf: blf::Encoder,
    error: Option<std::io::Error>,
}

impl CaptureWriter {
    pub fn create(path: &Path) -> Result<Self, CaptureError> {
        let format = LogFormat::from_path(path)?;
        let open = |source| CaptureError::Open {
            path: path.display().to_string(),
            source,
        };
        let mut file = super::atomic::AtomicFile::create(path).map_err(open)?;
        let mut w = BufWriter::new(file.file().try_clone().map_err(open)?);
        let blf = blf::Encoder::new();
        if format == LogFormat::Blf {
            // A placeholder, written over with the counts and times at the end.
            w.write_all(&blf.header()).map_err(open)?;
        }
        Ok(Self {
            w,
            file,
            path: path.to_path_buf(),
            format,
            text: String::with_capacity(128),
            bytes: Vec::new(),
            asc_start: None,
            blf,
            error: None,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn write(&mut self, f: &LogFrame) {
        self.text.clear();
        self.bytes.clear();
        match self.format {
            LogFormat::Candump => candump::write_line(&mut self.text, f),
            LogFormat::Asc => {
                let start = match self.asc_start {
                    Some(s) => s,
                    None => {
                        let s = asc::write_header(&mut self.text, f.time_us.unwrap_or(0));
                        *self.asc_start.insert(s)
                    }
                };
                asc::write_line(&mut self.text, start, f);
            }
            LogFormat::Blf => self.blf.push(f, &mut self.bytes),
        }
        let r = self
            .w
            .write_all(self.text.as_bytes())
            .and_then(|_| self.w.write_all(&self.bytes));
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }

    fn close(&mut self) -> std::io::Result<()> {
        match self.format {
            LogFormat::Candump => {}
            LogFormat::Asc => {
                let mut s = String::new();
                if self.asc_start.is_none() {
                    asc::write_header(&mut s, 0);
                }
                asc::write_footer(&mut s);
                self.w.write_all(s.as_bytes())?;
            }
            LogFormat::Blf => {
                let mut tail = Vec::new();
                let header = self.blf.finish(&mut tail);
                self.w.write_all(&tail)?;
                self.w.flush()?;
                let f = self.w.get_mut();
                f.rewind()?;
                f.write_all(&header)?;
            }
        }
        self.w.flush()
    }

    /// Closes the file, and gives the first error of the whole capture.
    pub fn finish(mut self) -> std::io::Result<()> {
        if let Err(e) = self.close() {
            self.error.get_or_insert(e);
        }
        match self.error {
            Some(e) => Err(e),
            None => self.file.commit(),
        }
    }
}
