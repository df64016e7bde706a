//! Eqns (6)-(9): inside each unit the electric brake goes first, the trailers' air brake covers
//! the deficit next, and the motor cars' air brake covers what is left, shared equally.
//!
//! The blending takes the *achieved* electric force as an input: offline it is
//! min(capacity, request); on the node it is the TCUs' feedback. Both call these same functions.

use crate::model::consist::CarKind;

/// Eqns (7)-(8): the electric force to request from each motor car of a unit, in N.
///
/// Each motor car is asked for an equal share of min(ΣFEC, ΣF); trailers are asked for 0.
/// `capacity[j]` is car j's electric capacity (0 for a trailer).
#[inline]
pub fn electric_request(kinds: &[CarKind], demand: &[f64], capacity: &[f64], request: &mut [f64]) {
    let mut total_demand = 0.0;
    let mut total_capacity = 0.0;
    let mut motors = 0usize;
    for ((kind, d), c) in kinds.iter().zip(demand).zip(capacity) {
        total_demand += d;
        if *kind == CarKind::Motor {
            total_capacity += c;
            motors += 1;
        }
    }
    let share = if motors > 0 {
        total_demand.min(total_capacity) / motors as f64
    } else {
        0.0
    };
    for (kind, r) in kinds.iter().zip(request.iter_mut()) {
        *r = if *kind == CarKind::Motor { share } else { 0.0 };
    }
}

/// Eqn (9) with the achieved electric force in place of the capacity. Writes each car's
/// pneumatic force in N. `electric[j]` is the electric force car j achieved (0 for a trailer).
#[inline]
pub fn pneumatic(kinds: &[CarKind], demand: &[f64], electric: &[f64], pneumatic: &mut [f64]) {
    let (mut d_all, mut d_motor, mut d_trailer, mut e_all) = (0.0, 0.0, 0.0, 0.0);
    let mut motors = 0usize;
    for ((kind, d), e) in kinds.iter().zip(demand).zip(electric) {
        d_all += d;
        match kind {
            CarKind::Motor => {
                d_motor += d;
                e_all += e.max(0.0);
                motors += 1;
            }
            CarKind::Trailer => d_trailer += d,
        }
    }
    let cars = kinds.iter().zip(demand).zip(pneumatic.iter_mut());
    if e_all >= d_all {
        // Case 1: the electric brake covers the whole unit.
        for (_, p) in cars {
            *p = 0.0;
        }
    } else if e_all >= d_motor {
        // Case 2: the trailers cover the deficit, in proportion to their own demand. With a
        // single trailer (all the paper's units) this is the paper's (ΣF − ΣFEB)·(1 − U).
        let deficit = d_all - e_all;
        for ((kind, d), p) in cars {
            *p = match kind {
                CarKind::Trailer if d_trailer > 0.0 => deficit * d / d_trailer,
                _ => 0.0,
            };
        }
    } else {
        // Case 3: trailers take their full demand, the motor cars share the rest equally.
        let share = (d_motor - e_all) / motors.max(1) as f64;
        for ((kind, d), p) in cars {
            *p = match kind {
                CarKind::Trailer => *d,
                CarKind::Motor => share,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use CarKind::{Motor as M, Trailer as T};

    #[test]
    fn tm_unit_at_speed_puts_the_deficit_on_the_trailer() {
        let kinds = [T, M];
        let demand = [48_000.0, 50_000.0];
        let mut req = [0.0; 2];
        electric_request(&kinds, &demand, &[0.0, 84_000.0], &mut req);
        assert_eq!(req, [0.0, 84_000.0]);
        let mut p = [0.0; 2];
        pneumatic(&kinds, &demand, &req, &mut p);
        assert_eq!(p, [14_000.0, 0.0]);
    }

    #[test]
    fn weak_electric_puts_air_on_every_car() {
        let kinds = [M, M, T];
        let demand = [60.0, 60.0, 57.6];
        let electric = [20.0, 20.0, 0.0];
        let mut p = [0.0; 3];
        pneumatic(&kinds, &demand, &electric, &mut p);
        assert_eq!(p, [40.0, 40.0, 57.6]);
    }

    #[test]
    fn a_unit_without_motor_car_is_all_pneumatic() {
        let kinds = [T, T];
        let demand = [30.0, 10.0];
        let mut p = [0.0; 2];
        pneumatic(&kinds, &demand, &[0.0, 0.0], &mut p);
        assert_eq!(p, [30.0, 10.0]);
    }

    #[test]
    fn several_trailers_share_in_proportion() {
        let kinds = [T, M, T];
        let demand = [30.0, 50.0, 10.0];
        let mut p = [0.0; 3];
        pneumatic(&kinds, &demand, &[0.0, 70.0, 0.0], &mut p);
        assert_eq!(p, [15.0, 0.0, 5.0]);
    }
}
