//! Eqns (2)-(5): the brake response as a dead time followed by two first-order lags, the running
//! resistance and gradient, and the integration of speed and distance. The discretisation is the
//! one fixed in docs/simulate.md ("The step, exactly") so that another implementation of the paper gets
//! the same numbers.

use serde::{Deserialize, Serialize};

/// Standard gravity, m/s².
pub const G: f64 = 9.80665;

/// Eqn (2), e^{-τs}/((T1 s+1)(T2 s+1)), discretised with the exact step response of each lag.
#[derive(Debug, Clone)]
pub struct Response {
    fifo: Vec<f64>,
    head: usize,
    lag1: Lag,
    lag2: Lag,
}

/// A first-order lag 1/(T s+1), stepped with its exact step response: y += (1 − e^{−Δt/T})·(u − y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lag {
    alpha: f64,
    y: f64,
}

impl Lag {
    /// A lag of time constant `t` at step `dt`, starting at 0.
    pub fn new(dt: f64, t: f64) -> Self {
        Self {
            alpha: lag_gain(dt, t),
            y: 0.0,
        }
    }

    pub fn step(&mut self, u: f64) -> f64 {
        self.y += self.alpha * (u - self.y);
        self.y
    }

    pub fn output(&self) -> f64 {
        self.y
    }

    /// Jumps the output to `y` (a converter that fails drops its force at once).
    pub fn set(&mut self, y: f64) {
        self.y = y;
    }
}

/// 1 − e^{−Δt/T}; a time constant of 0 passes its input straight through.
pub fn lag_gain(dt: f64, t: f64) -> f64 {
    if t <= 0.0 { 1.0 } else { 1.0 - (-dt / t).exp() }
}

/// N_d = round(τ/Δt).
pub fn dead_time_steps(dt: f64, tau: f64) -> usize {
    let n = (tau / dt).round();
    if n.is_finite() && n > 0.0 {
        n as usize
    } else {
        0
    }
}

impl Response {
    /// Allocates the dead-time FIFO once; `step` never allocates.
    pub fn new(dt: f64, tau: f64, t1: f64, t2: f64) -> Self {
        Self {
            fifo: vec![0.0; dead_time_steps(dt, tau)],
            head: 0,
            lag1: Lag::new(dt, t1),
            lag2: Lag::new(dt, t2),
        }
    }

    /// One step: takes a_ref_k, returns a_k.
    pub fn step(&mut self, a_ref: f64) -> f64 {
        let len = self.fifo.len();
        let u = match self.fifo.get_mut(self.head) {
            Some(slot) => {
                let u = *slot;
                *slot = a_ref;
                self.head = if self.head + 1 == len {
                    0
                } else {
                    self.head + 1
                };
                u
            }
            None => a_ref,
        };
        let y1 = self.lag1.step(u);
        self.lag2.step(y1)
    }

    /// The last output a_k.
    pub fn output(&self) -> f64 {
        self.lag2.output()
    }

    /// The output `n` steps ahead, if the input stays at `a_ref` after what the dead-time FIFO
    /// already holds. Within the dead time the look-ahead is exact. It does not change the state.
    pub fn peek(&self, n: usize, a_ref: f64) -> f64 {
        let (mut lag1, mut lag2) = (self.lag1, self.lag2);
        let len = self.fifo.len();
        for i in 0..n {
            let u = if i < len {
                let j = (self.head + i) % len.max(1);
                self.fifo.get(j).copied().unwrap_or(a_ref)
            } else {
                a_ref
            };
            let y1 = lag1.step(u);
            lag2.step(y1);
        }
        lag2.output()
    }
}

/// A gradient that changes along the line, from `from_m` on (piecewise constant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GradientSection {
    pub from_m: f64,
    /// ‰, uphill positive.
    pub permille: f64,
}

/// Davis resistance and gradient, eqn (3).
#[derive(Debug, Clone, PartialEq)]
pub struct Resistance {
    pub a_kn: f64,
    pub b_kn_per_kmh: f64,
    pub c_kn_per_kmh2: f64,
    /// Sections sorted by `from_m`; the first starts at 0.
    pub gradient: Vec<GradientSection>,
}

