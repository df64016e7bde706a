//! Nanoseconds per car-step of the offline core: a 24-car consist (8 units of TMM/MMT), an EB
//! stop from 350 km/h at dt = 1 ms. Criterion's throughput line reads in car-steps per second;
//! `ns/car-step` = 1e9 / that figure, and is printed once at the start.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use emu_brake::config::params::Params;
use emu_brake::model::consist::Consist;
use emu_brake::model::curves::BrakeLevel;
use emu_brake::model::simulator::{self, RunSpec};
use std::hint::black_box;
use std::time::Instant;

fn bench(c: &mut Criterion) {
    let p = Params {
        consist: Consist::parse("TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT").unwrap(),
        ..Default::default()
    };
    let model = p.model().unwrap();
    let spec = RunSpec {
        level: BrakeLevel::Emergency,
        v0_kmh: 350.0,
        dt_s: 0.001,
        t_max_s: 600.0,
    };
    let steps = simulator::run(&model, spec, |_| {}).steps;
    let car_steps = steps * model.consist.cars() as u64;
    let t0 = Instant::now();
    let reps = 5;
    for _ in 0..reps {
        black_box(simulator::run(&model, spec, |s| {
            black_box(s.pressure_kpa);
        }));
    }
    let ns = t0.elapsed().as_nanos() as f64 / (reps as f64 * car_steps as f64);
    println!("eb-350-24cars: {steps} steps x 24 cars, {ns:.2} ns/car-step (quick pass)");

    let mut g = c.benchmark_group("simulate");
    g.throughput(Throughput::Elements(car_steps));
    g.sample_size(20);
    g.bench_function("eb-350-24cars-dt1ms", |b| {
        b.iter(|| {
            simulator::run(black_box(&model), spec, |s| {
                black_box(s.pressure_kpa);
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
