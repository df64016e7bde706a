//! Holds each expectation against what happened: the frames of the signals it names, with their
//! node times, and the roles' report (the stop, the events, the E2E counts).

use super::{Check, Expectation, Moment, Reach, Verdict, signal_by_name, value_of};
use crate::node::event::{Cause, RoleEvent};
use crate::wire::e2e::Counts;
use crate::wire::frame::Frame;
use crate::wire::{MessageDef, SignalDef, codec, sig};

/// What the run left to judge by.
#[derive(Debug, Clone, Copy)]
pub struct Evidence<'a> {
    pub stopped: bool,
    pub stop_distance_m: f64,
    pub stop_time_s: f64,
    pub e2e: &'a Counts,
    pub events: &'a [RoleEvent],
    /// The first planned fault's node time.
    pub first_fault_s: Option<f64>,
    /// Every frame of the IDs that `watched_ids` named, in bus order.
    pub frames: &'a [(f64, Frame)],
}

/// The IDs whose frames the judge needs: the signals named, and the messages moments are read
/// from.
pub fn watched_ids(expects: &[Expectation]) -> Vec<u32> {
    let mut ids = vec![
        sig::driver_command::FIRST_ID,
        sig::driver_command_auth::FIRST_ID,
        sig::brake_command::FIRST_ID,
    ];
    for e in expects {
        if let Check::Reaches(Reach { signal, .. }) | Check::Signal { signal, .. } = &e.check
            && let Ok((m, _, _)) = signal_by_name(signal)
            && !ids.contains(&m.id)
        {
            ids.push(m.id);
        }
    }
    ids
}

fn samples<'a>(
    ev: &'a Evidence,
    msg: &'static MessageDef,
    s: &'static SignalDef,
) -> impl Iterator<Item = (f64, f64)> + 'a {
    ev.frames
        .iter()
        .filter(move |(_, f)| f.id == msg.id && usize::from(f.len) == usize::from(msg.dlc))
        .map(move |(t, f)| (*t, codec::to_phys(s, codec::get_raw(f.payload(), s))))
}

/// A signal by name; why not, as the verdict's measurement.
fn named(name: &str) -> Result<(&'static MessageDef, &'static SignalDef), String> {
    signal_by_name(name)
        .map(|(m, _, s)| (m, s))
        .map_err(|e| e.to_string())
}

/// A desk signal's samples from either desk: a rig's DriverCommand or the node's own
/// DriverCommandAuth (the same signals where the same bits are).
fn desk(ev: &Evidence, signal: &str) -> Result<Vec<(f64, f64)>, String> {
    let (m, s) = named(&format!("DriverCommand.{signal}"))?;
    let (a, sa) = named(&format!("DriverCommandAuth.{signal}"))?;
    let mut all: Vec<(f64, f64)> = samples(ev, m, s).chain(samples(ev, a, sa)).collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    Ok(all)
}

/// The node time of a moment, or why there is none.
fn moment(ev: &Evidence, m: &Moment) -> Result<(f64, String), String> {
    match m {
        Moment::At(t) => Ok((*t, format!("t = {t} s"))),
        Moment::Named(n) => match n.as_str() {
            "fault" => ev
                .first_fault_s
                .map(|t| (t, format!("the fault at {t:.3} s")))
                .ok_or_else(|| "no fault was planned (scenario `fault` or --fault)".into()),
            "driver_silent" => desk(ev, "BrakeHandle")?
                .into_iter()
                .last()
                .map(|(t, _)| (t, format!("the last DriverCommand at {t:.3} s")))
                .ok_or_else(|| "no DriverCommand was on the bus".into()),
            "loop_open" => desk(ev, "EmergencyLoop")?
                .into_iter()
                .find(|(_, v)| *v == 0.0)
                .map(|(t, _)| (t, format!("the loop opening at {t:.3} s")))
                .ok_or_else(|| "the emergency loop never opened".into()),
            _ => {
                let (m, s) = named("BrakeCommand.Level")?;
                samples(ev, m, s)
                    .find(|(_, v)| *v > 0.0)
                    .map(|(t, _)| (t, format!("the application at {t:.3} s")))
                    .ok_or_else(|| "no BrakeCommand with a level was on the bus".into())
            }
        },
    }
}

fn range(pass: bool, what: &str, lo: f64, hi: f64, got: String) -> (bool, String, String) {
    (pass, format!("{what} in {lo} .. {hi}"), got)
}

