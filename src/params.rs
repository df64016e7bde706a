//! The parameter file (TOML): what an engineer writes, its defaults, and its validation. Every
//! section defaults to the `paper-tm-mmt` values, so a file needs only what differs. Unknown keys
//! are errors. `Params::model` turns a validated file into the resolved [`Model`].

use crate::consist::{CarKind, Consist};
use crate::curves::{BrakeCurves, BrakeLevel, Curve};
use crate::cylinder::Cylinder;
use crate::dynamics::{GradientSection, Resistance};
use crate::error::{ConfigError, FieldError};
use crate::traction::ElectricBrake;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Free text: where the numbers come from.
    pub description: String,
    pub consist: Consist,
    pub run: RunParams,
    pub mass: MassParams,
    pub response: ResponseParams,
    pub resistance: ResistanceParams,
    pub curves: CurveParams,
    pub electric: ElectricBrake,
    pub cylinder: Cylinder,
    pub load: LoadParams,
}

/// The named passenger loads, as static mass added to every car, t.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadParams {
    #[serde(rename = "AW0")]
    pub aw0_t: f64,
    #[serde(rename = "AW1")]
    pub aw1_t: f64,
    #[serde(rename = "AW2")]
    pub aw2_t: f64,
    #[serde(rename = "AW3")]
    pub aw3_t: f64,
}

impl Default for LoadParams {
    // Placeholders for a high-speed EMU (about 80 kg a passenger): empty, seated, 4/m² and
    // 6/m² standing. A fleet's own figures belong in its parameter file.
    fn default() -> Self {
        Self {
            aw0_t: 0.0,
            aw1_t: 6.0,
            aw2_t: 9.0,
            aw3_t: 12.0,
        }
    }
}

