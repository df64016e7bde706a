//! Which roles run in this process, and which fail when: the grammar of `--roles` and `--fault`,
//! and the roles built from them. A role left out is expected on the bus.

use super::ccu::Ccu;
use super::coupling::{self, TrainPlan};
use super::driver::Driver;
use super::ebcu::Ebcu;
use super::role::{NodeConfig, NodeError, Role, RoleId};
use super::scenario::Scenario;
use super::tcu::Tcu;
use super::vehicle::Vehicle;
use crate::model::consist::{CarKind, Consist};
use serde::Serialize;
use thiserror::Error;

/// A `--roles`, `--fault` or `--units` that does not fit the grammar or the consist.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Node(#[from] NodeError),
}

/// Which kinds of role run in this process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct RoleSet {
    pub driver: bool,
    pub ccu: bool,
    pub ebcu: bool,
    pub tcu: bool,
    pub vehicle: bool,
}

impl RoleSet {
    pub const ALL: RoleSet = RoleSet {
        driver: true,
        ccu: true,
        ebcu: true,
        tcu: true,
        vehicle: true,
    };
    pub const NONE: RoleSet = RoleSet {
        driver: false,
        ccu: false,
        ebcu: false,
        tcu: false,
        vehicle: false,
    };

    /// `ccu,ebcu,tcu,vehicle,driver` (any subset, any order).
    pub fn parse(s: &str) -> Result<Self, PlanError> {
        let mut r = RoleSet::NONE;
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            match part.to_ascii_lowercase().as_str() {
                "driver" => r.driver = true,
                "ccu" => r.ccu = true,
                "ebcu" => r.ebcu = true,
                "tcu" => r.tcu = true,
                "vehicle" => r.vehicle = true,
                "all" => r = RoleSet::ALL,
                other => {
                    return Err(PlanError::Usage(format!(
                        "--roles: unknown role `{other}`; expected a list of driver, ccu, ebcu, tcu, vehicle"
                    )));
                }
            }
        }
        Ok(r)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultMode {
    /// The node stops transmitting (it still receives).
    Silent,
    /// A TCU reports FAULT and gives no electric brake.
    Fault,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultSpec {
    pub role: RoleId,
    pub at_s: f64,
    pub mode: FaultMode,
}

fn fault_role(name: &str, index: Option<usize>) -> Result<RoleId, &'static str> {
    match (name.to_ascii_lowercase().as_str(), index) {
        ("driver", None) => Ok(RoleId::Driver),
        ("ccu", None) => Ok(RoleId::Ccu),
        ("vehicle", None) => Ok(RoleId::Vehicle),
        ("ebcu", Some(u)) if u >= 1 => Ok(RoleId::Ebcu(u)),
        ("tcu", Some(c)) if c >= 1 => Ok(RoleId::Tcu(c)),
        ("ebcu" | "tcu", _) => Err("ebcu and tcu need an index (unit or car number, from 1)"),
        _ => Err("unknown role"),
    }
}

/// `TIME[s]`: node time from 0 to a day, s.
pub fn node_time(t: &str) -> Result<f64, &'static str> {
    let t: f64 = t
        .trim_end_matches('s')
        .parse()
        .map_err(|_| "the time is not a number of seconds")?;
    if t.is_finite() && (0.0..=86_400.0).contains(&t) {
        Ok(t)
    } else {
        Err("the time is from 0 to 86400 s")
    }
}

/// `ROLE[:INDEX]`: `driver`, `ccu`, `vehicle`, `ebcu:U`, `tcu:C`.
pub fn role_of(who: &str) -> Result<RoleId, &'static str> {
    match who.split_once(':') {
        Some((n, i)) => fault_role(n, Some(i.parse().map_err(|_| "the index is not a number")?)),
        None => fault_role(who, None),
    }
}

