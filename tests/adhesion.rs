//! Adhesion and WSP in the core (issue 14): the limits hold at every step, the unit's force is
//! what the rail can take, a slide's force moves to the trailers, and with adhesion off
//! nothing moves.

use emu_brake::config::params::{Params, Rail, SectionParams};
use emu_brake::config::presets;
use emu_brake::model::adhesion::{Limited, limit_unit};
use emu_brake::model::consist::CarKind;
use emu_brake::model::curves::BrakeLevel;
use emu_brake::model::dynamics::{Advance, Motion, Response};
use emu_brake::model::simulator::{self, RunSpec};
use proptest::prelude::*;

fn paper() -> Params {
    presets::load("paper-tm-mmt").unwrap()
}

fn eb_from(v0_kmh: f64, p: &Params) -> RunSpec {
    RunSpec {
        level: BrakeLevel::Emergency,
        v0_kmh,
        ..p.run.spec()
    }
}

fn on(mut p: Params, rail: Rail, efficiency: f64) -> Params {
    p.adhesion.enabled = true;
    p.adhesion.curve = Some(rail);
    p.adhesion.wsp_efficiency = efficiency;
    p
}

/// Every step: no car's force above μ·m·g·s, nothing negative, and each unit's force
/// min(demand, Σ limits) when the WSP loses nothing (η = 1).
fn check_every_step(p: &Params, spec: RunSpec, exact_sum: bool) -> simulator::Outcome {
    let m = p.model().unwrap();
    let mut slid = 0;
    let o = simulator::run(&m, spec, |s| {
        let g = s.grip.expect("adhesion is on");
        for j in 0..m.consist.cars() {
            let f = s.electric_n[j] + s.pneumatic_n[j];
            assert!(
                f <= g.limit_n[j] * (1.0 + 1e-9) + 1e-6,
                "car {j}: {f} N over {}",
                g.limit_n[j]
            );
            assert!(s.electric_n[j] >= 0.0 && s.pneumatic_n[j] >= 0.0 && s.pressure_kpa[j] >= 0.0);
        }
        slid += g.slide.iter().filter(|x| **x).count();
        if exact_sum {
            for u in m.consist.units() {
                let r = u.cars();
                let sum = |v: &[f64]| v[r.clone()].iter().sum::<f64>();
                let (force, demand, limits) = (
                    sum(s.electric_n) + sum(s.pneumatic_n),
                    sum(s.demand_n),
                    sum(&g.limit_n),
                );
                let want = demand.min(limits);
                assert!(
                    (force - want).abs() <= 1e-6 * want.max(1.0),
                    "t {}: {force} against {want}",
                    s.t_s
                );
            }
        }
    });
    assert!(o.stopped);
    if exact_sum {
        assert!(slid > 0, "the rail should have limited some car");
    }
    o
}

#[test]
fn eb_from_300_on_a_low_rail_stops_longer_and_no_car_passes_its_adhesion() {
    let spec = eb_from(300.0, &paper());
    let dry = check_every_step(&on(paper(), Rail::Dry, 0.85), spec, false);
    let low_rail = on(paper(), Rail::Low, 0.85);
    let low = check_every_step(&low_rail, spec, false);
    let unlimited = simulator::run(&paper().model().unwrap(), spec, |_| {});
    assert!(
        low.stop_distance_m > dry.stop_distance_m * 1.5,
        "{low:?} vs {dry:?}"
    );
    assert!(dry.stop_distance_m >= unlimited.stop_distance_m - 1e-6);
    let s = low.adhesion.as_ref().unwrap();
    assert!(s.slide_time_s.iter().all(|t| *t > 0.0), "{s:?}");
    let lost = simulator::distance_lost_m(&low_rail.model().unwrap(), spec, &low);
    assert!((lost - (low.stop_distance_m - unlimited.stop_distance_m)).abs() < 1e-9);
}

