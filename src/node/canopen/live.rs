//! A node's live values behind SDO: the signals of the PDOs it sent last, as sent. Object
//! 0x2000 + i is the node's i-th TPDO (its PDOs in ID order); sub-index 0 the number of its
//! signals, sub-index s the raw value of its s-th signal (the DBC's scaling turns it into the
//! physical value; the EDS names each). So an SDO upload and the PDO of the same tick agree to
//! the bit, and the DBC stays the one source of both.

use super::sdo::{Abort, Value};
use crate::wire::MessageDef;
use crate::wire::codec::get_raw;
use crate::wire::frame::Frame;

/// The first live object's index.
pub const FIRST: u16 = 0x2000;

/// The node's TPDOs and the last frame of each.
#[derive(Debug, Clone, Default)]
pub struct Live {
    pdos: Vec<(&'static MessageDef, Option<Frame>)>,
}

impl Live {
    /// The live values of a node that sends `pdos` (ID order).
    pub fn of(mut pdos: Vec<&'static MessageDef>) -> Self {
        pdos.sort_by_key(|m| m.id);
        Self {
            pdos: pdos.into_iter().map(|m| (m, None)).collect(),
        }
    }

    /// The objects, for the EDS: index, message.
    pub fn objects(&self) -> impl Iterator<Item = (u16, &'static MessageDef)> + '_ {
        (FIRST..).zip(self.pdos.iter().map(|(m, _)| *m))
    }

    /// A frame the node sent: the newest of its PDO.
    pub fn sent(&mut self, f: &Frame) {
        if let Some((_, last)) = self.pdos.iter_mut().find(|(m, _)| m.id == f.id) {
            *last = Some(*f);
        }
    }

    /// Object `index`, sub-index `sub`, if it is a live object.
    pub fn read(&self, index: u16, sub: u8) -> Option<Result<Value, Abort>> {
        let (msg, last) = self.pdos.get(usize::from(index.checked_sub(FIRST)?))?;
        let n = msg.signals.len();
        Some(match usize::from(sub) {
            0 => Value::of(&[n as u8]).ok_or(Abort::LengthMismatch),
            s if s <= n => {
                // Not sent yet: the value is not there (CiA 301: no data available).
                match (msg.signals.get(s - 1), last) {
                    (Some(sig), Some(f)) => {
                        // Its bits as sent: a signed signal's two's complement in its length.
                        let raw = (get_raw(f.payload(), sig) as u64 & sig.mask) as u32;
                        Value::of(&raw.to_le_bytes()).ok_or(Abort::LengthMismatch)
                    }
                    _ => Err(Abort::NoData),
                }
            }
            _ => Err(Abort::NoSubIndex),
        })
    }

    /// Object `index`, sub-index `sub`, written: a live object is read-only.
    pub fn write(&self, index: u16, sub: u8) -> Option<Abort> {
        let n = self
            .pdos
            .get(usize::from(index.checked_sub(FIRST)?))?
            .0
            .signals
            .len();
        Some(if usize::from(sub) <= n {
            Abort::WriteOfReadOnly
        } else {
            Abort::NoSubIndex
        })
    }

    /// Whether `index` is a live object (every one is read-only).
    pub fn has(&self, index: u16) -> bool {
        index
            .checked_sub(FIRST)
            .is_some_and(|i| usize::from(i) < self.pdos.len())
    }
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
        let mut live = Live::of(vec![ns, vm]);
        assert_eq!(live.objects().next(), Some((FIRST, vm)), "ID order");
        assert_eq!(live.read(FIRST, 1), Some(Err(Abort::NoData)));
        let mut v = [0.0; 8];
        v[sig::vehicle_motion::SPEED] = 87.65;
        let f = build(vm, &v, &mut TxCounters::default());
        live.sent(&f);
        let speed = (sig::vehicle_motion::SPEED + 1) as u8;
        let got = live.read(FIRST, speed).unwrap().unwrap();
        assert_eq!(got.as_slice(), 8765u32.to_le_bytes());
        assert_eq!(
            live.read(FIRST, 0).unwrap().unwrap().as_slice(),
            [vm.signals.len() as u8]
        );
        assert_eq!(live.read(FIRST, 9), Some(Err(Abort::NoSubIndex)));
        assert_eq!(live.read(FIRST + 2, 0), None);
        assert!(live.has(FIRST + 1) && !live.has(FIRST + 2));
    }
}