impl Resistance {
    /// R(v) in kN with v in km/h.
    pub fn davis_kn(&self, v_kmh: f64) -> f64 {
        self.a_kn + self.b_kn_per_kmh * v_kmh + self.c_kn_per_kmh2 * v_kmh * v_kmh
    }

    /// The gradient in ‰ at distance `x_m` from the brake application.
    pub fn gradient_at(&self, x_m: f64) -> f64 {
        self.gradient
            .iter()
            .take_while(|s| s.from_m <= x_m)
            .last()
            .map_or(0.0, |s| s.permille)
    }

    /// a_res = R(v)/ΣM_dyn + g·i/1000, in m/s² (positive decelerates).
    pub fn decel(&self, v_kmh: f64, x_m: f64, mass_dyn_kg: f64) -> f64 {
        self.davis_kn(v_kmh) * 1000.0 / mass_dyn_kg + G * self.gradient_at(x_m) / 1000.0
    }
}

/// Speed and distance, eqns (4)-(5). Time is kept by the caller as k·Δt, so that it does not
/// drift over a long stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// m/s
    pub v: f64,
    /// m
    pub x: f64,
}

/// What a motion step ended in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Advance {
    Moving,
    /// The train came to rest `after_s` into the step; v and x are at the standstill.
    Stopped {
        after_s: f64,
    },
}

impl Motion {
    pub fn new(v0: f64) -> Self {
        Self { v: v0, x: 0.0 }
    }

    /// Advances by Δt under the total deceleration a'_k.
    pub fn advance(&mut self, a_total: f64, dt: f64) -> Advance {
        let v_prev = self.v;
        let v = v_prev - a_total * dt;
        if v <= 0.0 && a_total > 0.0 {
            self.x += v_prev * v_prev / (2.0 * a_total);
            self.v = 0.0;
            return Advance::Stopped {
                after_s: v_prev / a_total,
            };
        }
        self.x += (v_prev + v) / 2.0 * dt;
        self.v = v;
        Advance::Moving
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_time_delays_by_n_steps() {
        let mut r = Response::new(0.01, 0.03, 0.0, 0.0);
        let out: Vec<f64> = (1..=5).map(|k| r.step(k as f64)).collect();
        assert_eq!(out, vec![0.0, 0.0, 0.0, 1.0, 2.0]);
    }

    #[test]
    fn peek_is_exact_within_the_dead_time() {
        // A dead time of 5 steps: inputs given now reach the output only after 5 steps.
        let mut r = Response::new(0.01, 0.05, 0.3, 0.2);
        for k in 0..40 {
            let input = if k < 20 { 1.0 } else { 0.5 };
            let ahead = r.peek(2, 7.0);
            r.step(input);
            let two_later = r.step(input);
            assert!(
                (ahead - two_later).abs() < 1e-12,
                "step {k}: {ahead} vs {two_later}"
            );
        }
    }

    #[test]
    fn lags_settle_to_the_input() {
        let mut r = Response::new(0.01, 0.3, 0.5, 0.5);
        let mut a = 0.0;
        for _ in 0..2000 {
            a = r.step(1.2);
        }
        assert!((a - 1.2).abs() < 1e-9);
    }

    #[test]
    fn gradient_profile_is_piecewise() {
        let r = Resistance {
            a_kn: 0.0,
            b_kn_per_kmh: 0.0,
            c_kn_per_kmh2: 0.0,
            gradient: vec![
                GradientSection {
                    from_m: 0.0,
                    permille: 2.0,
                },
                GradientSection {
                    from_m: 500.0,
                    permille: -3.0,
                },
            ],
        };
        assert_eq!(r.gradient_at(10.0), 2.0);
        assert_eq!(r.gradient_at(500.0), -3.0);
    }

    #[test]
    fn stop_inside_a_step_is_exact() {
        let mut m = Motion::new(0.005);
        assert_eq!(m.advance(1.0, 0.01), Advance::Stopped { after_s: 0.005 });
        assert!((m.x - 0.0000125).abs() < 1e-15);
    }
}
