//! Inauguration (issue 31): the train forms itself from the units on the bus. The CCU hands it
//! what the bus said — a unit's EBCU booted, described itself (its kind, first car slot and
//! masses, read by SDO: `canopen::own`), a TCU was heard or fell silent, two servers answered
//! as one node, a unit fell silent — and, at each tick, whether the train stands. It answers with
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

use super::formation::{self, Place};
use crate::model::consist::{CarKind, Consist, MAX_CARS, MAX_CARS_PER_UNIT, MAX_UNITS};
use std::collections::BTreeMap;

/// The EBCU of slot s is node 15 + s; the TCU of car slot c is node 31 + c (`canopen::node_id`).
const EBCU_BASE: u8 = 15;
const TCU_BASE: usize = 31;

/// A unit's self-description, as its EBCU's dictionary gives it (0x2200).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Described {
    pub kind: String,
    pub first_car: usize,
    /// Each car's dynamic mass, g; 0 past the unit's last car.
    pub mass_g: [u32; MAX_CARS_PER_UNIT],
}

/// What the bus said.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum News {
    /// A unit's EBCU booted (its boot-up message, or a heartbeat before it was known).
    Booted { node: u8 },
    /// Its self-description.
    Described { node: u8, unit: Described },
    /// Two servers answered as node `node`: two units with one node-ID.
    Twice { node: u8 },
    /// Its self-description could not be read (an abort, or no answer).
    Unreadable { node: u8, why: Unanswered },
    /// Its heartbeat stopped.
    Silent { node: u8 },
    /// The TCU of node `node` was heard (`alive`) or fell silent.
    Tcu { node: u8, alive: bool },
}

impl News {
    /// The node it is of.
    pub fn node(&self) -> u8 {
        match self {
            News::Booted { node }
            | News::Described { node, .. }
            | News::Twice { node }
            | News::Unreadable { node, .. }
            | News::Silent { node }
            | News::Tcu { node, .. } => *node,
        }
    }
}

/// A formed train: the consist, each unit's node and place (front first), each car's mass.
#[derive(Debug, Clone, PartialEq)]
pub struct Formed {
    pub consist: Consist,
    pub nodes: Vec<u8>,
    pub places: Vec<Place>,
    /// Each car's dynamic mass by position, g.
    pub mass_g: Vec<u32>,
}

impl Formed {
    /// The node-IDs of the train's TCUs.
    pub fn tcus(&self) -> impl Iterator<Item = u8> + '_ {
        (self.consist.units().iter().zip(&self.places)).flat_map(|(u, p)| {
            (u.kinds.iter().enumerate())
                .filter(|(_, k)| **k == CarKind::Motor)
                .filter_map(move |(i, _)| u8::try_from(TCU_BASE + p.car(i)).ok())
        })
    }
}

/// What a tick decided.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// Nothing new.
    Same,
    /// A train formed, or re-formed at standstill.
    Formed(Formed),
    /// The units on the bus do not make a train: it does not move.
    Refused(Refusal),
    /// A unit (or a TCU) joined or left while the train moved: a fault, and the train is kept.
    ChangedInMotion { node: u8 },
}

/// What the CCU has heard of one unit's EBCU.
#[derive(Debug, Clone, Default)]
enum Seen {
    /// It booted; its self-description is not read yet.
    #[default]
    Booted,
    Described(Described),
    /// Its self-description could not be read (a description read later wins).
    Unreadable(Unanswered),
    /// A second server answered as this node, or a second description differed from the first
    /// (kept: the same again is no news).
    Twice {
        first: Option<Described>,
    },
}

impl Seen {
    fn described(self, unit: Described) -> Seen {
        match self {
            Seen::Described(first) if first != unit => Seen::Twice { first: Some(first) },
            Seen::Twice { first } => Seen::Twice {
                first: first.or(Some(unit)),
            },
            _ => Seen::Described(unit),
        }
    }

