//! Vector ASC logs, as CANoe and python-can write them: a header with the measurement's start
//! (`date …`, to the millisecond), then one line per frame, its time counted from that start.
//!
//! The pitfalls of other converters, and what this module does about them:
//! - The start has only milliseconds. The writer takes the start as the first frame's time cut to
//!   the millisecond, so that start + offset gives back every µs.
//! - python-can writes `date` as the file's creation time and `Begin Triggerblock` as the first
//!   frame's: the reader takes the trigger block's date when there is one.
//! - python-can 4.6.1 writes the date's milliseconds without zero padding (`40.10` for 10 ms,
//!   which its own reader takes as 100 ms): up to three digits are read as a count of ms.
//! - Dates are read and written as UTC (python-can writes local time; on a UTC host the two
//!   agree).
//! - `timestamps relative` means each time counts from the previous event; `absolute` (what
//!   everyone writes) from the start.
//! - Channels count from 1 in the file; a frame read from channel N gets the interface `canN-1`,
//!   python-can's numbering.

use super::candump::{CAN_ERR_FLAG, LogFrame, quoted};
use super::clockdate;
use std::fmt::Write as _;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
#[error("ASC line {line}: {why}: `{text}`")]
pub struct AscError {
    pub line: usize,
    pub why: &'static str,
    pub text: String,
}

/// The header for a log whose first frame is at `first_us` (µs since the Unix epoch, or since
/// the run's start on a virtual clock); gives the start, in µs, that line times count from.
pub fn write_header(out: &mut String, first_us: u64) -> u64 {
    let start_us = first_us / 1000 * 1000;
    let date = clockdate::asc_date(start_us);
    let _ = writeln!(out, "date {date}");
    out.push_str("base hex  timestamps absolute\n");
    out.push_str("internal events logged\n");
    out.push_str("// version 9.0.0\n");
    let _ = writeln!(out, "Begin Triggerblock {date}");
    let _ = writeln!(out, "{:>11} Start of measurement", time(0));
    start_us
}

fn time(rel_us: u64) -> String {
    format!("{}.{:06}", rel_us / 1_000_000, rel_us % 1_000_000)
}

/// One frame, its time `t_us` on the same clock as the header's start. An FD frame is a
/// `CANFD` line as python-can and CANoe write it (bit-rate switch on, flags 0x3000: FDF, BRS).
pub fn write_line(out: &mut String, start_us: u64, f: &LogFrame) {
    let id = if f.extended {
        format!("{:X}x", f.id)
    } else {
        format!("{:X}", f.id)
    };
    let t = f.time_us.unwrap_or(start_us).saturating_sub(start_us);
    if f.fd {
        let _ = write!(
            out,
            "{:>11} CANFD {:>3} Rx   {id:>8}  {:>32} 1 0 {:x} {:>2}",
            time(t),
            1,
            "",
            super::frame::fd_dlc(f.data.len()),
            f.data.len()
        );
        for b in &f.data {
            let _ = write!(out, " {b:02X}");
        }
        let _ = writeln!(
            out,
            " {:>8} {:>4} {:>8X} {:>8} {:>8} {:>8} {:>8} {:>8}",
            0, 0, 0x3000, 0, 0, 0, 0, 0
        );
        return;
    }
    let _ = write!(out, "{:>11} 1  {id:<15} Rx   d {:X}", time(t), f.data.len());
    for b in &f.data {
        let _ = write!(out, " {b:02X}");
    }
    out.push('\n');
}

pub fn write_footer(out: &mut String) {
    out.push_str("End TriggerBlock\n");
}

/// Reads a log line by line; classic and FD data frames, and error frames; the lines that are
/// none (remote frames, statistics, events) are counted in `skipped`.
#[derive(Debug, Default)]
pub struct Reader {
    start_us: u64,
    hex: bool,
    deltas: bool,
    last_us: u64,
    pub skipped: u64,
    line: usize,
    /// A `date` line was read: before it, nothing is an ASC log (any text would be an empty one).
    dated: bool,
}

impl Reader {
    /// Whether the log had its `date` line: at its end, a file without one was no ASC log.
    pub fn dated(&self) -> bool {
        self.dated
    }

