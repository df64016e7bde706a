//! The offline braking run: eqns (1)-(10) stepped at a fixed Δt from v0 to standstill, with every
//! car's electric force, pneumatic force and cylinder pressure at every step. The node's tasks
//! call the same pieces (curves, dynamics, traction, blending, cylinder) one role at a time.

use super::Model;
use super::consist::CarKind;
use super::curves::BrakeLevel;
use super::dynamics::{Advance, Motion, Response};
use super::grip::{At, Grip};
use super::trace;
use super::unit::{self, Electric, UnitBuffers, UnitCars, UnitCommand};

/// The run's inputs apart from the train.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec {
    pub level: BrakeLevel,
    pub v0_kmh: f64,
    pub dt_s: f64,
    pub t_max_s: f64,
}

/// One step's results. Forces in N, pressures in kPa, per car in train order.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    pub k: u64,
    pub t_s: f64,
    pub v_kmh: f64,
    pub x_m: f64,
    pub a_ref: f64,
    pub a: f64,
    pub a_total: f64,
    pub demand_n: &'a [f64],
    pub capacity_n: &'a [f64],
    pub electric_n: &'a [f64],
    pub pneumatic_n: &'a [f64],
    pub pressure_kpa: &'a [f64],
    /// Each car's adhesion this step, when the model has adhesion.
    pub grip: Option<&'a Grip>,
}

impl Step<'_> {
    /// This step as a row of the trace layout ([`trace::columns`]): forces in kN, pressures in kPa.
    pub fn csv_row(&self, row: &mut Vec<f64>) {
        let train = [
            self.t_s,
            self.v_kmh,
            self.x_m,
            self.a_ref,
            self.a,
            self.a_total,
        ];
        let cars = self
            .electric_n
            .iter()
            .zip(self.pneumatic_n)
            .zip(self.pressure_kpa)
            .map(|((e, f), p)| [e / 1000.0, f / 1000.0, *p]);
        trace::write_row(row, train, cars);
        if let Some(g) = self.grip {
            for (s, mu) in g.slide.iter().zip(&g.mu_used) {
                row.extend([f64::from(u8::from(*s)), *mu]);
            }
        }
    }
}

/// The columns of a run of `model`: with adhesion, each car's slide and adhesion used follow.
pub fn csv_columns_of(model: &Model) -> Vec<String> {
    let cars = model.consist.cars();
    let mut h = trace::columns(cars);
    if model.adhesion.is_some() {
        h.extend(trace::adhesion_columns(cars));
    }
    h
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Running,
    Stopped,
    TimeLimit,
}

/// The stepping state machine. All buffers are allocated in `new`; `step` does not allocate.
#[derive(Debug, Clone)]
pub struct Simulator<'m> {
    model: &'m Model,
    spec: RunSpec,
    response: Response,
    motion: Motion,
    k: u64,
    t: f64,
    state: State,
    a_ref: f64,
    a: f64,
    a_total: f64,
    buf: UnitBuffers,
    grip: Option<Grip>,
}

impl<'m> Simulator<'m> {
    pub fn new(model: &'m Model, spec: RunSpec) -> Self {
        let n = model.consist.cars();
        Self {
            model,
            spec,
            response: Response::new(spec.dt_s, model.tau_s, model.t1_s, model.t2_s),
            motion: Motion::new(spec.v0_kmh / 3.6),
            k: 0,
            t: 0.0,
            state: State::Running,
            a_ref: 0.0,
            a: 0.0,
            a_total: 0.0,
            buf: UnitBuffers::new(n),
            grip: model.adhesion.as_ref().map(|_| Grip::new(n)),
        }
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// Advances one step (docs/simulate.md, "The step, exactly"). `None` once the run has ended.
    pub fn step(&mut self) -> Option<Step<'_>> {
        if self.state != State::Running {
            return None;
        }
        let m = self.model;
        let dt = self.spec.dt_s;
        let level = self.spec.level;
        let v_prev = self.motion.v;
        let v_prev_kmh = v_prev * 3.6;
        let x_prev = self.motion.x;
        self.k += 1;

        self.a_ref = m.curves.target(level, v_prev_kmh);
        self.a = self.response.step(self.a_ref);
        // The forces come from this step's response at the speed the step starts from; with
        // adhesion, what the rail takes of them is the deceleration (without, it is `a`).
        self.unit_forces(v_prev);
        let a_brake = match (&m.adhesion, &mut self.grip) {
            (Some(adhesion), Some(grip)) => {
                let at = At {
                    v_kmh: v_prev_kmh,
                    head_m: x_prev,
                    dt_s: dt,
                    braking: level.is_braking(),
                };
                let law = m.cylinder.linear();
                grip.apply(
                    adhesion,
                    &m.consist,
                    &law,
                    at,
                    &mut self.buf,
                    m.total_mass_dyn_kg,
                )
            }
            _ => self.a,
        };
        self.a_total = a_brake + m.resistance.decel(v_prev_kmh, x_prev, m.total_mass_dyn_kg);

        let t_prev = self.t;
        self.t = self.k as f64 * dt;
        if let Advance::Stopped { after_s } = self.motion.advance(self.a_total, dt) {
            self.t = t_prev + after_s;
            self.state = State::Stopped;
        } else if self.t + dt > self.spec.t_max_s + 1e-9 * dt {
            // The last step that ends at or before t_max: the run never goes past its limit.
            self.state = State::TimeLimit;
        }

        Some(Step {
            k: self.k,
            t_s: self.t,
            v_kmh: self.motion.v * 3.6,
            x_m: self.motion.x,
            a_ref: self.a_ref,
            a: self.a,
            a_total: self.a_total,
            demand_n: &self.buf.demand,
            capacity_n: &self.buf.capacity,
            electric_n: &self.buf.electric,
            pneumatic_n: &self.buf.pneumatic,
            pressure_kpa: &self.buf.pressure,
            grip: self.grip.as_ref(),
        })
    }

