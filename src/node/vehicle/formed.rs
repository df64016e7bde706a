//! The vehicle on a train formed on the bus (`--consist auto`): it hears every unit slot and
//! every car slot from the start (its port's filter is fixed), and takes the train the CCU
//! writes into its dictionary (`canopen::own`, 0x2210 and 0x2211): the consist, each unit's
//! place and each car's mass. Each train it takes starts a new stop from v0, as a rig puts
//! the re-formed train back at speed.

use super::{MotorIn, UnitIn, Vehicle};
use crate::model::Model;
use crate::model::consist::{CarKind, Consist};
use crate::model::dynamics::Motion;
use crate::node::canopen::own::{Own, TrainObjects};
use crate::node::formation::{self, Place};
use crate::node::inauguration::Refusal;
use crate::node::role::{NodeConfig, NodeError, Tick};
use crate::node::{Cause, Watched, ids};
use crate::wire::sig;
use std::sync::Arc;

impl Vehicle {
    /// The vehicle of a train still to form: every slot heard, none placed, and its train
    /// directory open to the CCU's writes.
    pub fn unformed(cfg: &NodeConfig) -> Result<Self, NodeError> {
        if cfg.model.adhesion.is_some() {
            return Err(NodeError::Unsupported {
                what: "adhesion on a train formed on the bus",
            });
        }
        let mut v = Self::new(cfg)?;
        v.units = (1..=sig::unit_brake_command::IDS.len())
            .map(|slot| {
                Ok(UnitIn {
                    rx: Watched::new(
                        ids::message(ids::unit_command(slot), "UnitBrakeCommand")?,
                        cfg,
                    ),
                    first: 0,
                    len: 0,
                    pressure: [0.0; 4],
                    emergency: false,
                    placed: false,
                })
            })
            .collect::<Result<_, NodeError>>()?;
        v.motors = (1..=sig::electric_brake_feedback::IDS.len())
            .map(|car| {
                Ok(MotorIn {
                    car: 0,
                    rx: Watched::new(
                        ids::message(ids::feedback(car), "ElectricBrakeFeedback")?,
                        cfg,
                    ),
                    achieved_n: 0.0,
                    placed: false,
                })
            })
            .collect::<Result<_, NodeError>>()?;
        if let Some(co) = &mut v.core.co {
            co.describe(Own::Train(TrainObjects::default()));
        }
        Ok(v)
    }

    /// The train the CCU wrote: placed, massed, and a new stop from v0. A directory that does
    /// not make a train is refused, and the train in force kept.
    pub(super) fn take_train(&mut self, k: Tick, t: &TrainObjects) {
        match train_of(t, &self.model) {
            Ok((model, places)) => {
                let consist = model.consist.to_string();
                self.place(&model, &places);
                self.model = Arc::new(model);
                self.motion = Motion::new(self.v0_kmh / 3.6);
                self.applied_at = None;
                self.standstill = false;
                self.a_total = 0.0;
                self.core.event(k, Cause::TrainTaken { consist });
            }
            Err(why) => self.core.event(k, Cause::FormationRefused { why }),
        }
    }

    fn place(&mut self, model: &Model, places: &[Place]) {
        let cars = model.consist.cars();
        self.electric = vec![0.0; cars];
        self.pneumatic = vec![0.0; cars];
        for u in &mut self.units {
            u.placed = false;
        }
        for m in &mut self.motors {
            m.placed = false;
        }
        for (u, p) in model.consist.units().iter().zip(places) {
            if let Some(slot) = self.units.get_mut(p.slot - 1) {
                (slot.first, slot.len, slot.placed) = (u.first, u.len(), true);
                slot.emergency = false;
            }
            for (i, kind) in u.kinds.iter().enumerate() {
                if let (CarKind::Motor, Some(m)) = (kind, self.motors.get_mut(p.car(i) - 1)) {
                    (m.car, m.placed) = (u.first + i, true);
                }
            }
        }
    }
}

/// The model and places of a written directory, checked.
fn train_of(t: &TrainObjects, template: &Model) -> Result<(Model, Vec<Place>), Refusal> {
    let units = t.units.get(..usize::from(t.count)).unwrap_or(&[]);
    let mut kinds = Vec::new();
    let mut places = Vec::new();
    let mut sized = Vec::new();
    for v in units {
        let (p, k) = formation::unpack(*v)?;
        sized.push((p, k.len()));
        places.push(p);
        kinds.push(k.iter().map(|c| c.letter()).collect::<String>());
    }
    formation::check_apart(&sized)?;
    let consist = Consist::parse(&kinds.join("+"))?;
    let mass: Vec<f64> = (t.mass_g.iter().take(consist.cars()))
        .map(|g| f64::from(*g) / 1000.0)
        .collect();
    if let Some(i) = mass.iter().position(|m| *m <= 0.0) {
        let consist = consist.to_string();
        return Err(Refusal::NoMass {
            car: i + 1,
            consist,
        });
    }
    let model = Model {
        total_mass_dyn_kg: mass.iter().sum(),
        mass_dyn_kg: mass,
        consist,
        ..template.clone()
    };
    Ok((model, places))
}
