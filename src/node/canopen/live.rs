//! A node's live values behind SDO: the signals of the PDOs it sent last and heard last, as on
//! the wire. Object 0x2000 + i is the node's i-th TPDO, 0x2100 + i its i-th RPDO (each in ID
//! order); sub-index 0 the number of signals, sub-index s the raw value of the s-th signal of
//! the DBC's message, in the smallest CiA 301 type that holds it (a signed signal sign-extended;
//! the DBC's scaling, in the EDS's name, makes it physical). So an SDO upload and the PDO of
//! the same tick agree to the bit, and the PDO mapping objects (`pdo`) map these.

use super::od::DataType;
use super::sdo::{Abort, Value};
use crate::wire::frame::Frame;
use crate::wire::{MessageDef, SignalDef};

/// The first TPDO's live object.
pub const SENT: u16 = 0x2000;
/// The first RPDO's live object.
pub const HEARD: u16 = 0x2100;

/// PDOs and the last frame of each.
#[derive(Debug, Clone, Default)]
struct Table {
    pdos: Vec<(&'static MessageDef, Option<Frame>)>,
}

impl Table {
    fn of(mut pdos: Vec<&'static MessageDef>) -> Self {
        pdos.sort_by_key(|m| m.id);
        pdos.dedup_by_key(|m| m.id);
        Self {
            pdos: pdos.into_iter().map(|m| (m, None)).collect(),
        }
    }

    fn keep(&mut self, f: &Frame) {
        if let Some((_, last)) = self.pdos.iter_mut().find(|(m, _)| m.id == f.id) {
            *last = Some(*f);
        }
    }
}

/// The node's TPDOs and RPDOs, and the last frame of each.
#[derive(Debug, Clone, Default)]
pub struct Live {
    sent: Table,
    heard: Table,
}

impl Live {
    /// The live values of a node that sends `sent` and takes `heard`.
    pub fn of(sent: Vec<&'static MessageDef>, heard: Vec<&'static MessageDef>) -> Self {
        Self {
            sent: Table::of(sent),
            heard: Table::of(heard),
        }
    }

