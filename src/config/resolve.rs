//! The parameter file resolved into the core's [`Model`]: per-car dynamic masses, one curve a
//! level, the gradient profile.

use super::error::ConfigError;
use super::params::Params;
use super::validate::range;
use crate::model::Model;
use crate::model::consist::CarKind;
use crate::model::curves::{BrakeCurves, Curve};
use crate::model::dynamics::{GradientSection, Resistance};

impl Params {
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
        // The weight on the rail has no rotating share: adhesion takes the static mass.
        let base_mass_kg: Vec<f64> = mass_dyn_kg.iter().map(|x| (x + added_t) * 1000.0).collect();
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
            adhesion: self.adhesion.resolve(&self.consist, &base_mass_kg)?,
        })
    }
}
