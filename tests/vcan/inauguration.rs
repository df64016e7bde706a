//! Issue 31 on a real vcan0: the CCU and the vehicle start alone, each unit is a process of its
//! own, and the train forms, re-forms and refuses on the bus.

use super::*;

/// `emu-brake run --consist auto` on the interface with `args` (no preset: the units say).
fn auto_command(args: &[&str]) -> Command {
    let mut c = bin();
    c.args(["run", "--bus", &iface(), "--consist", "auto", "--json"])
        .args(args);
    c
}

fn spawn_auto(args: &[&str]) -> Child {
    auto_command(args).stdout(Stdio::piped()).spawn().unwrap()
}

/// A unit's process (its EBCU and TCUs), killed when dropped, as a unit that loses its power:
/// a test that fails leaves no unit on the bus for the next one.
struct Unit(Child);

impl Drop for Unit {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Between two units' starts, as a train's units power up: several process starts at once
/// would take the icount guest's one vCPU from the running train for more than a tick.
const STAGGER: Duration = Duration::from_millis(150);

fn unit(spec: &str, more: &[&str]) -> Unit {
    let mut args = vec!["--roles", "ebcu,tcu", "--unit", spec];
    args.extend(more);
    Unit(auto_command(&args).stdout(Stdio::null()).spawn().unwrap())
}

fn kill(u: Unit) {
    drop(u);
}

fn within(x: f64, sim: f64, what: &str) {
    assert!(
        ((x - sim) / sim).abs() < 0.005,
        "{what}: {x} m vs simulate {sim} m"
    );
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn units_started_as_processes_in_three_seeded_orders_form_tm_mmt_and_stop_as_simulate() {
    let sim = simulate_eb_120("TM+MMT");
    // Seeded orders and gaps (ms) of the two units' processes after the train's.
    for (seed, order, gaps) in [
        (1, ["TM@1:1", "MMT@2:3"], [300, 200]),
        (2, ["MMT@2:3", "TM@1:1"], [100, 400]),
        (3, ["MMT@2:3", "TM@1:1"], [500, 50]),
    ] {
        let train = spawn_auto(&[
            "--roles",
            "driver,ccu,vehicle",
            "--level",
            "EB",
            "--v0",
            "120",
        ]);
        let mut units = Vec::new();
        for (spec, gap) in order.iter().zip(gaps) {
            std::thread::sleep(Duration::from_millis(gap));
            units.push(unit(spec, &["--level", "EB", "--v0", "120"]));
        }
        let j = finish(train);
        units.into_iter().for_each(kill);
        assert_eq!(formed(&j), ["TM+MMT"], "seed {seed}: {order:?}");
        assert_eq!(j["consist"], "TM+MMT");
        within(
            j["stop_distance_m"].as_f64().unwrap(),
            sim,
            &format!("seed {seed}"),
        );
    }
}

/// Three stops: TM+MMT; a TMM coupled at standstill; the MMT uncoupled at standstill.
const THREE_STOPS: &str = r#"
description = "EB, release, couple, EB, release, uncouple, EB"
end_s = 140.0
[[step]]
t_s = 0.0
level = "REL"
[[step]]
t_s = 2.0
level = "EB"
[[step]]
t_s = 40.0
level = "REL"
[[step]]
t_s = 50.0
level = "EB"
[[step]]
t_s = 88.0
level = "REL"
[[step]]
t_s = 98.0
level = "EB"
"#;

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn a_unit_coupled_then_one_uncoupled_at_standstill_reform_the_train_on_the_bus() {
    let dir = tempfile::tempdir().unwrap();
    let s = write_file(dir.path(), "three.toml", THREE_STOPS);
    let train = spawn_auto(&[
        "--roles",
        "driver,ccu,vehicle",
        "--v0",
        "120",
        "--hold",
        "20",
        "--scenario",
        s.to_str().unwrap(),
    ]);
    // A unit's process, too, runs until it has stood for the hold after its last stop.
    let held = ["--v0", "120", "--t-max", "150", "--hold", "20"];
    let tm = unit("TM@1:1", &held);
    std::thread::sleep(STAGGER);
    let mmt = unit("MMT@2:3", &held);
    // Standing from about 31 s to 50 s: the TMM is powered on at 44 s.
    std::thread::sleep(Duration::from_secs(44));
    let tmm = unit("TMM@3:6", &held);
    // Standing from about 79 s to 98 s: the MMT's power goes at 92 s.
    std::thread::sleep(Duration::from_secs(48));
    kill(mmt);
    let j = finish(train);
    [tm, tmm].into_iter().for_each(kill);
    assert_eq!(formed(&j), ["TM+MMT", "TM+MMT+TMM", "TM+TMM"], "{j}");
    let s = stops(&j);
    assert_eq!(s.len(), 3, "{s:?}");
    for (x, c) in s.iter().zip(["TM+MMT", "TM+MMT+TMM", "TM+TMM"]) {
        within(*x, simulate_eb_120(c), c);
    }
    assert!(events(&j, "CCU", "unit_changed_in_motion").is_empty());
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn a_unit_killed_in_motion_gives_the_safe_reaction_and_two_with_one_node_id_are_refused() {
    let train = spawn_auto(&[
        "--roles",
        "driver,ccu,vehicle",
        "--level",
        "EB",
        "--v0",
        "120",
    ]);
    let tm = unit("TM@1:1", &["--level", "EB", "--v0", "120"]);
    std::thread::sleep(STAGGER);
    let mmt = unit("MMT@2:3", &["--level", "EB", "--v0", "120"]);
    // Formed after about 1.5 s, braking from then: the MMT's process dies at 8 s.
    std::thread::sleep(Duration::from_secs(8));
    kill(mmt);
    let j = finish(train);
    kill(tm);
    assert_eq!(formed(&j), ["TM+MMT"], "no re-formation");
    assert!(
        !events(&j, "CCU", "unit_changed_in_motion").is_empty(),
        "{j}"
    );
    assert!(!events(&j, "CCU", "node_missing").is_empty());
    assert!(!events(&j, "vehicle", "unit_command_lost").is_empty());
    assert_eq!(
        j["stopped"], true,
        "the lost unit's cars on emergency pressure"
    );

    // Two units answer as node 17: refused, and nothing moves.
    let train = spawn_auto(&[
        "--roles",
        "driver,ccu,vehicle",
        "--level",
        "EB",
        "--v0",
        "120",
        "--t-max",
        "6",
    ]);
    let units: Vec<Unit> = ["TM@1:1", "MMT@2:3", "TMM@2:6"]
        .into_iter()
        .map(|spec| {
            std::thread::sleep(STAGGER);
            unit(spec, &["--t-max", "8"])
        })
        .collect();
    let j = finish(train);
    units.into_iter().for_each(kill);
    let refused = events(&j, "CCU", "formation_refused");
    assert!(
        refused.iter().any(|e| e["why"]
            .as_str()
            .unwrap()
            .contains("two units answer as node 17")),
        "{refused:?}"
    );
    assert!(formed(&j).is_empty());
    assert!(
        events(&j, "vehicle", "brake_applied").is_empty(),
        "it moved"
    );
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn python_canopen_watches_the_ccu_form_the_train_and_reads_it_back() {
    pytest("test_inauguration_watch.py", "1 passed");
}