fn stop(ev: &Evidence, distance: bool, lo: f64, hi: f64) -> (bool, String, String) {
    let (what, v, unit) = if distance {
        ("stop distance", ev.stop_distance_m, "m")
    } else {
        ("stop time", ev.stop_time_s, "s")
    };
    if !ev.stopped {
        return range(
            false,
            what,
            lo,
            hi,
            format!("no standstill (at {v:.3} {unit} when the run ended)"),
        );
    }
    range(
        (lo..=hi).contains(&v),
        what,
        lo,
        hi,
        format!("{v:.3} {unit}"),
    )
}

fn eb_latched(ev: &Evidence, after: &Moment, within_ms: f64) -> (bool, String, String) {
    let expected = format!("EB latched within {within_ms} ms of {}", describe(after));
    let (t0, from) = match moment(ev, after) {
        Ok(x) => x,
        Err(why) => return (false, expected, why),
    };
    let on_bus = named("BrakeCommand.EbLatched")
        .ok()
        .and_then(|(m, s)| samples(ev, m, s).find(|(t, v)| *t >= t0 && *v >= 1.0))
        .map(|(t, _)| (t, "BrakeCommand.EbLatched = YES on the bus".to_string()));
    let local = ev
        .events
        .iter()
        .find(|e| e.t_s >= t0 && matches!(e.cause, Cause::CommandLost))
        .map(|e| (e.t_s, format!("{}'s own latch (BrakeCommand lost)", e.role)));
    let first = [on_bus, local]
        .into_iter()
        .flatten()
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match first {
        Some((t, how)) => {
            let ms = (t - t0) * 1000.0;
            (
                ms <= within_ms,
                expected,
                format!("{how} {ms:.1} ms after {from}"),
            )
        }
        None => (false, expected, format!("EB never latched after {from}")),
    }
}

fn describe(m: &Moment) -> String {
    match m {
        Moment::At(t) => format!("t = {t} s"),
        Moment::Named(n) => n.replace('_', " "),
    }
}

fn reaches(ev: &Evidence, r: &Reach) -> (bool, String, String) {
    let (signal, after, within_ms) = (r.signal.as_str(), &r.after, r.within_ms);
    let (cond, bound) = match (r.at_least, r.at_most) {
        (Some(x), _) => ("≥", x),
        (_, Some(x)) => ("≤", x),
        _ => ("≥", f64::NAN),
    };
    let expected = format!(
        "{signal} {cond} {bound} within {within_ms} ms of {}",
        describe(after)
    );
    let (t0, from) = match moment(ev, after) {
        Ok(x) => x,
        Err(why) => return (false, expected, why),
    };
    let Ok((m, s)) = named(signal) else {
        return (false, expected, format!("no signal {signal}"));
    };
    let meets = |v: f64| {
        if cond == "≥" {
            v >= bound
        } else {
            v <= bound
        }
    };
    let mut seen = 0u64;
    let mut extreme: Option<f64> = None;
    for (t, v) in samples(ev, m, s).filter(|(t, _)| *t >= t0) {
        seen += 1;
        if meets(v) {
            let ms = (t - t0) * 1000.0;
            return (
                ms <= within_ms,
                expected,
                format!("{v} {} {ms:.1} ms after {from}", s.unit),
            );
        }
        extreme = Some(extreme.map_or(v, |e: f64| if cond == "≥" { e.max(v) } else { e.min(v) }));
    }
    let got = match extreme {
        Some(e) => format!(
            "never reached in {seen} frames after {from}; closest {e} {}",
            s.unit
        ),
        None => format!("no frame of {signal} after {from}"),
    };
    (false, expected, got)
}

fn e2e(ev: &Evidence, class: &str, max: u64) -> (bool, String, String) {
    let c = ev.e2e;
    let n = match class {
        "repeated" => c.repeated,
        "out_of_sequence" => c.out_of_sequence,
        "lost_frames" => c.lost_frames,
        "crc_or_data_id" => c.crc_or_data_id,
        "implausible" => c.implausible,
        "unauthentic" => c.unauthentic,
        "stale" => c.stale,
        "timed_out" => c.timed_out,
        _ => c.rejected() + c.timed_out,
    };
    (
        n <= max,
        format!("at most {max} E2E rejections ({class})"),
        format!("{n} ({class}), over {} frames accepted", c.ok),
    )
}

