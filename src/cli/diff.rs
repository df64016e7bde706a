//! `diff A B`: two captures (candump -L, ASC or BLF) compared signal by signal with the DBC.

use super::{InputError, print_json};
use anyhow::Result;
use clap::Args;
use emu_brake::analysis::diff::{
    DiffOptions, DiffReport, Other, Sample, compare, compare_other, matches,
};
use emu_brake::shell::capture::CaptureReader;
use emu_brake::wire::MessageDef;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct DiffArgs {
    /// The first capture (.log, .asc or .blf).
    pub a: PathBuf,
    /// The second capture.
    pub b: PathBuf,
    /// SIGNAL=VALUE, in the signal's unit: `CarBrakeStatus_03.CylinderPressure=2` (one message),
    /// `CarBrakeStatus.CylinderPressure=2` (every instance), `CylinderPressure=2` (any message),
    /// `*=0.5` (the default for the rest). Repeatable; the first that matches wins; else 0.
    #[arg(long = "tolerance")]
    pub tolerances: Vec<String>,
    /// Frames of one message this close in time (ms) are the same sample.
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub time_tolerance: f64,
    /// Compare from this time on, s since each capture's first frame.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub from: f64,
    /// Compare up to this time, s.
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// The report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The frames of a capture, timed from its first: 11-bit frames, and the others (29-bit IDs,
/// error frames), compared byte for byte.
fn read(path: &Path) -> Result<(Vec<Sample>, Vec<Other>)> {
    let r = CaptureReader::open(path).map_err(|e| InputError(e.to_string()))?;
    let (mut out, mut other) = (Vec::new(), Vec::new());
    let mut t0 = None;
    for f in r {
        let f = f.map_err(|e| InputError(e.to_string()))?;
        let t = f.time_us.unwrap_or(0);
        let t = t.saturating_sub(*t0.get_or_insert(t));
        match f.frame() {
            Some(fr) => out.push((t, fr)),
            None => other.push((t, f.id, f.data)),
        }
    }
    Ok((out, other))
}

fn tolerance(spec: &str) -> Result<(String, f64)> {
    let bad = |why: &str| InputError(format!("--tolerance `{spec}`: {why}"));
    let (pat, v) = spec
        .split_once('=')
        .ok_or_else(|| bad("expected SIGNAL=VALUE, e.g. CylinderPressure=2"))?;
    let v: f64 = v.parse().map_err(|_| bad("the value is not a number"))?;
    if !(v.is_finite() && v >= 0.0) {
        return Err(bad("the value must be finite and ≥ 0").into());
    }
    let known = emu_brake::wire::MESSAGES
        .iter()
        .any(|m| m.signals.iter().any(|s| matches(pat, m, s)));
    if !known {
        return Err(
            bad("no such signal in the DBC (MESSAGE.SIGNAL, FAMILY.SIGNAL, SIGNAL or *)").into(),
        );
    }
    Ok((pat.to_string(), v))
}

fn options(a: &DiffArgs) -> Result<DiffOptions> {
    let ms = a.time_tolerance;
    if !(ms.is_finite() && (0.0..=10_000.0).contains(&ms)) {
        return Err(InputError(format!("--time-tolerance {ms}: expected 0 to 10000 ms")).into());
    }
    let to = a.to.unwrap_or(f64::MAX / 1e7);
    if !(a.from.is_finite() && a.from >= 0.0 && to > a.from && to.is_finite()) {
        let to = a.to.map(|t| format!(" --to {t}")).unwrap_or_default();
        return Err(InputError(format!("--from {}{to}: expected 0 ≤ from < to", a.from)).into());
    }
    Ok(DiffOptions {
        tolerances: a
            .tolerances
            .iter()
            .map(|t| tolerance(t))
            .collect::<Result<_>>()?,
        time_tolerance_us: (ms * 1000.0).round() as u64,
        from_us: (a.from * 1e6).round() as u64,
        to_us: (to * 1e6).min(u64::MAX as f64) as u64,
    })
}

fn print(a: &DiffArgs, r: &DiffReport) -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "A: {} ({} frames)   B: {} ({} frames)   time tolerance {} ms",
        a.a.display(),
        r.frames_a,
        a.b.display(),
        r.frames_b,
        a.time_tolerance
    )?;
    if !r.signals.is_empty() {
        writeln!(
            out,
            "{:<44} {:>9} {:>10} {:>10} {:>10} {:>9} {:>15}",
            "signal (first divergence first)",
            "first s",
            "A",
            "B",
            "max diff",
            "at s",
            "out/compared"
        )?;
    }
    for d in &r.signals {
        let (t, va, vb) = d.first.unwrap_or((0.0, 0.0, 0.0));
        let (unit, v) = signal_format(&d.signal);
        writeln!(
            out,
            "{:<44} {t:>9.3} {:>10} {:>10} {:>10} {:>9.3} {:>15} {unit}",
            d.signal,
            v(va),
            v(vb),
            v(d.max_diff),
            d.max_at_s,
            format!("{}/{}", d.out_of_tolerance, d.compared)
        )?;
    }
    for u in &r.unpaired {
        writeln!(
            out,
            "{}: {} frames only in A, {} only in B, from {:.3} s",
            u.message, u.only_in_a, u.only_in_b, u.first_s
        )?;
    }
    if r.unknown > 0 {
        writeln!(
            out,
            "{} frames not in the DBC (compared byte for byte)",
            r.unknown
        )?;
    }
    let summary = match (r.signals.first(), r.unpaired.first()) {
        (None, None) => format!(
            "identical within tolerance: {} signals compared",
            r.signals_compared
        ),
        (Some(d), _) => format!(
            "DIFFERENT: {} of {} signals out of tolerance, {} with unpaired frames; first: {} at {:.3} s",
            r.signals.len(),
            r.signals_compared,
            messages(r.unpaired.len()),
            d.signal,
            d.first.map_or(0.0, |f| f.0)
        ),
        (None, Some(u)) => format!(
            "DIFFERENT: {} with unpaired frames; first: {} at {:.3} s",
            messages(r.unpaired.len()),
            u.message,
            u.first_s
        ),
    };
    writeln!(out, "summary: {summary}")?;
    Ok(())
}