/// The adhesion-limited stop, stepped here on its own: the braking deceleration is each
/// unit's min(demand, μ·g·Σ static mass) over the train's dynamic mass.
fn adhesion_limited_stop(p: &Params, spec: RunSpec, mu: f64) -> f64 {
    let m = p.model().unwrap();
    let static_kg: Vec<f64> = m
        .mass_dyn_kg
        .iter()
        .map(|x| x / (1.0 + p.mass.gamma))
        .collect();
    let mut response = Response::new(spec.dt_s, m.tau_s, m.t1_s, m.t2_s);
    let mut motion = Motion::new(spec.v0_kmh / 3.6);
    loop {
        let v_kmh = motion.v * 3.6;
        let a = response.step(m.curves.target(spec.level, v_kmh)).max(0.0);
        let braking: f64 = m
            .consist
            .units()
            .iter()
            .map(|u| {
                let dyn_kg: f64 = m.mass_dyn_kg[u.cars()].iter().sum();
                let weight: f64 = static_kg[u.cars()].iter().sum::<f64>() * 9.806_65;
                (dyn_kg * a).min(mu * weight)
            })
            .sum();
        let a_total = braking / m.total_mass_dyn_kg
            + m.resistance.decel(v_kmh, motion.x, m.total_mass_dyn_kg);
        if let Advance::Stopped { .. } = motion.advance(a_total, spec.dt_s) {
            return motion.x;
        }
    }
}

#[test]
fn a_wsp_that_loses_nothing_stops_as_the_adhesion_limit_allows() {
    let spec = eb_from(300.0, &paper());
    let wsp = check_every_step(&on(paper(), Rail::Low, 1.0), spec, true);
    let limited = adhesion_limited_stop(&paper(), spec, 0.05);
    let err = (wsp.stop_distance_m - limited) / limited;
    eprintln!(
        "WSP η = 1: {} m, adhesion-limited {limited} m ({err:+.6})",
        wsp.stop_distance_m
    );
    assert!(
        err.abs() < 1e-3,
        "{} m against {limited} m ({err:+.5})",
        wsp.stop_distance_m
    );
    // A real WSP loses some: η = 0.85 stops longer.
    let lossy = simulator::run(&on(paper(), Rail::Low, 0.85).model().unwrap(), spec, |_| {});
    assert!(lossy.stop_distance_m > wsp.stop_distance_m + 1.0);
}

#[test]
fn a_low_patch_under_the_motor_cars_shifts_their_force_to_the_trailers() {
    // TM+MMT, 25 m cars, a dry line with 40 m of low rail: each car crosses it in turn.
    let dry = on(paper(), Rail::Dry, 1.0);
    let mut p = dry.clone();
    p.adhesion.section.push(SectionParams {
        from_m: 300.0,
        to_m: 340.0,
        curve: Some(Rail::Low),
        table: None,
        factor: None,
    });
    let spec = eb_from(200.0, &p);
    let steps = |p: &Params| {
        let mut v = Vec::new();
        simulator::run(&p.model().unwrap(), spec, |s| {
            let g = s.grip.unwrap();
            let force: Vec<f64> = (0..5).map(|j| s.electric_n[j] + s.pneumatic_n[j]).collect();
            v.push((force, g.mu.clone(), g.limit_n.clone()));
        });
        v
    };
    let (patched, plain) = (steps(&p), steps(&dry));
    // The first step with unit 1's motor car (car 2) on the patch and its trailer off it: the
    // two runs were the same until then.
    let k = patched
        .iter()
        .position(|(_, mu, _)| mu[1] < 0.06 && mu[0] > 0.1)
        .expect("car 2 crosses the patch");
    let ((f, _, limit), (f0, _, _)) = (&patched[k], &plain[k]);
    assert!(
        f[1] <= limit[1] * (1.0 + 1e-9) && f[1] < f0[1] - 1000.0,
        "{f:?} vs {f0:?}"
    );
    let moved = f[0] - f0[0];
    assert!(
        moved > 0.9 * (f0[1] - f[1]),
        "the trailer took {moved} N of {} N",
        f0[1] - f[1]
    );
    assert!(
        (f[..2].iter().sum::<f64>() - f0[..2].iter().sum::<f64>()).abs() < 1.0,
        "unit 1 still gives its demand"
    );
    check_every_step(&p, spec, true);
}

