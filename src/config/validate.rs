//! The parameter file's checks: every field finite and in its range, named when it is not.

use super::params::Params;
use crate::model::error::FieldError;

/// Checks `lo ≤ x ≤ hi` (and finiteness) and names the field when it is not.
pub(super) fn range(field: &str, x: f64, lo: f64, hi: f64, unit: &str) -> Result<(), FieldError> {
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

/// [`range`] for each `(field, x, lo, hi, unit)`, in order.
fn ranges(checks: &[(&str, f64, f64, f64, &str)]) -> Result<(), FieldError> {
    for &(field, x, lo, hi, unit) in checks {
        range(field, x, lo, hi, unit)?;
    }
    Ok(())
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
    /// Checks every section; the first problem found is the error.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.check_run_and_mass()?;
        self.check_resistance()?;
        self.check_brakes()?;
        self.montecarlo.validate()?;
        // `[adhesion]` is checked on or off: a file that turns it on later must not fail then.
        let cars = self.consist.cars();
        self.adhesion.resolve(&self.consist, &vec![1.0; cars])?;
        Ok(())
    }

    fn check_run_and_mass(&self) -> Result<(), FieldError> {
        let r = &self.run;
        positive("run.v0_kmh", r.v0_kmh, 500.0, " km/h")?;
        range("run.dt_s", r.dt_s, 1e-4, 0.1, " s")?;
        positive("run.t_max_s", r.t_max_s, 86_400.0, " s")?;
        if r.t_max_s < r.dt_s {
            return Err(FieldError::new(
                "run.t_max_s",
                r.t_max_s,
                format!("at least one step, run.dt_s = {} s", r.dt_s),
            ));
        }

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
            if let Some(j) = m.overrides.iter().take(i).position(|x| x.car == o.car) {
                return Err(FieldError::new(
                    format!("mass.overrides[{i}].car"),
                    o.car,
                    format!(
                        "each car once (mass.overrides[{j}] gives car {} already)",
                        o.car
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

        Ok(())
    }

    fn check_resistance(&self) -> Result<(), FieldError> {
        let w = &self.resistance;
        ranges(&[
            ("resistance.a_kn", w.a_kn, 0.0, 1000.0, " kN"),
            (
                "resistance.b_kn_per_kmh",
                w.b_kn_per_kmh,
                0.0,
                100.0,
                " kN/(km/h)",
            ),
            (
                "resistance.c_kn_per_kmh2",
                w.c_kn_per_kmh2,
                0.0,
                10.0,
                " kN/(km/h)²",
            ),
            (
                "resistance.gradient_permille",
                w.gradient_permille,
                -100.0,
                100.0,
                " ‰",
            ),
        ])?;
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

        Ok(())
    }

    fn check_brakes(&self) -> Result<(), FieldError> {
        for (name, curve) in self.curves.named() {
            curve.validate(&format!("curves.{name}"))?;
        }

        let e = &self.electric;
        ranges(&[
            ("electric.max_force_kn", e.max_force_kn, 0.0, 1000.0, " kN"),
            (
                "electric.max_power_kw",
                e.max_power_kw,
                0.0,
                50_000.0,
                " kW",
            ),
            (
                "electric.fade_start_kmh",
                e.fade_start_kmh,
                0.0,
                100.0,
                " km/h",
            ),
            ("electric.fade_end_kmh", e.fade_end_kmh, 0.0, 100.0, " km/h"),
        ])?;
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
}
