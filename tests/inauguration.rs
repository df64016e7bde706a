//! Issue 31 on the virtual bus, through the real binary: a train that forms itself from the
//! units on the bus (`run --consist auto`), in seeded boot orders, re-forms at standstill when
//! a unit couples or uncouples, takes a change in motion as a fault, and refuses a train it
//! cannot form, which then does not move.

mod common;
use common::*;
use serde_json::Value;

/// A seeded order of `n` units and their boot times: unit `order[i]` boots at `i` × 70 ms
/// (an LCG, so that the test needs no random crate and every seed is the same everywhere).
fn boot_order(seed: u64, n: usize) -> Vec<(usize, f64)> {
    let mut x = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    let mut slots: Vec<usize> = (1..=n).collect();
    for i in (1..n).rev() {
        x = x
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        slots.swap(i, (x >> 33) as usize % (i + 1));
    }
    slots
        .into_iter()
        .enumerate()
        .map(|(i, s)| (s, 0.07 * i as f64))
        .collect()
}

fn couples(order: &[(usize, f64)]) -> Vec<String> {
    order
        .iter()
        .flat_map(|(s, t)| ["--couple".to_string(), format!("{s}@{t:.2}s")])
        .collect()
}

fn auto(args: &[String]) -> Value {
    let mut all: Vec<String> = ["run", "--consist", "auto", "--json"]
        .map(String::from)
        .to_vec();
    all.extend(args.iter().cloned());
    let refs: Vec<&str> = all.iter().map(String::as_str).collect();
    json(&refs)
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn paper_tm_mmt_forms_from_its_two_units_in_three_seeded_boot_orders_and_stops_as_simulate() {
    let sim = simulate_eb_120("TM+MMT");
    for seed in [1, 2, 3] {
        let order = boot_order(seed, 2);
        let mut args = strings(&["--v0", "120", "--level", "EB"]);
        args.extend(couples(&order));
        let j = auto(&args);
        assert_eq!(j["consist"], "TM+MMT", "seed {seed}: {order:?}");
        let formed = events(&j, "CCU", "train_formed");
        assert_eq!(formed.len(), 1, "seed {seed}: formed once");
        assert_eq!(formed[0]["nodes"], serde_json::json!([16, 17]));
        let x = j["stop_distance_m"].as_f64().unwrap();
        assert!(
            ((x - sim) / sim).abs() < 0.005,
            "seed {seed}: {x} m vs {sim} m"
        );
        assert_eq!(safety_events(&j), Vec::<String>::new(), "seed {seed}");
    }
}

#[test]
fn r1s_four_units_in_ten_seeded_boot_orders_form_the_same_train_and_stop_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let mut first: Option<(String, Value, Value)> = None;
    for seed in 1..=10 {
        let order = boot_order(seed, 4);
        let csv = dir.path().join(format!("r1-{seed}.csv"));
        let mut args = strings(&["--preset", "r1", "--v0", "200", "--level", "7N"]);
        args.extend(["--csv".into(), csv.display().to_string()]);
        args.extend(couples(&order));
        let j = auto(&args);
        assert_eq!(j["consist"], "TM+MT+TM+MT", "seed {seed}: {order:?}");
        let trace = std::fs::read_to_string(&csv).unwrap();
        let now = (
            trace,
            j["stop_distance_m"].clone(),
            j["stop_time_s"].clone(),
        );
        match &first {
            None => first = Some(now),
            Some(f) => assert!(*f == now, "seed {seed} ({order:?}) stops otherwise"),
        }
    }
}

/// EB from 120 km/h at 1 s, released at 40 s (standing since about 30 s), EB again at 50 s.
const TWO_STOPS: &str = r#"
description = "EB, standstill, release, EB again"
end_s = 100.0
[[step]]
t_s = 0.0
level = "REL"
[[step]]
t_s = 1.0
level = "EB"
[[step]]
t_s = 40.0
level = "REL"
[[step]]
t_s = 50.0
level = "EB"
"#;

