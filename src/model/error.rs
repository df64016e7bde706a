//! Typed errors of the core. Every input error names what was wrong, the value it got and what
//! it expected, so that an engineer can fix a config or a consist without reading the code.

use thiserror::Error;

/// A consist string that cannot be a train.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConsistError {
    #[error("consist is empty: expected units such as `TM+MMT` or `[0,1]+[1,1,0]`")]
    Empty,
    #[error("consist `{input}`: unit {unit} is empty (check for `++` or a leading/trailing `+`)")]
    EmptyUnit { input: String, unit: usize },
    #[error(
        "consist `{input}`: unit {unit} has `{found}` at character {column}; expected T or M (or 0/1 inside [..])"
    )]
    BadCar {
        input: String,
        unit: usize,
        column: usize,
        found: String,
    },
    #[error("consist `{input}`: unit {unit} has {cars} cars; a unit has 1 to {max} cars")]
    UnitTooLong {
        input: String,
        unit: usize,
        cars: usize,
        max: usize,
    },
    #[error("consist `{input}`: {units} units; at most {max} units are supported")]
    TooManyUnits {
        input: String,
        units: usize,
        max: usize,
    },
    #[error("consist `{input}`: {cars} cars; at most {max} cars are supported")]
    TooManyCars {
        input: String,
        cars: usize,
        max: usize,
    },
}

/// A number as a person reads it: 1e308, not its 309 digits.
fn compact(s: String) -> String {
    let digits = s.chars().filter(char::is_ascii_digit).count();
    match s.parse::<f64>() {
        Ok(v) if digits > 15 && v.is_finite() => format!("{v:e}"),
        _ => s,
    }
}

/// A parameter that parsed but is not physically acceptable.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("config field `{field}` = {value}: expected {expected}")]
pub struct FieldError {
    pub field: String,
    pub value: String,
    pub expected: String,
}

impl FieldError {
    pub fn new(
        field: impl Into<String>,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> Self {
        Self {
            field: field.into(),
            value: compact(value.to_string()),
            expected: expected.into(),
        }
    }
}

/// A brake level name that is not one of the handle's positions.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("unknown brake level `{0}`; expected one of REL, 1N, 2N, 3N, 4N, 5N, 6N, 7N, EB")]
pub struct LevelError(pub String);