impl FaultSpec {
    /// `ROLE[:INDEX]@TIME[s][:silent|:fault]`, e.g. `tcu:3@20s` (the TCU of car 3 reports FAULT
    /// from 20 s on node time), `ccu@20s` (the CCU falls silent), `ebcu:2@5s:silent`.
    /// A TCU fails as `fault` unless told `silent`; every other role falls silent.
    pub fn parse(s: &str) -> Result<Self, PlanError> {
        let bad = |why: &str| {
            PlanError::Usage(format!(
                "--fault `{s}`: {why}; expected ROLE[:INDEX]@TIME[s][:silent|:fault], e.g. tcu:3@20s or ccu@20s"
            ))
        };
        let (who, rest) = s.split_once('@').ok_or_else(|| bad("no `@TIME`"))?;
        let (time, mode) = match rest.split_once(':') {
            Some((t, m)) => (t, Some(m)),
            None => (rest, None),
        };
        let at_s = node_time(time).map_err(bad)?;
        let role = role_of(who).map_err(bad)?;
        let mode = match (mode, role) {
            (Some("silent"), _) => FaultMode::Silent,
            (Some("fault"), RoleId::Tcu(_)) => FaultMode::Fault,
            (Some("fault"), _) => {
                return Err(bad("only a TCU can report FAULT; other roles fall silent"));
            }
            (Some(_), _) => return Err(bad("the mode is `silent` or `fault`")),
            (None, RoleId::Tcu(_)) => FaultMode::Fault,
            (None, _) => FaultMode::Silent,
        };
        Ok(Self { role, at_s, mode })
    }

    /// Whether the consist has the role this fault names.
    fn check(&self, c: &Consist) -> Result<(), PlanError> {
        let why = match self.role {
            RoleId::Ebcu(u) if u > c.units().len() => {
                format!(
                    "unit {u} does not exist; consist {c} has units 1 to {}",
                    c.units().len()
                )
            }
            RoleId::Tcu(car) => match c.kinds().get(car - 1) {
                None => format!(
                    "car {car} does not exist; consist {c} has cars 1 to {}",
                    c.cars()
                ),
                Some(CarKind::Trailer) => {
                    format!("car {car} of consist {c} is a trailer (T); TCUs sit on motor cars (M)")
                }
                Some(CarKind::Motor) => return Ok(()),
            },
            _ => return Ok(()),
        };
        Err(PlanError::Usage(format!("--fault {}: {why}", self.role)))
    }
}

/// A role (or every role: `who` is `None`) that misses its ticks for a while, as on a host that
/// stalls: `ROLE[:INDEX]@TIME[s]:MS` or `all@TIME[s]:MS`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StallSpec {
    pub who: Option<RoleId>,
    pub at_s: f64,
    pub ms: f64,
}

impl StallSpec {
    pub fn parse(s: &str) -> Result<Self, PlanError> {
        let bad = |why: &str| {
            PlanError::Usage(format!(
                "--stall `{s}`: {why}; expected ROLE[:INDEX]@TIME[s]:MS or all@TIME[s]:MS, e.g. ccu@5s:100"
            ))
        };
        let (who, rest) = s.split_once('@').ok_or_else(|| bad("no `@TIME`"))?;
        let (time, ms) = rest.split_once(':').ok_or_else(|| bad("no `:MS`"))?;
        let at_s = node_time(time).map_err(bad)?;
        let ms: f64 = ms
            .parse()
            .map_err(|_| bad("the stall is not a number of milliseconds"))?;
        if !(ms.is_finite() && (1e-3..=600_000.0).contains(&ms)) {
            return Err(bad("the stall is from 0.001 to 600000 ms"));
        }
        let who = if who.eq_ignore_ascii_case("all") {
            None
        } else {
            Some(role_of(who).map_err(bad)?)
        };
        Ok(Self { who, at_s, ms })
    }

    /// Whether this stall holds `role`.
    pub fn holds(&self, role: RoleId) -> bool {
        self.who.is_none_or(|w| w == role)
    }
}

/// A role to run, with the time it falls silent (a fault injection), if it does.
type PlannedRole = (Box<dyn Role>, Option<f64>);

/// What runs in this process.
#[derive(Debug, Clone)]
pub struct Plan {
    pub roles: RoleSet,
    /// Units whose EBCU and TCUs run here (1-based); `None` = all.
    pub units: Option<Vec<usize>>,
    pub scenario: Scenario,
    pub faults: Vec<FaultSpec>,
    /// A train formed on the bus, and this process's units' places and couplings.
    pub train: TrainPlan,
}

impl Plan {
    fn silent(&self, r: RoleId) -> Option<f64> {
        self.faults
            .iter()
            .find(|f| f.role == r && f.mode == FaultMode::Silent)
            .map(|f| f.at_s)
    }

