//! Eqn (1): the target deceleration as a function of speed and brake level, from one table of
//! (speed, deceleration) points per level.

use crate::model::error::{FieldError, LevelError};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The brake handle positions of a driver's desk. `Release` is level 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BrakeLevel {
    Release,
    /// Service level 1…7 (1N…7N).
    Service(u8),
    Emergency,
}

impl BrakeLevel {
    pub const ALL_BRAKING: [BrakeLevel; 8] = [
        BrakeLevel::Service(1),
        BrakeLevel::Service(2),
        BrakeLevel::Service(3),
        BrakeLevel::Service(4),
        BrakeLevel::Service(5),
        BrakeLevel::Service(6),
        BrakeLevel::Service(7),
        BrakeLevel::Emergency,
    ];

    pub fn parse(s: &str) -> Result<Self, LevelError> {
        let t = s.trim().to_ascii_uppercase();
        match t.as_str() {
            "REL" | "RELEASE" | "0" => Ok(BrakeLevel::Release),
            "EB" | "EMERGENCY" => Ok(BrakeLevel::Emergency),
            _ => {
                let n = t.strip_suffix('N').unwrap_or(&t);
                match n.parse::<u8>() {
                    Ok(n @ 1..=7) => Ok(BrakeLevel::Service(n)),
                    _ => Err(LevelError(s.to_string())),
                }
            }
        }
    }

    pub fn is_braking(self) -> bool {
        self != BrakeLevel::Release
    }
}

impl fmt::Display for BrakeLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BrakeLevel::Release => f.write_str("REL"),
            BrakeLevel::Service(n) => write!(f, "{n}N"),
            BrakeLevel::Emergency => f.write_str("EB"),
        }
    }
}

impl std::str::FromStr for BrakeLevel {
    type Err = LevelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

impl Serialize for BrakeLevel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// In a file, exactly the documented spelling (`REL`, `1N` … `7N`, `EB`): one shape, one
/// meaning. The command line's `--level` also takes `7n` or ` EB `.
impl<'de> Deserialize<'de> for BrakeLevel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        let level = BrakeLevel::parse(&s).map_err(serde::de::Error::custom)?;
        if level.to_string() != s {
            return Err(serde::de::Error::custom(format!(
                "level `{s}`: expected exactly one of REL, 1N, 2N, 3N, 4N, 5N, 6N, 7N, EB (this is `{level}`)"
            )));
        }
        Ok(level)
    }
}

/// A (speed km/h, deceleration m/s²) table: linear between points, constant outside them.
/// Read as `[[v, a], …]`: a point of one or three numbers is an error, not a pair taken from
/// its first two.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<Vec<f64>>")]
pub struct Curve(pub Vec<[f64; 2]>);

/// A curve's point that is not a pair.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("point {point} has {numbers} numbers; expected pairs [speed km/h, value]")]
pub struct NotAPair {
    pub point: usize,
    pub numbers: usize,
}

impl TryFrom<Vec<Vec<f64>>> for Curve {
    type Error = NotAPair;
    fn try_from(points: Vec<Vec<f64>>) -> Result<Self, NotAPair> {
        points
            .iter()
            .enumerate()
            .map(|(point, p)| match p[..] {
                [v, y] => Ok([v, y]),
                _ => Err(NotAPair {
                    point,
                    numbers: p.len(),
                }),
            })
            .collect::<Result<_, _>>()
            .map(Curve)
    }
}

impl Curve {
    pub fn validate(&self, field: &str) -> Result<(), FieldError> {
        if self.0.is_empty() {
            return Err(FieldError::new(
                field,
                "[]",
                "at least one [speed_kmh, decel_mps2] point",
            ));
        }
        for (i, [v, a]) in self.0.iter().copied().enumerate() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FieldError::new(
                    format!("{field}[{i}][0]"),
                    v,
                    "a speed ≥ 0 km/h",
                ));
            }
            if !(a.is_finite() && (0.0..=5.0).contains(&a)) {
                return Err(FieldError::new(
                    format!("{field}[{i}][1]"),
                    a,
                    "a deceleration from 0 to 5 m/s²",
                ));
            }
            if i > 0 && v <= self.0[i - 1][0] {
                return Err(FieldError::new(
                    format!("{field}[{i}][0]"),
                    v,
                    format!(
                        "a speed above the previous point's {} km/h",
                        self.0[i - 1][0]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The deceleration at `v_kmh`. A validated curve is never empty; an empty one reads 0.
    pub fn at(&self, v_kmh: f64) -> f64 {
        let pts = self.0.as_slice();
        let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
            return 0.0;
        };
        if v_kmh <= first[0] {
            return first[1];
        }
        if v_kmh >= last[0] {
            return last[1];
        }
        // Tables have a handful of points: a linear scan beats a binary search here.
        for w in pts.windows(2) {
            let ([v0, a0], [v1, a1]) = (w[0], w[1]);
            if v_kmh <= v1 {
                return a0 + (a1 - a0) * (v_kmh - v0) / (v1 - v0);
            }
        }
        last[1]
    }

    pub fn scaled(&self, k: f64) -> Curve {
        Curve(self.0.iter().map(|[v, a]| [*v, a * k]).collect())
    }
}

/// One resolved curve per braking level: index 0…6 are 1N…7N, index 7 is EB.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakeCurves {
    levels: [Curve; 8],
}

impl BrakeCurves {
    pub fn new(levels: [Curve; 8]) -> Self {
        Self { levels }
    }

    pub fn curve(&self, level: BrakeLevel) -> Option<&Curve> {
        match level {
            BrakeLevel::Release => None,
            BrakeLevel::Service(n) => self.levels.get(usize::from(n).wrapping_sub(1)),
            BrakeLevel::Emergency => self.levels.get(7),
        }
    }

    /// Eqn (1): a_ref = f(v, bl). Release asks for nothing.
    pub fn target(&self, level: BrakeLevel, v_kmh: f64) -> f64 {
        self.curve(level).map_or(0.0, |c| c.at(v_kmh))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds() {
        let c = Curve(vec![[0.0, 1.2], [160.0, 1.2], [300.0, 1.0]]);
        assert_eq!(c.at(-5.0), 1.2);
        assert_eq!(c.at(100.0), 1.2);
        assert!((c.at(230.0) - 1.1).abs() < 1e-12);
        assert_eq!(c.at(400.0), 1.0);
    }

    #[test]
    fn levels_parse_and_print() {
        for s in ["REL", "1N", "7n", "EB", "eb", "3"] {
            let l = BrakeLevel::parse(s).unwrap();
            assert_eq!(BrakeLevel::parse(&l.to_string()).unwrap(), l);
        }
        assert!(BrakeLevel::parse("8N").is_err());
        assert!(BrakeLevel::parse("x").is_err());
    }

    #[test]
    fn non_increasing_speeds_are_named() {
        let c = Curve(vec![[0.0, 1.0], [100.0, 1.0], [90.0, 0.9]]);
        let e = c.validate("curves.7N").unwrap_err();
        assert_eq!(e.field, "curves.7N[2][0]");
        assert_eq!(e.value, "90");
    }
}