impl LoadParams {
    /// The added mass of `AW0`…`AW3`, t a car.
    pub fn named(&self, name: &str) -> Option<f64> {
        match name.trim().to_ascii_uppercase().as_str() {
            "AW0" => Some(self.aw0_t),
            "AW1" => Some(self.aw1_t),
            "AW2" => Some(self.aw2_t),
            "AW3" => Some(self.aw3_t),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunParams {
    pub level: BrakeLevel,
    pub v0_kmh: f64,
    pub dt_s: f64,
    /// A run that has not stopped by then ends, and says so.
    pub t_max_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MassParams {
    pub motor_t: f64,
    pub trailer_t: f64,
    /// Rotating-mass factor γ: M_dyn = M·(1+γ).
    pub gamma: f64,
    pub overrides: Vec<CarMass>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarMass {
    /// 1-based car number along the consist.
    pub car: usize,
    pub mass_t: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ResponseParams {
    pub tau_s: f64,
    pub t1_s: f64,
    pub t2_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ResistanceParams {
    pub a_kn: f64,
    pub b_kn_per_kmh: f64,
    pub c_kn_per_kmh2: f64,
    /// ‰, uphill positive; holds from the brake application to the first profile section.
    pub gradient_permille: f64,
    /// Changes of gradient along the stop, by distance from the brake application.
    pub gradient_profile: Vec<GradientSection>,
}

/// One table per level. 1N…6N default to n/7 of the 7N table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CurveParams {
    #[serde(rename = "1N", skip_serializing_if = "Option::is_none")]
    pub n1: Option<Curve>,
    #[serde(rename = "2N", skip_serializing_if = "Option::is_none")]
    pub n2: Option<Curve>,
    #[serde(rename = "3N", skip_serializing_if = "Option::is_none")]
    pub n3: Option<Curve>,
    #[serde(rename = "4N", skip_serializing_if = "Option::is_none")]
    pub n4: Option<Curve>,
    #[serde(rename = "5N", skip_serializing_if = "Option::is_none")]
    pub n5: Option<Curve>,
    #[serde(rename = "6N", skip_serializing_if = "Option::is_none")]
    pub n6: Option<Curve>,
    #[serde(rename = "7N")]
    pub n7: Curve,
    #[serde(rename = "EB")]
    pub eb: Curve,
}

// The defaults are the paper's Fig. 4 instance (`paper-tm-mmt`), as the issue fixes it.
impl Default for Params {
    fn default() -> Self {
        Self {
            description: String::new(),
            consist: Consist::tm_mmt(),
            run: RunParams::default(),
            mass: MassParams::default(),
            response: ResponseParams::default(),
            resistance: ResistanceParams::default(),
            curves: CurveParams::default(),
            electric: ElectricBrake::default(),
            cylinder: Cylinder::default(),
            load: LoadParams::default(),
        }
    }
}
impl Default for RunParams {
    fn default() -> Self {
        Self {
            level: BrakeLevel::Emergency,
            v0_kmh: 300.0,
            dt_s: 0.01,
            t_max_s: 600.0,
        }
    }
}
impl Default for MassParams {
    fn default() -> Self {
        Self {
            motor_t: 50.0,
            trailer_t: 48.0,
            gamma: 0.0,
            overrides: Vec::new(),
        }
    }
}
impl Default for ResponseParams {
    fn default() -> Self {
        Self {
            tau_s: 0.3,
            t1_s: 0.5,
            t2_s: 0.5,
        }
    }
}
impl Default for ResistanceParams {
    fn default() -> Self {
        Self {
            a_kn: 0.8,
            b_kn_per_kmh: 0.009,
            c_kn_per_kmh2: 0.00045,
            gradient_permille: 0.0,
            gradient_profile: Vec::new(),
        }
    }
}
impl Default for CurveParams {
    fn default() -> Self {
        Self {
            n1: None,
            n2: None,
            n3: None,
            n4: None,
            n5: None,
            n6: None,
            n7: Curve(vec![[0.0, 1.0], [160.0, 1.0], [300.0, 0.8]]),
            eb: Curve(vec![[0.0, 1.2], [160.0, 1.2], [300.0, 1.0]]),
        }
    }
}
impl Default for ElectricBrake {
    fn default() -> Self {
        Self {
            max_force_kn: 100.0,
            max_power_kw: 7000.0,
            fade_start_kmh: 8.0,
            fade_end_kmh: 3.0,
            eb_uses_electric: true,
        }
    }
}
impl Default for Cylinder {
    fn default() -> Self {
        Self {
            count: 8,
            pad_friction: 0.35,
            leverage: 4.0,
            efficiency: 0.95,
            area_m2: 0.03,
            spring_force_n: 878.19,
        }
    }
}

/// The resolved, validated model the core runs on. Masses are per car, in kg, already dynamic.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub consist: Consist,
    pub mass_dyn_kg: Vec<f64>,
    pub total_mass_dyn_kg: f64,
    pub curves: BrakeCurves,
    pub tau_s: f64,
    pub t1_s: f64,
    pub t2_s: f64,
    pub resistance: Resistance,
    pub electric: ElectricBrake,
    pub cylinder: Cylinder,
}

/// Checks `lo ≤ x ≤ hi` (and finiteness) and names the field when it is not.
fn range(field: &str, x: f64, lo: f64, hi: f64, unit: &str) -> Result<(), FieldError> {
    if x.is_finite() && x >= lo && x <= hi {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            x,
            format!("a number from {lo} to {hi}{unit}"),
        ))
    }
}

/// Checks `lo < x ≤ hi`.
fn positive(field: &str, x: f64, hi: f64, unit: &str) -> Result<(), FieldError> {
    if x.is_finite() && x > 0.0 && x <= hi {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            x,
            format!("a number above 0 and at most {hi}{unit}"),
        ))
    }
}

impl Params {
    /// Parses a parameter file. Unknown keys and wrong types are errors that name the key.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let p: Params = toml::from_str(text)?;
        p.validate()?;
        Ok(p)
    }

