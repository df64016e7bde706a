//! A log decoded line by line with the DBC, each protected message's frames classified by its
//! own E2E receiver, and the per-message summary: what `emu-brake decode` prints.

use super::candump::{CAN_ERR_FLAG, LogFrame};
use super::{MessageDef, codec, e2e};
use std::collections::BTreeMap;
use std::fmt::Write as _;

#[derive(Debug, Default)]
pub struct DecodePrinter {
    receivers: BTreeMap<u32, e2e::Receiver>,
    unprotected: BTreeMap<u32, u64>,
    unknown: BTreeMap<u32, u64>,
    error_frames: u64,
}

impl DecodePrinter {
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes one frame's line: its time, ID and data, then every signal by name, in physical
    /// units or by its value table's name, and the E2E class when it is not OK.
    pub fn line(&mut self, f: &LogFrame, out: &mut String) {
        out.clear();
        if let Some(t) = f.time_us {
            let _ = write!(out, "({}.{:06}) ", t / 1_000_000, t % 1_000_000);
        }
        // candump's own spelling: 3 hex digits for an 11-bit ID, 8 for a 29-bit one.
        let _ = if f.extended {
            write!(out, "{} {:08X}#", f.iface, f.id)
        } else {
            write!(out, "{} {:03X}#", f.iface, f.id)
        };
        if f.fd {
            let _ = write!(out, "#{:X}", super::candump::FD_BRS);
        }
        for b in &f.data {
            let _ = write!(out, "{b:02X}");
        }
        if f.extended && f.id & CAN_ERR_FLAG != 0 {
            self.error_frames += 1;
            out.push_str(" ERRORFRAME");
            return;
        }
        let Some(msg) = (!f.extended).then(|| MessageDef::by_id(f.id)).flatten() else {
            *self.unknown.entry(f.id).or_default() += 1;
            out.push_str(" UNKNOWN");
            return;
        };
        let mut values = [0.0f64; 64];
        let vals = values.get_mut(..msg.signals.len()).unwrap_or(&mut []);
        if f.fd != msg.fd {
            *self.unknown.entry(f.id).or_default() += 1;
            let kind = if msg.fd {
                "a CAN FD frame"
            } else {
                "a classic frame"
            };
            let _ = write!(out, " {} MALFORMED (the DBC says {kind})", msg.name);
            return;
        }
        if let Err(e) = codec::decode(msg, &f.data, vals) {
            *self.unknown.entry(f.id).or_default() += 1;
            let _ = write!(out, " {} MALFORMED ({e})", msg.name);
            return;
        }
        let _ = write!(out, " {}", msg.name);
        for (s, v) in msg.signals.iter().zip(vals.iter()) {
            let _ = match s.value_name(*v) {
                Some(name) => write!(out, " {}={name}", s.name),
                None if s.unit.is_empty() => write!(out, " {}={v:.*}", s.name, s.decimals()),
                None => write!(out, " {}={v:.*} {}", s.name, s.decimals(), s.unit),
            };
        }
        if let Some(at) = msg.secoc.map(usize::from) {
            // Shown, not verified: the MAC's session and key are the run's receivers'.
            let fv = f
                .data
                .get(at..at + 2)
                .map_or(0, |b| u16::from_le_bytes([b[0], b[1]]));
            let _ = write!(out, " SecOC_Freshness={fv} SecOC_MAC=");
            for b in f.data.get(at + 2..).unwrap_or(&[]) {
                let _ = write!(out, "{b:02X}");
            }
        }
        self.classify(msg, msg.data_of(&f.data), out);
    }

    fn classify(&mut self, msg: &MessageDef, data: &[u8], out: &mut String) {
        let Some(id) = msg.e2e_data_id else {
            *self.unprotected.entry(msg.id).or_default() += 1;
            return;
        };
        let r = self
            .receivers
            .entry(msg.id)
            .or_insert_with(|| e2e::Receiver::classifier(id));
        let class = r.on_frame(data).class;
        if class != e2e::Class::Ok {
            let _ = write!(out, " E2E-FAIL:{}", class.label());
            if let e2e::Class::OutOfSequence { lost } = class {
                let _ = write!(out, "({lost} lost)");
            }
        }
    }

    /// The per-message table: frames, and for protected messages each E2E class.
    pub fn summary(&self) -> String {
        let name = |id: &u32| MessageDef::by_id(*id).map_or("?", |m| m.name);
        let mut rows: Vec<(u32, String)> = Vec::new();
        for (id, r) in &self.receivers {
            let c = r.counts();
            let row = format!(
                "{:<28} {:>7} {:>7} {:>8} {:>8} {:>8}",
                name(id),
                c.ok + c.rejected(),
                c.ok,
                c.repeated,
                c.out_of_sequence,
                c.crc_or_data_id
            );
            rows.push((*id, row));
        }
        for (id, n) in &self.unprotected {
            let row = format!(
                "{:<28} {n:>7} {:>7} {:>8} {:>8} {:>8}",
                name(id),
                "-",
                "-",
                "-",
                "-"
            );
            rows.push((*id, row));
        }
        for (id, n) in &self.unknown {
            let row = format!("{:<28} {n:>7}", format!("unknown/malformed 0x{id:03X}"));
            rows.push((*id, row));
        }
        if self.error_frames > 0 {
            let row = format!("{:<28} {:>7}", "error frames", self.error_frames);
            rows.push((u32::MAX, row));
        }
        rows.sort();
        let mut out = format!(
            "{:<28} {:>7} {:>7} {:>8} {:>8} {:>8}\n",
            "message", "frames", "ok", "repeated", "out_seq", "crc_id"
        );
        for (_, r) in rows {
            out.push_str(&r);
            out.push('\n');
        }
        out
    }
}
