//! AUTOSAR E2E Profile 1 (variant 1A, both Data ID bytes in the CRC): CRC-8 poly 0x1D, init
//! 0x00, xor-out 0x00 over the Data ID (low byte, high byte) and the payload after the CRC byte;
//! the CRC in byte 0, a 4-bit alive counter 0..14 in the low nibble of byte 1.
//!
//! [`Receiver`] is the pure receiving state machine, one per message a node receives. It
//! classifies every frame and counts each class; it never reads a clock. Timeouts are judged by
//! the node (`node::watched`), which adds them to these counts.

use crc::{CRC_8_GSM_A, Crc};
use serde::Serialize;

/// Profile 1's CRC: `crc`'s CRC_8_GSM_A (check value 0x37). Not CRC_8_SAE_J1850, whose init and
/// xor-out are 0xFF.
pub const CRC8: Crc<u8> = Crc::<u8>::new(&CRC_8_GSM_A);
pub const COUNTER_MODULO: u8 = 15;

/// The CRC of a protected payload (byte 0 is the CRC itself and is skipped).
pub fn crc(data_id: u16, payload: &[u8]) -> u8 {
    let mut d = CRC8.digest();
    d.update(&data_id.to_le_bytes());
    d.update(payload.get(1..).unwrap_or(&[]));
    d.finalize()
}

/// Writes the counter and then the CRC into a payload of at least 2 bytes.
pub fn protect(data_id: u16, counter: u8, payload: &mut [u8]) {
    if let Some(b) = payload.get_mut(1) {
        *b = (*b & 0xF0) | (counter % COUNTER_MODULO);
    }
    let c = crc(data_id, payload);
    if let Some(b) = payload.get_mut(0) {
        *b = c;
    }
}

pub fn next_counter(counter: u8) -> u8 {
    (counter + 1) % COUNTER_MODULO
}

/// What a received frame was.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    Ok,
    /// The same counter again, or (authenticated) a freshness value not newer than the last:
    /// EN 50159 repetition.
    Repeated,
    /// Counter jumped: `lost` frames are missing (deletion), or the frame is old (resequencing).
    OutOfSequence {
        lost: u8,
    },
    /// CRC mismatch: corruption, or a frame protected under another Data ID (masquerade).
    CrcOrDataId,
    /// CRC right, content impossible by the DBC (length, reserved bits, a range): insertion.
    Implausible,
    /// The SecOC MAC fails: not sent by the key's holder (masquerade, insertion, corruption).
    Unauthentic,
    /// Authentic, but older than the freshness window allows (delay, a recording).
    Stale,
    /// No valid frame for the timeout (delay, deletion); judged and counted by the node.
    TimedOut,
}

impl Class {
    pub fn label(self) -> &'static str {
        match self {
            Class::Ok => "ok",
            Class::Repeated => "repeated",
            Class::OutOfSequence { .. } => "out_of_sequence",
            Class::CrcOrDataId => "crc_or_data_id",
            Class::Implausible => "implausible",
            Class::Unauthentic => "unauthentic",
            Class::Stale => "stale",
            Class::TimedOut => "timed_out",
        }
    }
}

/// Counts of each class.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    pub ok: u64,
    pub repeated: u64,
    pub out_of_sequence: u64,
    pub lost_frames: u64,
    pub crc_or_data_id: u64,
    pub implausible: u64,
    pub unauthentic: u64,
    pub stale: u64,
    pub timed_out: u64,
}

impl Counts {
    pub fn add(&mut self, c: Class) {
        match c {
            Class::Ok => self.ok += 1,
            Class::Repeated => self.repeated += 1,
            Class::OutOfSequence { lost } => {
                self.out_of_sequence += 1;
                self.lost_frames += u64::from(lost);
            }
            Class::CrcOrDataId => self.crc_or_data_id += 1,
            Class::Implausible => self.implausible += 1,
            Class::Unauthentic => self.unauthentic += 1,
            Class::Stale => self.stale += 1,
            Class::TimedOut => self.timed_out += 1,
        }
    }
    pub fn merge(&mut self, o: &Counts) {
        self.ok += o.ok;
        self.repeated += o.repeated;
        self.out_of_sequence += o.out_of_sequence;
        self.lost_frames += o.lost_frames;
        self.crc_or_data_id += o.crc_or_data_id;
        self.implausible += o.implausible;
        self.unauthentic += o.unauthentic;
        self.stale += o.stale;
        self.timed_out += o.timed_out;
    }

    pub fn rejected(&self) -> u64 {
        self.repeated
            + self.out_of_sequence
            + self.crc_or_data_id
            + self.implausible
            + self.unauthentic
            + self.stale
    }
}

/// The verdict on one frame: its class, and whether its data may be acted on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameVerdict {
    pub class: Class,
    pub accept: bool,
}