fn safety(ev: &Evidence, allowed: &[String], required: &[String]) -> (bool, String, String) {
    let seen: Vec<&RoleEvent> = ev.events.iter().filter(|e| e.cause.is_safety()).collect();
    let stray: Vec<String> = seen
        .iter()
        .filter(|e| !allowed.iter().any(|a| a == e.cause.name()))
        .map(|e| format!("{} at {:.3} s: {}", e.role, e.t_s, e.cause))
        .collect();
    let missing: Vec<&String> = required
        .iter()
        .filter(|r| !seen.iter().any(|e| e.cause.name() == r.as_str()))
        .collect();
    let expected = format!(
        "safety events only of [{}]{}",
        allowed.join(", "),
        if required.is_empty() {
            String::new()
        } else {
            format!(
                ", each of [{}] at least once",
                required
                    .iter()
                    .map(String::as_str)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let mut got = format!("{} safety events", seen.len());
    if !stray.is_empty() {
        got += &format!("; not allowed: {}", stray.join("; "));
    }
    if !missing.is_empty() {
        got += &format!(
            "; never seen: {}",
            missing
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    (stray.is_empty() && missing.is_empty(), expected, got)
}

fn signal(
    ev: &Evidence,
    signal: &str,
    equals: Option<&super::SignalValue>,
    range: (Option<f64>, Option<f64>),
    from_s: f64,
    to_s: Option<f64>,
) -> (bool, String, String) {
    let (min, max) = range;
    let to = to_s.unwrap_or(f64::INFINITY);
    let window = match to_s {
        Some(t) => format!("from {from_s} s to {t} s"),
        None => format!("from {from_s} s to the end"),
    };
    let Ok((m, s)) = named(signal) else {
        return (false, String::new(), format!("no signal {signal}"));
    };
    let (lo, hi, expected) = match (equals, min, max) {
        (Some(v), _, _) => {
            let x = value_of(s, v).unwrap_or(f64::NAN);
            // Within half a raw step: the value as the wire carries it.
            let tol = s.factor.abs() / 2.0;
            (
                x - tol,
                x + tol,
                format!("{signal} = {} {window}", shown(v)),
            )
        }
        (None, Some(lo), Some(hi)) => (lo, hi, format!("{signal} in {lo} .. {hi} {window}")),
        _ => (f64::NAN, f64::NAN, String::new()),
    };
    let mut n = 0u64;
    let (mut vmin, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut first_bad: Option<(f64, f64)> = None;
    for (t, v) in samples(ev, m, s).filter(|(t, _)| *t >= from_s && *t <= to) {
        n += 1;
        vmin = vmin.min(v);
        vmax = vmax.max(v);
        if !(lo..=hi).contains(&v) && first_bad.is_none() {
            first_bad = Some((t, v));
        }
    }
    let got = match (n, first_bad) {
        (0, _) => format!("no frame of {} in the window", m.name),
        (_, Some((t, v))) => format!(
            "{} at {t:.3} s (of {n} frames, {} .. {})",
            label(s, v),
            label(s, vmin),
            label(s, vmax)
        ),
        (_, None) => format!("{n} frames, {} .. {}", label(s, vmin), label(s, vmax)),
    };
    (n > 0 && first_bad.is_none(), expected, got)
}

fn shown(v: &super::SignalValue) -> String {
    match v {
        super::SignalValue::Number(x) => x.to_string(),
        super::SignalValue::Name(n) => n.clone(),
    }
}

/// A value with its unit, or its value-table name if it has one.
fn label(s: &SignalDef, v: f64) -> String {
    match s.value_name(v) {
        Some(n) => n.to_string(),
        None if s.unit.is_empty() => v.to_string(),
        None => format!("{v} {}", s.unit),
    }
}

/// Every expectation's verdict, in the file's order.
pub fn judge(expects: &[Expectation], ev: &Evidence) -> Vec<Verdict> {
    expects
        .iter()
        .map(|e| {
            let (pass, expected, measured) = match &e.check {
                Check::StopDistance { min_m, max_m } => stop(ev, true, *min_m, *max_m),
                Check::StopTime { min_s, max_s } => stop(ev, false, *min_s, *max_s),
                Check::EbLatched { after, within_ms } => eb_latched(ev, after, *within_ms),
                Check::Reaches(r) => reaches(ev, r),
                Check::E2e { class, max } => e2e(ev, class, *max),
                Check::SafetyEvents { allowed, required } => safety(ev, allowed, required),
                Check::Signal {
                    signal: name,
                    equals,
                    min,
                    max,
                    from_s,
                    to_s,
                } => signal(ev, name, equals.as_ref(), (*min, *max), *from_s, *to_s),
            };
            Verdict {
                name: e.name.clone(),
                pass,
                expected,
                measured,
            }
        })
        .collect()
}
