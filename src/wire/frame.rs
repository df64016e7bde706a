//! A CAN data frame as the node moves it: an 11-bit ID and up to 8 bytes (classic) or 64 (CAN
//! FD), `Copy`, so a tick never allocates for its frames. It is an `embedded_can::Frame`, the bus
//! vocabulary.

use super::{MessageDef, codec, e2e};
use crate::model::curves::BrakeLevel;
use embedded_can::{Id, StandardId};

/// The most data a CAN FD frame carries.
pub const FD_MAX: usize = 64;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    pub id: u32,
    pub len: u8,
    /// A CAN FD frame (sent with bit-rate switching on a bus that has it).
    pub fd: bool,
    pub data: [u8; FD_MAX],
}

impl Default for Frame {
    fn default() -> Self {
        Self {
            id: 0,
            len: 0,
            fd: false,
            data: [0; FD_MAX],
        }
    }
}

/// Whether `len` is a length a CAN FD frame can have (its DLC codes 0-15).
pub fn fd_length(len: usize) -> bool {
    len <= 8 || matches!(len, 12 | 16 | 20 | 24 | 32 | 48 | 64)
}

/// An FD frame's DLC code of its length (ISO 11898-1: 9 is 12 bytes … 15 is 64).
pub fn fd_dlc(len: usize) -> u8 {
    match len {
        0..=8 => len as u8,
        9..=12 => 9,
        13..=16 => 10,
        17..=20 => 11,
        21..=24 => 12,
        25..=32 => 13,
        33..=48 => 14,
        _ => 15,
    }
}

/// The length of an FD frame's DLC code.
pub fn fd_len(dlc: usize) -> Option<usize> {
    [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]
        .get(dlc)
        .copied()
}

impl Frame {
    /// A classic frame of an 11-bit ID and up to 8 bytes; `None` otherwise.
    pub fn from_parts(id: u32, payload: &[u8]) -> Option<Self> {
        if payload.len() > 8 {
            return None;
        }
        Self::with(id, payload, false)
    }

    /// A CAN FD frame of an 11-bit ID and one of FD's lengths; `None` otherwise.
    pub fn fd(id: u32, payload: &[u8]) -> Option<Self> {
        if !fd_length(payload.len()) {
            return None;
        }
        Self::with(id, payload, true)
    }

