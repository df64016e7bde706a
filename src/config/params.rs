//! The parameter file (TOML): what an engineer writes, its defaults, and its validation. Every
//! section defaults to the `paper-tm-mmt` values, so a file needs only what differs. Unknown keys
//! are errors. `Params::model` turns a validated file into the resolved [`Model`].

pub use super::adhesion::{AdhesionParams, Rail, SectionParams};
use super::error::ConfigError;
pub use super::montecarlo::{Dist, MonteCarloParams};
use crate::model::consist::Consist;
use crate::model::curves::{BrakeLevel, Curve};
use crate::model::cylinder::Cylinder;
use crate::model::dynamics::GradientSection;
use crate::model::simulator::RunSpec;
use crate::model::traction::ElectricBrake;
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
    pub adhesion: AdhesionParams,
    /// The distributions of `emu-brake montecarlo`; empty unless a study is given.
    #[serde(skip_serializing_if = "MonteCarloParams::is_empty")]
    pub montecarlo: MonteCarloParams,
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

impl RunParams {
    /// The core's inputs of a run.
    pub fn spec(&self) -> RunSpec {
        RunSpec {
            level: self.level,
            v0_kmh: self.v0_kmh,
            dt_s: self.dt_s,
            t_max_s: self.t_max_s,
        }
    }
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
            adhesion: AdhesionParams::default(),
            montecarlo: MonteCarloParams::default(),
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
        ElectricBrake::PAPER
    }
}
impl Default for Cylinder {
    fn default() -> Self {
        Cylinder::PAPER
    }
}

impl Params {
    /// Parses a parameter file. Unknown keys and wrong types are errors that name the key.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let p: Params = toml::from_str(text).map_err(|e| ConfigError::toml(text, &e))?;
        p.validate()?;
        Ok(p)
    }

    /// The same, from the JSON that `emu-brake config --json` prints.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let p: Params = serde_json::from_str(text).map_err(ConfigError::Json)?;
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
}

impl CurveParams {
    pub(super) fn service(&self) -> [Option<&Curve>; 6] {
        [
            self.n1.as_ref(),
            self.n2.as_ref(),
            self.n3.as_ref(),
            self.n4.as_ref(),
            self.n5.as_ref(),
            self.n6.as_ref(),
        ]
    }
    /// Every level's deceleration times `k` (a Monte-Carlo draw of the curves' level).
    pub fn scale(&mut self, k: f64) {
        self.n7 = self.n7.scaled(k);
        self.eb = self.eb.scaled(k);
        for c in self.service_mut().into_iter().flatten() {
            *c = c.scaled(k);
        }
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
    pub(super) fn named(&self) -> Vec<(String, &Curve)> {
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