fn two_stops(units: &[&str], more: &[&str]) -> Value {
    two_stops_with(units, more, "")
}

/// The two stops, with more keys in the scenario file (`couple`, `uncouple`).
fn two_stops_with(units: &[&str], more: &[&str], keys: &str) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{keys}\n{TWO_STOPS}");
    let s = write_file(dir.path(), "two-stops.toml", &text);
    let mut args = strings(&["--v0", "120", "--hold", "20", "--scenario"]);
    args.push(s.display().to_string());
    for u in units {
        args.extend(["--unit".to_string(), u.to_string()]);
    }
    args.extend(strings(more));
    auto(&args)
}

#[test]
fn a_unit_coupled_at_standstill_lengthens_the_train_and_its_stop_is_simulates() {
    let j = two_stops(&["TM@1:1", "MMT@2:3", "TMM@3:6"], &["--couple", "3@45s"]);
    assert_eq!(formed(&j), ["TM+MMT", "TM+MMT+TMM"]);
    let s = stops(&j);
    assert_eq!(s.len(), 2, "{s:?}");
    for (x, c) in s.iter().zip(["TM+MMT", "TM+MMT+TMM"]) {
        let sim = simulate_eb_120(c);
        assert!(((x - sim) / sim).abs() < 0.005, "{c}: {x} m vs {sim} m");
    }
    assert_eq!(events(&j, "vehicle", "train_taken").len(), 2);
    assert_eq!(safety_events(&j), Vec::<String>::new());
}

#[test]
fn uncoupling_the_middle_unit_at_standstill_gives_tm_tmm_and_its_stop() {
    // The scenario uncouples it (its `uncouple` key).
    let j = two_stops_with(
        &["TM@1:1", "MMT@2:3", "TMM@3:6"],
        &[],
        r#"uncouple = ["2@45s"]"#,
    );
    assert_eq!(formed(&j), ["TM+MMT+TMM", "TM+TMM"]);
    let s = stops(&j);
    assert_eq!(s.len(), 2, "{s:?}");
    let sim = simulate_eb_120("TM+TMM");
    assert!(((s[1] - sim) / sim).abs() < 0.005, "{} m vs {sim} m", s[1]);
    // Its nodes were missed until the heartbeats said it had left; not at the end.
    let ccu = (j["roles"].as_array().unwrap().iter())
        .find(|r| r["name"] == "CCU")
        .unwrap();
    assert_eq!(ccu["missing_at_end"], serde_json::json!([]));
    assert!(events(&j, "CCU", "unit_changed_in_motion").is_empty());
}

#[test]
fn a_unit_killed_in_motion_is_a_fault_with_the_safe_reaction_never_a_reformation() {
    let j = two_stops(&["TM@1:1", "MMT@2:3"], &["--uncouple", "2@10s"]);
    assert_eq!(formed(&j), ["TM+MMT"], "no re-formation");
    assert!(!events(&j, "CCU", "unit_changed_in_motion").is_empty());
    let safety = safety_events(&j);
    for want in [
        "unit_changed_in_motion",
        "node_missing",
        "unit_command_lost",
    ] {
        assert!(
            safety.iter().any(|e| e.contains(want)),
            "{want}: {safety:?}"
        );
    }
    // The lost unit's cars braked on emergency pressure: the first stop is still made.
    assert_eq!(stops(&j).len(), 1);
}

/// A train that was refused: the event names the cause, no node is started, nothing moves.
fn assert_refused(j: &Value, why: &str) {
    let r = events(j, "CCU", "formation_refused");
    assert!(
        r.iter().any(|e| e["why"].as_str().unwrap().contains(why)),
        "{why}: {r:?}"
    );
    assert!(formed(j).is_empty());
    assert!(events(j, "vehicle", "brake_applied").is_empty(), "it moved");
    assert_eq!(j["stopped"], false);
}

