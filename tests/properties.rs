//! Invariants of the core over random consists, levels, speeds and masses.

use emu_brake::config::params::{CarMass, Params};
use emu_brake::model::blending;
use emu_brake::model::consist::{CarKind, Consist};
use emu_brake::model::curves::BrakeLevel;
use emu_brake::model::simulator::{RunSpec, Simulator};
use proptest::prelude::*;

fn consist() -> impl Strategy<Value = Consist> {
    prop::collection::vec(prop::collection::vec(any::<bool>(), 1..=4), 1..=16).prop_map(|units| {
        let mut cars = 0;
        let kept: Vec<String> = units
            .into_iter()
            .take_while(|u| {
                cars += u.len();
                cars <= 32
            })
            .map(|u| u.iter().map(|m| if *m { 'M' } else { 'T' }).collect())
            .collect();
        Consist::parse(&kept.join("+")).expect("generated consists are valid")
    })
}

fn level() -> impl Strategy<Value = BrakeLevel> {
    prop_oneof![
        (1u8..=7).prop_map(BrakeLevel::Service),
        Just(BrakeLevel::Emergency)
    ]
}

prop_compose! {
    fn params()(
        consist in consist(),
        motor_t in 30.0..80.0f64,
        trailer_t in 25.0..75.0f64,
        gamma in 0.0..0.15f64,
        eb_uses_electric in any::<bool>(),
        max_force_kn in 0.0..150.0f64,
        max_power_kw in 100.0..8000.0f64,
        override_mass in prop::option::of((0usize..32, 20.0..90.0f64)),
    ) -> Params {
        let mut p = Params::default();
        p.mass.motor_t = motor_t;
        p.mass.trailer_t = trailer_t;
        p.mass.gamma = gamma;
        if let Some((car, mass_t)) = override_mass {
            p.mass.overrides.push(CarMass { car: car % consist.cars() + 1, mass_t });
        }
        p.consist = consist;
        p.electric.eb_uses_electric = eb_uses_electric;
        p.electric.max_force_kn = max_force_kn;
        p.electric.max_power_kw = max_power_kw;
        p
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn every_step_of_every_stop_keeps_the_invariants(
        p in params(), level in level(), v0_kmh in 5.0..350.0f64,
    ) {
        let model = p.model().unwrap();
        // 1N from 350 km/h takes over ten minutes.
        let spec = RunSpec { level, v0_kmh, dt_s: 0.01, t_max_s: 3600.0 };
        let spring = model.cylinder.spring_pressure_kpa();
        let mut sim = Simulator::new(&model, spec);
        let (mut v_prev, mut x_prev) = (v0_kmh, 0.0);
        let mut steps = 0;
        while let Some(s) = sim.step() {
            steps += 1;
            for unit in model.consist.units() {
                let r = unit.cars();
                let demand: f64 = s.demand_n[r.clone()].iter().sum();
                let given: f64 = s.electric_n[r.clone()].iter().sum::<f64>()
                    + s.pneumatic_n[r.clone()].iter().sum::<f64>();
                prop_assert!((given - demand).abs() <= 1e-9 * demand.max(1.0),
                    "unit at car {}: {given} N given for {demand} N demanded", unit.first + 1);
            }
            for j in 0..model.consist.cars() {
                prop_assert!(s.electric_n[j] >= 0.0 && s.pneumatic_n[j] >= 0.0);
                prop_assert!(s.electric_n[j] <= s.capacity_n[j] + 1e-9);
                if model.consist.kinds()[j] == CarKind::Trailer {
                    prop_assert_eq!(s.electric_n[j], 0.0);
                }
                prop_assert!(s.pressure_kpa[j] >= spring - 1e-12);
            }
            prop_assert!(s.v_kmh <= v_prev + 1e-12, "speed rose from {v_prev} to {}", s.v_kmh);
            prop_assert!(s.x_m >= x_prev);
            prop_assert!(s.v_kmh >= 0.0);
            v_prev = s.v_kmh;
            x_prev = s.x_m;
        }
        prop_assert!(steps > 0);
        prop_assert_eq!(v_prev, 0.0, "every braking level stops the train on level track");
    }

    /// The node feeds the blending whatever the TCUs achieved, not what offline would give.
    #[test]
    fn blending_with_any_achieved_electric_force_adds_up(
        kinds in prop::collection::vec(any::<bool>(), 1..=4),
        demand in prop::collection::vec(0.0..80_000.0f64, 4),
        achieved in prop::collection::vec(0.0..1.0f64, 4),
    ) {
        let kinds: Vec<CarKind> =
            kinds.iter().map(|m| if *m { CarKind::Motor } else { CarKind::Trailer }).collect();
        let n = kinds.len();
        let demand = &demand[..n];
        let cap: Vec<f64> = kinds.iter().map(|k| if *k == CarKind::Motor { 100_000.0 } else { 0.0 }).collect();
        let mut req = vec![0.0; n];
        blending::electric_request(&kinds, demand, &cap, &mut req);
        // A TCU delivers any fraction of its request (derated, failing, ramping).
        let electric: Vec<f64> = req.iter().zip(&achieved).map(|(r, f)| r * f).collect();
        let mut air = vec![0.0; n];
        blending::pneumatic(&kinds, demand, &electric, &mut air);
        let total: f64 = demand.iter().sum();
        let given: f64 = electric.iter().sum::<f64>() + air.iter().sum::<f64>();
        prop_assert!((given - total).abs() <= 1e-9 * total.max(1.0));
        prop_assert!(air.iter().all(|f| *f >= 0.0));
        prop_assert!(req.iter().sum::<f64>() <= total + 1e-9);
    }
}
