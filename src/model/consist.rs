//! The marshalling of a train (paper §3.1): a chain of units, each a short 0/1 code array
//! (0 = trailer T, 1 = motor car M). The train's code array C is the concatenation of the units'
//! arrays U_i; cars are numbered 1…N from the front along C.

use crate::model::error::ConsistError;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// The paper stops at 3 cars a unit, 8 units and 24 cars; the rigs we serve run longer sets.
pub const MAX_CARS_PER_UNIT: usize = 4;
pub const MAX_UNITS: usize = 16;
pub const MAX_CARS: usize = 32;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CarKind {
    Trailer,
    Motor,
}

impl CarKind {
    /// The paper's code: 1 for a motor car, 0 for a trailer.
    pub fn code(self) -> u8 {
        match self {
            CarKind::Trailer => 0,
            CarKind::Motor => 1,
        }
    }
    pub fn letter(self) -> char {
        match self {
            CarKind::Trailer => 'T',
            CarKind::Motor => 'M',
        }
    }
}

/// One unit: its cars occupy `first .. first + kinds.len()` in the train's car order (0-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unit {
    pub first: usize,
    pub kinds: Vec<CarKind>,
}

impl Unit {
    /// U_i as the paper writes it.
    pub fn code(&self) -> Vec<u8> {
        self.kinds.iter().map(|k| k.code()).collect()
    }
    pub fn len(&self) -> usize {
        self.kinds.len()
    }
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }
    pub fn motors(&self) -> usize {
        self.kinds.iter().filter(|k| **k == CarKind::Motor).count()
    }
    /// Global 0-based car indices of this unit.
    pub fn cars(&self) -> std::ops::Range<usize> {
        self.first..self.first + self.kinds.len()
    }
}

/// A validated train: 1…16 units of 1…4 cars, at most 32 cars.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Consist {
    units: Vec<Unit>,
    kinds: Vec<CarKind>,
}

impl Consist {
    /// Parses `TM+MMT`, `tmm + m + mmt` or `[0,1]+[1,1,0]` (forms may be mixed unit by unit).
    pub fn parse(input: &str) -> Result<Self, ConsistError> {
        if input.trim().is_empty() {
            return Err(ConsistError::Empty);
        }
        let mut units = Vec::new();
        let mut kinds = Vec::new();
        let mut offset = 0usize; // char offset of the current part in `input`
        for (i, part) in input.split('+').enumerate() {
            let unit_no = i + 1;
            let unit = parse_unit(input, part, offset, unit_no)?;
            if unit.len() > MAX_CARS_PER_UNIT {
                return Err(ConsistError::UnitTooLong {
                    input: input.to_string(),
                    unit: unit_no,
                    cars: unit.len(),
                    max: MAX_CARS_PER_UNIT,
                });
            }
            units.push(Unit {
                first: kinds.len(),
                kinds: unit.clone(),
            });
            kinds.extend(unit);
            offset += part.chars().count() + 1;
        }
        if units.len() > MAX_UNITS {
            return Err(ConsistError::TooManyUnits {
                input: input.to_string(),
                units: units.len(),
                max: MAX_UNITS,
            });
        }
        if kinds.len() > MAX_CARS {
            return Err(ConsistError::TooManyCars {
                input: input.to_string(),
                cars: kinds.len(),
                max: MAX_CARS,
            });
        }
        Ok(Self { units, kinds })
    }

    /// The paper's Fig. 4 train, TM+MMT, built without parsing (it is the parameter default).
    pub fn tm_mmt() -> Self {
        use CarKind::{Motor as M, Trailer as T};
        Self {
            units: vec![
                Unit {
                    first: 0,
                    kinds: vec![T, M],
                },
                Unit {
                    first: 2,
                    kinds: vec![M, M, T],
                },
            ],
            kinds: vec![T, M, M, M, T],
        }
    }

    pub fn units(&self) -> &[Unit] {
        &self.units
    }
    /// Car kinds in train order.
    pub fn kinds(&self) -> &[CarKind] {
        &self.kinds
    }
    pub fn cars(&self) -> usize {
        self.kinds.len()
    }
    /// The paper's code array C.
    pub fn code(&self) -> Vec<u8> {
        self.kinds.iter().map(|k| k.code()).collect()
    }
    /// The unit (0-based) that car `car` (0-based) belongs to.
    pub fn unit_of(&self, car: usize) -> Option<usize> {
        self.units.iter().position(|u| u.cars().contains(&car))
    }
}

