//! The electric brake a motor car's traction converter can give: constant force below the corner
//! speed, constant power above it, faded out at the changeover to the pneumatic brake.

use crate::model::curves::BrakeLevel;

/// Also the `[electric]` section of the parameter file (defaults in `params`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElectricBrake {
    pub max_force_kn: f64,
    pub max_power_kw: f64,
    /// Full electric brake at and above this speed.
    pub fade_start_kmh: f64,
    /// No electric brake at and below this speed.
    pub fade_end_kmh: f64,
    /// Many trains brake EB pneumatic only; the paper's Fig. 4 blends in EB too.
    pub eb_uses_electric: bool,
}

impl ElectricBrake {
    /// The paper's example: 100 kN up to the corner, 7000 kW above it, faded out 8 → 3 km/h,
    /// and EB blending electric as in its Fig. 4.
    pub const PAPER: ElectricBrake = ElectricBrake {
        max_force_kn: 100.0,
        max_power_kw: 7000.0,
        fade_start_kmh: 8.0,
        fade_end_kmh: 3.0,
        eb_uses_electric: true,
    };

    /// The changeover fade, 1 at `fade_start_kmh` down to 0 at `fade_end_kmh`.
    pub fn fade(&self, v_kmh: f64) -> f64 {
        if v_kmh >= self.fade_start_kmh {
            1.0
        } else if v_kmh <= self.fade_end_kmh {
            0.0
        } else {
            (v_kmh - self.fade_end_kmh) / (self.fade_start_kmh - self.fade_end_kmh)
        }
    }

    /// C(v) = min(F_max, P_max/v)·fade, in N, for one healthy motor car at `v_mps`.
    pub fn capacity_n(&self, v_mps: f64) -> f64 {
        let by_force = self.max_force_kn * 1000.0;
        let by_power = if v_mps > 0.0 {
            self.max_power_kw * 1000.0 / v_mps
        } else {
            f64::INFINITY
        };
        by_force.min(by_power) * self.fade(v_mps * 3.6)
    }

    /// Whether this level brakes on air alone: EB, on a train whose EB does not blend.
    pub fn pneumatic_only(&self, level: BrakeLevel) -> bool {
        level == BrakeLevel::Emergency && !self.eb_uses_electric
    }

    /// The capacity the blending may plan with at this level.
    pub fn capacity_for(&self, level: BrakeLevel, v_mps: f64) -> f64 {
        if level == BrakeLevel::Release || self.pneumatic_only(level) {
            0.0
        } else {
            self.capacity_n(v_mps)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eb() -> ElectricBrake {
        ElectricBrake::PAPER
    }

    #[test]
    fn force_power_and_fade() {
        let e = eb();
        assert_eq!(e.capacity_n(20.0), 100_000.0);
        assert!((e.capacity_n(300.0 / 3.6) - 84_000.0).abs() < 1e-6);
        assert!((e.capacity_n(5.5 / 3.6) - 50_000.0).abs() < 1e-6);
        assert_eq!(e.capacity_n(2.0 / 3.6), 0.0);
        assert_eq!(e.capacity_n(0.0), 0.0);
    }

    #[test]
    fn eb_can_be_pneumatic_only() {
        let e = ElectricBrake {
            eb_uses_electric: false,
            ..eb()
        };
        assert_eq!(e.capacity_for(BrakeLevel::Emergency, 30.0), 0.0);
        assert_eq!(e.capacity_for(BrakeLevel::Service(7), 30.0), 100_000.0);
    }
}
