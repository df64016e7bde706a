//! Inauguration (issue 31, its pure core; the CCU does not run it yet): the train forms itself
//! from the units on the bus. The CCU's task hands it what the bus said — a unit's EBCU booted,
//! described itself (its kind string and its identity's serial number, read by SDO), one of its
//! TCUs was heard, it fell silent — and, at each tick, whether the train stands. It answers with
//! the consist, a refusal with its cause, or a fault when the train changed in motion.
//!
//! **The order rule.** Units are ordered by their EBCU's node-ID: the lowest is unit 1, at the
//! front. **Formation waits** until every unit heard is described and `settle` ticks have passed
//! with nothing new, so that units booting close together form one train, not several.
//!
//! | state | heard | at a tick |
//! | --- | --- | --- |
//! | `Forming` | a unit booted, described, a TCU, silent: the settle count restarts | settled and all described: `Formed(C)` or `Refused(cause)` |
//! | `Formed(C)` | a unit joins or leaves while the train stands: `Forming` | — |
//! | `Formed(C)` | a unit joins or leaves in motion | `ChangedInMotion` (a fault), C kept |
//! | `Refused(cause)` | a unit joins or leaves: `Forming` again | — |

use crate::model::consist::{CarKind, Consist, MAX_CARS, MAX_UNITS};
use crate::model::error::ConsistError;
use std::collections::BTreeMap;
use thiserror::Error;

/// What the bus said of a unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Heard {
    /// Its EBCU's boot-up message (or its first heartbeat).
    Booted { node: u8 },
    /// Its self-description: the unit's kind (`MMT`) and its identity's serial (0x1018:4).
    Described { node: u8, kind: String, serial: u32 },
    /// The TCU of its `car`-th car (1-based within the unit) was heard.
    Tcu { node: u8, car: usize },
    /// Its heartbeat stopped.
    Silent { node: u8 },
}

impl Heard {
    /// The unit it is of, by its EBCU's node-ID.
    pub fn node(&self) -> u8 {
        match self {
            Heard::Booted { node }
            | Heard::Described { node, .. }
            | Heard::Tcu { node, .. }
            | Heard::Silent { node } => *node,
        }
    }
}

/// Why a train was not formed: each names the unit (by its EBCU's node-ID) or the count.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Refusal {
    #[error("two units answer as node {node} (serials {first:#010x} and {second:#010x})")]
    DuplicateNode { node: u8, first: u32, second: u32 },
    #[error("{units} units: a train has at most {MAX_UNITS}")]
    TooManyUnits { units: usize },
    #[error("{cars} cars: a train has at most {MAX_CARS}")]
    TooManyCars { cars: usize },
    #[error("node {node} describes itself as `{kind}`: {why}")]
    BadUnit {
        node: u8,
        kind: String,
        why: ConsistError,
    },
    #[error("node {node} describes itself as `{kind}`, {units} units: a unit describes one")]
    NotOneUnit {
        node: u8,
        kind: String,
        units: usize,
    },
    #[error("node {node}: car {car} is a motor car and its TCU was not heard")]
    TcuMissing { node: u8, car: usize },
    #[error("the units do not make a train: {0}")]
    Train(ConsistError),
}

/// What a tick decided.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// Nothing new.
    Same,
    /// A train formed, or re-formed at standstill.
    Formed(Consist),
    /// The units on the bus do not make a train: it does not move.
    Refused(Refusal),
    /// A unit joined or left while the train moved: a fault, and the consist is kept.
    ChangedInMotion { node: u8 },
}

#[derive(Debug, Clone, Default)]
struct Seen {
    kind: Option<(String, u32)>,
    /// A second serial under the same node-ID.
    clash: Option<u32>,
    /// The cars (1-based) whose TCU was heard, as bits.
    tcus: u32,
}

/// The CCU's view of the units, and the train they form.
#[derive(Debug, Clone)]
pub struct Inauguration {
    units: BTreeMap<u8, Seen>,
    settle: u64,
    quiet: u64,
    changed: bool,
    /// A change in motion, to report at the next tick.
    in_motion: Option<u8>,
    formed: Option<Consist>,
    said: Option<Result<Consist, Refusal>>,
}

