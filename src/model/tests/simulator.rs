//! Unit tests of the offline run: the closed form, air alone, the time limit.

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
