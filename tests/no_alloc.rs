//! The step must not allocate: a counting global allocator watches a whole stop.

use emu_brake::consist::Consist;
use emu_brake::curves::BrakeLevel;
use emu_brake::params::Params;
use emu_brake::simulator::{RunSpec, Simulator};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_whole_stop_allocates_nothing_after_setup() {
    let mut p = Params {
        consist: Consist::parse("TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT").unwrap(),
        ..Default::default()
    };
    p.resistance.gradient_profile = vec![emu_brake::dynamics::GradientSection {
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
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut steps = 0u64;
    while let Some(s) = sim.step() {
        steps += s.k.min(1);
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert!(steps > 80_000);
    assert_eq!(
        after - before,
        0,
        "{} allocations in {steps} steps",
        after - before
    );
}
