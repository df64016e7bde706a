//! candump logs: writes `candump -L` lines with 6-digit timestamps (what can-utils 2020.11's
//! canplayer accepts) and reads both `-L` lines and candump's default screen format. A CAN FD
//! frame is `ID##F DATA` (F: the flags nibble, 1 = bit-rate switch).

use std::fmt::Write as _;
use thiserror::Error;

/// One CAN frame as logged: classic (up to 8 bytes) or FD (up to 64).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogFrame {
    /// Microseconds since the epoch (or since the log's start); `None` in the screen format.
    pub time_us: Option<u64>,
    pub iface: String,
    pub id: u32,
    pub extended: bool,
    /// A CAN FD frame.
    pub fd: bool,
    pub data: Vec<u8>,
}

impl LogFrame {
    /// The frame as the node moves it: an 11-bit data frame, classic or FD (`None` for a
    /// 29-bit or an error frame).
    pub fn frame(&self) -> Option<super::frame::Frame> {
        use super::frame::Frame;
        match (self.extended, self.fd) {
            (true, _) => None,
            (false, true) => Frame::fd(self.id, &self.data),
            (false, false) => Frame::from_parts(self.id, &self.data),
        }
    }
}

/// The flags nibble the node writes on its FD frames: bit-rate switch.
pub const FD_BRS: u8 = 1;

#[derive(Debug, Clone, PartialEq, Error)]
#[error("candump line {line}: {why}: `{text}`")]
pub struct LogError {
    pub line: usize,
    pub why: &'static str,
    pub text: String,
}

/// `(1436509052.249713) vcan0 044#2A366C2BBA`
pub fn write_line(out: &mut String, f: &LogFrame) {
    let t = f.time_us.unwrap_or(0);
    let _ = write!(out, "({}.{:06}) {} ", t / 1_000_000, t % 1_000_000, f.iface);
    if f.extended {
        let _ = write!(out, "{:08X}#", f.id);
    } else {
        let _ = write!(out, "{:03X}#", f.id);
    }
    if f.fd {
        let _ = write!(out, "#{FD_BRS:X}");
    }
    for b in &f.data {
        let _ = write!(out, "{b:02X}");
    }
    out.push('\n');
}

fn hex_bytes(s: &str, max: usize) -> Option<Vec<u8>> {
    if !s.len().is_multiple_of(2) || s.len() > 2 * max {
        return None;
    }
    (0..s.len())
        .step_by(2)
        .map(|i| s.get(i..i + 2).and_then(|b| u8::from_str_radix(b, 16).ok()))
        .collect()
}

/// What one line of a log holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogLine {
    /// A classic data frame, or an error frame (its ID carries `CAN_ERR_FLAG`, as candump
    /// writes it).
    Frame(LogFrame),
    /// A frame that carries no data: a remote (`R`) frame. Every reader skips and counts these
    /// alike (`shell::capture`).
    Skipped,
    /// A blank line or a `#` comment.
    Nothing,
}

/// `CAN_ERR_FLAG` of SocketCAN: candump writes an error frame as this bit in an 8-digit ID.
pub const CAN_ERR_FLAG: u32 = 0x2000_0000;

/// Parses one line of either format. Blank lines, `#` comments and remote frames give
/// `Ok(None)`; `parse_entry` tells the last two apart.
pub fn parse_line(line_no: usize, text: &str) -> Result<Option<LogFrame>, LogError> {
    parse_entry(line_no, text).map(|e| match e {
        LogLine::Frame(f) => Some(f),
        LogLine::Skipped | LogLine::Nothing => None,
    })
}

/// A line quoted in an error: at most 80 characters, control characters shown escaped, so
/// that a message stays one line whatever the input was.
pub fn quoted(text: &str) -> String {
    let t = text.trim_end_matches(['\n', '\r']);
    let mut q: String = t.chars().take(80).flat_map(char::escape_default).collect();
    if t.chars().count() > 80 {
        q.push('…');
    }
    q
}

