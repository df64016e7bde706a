//! The objects of inauguration (issue 31), in the manufacturer's segment: an EBCU's
//! self-description (0x2200, read-only), which the CCU reads by SDO, and the vehicle's train
//! directory (0x2210 and 0x2211, written in pre-operational, or in operational while the
//! vehicle stands), which the CCU writes before it starts the vehicle and at each re-formation.
//!
//! | index | sub | what | type |
//! | --- | --- | --- | --- |
//! | 0x2200 | 1 | the unit's kind (`MMT`) | VISIBLE_STRING, ≤ 4 |
//! | 0x2200 | 2 | its first car slot (1-32) | UNSIGNED8 |
//! | 0x2200 | 3-6 | car 1-4's dynamic mass, g (0: no such car) | UNSIGNED32 |
//! | 0x2210 | 0 | the units in the train (writing it ends a new directory) | UNSIGNED8 |
//! | 0x2210 | 1-16 | the unit at each position, packed (`formation::pack`) | UNSIGNED32 |
//! | 0x2211 | 1-32 | each car's dynamic mass by position, g | UNSIGNED32 |

use super::nmt::State;
use super::od::{Access, DataType, Entry, e};
use super::sdo::{Abort, Value};
use crate::model::consist::{CarKind, MAX_CARS, MAX_CARS_PER_UNIT, MAX_UNITS};
use crate::node::formation::Place;

pub const UNIT: u16 = 0x2200;
pub const TRAIN: u16 = 0x2210;
pub const TRAIN_MASS: u16 = 0x2211;

/// An EBCU's description of its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitObjects {
    pub kind: Value,
    pub first_car: u8,
    pub mass_g: [u32; MAX_CARS_PER_UNIT],
}

impl UnitObjects {
    /// A unit of `kinds` at `place`, its cars' dynamic masses `mass_kg`.
    pub fn of(kinds: &[CarKind], place: Place, mass_kg: &[f64]) -> Self {
        let kind: String = kinds.iter().map(|k| k.letter()).collect();
        let mut mass_g = [0u32; MAX_CARS_PER_UNIT];
        for (g, kg) in mass_g.iter_mut().zip(mass_kg) {
            *g = (kg * 1000.0).round().clamp(0.0, f64::from(u32::MAX)) as u32;
        }
        Self {
            kind: Value::of(kind.as_bytes()).unwrap_or_default(),
            first_car: u8::try_from(place.first_car).unwrap_or(0),
            mass_g,
        }
    }
}

/// The train the CCU wrote into the vehicle.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrainObjects {
    pub units: [u32; MAX_UNITS],
    pub mass_g: [u32; MAX_CARS],
    pub count: u8,
    /// A directory was completed (0x2210:0 written): the role takes it at its next tick.
    pub written: bool,
    /// The vehicle stands: the directory may change in operational too.
    pub standing: bool,
}

/// A node's objects of its own beside the common ones.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Own {
    #[default]
    None,
    Unit(UnitObjects),
    Train(TrainObjects),
}

fn u32s(v: u32) -> Result<Value, Abort> {
    Value::of(&v.to_le_bytes()).ok_or(Abort::LengthMismatch)
}

impl Own {
    /// Its entries, for the EDS.
    pub fn entries(&self) -> Vec<Entry> {
        use Access::{ReadOnly, ReadWrite};
        use DataType::{Unsigned8, Unsigned32, VisibleString};
        let mut v = Vec::new();
        match self {
            Own::None => {}
            Own::Unit(_) => {
                v.push(e(UNIT, 1, "Unit kind", VisibleString, ReadOnly));
                v.push(e(UNIT, 2, "First car slot", Unsigned8, ReadOnly));
                for s in 3..=6 {
                    v.push(e(UNIT, s, "Car dynamic mass (g)", Unsigned32, ReadOnly));
                }
            }
            Own::Train(_) => {
                v.push(e(TRAIN, 0, "Units in the train", Unsigned8, ReadWrite));
                for s in 1..=MAX_UNITS as u8 {
                    v.push(e(TRAIN, s, "Placed unit", Unsigned32, ReadWrite));
                }
                for s in 1..=MAX_CARS as u8 {
                    v.push(e(
                        TRAIN_MASS,
                        s,
                        "Car dynamic mass (g)",
                        Unsigned32,
                        ReadWrite,
                    ));
                }
            }
        }
        v
    }