#[test]
fn a_motor_car_without_its_tcu_is_refused_and_the_train_does_not_move() {
    let j = auto(&strings(&[
        "--v0",
        "120",
        "--level",
        "EB",
        "--fault",
        "tcu:4@0s:silent",
        "--t-max",
        "5",
    ]));
    assert_refused(
        &j,
        "node 17: car 2 is a motor car and its TCU (node 35) was not heard",
    );
}

#[test]
fn a_node_that_boots_but_does_not_describe_itself_is_refused() {
    // A node 20 (slot 5) that boots and heartbeats, pre-operational, and no server answers for.
    let dir = tempfile::tempdir().unwrap();
    let mut text = "(0.000000) vcan0 714#00\n".to_string();
    for i in 1..50 {
        text.push_str(&format!("({:.6}) vcan0 714#7F\n", 0.1 * f64::from(i)));
    }
    let log = write_file(dir.path(), "boot.log", &text);
    let j = auto(&strings(&[
        "--v0",
        "120",
        "--level",
        "EB",
        "--t-max",
        "5",
        "--inject",
        log.to_str().unwrap(),
    ]));
    assert_refused(
        &j,
        "node 20 describes itself as ``: its 0x2200:1 was not answered",
    );
}

#[test]
fn a_scenario_couples_only_at_standstill_as_its_timeline_has_it() {
    let dir = tempfile::tempdir().unwrap();
    for (entry, want) in [
        (
            "3@10s",
            "`couple[0]` = 3@10s: expected a time at standstill",
        ),
        ("3@10s", "at 10 s the desk commands EB"),
        ("3@0.5s", "and nothing braked yet"),
        ("17@45s", "a unit slot from 1 to 16"),
        ("3@200s", "before end_s (100 s); at 200 s"),
    ] {
        let text = format!("couple = [\"{entry}\"]\n{TWO_STOPS}");
        let s = write_file(dir.path(), "bad.toml", &text);
        let o = run(&[
            "run",
            "--consist",
            "auto",
            "--scenario",
            s.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{entry}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{entry}: {err}");
    }
}

#[test]
fn the_trains_options_are_checked_and_named() {
    let cases: [(&[&str], &str); 6] = [
        (
            &["--unit", "TM@1:1"],
            "--unit: for a train formed on the bus; give --consist auto",
        ),
        (
            &["--consist", "auto", "--unit", "TM@1:1", "--unit", "MMT@2:2"],
            "--unit: units in slots 1 and 2 both claim car slot 2",
        ),
        (
            &["--consist", "auto", "--unit", "TMMMM@1:1"],
            "--unit `TMMMM@1:1`:",
        ),
        (
            &["--consist", "auto", "--unit", "TM@17:1"],
            "unit slot 17: expected 1 to 16",
        ),
        (
            &["--consist", "auto", "--unit", "TM@1:1", "--couple", "2@1s"],
            "--couple `2@1s`: no unit of this process is in slot 2 (here: 1)",
        ),
        (
            &["--consist", "auto", "--rail", "wet"],
            "--consist auto: with --rail or --units",
        ),
    ];
    for (args, want) in cases {
        let mut all = vec!["run"];
        all.extend(args);
        let o = run(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn the_monitor_shows_the_train_forming_and_re_forming_from_the_capture() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("couple.log");
    let _ = two_stops(
        &["TM@1:1", "MMT@2:3", "TMM@3:6"],
        &["--couple", "3@45s", "--candump", cap.to_str().unwrap()],
    );
    let out = ok_stdout(&["monitor", "--once", cap.to_str().unwrap()]);
    assert!(
        out.starts_with("train: TM+MMT+TMM (8 cars in 3 units)"),
        "{out}"
    );
    let formed: Vec<&str> = out
        .lines()
        .filter(|l| l.contains("train formed:"))
        .collect();
    assert_eq!(formed.len(), 2, "{out}");
    assert!(formed[0].ends_with("train formed: TM+MMT") && formed[1].ends_with("TM+MMT+TMM"));
}
