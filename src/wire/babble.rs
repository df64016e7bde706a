//! A babbling idiot: a node that sends seeded random data on one ID at a fixed rate (EN 50159's
//! insertion and masquerade, by a failed node rather than by an attacker). Pure: it gives the
//! frames and their times; the shell puts them on the bus.

use super::MessageDef;
use super::frame::Frame;
use thiserror::Error;

/// What `--babble` asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BabbleSpec {
    pub id: u32,
    /// Its DLC: the DBC's for a message of ours, 8 otherwise.
    pub dlc: u8,
    pub rate_hz: f64,
    pub from_s: f64,
}

#[derive(Debug, Clone, PartialEq, Error)]
#[error("--babble `{spec}`: {why}; expected MESSAGE[:RATE][@FROM], e.g. BrakeCommand:1000@2s")]
pub struct BabbleError {
    spec: String,
    why: String,
}

impl BabbleSpec {
    /// `MESSAGE[:RATE][@FROM[s]]`: a DBC message name or an 11-bit ID (`0x100`, `256`), frames
    /// a second (1 to 10 000, default 1 000), and the node time it starts at (default 0 s).
    pub fn parse(spec: &str) -> Result<Self, BabbleError> {
        let bad = |why: String| BabbleError {
            spec: spec.into(),
            why,
        };
        let (head, from) = spec.split_once('@').unwrap_or((spec, "0"));
        let (name, rate) = head.split_once(':').unwrap_or((head, "1000"));
        let from_s: f64 = from
            .strip_suffix('s')
            .unwrap_or(from)
            .parse()
            .map_err(|_| bad(format!("the start `{from}` is not a time in s")))?;
        if !(from_s.is_finite() && from_s >= 0.0) {
            return Err(bad(format!("the start {from_s} must be 0 s or later")));
        }
        let rate_hz: f64 = rate
            .parse()
            .map_err(|_| bad(format!("the rate `{rate}` is not a number")))?;
        if !(1.0..=10_000.0).contains(&rate_hz) {
            return Err(bad(format!(
                "the rate {rate_hz} must be 1 to 10000 frames/s"
            )));
        }
        let msg = MessageDef::by_name(name);
        let id = match msg {
            Some(m) => m.id,
            None => parse_id(name).ok_or_else(|| {
                bad(format!(
                    "`{name}` is neither a message of the DBC nor an 11-bit ID"
                ))
            })?,
        };
        let dlc = MessageDef::by_id(id).map_or(8, |m| m.dlc);
        Ok(Self {
            id,
            dlc,
            rate_hz,
            from_s,
        })
    }
}

fn parse_id(s: &str) -> Option<u32> {
    let id = match s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
        Some(h) => u32::from_str_radix(h, 16).ok()?,
        None => s.parse().ok()?,
    };
    (id <= 0x7FF).then_some(id)
}

/// The babbler's frames, in time order, forever.
#[derive(Debug, Clone)]
pub struct Babbler {
    spec: BabbleSpec,
    rng: fastrand::Rng,
    n: u64,
}

impl Babbler {
    pub fn new(spec: BabbleSpec, seed: u64) -> Self {
        Self {
            spec,
            rng: fastrand::Rng::with_seed(seed),
            n: 0,
        }
    }

    pub fn spec(&self) -> &BabbleSpec {
        &self.spec
    }

    /// The next frame and its node time, µs.
    pub fn next_frame(&mut self) -> (u64, Frame) {
        let t_s = self.spec.from_s + self.n as f64 / self.spec.rate_hz;
        self.n += 1;
        // Of its message's length and kind (an FD frame on an authenticated ID).
        let mut frame = Frame {
            id: self.spec.id,
            len: self.spec.dlc.min(64),
            fd: self.spec.dlc > 8,
            ..Frame::default()
        };
        let len = usize::from(frame.len);
        if let Some(d) = frame.data.get_mut(..len) {
            self.rng.fill(d);
        }
        ((t_s * 1e6).round() as u64, frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::sig;

    #[test]
    fn specs_are_parsed_or_refused_by_name() {
        let s = BabbleSpec::parse("BrakeCommand").unwrap();
        assert_eq!(
            (s.id, s.dlc, s.rate_hz, s.from_s),
            (sig::brake_command::FIRST_ID, 12, 1000.0, 0.0)
        );
        let s = BabbleSpec::parse("0x7AB:50@2.5s").unwrap();
        assert_eq!((s.id, s.dlc, s.rate_hz, s.from_s), (0x7AB, 8, 50.0, 2.5));
        for bad in [
            "NoSuch",
            "0x800",
            "BrakeCommand:0",
            "BrakeCommand:1e9",
            "BrakeCommand@-1",
            "BrakeCommand@nan",
            "BrakeCommand:x",
        ] {
            let e = BabbleSpec::parse(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("expected MESSAGE"), "{e}");
        }
    }

    #[test]
    fn a_seed_gives_the_same_frames_at_the_rate() {
        let spec = BabbleSpec::parse("VehicleMotion:1000@1").unwrap();
        let (mut a, mut b) = (Babbler::new(spec, 7), Babbler::new(spec, 7));
        let fa: Vec<_> = (0..100).map(|_| a.next_frame()).collect();
        let fb: Vec<_> = (0..100).map(|_| b.next_frame()).collect();
        assert_eq!(fa, fb);
        assert_eq!(fa[0].0, 1_000_000);
        assert_eq!(fa[99].0, 1_099_000);
        assert!(
            fa.iter().all(|(_, f)| f.len == 16 && f.fd),
            "VehicleMotion's FD length"
        );
        assert_ne!(fa[0].1, fa[1].1);
        let mut c = Babbler::new(spec, 8);
        assert_ne!(c.next_frame().1, fa[0].1);
    }
}
