//! The PDOs' communication and mapping objects (CiA 301 §7.5.2.35-38): 0x1400 + i and
//! 0x1600 + i for the node's i-th RPDO, 0x1800 + i and 0x1A00 + i for its i-th TPDO, in the
//! order of the live objects (`live`), which the mappings map. All read-only: the DBC fixes
//! every PDO's COB-ID, layout and cycle, and a write could only make the node and the DBC
//! disagree.
//!
//! - The COB-ID is the DBC's ID (bit 30 set: no RTR).
//! - A TPDO is cyclic on the node's tick. On SYNC (`--tick-source sync`) it is synchronous, its
//!   transmission type its cycle in SYNCs and its SYNC start value the first SYNC it goes out
//!   at; on the node's own timer it is event-driven (254), its event timer its cycle.
//! - An RPDO is acted on at the node's next tick: on SYNC, synchronous (1); else 254. Its event
//!   timer is the receiver's deadline: the ticks without one before its source counts as lost.
//! - The mapping is the message's signals in bit order, each the live object's sub-index of the
//!   same bits, with dummy entries (CiA 301: a data type's index) for the gaps, up to the frame's
//!   length. A signal's bits are mapped bit-wise (the EDS's Granularity=1), as a DBC lays them.

use super::live::{HEARD, SENT};
use super::od::DataType;
use super::sdo::{Abort, Value};
use crate::node::heartbeat::Cadence;
use crate::wire::MessageDef;

pub const RX_COMM: u16 = 0x1400;
pub const RX_MAP: u16 = 0x1600;
pub const TX_COMM: u16 = 0x1800;
pub const TX_MAP: u16 = 0x1A00;
/// COB-ID bit 30: no remote frame may request the PDO.
const NO_RTR: u32 = 1 << 30;
/// Transmission type 254: event-driven, as the manufacturer defines (here: the node's tick).
const EVENT_DRIVEN: u8 = 254;

/// One PDO's communication parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comm {
    pub msg: &'static MessageDef,
    /// Transmission type (sub-index 2).
    pub trans: u8,
    /// Event timer, ms (sub-index 5): a TPDO's cycle, an RPDO's deadline.
    pub timer_ms: u16,
    /// SYNC start value (sub-index 6, TPDOs only).
    pub start: u8,
}

/// A node's PDO objects.
#[derive(Debug, Clone, Default)]
pub struct Pdos {
    tx: Vec<Comm>,
    rx: Vec<Comm>,
}

fn ms_of(ticks: u64, tick_us: u64) -> u16 {
    u16::try_from(ticks.saturating_mul(tick_us) / 1000).unwrap_or(u16::MAX)
}

impl Pdos {
    /// The TPDOs `sent` (live objects' order) at a tick of `tick_us`, on SYNC if `sync`.
    pub fn with_tx(
        mut self,
        sent: impl Iterator<Item = &'static MessageDef>,
        tick_us: u64,
        sync: bool,
    ) -> Self {
        self.tx = sent
            .map(|msg| {
                let Cadence(n, phase) = Cadence::of(msg, tick_us);
                let synchronous = u8::try_from(n).ok().filter(|n| sync && *n <= 240);
                Comm {
                    msg,
                    trans: synchronous.unwrap_or(EVENT_DRIVEN),
                    timer_ms: if synchronous.is_some() {
                        0
                    } else {
                        ms_of(n, tick_us)
                    },
                    start: if synchronous.is_some() {
                        u8::try_from(phase + 1).unwrap_or(0)
                    } else {
                        0
                    },
                }
            })
            .collect();
        self
    }

