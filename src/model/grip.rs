//! A run's adhesion state: each car's μ, force limit, slide and the time it has slid, and the
//! step that puts eqns 6-9's forces under those limits before the motion is integrated. The
//! offline simulator owns one when its model has adhesion; the node's vehicle and EBCUs apply
//! the same rule, `limit_unit`, to what they hear (`node::rail`).

use super::adhesion::{Adhesion, Limited, limit_unit};
use super::consist::Consist;
use super::cylinder::PressureLaw;
use super::unit::UnitBuffers;

/// Per-car adhesion buffers, allocated once.
#[derive(Debug, Clone)]
pub struct Grip {
    /// Available adhesion at each car, this step.
    pub mu: Vec<f64>,
    /// μ·m·g·s, N.
    pub limit_n: Vec<f64>,
    pub slide: Vec<bool>,
    /// The adhesion each car uses: its force over its braked weight.
    pub mu_used: Vec<f64>,
    /// Time each car has slid, s.
    pub slide_s: Vec<f64>,
    /// The force no car could take this step, N (the units' shortfalls summed).
    pub shortfall_n: f64,
}

/// Where the train is this step.
#[derive(Debug, Clone, Copy)]
pub struct At {
    pub v_kmh: f64,
    /// The head's distance from the brake application, m.
    pub head_m: f64,
    pub dt_s: f64,
    pub braking: bool,
}

impl Grip {
    pub fn new(cars: usize) -> Self {
        Self {
            mu: vec![0.0; cars],
            limit_n: vec![0.0; cars],
            slide: vec![false; cars],
            mu_used: vec![0.0; cars],
            slide_s: vec![0.0; cars],
            shortfall_n: 0.0,
        }
    }

    /// Limits each unit's electric and pneumatic forces in `buf` to the rail's adhesion, sets
    /// the pressures for the air that is left, and returns the braking deceleration the forces
    /// give the train of dynamic mass `mass_dyn_kg`, m/s².
    pub fn apply(
        &mut self,
        adhesion: &Adhesion,
        consist: &Consist,
        law: &PressureLaw,
        at: At,
        buf: &mut UnitBuffers,
        mass_dyn_kg: f64,
    ) -> f64 {
        adhesion.limits(at.v_kmh, at.head_m, &mut self.mu, &mut self.limit_n);
        self.shortfall_n = 0.0;
        for u in consist.units() {
            let r = u.cars();
            let (Some(limit_n), Some(electric), Some(pneumatic), Some(slide)) = (
                self.limit_n.get(r.clone()),
                buf.electric.get_mut(r.clone()),
                buf.pneumatic.get_mut(r.clone()),
                self.slide.get_mut(r),
            ) else {
                continue;
            };
            let f = Limited {
                kinds: &u.kinds,
                limit_n,
                electric,
                pneumatic,
                slide,
            };
            self.shortfall_n += limit_unit(f, adhesion.wsp_efficiency);
        }
        let mut total = 0.0;
        let cars = buf.electric.iter().zip(buf.pneumatic.iter());
        let per_car = self.mu_used.iter_mut().zip(&adhesion.braked_weight_n);
        for (((e, p), (used, w)), (pbc, (slid, s))) in cars.zip(per_car).zip(
            buf.pressure
                .iter_mut()
                .zip(self.slide_s.iter_mut().zip(&self.slide)),
        ) {
            total += e + p;
            *used = if *w > 0.0 { (e + p) / w } else { 0.0 };
            *pbc = law.at(*p, at.braking);
            if *s {
                *slid += at.dt_s;
            }
        }
        if mass_dyn_kg > 0.0 {
            total / mass_dyn_kg
        } else {
            0.0
        }
    }
}