    pub fn new() -> Self {
        Self {
            hex: true,
            ..Self::default()
        }
    }

    /// The header's lines: the start, the base and the time mode. Gives whether it was one.
    fn header(&mut self, lower: &str) -> Option<Result<(), &'static str>> {
        if let Some(d) = lower.strip_prefix("date ") {
            let Some(us) = clockdate::parse_asc_date(d) else {
                return Some(Err("bad date"));
            };
            self.start_us = us;
            self.last_us = us;
            self.dated = true;
            return Some(Ok(()));
        }
        if !self.dated {
            return Some(Err("not an ASC log: it must begin with a `date …` line"));
        }
        if lower.starts_with("//")
            || lower.starts_with("end triggerblock")
            || lower.ends_with("internal events logged")
        {
            return Some(Ok(()));
        }
        if let Some(d) = lower.strip_prefix("begin triggerblock") {
            if let Some(us) = clockdate::parse_asc_date(d.trim()) {
                self.start_us = us;
                self.last_us = us;
            }
            return Some(Ok(()));
        }
        let b = lower.strip_prefix("base ")?;
        self.hex = !b.starts_with("dec");
        self.deltas = b.contains("timestamps relative");
        Some(Ok(()))
    }

    pub fn line(&mut self, text: &str) -> Result<Option<LogFrame>, AscError> {
        self.line += 1;
        let line = self.line;
        let err = |why| AscError {
            line,
            why,
            text: quoted(text),
        };
        let t = text.trim();
        if t.is_empty() {
            return Ok(None);
        }
        let lower = t.to_ascii_lowercase();
        if let Some(h) = self.header(&lower) {
            return h.map(|_| None).map_err(err);
        }
        let mut parts = t.split_whitespace();
        let first = parts.next().unwrap_or("");
        let Some(rel) = parse_time(first) else {
            return Err(err(
                "not an ASC line: expected a header or a time in s as digits.digits",
            ));
        };
        let abs = if self.deltas {
            self.last_us + rel
        } else {
            self.start_us + rel
        };
        self.last_us = abs;
        let second = parts.next();
        if second.is_some_and(|c| c.eq_ignore_ascii_case("canfd")) {
            let fields: Vec<&str> = parts.collect();
            return self.fd_frame(abs, &fields).map_err(err);
        }
        let Some(channel) = second.and_then(|c| c.parse::<u32>().ok()) else {
            self.skipped += u64::from(!lower.contains("start of measurement"));
            return Ok(None);
        };
        let fields: Vec<&str> = parts.collect();
        if fields
            .first()
            .is_some_and(|f| f.eq_ignore_ascii_case("errorframe"))
        {
            // As candump writes one: the error flag in a 29-bit ID, 8 bytes of class data.
            return Ok(Some(LogFrame {
                time_us: Some(abs),
                iface: format!("can{}", channel.saturating_sub(1)),
                id: CAN_ERR_FLAG,
                extended: true,
                fd: false,
                data: vec![0; 8],
            }));
        }
        let (Some(id_s), Some(dir), Some(kind)) = (fields.first(), fields.get(1), fields.get(2))
        else {
            self.skipped += 1;
            return Ok(None);
        };
        if !matches!(*dir, "Rx" | "Tx") || *kind != "d" {
            // A remote frame carries no data to decode.
            self.skipped += 1;
            return Ok(None);
        }
        let (id, extended, data) = self.data_frame(id_s, &fields).map_err(err)?;
        Ok(Some(LogFrame {
            time_us: Some(abs),
            iface: format!("can{}", channel.saturating_sub(1)),
            id,
            extended,
            fd: false,
            data,
        }))
    }
}

