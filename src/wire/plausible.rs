//! Plausibility by the DBC: what a frame of a message can hold at all, whatever its CRC says.
//!
//! An 8-bit CRC lets 1 in 256 random frames through, so the receiver asks more of a frame than
//! its CRC: the DBC's length, zero in every bit no signal uses, and every signal within the
//! DBC's range (a level code 9..15 or a state 5..7 is no message of ours). The fraction of
//! random payloads that pass is [`pass_fraction`]; the threat campaign's residual probability
//! is built on it.

use super::MessageDef;
use super::codec::{raw_in, to_phys, word};
use super::limits::mask;
use thiserror::Error;

#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum Implausible {
    #[error("{message}: {len} bytes, the DBC says {dlc}")]
    Length {
        message: &'static str,
        len: usize,
        dlc: u8,
    },
    #[error("{message}: bits no signal uses are set (mask {mask:#018x})")]
    Reserved { message: &'static str, mask: u64 },
    #[error("{message}.{signal} = {value}, outside the DBC's [{min}, {max}]")]
    Range {
        message: &'static str,
        signal: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
}

/// The bits of the data bytes that no signal of `msg` uses.
pub fn reserved_mask(msg: &MessageDef) -> u64 {
    super::limits::reserved(
        msg.data_len() as u32,
        msg.signals.iter().map(|s| (s.start, s.len)),
    )
}

/// Whether `payload` (a whole frame, or an authenticated one's data bytes) could be a frame
/// of `msg`.
pub fn check(msg: &MessageDef, payload: &[u8]) -> Result<(), Implausible> {
    if payload.len() != usize::from(msg.dlc) && payload.len() != msg.data_len() {
        return Err(Implausible::Length {
            message: msg.name,
            len: payload.len(),
            dlc: msg.dlc,
        });
    }
    let w = word(msg.data_of(payload));
    let set = w & msg.reserved;
    if set != 0 {
        return Err(Implausible::Reserved {
            message: msg.name,
            mask: set,
        });
    }
    let mut ranged = msg.ranged;
    while ranged != 0 {
        let i = ranged.trailing_zeros() as usize;
        ranged &= ranged - 1;
        let Some(s) = msg.signals.get(i) else { break };
        let raw = raw_in(w, s);
        if raw < s.raw_min || raw > s.raw_max {
            return Err(Implausible::Range {
                message: msg.name,
                signal: s.name,
                value: to_phys(s, raw),
                min: s.min,
                max: s.max,
            });
        }
    }
    Ok(())
}

/// The fraction of uniformly random payloads of the DBC's length that pass [`check`]
/// (the E2E CRC and counter aside: they are the receiver's own factors).
pub fn pass_fraction(msg: &MessageDef) -> f64 {
    let reserved = f64::from(reserved_mask(msg).count_ones());
    msg.signals
        .iter()
        .filter(|s| !matches!(s.name, "E2E_CRC" | "E2E_Counter"))
        .map(|s| {
            let raws = (0..=mask(s.len).min(1 << 20) as i64)
                .filter(|r| {
                    let raw = if s.signed && s.len < 64 && r & (1 << (s.len - 1)) != 0 {
                        r | !(mask(s.len) as i64)
                    } else {
                        *r
                    };
                    let v = to_phys(s, raw);
                    let slack = s.factor.abs() / 2.0;
                    v >= s.min - slack && v <= s.max + slack
                })
                .count();
            raws as f64 / (mask(s.len).min(1 << 20) + 1) as f64
        })
        .product::<f64>()
        * 0.5f64.powf(reserved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{e2e, sig};

    fn msg(name: &str) -> &'static MessageDef {
        MessageDef::by_name(name).unwrap()
    }

    /// Only the signals narrower than their field are compared: the verdict is every signal's.
    #[test]
    fn checking_the_ranged_signals_is_checking_them_all() {
        let mut rng = fastrand::Rng::with_seed(7);
        for m in crate::wire::MESSAGES {
            for _ in 0..2_000 {
                let mut p = [0u8; 8];
                rng.fill(&mut p);
                let p = p.get(..m.data_len()).unwrap();
                let w = word(p) & !m.reserved;
                let all = m.signals.iter().all(|s| {
                    let raw = raw_in(w, s);
                    raw >= s.raw_min && raw <= s.raw_max
                });
                let mut q = [0u8; 8];
                q.iter_mut().zip(w.to_le_bytes()).for_each(|(a, b)| *a = b);
                let q = q.get(..m.data_len()).unwrap();
                assert_eq!(check(m, q).is_ok(), all, "{}: {q:02x?}", m.name);
            }
        }
    }

    #[test]
    fn raw_bounds_are_the_float_range_test() {
        // The bounds come from build.rs; the test they replace is the DBC's physical range
        // with half an LSB of slack. Every raw of every signal up to 20 bits, and the ends of
        // wider ones.
        for m in crate::wire::MESSAGES {
            for s in m.signals {
                let slack = s.factor.abs() / 2.0;
                let float = |r: i64| {
                    let v = to_phys(s, r);
                    v >= s.min - slack && v <= s.max + slack
                };
                let (lo, hi) = if s.signed {
                    (-(1i64 << (s.len - 1)), (1i64 << (s.len - 1)) - 1)
                } else {
                    (0, mask(s.len).min(i64::MAX as u64) as i64)
                };
                let raws: Vec<i64> = if s.len <= 20 {
                    (lo..=hi).collect()
                } else {
                    [
                        lo,
                        lo + 1,
                        s.raw_min - 1,
                        s.raw_min,
                        s.raw_max,
                        s.raw_max + 1,
                        hi - 1,
                        hi,
                    ]
                    .into_iter()
                    .filter(|r| (lo..=hi).contains(r))
                    .collect()
                };
                for r in raws {
                    assert_eq!(
                        (s.raw_min..=s.raw_max).contains(&r),
                        float(r),
                        "{}.{} raw {r}",
                        m.name,
                        s.name
                    );
                }
            }
        }
    }

    #[test]
    fn the_generated_reserved_bits_are_the_signals_complement() {
        for m in crate::wire::MESSAGES {
            // Bit by bit: set where no signal's [start, start + len) covers it.
            let expected = (0..m.data_len() as u32 * 8)
                .filter(|b| {
                    !m.signals
                        .iter()
                        .any(|s| (s.start..s.start + s.len).contains(b))
                })
                .fold(0u64, |acc, b| acc | 1 << b);
            assert_eq!(m.reserved, expected, "{}", m.name);
            assert_eq!(reserved_mask(m), expected, "{}", m.name);
        }
    }

    #[test]
    fn reserved_bits_follow_the_dbc() {
        // BrakeCommand: 19 of its 4 data bytes' 32 bits used; bits 19..31 reserved.
        assert_eq!(reserved_mask(msg("BrakeCommand")), 0xFFF8_0000);
        // UnitBrakeCommand uses all 64.
        assert_eq!(reserved_mask(msg("UnitBrakeCommand_01")), 0);
        assert_eq!(reserved_mask(msg("VehicleMotion")).count_ones(), 3);
    }

    #[test]
    fn a_level_code_past_eb_or_a_reserved_bit_is_implausible() {
        let m = msg("BrakeCommand");
        let mut p = [0u8, 0x00, 0x00, 0x00];
        assert_eq!(check(m, &p), Ok(()));
        p[1] = 0x90; // Level 9
        assert!(matches!(
            check(m, &p),
            Err(Implausible::Range {
                signal: "Level",
                ..
            })
        ));
        p[1] = 0x80; // Level 8 = EB
        p[2] = 0x08; // bit 19
        assert!(matches!(check(m, &p), Err(Implausible::Reserved { .. })));
        assert!(matches!(
            check(m, &p[..2]),
            Err(Implausible::Length { len: 2, .. })
        ));
    }

    #[test]
    fn every_frame_the_node_makes_is_plausible() {
        let m = msg("BrakeCommand");
        for level in 0..=8 {
            let mut p = [0u8, (level << 4) as u8, 0x01 | (2 << 1), 0];
            e2e::protect(m.e2e_data_id.unwrap(), 3, &mut p);
            assert_eq!(check(m, &p), Ok(()), "level {level}");
        }
        assert_eq!(sig::brake_command::FIRST_ID, m.id);
    }

    #[test]
    fn the_pass_fraction_is_what_random_payloads_show() {
        let m = msg("BrakeCommand");
        // Level 9 of 16, Mode and EbLatched all valid, 13 reserved bits.
        let want = 9.0 / 16.0 / 8192.0;
        assert!((pass_fraction(m) - want).abs() < 1e-12);
        let mut state = 0x1234_5678_u32;
        let mut pass = 0;
        let n = 2_000_000;
        for _ in 0..n {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            let b = state.to_le_bytes();
            if check(m, &b[..4]).is_ok() {
                pass += 1;
            }
        }
        let measured = f64::from(pass) / f64::from(n);
        assert!((measured - want).abs() < want / 4.0, "{measured} vs {want}");
    }
}
