//! A signal's raw limits, shared by `build.rs` (which writes them into the generated tables)
//! and the codec, so that both compute them with the same operations. Pure integer and float
//! arithmetic on a signal's DBC fields; nothing else is imported, as the build script
//! compiles this file on its own.

/// The bits of a signal of `len` bits, from its start bit.
pub fn mask(len: u32) -> u64 {
    if len >= 64 {
        u64::MAX
    } else {
        (1u64 << len) - 1
    }
}

/// The raws a signal's bits can hold.
pub fn bits(len: u32, signed: bool) -> (i64, i64) {
    if signed {
        let len = len.clamp(1, 64);
        let half = 1i128 << (len - 1);
        ((-half) as i64, (half - 1) as i64)
    } else if len >= 63 {
        (0, i64::MAX)
    } else {
        (0, (1i64 << len) - 1)
    }
}

/// `f64::round` (to nearest, halves away from zero) without the libm call that x86-64's baseline
/// (no SSE4.1) makes of it on every frame's every signal. Exact: a float minus its truncation
/// is its fraction, which a float always holds exactly.
pub fn round(x: f64) -> f64 {
    // From 2^52 on every float is a whole number; NaN and the infinities are their own too.
    if x.is_nan() || x.abs() >= 4_503_599_627_370_496.0 {
        return x;
    }
    let t = x as i64 as f64;
    let fraction = x - t;
    if fraction >= 0.5 {
        t + 1.0
    } else if fraction <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

/// The raw the encoder writes for a physical value: round to nearest, clamped to the bits.
pub fn to_raw(len: u32, signed: bool, factor: f64, offset: f64, phys: f64) -> i64 {
    let raw = round((phys - offset) / factor);
    if raw.is_nan() {
        return 0;
    }
    let (lo, hi) = bits(len, signed);
    (raw as i64).clamp(lo, hi)
}

/// The raws whose physical value lies in [min, max] with half an LSB of slack, the test
/// plausibility makes (`raw·factor + offset` is monotone in the raw, so the raws that pass are
/// one interval): found from the estimate and nudged by that very test, so that a receiver
/// compares integers. `(1, 0)` when none passes.
pub fn raw_bounds(
    len: u32,
    signed: bool,
    factor: f64,
    offset: f64,
    min: f64,
    max: f64,
) -> (i64, i64) {
    let (lo_bits, hi_bits) = bits(len, signed);
    let slack = factor.abs() / 2.0;
    let passes = |r: i64| {
        let v = r as f64 * factor + offset;
        v >= min - slack && v <= max + slack
    };
    let (a, b) = (
        (min - slack - offset) / factor,
        (max + slack - offset) / factor,
    );
    let clamp = |x: f64| (x.round() as i64).clamp(lo_bits, hi_bits);
    let (mut lo, mut hi) = (clamp(a.min(b)), clamp(a.max(b)));
    while lo > lo_bits && passes(lo - 1) {
        lo -= 1;
    }
    while lo <= hi && !passes(lo) {
        lo += 1;
    }
    while hi < hi_bits && passes(hi + 1) {
        hi += 1;
    }
    while hi >= lo && !passes(hi) {
        hi -= 1;
    }
    if lo > hi { (1, 0) } else { (lo, hi) }
}

/// The bits of a `dlc`-byte payload that none of the signals `(start, len)` uses.
pub fn reserved(dlc: u32, signals: impl Iterator<Item = (u32, u32)>) -> u64 {
    let used = signals.fold(0u64, |m, (start, len)| {
        m | mask(len).checked_shl(start).unwrap_or(0)
    });
    mask(dlc * 8) & !used
}

/// The signals (bit i for the i-th) whose raws that pass are fewer than their bits can hold: the
/// only ones a plausibility check must look at (most signals use their whole field).
pub fn ranged(signals: impl Iterator<Item = (u32, bool, (i64, i64))>) -> u64 {
    signals
        .enumerate()
        .fold(0u64, |m, (i, (len, signed, raw))| {
            let narrower = u64::from(raw != bits(len, signed));
            m | narrower.checked_shl(i as u32).unwrap_or(0)
        })
}
