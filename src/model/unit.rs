//! Eqns 6-10 for one unit, as one step: each car's demand from the response (eqn 6), the
//! electric request to the motor cars (eqns 7-8), the pneumatic force given the electric force
//! achieved (eqn 9), and each car's cylinder pressure (eqn 10). `Simulator::step` and the node's
//! EBCU both call it; they differ only in where the achieved electric force comes from.

use super::blending;
use super::consist::CarKind;
use super::cylinder::PressureLaw;

/// The cars of one unit, in train order.
#[derive(Debug, Clone, Copy)]
pub struct UnitCars<'a> {
    pub kinds: &'a [CarKind],
    /// Dynamic masses, kg.
    pub mass_kg: &'a [f64],
}

/// What the unit is asked for this step.
#[derive(Debug, Clone, Copy)]
pub struct UnitCommand {
    /// The response's deceleration a_k, m/s².
    pub a: f64,
    /// The deceleration the electric request is planned for: `a` offline; on the node the
    /// response some ticks ahead, when the request's feedback will be blended.
    pub a_ahead: f64,
    /// A braking level (the cylinders hold at least F_spr/A) or release (vented).
    pub braking: bool,
}

/// Where the electric force that the air brake tops up comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Electric {
    /// Offline: each converter gives what it was asked, up to its capacity.
    AsRequested,
    /// On the node: `electric` already holds what the TCUs achieved.
    Given,
}

/// The unit's per-car buffers, N and kPa: `capacity` (and `electric` when [`Electric::Given`])
/// in, everything else out.
#[derive(Debug)]
pub struct UnitForces<'a> {
    pub capacity: &'a [f64],
    pub demand: &'a mut [f64],
    pub demand_ahead: &'a mut [f64],
    pub request: &'a mut [f64],
    pub electric: &'a mut [f64],
    pub pneumatic: &'a mut [f64],
    pub pressure: &'a mut [f64],
}

/// Per-car buffers for [`step`], allocated once: a unit's, or a whole train's sliced by unit.
#[derive(Debug, Clone)]
pub struct UnitBuffers {
    pub capacity: Vec<f64>,
    pub demand: Vec<f64>,
    pub demand_ahead: Vec<f64>,
    pub request: Vec<f64>,
    pub electric: Vec<f64>,
    pub pneumatic: Vec<f64>,
    pub pressure: Vec<f64>,
}

impl UnitBuffers {
    pub fn new(cars: usize) -> Self {
        let z = vec![0.0; cars];
        Self {
            capacity: z.clone(),
            demand: z.clone(),
            demand_ahead: z.clone(),
            request: z.clone(),
            electric: z.clone(),
            pneumatic: z.clone(),
            pressure: z,
        }
    }

    /// The buffers of the cars `r` (a unit's range in the train), or `None` past the end.
    #[inline]
    pub fn unit(&mut self, r: std::ops::Range<usize>) -> Option<UnitForces<'_>> {
        Some(UnitForces {
            capacity: self.capacity.get(r.clone())?,
            demand: self.demand.get_mut(r.clone())?,
            demand_ahead: self.demand_ahead.get_mut(r.clone())?,
            request: self.request.get_mut(r.clone())?,
            electric: self.electric.get_mut(r.clone())?,
            pneumatic: self.pneumatic.get_mut(r.clone())?,
            pressure: self.pressure.get_mut(r)?,
        })
    }

    /// Every car's buffers.
    pub fn all(&mut self) -> UnitForces<'_> {
        UnitForces {
            capacity: &self.capacity,
            demand: &mut self.demand,
            demand_ahead: &mut self.demand_ahead,
            request: &mut self.request,
            electric: &mut self.electric,
            pneumatic: &mut self.pneumatic,
            pressure: &mut self.pressure,
        }
    }
}

/// Eqn 6: each car's demand is its dynamic mass times the (braking) deceleration.
#[inline]
pub fn demand(mass_kg: &[f64], a: f64, out: &mut [f64]) {
    let a = a.max(0.0);
    for (d, m) in out.iter_mut().zip(mass_kg) {
        *d = m * a;
    }
}

/// One step of eqns 6-10 for one unit.
// Inlined into each caller, so that its loops fuse with the caller's (docs/performance.md).
#[inline(always)]
pub fn step(
    cars: UnitCars<'_>,
    cmd: UnitCommand,
    source: Electric,
    law: &PressureLaw,
    f: UnitForces<'_>,
) {
    demand(cars.mass_kg, cmd.a, f.demand);
    // Offline the request is planned for this very step: no second pass over the cars.
    let planned: &[f64] = if cmd.a_ahead.to_bits() == cmd.a.to_bits() {
        f.demand
    } else {
        demand(cars.mass_kg, cmd.a_ahead, f.demand_ahead);
        f.demand_ahead
    };
    blending::electric_request(cars.kinds, planned, f.capacity, f.request);
    if source == Electric::AsRequested {
        for ((e, q), c) in f.electric.iter_mut().zip(f.request.iter()).zip(f.capacity) {
            *e = q.min(*c);
        }
    }
    blending::pneumatic(cars.kinds, f.demand, f.electric, f.pneumatic);
    for (p, fab) in f.pressure.iter_mut().zip(f.pneumatic.iter()) {
        *p = law.at(*fab, cmd.braking);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use CarKind::{Motor as M, Trailer as T};

    fn law() -> PressureLaw {
        PressureLaw {
            kpa_per_n: 0.01,
            spring_kpa: 29.0,
        }
    }

    #[test]
    fn offline_and_given_agree_when_the_converters_deliver() {
        let kinds = [T, M, M];
        let mass = [48e3, 50e3, 50e3];
        let cmd = UnitCommand {
            a: 1.2,
            a_ahead: 1.2,
            braking: true,
        };
        let cap = [0.0, 40e3, 40e3];
        let run = |source: Electric, given: [f64; 3]| {
            let (mut d, mut da, mut q, mut e, mut p, mut c) =
                ([0.0; 3], [0.0; 3], [0.0; 3], given, [0.0; 3], [0.0; 3]);
            step(
                UnitCars {
                    kinds: &kinds,
                    mass_kg: &mass,
                },
                cmd,
                source,
                &law(),
                UnitForces {
                    capacity: &cap,
                    demand: &mut d,
                    demand_ahead: &mut da,
                    request: &mut q,
                    electric: &mut e,
                    pneumatic: &mut p,
                    pressure: &mut c,
                },
            );
            (q, e, p, c)
        };
        let (q, e, p, c) = run(Electric::AsRequested, [0.0; 3]);
        assert_eq!(q, [0.0, 40e3, 40e3]);
        assert_eq!(run(Electric::Given, e), (q, e, p, c));
        // 177.6 kN demanded, 80 kN electric: the trailer takes its 57.6 kN, the motors the rest.
        assert_eq!(p, [57_600.0, 20_000.0, 20_000.0]);
        assert_eq!(c, [29.0 + 576.0, 29.0 + 200.0, 29.0 + 200.0]);
    }

    #[test]
    fn a_released_unit_vents_and_never_brakes_backwards() {
        let mut out = [1.0; 2];
        demand(&[48e3, 50e3], -0.3, &mut out);
        assert_eq!(out, [0.0, 0.0]);
        assert_eq!(law().at(500.0, false), 0.0);
    }
}