    /// Eqns 6-10 for every unit, the converters giving what they are asked.
    fn unit_forces(&mut self, v_prev: f64) {
        let m = self.model;
        let level = self.spec.level;
        let cap = m.electric.capacity_for(level, v_prev);
        for (c, kind) in self.buf.capacity.iter_mut().zip(m.consist.kinds()) {
            *c = if *kind == CarKind::Motor { cap } else { 0.0 };
        }
        let cmd = UnitCommand {
            a: self.a,
            a_ahead: self.a,
            braking: level.is_braking(),
        };
        let law = m.cylinder.linear();
        for u in m.consist.units() {
            let (Some(mass_kg), Some(forces)) =
                (m.mass_dyn_kg.get(u.cars()), self.buf.unit(u.cars()))
            else {
                continue;
            };
            let cars = UnitCars {
                kinds: &u.kinds,
                mass_kg,
            };
            unit::step(cars, cmd, Electric::AsRequested, &law, forces);
        }
    }
}

/// What a brake engineer reads off a stop.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Outcome {
    pub stopped: bool,
    pub stop_distance_m: f64,
    pub stop_time_s: f64,
    /// v0 / stop time.
    pub mean_decel_mps2: f64,
    pub final_v_kmh: f64,
    pub steps: u64,
    pub peak_electric_kn: Vec<f64>,
    pub peak_pneumatic_kn: Vec<f64>,
    pub peak_pressure_kpa: Vec<f64>,
    /// With adhesion: the slides and what they cost.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adhesion: Option<SlideOutcome>,
}

/// What the rail's adhesion did to a stop.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SlideOutcome {
    /// Each car's time in slide, s.
    pub slide_time_s: Vec<f64>,
    /// The largest force no car could take in one step, kN (0: every slide was covered).
    pub peak_shortfall_kn: f64,
}

/// How much farther a stop went than the same stop without adhesion limits, m. It runs the
/// stop again without them: only what shows the figure pays for the second run.
pub fn distance_lost_m(model: &Model, spec: RunSpec, o: &Outcome) -> f64 {
    let unlimited = Model {
        adhesion: None,
        ..model.clone()
    };
    let mut sim = Simulator::new(&unlimited, spec);
    let mut x = 0.0;
    while let Some(s) = sim.step() {
        x = s.x_m;
    }
    o.stop_distance_m - x
}

/// Runs to standstill or the time limit, handing every step to `on_step`.
pub fn run(model: &Model, spec: RunSpec, mut on_step: impl FnMut(&Step<'_>)) -> Outcome {
    let n = model.consist.cars();
    let mut peak_e = vec![0.0_f64; n];
    let mut peak_p = vec![0.0_f64; n];
    let mut peak_c = vec![0.0_f64; n];
    let mut sim = Simulator::new(model, spec);
    let (mut t, mut x, mut v, mut k) = (0.0, 0.0, spec.v0_kmh, 0);
    let mut peak_shortfall_kn = 0.0_f64;
    while let Some(s) = sim.step() {
        on_step(&s);
        if let Some(g) = s.grip {
            peak_shortfall_kn = peak_shortfall_kn.max(g.shortfall_n / 1000.0);
        }
        // One pass over the cars; forces stay in N until the end.
        for ((((pe, pp), pc), e), (p, c)) in peak_e
            .iter_mut()
            .zip(peak_p.iter_mut())
            .zip(peak_c.iter_mut())
            .zip(s.electric_n)
            .zip(s.pneumatic_n.iter().zip(s.pressure_kpa))
        {
            *pe = pe.max(*e);
            *pp = pp.max(*p);
            *pc = pc.max(*c);
        }
        (t, x, v, k) = (s.t_s, s.x_m, s.v_kmh, s.k);
    }
    let stopped = sim.state() == State::Stopped;
    Outcome {
        stopped,
        stop_distance_m: x,
        stop_time_s: t,
        mean_decel_mps2: if t > 0.0 {
            (spec.v0_kmh - v) / 3.6 / t
        } else {
            0.0
        },
        final_v_kmh: v,
        steps: k,
        peak_electric_kn: peak_e.iter().map(|f| f / 1000.0).collect(),
        peak_pneumatic_kn: peak_p.iter().map(|f| f / 1000.0).collect(),
        peak_pressure_kpa: peak_c,
        // The grip keeps each car's time in slide over the whole run.
        adhesion: sim.grip.as_ref().map(|g| SlideOutcome {
            slide_time_s: g.slide_s.clone(),
            peak_shortfall_kn,
        }),
    }
}

#[cfg(test)]
#[path = "tests/simulator.rs"]
mod tests;
