//! Packs physical values into frames and back, through the DBC's signal tables only.
//!
//! Physical → raw rounds to the nearest raw value (cantools does the same; dbc-codegen's float
//! setters truncate). A value outside the DBC's [min, max] is an error from [`encode`], and is
//! clamped by [`encode_saturating`]; it never wraps into the neighbouring bits.

use super::{MessageDef, SignalDef};
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum CodecError {
    #[error("{message}.{signal} = {value}: outside the DBC range [{min}, {max}] {unit}")]
    OutOfRange {
        message: &'static str,
        signal: &'static str,
        value: f64,
        min: f64,
        max: f64,
        unit: &'static str,
    },
    #[error("{message}: {given} values given for {expected} signals")]
    Arity {
        message: &'static str,
        given: usize,
        expected: usize,
    },
    #[error("{message}: payload of {len} bytes, the DBC says {dlc}")]
    Length {
        message: &'static str,
        len: usize,
        dlc: u8,
    },
}

/// The raw integer for a physical value: round to nearest, clamped to the signal's bits.
pub fn to_raw(sig: &SignalDef, phys: f64) -> i64 {
    super::limits::to_raw(sig.len, sig.signed, sig.factor, sig.offset, phys)
}

pub fn to_phys(sig: &SignalDef, raw: i64) -> f64 {
    raw as f64 * sig.factor + sig.offset
}

fn put(data: &mut u64, sig: &SignalDef, raw: i64) {
    let m = sig.mask;
    *data &= !(m << sig.start);
    *data |= ((raw as u64) & m) << sig.start;
}

/// A payload (up to 8 bytes) as the little-endian word its signals' start bits count in.
pub(crate) fn word(payload: &[u8]) -> u64 {
    // An 8-byte payload is one load; a shorter one is shifted in byte by byte (a copy into a
    // buffer was a memcpy call on every frame).
    if let Ok(b) = <[u8; 8]>::try_from(payload) {
        return u64::from_le_bytes(b);
    }
    payload
        .iter()
        .take(8)
        .enumerate()
        .fold(0, |w, (i, b)| w | u64::from(*b) << (8 * i))
}

/// The raw value of a signal in a payload (up to 8 bytes).
pub fn get_raw(payload: &[u8], sig: &SignalDef) -> i64 {
    raw_in(word(payload), sig)
}

/// The raw value of a signal in a payload's [`word`]: a frame's signals are read from one.
pub(crate) fn raw_in(word: u64, sig: &SignalDef) -> i64 {
    let v = (word >> sig.start) & sig.mask;
    if sig.signed && sig.len < 64 && v & (1u64 << (sig.len - 1)) != 0 {
        (v | !sig.mask) as i64
    } else {
        v as i64
    }
}

/// A signal's physical value in a payload's [`word`]: what [`decode`] gives it.
pub(crate) fn phys_in(word: u64, sig: &SignalDef) -> f64 {
    to_phys(sig, raw_in(word, sig))
}

/// Writes a raw value into a payload in place (used for the E2E counter and CRC).
pub fn set_raw(payload: &mut [u8], sig: &SignalDef, raw: i64) {
    let mut buf = [0u8; 8];
    for (b, p) in buf.iter_mut().zip(payload.iter()) {
        *b = *p;
    }
    let mut v = u64::from_le_bytes(buf);
    put(&mut v, sig, raw);
    for (p, b) in payload.iter_mut().zip(v.to_le_bytes()) {
        *p = b;
    }
}

fn pack(
    msg: &MessageDef,
    values: &[f64],
    out: &mut [u8; 8],
    saturate: bool,
) -> Result<usize, CodecError> {
    if values.len() != msg.signals.len() {
        return Err(CodecError::Arity {
            message: msg.name,
            given: values.len(),
            expected: msg.signals.len(),
        });
    }
    let mut v = 0u64;
    for (sig, &x) in msg.signals.iter().zip(values) {
        // Half an LSB of slack: a value that rounds onto the limit is in range.
        let slack = sig.factor.abs() / 2.0;
        let x = if saturate {
            if x.is_nan() {
                sig.min
            } else {
                x.clamp(sig.min, sig.max)
            }
        } else if !(x >= sig.min - slack && x <= sig.max + slack) {
            return Err(CodecError::OutOfRange {
                message: msg.name,
                signal: sig.name,
                value: x,
                min: sig.min,
                max: sig.max,
                unit: sig.unit,
            });
        } else {
            x
        };
        // `to_raw` then the encoder's clamp, in one: [enc_min, enc_max] lies within the bits'
        // range that `to_raw` clamps to, so clamping to it alone gives the same raw (and a NaN,
        // which never gets here, would cast to 0 as `to_raw` gives it).
        let raw = super::limits::round((x - sig.offset) / sig.factor) as i64;
        put(&mut v, sig, raw.clamp(sig.enc_min, sig.enc_max));
    }
    *out = v.to_le_bytes();
    Ok(msg.data_len())
}

/// Encodes one physical value per signal, in the DBC's signal order. Returns the data bytes
/// written: the DLC, or for an authenticated message the bytes before its SecOC trailer.
pub fn encode(msg: &MessageDef, values: &[f64], out: &mut [u8; 8]) -> Result<usize, CodecError> {
    pack(msg, values, out, false)
}

