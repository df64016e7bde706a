//! What a scenario expects of a run (`[[expect]]`), as the scenario file spells it: each
//! `Check` and the checks of the check itself (names that exist, ranges that can be met), with
//! typed errors. `analysis::verdict` holds them against a run.

use crate::node::event::Cause;
use crate::wire::{MessageDef, SignalDef};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A moment of the run that a latency is timed from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Moment {
    /// `fault` (the first planned fault), `driver_silent` (the last DriverCommand on the bus),
    /// `loop_open` (the first DriverCommand with the loop open) or `application` (the first
    /// BrakeCommand with a level).
    Named(String),
    /// A node time, s.
    At(f64),
}

pub const MOMENTS: [&str; 4] = ["fault", "driver_silent", "loop_open", "application"];

/// A signal's value: a number in its physical unit, or a name from its value table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SignalValue {
    Number(f64),
    Name(String),
}

/// The E2E rejection classes, as the report counts them; `any` is their sum.
pub const E2E_CLASSES: [&str; 9] = [
    "any",
    "repeated",
    "out_of_sequence",
    "lost_frames",
    "crc_or_data_id",
    "implausible",
    "unauthentic",
    "stale",
    "timed_out",
];

/// `reaches`: a signal reaches a value (at least or at most) within `within_ms` of `after`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reach {
    pub signal: String,
    #[serde(default)]
    pub at_least: Option<f64>,
    #[serde(default)]
    pub at_most: Option<f64>,
    pub after: Moment,
    pub within_ms: f64,
}

impl Reach {
    fn validate(&self) -> Result<(), ExpectError> {
        signal_by_name(&self.signal)?;
        moment_ok(&self.after)?;
        within_ok(self.within_ms)?;
        match (self.at_least, self.at_most) {
            (Some(x), None) | (None, Some(x)) if x.is_finite() => Ok(()),
            _ => Err(ExpectError::OneBound),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Check {
    /// The stop distance, m, from the brake application.
    StopDistance { min_m: f64, max_m: f64 },
    /// The stop time, s, from the brake application.
    StopTime { min_s: f64, max_s: f64 },
    /// EB latched (BrakeCommand.EbLatched on the bus, or an EBCU's own latch) within `within_ms`
    /// of `after`.
    EbLatched { after: Moment, within_ms: f64 },
    /// A signal reaches a value (at least or at most) within `within_ms` of `after`.
    Reaches(Reach),
    /// At most `max` E2E rejections of a class over every role.
    E2e {
        class: String,
        #[serde(default)]
        max: u64,
    },
    /// No safety event other than the `allowed` causes; each `required` cause at least once.
    SafetyEvents {
        #[serde(default)]
        allowed: Vec<String>,
        #[serde(default)]
        required: Vec<String>,
    },
    /// Every frame of a signal in the window is `equals`, or within `min`..`max`.
    Signal {
        signal: String,
        #[serde(default)]
        equals: Option<SignalValue>,
        #[serde(default)]
        min: Option<f64>,
        #[serde(default)]
        max: Option<f64>,
        #[serde(default)]
        from_s: f64,
        #[serde(default)]
        to_s: Option<f64>,
    },
}

/// One `[[expect]]`: its name in the verdicts and the JUnit report, and the check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Expectation {
    pub name: String,
    pub check: Check,
}

/// An expectation that cannot be judged, and why: each names the key's value and what was
/// expected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExpectError {
    #[error("`{0}`: expected MESSAGE.SIGNAL as the DBC names them, e.g. BrakeCommand.Level")]
    SignalName(String),
    #[error("`{name}`: the DBC has no message `{message}` (e.g. BrakeCommand, CarBrakeStatus_03)")]
    NoMessage { name: String, message: String },
    #[error("`{name}`: {message} has no signal `{signal}`; it has {}", has.join(", "))]
    NoSignal {
        name: String,
        message: &'static str,
        signal: String,
        has: Vec<&'static str>,
    },
    #[error("{0} is not a finite number")]
    NotFinite(f64),
    #[error(
        "`{name}` is not a value of {signal}; expected a number or one of {}",
        or_none(choices)
    )]
    NoValue {
        name: String,
        signal: &'static str,
        choices: Vec<&'static str>,
    },
    #[error("{what}: expected finite bounds with min ≤ max, got {lo} and {hi}")]
    Bounds {
        what: &'static str,
        lo: f64,
        hi: f64,
    },
    #[error("after = `{name}`: expected one of {} or a node time in s", MOMENTS.join(", "))]
    NoMoment { name: String },
    #[error("after = {0}: expected a node time ≥ 0 s")]
    BeforeStart(f64),
    #[error("within_ms = {0}: expected 0 to 3600000")]
    Within(f64),
    #[error("exactly one of at_least and at_most, finite")]
    OneBound,
    #[error("class = `{class}`: expected one of {}", E2E_CLASSES.join(", "))]
    E2eClass { class: String },
    #[error("`{cause}` is not a safety event; expected one of {}", Cause::SAFETY_NAMES.join(", "))]
    NotSafety { cause: String },
    #[error("from_s/to_s: expected 0 ≤ from_s < to_s, got {from} and {to}")]
    Window { from: f64, to: f64 },
    #[error("either equals, or both min and max")]
    EqualsOrRange,
}