fn parse_unit(
    input: &str,
    part: &str,
    offset: usize,
    unit_no: usize,
) -> Result<Vec<CarKind>, ConsistError> {
    let lead = part.chars().take_while(|c| c.is_whitespace()).count();
    let body = part.trim();
    let empty = || ConsistError::EmptyUnit {
        input: input.to_string(),
        unit: unit_no,
    };
    let bad = |col: usize, found: &str| ConsistError::BadCar {
        input: input.to_string(),
        unit: unit_no,
        column: offset + lead + col + 1,
        found: found.to_string(),
    };
    if body.is_empty() {
        return Err(empty());
    }
    if let Some(rest) = body.strip_prefix('[') {
        let Some(inner) = rest.strip_suffix(']') else {
            return Err(bad(body.chars().count() - 1, "an unclosed `[`"));
        };
        if inner.trim().is_empty() {
            return Err(empty());
        }
        let mut kinds = Vec::new();
        let mut col = 1; // after '['
        for item in inner.split(',') {
            let ilead = item.chars().take_while(|c| c.is_whitespace()).count();
            match item.trim() {
                "0" => kinds.push(CarKind::Trailer),
                "1" => kinds.push(CarKind::Motor),
                "" => return Err(bad(col + ilead, "an empty code")),
                other => return Err(bad(col + ilead, other)),
            }
            col += item.chars().count() + 1;
        }
        return Ok(kinds);
    }
    body.chars()
        .enumerate()
        .map(|(col, c)| match c.to_ascii_uppercase() {
            'T' => Ok(CarKind::Trailer),
            'M' => Ok(CarKind::Motor),
            _ => Err(bad(col, &c.to_string())),
        })
        .collect()
}

impl fmt::Display for Consist {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, u) in self.units.iter().enumerate() {
            if i > 0 {
                f.write_str("+")?;
            }
            for k in &u.kinds {
                write!(f, "{}", k.letter())?;
            }
        }
        Ok(())
    }
}

impl std::str::FromStr for Consist {
    type Err = ConsistError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

impl Serialize for Consist {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Consist {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Consist::parse(&s).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letters_and_codes_agree() {
        let a = Consist::parse("TM+MMT").unwrap();
        let b = Consist::parse(" tm +  mmt ").unwrap();
        let c = Consist::parse("[0,1]+[1, 1, 0]").unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c);
        assert_eq!(a.code(), vec![0, 1, 1, 1, 0]);
        assert_eq!(a.units()[1].code(), vec![1, 1, 0]);
        assert_eq!(a.units()[1].first, 2);
        assert_eq!(a.to_string(), "TM+MMT");
    }

    #[test]
    fn the_default_is_what_parsing_gives() {
        assert_eq!(Consist::tm_mmt(), Consist::parse("TM+MMT").unwrap());
    }

    #[test]
    fn paper_r1_code_array() {
        let r1 = Consist::parse("TM+MT+TM+MT").unwrap();
        assert_eq!(r1.code(), vec![0, 1, 1, 0, 0, 1, 1, 0]);
        assert_eq!(r1.units().len(), 4);
    }

    #[test]
    fn errors_say_where() {
        match Consist::parse("TM++MT") {
            Err(ConsistError::EmptyUnit { unit: 2, .. }) => {}
            e => panic!("{e:?}"),
        }
        match Consist::parse("TM+MXT") {
            Err(ConsistError::BadCar {
                unit: 2,
                column: 5,
                found,
                ..
            }) => assert_eq!(found, "X"),
            e => panic!("{e:?}"),
        }
        match Consist::parse("[0,2]") {
            Err(ConsistError::BadCar {
                column: 4, found, ..
            }) => assert_eq!(found, "2"),
            e => panic!("{e:?}"),
        }
        assert!(matches!(
            Consist::parse("TMMMM"),
            Err(ConsistError::UnitTooLong { cars: 5, .. })
        ));
        let long = ["MM"; 17].join("+");
        assert!(matches!(
            Consist::parse(&long),
            Err(ConsistError::TooManyUnits { units: 17, .. })
        ));
        let cars = ["MMMM"; 9].join("+");
        assert!(matches!(
            Consist::parse(&cars),
            Err(ConsistError::TooManyCars { cars: 36, .. })
        ));
        assert!(matches!(Consist::parse("  "), Err(ConsistError::Empty)));
        assert!(matches!(
            Consist::parse("[]"),
            Err(ConsistError::EmptyUnit { .. })
        ));
    }
}
