//! Authentication on the wire, AUTOSAR SecOC-style: every frame a node sends carries, in its
//! last 8 bytes, the low 16 bits of its freshness value and a 48-bit truncated AES-128-CMAC
//! (RustCrypto's `aes` and `cmac`) over its CAN ID, the full freshness value and its data
//! bytes, under the sender's key for the run's session.
//!
//! **One AES block a frame.** The session is in the key, not in every MAC: each sender's
//! session key is AES-CMAC(its key, "emu-brake session" ‖ session), made once at start-up. A
//! frame's MAC is then over one 16-byte block: the ID (2 bytes), the freshness value (6: 48
//! bits, 89 years of 10 ms ticks from 1970) and the data bytes (up to 8, zero-padded), which
//! CMAC takes with one encryption.
//!
//! **Why.** E2E's CRC and counter catch faults, not an adversary: a copy of a frame passes them
//! all. A MAC under the sender's key makes a frame nobody with the key sent fail; the
//! freshness value makes a frame that *was* sent fail when it comes again.
//!
//! **Freshness.** Tick k of a run has the freshness value `base + k` within the run's
//! `session`. On the real clock the base is the tick grid's index of the run's epoch (the
//! epoch is aligned to it) and the session 0, so processes on one clock agree without talking;
//! a recording from before carries older values. On the virtual clock, where every run starts
//! at 0 and outruns the wall, the session is drawn at start-up. A receiver takes the full value
//! as the latest one at or before its reference (the frame's stamp) with the frame's low 16
//! bits, and refuses it more than `window` ticks old: a copy delayed past the window fails,
//! and one within it is refused by the receiver's monotonic rule (`receiver`).

use super::MessageDef;
use super::frame::Frame;
use aes::Aes128;
use cmac::{Cmac, Mac};
use std::fmt;

/// The freshness value's bytes on the wire (its low 16 bits).
pub const FRESHNESS_BYTES: usize = 2;
/// The MAC's bytes on the wire (AES-CMAC's 16, truncated).
pub const MAC_BYTES: usize = 6;
const FRESHNESS_MASK: u64 = (1 << (8 * FRESHNESS_BYTES)) - 1;

/// A 128-bit AES key. Its `Debug` shows nothing of it.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Key(pub [u8; 16]);

impl fmt::Debug for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Key(..)")
    }
}

/// A run's freshness: tick k's full value is `base + k`, within `session`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Freshness {
    pub session: u64,
    pub base: u64,
}

impl Freshness {
    /// The full freshness value of node tick `k`.
    pub fn at(&self, k: u64) -> u64 {
        self.base.wrapping_add(k)
    }
}

/// Why a frame's authentication failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AuthError {
    /// Not the message's length and kind, or a message without a trailer.
    NoTrailer,
    /// The MAC does not verify: not sent by the key's holder, or corrupted.
    Mac,
    /// Authentic, but its freshness value is more than the window older than its stamp.
    Stale,
}

/// One sender's key, ready to sign and verify (the key schedule is expanded once).
#[derive(Clone)]
pub struct Authenticator {
    mac: Cmac<Aes128>,
}

impl fmt::Debug for Authenticator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Authenticator(..)")
    }
}

impl Authenticator {
    /// The sender's key for `session`.
    pub fn new(key: &Key, session: u64) -> Self {
        let mut k = Cmac::<Aes128>::new(&key.0.into());
        k.update(b"emu-brake session");
        k.update(&session.to_le_bytes());
        let session_key: [u8; 16] = k.finalize().into_bytes().into();
        Self {
            mac: Cmac::<Aes128>::new(&session_key.into()),
        }
    }

    /// The full MAC of a frame of `msg` with freshness `fv` (the MAC is reset for the next:
    /// no copy of the key schedule a frame).
    fn tag(&mut self, msg: &MessageDef, fv: u64, data: &[u8]) -> [u8; 16] {
        let mut block = [0u8; 16];
        let id = (msg.id as u16).to_le_bytes();
        let fv = fv.to_le_bytes();
        for (b, v) in block.iter_mut().zip(id.iter().chain(&fv[..6]).chain(data)) {
            *b = *v;
        }
        self.mac.update(&block);
        // A message of more data than the block holds (none of the node's) is MACed whole.
        if let Some(rest) = data.get(8..) {
            self.mac.update(rest);
        }
        self.mac.finalize_reset().into_bytes().into()
    }

    /// Fills the SecOC trailer of a frame of `msg` sent at node tick `k`. A message without
    /// a trailer (the desk's) or a frame not of its length is left as it is.
    pub fn sign(&mut self, msg: &MessageDef, fresh: Freshness, k: u64, f: &mut Frame) {
        let (Some(at), true) = (msg.secoc, msg.fits(f)) else {
            return;
        };
        let at = usize::from(at);
        let fv = fresh.at(k);
        let tag = self.tag(msg, fv, msg.data_of(f.payload()));
        let fv_bytes = fv.to_le_bytes();
        let trailer = fv_bytes
            .iter()
            .take(FRESHNESS_BYTES)
            .chain(tag.iter().take(MAC_BYTES));
        for (b, v) in f.data.iter_mut().skip(at).zip(trailer) {
            *b = *v;
        }
    }

