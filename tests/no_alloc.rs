//! The control path must not allocate. One counting global allocator, counting per thread so
//! that the tests of this file may run side by side, watches a whole offline stop and 1000
//! steady ticks of every role of the node.

use emu_brake::config::params::Params;
use emu_brake::model::consist::Consist;
use emu_brake::model::curves::BrakeLevel;
use emu_brake::model::simulator::{RunSpec, Simulator};
use emu_brake::node::lockstep::Lockstep;
use emu_brake::node::plan::{Plan, RoleSet};
use emu_brake::node::scenario::Scenario;
use emu_brake::node::{NodeConfig, Role};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;

struct Counting;

thread_local! {
    // Const-initialised, so reading it from inside the allocator never allocates.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

#[test]
fn a_whole_stop_allocates_nothing_after_setup() {
    let mut p = Params {
        consist: Consist::parse("TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT").unwrap(),
        ..Default::default()
    };
    p.resistance.gradient_profile = vec![emu_brake::model::dynamics::GradientSection {
        from_m: 1000.0,
        permille: 3.0,
    }];
    let model = p.model().unwrap();
    let spec = RunSpec {
        level: BrakeLevel::Emergency,
        v0_kmh: 350.0,
        dt_s: 0.001,
        t_max_s: 600.0,
    };
    let mut sim = Simulator::new(&model, spec);
    let before = allocs();
    let mut steps = 0u64;
    while let Some(s) = sim.step() {
        steps += s.k.min(1);
    }
    let after = allocs();
    assert!(steps > 80_000);
    assert_eq!(
        after - before,
        0,
        "{} allocations in {steps} steps",
        after - before
    );
}

#[test]
fn steady_ticks_of_every_role_allocate_nothing() {
    let model = Arc::new(Params::default().model().unwrap());
    let cfg = NodeConfig {
        tcu_time_constant_s: 0.05,
        ..NodeConfig::new(model, 0.01, 300.0)
    };
    let plan = Plan {
        roles: RoleSet::ALL,
        units: None,
        scenario: Scenario::emergency(600.0),
        faults: Vec::new(),
        train: Default::default(),
    };
    let roles: Vec<Box<dyn Role>> = plan.build(&cfg).unwrap();
    assert_eq!(roles.len(), 8, "driver, CCU, 2 EBCUs, 3 TCUs, vehicle");
    let mut bus = Lockstep::new(roles);
    // 500 ticks to settle: the EB latch, the application and every heartbeat's first frame.
    bus.run(500);
    let before = allocs();
    let mut frames = 0usize;
    for _ in 0..1000 {
        bus.step();
        frames += bus.frames().len();
    }
    let after = allocs();
    assert!(frames > 8_000, "{frames} frames");
    let events: usize = bus.roles.iter().map(|r| r.events().len()).sum();
    assert!(
        events >= 2,
        "the EB latch and the brake application were recorded"
    );
    assert_eq!(
        after - before,
        0,
        "{} allocations in 1000 ticks",
        after - before
    );
}