impl Inauguration {
    /// Forms a train once `settle` ticks pass with nothing new heard.
    pub fn new(settle: u64) -> Self {
        Self {
            units: BTreeMap::new(),
            settle,
            quiet: 0,
            changed: false,
            in_motion: None,
            formed: None,
            said: None,
        }
    }

    /// The consist in force, if one formed.
    pub fn consist(&self) -> Option<&Consist> {
        self.formed.as_ref()
    }

    /// What the bus said. `standing`: whether the train stands now.
    pub fn heard(&mut self, h: Heard, standing: bool) {
        let node = h.node();
        let joins = !self.units.contains_key(&node) && !matches!(h, Heard::Silent { .. });
        let leaves = matches!(h, Heard::Silent { .. }) && self.units.contains_key(&node);
        if self.formed.is_some() && !standing && (joins || leaves) {
            // In motion the train is what it was: a change is a fault, never a re-formation.
            self.in_motion = Some(node);
            return;
        }
        match h {
            Heard::Booted { .. } => {
                self.units.entry(node).or_default();
            }
            Heard::Described { kind, serial, .. } => {
                let seen = self.units.entry(node).or_default();
                match &seen.kind {
                    Some((_, first)) if *first != serial => seen.clash = Some(serial),
                    _ => seen.kind = Some((kind, serial)),
                }
            }
            Heard::Tcu { car, .. } => {
                let seen = self.units.entry(node).or_default();
                seen.tcus |= 1u32.checked_shl(car as u32).unwrap_or(0);
            }
            Heard::Silent { .. } => {
                self.units.remove(&node);
            }
        }
        self.changed = true;
    }

    /// A tick: a train formed, refused or changed in motion, or nothing new.
    pub fn tick(&mut self) -> Decision {
        if let Some(node) = self.in_motion.take() {
            return Decision::ChangedInMotion { node };
        }
        if std::mem::take(&mut self.changed) {
            self.quiet = 0;
            return Decision::Same;
        }
        self.quiet = self.quiet.saturating_add(1);
        let described = self.units.values().all(|s| s.kind.is_some());
        if self.quiet < self.settle || self.units.is_empty() || !described {
            return Decision::Same;
        }
        let now = self.form();
        if self.said.as_ref() == Some(&now) {
            return Decision::Same;
        }
        self.said = Some(now.clone());
        match now {
            Ok(c) => {
                self.formed = Some(c.clone());
                Decision::Formed(c)
            }
            Err(r) => {
                self.formed = None;
                Decision::Refused(r)
            }
        }
    }

    /// C from the units in node-ID order, checked.
    fn form(&self) -> Result<Consist, Refusal> {
        if self.units.len() > MAX_UNITS {
            return Err(Refusal::TooManyUnits {
                units: self.units.len(),
            });
        }
        let mut kinds = Vec::with_capacity(self.units.len());
        let mut cars = 0;
        for (&node, seen) in &self.units {
            let Some((kind, first)) = &seen.kind else {
                continue;
            };
            if let Some(second) = seen.clash {
                let (first, second) = (*first, second);
                return Err(Refusal::DuplicateNode {
                    node,
                    first,
                    second,
                });
            }
            let unit = unit_kinds(node, kind)?;
            let motor_without = unit
                .iter()
                .enumerate()
                .find(|(i, k)| **k == CarKind::Motor && seen.tcus & (1u32 << (i + 1)) == 0);
            if let Some((i, _)) = motor_without {
                return Err(Refusal::TcuMissing { node, car: i + 1 });
            }
            cars += unit.len();
            kinds.push(kind.clone());
        }
        if cars > MAX_CARS {
            return Err(Refusal::TooManyCars { cars });
        }
        Consist::parse(&kinds.join("+")).map_err(Refusal::Train)
    }
}

/// One unit's cars from its description, which must be a consist of exactly one unit.
fn unit_kinds(node: u8, kind: &str) -> Result<Vec<CarKind>, Refusal> {
    let bad = |why| Refusal::BadUnit {
        node,
        kind: kind.to_string(),
        why,
    };
    let c = Consist::parse(kind).map_err(bad)?;
    match c.units() {
        [one] => Ok(one.kinds.clone()),
        more => Err(Refusal::NotOneUnit {
            node,
            kind: kind.to_string(),
            units: more.len(),
        }),
    }
}

#[cfg(test)]
mod tests;
