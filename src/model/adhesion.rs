//! Adhesion between wheel and rail, and wheel-slide protection (WSP): what the paper's method
//! leaves out, as it assumes every car can always give the force it is asked for.
//!
//! A car's brake force (electric and pneumatic together) is limited by μ(v)·m·g·s: the
//! available adhesion at the car's place on the line, its static weight, and the share of it
//! on braked axles. A car asked for more slides; its WSP releases and reapplies the brake, and
//! over those cycles it gets η·μ·m·g·s (η, the WSP's efficiency: 0.8-0.9 for a modern WSP).
//! The cycles themselves (1-3 Hz) are not resolved: the model gives their mean, from the step
//! the ask passes the limit to the step it falls back under it. The force the sliding car
//! cannot give goes to the unit's cars with adhesion to spare, trailers first as eqn 9 orders
//! (air, up to each car's limit); what no car can take is the unit's shortfall, and the
//! achieved deceleration falls short of the target.
//!
//! **Off by default** (`Model::adhesion` is `None`): then nothing here runs and every figure of
//! the paper's method stays as it was, bit for bit.

use super::consist::CarKind;
use super::curves::Curve;

/// Standard gravity, m/s².
pub const G: f64 = 9.806_65;

/// The wet rail's share of the dry rail's adhesion: "about 0.6" (Koffman, 1948).
pub const WET_FACTOR: f64 = 0.6;

/// The low-adhesion rail (leaves, a soap-film WSP test): a flat μ.
pub const LOW_MU: f64 = 0.05;

/// Curtius–Kniffler: μ = 0.161 + 7.5 / (v + 44), v in km/h (0.33 at rest, 0.18 at 300 km/h).
pub fn curtius_kniffler(v_kmh: f64) -> f64 {
    0.161 + 7.5 / (v_kmh.max(0.0) + 44.0)
}

/// Available adhesion against speed.
#[derive(Debug, Clone, PartialEq)]
pub enum MuCurve {
    /// Curtius–Kniffler.
    Dry,
    /// [`WET_FACTOR`] of dry.
    Wet,
    /// [`LOW_MU`] at every speed.
    Low,
    /// `[v_kmh, mu]` points, linear between them and flat beyond the ends.
    Table(Curve),
}

impl MuCurve {
    pub fn at(&self, v_kmh: f64) -> f64 {
        match self {
            MuCurve::Dry => curtius_kniffler(v_kmh),
            MuCurve::Wet => WET_FACTOR * curtius_kniffler(v_kmh),
            MuCurve::Low => LOW_MU,
            MuCurve::Table(t) => t.at(v_kmh.max(0.0)),
        }
    }
}

/// What a section of line does to the adhesion.
#[derive(Debug, Clone, PartialEq)]
pub enum Patch {
    /// Its own curve.
    Curve(MuCurve),
    /// The line's curve times a factor.
    Factor(f64),
}

/// A stretch of line, m from the brake application: `[from_m, to_m)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub from_m: f64,
    pub to_m: f64,
    pub patch: Patch,
}

/// The adhesion model of a train on a line.
#[derive(Debug, Clone, PartialEq)]
pub struct Adhesion {
    /// The line's adhesion where no section says otherwise.
    pub line: MuCurve,
    /// Later sections win where they overlap.
    pub sections: Vec<Section>,
    /// η: the share of the adhesion limit a sliding car gets under its WSP, (0, 1].
    pub wsp_efficiency: f64,
    /// Each car's weight on braked axles, N (static mass · g · braked share).
    pub braked_weight_n: Vec<f64>,
    /// Each car's middle behind the train's head, m (the head is at the distance run).
    pub behind_head_m: Vec<f64>,
}

impl Adhesion {
    /// μ at a place on the line (m from the brake application) at a speed.
    pub fn mu(&self, v_kmh: f64, at_m: f64) -> f64 {
        let patch = self
            .sections
            .iter()
            .rev()
            .find(|s| at_m >= s.from_m && at_m < s.to_m);
        match patch {
            Some(Section {
                patch: Patch::Curve(c),
                ..
            }) => c.at(v_kmh),
            Some(Section {
                patch: Patch::Factor(k),
                ..
            }) => self.line.at(v_kmh) * k,
            None => self.line.at(v_kmh),
        }
    }

    /// Each car's μ and its force limit μ·m·g·s, N, with the head at `head_m`.
    pub fn limits(&self, v_kmh: f64, head_m: f64, mu: &mut [f64], limit: &mut [f64]) {
        let cars = self.braked_weight_n.iter().zip(&self.behind_head_m);
        for ((m, l), (w, behind)) in mu.iter_mut().zip(limit.iter_mut()).zip(cars) {
            *m = self.mu(v_kmh, head_m - behind);
            *l = *m * w;
        }
    }
}

/// One unit's forces under its cars' adhesion limits.
#[derive(Debug)]
pub struct Limited<'a> {
    pub kinds: &'a [CarKind],
    pub limit_n: &'a [f64],
    /// In: eqns 7-9's electric and pneumatic force; out: what the rail takes.
    pub electric: &'a mut [f64],
    pub pneumatic: &'a mut [f64],
    /// Out: whether the car slid this step.
    pub slide: &'a mut [bool],
}

/// Generalised eqns 6-9 under adhesion: a car asked for more than its limit slides and gets
/// η·limit (its own electric force first, then air); the force it could not give goes, as
/// air, to the cars that do not slide, trailers first, each in proportion to its spare
/// adhesion and never past its limit. Returns the unit's shortfall, N (zero unless every car
/// that could take more is at its limit).
pub fn limit_unit(mut f: Limited<'_>, wsp_efficiency: f64) -> f64 {
    let mut lost = 0.0;
    let cars = f.limit_n.iter().zip(f.slide.iter_mut());
    for ((e, p), (l, s)) in f.electric.iter_mut().zip(f.pneumatic.iter_mut()).zip(cars) {
        let ask = *e + *p;
        *s = ask > *l;
        if *s {
            let got = wsp_efficiency * l;
            *e = e.min(got);
            *p = got - *e;
            lost += ask - got;
        }
    }
    for kind in [CarKind::Trailer, CarKind::Motor] {
        if lost > 0.0 {
            lost = spread(&mut f, kind, lost);
        }
    }
    lost.max(0.0)
}

/// Gives `lost` to the cars of `kind` that do not slide, in proportion to their spare
/// adhesion, up to it; returns what they could not take.
fn spread(f: &mut Limited<'_>, kind: CarKind, lost: f64) -> f64 {
    let takes = |k: &CarKind, s: &bool| *k == kind && !*s;
    let cars = f.kinds.iter().zip(f.slide.iter()).zip(f.limit_n);
    let total: f64 = cars
        .zip(f.electric.iter().zip(f.pneumatic.iter()))
        .filter(|(((k, s), _), _)| takes(k, s))
        .map(|((_, l), (e, p))| (l - e - p).max(0.0))
        .sum();
    if total <= 0.0 {
        return lost;
    }
    let take = lost.min(total);
    let fraction = take / total;
    let cars = f.kinds.iter().zip(f.slide.iter()).zip(f.limit_n);
    for (((k, s), l), (e, p)) in cars.zip(f.electric.iter().zip(f.pneumatic.iter_mut())) {
        if takes(k, s) {
            let spare = (l - e - *p).max(0.0);
            *p = (*p + spare * fraction).min((l - e).max(0.0));
        }
    }
    lost - take
}