    /// Verifies a frame of `msg` stamped at node tick `stamp`: the full freshness value its
    /// sender signed it with, if it is authentic and at most `window` ticks older than the
    /// stamp.
    pub fn verify(
        &mut self,
        msg: &MessageDef,
        fresh: Freshness,
        stamp: u64,
        window: u64,
        f: &Frame,
    ) -> Result<u64, AuthError> {
        let (Some(at), true) = (msg.secoc, msg.fits(f)) else {
            return Err(AuthError::NoTrailer);
        };
        let p = f.payload();
        let at = usize::from(at);
        let (Some(fv), Some(tag)) = (
            p.get(at..at + FRESHNESS_BYTES),
            p.get(at + FRESHNESS_BYTES..),
        ) else {
            return Err(AuthError::NoTrailer);
        };
        let low = u64::from(u16::from_le_bytes([fv[0], fv[1]]));
        let reference = fresh.at(stamp);
        // The latest value at or before the reference with these low bits.
        let back = reference.wrapping_sub(low) & FRESHNESS_MASK;
        let full = reference.wrapping_sub(back);
        let want = self.tag(msg, full, msg.data_of(p));
        // Every byte compared, whichever differs: no early exit to time.
        let diff = want.iter().zip(tag).fold(0u8, |d, (a, b)| d | (a ^ b));
        if diff != 0 || tag.len() != MAC_BYTES {
            return Err(AuthError::Mac);
        }
        if back > window {
            return Err(AuthError::Stale);
        }
        Ok(full)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::frame::{TxCounters, build};
    use crate::wire::sig::brake_command as bc;

    fn signed(k: u64, fresh: Freshness, a: &mut Authenticator) -> (&'static MessageDef, Frame) {
        let m = MessageDef::by_id(bc::FIRST_ID).unwrap();
        let mut v = [0.0; bc::SIGNALS];
        v[bc::LEVEL] = 7.0;
        let mut f = build(m, &v, &mut TxCounters::default());
        a.sign(m, fresh, k, &mut f);
        (m, f)
    }

    /// RFC 4493's example 2: AES-128-CMAC of a 16-byte message, so the crate is the standard.
    #[test]
    fn the_mac_is_rfc_4493s_aes_cmac() {
        let key = [
            0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6, 0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf,
            0x4f, 0x3c,
        ];
        let msg = [
            0x6b, 0xc1, 0xbe, 0xe2, 0x2e, 0x40, 0x9f, 0x96, 0xe9, 0x3d, 0x7e, 0x11, 0x73, 0x93,
            0x17, 0x2a,
        ];
        let mut m = Cmac::<Aes128>::new(&key.into());
        m.update(&msg);
        // 070a16b4 6b4d4144 f79bdd9d d04a287c
        let want = [
            0x07, 0x0a, 0x16, 0xb4, 0x6b, 0x4d, 0x41, 0x44, 0xf7, 0x9b, 0xdd, 0x9d, 0xd0, 0x4a,
            0x28, 0x7c,
        ];
        assert_eq!(m.finalize().into_bytes().as_slice(), want);
    }

    #[test]
    fn a_signed_frame_verifies_at_its_tick_and_within_the_window_only() {
        let fresh = Freshness {
            session: 42,
            base: 1_000_000,
        };
        let mut a = Authenticator::new(&Key([7; 16]), fresh.session);
        let (m, f) = signed(70_000, fresh, &mut a);
        assert_eq!(a.verify(m, fresh, 70_000, 0, &f), Ok(fresh.at(70_000)));
        assert_eq!(a.verify(m, fresh, 70_002, 2, &f), Ok(fresh.at(70_000)));
        assert_eq!(a.verify(m, fresh, 70_001, 0, &f), Err(AuthError::Stale));
        // Before its tick, the low bits point 65 536 ticks back: that value was never signed.
        assert_eq!(a.verify(m, fresh, 69_999, 0, &f), Err(AuthError::Mac));
    }

    #[test]
    fn another_key_session_or_bit_fails() {
        let fresh = Freshness {
            session: 42,
            base: 0,
        };
        let mut a = Authenticator::new(&Key([7; 16]), fresh.session);
        let (m, f) = signed(10, fresh, &mut a);
        let mut other = Authenticator::new(&Key([8; 16]), fresh.session);
        assert_eq!(other.verify(m, fresh, 10, 0, &f), Err(AuthError::Mac));
        let mut another_run = Authenticator::new(&Key([7; 16]), 43);
        assert_eq!(another_run.verify(m, fresh, 10, 0, &f), Err(AuthError::Mac));
        for bit in 0..usize::from(m.dlc) * 8 {
            let mut g = f;
            g.data[bit / 8] ^= 1 << (bit % 8);
            assert!(a.verify(m, fresh, 10, 0, &g).is_err(), "bit {bit}");
        }
        let desk = MessageDef::by_name("DriverCommand").unwrap();
        assert_eq!(desk.secoc, None, "the desk's frame is classic, E2E only");
    }
}
