//! How this process's units sit on a train formed on the bus (`run --consist auto`, issue 31):
//! each hosted unit's place on the wire (`--unit KIND@SLOT:FIRST_CAR`), and when a unit is
//! coupled (its EBCU and TCUs boot) or uncoupled (they fall silent): `--couple SLOT@TIME`,
//! `--uncouple SLOT@TIME`.

use super::formation::Place;
use super::role::RoleId;

/// Where the train comes from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Formation {
    /// A consist given whole, the parameter file's: every process knows it from the start.
    #[default]
    Given,
    /// The train forms on the bus (`--consist auto`): the CCU forms it, the vehicle takes it.
    OnTheBus,
}

/// The train side of a plan. The default is a consist given whole: no formation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrainPlan {
    pub formation: Formation,
    /// The place of each of the model's units (in its order); `None`: the slot of its position.
    pub places: Option<Vec<Place>>,
    /// (unit slot, node time s): the unit comes on the bus then.
    pub couples: Vec<(usize, f64)>,
    /// (unit slot, node time s): the unit falls silent then.
    pub uncouples: Vec<(usize, f64)>,
}

impl TrainPlan {
    /// The place of the model's unit `u` (1-based), given the fixed ones.
    pub fn place(&self, u: usize, fixed: &[Place]) -> Option<Place> {
        let list = self.places.as_deref().unwrap_or(fixed);
        list.get(u.wrapping_sub(1)).copied()
    }

    /// When a role of the unit in `slot` comes on the bus, if later than the start.
    pub fn coupled_at(&self, slot: usize) -> Option<f64> {
        self.couples.iter().find(|c| c.0 == slot).map(|c| c.1)
    }

    /// When a role of the unit in `slot` falls silent, if it is uncoupled.
    pub fn uncoupled_at(&self, slot: usize) -> Option<f64> {
        self.uncouples.iter().find(|c| c.0 == slot).map(|c| c.1)
    }
}

/// The unit slot a role belongs to, among `places` of units of `cars` cars each.
pub fn slot_of(role: RoleId, placed: &[(Place, usize)]) -> Option<usize> {
    match role {
        RoleId::Ebcu(s) => Some(s),
        RoleId::Tcu(c) => placed
            .iter()
            .find(|(p, n)| (p.first_car..p.first_car + n).contains(&c))
            .map(|(p, _)| p.slot),
        _ => None,
    }
}