#[test]
fn adhesion_off_changes_nothing() {
    let base = paper();
    let mut off = paper();
    off.adhesion.curve = Some(Rail::Low);
    off.adhesion.section.push(SectionParams {
        from_m: 0.0,
        to_m: 1e4,
        curve: None,
        table: None,
        factor: Some(0.1),
    });
    let spec = eb_from(300.0, &base);
    let rows = |p: &Params| {
        let mut all = Vec::new();
        let o = simulator::run(&p.model().unwrap(), spec, |s| {
            let mut r = Vec::new();
            s.csv_row(&mut r);
            all.push(r.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        });
        (o, all)
    };
    let (a, b) = (rows(&base), rows(&off));
    assert_eq!(a.0, b.0);
    assert!(a.0.adhesion.is_none());
    assert_eq!(a.1, b.1, "bit for bit");
}

#[test]
fn a_bad_adhesion_key_is_named() {
    // Refused when the file is read (checked on or off), or at the latest by the model.
    let err = |t: &str| match Params::from_toml(t) {
        Err(e) => e.to_string(),
        Ok(p) => p.model().unwrap_err().to_string(),
    };
    let e = err("[adhesion]\nenabled = true\nwsp_efficiency = 1.5\n");
    assert!(
        e.contains("adhesion.wsp_efficiency") && e.contains("1.5"),
        "{e}"
    );
    let e = err("[adhesion]\nenabled = true\ntable = [[0, 0.2], [0, 0.1]]\n");
    assert!(e.contains("adhesion.table[1][0]"), "{e}");
    let e = err("[adhesion]\ncurve = \"icy\"\n");
    assert!(e.contains("icy") && e.contains("dry"), "{e}");
    let e = err(
        "[adhesion]\nenabled = true\n[[adhesion.section]]\nfrom_m = 10\nto_m = 5\nfactor = 0.5\n",
    );
    assert!(e.contains("adhesion.section[0].to_m"), "{e}");
}

fn kinds() -> impl Strategy<Value = Vec<CarKind>> {
    prop::collection::vec(
        prop_oneof![Just(CarKind::Trailer), Just(CarKind::Motor)],
        1..=4,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// No car above its limit or below zero; with η = 1 the unit gives min(ask, Σ limits);
    /// a shortfall only when every car that does not slide is at its limit.
    #[test]
    fn the_limited_blend_holds_its_invariants(
        kinds in kinds(),
        forces in prop::collection::vec((0.0..80e3f64, 0.0..80e3f64, 0.0..100e3f64), 4),
        efficiency in prop_oneof![Just(1.0), 0.5..1.0f64],
    ) {
        let n = kinds.len();
        let mut e: Vec<f64> = forces.iter().take(n).map(|f| f.0).collect();
        let mut p: Vec<f64> = forces.iter().take(n).map(|f| f.1).collect();
        for (k, e) in kinds.iter().zip(e.iter_mut()) {
            if *k == CarKind::Trailer { *e = 0.0; }
        }
        let limit: Vec<f64> = forces.iter().take(n).map(|f| f.2).collect();
        let ask: f64 = e.iter().chain(&p).sum();
        let mut slide = vec![false; n];
        let short = limit_unit(Limited { kinds: &kinds, limit_n: &limit, electric: &mut e, pneumatic: &mut p, slide: &mut slide }, efficiency);
        let got: f64 = e.iter().chain(&p).sum();
        for j in 0..n {
            prop_assert!(e[j] >= 0.0 && p[j] >= -1e-9);
            prop_assert!(e[j] + p[j] <= limit[j] * (1.0 + 1e-12) + 1e-9);
        }
        prop_assert!(short >= 0.0);
        prop_assert!((got + short - ask).abs() <= 1e-6 * ask.max(1.0));
        if efficiency == 1.0 {
            let want = ask.min(limit.iter().sum());
            prop_assert!((got - want).abs() <= 1e-6 * want.max(1.0), "{} vs {}", got, want);
        }
        if short > 1e-6 {
            for j in 0..n {
                prop_assert!(slide[j] || e[j] + p[j] >= limit[j] * (1.0 - 1e-9));
            }
        }
    }
}