    /// The same, from the JSON that `emu-brake config --json` prints.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let p: Params = serde_json::from_str(text).map_err(|e| ConfigError::Json(e.to_string()))?;
        p.validate()?;
        Ok(p)
    }

    /// The fully resolved file: every default filled in, every level's table written out.
    pub fn to_resolved_toml(&self) -> String {
        let mut p = self.clone();
        let n7 = p.curves.n7.clone();
        for (n, slot) in p.curves.service_mut().into_iter().enumerate() {
            if slot.is_none() {
                *slot = Some(n7.scaled((n + 1) as f64 / 7.0));
            }
        }
        toml::to_string(&p).unwrap_or_else(|e| format!("# could not serialise: {e}\n"))
    }

    pub fn validate(&self) -> Result<(), FieldError> {
        let r = &self.run;
        positive("run.v0_kmh", r.v0_kmh, 500.0, " km/h")?;
        range("run.dt_s", r.dt_s, 1e-4, 0.1, " s")?;
        positive("run.t_max_s", r.t_max_s, 86_400.0, " s")?;

        let m = &self.mass;
        positive("mass.motor_t", m.motor_t, 200.0, " t")?;
        positive("mass.trailer_t", m.trailer_t, 200.0, " t")?;
        range("mass.gamma", m.gamma, 0.0, 1.0, "")?;
        let cars = self.consist.cars();
        for (i, o) in m.overrides.iter().enumerate() {
            if o.car < 1 || o.car > cars {
                return Err(FieldError::new(
                    format!("mass.overrides[{i}].car"),
                    o.car,
                    format!(
                        "a car number from 1 to {cars} (the consist {})",
                        self.consist
                    ),
                ));
            }
            positive(
                &format!("mass.overrides[{i}].mass_t"),
                o.mass_t,
                200.0,
                " t",
            )?;
        }

        let s = &self.response;
        range("response.tau_s", s.tau_s, 0.0, 30.0, " s")?;
        range("response.t1_s", s.t1_s, 0.0, 30.0, " s")?;
        range("response.t2_s", s.t2_s, 0.0, 30.0, " s")?;

        let w = &self.resistance;
        range("resistance.a_kn", w.a_kn, 0.0, 1000.0, " kN")?;
        range(
            "resistance.b_kn_per_kmh",
            w.b_kn_per_kmh,
            0.0,
            100.0,
            " kN/(km/h)",
        )?;
        range(
            "resistance.c_kn_per_kmh2",
            w.c_kn_per_kmh2,
            0.0,
            10.0,
            " kN/(km/h)²",
        )?;
        range(
            "resistance.gradient_permille",
            w.gradient_permille,
            -100.0,
            100.0,
            " ‰",
        )?;
        let mut last = 0.0;
        for (i, g) in w.gradient_profile.iter().enumerate() {
            let field = format!("resistance.gradient_profile[{i}].from_m");
            if !(g.from_m.is_finite() && g.from_m >= 0.0 && (i == 0 || g.from_m > last)) {
                return Err(FieldError::new(
                    field,
                    g.from_m,
                    format!("a distance ≥ 0 m and above the previous section's {last} m"),
                ));
            }
            last = g.from_m;
            range(
                &format!("resistance.gradient_profile[{i}].permille"),
                g.permille,
                -100.0,
                100.0,
                " ‰",
            )?;
        }

        for (name, curve) in self.curves.named() {
            curve.validate(&format!("curves.{name}"))?;
        }

        let e = &self.electric;
        range("electric.max_force_kn", e.max_force_kn, 0.0, 1000.0, " kN")?;
        range(
            "electric.max_power_kw",
            e.max_power_kw,
            0.0,
            50_000.0,
            " kW",
        )?;
        range(
            "electric.fade_start_kmh",
            e.fade_start_kmh,
            0.0,
            100.0,
            " km/h",
        )?;
        range("electric.fade_end_kmh", e.fade_end_kmh, 0.0, 100.0, " km/h")?;
        if e.fade_end_kmh > e.fade_start_kmh {
            return Err(FieldError::new(
                "electric.fade_end_kmh",
                e.fade_end_kmh,
                format!(
                    "a speed at or below electric.fade_start_kmh = {} km/h (the fade runs down to it)",
                    e.fade_start_kmh
                ),
            ));
        }

        let c = &self.cylinder;
        if c.count == 0 || c.count > 64 {
            return Err(FieldError::new(
                "cylinder.count",
                c.count,
                "a whole number from 1 to 64",
            ));
        }
        positive("cylinder.pad_friction", c.pad_friction, 1.0, "")?;
        positive("cylinder.leverage", c.leverage, 50.0, "")?;
        positive("cylinder.efficiency", c.efficiency, 1.0, "")?;
        positive("cylinder.area_m2", c.area_m2, 1.0, " m²")?;
        range("cylinder.spring_force_n", c.spring_force_n, 0.0, 1e5, " N")?;
        let l = &self.load;
        for (name, x) in [
            ("load.AW0", l.aw0_t),
            ("load.AW1", l.aw1_t),
            ("load.AW2", l.aw2_t),
            ("load.AW3", l.aw3_t),
        ] {
            range(name, x, 0.0, 100.0, " t a car")?;
        }
        Ok(())
    }

    /// Validates and resolves the file into the model the core runs on.
    pub fn model(&self) -> Result<Model, ConfigError> {
        self.model_loaded(0.0)
    }

    /// The model with `added_t` of passenger load on every car (it does not rotate: it adds to
    /// M_dyn without γ).
    pub fn model_loaded(&self, added_t: f64) -> Result<Model, ConfigError> {
        self.validate()?;
        range("load", added_t, 0.0, 100.0, " t a car")?;
        let m = &self.mass;
        let mut mass_dyn_kg: Vec<f64> = self
            .consist
            .kinds()
            .iter()
            .map(|k| match k {
                CarKind::Motor => m.motor_t,
                CarKind::Trailer => m.trailer_t,
            })
            .collect();
        for o in &m.overrides {
            if let Some(slot) = mass_dyn_kg.get_mut(o.car - 1) {
                *slot = o.mass_t;
            }
        }
        for x in &mut mass_dyn_kg {
            *x = (*x * (1.0 + m.gamma) + added_t) * 1000.0;
        }
        let n7 = &self.curves.n7;
        let service = self.curves.service();
        let level = |n: usize| -> Curve {
            service
                .get(n)
                .copied()
                .flatten()
                .cloned()
                .unwrap_or_else(|| n7.scaled((n + 1) as f64 / 7.0))
        };
        let curves = BrakeCurves::new([
            level(0),
            level(1),
            level(2),
            level(3),
            level(4),
            level(5),
            n7.clone(),
            self.curves.eb.clone(),
        ]);
        let w = &self.resistance;
        let mut gradient = vec![GradientSection {
            from_m: 0.0,
            permille: w.gradient_permille,
        }];
        gradient.extend(w.gradient_profile.iter().copied());
        Ok(Model {
            consist: self.consist.clone(),
            total_mass_dyn_kg: mass_dyn_kg.iter().sum(),
            mass_dyn_kg,
            curves,
            tau_s: self.response.tau_s,
            t1_s: self.response.t1_s,
            t2_s: self.response.t2_s,
            resistance: Resistance {
                a_kn: w.a_kn,
                b_kn_per_kmh: w.b_kn_per_kmh,
                c_kn_per_kmh2: w.c_kn_per_kmh2,
                gradient,
            },
            electric: self.electric,
            cylinder: self.cylinder,
        })
    }
}