    fn with(id: u32, payload: &[u8], fd: bool) -> Option<Self> {
        if id > u32::from(StandardId::MAX.as_raw()) {
            return None;
        }
        let mut data = [0u8; FD_MAX];
        data.get_mut(..payload.len())?.copy_from_slice(payload);
        Some(Self {
            id,
            len: payload.len() as u8,
            fd,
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

/// Every 11-bit ID.
const ID_SPACE: usize = 1 << 11;

/// The alive counter of every message a node sends, by ID.
#[derive(Debug, Clone)]
pub struct TxCounters([u8; ID_SPACE]);

impl Default for TxCounters {
    fn default() -> Self {
        Self([UNUSED; ID_SPACE])
    }
}

/// A counter never used: its message is not this sender's.
const UNUSED: u8 = 0xFF;

impl TxCounters {
    fn take(&mut self, id: u32) -> u8 {
        match self.0.get_mut(id as usize) {
            Some(c) => {
                let now = if *c == UNUSED { 0 } else { *c };
                *c = e2e::next_counter(now);
                now
            }
            None => 0,
        }
    }

    /// A sender that was late skips the counters of the frames it did not send (`skip(msg)`
    /// of them, a message it sends): the counter counts its cycles, so that a receiver can
    /// tell a sender back from a silence (its counter moved on) from a delayed stream (it did
    /// not).
    pub fn catch_up(&mut self, skip: impl Fn(&MessageDef) -> u64) {
        for m in super::MESSAGES {
            if let Some(c) = self.0.get_mut(m.id as usize)
                && *c != UNUSED
            {
                let n = (skip(m) % u64::from(e2e::COUNTER_MODULO)) as u8;
                *c = (*c + n) % e2e::COUNTER_MODULO;
            }
        }
    }
}

/// Encodes a message (clamping out-of-range values to the DBC's limits: a control output is
/// saturated, never wrapped) and applies its E2E protection with the next alive counter.
/// `values` holds every signal in DBC order; the E2E signals' entries are ignored. Too few
/// values give an empty frame, which every receiver rejects and its timeout turns into its
/// safe reaction: never a frame with values nobody computed.
pub fn build(msg: &MessageDef, values: &[f64], tx: &mut TxCounters) -> Frame {
    let mut buf = [0u8; 8];
    // A longer array (a role's fixed `[f64; 8]`) carries the message's signals first.
    let values = values.get(..msg.signals.len()).unwrap_or(values);
    let Ok(data) = codec::encode_saturating(msg, values, &mut buf) else {
        return Frame {
            id: msg.id,
            fd: msg.fd,
            ..Frame::default()
        };
    };
    if let (Some(id), Some(p)) = (msg.e2e_data_id, buf.get_mut(..data.min(8))) {
        e2e::protect(id, tx.take(msg.id), p);
    }
    // The SecOC trailer stays zero: the role's signer fills it as the frame leaves (`secoc`).
    let mut f = Frame {
        id: msg.id,
        len: msg.dlc,
        fd: msg.fd,
        data: [0; FD_MAX],
    };
    if let (Some(d), Some(b)) = (f.data.get_mut(..8), buf.get(..8)) {
        d.copy_from_slice(b);
    }
    f
}

/// Decodes every signal of a frame into a fixed array (DBC order).
pub fn values(msg: &MessageDef, f: &Frame) -> Option<[f64; 8]> {
    let mut v = [0.0; 8];
    codec::decode(msg, f.payload(), v.get_mut(..msg.signals.len())?).ok()?;
    Some(v)
}

/// The DBC's level value table (BrakeCommand.Level; DriverCommand.BrakeHandle has the same).
use super::sig::brake_command::Level;

/// A level as the DBC's value table codes it.
pub fn level_value(l: BrakeLevel) -> Level {
    match l {
        BrakeLevel::Release => Level::Rel,
        BrakeLevel::Emergency => Level::Eb,
        BrakeLevel::Service(n) => match Level::from_raw(i64::from(n)) {
            Some(v) if v != Level::Rel && v != Level::Eb => v,
            // No such service level: the safe reading.
            _ => Level::Eb,
        },
    }
}

/// The DBC's brake level code of a level.
pub fn level_code(l: BrakeLevel) -> f64 {
    level_value(l).phys()
}

/// The level of a DBC code; anything unknown is taken as EB, the safe reading.
pub fn level_from_code(c: f64) -> BrakeLevel {
    match Level::from_phys(c) {
        Some(Level::Rel) => BrakeLevel::Release,
        Some(Level::Eb) | None => BrakeLevel::Emergency,
        Some(v) => BrakeLevel::Service(v.raw()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::sig::brake_command as bc;

    #[test]
    fn every_level_round_trips_through_its_code() {
        for l in [BrakeLevel::Release, BrakeLevel::Emergency]
            .into_iter()
            .chain((1..=7).map(BrakeLevel::Service))
        {
            assert_eq!(level_from_code(level_code(l)), l);
            assert_eq!(level_value(l).name(), l.to_string());
        }
        assert_eq!(level_from_code(9.0), BrakeLevel::Emergency);
        assert_eq!(level_from_code(f64::NAN), BrakeLevel::Emergency);
    }

    #[test]
    fn built_frames_pass_the_receiver_and_count_up() {
        let m = MessageDef::by_id(bc::FIRST_ID).unwrap();
        let mut tx = TxCounters::default();
        let mut rx = e2e::Receiver::new(m.e2e_data_id.unwrap(), 1);
        for _ in 0..40 {
            let mut v = [0.0; bc::SIGNALS];
            v[bc::LEVEL] = 8.0;
            let f = build(m, &v, &mut tx);
            assert!(rx.on_frame(m.data_of(f.payload())).accept);
            assert_eq!(
                level_from_code(values(m, &f).unwrap()[bc::LEVEL]),
                BrakeLevel::Emergency
            );
        }
        assert_eq!(rx.counts().ok, 40);
    }

    #[test]
    fn too_few_values_give_a_frame_every_receiver_rejects() {
        let m = MessageDef::by_id(bc::FIRST_ID).unwrap();
        let mut tx = TxCounters::default();
        let f = build(m, &[8.0], &mut tx);
        assert_eq!(f.len, 0);
        let mut rx = e2e::Receiver::new(m.e2e_data_id.unwrap(), 1);
        assert!(!rx.on_frame(m.data_of(f.payload())).accept);
    }
}
