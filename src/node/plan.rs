//! Which roles run in this process, and which fail when, and the roles built from them,
//! checked against the consist. A role left out is expected on the bus. (The text a person
//! writes these in is `config::grammar`'s and cli's.)

use super::ccu::Ccu;
use super::coupling::{self, Formation, TrainPlan};
use super::driver::Driver;
use super::ebcu::Ebcu;
use super::role::{NodeConfig, NodeError, Role, RoleId};
use super::scenario::Scenario;
use super::tcu::Tcu;
use super::vehicle::Vehicle;
use crate::model::consist::{CarKind, Consist};
use serde::Serialize;
use thiserror::Error;

/// A unit or car the plan names that the consist does not have.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Missing {
    #[error("unit {unit} does not exist; consist {consist} has units 1 to {units}")]
    Unit {
        unit: usize,
        consist: String,
        units: usize,
    },
    #[error("car {car} does not exist; consist {consist} has cars 1 to {cars}")]
    Car {
        car: usize,
        consist: String,
        cars: usize,
    },
    #[error("car {car} of consist {consist} is a trailer (T); TCUs sit on motor cars (M)")]
    Trailer { car: usize, consist: String },
}

/// A plan that does not fit the consist or this process.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// A fault on a role the consist does not have.
    #[error("{role}: {missing}")]
    Fault { role: RoleId, missing: Missing },
    /// A unit to run here that the consist does not have.
    #[error("{0}")]
    Units(Missing),
    /// A fault on a role that does not run in this process.
    #[error(
        "{0}: that role does not run in this process; a fault is injected into a role that runs here"
    )]
    NotHere(RoleId),
    #[error("unit {unit} of {consist} has no place on the wire")]
    Unplaced { unit: usize, consist: String },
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

impl FaultSpec {
    /// Whether the consist has the role this fault names.
    fn check(&self, c: &Consist) -> Result<(), PlanError> {
        let consist = c.to_string();
        let missing = match self.role {
            RoleId::Ebcu(unit) if unit > c.units().len() => Missing::Unit {
                unit,
                consist,
                units: c.units().len(),
            },
            RoleId::Tcu(car) => match car.checked_sub(1).and_then(|i| c.kinds().get(i)) {
                None => Missing::Car {
                    car,
                    consist,
                    cars: c.cars(),
                },
                Some(CarKind::Trailer) => Missing::Trailer { car, consist },
                Some(CarKind::Motor) => return Ok(()),
            },
            _ => return Ok(()),
        };
        Err(PlanError::Fault {
            role: self.role,
            missing,
        })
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
                return Err(PlanError::Units(Missing::Unit {
                    unit: x,
                    consist: c.to_string(),
                    units: c.units().len(),
                }));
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
            let ccu = match self.train.formation {
                Formation::OnTheBus => Ccu::forming(cfg)?,
                Formation::Given => Ccu::new(cfg)?,
            };
            let ccu = ccu.with_own_desk(self.roles.driver);
            roles.push((Box::new(ccu), self.silent(RoleId::Ccu)));
        }
        for u in self.units(c)? {
            let place = self
                .train
                .place(u, &fixed)
                .ok_or_else(|| PlanError::Unplaced {
                    unit: u,
                    consist: c.to_string(),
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
            let v = match self.train.formation {
                Formation::OnTheBus => Vehicle::unformed(cfg)?,
                Formation::Given => Vehicle::new(cfg)?,
            };
            roles.push((Box::new(v), self.silent(RoleId::Vehicle)));
        }
        if let Some(f) = self
            .faults
            .iter()
            .find(|f| !roles.iter().any(|(r, _)| r.id() == f.role))
        {
            return Err(PlanError::NotHere(f.role));
        }
        Ok(roles)
    }
}

#[cfg(test)]
#[path = "tests/plan.rs"]
mod tests;
