//! Adhesion on the node (issue 14): the vehicle limits the forces to the rail and sends the
//! limits and slides, the EBCUs blend within them, and the stop is `simulate`'s.

mod common;

use common::{json, ok_stdout, write_file};

fn stop(cmd: &str, more: &[&str]) -> serde_json::Value {
    let mut a = vec![cmd, "--preset", "paper-tm-mmt", "--level", "EB", "--json"];
    a.extend(more);
    json(&a)
}

fn distance(j: &serde_json::Value) -> f64 {
    j["stop_distance_m"].as_f64().unwrap()
}

#[test]
fn on_a_low_rail_the_node_stops_as_simulate_and_the_slides_are_on_the_bus() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("low.log");
    let node = stop(
        "run",
        &[
            "--v0",
            "120",
            "--rail",
            "low",
            "--candump",
            log.to_str().unwrap(),
        ],
    );
    let sim = stop("simulate", &["--v0", "120", "--rail", "low"]);
    let (n, s) = (distance(&node), distance(&sim));
    assert!(((n - s) / s).abs() < 0.005, "node {n} m, simulate {s} m");
    let dry = distance(&stop("simulate", &["--v0", "120"]));
    assert!(
        s > dry * 2.0,
        "a low rail stops far longer: {s} against {dry} m"
    );
    assert_eq!(node["forged_acted"], 0);
    assert_eq!(common::safety_events(&node), Vec::<String>::new());
    // The bus says it: each unit's limits, E2E-protected, and the cars the EBCUs hold.
    let decoded = ok_stdout(&["decode", log.to_str().unwrap()]);
    assert!(!decoded.contains("E2E-FAIL") && !decoded.contains("UNKNOWN"));
    let rail = decoded
        .lines()
        .filter(|l| l.contains("RailAdhesion_02"))
        .count();
    assert!(rail > 50, "{rail} RailAdhesion_02 frames");
    assert!(
        decoded.contains("LimitCar1=23.6 kN"),
        "car 1's 48 t at μ 0.05"
    );
    for car in [
        "CarBrakeStatus_02",
        "CarBrakeStatus_03",
        "CarBrakeStatus_04",
    ] {
        let held = decoded
            .lines()
            .filter(|l| l.contains(car) && l.contains("Slide=YES"))
            .count();
        assert!(held > 50, "{car}: held {held} times");
    }
}

#[test]
fn without_adhesion_nothing_goes_on_the_bus_for_it() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("dry.log");
    let j = stop("run", &["--v0", "120", "--candump", log.to_str().unwrap()]);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(!text.contains(" 680#") && !text.contains(" 681#"));
    let decoded = ok_stdout(&["decode", log.to_str().unwrap()]);
    assert!(!decoded.contains("Slide=YES"));
    assert_eq!(j["stopped"], true);
}

#[test]
fn a_low_patch_slides_the_cars_that_cross_it_and_the_stop_follows_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_file(
        dir.path(),
        "patch.toml",
        "[adhesion]\nenabled = true\ncurve = \"dry\"\n[[adhesion.section]]\nfrom_m = 100.0\nto_m = 160.0\ncurve = \"low\"\n",
    );
    let c = cfg.to_str().unwrap();
    let log = dir.path().join("patch.log");
    let args =
        |cmd: &'static str| vec![cmd, "--config", c, "--level", "EB", "--v0", "200", "--json"];
    let mut run = args("run");
    run.extend(["--candump", log.to_str().unwrap()]);
    let (node, sim) = (json(&run), json(&args("simulate")));
    let (n, s) = (distance(&node), distance(&sim));
    // The EBCUs learn a patch from the next RailAdhesion (100 ms); meanwhile the vehicle's
    // WSP holds the car that crosses it, which `simulate`'s blend knew at once.
    assert!(((n - s) / s).abs() < 0.01, "node {n} m, simulate {s} m");
    let slid = sim["adhesion"]["slide_time_s"].as_array().unwrap();
    assert!(
        slid[2].as_f64().unwrap() > 0.5,
        "car 3 crossed the patch: {slid:?}"
    );
    let decoded = ok_stdout(&["decode", log.to_str().unwrap()]);
    assert!(
        decoded
            .lines()
            .any(|l| l.contains("CarBrakeStatus_03") && l.contains("Slide=YES")),
        "car 3 held on the patch"
    );
    assert_eq!(node["forged_acted"], 0);
}

#[test]
fn a_scenario_lays_a_low_patch_and_its_verdicts_see_the_slide() {
    let out = ok_stdout(&[
        "run",
        "--preset",
        "paper-tm-mmt",
        "--v0",
        "120",
        "--scenario",
        "scripts/scenario-low-patch.toml",
    ]);
    assert!(out.contains("verdict: PASS, 2 of 2"), "{out}");
    let dir = tempfile::tempdir().unwrap();
    let bad = write_file(
        dir.path(),
        "bad.toml",
        "end_s = 10.0\n[[step]]\nt_s = 0.0\nlevel = \"EB\"\n[[adhesion.section]]\nfrom_m = 10.0\nto_m = 5.0\ncurve = \"low\"\n",
    );
    let o = common::run(&["run", "--scenario", bad.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("adhesion.section[0].to_m"), "{e}");
}