    fn unreadable(self, why: Unanswered) -> Seen {
        match self {
            Seen::Booted | Seen::Unreadable(_) => Seen::Unreadable(why),
            kept => kept,
        }
    }

    fn twice(self) -> Seen {
        match self {
            Seen::Described(first) => Seen::Twice { first: Some(first) },
            Seen::Twice { first } => Seen::Twice { first },
            _ => Seen::Twice { first: None },
        }
    }

    /// Its description as first read, if one was.
    fn first(&self) -> Option<&Described> {
        match self {
            Seen::Described(d) | Seen::Twice { first: Some(d) } => Some(d),
            _ => None,
        }
    }
}

/// The CCU's view of the units, and the train they form.
#[derive(Debug, Clone)]
pub struct Inauguration {
    units: BTreeMap<u8, Seen>,
    /// The TCU node-IDs heard, as bits.
    tcus: u128,
    settle: u64,
    quiet: u64,
    changed: bool,
    /// A change in motion, to report at the next tick.
    in_motion: Option<u8>,
    formed: Option<Formed>,
    said: Option<Result<Formed, Refusal>>,
    /// The units as heard now were judged: nothing is formed again until the bus says more
    /// (a tick of a settled train allocates nothing).
    judged: bool,
}

impl Inauguration {
    /// Forms a train once `settle` ticks pass with nothing new heard.
    pub fn new(settle: u64) -> Self {
        Self {
            units: BTreeMap::new(),
            tcus: 0,
            settle,
            quiet: 0,
            changed: false,
            in_motion: None,
            formed: None,
            said: None,
            judged: false,
        }
    }

    /// The train in force, if one formed.
    pub fn formed(&self) -> Option<&Formed> {
        self.formed.as_ref()
    }

    /// Whether `node` is a unit heard (booted and not silent since).
    pub fn knows(&self, node: u8) -> bool {
        self.units.contains_key(&node)
    }

    /// Whether `h` changes who is on the bus.
    fn changes(&self, h: &News) -> bool {
        let tcu_bit = |n: u8| 1u128.checked_shl(u32::from(n)).unwrap_or(0);
        match h {
            News::Booted { node }
            | News::Described { node, .. }
            | News::Unreadable { node, .. } => !self.knows(*node),
            News::Silent { node } => self.knows(*node),
            News::Tcu { node, alive } => (self.tcus & tcu_bit(*node) != 0) != *alive,
            News::Twice { .. } => true,
        }
    }

    fn update(&mut self, node: u8, f: impl FnOnce(Seen) -> Seen) {
        let seen = self.units.entry(node).or_default();
        *seen = f(std::mem::take(seen));
    }

    /// What the bus said. `standing`: whether the train stands now.
    pub fn heard(&mut self, h: News, standing: bool) {
        let node = h.node();
        if self.formed.is_some() && !standing && self.changes(&h) {
            // In motion the train is what it was: a change is a fault, never a re-formation.
            self.in_motion = Some(node);
            return;
        }
        let news = match &h {
            News::Described { unit, .. } => {
                (self.units.get(&node)).is_none_or(|s| s.first() != Some(unit))
            }
            News::Unreadable { .. } => true,
            _ => self.changes(&h),
        };
        match h {
            News::Booted { .. } => {
                self.units.entry(node).or_default();
            }
            News::Described { unit, .. } => self.update(node, |s| s.described(unit)),
            News::Twice { .. } => self.update(node, Seen::twice),
            News::Unreadable { why, .. } => self.update(node, |s| s.unreadable(why)),
            News::Silent { .. } => {
                self.units.remove(&node);
            }
            News::Tcu { alive, .. } => {
                let bit = 1u128.checked_shl(u32::from(node)).unwrap_or(0);
                self.tcus = if alive {
                    self.tcus | bit
                } else {
                    self.tcus & !bit
                };
            }
        }
        self.changed |= news;
        self.judged &= !news;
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
        let described = (self.units.values()).all(|s| !matches!(s, Seen::Booted));
        // A bus that never had a unit waits; one whose units all left has no train.
        let empty = self.units.is_empty() && self.said.is_none();
        if self.quiet < self.settle || empty || !described || self.judged {
            return Decision::Same;
        }
        self.judged = true;
        let now = match self.units.is_empty() {
            true => Err(Refusal::NoUnits),
            false => self.form(),
        };
        if self.said.as_ref() == Some(&now) {
            return Decision::Same;
        }
        self.said = Some(now.clone());
        match now {
            Ok(f) => {
                self.formed = Some(f.clone());
                Decision::Formed(f)
            }
            Err(r) => {
                self.formed = None;
                Decision::Refused(r)
            }
        }
    }