impl CurveParams {
    fn service(&self) -> [Option<&Curve>; 6] {
        [
            self.n1.as_ref(),
            self.n2.as_ref(),
            self.n3.as_ref(),
            self.n4.as_ref(),
            self.n5.as_ref(),
            self.n6.as_ref(),
        ]
    }
    fn service_mut(&mut self) -> [&mut Option<Curve>; 6] {
        [
            &mut self.n1,
            &mut self.n2,
            &mut self.n3,
            &mut self.n4,
            &mut self.n5,
            &mut self.n6,
        ]
    }
    fn named(&self) -> Vec<(String, &Curve)> {
        let mut v: Vec<(String, &Curve)> = self
            .service()
            .into_iter()
            .enumerate()
            .filter_map(|(n, c)| c.map(|c| (format!("{}N", n + 1), c)))
            .collect();
        v.push(("7N".into(), &self.n7));
        v.push(("EB".into(), &self.eb));
        v
    }
    /// The table of a level as the file gives it (`None` for a derived service level).
    pub fn given(&self, level: BrakeLevel) -> Option<&Curve> {
        match level {
            BrakeLevel::Release => None,
            BrakeLevel::Emergency => Some(&self.eb),
            BrakeLevel::Service(7) => Some(&self.n7),
            BrakeLevel::Service(n) => self
                .service()
                .get(usize::from(n).wrapping_sub(1))
                .copied()
                .flatten(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_paper_instance() {
        let p = Params::from_toml("").unwrap();
        assert_eq!(p, Params::default());
        let m = p.model().unwrap();
        assert_eq!(m.mass_dyn_kg, vec![48e3, 50e3, 50e3, 50e3, 48e3]);
        assert!((m.curves.target(BrakeLevel::Service(1), 100.0) - 1.0 / 7.0).abs() < 1e-12);
    }

    #[test]
    fn resolved_file_reads_back_the_same_model() {
        let p = Params::default();
        let text = p.to_resolved_toml();
        let q = Params::from_toml(&text).unwrap();
        assert_eq!(p.model().unwrap(), q.model().unwrap());
    }

    #[test]
    fn errors_name_field_value_and_expectation() {
        let e = Params::from_toml("[mass]\nmotor_t = -3.0\n").unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("mass.motor_t") && s.contains("-3") && s.contains("above 0"),
            "{s}"
        );
        let e = Params::from_toml("[electric]\nfade_end_kmh = 9.0\n").unwrap_err();
        assert!(e.to_string().contains("electric.fade_end_kmh"), "{e}");
        let e = Params::from_toml("[response]\nt1 = 0.5\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `t1`"), "{e}");
    }
}
