//! A virtual run's ticks cost no system call: every role resetting its timer used to wake tokio's
//! driver through its eventfd, one write a role a tick (`shell::ticks`, the pacer). Counted by
//! the kernel (`syscw` of /proc/self/io), the only test of this file so that nothing else writes.

use emu_brake::config::presets;
use emu_brake::config::run::RunOptions;
use emu_brake::node::scenario::Scenario;
use std::sync::Arc;

fn write_syscalls() -> u64 {
    let io = std::fs::read_to_string("/proc/self/io").expect("/proc/self/io");
    io.lines()
        .find_map(|l| l.strip_prefix("syscw:"))
        .and_then(|v| v.trim().parse().ok())
        .expect("a syscw line")
}

#[test]
fn a_virtual_stop_does_not_write_a_syscall_a_tick() {
    let p = presets::load("paper-tm-mmt").unwrap();
    let model = Arc::new(p.model().unwrap());
    let opts = RunOptions::virtual_run(
        Scenario::emergency(p.run.t_max_s),
        p.run.dt_s,
        p.run.v0_kmh,
        p.run.t_max_s,
    );
    let before = write_syscalls();
    let r = emu_brake::shell::run::run_blocking(model, opts.checked().unwrap()).unwrap();
    let writes = write_syscalls() - before;
    let ticks: u64 = r.tasks.iter().map(|t| t.ticks).sum();
    assert!(r.stopped, "the stop ran");
    assert!(ticks > 20_000, "{ticks} role ticks");
    assert!(
        writes < ticks / 100,
        "{writes} writes for {ticks} role ticks"
    );
}