    /// The train from the units in node-ID order, checked.
    fn form(&self) -> Result<Formed, Refusal> {
        if self.units.len() > MAX_UNITS {
            return Err(Refusal::TooManyUnits {
                units: self.units.len(),
            });
        }
        let mut f = Formed {
            consist: Consist::tm_mmt(),
            nodes: Vec::new(),
            places: Vec::new(),
            mass_g: Vec::new(),
        };
        let mut kinds = Vec::new();
        let mut sized = Vec::new();
        for (&node, seen) in &self.units {
            let d = match seen {
                Seen::Described(d) => d,
                Seen::Twice { .. } => return Err(Refusal::DuplicateNode { node }),
                Seen::Unreadable(why) => {
                    let (kind, why) = (String::new(), Unfit::Unread(*why));
                    return Err(Refusal::BadUnit { node, kind, why });
                }
                Seen::Booted => return Err(Refusal::Undescribed { node }),
            };
            let (place, cars) = check_unit(node, d)?;
            for (i, k) in cars.iter().enumerate() {
                let tcu = TCU_BASE + place.car(i);
                let heard = self.tcus & 1u128.checked_shl(tcu as u32).unwrap_or(0) != 0;
                if *k == CarKind::Motor && !heard {
                    return Err(Refusal::TcuMissing {
                        node,
                        car: i + 1,
                        tcu,
                    });
                }
            }
            f.mass_g.extend(&d.mass_g[..cars.len()]);
            sized.push((place, cars.len()));
            f.nodes.push(node);
            f.places.push(place);
            kinds.push(d.kind.clone());
        }
        if f.mass_g.len() > MAX_CARS {
            return Err(Refusal::TooManyCars {
                cars: f.mass_g.len(),
            });
        }
        formation::check_apart(&sized)?;
        f.consist = Consist::parse(&kinds.join("+"))?;
        Ok(f)
    }
}

/// A unit's description checked: one unit of its kind, its place, a mass for each car.
fn check_unit(node: u8, d: &Described) -> Result<(Place, Vec<CarKind>), Refusal> {
    let bad = |why: Unfit| Refusal::BadUnit {
        node,
        kind: d.kind.clone(),
        why,
    };
    let c = Consist::parse(&d.kind).map_err(|e| bad(e.into()))?;
    let [one] = c.units() else {
        return Err(bad(Unfit::Units(c.units().len())));
    };
    let slot = usize::from(node.saturating_sub(EBCU_BASE));
    let place = Place::new(slot, d.first_car, one.len()).map_err(|e| bad(e.into()))?;
    let (cars, rest) = d.mass_g.split_at(one.len().min(MAX_CARS_PER_UNIT));
    if let Some(i) = cars.iter().position(|m| *m == 0) {
        return Err(bad(Unfit::NoMass(i + 1)));
    }
    if rest.iter().any(|m| *m != 0) {
        return Err(bad(Unfit::MassPast(one.len())));
    }
    Ok((place, one.kinds.clone()))
}

mod refusal;

pub use refusal::{Refusal, Unanswered, Unfit};

#[cfg(test)]
mod tests;