/// Like [`encode`], but a value outside [min, max] is clamped to the nearer limit.
pub fn encode_saturating(
    msg: &MessageDef,
    values: &[f64],
    out: &mut [u8; 8],
) -> Result<usize, CodecError> {
    pack(msg, values, out, true)
}

/// Decodes every signal into `values` (DBC order). The payload is a whole frame of the DBC's
/// length, or its data bytes (an authenticated message's, without the trailer).
pub fn decode(msg: &MessageDef, payload: &[u8], values: &mut [f64]) -> Result<(), CodecError> {
    if payload.len() != usize::from(msg.dlc) && payload.len() != msg.data_len() {
        return Err(CodecError::Length {
            message: msg.name,
            len: payload.len(),
            dlc: msg.dlc,
        });
    }
    if values.len() != msg.signals.len() {
        return Err(CodecError::Arity {
            message: msg.name,
            given: values.len(),
            expected: msg.signals.len(),
        });
    }
    let w = word(payload);
    for (sig, v) in msg.signals.iter().zip(values.iter_mut()) {
        *v = phys_in(w, sig);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_word_is_the_payload_zero_padded_and_a_mask_is_the_signals_bits() {
        let bytes: Vec<u8> = (1..=9u8).map(|b| b.wrapping_mul(37)).collect();
        for n in 0..=bytes.len() {
            let mut buf = [0u8; 8];
            for (b, p) in buf.iter_mut().zip(&bytes[..n]) {
                *b = *p;
            }
            assert_eq!(word(&bytes[..n]), u64::from_le_bytes(buf), "{n} bytes");
        }
        for sig in crate::wire::MESSAGES.iter().flat_map(|m| m.signals) {
            let want = (0..sig.len).fold(0u64, |m, i| m | 1 << i);
            assert_eq!(sig.mask, want, "{}", sig.name);
        }
    }

    fn vm() -> &'static MessageDef {
        MessageDef::by_name("VehicleMotion").unwrap()
    }

    #[test]
    fn the_encoders_clamp_is_min_and_max_rounded() {
        for m in crate::wire::MESSAGES {
            for s in m.signals {
                assert_eq!((s.enc_min, s.enc_max), (to_raw(s, s.min), to_raw(s, s.max)));
            }
        }
    }

    #[test]
    fn the_codecs_round_is_f64_round_to_the_bit() {
        use crate::wire::limits::round;
        let halves = (-40..=40).map(|i| f64::from(i) + 0.5);
        let edges = [
            0.49999999999999994,
            -0.49999999999999994,
            4_503_599_627_370_495.5,
            4_503_599_627_370_497.0,
            -4_503_599_627_370_495.5,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
        ];
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let random = std::iter::repeat_with(move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            f64::from_bits(state)
        });
        for x in halves.chain(edges).chain(random.take(200_000)) {
            let (a, b) = (round(x), x.round());
            assert!(
                a == b || (a.is_nan() && b.is_nan()),
                "{x:e}: {a:e} against {b:e}"
            );
        }
        assert!(round(f64::NAN).is_nan());
        assert_eq!(round(f64::NEG_INFINITY), f64::NEG_INFINITY);
    }

    #[test]
    fn rounds_to_nearest_not_down() {
        let s = vm().signal("Speed").unwrap();
        assert_eq!(to_raw(s, 123.456), 12346);
        assert_eq!(to_raw(s, 0.0049), 0);
        assert_eq!(to_raw(s, 0.005000001), 1);
    }

    #[test]
    fn signed_round_trip_and_cantools_bytes() {
        let mut out = [0u8; 8];
        // The same values cantools 45.1 encodes to 0091034306000c0e.
        let dlc = encode(vm(), &[0.0, 1.0, 123.45, 10.0, -0.5, 0.0], &mut out).unwrap();
        assert_eq!(dlc, 8);
        assert_eq!(out, [0x00, 0x91, 0x03, 0x43, 0x06, 0x00, 0x0c, 0x0e]);
        let mut back = [0.0; 6];
        decode(vm(), &out, &mut back).unwrap();
        assert!((back[2] - 123.45).abs() < 1e-9 && (back[4] + 0.5).abs() < 1e-12);
    }

    #[test]
    fn out_of_range_is_an_error_or_saturates_never_wraps() {
        let mut out = [0u8; 8];
        let e = encode(vm(), &[0.0, 0.0, 700.0, 0.0, 0.0, 0.0], &mut out).unwrap_err();
        assert!(e.to_string().contains("VehicleMotion.Speed = 700"), "{e}");
        encode_saturating(vm(), &[0.0, 0.0, 700.0, 0.0, 9.0, 0.0], &mut out).unwrap();
        let mut back = [0.0; 6];
        decode(vm(), &out[..8], &mut back).unwrap();
        assert!((back[2] - 655.35).abs() < 1e-9);
        assert!((back[4] - 2.047).abs() < 1e-12);
        assert_eq!(back[3], 0.0, "a saturated neighbour leaves Distance alone");
    }
}
