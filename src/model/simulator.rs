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

/// The columns of `simulate --csv` (and `run --csv`, which rebuilds them from frames).
pub fn csv_columns(cars: usize) -> Vec<String> {
    trace::columns(cars)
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

    /// Advances one step (the README's "The step, exactly"). `None` once the run has ended.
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
    /// This stop's distance less the same stop's without adhesion limits, m.
    pub distance_lost_m: f64,
    /// The largest force no car could take in one step, kN (0: every slide was covered).
    pub peak_shortfall_kn: f64,
}

/// Where a run ends, m.
fn stop_distance(model: &Model, spec: RunSpec) -> f64 {
    let mut sim = Simulator::new(model, spec);
    let mut x = 0.0;
    while let Some(s) = sim.step() {
        x = s.x_m;
    }
    x
}

/// Runs to standstill or the time limit, handing every step to `on_step`.
pub fn run(model: &Model, spec: RunSpec, mut on_step: impl FnMut(&Step<'_>)) -> Outcome {
    let n = model.consist.cars();
    let mut peak_e = vec![0.0_f64; n];
    let mut peak_p = vec![0.0_f64; n];
    let mut peak_c = vec![0.0_f64; n];
    let mut sim = Simulator::new(model, spec);
    let (mut t, mut x, mut v, mut k) = (0.0, 0.0, spec.v0_kmh, 0);
    let mut slides = model.adhesion.as_ref().map(|_| (vec![0.0; n], 0.0_f64));
    while let Some(s) = sim.step() {
        on_step(&s);
        if let (Some((time, peak)), Some(g)) = (&mut slides, s.grip) {
            time.clone_from_slice(&g.slide_s);
            *peak = peak.max(g.shortfall_n / 1000.0);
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
        adhesion: slides.map(|(slide_time_s, peak_shortfall_kn)| {
            let unlimited = Model {
                adhesion: None,
                ..model.clone()
            };
            SlideOutcome {
                slide_time_s,
                distance_lost_m: x - stop_distance(&unlimited, spec),
                peak_shortfall_kn,
            }
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::consist::Consist;
    use crate::model::curves::{BrakeCurves, Curve};
    use crate::model::cylinder::Cylinder;
    use crate::model::dynamics::{GradientSection, Resistance};
    use crate::model::traction::ElectricBrake;

    /// A constant 1 m/s² at every level, no resistance, no electric brake: the closed form holds.
    fn model() -> Model {
        let c = Consist::tm_mmt();
        let mass = vec![50e3; c.cars()];
        let flat = Curve(vec![[0.0, 1.0], [400.0, 1.0]]);
        Model {
            consist: c,
            total_mass_dyn_kg: mass.iter().sum(),
            mass_dyn_kg: mass,
            curves: BrakeCurves::new(std::array::from_fn(|_| flat.clone())),
            tau_s: 0.3,
            t1_s: 0.5,
            t2_s: 0.7,
            resistance: Resistance {
                a_kn: 0.0,
                b_kn_per_kmh: 0.0,
                c_kn_per_kmh2: 0.0,
                gradient: vec![GradientSection {
                    from_m: 0.0,
                    permille: 0.0,
                }],
            },
            electric: ElectricBrake {
                max_force_kn: 0.0,
                max_power_kw: 0.0,
                ..ElectricBrake::PAPER
            },
            cylinder: Cylinder::PAPER,
            adhesion: None,
        }
    }

    fn spec(t_max_s: f64) -> RunSpec {
        RunSpec {
            level: BrakeLevel::Emergency,
            v0_kmh: 200.3,
            dt_s: 0.001,
            t_max_s,
        }
    }

    #[test]
    fn a_stop_meets_the_closed_form_and_then_ends() {
        let m = model();
        let o = run(&m, spec(600.0), |_| {});
        // v0·(τ + T1 + T2) + v0²/(2a) = 1631.3 m; the step's discretisation gives 1630.9 m.
        assert!(o.stopped);
        assert!(
            (o.stop_distance_m - 1630.9).abs() < 0.1,
            "{}",
            o.stop_distance_m
        );
        let mut sim = Simulator::new(&m, spec(600.0));
        while sim.step().is_some() {}
        assert_eq!(sim.state(), State::Stopped);
        assert!(sim.step().is_none(), "a stopped run stays stopped");
    }

    #[test]
    fn every_car_brakes_on_air_alone_without_an_electric_brake() {
        let m = model();
        let o = run(&m, spec(600.0), |s| {
            for (e, (f, d)) in s
                .electric_n
                .iter()
                .zip(s.pneumatic_n.iter().zip(s.demand_n))
            {
                assert_eq!(*e, 0.0);
                assert!((f - d).abs() < 1e-9, "the air gives the whole demand");
            }
        });
        assert!(
            o.peak_pneumatic_kn.iter().all(|f| (f - 50.0).abs() < 1e-6),
            "{o:?}"
        );
    }

    #[test]
    fn the_time_limit_ends_a_run_and_says_so() {
        let o = run(&model(), spec(5.0), |_| {});
        assert!(!o.stopped);
        assert!(
            (o.stop_time_s - 5.0).abs() < 1e-9 && o.final_v_kmh > 150.0,
            "{o:?}"
        );
    }
}
