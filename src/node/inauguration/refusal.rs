//! Why a train was not formed, and why a unit's self-description does not describe a unit.

use crate::model::consist::{MAX_CARS, MAX_UNITS};
use crate::model::error::ConsistError;
use crate::node::formation;
use thiserror::Error;

/// Why a train was not formed: each names the unit (by its EBCU's node-ID) or the count.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Refusal {
    #[error("two units answer as node {node}")]
    DuplicateNode { node: u8 },
    #[error("{units} units: a train has at most {MAX_UNITS}")]
    TooManyUnits { units: usize },
    #[error("{cars} cars: a train has at most {MAX_CARS}")]
    TooManyCars { cars: usize },
    #[error("node {node} describes itself as `{kind}`: {why}")]
    BadUnit { node: u8, kind: String, why: Unfit },
    #[error("node {node}: car {car} is a motor car and its TCU (node {tcu}) was not heard")]
    TcuMissing { node: u8, car: usize, tcu: usize },
    #[error("the units do not make a train: {0}")]
    Apart(#[from] formation::PlaceError),
    #[error("the units do not make a train: {0}")]
    Consist(#[from] ConsistError),
    #[error("every unit has left the bus")]
    NoUnits,
    /// Never judged so: a view is judged once every unit is described, twice or unreadable.
    #[error("node {node} has not described itself")]
    Undescribed { node: u8 },
    #[error("the vehicle (node {node}) did not take the train at {index:#06x}:{sub} ({})", match abort { Some(a) => format!("abort {a:#010x}"), None => "no answer".into() })]
    NotTaken {
        node: u8,
        index: u16,
        sub: u8,
        abort: Option<u32>,
    },
    #[error("car {car} of {consist} has no mass")]
    NoMass { car: usize, consist: String },
}

/// An event's cause carries the refusal as its text.
impl serde::Serialize for Refusal {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// A unit's self-description (0x2200) that a transfer did not bring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum Unanswered {
    #[error("its 0x2200:{sub} was refused (abort {abort:#010x})")]
    Aborted { sub: u8, abort: u32 },
    #[error("its 0x2200:{sub} was not answered")]
    Silent { sub: u8 },
}

/// Why a unit's self-description does not describe a unit.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Unfit {
    #[error(transparent)]
    Unread(#[from] Unanswered),
    #[error(transparent)]
    Kind(#[from] ConsistError),
    #[error("{0} units: a unit describes one")]
    Units(usize),
    #[error(transparent)]
    Place(#[from] formation::PlaceError),
    #[error("car {0} has no mass")]
    NoMass(usize),
    #[error("a mass past its {0} cars")]
    MassPast(usize),
}
