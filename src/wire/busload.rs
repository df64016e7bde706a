//! Bus load of a consist from the DBC's cycle times, with worst-case bit stuffing (can-utils'
//! canframelen.h: an 11-bit frame of n data bytes is at most 55 + 10·n bits, inter-frame space
//! included). A CAN FD frame (the authenticated messages) is sent with bit-rate switching: its
//! arbitration and end at the nominal rate, its data phase at the data rate ([`fd_bits`]).

use super::{MESSAGES, MessageDef};
use crate::model::consist::{CarKind, Consist};
use serde::Serialize;

/// Worst-case bits on the wire of a classic frame with an 11-bit ID.
pub fn worst_case_bits(dlc: u8) -> u32 {
    55 + 10 * u32::from(dlc)
}

/// Worst-case time on the wire of an FD frame with an 11-bit ID and `len` data bytes, in
/// nominal bit times, its data phase `ratio` times faster (ISO 11898-1:2015): 17 arbitration
/// bits (SOF, ID, RRS, IDE, FDF, res, BRS) with 4 stuff bits, and ACK, delimiter, EOF and
/// inter-frame space, 12, at the nominal rate; ESI, DLC and the data with a stuff bit every 4,
/// the stuff count (4 and its fixed stuff bit), the CRC (17 bits to 16 bytes, 21 above) with a
/// fixed stuff bit every 4, and the CRC delimiter at the data rate.
pub fn fd_bits(len: u8, ratio: f64) -> f64 {
    let n = u32::from(len);
    let crc = if n <= 16 { 17 } else { 21 };
    let data = 5 + 8 * n;
    let data_phase = data + data / 4 + 5 + crc + crc.div_ceil(4) + 1;
    f64::from(21 + 12) + f64::from(data_phase) / ratio.max(1.0)
}

/// A message's worst-case bits a frame, in nominal bit times.
fn frame_bits(m: &MessageDef, ratio: f64) -> f64 {
    if m.fd {
        fd_bits(m.dlc, ratio)
    } else {
        f64::from(worst_case_bits(m.dlc))
    }
}

/// Whether a message instance is on the bus for this consist.
pub fn is_active(m: &MessageDef, consist: &Consist) -> bool {
    let suffix = m.name.split_once('_').map(|(_, s)| s);
    let index = |s: &str| s.parse::<usize>().ok();
    let motor = |n: usize| consist.kinds().get(n.wrapping_sub(1)) == Some(&CarKind::Motor);
    let units = consist.units().len();
    match (m.family(), suffix) {
        ("UnitBrakeCommand" | "RailAdhesion", Some(s)) => index(s).is_some_and(|u| u <= units),
        ("ElectricBrakeFeedback", Some(s)) => index(s).is_some_and(motor),
        ("CarBrakeStatus", Some(s)) => index(s).is_some_and(|n| n <= consist.cars()),
        ("NodeStatus" | "Heartbeat", Some(node)) => {
            if let Some(u) = node.strip_prefix("EBCU") {
                index(u).is_some_and(|u| u <= units)
            } else if let Some(n) = node.strip_prefix("TCU") {
                index(n).is_some_and(motor)
            } else {
                true
            }
        }
        // One desk is on the bus: the rig's DriverCommand or the node's own
        // DriverCommandAuth. The rig's, the larger (0.85 % against 0.71 % of R1), is counted.
        ("DriverCommandAuth", _) => false,
        _ => true,
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub family: &'static str,
    pub instances: usize,
    pub dlc: u8,
    pub cycle_ms: f64,
    pub frames_per_s: f64,
    pub bits_per_s: f64,
    pub load_pct: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BusLoad {
    pub consist: String,
    pub tick_ms: f64,
    pub bitrate: u32,
    /// The FD frames' data-phase bit rate.
    pub data_bitrate: u32,
    pub rows: Vec<Row>,
    pub frames_per_s: f64,
    pub bits_per_s: f64,
    pub load_pct: f64,
}

/// The load per message family and in total, the FD frames' data phase at `data_bitrate`.
pub fn bus_load(consist: &Consist, tick_ms: f64, bitrate: u32, data_bitrate: u32) -> BusLoad {
    let ratio = f64::from(data_bitrate) / f64::from(bitrate.max(1));
    let mut rows: Vec<Row> = Vec::new();
    for m in MESSAGES.iter().filter(|m| is_active(m, consist)) {
        // SYNC is an event message, once a tick when it is the tick (`--tick-source sync`):
        // counted, so that the budget holds with it. NMT, EMCY and SDO come on events only.
        let cycle = if m.id == super::sig::sync::FIRST_ID {
            tick_ms
        } else {
            m.cycle_at(tick_ms)
        };
        if cycle <= 0.0 {
            continue;
        }
        let fps = 1000.0 / cycle;
        let bits = fps * frame_bits(m, ratio);
        match rows.iter_mut().find(|r| r.family == m.family()) {
            Some(r) => {
                r.instances += 1;
                r.frames_per_s += fps;
                r.bits_per_s += bits;
            }
            None => rows.push(Row {
                family: m.family(),
                instances: 1,
                dlc: m.dlc,
                cycle_ms: cycle,
                frames_per_s: fps,
                bits_per_s: bits,
                load_pct: 0.0,
            }),
        }
    }
    for r in &mut rows {
        r.load_pct = r.bits_per_s / f64::from(bitrate) * 100.0;
    }
    let frames_per_s = rows.iter().map(|r| r.frames_per_s).sum();
    let bits_per_s: f64 = rows.iter().map(|r| r.bits_per_s).sum();
    BusLoad {
        consist: consist.to_string(),
        tick_ms,
        bitrate,
        data_bitrate,
        rows,
        frames_per_s,
        bits_per_s,
        load_pct: bits_per_s / f64::from(bitrate) * 100.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canframelen_figures() {
        // 8-byte frames, worst case: 3 704 frames/s at 500 kbit/s.
        assert_eq!((500_000 / worst_case_bits(8)), 3703);
    }

    #[test]
    fn an_fd_frame_costs_less_than_a_classic_one_with_bit_rate_switching_only() {
        // 16 bytes: 194 data-phase bits; at 4× the nominal rate, 33 + 48.5 bit times.
        assert_eq!(fd_bits(16, 4.0), 81.5);
        assert!(fd_bits(16, 4.0) < f64::from(worst_case_bits(8)));
        assert!(
            fd_bits(16, 1.0) > f64::from(worst_case_bits(8)),
            "without BRS, more"
        );
    }

    #[test]
    fn budgets_at_10ms() {
        let r1 = Consist::parse("TM+MT+TM+MT").unwrap();
        let l = bus_load(&r1, 10.0, 500_000, 2_000_000);
        assert!(l.load_pct <= 30.0, "R1 {:.1} % of 500 kbit/s", l.load_pct);
        let big = Consist::parse("TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT").unwrap();
        let l = bus_load(&big, 10.0, 1_000_000, 4_000_000);
        assert!(
            l.load_pct <= 50.0,
            "24 cars {:.1} % of 1 Mbit/s",
            l.load_pct
        );
        let fb = l
            .rows
            .iter()
            .find(|r| r.family == "ElectricBrakeFeedback")
            .unwrap();
        assert_eq!(fb.instances, 16);
    }
}
