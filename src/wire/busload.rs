//! Bus load of a consist from the DBC's cycle times, with worst-case bit stuffing (can-utils'
//! canframelen.h: an 11-bit frame of n data bytes is at most 55 + 10·n bits, inter-frame space
//! included).

use super::{MESSAGES, MessageDef};
use crate::model::consist::{CarKind, Consist};
use serde::Serialize;

/// Worst-case bits on the wire of a classic frame with an 11-bit ID.
pub fn worst_case_bits(dlc: u8) -> u32 {
    55 + 10 * u32::from(dlc)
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
        ("NodeStatus", Some(node)) => {
            if let Some(u) = node.strip_prefix("EBCU") {
                index(u).is_some_and(|u| u <= units)
            } else if let Some(n) = node.strip_prefix("TCU") {
                index(n).is_some_and(motor)
            } else {
                true
            }
        }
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
    pub rows: Vec<Row>,
    pub frames_per_s: f64,
    pub bits_per_s: f64,
    pub load_pct: f64,
}

/// The load per message family and in total.
pub fn bus_load(consist: &Consist, tick_ms: f64, bitrate: u32) -> BusLoad {
    let mut rows: Vec<Row> = Vec::new();
    for m in MESSAGES.iter().filter(|m| is_active(m, consist)) {
        let cycle = m.cycle_at(tick_ms);
        if cycle <= 0.0 {
            continue;
        }
        let fps = 1000.0 / cycle;
        let bits = fps * f64::from(worst_case_bits(m.dlc));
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
    fn budgets_at_10ms() {
        let r1 = Consist::parse("TM+MT+TM+MT").unwrap();
        let l = bus_load(&r1, 10.0, 500_000);
        assert!(l.load_pct <= 30.0, "R1 {:.1} % of 500 kbit/s", l.load_pct);
        let big = Consist::parse("TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT").unwrap();
        let l = bus_load(&big, 10.0, 1_000_000);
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