fn or_none(names: &[&str]) -> String {
    if names.is_empty() {
        "(no value table)".into()
    } else {
        names.join(", ")
    }
}

/// A message and one of its signals, by the DBC's names: `CarBrakeStatus_03.CylinderPressure`.
pub fn signal_by_name(
    name: &str,
) -> Result<(&'static MessageDef, usize, &'static SignalDef), ExpectError> {
    let (m, s) = (name.split_once('.')).ok_or_else(|| ExpectError::SignalName(name.into()))?;
    let msg = MessageDef::by_name(m).ok_or_else(|| ExpectError::NoMessage {
        name: name.into(),
        message: m.into(),
    })?;
    let (i, sig) = (msg.signals.iter().enumerate())
        .find(|(_, x)| x.name == s)
        .ok_or_else(|| ExpectError::NoSignal {
            name: name.into(),
            message: msg.name,
            signal: s.into(),
            has: msg.signals.iter().map(|x| x.name).collect(),
        })?;
    Ok((msg, i, sig))
}

/// A value in a signal's physical unit: a number, or a name of its value table.
pub fn value_of(sig: &SignalDef, v: &SignalValue) -> Result<f64, ExpectError> {
    match v {
        SignalValue::Number(x) if x.is_finite() => Ok(*x),
        SignalValue::Number(x) => Err(ExpectError::NotFinite(*x)),
        SignalValue::Name(n) => (sig.choices.iter())
            .find(|(_, c)| c.eq_ignore_ascii_case(n))
            .map(|(raw, _)| *raw as f64 * sig.factor + sig.offset)
            .ok_or_else(|| ExpectError::NoValue {
                name: n.clone(),
                signal: sig.name,
                choices: sig.choices.iter().map(|(_, c)| *c).collect(),
            }),
    }
}

fn finite_range(lo: f64, hi: f64, what: &'static str) -> Result<(), ExpectError> {
    if lo.is_finite() && hi.is_finite() && lo <= hi {
        Ok(())
    } else {
        Err(ExpectError::Bounds { what, lo, hi })
    }
}

fn moment_ok(m: &Moment) -> Result<(), ExpectError> {
    match m {
        Moment::Named(n) if MOMENTS.contains(&n.as_str()) => Ok(()),
        Moment::Named(n) => Err(ExpectError::NoMoment { name: n.clone() }),
        Moment::At(t) if t.is_finite() && *t >= 0.0 => Ok(()),
        Moment::At(t) => Err(ExpectError::BeforeStart(*t)),
    }
}

fn within_ok(ms: f64) -> Result<(), ExpectError> {
    if ms.is_finite() && (0.0..=3_600_000.0).contains(&ms) {
        Ok(())
    } else {
        Err(ExpectError::Within(ms))
    }
}

impl Check {
    /// Checks the expectation itself: names that exist, ranges that can be met.
    pub fn validate(&self) -> Result<(), ExpectError> {
        match self {
            Check::StopDistance { min_m, max_m } => finite_range(*min_m, *max_m, "min_m/max_m"),
            Check::StopTime { min_s, max_s } => finite_range(*min_s, *max_s, "min_s/max_s"),
            Check::EbLatched { after, within_ms } => {
                moment_ok(after)?;
                within_ok(*within_ms)
            }
            Check::Reaches(r) => r.validate(),
            Check::E2e { class, .. } if E2E_CLASSES.contains(&class.as_str()) => Ok(()),
            Check::E2e { class, .. } => Err(ExpectError::E2eClass {
                class: class.clone(),
            }),
            Check::SafetyEvents { allowed, required } => {
                for c in allowed.iter().chain(required) {
                    if !Cause::SAFETY_NAMES.contains(&c.as_str()) {
                        return Err(ExpectError::NotSafety { cause: c.clone() });
                    }
                }
                Ok(())
            }
            Check::Signal {
                signal,
                equals,
                min,
                max,
                from_s,
                to_s,
            } => {
                let (_, _, sig) = signal_by_name(signal)?;
                let to = to_s.unwrap_or(f64::MAX);
                if !(from_s.is_finite() && *from_s >= 0.0 && to > *from_s && !to.is_nan()) {
                    return Err(ExpectError::Window { from: *from_s, to });
                }
                match (equals, min, max) {
                    (Some(v), None, None) => value_of(sig, v).map(|_| ()),
                    (None, Some(lo), Some(hi)) => finite_range(*lo, *hi, "min/max"),
                    _ => Err(ExpectError::EqualsOrRange),
                }
            }
        }
    }
}