#[derive(Debug, Clone)]
pub struct Receiver {
    data_id: u16,
    /// Frames lost in a row that still let the next one through (AUTOSAR MaxDeltaCounter − 1).
    max_lost: u8,
    last: Option<u8>,
    counts: Counts,
}

impl Receiver {
    /// The receiver of one message; its timeout is the node's to judge (`node::Watched`).
    pub fn new(data_id: u16, max_lost: u8) -> Self {
        Self {
            data_id,
            max_lost,
            last: None,
            counts: Counts::default(),
        }
    }

    /// A receiver that only classifies and counts (a log's decoder), a counter gap of one
    /// frame still accepted, as the node's receivers do by default.
    pub fn classifier(data_id: u16) -> Self {
        Self::new(data_id, 1)
    }

    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Classifies one received payload.
    pub fn on_frame(&mut self, payload: &[u8]) -> FrameVerdict {
        let class = self.classify(payload);
        self.counts.add(class);
        let accept = match class {
            Class::Ok => true,
            Class::OutOfSequence { lost } => lost <= self.max_lost,
            _ => false,
        };
        FrameVerdict { class, accept }
    }

    fn classify(&mut self, payload: &[u8]) -> Class {
        let (Some(&got), Some(&b1)) = (payload.first(), payload.get(1)) else {
            return Class::CrcOrDataId;
        };
        let counter = b1 & 0x0F;
        if got != crc(self.data_id, payload) || counter >= COUNTER_MODULO {
            return Class::CrcOrDataId;
        }
        let Some(last) = self.last.replace(counter) else {
            return Class::Ok;
        };
        match (counter + COUNTER_MODULO - last) % COUNTER_MODULO {
            0 => Class::Repeated,
            1 => Class::Ok,
            d => Class::OutOfSequence { lost: d - 1 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bit-by-bit CRC-8 straight from the profile's parameters, independent of the crate.
    fn reference_crc(bytes: &[u8]) -> u8 {
        let mut c: u8 = 0x00;
        for b in bytes {
            c ^= b;
            for _ in 0..8 {
                c = if c & 0x80 != 0 {
                    (c << 1) ^ 0x1D
                } else {
                    c << 1
                };
            }
        }
        c
    }

    #[test]
    fn crc_matches_the_profile_check_value() {
        assert_eq!(CRC8.checksum(b"123456789"), 0x37);
        assert_eq!(reference_crc(b"123456789"), 0x37);
        // And it is not J1850's (0x4B).
        assert_ne!(CRC8.checksum(b"123456789"), 0x4B);
        let payload = [0u8, 0x03, 0x42, 0x17];
        assert_eq!(
            crc(0x1170, &payload),
            reference_crc(&[0x70, 0x11, 0x03, 0x42, 0x17])
        );
    }

    fn frame(id: u16, counter: u8) -> [u8; 4] {
        let mut p = [0u8, 0, 0x55, 0xAA];
        protect(id, counter, &mut p);
        p
    }

    #[test]
    fn classes_and_counter_wrap() {
        let mut r = Receiver::new(0x1100, 1);
        assert_eq!(r.on_frame(&frame(0x1100, 13)).class, Class::Ok);
        assert_eq!(r.on_frame(&frame(0x1100, 14)).class, Class::Ok);
        assert_eq!(
            r.on_frame(&frame(0x1100, 0)).class,
            Class::Ok,
            "14 → 0 wraps"
        );
        assert_eq!(r.on_frame(&frame(0x1100, 0)).class, Class::Repeated);
        let v = r.on_frame(&frame(0x1100, 2));
        assert_eq!(
            v,
            FrameVerdict {
                class: Class::OutOfSequence { lost: 1 },
                accept: true
            }
        );
        let v = r.on_frame(&frame(0x1100, 6));
        assert_eq!(
            v,
            FrameVerdict {
                class: Class::OutOfSequence { lost: 3 },
                accept: false
            }
        );
        let v = r.on_frame(&frame(0x1101, 7));
        assert_eq!(
            v,
            FrameVerdict {
                class: Class::CrcOrDataId,
                accept: false
            }
        );
        let c = r.counts();
        assert_eq!(
            (c.ok, c.repeated, c.out_of_sequence, c.crc_or_data_id),
            (3, 1, 2, 1)
        );
    }

    #[test]
    fn every_single_bit_flip_is_detected() {
        for len in 2..=8usize {
            let mut p = [0u8; 8];
            for (i, b) in p.iter_mut().enumerate() {
                *b = (i as u8).wrapping_mul(37).wrapping_add(11);
            }
            protect(0x1234, 5, &mut p[..len]);
            for bit in 0..len * 8 {
                let mut q = p;
                q[bit / 8] ^= 1 << (bit % 8);
                let mut r = Receiver::new(0x1234, 1);
                assert_eq!(
                    r.on_frame(&q[..len]).class,
                    Class::CrcOrDataId,
                    "len {len} bit {bit}"
                );
            }
        }
    }
}