    fn units(&self, c: &Consist) -> Result<Vec<usize>, PlanError> {
        let Some(units) = &self.units else {
            return Ok((1..=c.units().len()).collect());
        };
        for &x in units {
            if x < 1 || x > c.units().len() {
                return Err(PlanError::Usage(format!(
                    "--units: unit {x} does not exist; consist {c} has units 1 to {}",
                    c.units().len()
                )));
            }
        }
        Ok(units.clone())
    }

    /// The roles, in the order driver, CCU, per unit its EBCU and TCUs, vehicle; each one that
    /// falls silent does so at its tick.
    pub fn build(&self, cfg: &NodeConfig) -> Result<Vec<Box<dyn Role>>, PlanError> {
        let planned = self.planned(cfg)?;
        let c = &cfg.model.consist;
        let fixed = super::formation::fixed(c);
        let placed: Vec<_> = (1..=c.units().len())
            .filter_map(|u| Some((self.train.place(u, &fixed)?, c.units().get(u - 1)?.len())))
            .collect();
        Ok(planned
            .into_iter()
            .map(|(mut r, silent)| {
                let slot = coupling::slot_of(r.id(), &placed);
                let uncoupled = slot.and_then(|s| self.train.uncoupled_at(s));
                let silent = match (silent, uncoupled) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                };
                if let Some(t) = silent {
                    r.core_mut().silent_from(cfg.tick_at(t));
                }
                if let Some(t) = slot.and_then(|s| self.train.coupled_at(s)) {
                    r.core_mut().powered_from(cfg.tick_at(t));
                }
                super::role::serve_rpdos(r.as_mut(), cfg);
                r
            })
            .collect())
    }

    fn planned(&self, cfg: &NodeConfig) -> Result<Vec<PlannedRole>, PlanError> {
        let c = &cfg.model.consist;
        let fixed = super::formation::fixed(c);
        if self.train.places.is_none() {
            // Placed units are checked by the role each fault names running here.
            for f in &self.faults {
                f.check(c)?;
            }
        }
        let mut roles: Vec<PlannedRole> = Vec::new();
        if self.roles.driver {
            let d = Driver::new(self.scenario.clone(), cfg)?;
            // The timeline's end is where the desk falls silent, as a log replayed by canplayer
            // ends: the two must agree.
            let end = self.scenario.end_s;
            let silent = self.silent(RoleId::Driver).map_or(end, |t| t.min(end));
            roles.push((Box::new(d), Some(silent)));
        }
        if self.roles.ccu {
            // With its own desk here, the CCU takes no rig's DriverCommand at all.
            let ccu = match self.train.auto {
                true => Ccu::forming(cfg)?,
                false => Ccu::new(cfg)?,
            };
            let ccu = ccu.with_own_desk(self.roles.driver);
            roles.push((Box::new(ccu), self.silent(RoleId::Ccu)));
        }
        for u in self.units(c)? {
            let place = self.train.place(u, &fixed).ok_or_else(|| {
                PlanError::Usage(format!("unit {u} of {c} has no place on the wire"))
            })?;
            if self.roles.ebcu {
                let id = RoleId::Ebcu(place.slot);
                roles.push((Box::new(Ebcu::placed(cfg, u, place)?), self.silent(id)));
            }
            let Some(unit) = c.units().get(u - 1).filter(|_| self.roles.tcu) else {
                continue;
            };
            for (slot, car) in unit.cars().enumerate() {
                if unit.kinds.get(slot) != Some(&CarKind::Motor) {
                    continue;
                }
                let n = place.car(slot);
                let fail = self
                    .faults
                    .iter()
                    .find(|f| f.role == RoleId::Tcu(n) && f.mode == FaultMode::Fault)
                    .map(|f| f.at_s);
                roles.push((
                    Box::new(Tcu::placed(cfg, car + 1, place, fail)?),
                    self.silent(RoleId::Tcu(n)),
                ));
            }
        }
        if self.roles.vehicle {
            let v = match self.train.auto {
                true => Vehicle::unformed(cfg)?,
                false => Vehicle::new(cfg)?,
            };
            roles.push((Box::new(v), self.silent(RoleId::Vehicle)));
        }
        if let Some(f) = self
            .faults
            .iter()
            .find(|f| !roles.iter().any(|(r, _)| r.id() == f.role))
        {
            return Err(PlanError::Usage(format!(
                "--fault {}: that role does not run in this process (see --roles and --units); a fault is injected into a role that runs here",
                f.role
            )));
        }
        Ok(roles)
    }
}

#[cfg(test)]
#[path = "tests/plan.rs"]
mod tests;