    /// The TPDOs' objects: index, message.
    pub fn sent_objects(&self) -> impl Iterator<Item = (u16, &'static MessageDef)> + '_ {
        (SENT..).zip(self.sent.pdos.iter().map(|(m, _)| *m))
    }

    /// The RPDOs' objects: index, message.
    pub fn heard_objects(&self) -> impl Iterator<Item = (u16, &'static MessageDef)> + '_ {
        (HEARD..).zip(self.heard.pdos.iter().map(|(m, _)| *m))
    }

    /// Every live object, for the EDS.
    pub fn objects(&self) -> impl Iterator<Item = (u16, &'static MessageDef)> + '_ {
        self.sent_objects().chain(self.heard_objects())
    }

    /// A PDO the node sent: the newest of it.
    pub fn sent(&mut self, f: &Frame) {
        self.sent.keep(f);
    }

    /// A PDO the node took: the newest of it.
    pub fn heard(&mut self, f: &Frame) {
        self.heard.keep(f);
    }

    fn entry(&self, index: u16) -> Option<&(&'static MessageDef, Option<Frame>)> {
        let (table, base) = if index >= HEARD {
            (&self.heard, HEARD)
        } else {
            (&self.sent, SENT)
        };
        table.pdos.get(usize::from(index.checked_sub(base)?))
    }

    /// Object `index`, sub-index `sub`, if it is a live object.
    pub fn read(&self, index: u16, sub: u8) -> Option<Result<Value, Abort>> {
        let (msg, last) = self.entry(index)?;
        let n = msg.signals.len();
        Some(match usize::from(sub) {
            0 => Value::of(&[n as u8]).ok_or(Abort::LengthMismatch),
            s if s <= n => match (msg.signals.get(s - 1), last) {
                (Some(sig), Some(f)) => value_of(sig, bits(f.payload(), sig)),
                // Not sent (or heard) yet: CiA 301's "no data available".
                _ => Err(Abort::NoData),
            },
            _ => Err(Abort::NoSubIndex),
        })
    }

    /// Object `index`, sub-index `sub`, written: a live object is read-only.
    pub fn write(&self, index: u16, sub: u8) -> Option<Abort> {
        let n = self.entry(index)?.0.signals.len();
        Some(if usize::from(sub) <= n {
            Abort::WriteOfReadOnly
        } else {
            Abort::NoSubIndex
        })
    }
}

/// The CiA 301 type a signal's live value has.
pub fn type_of(sig: &SignalDef) -> DataType {
    DataType::holding(sig.len, sig.signed)
}

/// A signal's raw bits in a payload of any length (a CAN FD frame's trailer lies past the
/// first 8 bytes); bits past the payload's end read as 0.
pub fn bits(payload: &[u8], sig: &SignalDef) -> u64 {
    let first = (sig.start / 8) as usize;
    let word = payload
        .iter()
        .skip(first)
        .take(9)
        .enumerate()
        .fold(0u128, |w, (i, b)| w | u128::from(*b) << (8 * i));
    ((word >> (sig.start % 8)) as u64) & sig.mask
}

/// The raw bits of `sig` as its live value: little-endian in its type's bytes, a signed
/// signal's sign extended.
fn value_of(sig: &SignalDef, raw: u64) -> Result<Value, Abort> {
    let negative = sig.signed && sig.len > 0 && sig.len < 64 && raw >> (sig.len - 1) & 1 == 1;
    let v = if negative { raw | !sig.mask } else { raw };
    let b = v.to_le_bytes();
    let n = type_of(sig).bytes();
    Value::of(b.get(..n).unwrap_or(&b)).ok_or(Abort::LengthMismatch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::frame::{TxCounters, build};
    use crate::wire::sig;

    #[test]
    fn a_live_object_reads_the_signal_of_the_last_pdo_as_sent() {
        let vm = MessageDef::by_id(sig::vehicle_motion::FIRST_ID).unwrap();
        let ns = MessageDef::by_id(sig::node_status::VEHICLE_ID).unwrap();
        let bc = MessageDef::by_id(sig::brake_command::FIRST_ID).unwrap();
        let mut live = Live::of(vec![ns, vm], vec![bc]);
        assert_eq!(live.sent_objects().next(), Some((SENT, vm)), "ID order");
        assert_eq!(live.heard_objects().next(), Some((HEARD, bc)));
        assert_eq!(live.read(SENT, 1), Some(Err(Abort::NoData)));
        let mut v = [0.0; 8];
        v[sig::vehicle_motion::SPEED] = 87.65;
        v[sig::vehicle_motion::DECELERATION] = -1.5;
        let f = build(vm, &v, &mut TxCounters::default());
        live.sent(&f);
        let sub = |i: usize| (i + 1) as u8;
        let got = live.read(SENT, sub(sig::vehicle_motion::SPEED)).unwrap();
        assert_eq!(got.unwrap().as_slice(), 8765u16.to_le_bytes(), "Unsigned16");
        let got = live.read(SENT, sub(sig::vehicle_motion::DECELERATION));
        assert_eq!(got.unwrap().unwrap().as_slice(), (-1500i16).to_le_bytes());
        assert_eq!(
            live.read(SENT, 0).unwrap().unwrap().as_slice(),
            [vm.signals.len() as u8]
        );
        assert_eq!(live.read(SENT, 9), Some(Err(Abort::NoSubIndex)));
        assert_eq!(live.read(SENT + 2, 0), None);
        assert_eq!(live.read(HEARD, 1), Some(Err(Abort::NoData)));
        assert_eq!(live.read(HEARD + 1, 0), None);
        assert_eq!(live.write(HEARD, 1), Some(Abort::WriteOfReadOnly));
    }

    #[test]
    fn bits_past_the_eighth_byte_are_read_from_the_frame() {
        let vm = MessageDef::by_id(sig::vehicle_motion::FIRST_ID).unwrap();
        // A signal where a 16-byte frame's MAC is (the trailer is no signal of the DBC's).
        let mac = SignalDef {
            start: 80,
            len: 48,
            mask: (1 << 48) - 1,
            ..vm.signals[0]
        };
        let mut p = [0u8; 16];
        p[10..16].copy_from_slice(&[1, 2, 3, 4, 5, 6]);
        assert_eq!(bits(&p, &mac), 0x0605_0403_0201);
        assert_eq!(bits(&p[..12], &mac), 0x0201, "past the payload: 0");
        assert_eq!(type_of(&mac), DataType::Unsigned48);
    }
}
