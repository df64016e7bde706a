//! Eqn (10): the brake cylinder pressure that gives a car's pneumatic force,
//! pBC = (FAB/(n·φ·δ·η) + F_spr)/A.

/// Also the `[cylinder]` section of the parameter file (defaults in `params`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Cylinder {
    pub count: u32,
    pub pad_friction: f64,
    pub leverage: f64,
    pub efficiency: f64,
    pub area_m2: f64,
    pub spring_force_n: f64,
}

impl Cylinder {
    /// The paper's example (§4): F_spr/A = 29.273 kPa.
    pub const PAPER: Cylinder = Cylinder {
        count: 8,
        pad_friction: 0.35,
        leverage: 4.0,
        efficiency: 0.95,
        area_m2: 0.03,
        spring_force_n: 878.19,
    };

    /// The pressure in kPa for a pneumatic force `fab_n`. Released cylinders are vented (0);
    /// an applied brake with no air demand still holds the pressure that balances the return
    /// spring, F_spr/A, as in the paper's Fig. 4c.
    pub fn pressure_kpa(&self, fab_n: f64, braking: bool) -> f64 {
        self.linear().at(fab_n, braking)
    }

    /// Eqn 10 as pBC = k·FAB + p0, for a caller that evaluates it for many cars every step.
    pub fn linear(&self) -> PressureLaw {
        let gain = f64::from(self.count) * self.pad_friction * self.leverage * self.efficiency;
        PressureLaw {
            kpa_per_n: 1.0 / (gain * self.area_m2 * 1000.0),
            spring_kpa: self.spring_force_n / self.area_m2 / 1000.0,
        }
    }

    /// Eqn 10 inverted: the pneumatic force a cylinder pressure gives, in N (0 below F_spr/A).
    pub fn force_n(&self, p_kpa: f64) -> f64 {
        let gain = f64::from(self.count) * self.pad_friction * self.leverage * self.efficiency;
        ((p_kpa * 1000.0 * self.area_m2 - self.spring_force_n) * gain).max(0.0)
    }

    /// F_spr/A in kPa.
    pub fn spring_pressure_kpa(&self) -> f64 {
        self.linear().spring_kpa
    }
}

/// Eqn 10 with its constants worked out once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureLaw {
    pub kpa_per_n: f64,
    pub spring_kpa: f64,
}

impl PressureLaw {
    pub fn at(&self, fab_n: f64, braking: bool) -> f64 {
        if braking {
            fab_n.max(0.0) * self.kpa_per_n + self.spring_kpa
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_spring_pressure() {
        let c = Cylinder::PAPER;
        assert!((c.pressure_kpa(0.0, true) - 29.273).abs() < 1e-9);
        assert_eq!(c.pressure_kpa(0.0, false), 0.0);
        assert!((c.pressure_kpa(10_640.0, true) - (1000.0 + 878.19) / 0.03 / 1000.0).abs() < 1e-9);
        assert!((c.force_n(c.pressure_kpa(10_640.0, true)) - 10_640.0).abs() < 1e-6);
        assert_eq!(c.force_n(29.0), 0.0);
    }
}
