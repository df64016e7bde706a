//! The roles' control step does not allocate: every role of paper-tm-mmt, wired together in
//! process (each tick's frames delivered at the next), is watched by a counting allocator over
//! 1000 steady ticks of an EB stop.

use emu_brake::node::scenario::Scenario;
use emu_brake::node::{
    NodeConfig, Role, ccu::Ccu, driver::Driver, ebcu::Ebcu, tcu::Tcu, vehicle::Vehicle,
};
use emu_brake::params::Params;
use emu_brake::protocol::frame::Frame;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Arc;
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
fn steady_ticks_allocate_nothing() {
    let model = Arc::new(Params::default().model().unwrap());
    let cfg = NodeConfig {
        model,
        tick_s: 0.01,
        v0_kmh: 300.0,
        timeout_ticks: 3,
        max_lost: 1,
        tcu_time_constant_s: 0.05,
        feedback_delay_ticks: 2,
    };
    let mut roles: Vec<Box<dyn Role>> = vec![
        Box::new(Driver::new(Scenario::emergency(600.0)).unwrap()),
        Box::new(Ccu::new(&cfg).unwrap()),
        Box::new(Ebcu::new(&cfg, 1).unwrap()),
        Box::new(Ebcu::new(&cfg, 2).unwrap()),
        Box::new(Tcu::new(&cfg, 2, None).unwrap()),
        Box::new(Tcu::new(&cfg, 3, None).unwrap()),
        Box::new(Tcu::new(&cfg, 4, None).unwrap()),
        Box::new(Vehicle::new(&cfg).unwrap()),
    ];
    let mut bus: Vec<Frame> = Vec::with_capacity(1024);
    let mut next: Vec<Frame> = Vec::with_capacity(1024);
    let mut before = 0;
    let mut frames = 0usize;
    for k in 1..=1500u64 {
        if k == 501 {
            before = ALLOCS.load(Ordering::SeqCst);
        }
        let t = k as f64 * 0.01;
        for r in roles.iter_mut() {
            for f in &bus {
                r.on_frame(t - 0.005, f);
            }
        }
        next.clear();
        for r in roles.iter_mut() {
            r.on_tick(t, &mut |f| next.push(f));
        }
        frames += next.len();
        std::mem::swap(&mut bus, &mut next);
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert!(frames > 12_000, "{frames} frames");
    // The stop is under way (no state change in this window, so no event text either).
    let events: usize = roles.iter().map(|r| r.events().len()).sum();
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