/// Parses one line of either format.
pub fn parse_entry(line_no: usize, text: &str) -> Result<LogLine, LogError> {
    let err = |why| LogError {
        line: line_no,
        why,
        text: quoted(text),
    };
    let t = text.trim();
    if t.is_empty() || t.starts_with('#') {
        return Ok(LogLine::Nothing);
    }
    let mut parts = t.split_whitespace();
    if t.starts_with('(') {
        let time_us = timestamp(parts.next().unwrap_or("")).map_err(err)?;
        let iface = parts.next().ok_or_else(|| err("no interface"))?.to_string();
        let frame = parts.next().ok_or_else(|| err("no ID#DATA"))?;
        // ` R`/` T` direction suffixes are allowed after the frame.
        let (id, data) = frame
            .split_once('#')
            .ok_or_else(|| err("no '#' in ID#DATA"))?;
        // As candump -L writes them: 3 hex digits for an 11-bit ID, 8 for a 29-bit one.
        if id.len() != 3 && id.len() != 8 {
            return Err(err("an ID of 3 hex digits (11-bit) or 8 (29-bit)"));
        }
        let extended = id.len() == 8;
        let id = u32::from_str_radix(id, 16).map_err(|_| err("bad hex ID"))?;
        check_id(id, extended).map_err(err)?;
        if data.starts_with('R') {
            return Ok(LogLine::Skipped);
        }
        let (fd, data) = match data.strip_prefix('#') {
            Some(fd) => (true, fd_data(fd).ok_or_else(|| err("bad CAN FD frame (ID##F then hex data of 0-8, 12, 16, 20, 24, 32, 48 or 64 bytes)"))?),
            None => (false, hex_bytes(data, 8).ok_or_else(|| err("bad hex data"))?),
        };
        return Ok(LogLine::Frame(LogFrame {
            time_us: Some(time_us),
            iface,
            id,
            extended,
            fd,
            data,
        }));
    }
    // Screen format: `  vcan0  123   [4]  11 22 33 44`
    let iface = parts.next().ok_or_else(|| err("no interface"))?.to_string();
    let id_s = parts.next().ok_or_else(|| err("no ID"))?;
    let id = u32::from_str_radix(id_s, 16).map_err(|_| err("bad hex ID"))?;
    check_id(id, id_s.len() > 3).map_err(err)?;
    let len = parts
        .next()
        .and_then(|l| {
            l.strip_prefix('[')?
                .strip_suffix(']')?
                .parse::<usize>()
                .ok()
        })
        .ok_or_else(|| err("no [len]"))?;
    let data: Option<Vec<u8>> = parts.map(|b| u8::from_str_radix(b, 16).ok()).collect();
    let data = data.ok_or_else(|| err("bad hex data"))?;
    if data.len() != len || !super::frame::fd_length(len) {
        return Err(err("data length differs from [len]"));
    }
    Ok(LogLine::Frame(LogFrame {
        time_us: None,
        iface,
        id,
        extended: id_s.len() > 3,
        // candump's screen shows an FD frame's length as [NN]; past 8 bytes it can only be one.
        fd: len > 8,
        data,
    }))
}

/// `(1436509052.249713)` → µs: exactly 6 decimals, as candump -L writes them.
fn timestamp(ts: &str) -> Result<u64, &'static str> {
    let ts = ts
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or("timestamp not in ( )")?;
    let (sec, frac) = ts.split_once('.').ok_or("timestamp has no '.'")?;
    if frac.len() != 6 {
        return Err("timestamp needs exactly 6 decimals");
    }
    let sec: u64 = sec.parse().map_err(|_| "bad timestamp seconds")?;
    let us: u64 = frac.parse().map_err(|_| "bad timestamp microseconds")?;
    sec.checked_mul(1_000_000)
        .and_then(|s| s.checked_add(us))
        .ok_or("timestamp beyond range")
}

/// `ID##F DATA`'s tail: a flags nibble, then the data of one of FD's lengths.
fn fd_data(fd: &str) -> Option<Vec<u8>> {
    fd.get(..1).filter(|f| u8::from_str_radix(f, 16).is_ok())?;
    hex_bytes(fd.get(1..)?, 64).filter(|d| super::frame::fd_length(d.len()))
}

/// An 11-bit ID up to 0x7FF; a 29-bit one up to 0x1FFFFFFF, or an error frame's flag with
/// its class bits.
fn check_id(id: u32, extended: bool) -> Result<(), &'static str> {
    let max = if extended { 0x3FFF_FFFF } else { 0x7FF };
    if id > max || (extended && id > 0x1FFF_FFFF && id & CAN_ERR_FLAG == 0) {
        return Err("ID out of range (0x7FF for 11 bits, 0x1FFFFFFF for 29)");
    }
    Ok(())
}

/// Parses a whole log.
pub fn parse(text: &str) -> Result<Vec<LogFrame>, LogError> {
    text.lines()
        .enumerate()
        .filter_map(|(i, l)| parse_line(i + 1, l).transpose())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l_format_round_trip() {
        let f = LogFrame {
            time_us: Some(1_436_509_052_249_713),
            iface: "vcan0".into(),
            id: 0x44,
            extended: false,
            fd: false,
            data: vec![0x2A, 0x36, 0x6C, 0x2B, 0xBA],
        };
        let mut s = String::new();
        write_line(&mut s, &f);
        assert_eq!(s, "(1436509052.249713) vcan0 044#2A366C2BBA\n");
        assert_eq!(parse(&s).unwrap(), vec![f]);
        assert!(
            parse_line(1, "(1436509052.249713) vcan0 044#2A R")
                .unwrap()
                .is_some()
        );
    }

    #[test]
    fn fd_frames_round_trip_and_odd_lengths_are_refused() {
        let f = LogFrame {
            time_us: Some(1_500_000),
            iface: "vcan0".into(),
            id: 0x100,
            extended: false,
            fd: true,
            data: (0..12).collect(),
        };
        let mut s = String::new();
        write_line(&mut s, &f);
        assert_eq!(s, "(1.500000) vcan0 100##1000102030405060708090A0B\n");
        assert_eq!(parse(&s).unwrap(), vec![f]);
        assert!(
            parse_line(1, "(1.500000) vcan0 100##1000102030405060708090A").is_err(),
            "11 bytes"
        );
        assert!(parse_line(1, "(1.500000) vcan0 100##X00").is_err());
    }

    #[test]
    fn screen_format_and_errors() {
        let f = parse_line(1, "  vcan0  1A5   [5]  11 22 33 44 55")
            .unwrap()
            .unwrap();
        assert_eq!((f.id, f.data.len()), (0x1A5, 5));
        let e = parse_line(7, "(1.123456789) vcan0 044#00").unwrap_err();
        assert!(e.to_string().contains("line 7") && e.to_string().contains("6 decimals"));
        assert!(parse_line(2, "  vcan0  1A5   [2]  11").is_err());
    }
}