    /// The RPDOs `heard` (live objects' order), each with its receiver's deadline in ticks.
    pub fn with_rx(
        mut self,
        heard: impl Iterator<Item = (&'static MessageDef, u64)>,
        tick_us: u64,
        sync: bool,
    ) -> Self {
        self.rx = heard
            .map(|(msg, deadline)| Comm {
                msg,
                trans: if sync { 1 } else { EVENT_DRIVEN },
                timer_ms: ms_of(deadline, tick_us),
                start: 0,
            })
            .collect();
        self
    }

    /// The RPDOs' deadlines, ticks by ID, once the receivers' timeout changed.
    pub fn retime_rx(&mut self, deadline: &dyn Fn(u32) -> Option<u64>, tick_us: u64) {
        for c in &mut self.rx {
            if let Some(d) = deadline(c.msg.id) {
                c.timer_ms = ms_of(d, tick_us);
            }
        }
    }

    pub fn tx(&self) -> &[Comm] {
        &self.tx
    }

    pub fn rx(&self) -> &[Comm] {
        &self.rx
    }

    /// The PDO an object describes: its communication parameters, whether they are a TPDO's,
    /// whether it is the mapping object, and the live object the mapping maps.
    fn which(&self, index: u16) -> Option<(&Comm, bool, bool, u16)> {
        let (list, tpdo, map, base, live) = match index {
            0x1400..=0x15FF => (&self.rx, false, false, RX_COMM, HEARD),
            0x1600..=0x17FF => (&self.rx, false, true, RX_MAP, HEARD),
            0x1800..=0x19FF => (&self.tx, true, false, TX_COMM, SENT),
            0x1A00..=0x1BFF => (&self.tx, true, true, TX_MAP, SENT),
            _ => return None,
        };
        let i = index - base;
        list.get(usize::from(i)).map(|c| (c, tpdo, map, live + i))
    }

    /// Object `index`, sub-index `sub`, if it is a PDO object.
    pub fn read(&self, index: u16, sub: u8) -> Option<Result<Value, Abort>> {
        let (c, tpdo, map, live) = self.which(index)?;
        if map {
            let n = count(c.msg, live);
            let v = match sub {
                0 => Some(u32::from(n)),
                s => nth(c.msg, live, s),
            };
            return Some(
                v.ok_or(Abort::NoSubIndex)
                    .and_then(|v| bytes(&v.to_le_bytes())),
            );
        }
        Some(match (sub, tpdo) {
            (0, true) => bytes(&[6]),
            (0, false) => bytes(&[5]),
            (1, _) => bytes(&(c.msg.id | NO_RTR).to_le_bytes()),
            (2, _) => bytes(&[c.trans]),
            (3, _) => bytes(&0u16.to_le_bytes()),
            (5, _) => bytes(&c.timer_ms.to_le_bytes()),
            (6, true) => bytes(&[c.start]),
            _ => Err(Abort::NoSubIndex),
        })
    }

    /// Object `index`, sub-index `sub`, written: the DBC fixes every PDO object.
    pub fn write(&self, index: u16, sub: u8) -> Option<Abort> {
        self.read(index, sub).map(|r| match r {
            Ok(_) => Abort::WriteOfReadOnly,
            Err(a) => a,
        })
    }
}

fn bytes(b: &[u8]) -> Result<Value, Abort> {
    Value::of(b).ok_or(Abort::LengthMismatch)
}

/// A mapping entry: the object's index, sub-index and length in bits.
fn entry(index: u16, sub: u8, bits: u32) -> u32 {
    u32::from(index) << 16 | u32::from(sub) << 8 | (bits & 0xFF)
}

/// Every mapping entry of `msg` whose signals live object `live` holds, in bit order: each
/// signal's, and dummies over the gaps (the widest dummy type that fits, then 1-bit booleans).
pub fn entries(msg: &MessageDef, live: u16, f: &mut dyn FnMut(u32)) {
    let mut at = 0u32;
    let end = u32::from(msg.dlc) * 8;
    let gap = |from: u32, to: u32, f: &mut dyn FnMut(u32)| {
        let mut left = to.saturating_sub(from);
        while left > 0 {
            let ty = match left {
                32.. => DataType::Unsigned32,
                16.. => DataType::Unsigned16,
                8.. => DataType::Unsigned8,
                _ => DataType::Boolean,
            };
            let bits = if ty == DataType::Boolean {
                1
            } else {
                ty.bytes() as u32 * 8
            };
            f(entry(ty.code(), 0, bits));
            left -= bits;
        }
    };
    // The signals by start bit, without a sorted copy (the SDO server does not allocate).
    let mut last: Option<u32> = None;
    while let Some((s, sig)) = msg
        .signals
        .iter()
        .enumerate()
        .filter(|(_, g)| last.is_none_or(|l| g.start > l))
        .min_by_key(|(_, g)| g.start)
    {
        gap(at, sig.start, f);
        f(entry(live, (s + 1) as u8, sig.len));
        at = at.max(sig.start + sig.len);
        last = Some(sig.start);
    }
    gap(at, end, f);
}

/// How many mapping entries `msg` has.
pub fn count(msg: &MessageDef, live: u16) -> u8 {
    let mut n = 0u8;
    entries(msg, live, &mut |_| n = n.saturating_add(1));
    n
}

/// Mapping entry `sub` (from 1).
fn nth(msg: &MessageDef, live: u16, sub: u8) -> Option<u32> {
    let mut i = 0u8;
    let mut got = None;
    entries(msg, live, &mut |e| {
        i = i.saturating_add(1);
        if i == sub {
            got = Some(e);
        }
    });
    got
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{MESSAGES, sig};

    fn u32_of(v: Value) -> u32 {
        let mut b = [0u8; 4];
        for (d, s) in b.iter_mut().zip(v.as_slice()) {
            *d = *s;
        }
        u32::from_le_bytes(b)
    }

    #[test]
    fn every_pdo_maps_its_frame_bit_for_bit_within_64_entries() {
        for m in MESSAGES
            .iter()
            .filter(|m| !super::super::cob::is_service(m.id))
        {
            let mut at = 0u32;
            let mut seen = 0usize;
            entries(m, SENT, &mut |e| {
                let (index, sub, bits) = ((e >> 16) as u16, ((e >> 8) & 0xFF) as u8, e & 0xFF);
                if index == SENT {
                    let s = &m.signals[usize::from(sub) - 1];
                    assert_eq!(
                        s.start, at,
                        "{} {}: in bit order, no overlap",
                        m.name, s.name
                    );
                    assert_eq!(s.len, bits);
                    seen += 1;
                } else {
                    assert!(index <= 0x0007 && sub == 0, "{}: a dummy entry", m.name);
                }
                at += bits;
            });
            assert_eq!(at, u32::from(m.dlc) * 8, "{}: the whole frame", m.name);
            assert_eq!(seen, m.signals.len(), "{}: every signal", m.name);
            assert!(count(m, SENT) <= 64, "{}", m.name);
        }
    }

    #[test]
    fn the_objects_read_as_the_dbc_and_the_tick_give_them() {
        let vm = MessageDef::by_id(sig::vehicle_motion::FIRST_ID).unwrap();
        let bc = MessageDef::by_id(sig::brake_command::FIRST_ID).unwrap();
        let own = Pdos::default()
            .with_tx([vm].into_iter(), 10_000, false)
            .with_rx([(bc, 3)].into_iter(), 10_000, false);
        let read = |i, s| own.read(i, s).unwrap().map(u32_of);
        assert_eq!(read(TX_COMM, 1), Ok(vm.id | NO_RTR));
        assert_eq!(read(TX_COMM, 2), Ok(254));
        assert_eq!(read(TX_COMM, 5), Ok(vm.cycle_ms));
        assert_eq!(read(TX_COMM, 4), Err(Abort::NoSubIndex));
        assert_eq!(read(RX_COMM, 1), Ok(bc.id | NO_RTR));
        assert_eq!(read(RX_COMM, 5), Ok(30), "3 ticks of 10 ms");
        assert_eq!(read(TX_MAP, 0), Ok(u32::from(count(vm, SENT))));
        assert_eq!(read(TX_MAP, 1), Ok(entry(SENT, 1, 8)), "E2E_CRC first");
        assert_eq!(read(RX_MAP, 1), Ok(entry(HEARD, 1, 8)));
        assert_eq!(read(TX_MAP, 65), Err(Abort::NoSubIndex));
        assert!(own.read(TX_COMM + 1, 0).is_none() && own.read(0x1000, 0).is_none());
        assert_eq!(own.write(TX_COMM, 2), Some(Abort::WriteOfReadOnly));
        let on_sync = Pdos::default().with_tx([vm].into_iter(), 10_000, true);
        let Cadence(n, phase) = Cadence::of(vm, 10_000);
        assert_eq!(on_sync.read(TX_COMM, 2).unwrap().map(u32_of), Ok(n as u32));
        assert_eq!(
            on_sync.read(TX_COMM, 6).unwrap().map(u32_of),
            Ok(phase as u32 + 1)
        );
        assert_eq!(on_sync.read(TX_COMM, 5).unwrap().map(u32_of), Ok(0));
    }
}