    /// A read of one of its objects; `None`: not one of its.
    pub fn read(&self, index: u16, sub: u8) -> Option<Result<Value, Abort>> {
        let at = |a: &[u32], s: u8| match a.get(usize::from(s).wrapping_sub(1)) {
            Some(v) => u32s(*v),
            None => Err(Abort::NoSubIndex),
        };
        Some(match (self, index, sub) {
            (Own::Unit(_), UNIT, 0) => Value::of(&[6]).ok_or(Abort::LengthMismatch),
            (Own::Unit(u), UNIT, 1) => Ok(u.kind),
            (Own::Unit(u), UNIT, 2) => Value::of(&[u.first_car]).ok_or(Abort::LengthMismatch),
            (Own::Unit(u), UNIT, s) => at(&u.mass_g, s.wrapping_sub(2)),
            (Own::Train(t), TRAIN, 0) => Value::of(&[t.count]).ok_or(Abort::LengthMismatch),
            (Own::Train(t), TRAIN, s) => at(&t.units, s),
            (Own::Train(_), TRAIN_MASS, 0) => {
                Value::of(&[MAX_CARS as u8]).ok_or(Abort::LengthMismatch)
            }
            (Own::Train(t), TRAIN_MASS, s) => at(&t.mass_g, s),
            _ => return None,
        })
    }

    /// A write of one of its objects; `None`: not one of its.
    pub fn write(
        &mut self,
        index: u16,
        sub: u8,
        data: &[u8],
        state: State,
    ) -> Option<Result<(), Abort>> {
        let Own::Train(t) = self else {
            return match (self, index) {
                (Own::Unit(_), UNIT) => Some(Err(Abort::WriteOfReadOnly)),
                _ => None,
            };
        };
        if !matches!(index, TRAIN | TRAIN_MASS) {
            return None;
        }
        // The train changes at standstill only: in pre-operational, or standing.
        if state != State::PreOperational && !(state == State::Operational && t.standing) {
            return Some(Err(Abort::DeviceState));
        }
        Some(t.write(index, sub, data))
    }
}

impl TrainObjects {
    fn write(&mut self, index: u16, sub: u8, data: &[u8]) -> Result<(), Abort> {
        if (index, sub) == (TRAIN, 0) {
            let [n] = <[u8; 1]>::try_from(data).map_err(|_| Abort::LengthMismatch)?;
            if usize::from(n) > MAX_UNITS {
                return Err(Abort::ValueTooHigh);
            }
            self.count = n;
            self.written = n > 0;
            return Ok(());
        }
        let b = <[u8; 4]>::try_from(data).map_err(|_| Abort::LengthMismatch)?;
        let list: &mut [u32] = match index {
            TRAIN => &mut self.units,
            _ => &mut self.mass_g,
        };
        let slot = (usize::from(sub).checked_sub(1))
            .and_then(|i| list.get_mut(i))
            .ok_or(Abort::NoSubIndex)?;
        *slot = u32::from_le_bytes(b);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_unit_describes_itself_read_only_and_a_train_is_written_in_pre_operational() {
        let unit = Own::Unit(UnitObjects {
            kind: Value::of(b"MMT").unwrap(),
            first_car: 3,
            mass_g: [48_600_000, 48_600_000, 43_200_000, 0],
        });
        assert_eq!(unit.read(UNIT, 1).unwrap().unwrap().as_slice(), b"MMT");
        assert_eq!(unit.read(UNIT, 2).unwrap().unwrap().as_slice(), [3]);
        assert_eq!(
            unit.read(UNIT, 5).unwrap().unwrap().as_slice(),
            43_200_000u32.to_le_bytes()
        );
        assert_eq!(unit.read(UNIT, 7), Some(Err(Abort::NoSubIndex)));
        assert_eq!(unit.read(TRAIN, 0), None);
        assert_eq!(unit.entries().len(), 6);
        let mut train = Own::Train(TrainObjects::default());
        let w = |o: &mut Own, i, s, d: &[u8], st| o.write(i, s, d, st).unwrap();
        assert_eq!(
            w(&mut train, TRAIN, 1, &[1, 1, 2, 2], State::Operational),
            Err(Abort::DeviceState)
        );
        assert_eq!(
            w(&mut train, TRAIN, 1, &[1, 1, 2, 2], State::PreOperational),
            Ok(())
        );
        assert_eq!(
            w(&mut train, TRAIN, 17, &[0; 4], State::PreOperational),
            Err(Abort::NoSubIndex)
        );
        assert_eq!(
            w(&mut train, TRAIN, 0, &[17], State::PreOperational),
            Err(Abort::ValueTooHigh)
        );
        assert_eq!(w(&mut train, TRAIN, 0, &[1], State::PreOperational), Ok(()));
        let Own::Train(t) = &train else {
            unreachable!()
        };
        assert!(t.written);
        assert_eq!((t.count, t.units[0]), (1, 0x0202_0101));
        assert_eq!(train.entries().len(), 1 + 16 + 32);
    }
}
