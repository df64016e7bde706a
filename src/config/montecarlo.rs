//! `[montecarlo]`: the distributions a Monte-Carlo study of stopping distances draws from, each
//! a normal or a uniform with bounds. A parameter the section leaves out is not drawn: it keeps
//! the parameter set's value.

use crate::model::error::FieldError;
use serde::{Deserialize, Serialize};

/// A distribution with bounds: `{ dist = "normal", mean, sd, min, max }` (drawn again until
/// it falls within the bounds, a truncated normal) or `{ dist = "uniform", min, max }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "lowercase", deny_unknown_fields)]
pub enum Dist {
    Normal {
        mean: f64,
        sd: f64,
        min: f64,
        max: f64,
    },
    Uniform {
        min: f64,
        max: f64,
    },
}

impl Dist {
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Dist::Normal { min, max, .. } | Dist::Uniform { min, max } => (min, max),
        }
    }

    fn validate(&self, field: &str) -> Result<(), FieldError> {
        let (min, max) = self.bounds();
        if !(min.is_finite() && max.is_finite() && min <= max) {
            return Err(FieldError::new(
                format!("{field}.max"),
                max,
                format!("a finite bound at least min = {min}"),
            ));
        }
        if let Dist::Normal { mean, sd, .. } = *self {
            if !(sd.is_finite() && sd > 0.0) {
                return Err(FieldError::new(
                    format!("{field}.sd"),
                    sd,
                    "a number above 0",
                ));
            }
            if !(mean.is_finite() && mean >= min && mean <= max) {
                return Err(FieldError::new(
                    format!("{field}.mean"),
                    mean,
                    format!("a number from min = {min} to max = {max}"),
                ));
            }
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonteCarloParams {
    /// Dead time τ, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_s: Option<Dist>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t1_s: Option<Dist>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t2_s: Option<Dist>,
    /// A factor on every brake curve's deceleration (1: as the set gives them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub curve_scale: Option<Dist>,
    /// A factor on every car's mass.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_scale: Option<Dist>,
    /// The line's adhesion, a flat μ: drawn, it turns `[adhesion]` on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu: Option<Dist>,
    /// ‰, uphill positive, over the whole stop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gradient_permille: Option<Dist>,
}

impl MonteCarloParams {
    /// The parameters drawn, by name, in the order of a draw's columns.
    pub fn named(&self) -> [(&'static str, Option<&Dist>); 7] {
        [
            ("tau_s", self.tau_s.as_ref()),
            ("t1_s", self.t1_s.as_ref()),
            ("t2_s", self.t2_s.as_ref()),
            ("curve_scale", self.curve_scale.as_ref()),
            ("mass_scale", self.mass_scale.as_ref()),
            ("mu", self.mu.as_ref()),
            ("gradient_permille", self.gradient_permille.as_ref()),
        ]
    }

    pub fn is_empty(&self) -> bool {
        self.named().iter().all(|(_, d)| d.is_none())
    }

    /// Every distribution's own consistency; the values it draws are checked as the
    /// parameters they become, draw by draw.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, d) in self.named() {
            if let Some(d) = d {
                d.validate(&format!("montecarlo.{name}"))?;
            }
        }
        Ok(())
    }
}
