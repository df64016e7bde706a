//! Two captures compared signal by signal, as the DBC decodes them: what a brake engineer asks
//! after changing a parameter (which signals moved, where, and by how much).
//!
//! Frames are paired by ID (a message instance) in time order: a frame of A and one of B within
//! the time tolerance of each other are the same sample; a frame with no partner is a frame only
//! in A or only in B. Times count from each capture's first frame, so that a capture on the
//! real clock compares with one on the virtual clock. The E2E CRC and counter are not compared:
//! they differ between any two runs that send the same values at another moment.

use crate::wire::frame::Frame;
use crate::wire::{MessageDef, SignalDef, codec};
use serde::Serialize;
use std::collections::BTreeMap;

/// A frame of a capture: µs since the capture's first frame.
pub type Sample = (u64, Frame);

#[derive(Debug, Clone)]
pub struct DiffOptions {
    /// (pattern, tolerance): a pattern is `Message.Signal`, `Family.Signal` (every instance),
    /// `Signal` (in any message) or `*`. The first that matches wins; otherwise 0.
    pub tolerances: Vec<(String, f64)>,
    pub time_tolerance_us: u64,
    pub from_us: u64,
    pub to_us: u64,
}

/// One signal of one message instance, over the paired frames.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalDiff {
    pub signal: String,
    pub tolerance: f64,
    pub compared: u64,
    pub out_of_tolerance: u64,
    /// The first sample out of tolerance: (t s, A, B).
    pub first: Option<(f64, f64, f64)>,
    /// The largest difference, and when.
    pub max_diff: f64,
    pub max_at_s: f64,
}

/// A message instance's frames with no partner.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unpaired {
    pub message: String,
    pub only_in_a: u64,
    pub only_in_b: u64,
    /// The first frame with no partner, s.
    pub first_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiffReport {
    pub frames_a: u64,
    pub frames_b: u64,
    /// Signals that differ, by their first divergence (unpaired frames count from their time).
    pub signals: Vec<SignalDiff>,
    pub unpaired: Vec<Unpaired>,
    /// Frames that are not in the DBC, or do not decode, in either capture.
    pub unknown: u64,
    pub signals_compared: u64,
}

impl SignalDiff {
    fn new(signal: String, tolerance: f64) -> Self {
        Self {
            signal,
            tolerance,
            compared: 0,
            out_of_tolerance: 0,
            first: None,
            max_diff: 0.0,
            max_at_s: 0.0,
        }
    }
}

impl DiffReport {
    pub fn within_tolerance(&self) -> bool {
        self.signals.is_empty() && self.unpaired.is_empty()
    }
}

/// Whether a tolerance pattern names this signal of this message.
pub fn matches(pattern: &str, msg: &MessageDef, sig: &SignalDef) -> bool {
    match pattern.split_once('.') {
        Some((m, s)) => s == sig.name && (m == msg.name || m == msg.family()),
        None => pattern == "*" || pattern == sig.name,
    }
}

fn tolerance(o: &DiffOptions, msg: &MessageDef, sig: &SignalDef) -> f64 {
    o.tolerances
        .iter()
        .find(|(p, _)| matches(p, msg, sig))
        .map_or(0.0, |(_, t)| *t)
}

fn compared(sig: &SignalDef) -> bool {
    !sig.name.starts_with("E2E_")
}

/// A frame that no 11-bit `Frame` holds (a 29-bit ID, an error frame): µs since the capture's
/// first frame, its ID (the error flag kept), its bytes.
pub type Other = (u64, u32, Vec<u8>);

fn by_id<T: Clone>(
    frames: impl Iterator<Item = (u64, u32, T)>,
    o: &DiffOptions,
) -> BTreeMap<u32, Vec<(u64, T)>> {
    let mut m: BTreeMap<u32, Vec<(u64, T)>> = BTreeMap::new();
    for (t, id, f) in frames.filter(|(t, _, _)| *t >= o.from_us && *t <= o.to_us) {
        m.entry(id).or_default().push((t, f));
    }
    m
}

