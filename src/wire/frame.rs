//! A classic CAN data frame as the node moves it: an 11-bit ID and up to 8 bytes, `Copy`, so a
//! tick never allocates for its frames. It is an `embedded_can::Frame`, the bus vocabulary.

use super::{MessageDef, codec, e2e};
use crate::model::curves::BrakeLevel;
use embedded_can::{Id, StandardId};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Frame {
    pub id: u32,
    pub len: u8,
    pub data: [u8; 8],
}

impl Frame {
    /// A frame of an 11-bit ID and up to 8 bytes; `None` otherwise.
    pub fn from_parts(id: u32, payload: &[u8]) -> Option<Self> {
        if id > 0x7FF || payload.len() > 8 {
            return None;
        }
        let mut data = [0u8; 8];
        data.get_mut(..payload.len())?.copy_from_slice(payload);
        Some(Self {
            id,
            len: payload.len() as u8,
            data,
        })
    }

    pub fn payload(&self) -> &[u8] {
        self.data.get(..usize::from(self.len)).unwrap_or(&[])
    }
}

impl embedded_can::Frame for Frame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        match id.into() {
            Id::Standard(s) => Frame::from_parts(u32::from(s.as_raw()), data),
            Id::Extended(_) => None,
        }
    }
    fn new_remote(_id: impl Into<Id>, _dlc: usize) -> Option<Self> {
        None
    }
    fn is_extended(&self) -> bool {
        false
    }
    fn is_remote_frame(&self) -> bool {
        false
    }
    fn id(&self) -> Id {
        StandardId::new(self.id as u16).map_or(Id::Standard(StandardId::ZERO), Id::Standard)
    }
    fn dlc(&self) -> usize {
        usize::from(self.len)
    }
    fn data(&self) -> &[u8] {
        self.payload()
    }
}

/// The alive counter of every message a node sends, by ID.
#[derive(Debug, Clone)]
pub struct TxCounters([u8; 0x800]);

impl Default for TxCounters {
    fn default() -> Self {
        Self([0; 0x800])
    }
}

impl TxCounters {
    fn take(&mut self, id: u32) -> u8 {
        match self.0.get_mut(id as usize) {
            Some(c) => {
                let now = *c;
                *c = e2e::next_counter(now);
                now
            }
            None => 0,
        }
    }
}

/// Encodes a message (clamping out-of-range values to the DBC's limits: a control output is
/// saturated, never wrapped) and applies its E2E protection with the next alive counter.
/// `values` holds every signal in DBC order; the E2E signals' entries are ignored.
pub fn build(msg: &MessageDef, values: &[f64], tx: &mut TxCounters) -> Frame {
    let mut buf = [0u8; 8];
    let dlc = codec::encode_saturating(msg, values, &mut buf).unwrap_or(0);
    let len = dlc.min(8);
    if let (Some(id), Some(p)) = (msg.e2e_data_id, buf.get_mut(..len)) {
        e2e::protect(id, tx.take(msg.id), p);
    }
    Frame {
        id: msg.id,
        len: len as u8,
        data: buf,
    }
}

/// Decodes every signal of a frame into a fixed array (DBC order).
pub fn values(msg: &MessageDef, f: &Frame) -> Option<[f64; 8]> {
    let mut v = [0.0; 8];
    codec::decode(msg, f.payload(), v.get_mut(..msg.signals.len())?).ok()?;
    Some(v)
}

/// The DBC's brake level code: REL 0, nN n, EB 8.
pub fn level_code(l: BrakeLevel) -> f64 {
    match l {
        BrakeLevel::Release => 0.0,
        BrakeLevel::Service(n) => f64::from(n),
        BrakeLevel::Emergency => 8.0,
    }
}

/// The level for a DBC code; anything unknown is taken as EB, the safe reading.
pub fn level_from_code(c: f64) -> BrakeLevel {
    match c.round() as i64 {
        0 => BrakeLevel::Release,
        n @ 1..=7 => BrakeLevel::Service(n as u8),
        _ => BrakeLevel::Emergency,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::sig::brake_command as bc;

    #[test]
    fn built_frames_pass_the_receiver_and_count_up() {
        let m = MessageDef::by_id(bc::FIRST_ID).unwrap();
        let mut tx = TxCounters::default();
        let mut rx = e2e::Receiver::new(m.e2e_data_id.unwrap(), 1, 3);
        for _ in 0..40 {
            let mut v = [0.0; bc::SIGNALS];
            v[bc::LEVEL] = 8.0;
            let f = build(m, &v, &mut tx);
            assert!(rx.on_frame(f.payload()).accept);
            assert_eq!(
                level_from_code(values(m, &f).unwrap()[bc::LEVEL]),
                BrakeLevel::Emergency
            );
        }
        assert_eq!(rx.counts().ok, 40);
    }
}