impl Reader {
    /// A `CANFD` line's fields after the keyword: `CH DIR ID [NAME] BRS ESI DLC LEN B0 …`. A
    /// length of 0 is a remote request (skipped); an FD error frame is an error frame.
    fn fd_frame(&mut self, abs: u64, fields: &[&str]) -> Result<Option<LogFrame>, &'static str> {
        let channel = fields
            .first()
            .and_then(|c| c.parse::<u32>().ok())
            .ok_or("bad CANFD channel")?;
        let iface = format!("can{}", channel.saturating_sub(1));
        if fields
            .get(2)
            .is_some_and(|f| f.to_ascii_lowercase().starts_with("errorframe"))
        {
            return Ok(Some(LogFrame {
                time_us: Some(abs),
                iface,
                id: CAN_ERR_FLAG,
                extended: true,
                fd: false,
                data: vec![0; 8],
            }));
        }
        let id_s = fields.get(2).ok_or("no CANFD ID")?;
        // A symbolic name may stand between the ID and the BRS flag.
        let named = fields
            .get(3)
            .is_some_and(|f| !f.bytes().all(|b| b.is_ascii_digit()));
        let rest = fields.get(if named { 4 } else { 3 }..).unwrap_or(&[]);
        let radix = if self.hex { 16 } else { 10 };
        let dlc = rest
            .get(2)
            .and_then(|d| usize::from_str_radix(d, radix).ok());
        let len = rest.get(3).and_then(|d| d.parse::<usize>().ok());
        let (Some(dlc), Some(len)) = (dlc, len) else {
            return Err("bad CANFD DLC or data length");
        };
        if len == 0 {
            self.skipped += 1;
            return Ok(None);
        }
        if super::frame::fd_len(dlc) != Some(len) {
            return Err("CANFD data length is not its DLC's (0-8, 12, 16, 20, 24, 32, 48, 64)");
        }
        let (id, extended) = parse_id(id_s, radix)?;
        let data: Option<Vec<u8>> = rest
            .iter()
            .skip(4)
            .take(len)
            .map(|b| u8::from_str_radix(b, radix).ok())
            .collect();
        Ok(Some(LogFrame {
            time_us: Some(abs),
            iface,
            id,
            extended,
            fd: true,
            data: data
                .filter(|d| d.len() == len)
                .ok_or("fewer data bytes than the CANFD length, or a bad one")?,
        }))
    }

    /// A data frame's ID, whether it is 29-bit, and its bytes, from the fields after the
    /// channel (`ID Rx d DLC B0 B1 …`).
    fn data_frame(
        &self,
        id_s: &str,
        fields: &[&str],
    ) -> Result<(u32, bool, Vec<u8>), &'static str> {
        let err = |why| why;
        let radix = if self.hex { 16 } else { 10 };
        let (id, extended) = parse_id(id_s, radix)?;
        let dlc = fields
            .get(3)
            .and_then(|d| usize::from_str_radix(d, radix).ok())
            .filter(|d| *d <= 8)
            .ok_or_else(|| err("bad DLC (0 to 8)"))?;
        let data: Option<Vec<u8>> = (0..dlc)
            .map(|i| {
                fields
                    .get(4 + i)
                    .and_then(|b| u8::from_str_radix(b, radix).ok())
            })
            .collect();
        let data = data.ok_or_else(|| err("fewer data bytes than the DLC"))?;
        Ok((id, extended, data))
    }
}

/// An ID field (`100`, `1ABCDEFx`) in the log's radix: the ID, and whether it is 29-bit.
fn parse_id(id_s: &str, radix: u32) -> Result<(u32, bool), &'static str> {
    let (id_s, extended) = match id_s.strip_suffix(['x', 'X']) {
        Some(s) => (s, true),
        None => (id_s, false),
    };
    let id = u32::from_str_radix(id_s, radix).map_err(|_| "bad ID")?;
    if id > if extended { 0x1FFF_FFFF } else { 0x7FF } {
        return Err("ID out of range");
    }
    Ok((id, extended))
}

/// `12.345678` → µs, from the digits (a float would lose the µs of a Unix time); more than 6
/// decimals round to the µs.
fn parse_time(s: &str) -> Option<u64> {
    let (sec, frac) = s.split_once('.')?;
    if sec.is_empty() || frac.is_empty() || frac.len() > 9 {
        return None;
    }
    if !sec.bytes().chain(frac.bytes()).all(|b| b.is_ascii_digit()) {
        return None;
    }
    let sec: u64 = sec.parse().ok()?;
    let ns: u64 = format!("{frac:0<9}").parse().ok()?;
    sec.checked_mul(1_000_000)?.checked_add((ns + 500) / 1000)
}

#[cfg(test)]
#[path = "tests/asc.rs"]
mod tests;