type ById<T> = BTreeMap<u32, Vec<(u64, T)>>;
/// One ID's frames in A and in B.
type Both<'m, T> = (u32, &'m [(u64, T)], &'m [(u64, T)]);

fn count<T>(m: &ById<T>) -> u64 {
    m.values().map(|v| v.len() as u64).sum()
}

/// Every ID of either capture, in order, with its frames in A and in B.
fn each_id<'m, T>(ma: &'m ById<T>, mb: &'m ById<T>) -> Vec<Both<'m, T>> {
    let mut ids: Vec<u32> = ma.keys().chain(mb.keys()).copied().collect();
    ids.sort_unstable();
    ids.dedup();
    let frames = |m: &'m ById<T>, id| m.get(&id).map_or(&[][..], Vec::as_slice);
    ids.into_iter()
        .map(|id| (id, frames(ma, id), frames(mb, id)))
        .collect()
}

struct Pairing<T> {
    pairs: Vec<(u64, T, T)>,
    only_a: Vec<u64>,
    only_b: Vec<u64>,
}

/// In time order: a pair within the tolerance, else the earlier frame has no partner.
fn pair<T: Clone>(a: &[(u64, T)], b: &[(u64, T)], tol: u64) -> Pairing<T> {
    let mut p = Pairing {
        pairs: Vec::new(),
        only_a: Vec::new(),
        only_b: Vec::new(),
    };
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) if x.0.abs_diff(y.0) <= tol => {
                p.pairs.push((x.0, x.1.clone(), y.1.clone()));
                i += 1;
                j += 1;
            }
            (Some(x), Some(y)) if x.0 < y.0 => {
                p.only_a.push(x.0);
                i += 1;
            }
            (Some(_), Some(y)) => {
                p.only_b.push(y.0);
                j += 1;
            }
            (Some(x), None) => {
                p.only_a.push(x.0);
                i += 1;
            }
            (None, Some(y)) => {
                p.only_b.push(y.0);
                j += 1;
            }
            (None, None) => break,
        }
    }
    p
}

fn value(sig: &SignalDef, f: &Frame) -> f64 {
    codec::to_phys(sig, codec::get_raw(f.payload(), sig))
}

fn signal_diffs(msg: &MessageDef, p: &Pairing<Frame>, o: &DiffOptions, out: &mut DiffReport) {
    for sig in msg.signals.iter().filter(|s| compared(s)) {
        out.signals_compared += 1;
        let tol = tolerance(o, msg, sig);
        let mut d = SignalDiff::new(format!("{}.{}", msg.name, sig.name), tol);
        for (t, fa, fb) in &p.pairs {
            let (va, vb) = (value(sig, fa), value(sig, fb));
            let diff = (va - vb).abs();
            d.compared += 1;
            let t_s = *t as f64 / 1e6;
            if diff > d.max_diff {
                d.max_diff = diff;
                d.max_at_s = t_s;
            }
            // Half a raw step of slack: the same value on the wire is never a difference.
            if diff > tol + sig.factor.abs() / 2.0 {
                d.out_of_tolerance += 1;
                d.first.get_or_insert((t_s, va, vb));
            }
        }
        if d.out_of_tolerance > 0 {
            out.signals.push(d);
        }
    }
}

