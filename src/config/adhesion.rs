//! `[adhesion]`: the rail's adhesion and the cars' WSP, off unless `enabled = true`. Checked
//! like every other section (the field, its value and what was expected), and resolved into
//! the core's [`Adhesion`] with each car's braked weight and place in the train.

use super::validate::range;
use crate::model::adhesion::{Adhesion, MuCurve, Patch, Section};
use crate::model::consist::Consist;
use crate::model::curves::Curve;
use crate::model::error::FieldError;
use serde::{Deserialize, Serialize};

/// A named adhesion curve (docs/adhesion.md gives each one's source).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Rail {
    Dry,
    Wet,
    Low,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdhesionParams {
    /// Off by default: the paper's method, every car giving what it is asked.
    pub enabled: bool,
    /// The line's adhesion, a named curve (dry when neither is given)…
    #[serde(skip_serializing_if = "Option::is_none")]
    pub curve: Option<Rail>,
    /// …or `[[v_kmh, mu], …]`; not both.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table: Option<Curve>,
    /// η: the share of the adhesion limit a sliding car gets under its WSP.
    pub wsp_efficiency: f64,
    /// The share of a car's weight on braked axles (every axle of an EMU car is braked).
    pub braked_share: f64,
    /// A car's length, m: where each car is on the line behind the head.
    pub car_length_m: f64,
    /// Stretches of line with their own adhesion, m from the brake application.
    pub section: Vec<SectionParams>,
}

impl Default for AdhesionParams {
    fn default() -> Self {
        Self {
            enabled: false,
            curve: None,
            table: None,
            wsp_efficiency: 0.85,
            braked_share: 1.0,
            car_length_m: 25.0,
            section: Vec::new(),
        }
    }
}

impl AdhesionParams {
    /// Adhesion on, on the named line curve (`--rail`), in place of the file's curve or table.
    pub fn on_rail(&mut self, r: Rail) {
        self.curve = Some(r);
        self.table = None;
        self.enabled = true;
    }

    /// A scenario's patches of rail, added to the parameter set's; any turns adhesion on (on
    /// the set's line curve).
    pub fn lay(&mut self, patches: &[SectionParams]) {
        if !patches.is_empty() {
            self.enabled = true;
            self.section.extend_from_slice(patches);
        }
    }
}

/// `[[adhesion.section]]`: `from_m`, `to_m` and one of `curve`, `table` or `factor`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionParams {
    pub from_m: f64,
    pub to_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve: Option<Rail>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<Curve>,
    /// The line's adhesion times this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
}

fn named(r: Rail) -> MuCurve {
    match r {
        Rail::Dry => MuCurve::Dry,
        Rail::Wet => MuCurve::Wet,
        Rail::Low => MuCurve::Low,
    }
}

/// A μ table: speeds from 0 and rising, each μ above 0 and at most 1.
fn table(field: &str, t: &Curve) -> Result<MuCurve, FieldError> {
    let t = &t.0;
    if t.is_empty() {
        return Err(FieldError::new(
            field,
            "[]",
            "at least one [v_kmh, mu] point",
        ));
    }
    let mut last: Option<f64> = None;
    for (i, [v, mu]) in t.iter().copied().enumerate() {
        range(&format!("{field}[{i}][0]"), v, 0.0, 500.0, " km/h")?;
        if let Some(l) = last.filter(|l| v <= *l) {
            return Err(FieldError::new(
                format!("{field}[{i}][0]"),
                v,
                format!("a speed above the previous point's {l} km/h"),
            ));
        }
        if !(mu.is_finite() && mu > 0.0 && mu <= 1.0) {
            return Err(FieldError::new(
                format!("{field}[{i}][1]"),
                mu,
                "an adhesion coefficient above 0 and at most 1",
            ));
        }
        last = Some(v);
    }
    Ok(MuCurve::Table(Curve(t.clone())))
}

impl SectionParams {
    fn resolve(&self, i: usize) -> Result<Section, FieldError> {
        let f = |k: &str| format!("adhesion.section[{i}].{k}");
        // Negative: behind the point of application, where the rear cars start.
        range(&f("from_m"), self.from_m, -10_000.0, 100_000.0, " m")?;
        if !(self.to_m.is_finite() && self.to_m > self.from_m && self.to_m <= 100_000.0) {
            return Err(FieldError::new(
                f("to_m"),
                self.to_m,
                format!(
                    "a distance above from_m = {} m, at most 100000 m",
                    self.from_m
                ),
            ));
        }
        let patch = match (&self.curve, &self.table, self.factor) {
            (Some(c), None, None) => Patch::Curve(named(*c)),
            (None, Some(t), None) => Patch::Curve(table(&f("table"), t)?),
            (None, None, Some(k)) => {
                range(&f("factor"), k, 0.0, 2.0, "")?;
                Patch::Factor(k)
            }
            _ => {
                return Err(FieldError::new(
                    format!("adhesion.section[{i}]"),
                    "curve/table/factor",
                    "exactly one of curve, table or factor",
                ));
            }
        };
        Ok(Section {
            from_m: self.from_m,
            to_m: self.to_m,
            patch,
        })
    }
}

impl AdhesionParams {
    /// The core's adhesion model, `None` when off; each car's static mass in kg.
    pub fn resolve(
        &self,
        consist: &Consist,
        mass_kg: &[f64],
    ) -> Result<Option<Adhesion>, FieldError> {
        // Checked whether on or off: a file that turns it on later must not find it bad then.
        if !(self.wsp_efficiency.is_finite()
            && self.wsp_efficiency > 0.0
            && self.wsp_efficiency <= 1.0)
        {
            return Err(FieldError::new(
                "adhesion.wsp_efficiency",
                self.wsp_efficiency,
                "a share above 0 and at most 1 (a WSP's is typically 0.8-0.9)",
            ));
        }
        range("adhesion.braked_share", self.braked_share, 0.01, 1.0, "")?;
        range("adhesion.car_length_m", self.car_length_m, 5.0, 50.0, " m")?;
        let line = match (&self.table, self.curve) {
            (Some(t), None) => table("adhesion.table", t)?,
            (None, c) => named(c.unwrap_or(Rail::Dry)),
            (Some(_), Some(c)) => {
                return Err(FieldError::new(
                    "adhesion.curve",
                    format!("{c:?} with a table"),
                    "one of curve or table",
                ));
            }
        };
        let sections = self
            .section
            .iter()
            .enumerate()
            .map(|(i, s)| s.resolve(i))
            .collect::<Result<_, _>>()?;
        if !self.enabled {
            return Ok(None);
        }
        let g = crate::model::adhesion::G;
        Ok(Some(Adhesion {
            line,
            sections,
            wsp_efficiency: self.wsp_efficiency,
            braked_weight_n: mass_kg.iter().map(|m| m * g * self.braked_share).collect(),
            behind_head_m: (0..consist.cars())
                .map(|j| (j as f64 + 0.5) * self.car_length_m)
                .collect(),
        }))
    }
}
