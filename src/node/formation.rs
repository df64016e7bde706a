//! Where a unit sits on the wire (issue 31). A unit's identity is its **slot** (1-16: its EBCU
//! is node 15 + slot, its UnitBrakeCommand, NodeStatus and RailAdhesion are the slot's
//! instances) and its **first car slot** (1-32: its cars are the car instances from there,
//! each TCU node 31 + its car slot). Both are the unit's own, configured with it; its
//! **position** in the train is what inauguration gives it (the units in slot order).
//!
//! With a consist given (`--consist TM+MMT`) unit u is in slot u and its cars in the slots of
//! their positions, so the wire is the fixed consist's, instance for instance.

use crate::model::consist::{CarKind, Consist, MAX_CARS, MAX_CARS_PER_UNIT, MAX_UNITS};
use thiserror::Error;

/// A unit's place on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Place {
    /// 1-16.
    pub slot: usize,
    /// 1-32.
    pub first_car: usize,
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PlaceError {
    #[error("unit slot {slot}: expected 1 to {MAX_UNITS}")]
    Slot { slot: usize },
    #[error("unit in slot {slot}: its {cars} cars from car slot {first} pass car slot {MAX_CARS}")]
    Cars {
        slot: usize,
        first: usize,
        cars: usize,
    },
    #[error("a unit description of {0:#010x}: not a unit of 1 to {MAX_CARS_PER_UNIT} cars")]
    Packed(u32),
    #[error("units in slots {a} and {b} both claim car slot {car}")]
    Overlap { a: usize, b: usize, car: usize },
    #[error("two units in slot {slot}")]
    SlotTwice { slot: usize },
}

impl Place {
    /// A place for a unit of `cars` cars, checked.
    pub fn new(slot: usize, first_car: usize, cars: usize) -> Result<Self, PlaceError> {
        if !(1..=MAX_UNITS).contains(&slot) {
            return Err(PlaceError::Slot { slot });
        }
        if first_car < 1 || first_car + cars > MAX_CARS + 1 {
            return Err(PlaceError::Cars {
                slot,
                first: first_car,
                cars,
            });
        }
        Ok(Self { slot, first_car })
    }

    /// The car slot (1-based) of the unit's `k`-th car (0-based).
    pub fn car(&self, k: usize) -> usize {
        self.first_car + k
    }
}

/// The places of a consist given whole: unit u in slot u, each car in its position's slot.
pub fn fixed(c: &Consist) -> Vec<Place> {
    (c.units().iter().enumerate())
        .map(|(i, u)| Place {
            slot: i + 1,
            first_car: u.first + 1,
        })
        .collect()
}

/// Places that share no slot and no car slot.
pub fn check_apart(placed: &[(Place, usize)]) -> Result<(), PlaceError> {
    for (i, (a, na)) in placed.iter().enumerate() {
        for (b, nb) in placed.iter().skip(i + 1) {
            if a.slot == b.slot {
                return Err(PlaceError::SlotTwice { slot: a.slot });
            }
            let (lo, hi) = (a.first_car.max(b.first_car), (a.car(*na)).min(b.car(*nb)));
            if lo < hi {
                return Err(PlaceError::Overlap {
                    a: a.slot.min(b.slot),
                    b: a.slot.max(b.slot),
                    car: lo,
                });
            }
        }
    }
    Ok(())
}

/// A placed unit in 32 bits, as the CCU writes it into the vehicle (0x2210): slot, first car
/// slot, the number of cars and U_i (car k is bit k, 1 a motor car), a byte each.
pub fn pack(p: Place, kinds: &[CarKind]) -> u32 {
    let code =
        (kinds.iter().enumerate()).fold(0u32, |c, (k, kind)| c | (u32::from(kind.code()) << k));
    (p.slot as u32) | ((p.first_car as u32) << 8) | ((kinds.len() as u32) << 16) | (code << 24)
}

/// The placed unit of [`pack`], checked.
pub fn unpack(v: u32) -> Result<(Place, Vec<CarKind>), PlaceError> {
    let [slot, first, len, code] = v.to_le_bytes();
    let len = usize::from(len);
    if !(1..=MAX_CARS_PER_UNIT).contains(&len) || code >> len != 0 {
        return Err(PlaceError::Packed(v));
    }
    let kinds = (0..len)
        .map(|k| match (code >> k) & 1 {
            1 => CarKind::Motor,
            _ => CarKind::Trailer,
        })
        .collect();
    Ok((
        Place::new(usize::from(slot), usize::from(first), len)?,
        kinds,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fixed_consist_keeps_the_wire_of_its_positions() {
        let c = Consist::parse("TM+MMT+TMM").unwrap();
        let p = fixed(&c);
        assert_eq!(
            p,
            vec![
                Place {
                    slot: 1,
                    first_car: 1
                },
                Place {
                    slot: 2,
                    first_car: 3
                },
                Place {
                    slot: 3,
                    first_car: 6
                }
            ]
        );
        let sized: Vec<_> = p
            .iter()
            .zip(c.units())
            .map(|(p, u)| (*p, u.len()))
            .collect();
        assert_eq!(check_apart(&sized), Ok(()));
    }

    #[test]
    fn a_packed_unit_comes_back_and_a_bad_one_is_named() {
        let kinds = [CarKind::Motor, CarKind::Motor, CarKind::Trailer];
        let p = Place::new(2, 3, 3).unwrap();
        let v = pack(p, &kinds);
        assert_eq!(v, 0x0303_0302);
        assert_eq!(unpack(v), Ok((p, kinds.to_vec())));
        assert_eq!(unpack(0x0800_0102), Err(PlaceError::Packed(0x0800_0102)));
        assert_eq!(unpack(0x0005_0102), Err(PlaceError::Packed(0x0005_0102)));
        assert!(matches!(unpack(0x0004_1E02), Err(PlaceError::Cars { .. })));
        assert_eq!(Place::new(17, 1, 1), Err(PlaceError::Slot { slot: 17 }));
        assert_eq!(
            Place::new(9, 31, 3).unwrap_err().to_string(),
            "unit in slot 9: its 3 cars from car slot 31 pass car slot 32"
        );
    }

    #[test]
    fn places_that_share_a_slot_or_a_car_are_refused() {
        let p = |s, f| Place::new(s, f, 3).unwrap();
        assert_eq!(
            check_apart(&[(p(1, 1), 3), (p(2, 3), 3)]),
            Err(PlaceError::Overlap { a: 1, b: 2, car: 3 })
        );
        assert_eq!(
            check_apart(&[(p(3, 1), 3), (p(3, 10), 3)]),
            Err(PlaceError::SlotTwice { slot: 3 })
        );
        assert_eq!(check_apart(&[(p(1, 1), 3), (p(2, 4), 3)]), Ok(()));
    }
}