/// A frame outside the DBC: compared byte for byte. A difference is reported at its first
/// differing byte (`….byte3`, A's and B's values), or its length.
fn unknown_diffs<T>(name: &str, p: &Pairing<T>, bytes: impl Fn(&T) -> &[u8], out: &mut DiffReport) {
    let mut d = SignalDiff::new(format!("{name}.bytes"), 0.0);
    for (t, fa, fb) in &p.pairs {
        let (a, b) = (bytes(fa), bytes(fb));
        d.compared += 1;
        if a != b {
            d.out_of_tolerance += 1;
            if d.first.is_none() {
                let k = (0..a.len().min(b.len())).find(|&k| a.get(k) != b.get(k));
                let (what, va, vb) = match k {
                    Some(k) => (format!("{name}.byte{k}"), a.get(k), b.get(k)),
                    None => (format!("{name}.length"), None, None),
                };
                let v = |x: Option<&u8>, all: &[u8]| x.map_or(all.len() as f64, |x| f64::from(*x));
                let (va, vb) = (v(va, a), v(vb, b));
                d.signal = what;
                d.first = Some((*t as f64 / 1e6, va, vb));
                d.max_diff = (va - vb).abs();
                d.max_at_s = *t as f64 / 1e6;
            }
        }
    }
    if d.out_of_tolerance > 0 {
        out.signals.push(d);
    }
    unpaired(name, p, out);
}

/// Frames outside the 11-bit space, paired by ID as messages are, compared byte for byte into
/// the same report.
pub fn compare_other(a: &[Other], b: &[Other], o: &DiffOptions, out: &mut DiffReport) {
    let group = |v: &[Other]| by_id(v.iter().map(|(t, id, d)| (*t, *id, d.clone())), o);
    let (ma, mb) = (group(a), group(b));
    out.frames_a += count(&ma);
    out.frames_b += count(&mb);
    for (id, fa, fb) in each_id(&ma, &mb) {
        out.unknown += (fa.len() + fb.len()) as u64;
        let name = if id & crate::wire::candump::CAN_ERR_FLAG != 0 {
            format!("error frame 0x{id:08X}")
        } else {
            format!("0x{id:08X} (29-bit, not in the DBC)")
        };
        unknown_diffs(
            &name,
            &pair(fa, fb, o.time_tolerance_us),
            |d: &Vec<u8>| d,
            out,
        );
    }
    sort(out);
}

fn sort(out: &mut DiffReport) {
    let first = |d: &SignalDiff| d.first.map_or(f64::INFINITY, |f| f.0);
    out.signals.sort_by(|x, y| first(x).total_cmp(&first(y)));
    out.unpaired.sort_by(|x, y| x.first_s.total_cmp(&y.first_s));
}

/// The frames of a message with no partner, if any.
fn unpaired<T>(name: &str, p: &Pairing<T>, out: &mut DiffReport) {
    if !p.only_a.is_empty() || !p.only_b.is_empty() {
        let first = [p.only_a.first(), p.only_b.first()]
            .into_iter()
            .flatten()
            .min();
        out.unpaired.push(Unpaired {
            message: name.to_string(),
            only_in_a: p.only_a.len() as u64,
            only_in_b: p.only_b.len() as u64,
            first_s: first.map_or(0.0, |t| *t as f64 / 1e6),
        });
    }
}

/// Compares two captures.
pub fn compare(a: &[Sample], b: &[Sample], o: &DiffOptions) -> DiffReport {
    let keyed = |v: &[Sample]| by_id(v.iter().map(|(t, f)| (*t, f.id, *f)), o);
    let (ma, mb) = (keyed(a), keyed(b));
    let mut out = DiffReport {
        frames_a: count(&ma),
        frames_b: count(&mb),
        signals: Vec::new(),
        unpaired: Vec::new(),
        unknown: 0,
        signals_compared: 0,
    };
    for (id, fa, fb) in each_id(&ma, &mb) {
        let p = pair(fa, fb, o.time_tolerance_us);
        let Some(msg) = MessageDef::by_id(id) else {
            // No signals to compare: a frame outside the DBC is the same frame when its bytes
            // are, and one only in A or B is a difference like any other (issue 28).
            out.unknown += (fa.len() + fb.len()) as u64;
            let name = format!("0x{id:03X} (not in the DBC)");
            unknown_diffs(&name, &p, |f: &Frame| f.payload(), &mut out);
            continue;
        };
        unpaired(msg.name, &p, &mut out);
        signal_diffs(msg, &p, o, &mut out);
    }
    sort(&mut out);
    out
}

#[cfg(test)]
mod tests;
