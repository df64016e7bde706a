//! The EN 14531-1 mean-value cross-check of a step-by-step stop: an equivalent response time
//! te, a mean deceleration ae, and s = v0·te + v0²/(2·ae).
//!
//! For this response, e^{-τs}/((T1 s+1)(T2 s+1)), te = τ + T1 + T2: the delayed, lagged ramp
//! loses as much distance as a step applied that much later. ae is the brake curve's
//! distance-equivalent mean, v0²/(2·∫₀^v0 v/a(v) dv), plus the mean Davis resistance over the
//! stop, A + ⅔·B·v0 + ½·C·v0² (the EN 14531 mean with vf = 0), over ΣM_dyn, plus the gradient.

use crate::model::Model;
use crate::model::dynamics::G;
use crate::model::simulator::RunSpec;
use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanValue {
    pub te_s: f64,
    pub a_brake_mps2: f64,
    pub a_resistance_mps2: f64,
    pub ae_mps2: f64,
    pub stop_distance_m: f64,
}

/// The mean-value figures for a stop from `spec.v0_kmh` to rest; `None` when the level asks for
/// no braking somewhere below v0 (the mean is then not defined).
pub fn mean_value(model: &Model, spec: &RunSpec) -> Option<MeanValue> {
    let curve = model.curves.curve(spec.level)?;
    let v0 = spec.v0_kmh / 3.6;
    // ∫ v/a(v) dv by Simpson's rule over 2000 panels (the curves are piecewise linear).
    let n = 2000;
    let h = v0 / n as f64;
    let f = |v: f64| {
        let a = curve.at(v * 3.6);
        if a > 0.0 { Some(v / a) } else { None }
    };
    let mut sum = f(0.0)? + f(v0)?;
    for i in 1..n {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += w * f(i as f64 * h)?;
    }
    let integral = sum * h / 3.0;
    let a_brake = if integral > 0.0 {
        v0 * v0 / (2.0 * integral)
    } else {
        return None;
    };
    let w = &model.resistance;
    let v = spec.v0_kmh;
    let r_mean_kn = w.a_kn + 2.0 / 3.0 * w.b_kn_per_kmh * v + 0.5 * w.c_kn_per_kmh2 * v * v;
    let a_res = r_mean_kn * 1000.0 / model.total_mass_dyn_kg + G * w.gradient_at(0.0) / 1000.0;
    let ae = a_brake + a_res;
    let te = model.tau_s + model.t1_s + model.t2_s;
    Some(MeanValue {
        te_s: te,
        a_brake_mps2: a_brake,
        a_resistance_mps2: a_res,
        ae_mps2: ae,
        stop_distance_m: v0 * te + v0 * v0 / (2.0 * ae),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::params::Params;
    use crate::model::curves::BrakeLevel;

    #[test]
    fn constant_curve_and_no_resistance_is_the_closed_form() {
        let mut p = Params::default();
        p.resistance.a_kn = 0.0;
        p.resistance.b_kn_per_kmh = 0.0;
        p.resistance.c_kn_per_kmh2 = 0.0;
        p.curves.eb = crate::model::curves::Curve(vec![[0.0, 1.0]]);
        let m = p.model().unwrap();
        let spec = RunSpec {
            level: BrakeLevel::Emergency,
            v0_kmh: 200.3,
            dt_s: 0.001,
            t_max_s: 600.0,
        };
        let mv = mean_value(&m, &spec).unwrap();
        let v0 = 200.3 / 3.6;
        assert!((mv.ae_mps2 - 1.0).abs() < 1e-9);
        assert!((mv.stop_distance_m - (v0 * 1.3 + v0 * v0 / 2.0)).abs() < 1e-6);
        let step = crate::model::simulator::run(&m, spec, |_| {}).stop_distance_m;
        assert!(((step - mv.stop_distance_m) / mv.stop_distance_m).abs() < 1e-3);
    }

    #[test]
    fn release_has_no_mean() {
        let m = Params::default().model().unwrap();
        let spec = RunSpec {
            level: BrakeLevel::Release,
            v0_kmh: 100.0,
            dt_s: 0.01,
            t_max_s: 600.0,
        };
        assert!(mean_value(&m, &spec).is_none());
    }
}