/// A signal's unit, and its values shown to its resolution (0.1 kN → one decimal).
fn signal_format(name: &str) -> (&'static str, impl Fn(f64) -> String) {
    let sig = name
        .split_once('.')
        .and_then(|(m, s)| MessageDef::by_name(m)?.signal(s));
    let factor = sig.map_or(1.0, |s| s.factor.abs());
    let decimals = (-factor.log10().floor()).clamp(0.0, 6.0) as usize;
    (sig.map_or("", |s| s.unit), move |v: f64| {
        format!("{v:.decimals$}")
    })
}

fn messages(n: usize) -> String {
    if n == 1 {
        "1 message".into()
    } else {
        format!("{n} messages")
    }
}

pub fn diff(a: DiffArgs) -> Result<()> {
    let o = options(&a)?;
    let (fa, other_a) = read(&a.a)?;
    let (fb, other_b) = read(&a.b)?;
    let mut r = compare(&fa, &fb, &o);
    compare_other(&other_a, &other_b, &o, &mut r);
    // Nothing compared is no verdict: an empty capture, or a window past its end.
    for (path, n) in [(&a.a, r.frames_a), (&a.b, r.frames_b)] {
        if n == 0 {
            return Err(InputError(format!(
                "`{}`: no CAN frames to compare from {} s{}; expected at least one",
                path.display(),
                a.from,
                a.to.map(|t| format!(" to {t} s")).unwrap_or_default(),
            ))
            .into());
        }
    }
    if a.json {
        let mut j = serde_json::to_value(&r)?;
        j["within_tolerance"] = r.within_tolerance().into();
        j["not_in_dbc"] = r.unknown.into();
        print_json(&j)?;
    } else {
        print(&a, &r)?;
    }
    if !r.within_tolerance() {
        anyhow::bail!("the captures differ beyond the tolerances");
    }
    Ok(())
}
