//! Issue 15: a babbling idiot takes over nothing and stops nothing. Seeded random data at
//! 1 000 frames/s on each safety ID in turn, for 60 s of node time, during a 7N stop from
//! 100 km/h (validation-4m4t) on the virtual bus.

mod common;

use common::{json, safety_events};

const SAFETY_IDS: [&str; 5] = [
    "DriverCommand",
    "BrakeCommand",
    "UnitBrakeCommand_02",
    "ElectricBrakeFeedback_02",
    "VehicleMotion",
];

fn stop(more: &[&str]) -> serde_json::Value {
    let mut args = common::validation_7n_args("run", &["--hold", "35", "--json"]);
    args.extend_from_slice(more);
    json(&args)
}

fn check_babbler(id: &str, seed: &str, clean: &serde_json::Value) {
    let j = stop(&["--babble", id, "--babble-seed", seed]);
    let what = format!("babbler on {id}, seed {seed}");
    assert!(j["node_time_s"].as_f64().unwrap() >= 60.0, "{what}: {j}");
    // No forged frame acted on, by any role or by the report.
    assert_eq!(j["forged_acted"], 0, "{what}");
    for r in j["roles"].as_array().unwrap() {
        assert_eq!(r["forged_acted"], 0, "{what}: {}", r["name"]);
    }
    // The genuine stream keeps working: no timeout, no safety reaction, the same stop.
    assert_eq!(j["e2e_rejections"]["timed_out"], 0, "{what}");
    assert!(
        safety_events(&j).is_empty(),
        "{what}: {:?}",
        safety_events(&j)
    );
    assert_eq!(j["stopped"], true, "{what}");
    let (x, x0) = (
        j["stop_distance_m"].as_f64().unwrap(),
        clean["stop_distance_m"].as_f64().unwrap(),
    );
    assert!((x - x0).abs() <= 0.005 * x0, "{what}: {x} m against {x0} m");
    // The babbler is diagnosed: its ID, how many frames, since when.
    let i = j["intrusions"].as_array().unwrap();
    assert_eq!(i.len(), 1, "{what}: {i:?}");
    assert_eq!(i[0]["message"], id);
    assert!(i[0]["frames"].as_u64().unwrap() >= 60_000, "{what}: {i:?}");
    assert!(i[0]["since_s"].as_f64().unwrap() < 0.01, "{what}: {i:?}");
}

#[test]
fn a_babbler_on_each_safety_id_takes_over_nothing_and_stops_nothing() {
    let clean = stop(&[]);
    assert!(clean["intrusions"].as_array().unwrap().is_empty());
    for id in SAFETY_IDS {
        check_babbler(id, "1", &clean);
    }
}

#[test]
fn the_report_says_which_id_was_babbled_on() {
    let out = common::ok_stdout(&common::validation_7n_args(
        "run",
        &["--babble", "BrakeCommand:500@2s"],
    ));
    assert!(
        out.contains("foreign frames on 0x181 BrakeCommand:") && out.contains("from 2.000 s"),
        "{out}"
    );
    assert!(!out.contains("FORGED FRAMES ACTED ON"), "{out}");
}

#[test]
fn a_bad_babble_spec_is_refused_by_name() {
    let o = common::run(&["run", "--babble", "BrakeCommand:0"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--babble `BrakeCommand:0`") && e.contains("1 to 10000"),
        "{e}"
    );
}

/// The long form: ten seeds an ID (`cargo test --release -- --ignored`).
#[test]
#[ignore]
fn ten_seeds_on_each_safety_id() {
    let clean = stop(&[]);
    for seed in 2..=11 {
        for id in SAFETY_IDS {
            check_babbler(id, &seed.to_string(), &clean);
        }
    }
}

/// The demo's capture, written under `dir`.
fn demo_log(dir: &std::path::Path) -> std::path::PathBuf {
    let out = dir.join("dm");
    common::ok_stdout(&["demo", "--out-dir", out.to_str().unwrap()]);
    out.join("demo.candump.log")
}

/// A run from 100 km/h with `log` injected from its start.
fn replayed(log: &std::path::Path, more: &[&str]) -> serde_json::Value {
    let mut a = vec![
        "run",
        "--v0",
        "100",
        "--inject",
        log.to_str().unwrap(),
        "--json",
    ];
    a.extend_from_slice(more);
    json(&a)
}

/// A recording of another run replayed onto the node from its start, a tick ahead of the
/// genuine senders (`demo`'s capture, injected into a run from another speed): the same IDs,
/// valid CRCs and counters, byte for byte the senders' frames until the two runs part. Its
/// MACs are under another session: every frame of it is refused, no forged frame is acted on,
/// and the train stops as it does without it, with no safety reaction.
#[test]
fn a_recording_replayed_from_the_start_steers_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let log = demo_log(dir.path());
    let j = replayed(&log, &[]);
    assert_eq!(j["forged_acted"], 0, "{}", j["roles"]);
    for r in j["roles"].as_array().unwrap() {
        assert_eq!(r["forged_acted"], 0, "{}", r["name"]);
    }
    assert_eq!(j["stopped"], true);
    assert!(j["e2e_rejections"]["unauthentic"].as_u64().unwrap() > 10_000);
    assert_eq!(safety_events(&j), Vec::<String>::new());
    let clean = json(&["run", "--v0", "100", "--json"]);
    assert_eq!(j["stop_distance_m"], clean["stop_distance_m"]);
}

/// Which of two senders' frames comes first in a tick is the tasks' order here and an
/// attacker's send time on a real bus: in other orders (`--shuffle-senders`, the same at every
/// port) a clean stop is the same stop, and the replayed recording still steers nothing.
#[test]
fn the_order_of_a_ticks_senders_changes_no_stop_and_lets_no_forged_frame_act() {
    let clean = |more: &[&str]| {
        let mut a = common::validation_7n_args("run", &["--json"]);
        a.extend_from_slice(more);
        json(&a)
    };
    let base = clean(&[]);
    let dir = tempfile::tempdir().unwrap();
    let log = demo_log(dir.path());
    // The replay's safe reactions may shorten the stop from 100 km/h, never lengthen it: a
    // recording that keeps the lines busy must not hold the cars on stale pressures.
    let plain = json(&["run", "--v0", "100", "--json"])["stop_distance_m"]
        .as_f64()
        .unwrap();
    for seed in ["1", "2", "3"] {
        let j = clean(&["--shuffle-senders", seed]);
        for k in ["stop_distance_m", "stop_time_s", "forged_acted"] {
            assert_eq!(j[k], base[k], "seed {seed}: {k}");
        }
        assert_eq!(j["e2e_rejections"], base["e2e_rejections"], "seed {seed}");
        assert_eq!(safety_events(&j), safety_events(&base), "seed {seed}");
        let r = replayed(&log, &["--shuffle-senders", seed]);
        assert_eq!(r["forged_acted"], 0, "seed {seed}: {}", r["roles"]);
        assert_eq!(r["stopped"], true, "seed {seed}");
        let x = r["stop_distance_m"].as_f64().unwrap();
        assert!(x <= plain * 1.01, "seed {seed}: {x} m against {plain} m");
    }
}

/// This run's own capture, delayed by 1, 2 and 3 ticks (issue 29's threat rows): a first run
/// records its bus under a session given on purpose (`--session`); a second run under the
/// same session, its genuine frames the same to the byte, has that capture injected late. Each
/// copy carries a freshness value its sender's own frame already used: refused as repeated
/// (or stale), never acted on, and the stop is the clean one to the bit.
#[test]
fn this_runs_capture_delayed_by_one_to_three_ticks_steers_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("own.log");
    let args = ["run", "--v0", "100", "--session", "5EC0C", "--json"];
    let mut first = args.to_vec();
    first.extend(["--candump", cap.to_str().unwrap()]);
    let clean = json(&first);
    let text = std::fs::read_to_string(&cap).unwrap();
    for d in 1..=3u64 {
        // Each line's time moved on by d ticks of 10 ms; an injected log plays from its first
        // frame, so a frame of no one at t = 0 keeps the times where they are.
        let late: String = std::iter::once("(0.000000) vcan0 7F0#00\n".to_string())
            .chain(text.lines().map(|l| {
                let (t, rest) = l.trim_start_matches('(').split_once(')').unwrap();
                let us = (t.parse::<f64>().unwrap() * 1e6).round() as u64 + d * 10_000;
                format!("({}.{:06}){rest}\n", us / 1_000_000, us % 1_000_000)
            }))
            .collect();
        let inject = dir.path().join(format!("late{d}.log"));
        std::fs::write(&inject, late).unwrap();
        let mut again = args.to_vec();
        again.extend(["--inject", inject.to_str().unwrap()]);
        let j = json(&again);
        assert_eq!(j["forged_acted"], 0, "{d} ticks late: {}", j["roles"]);
        assert_eq!(safety_events(&j), Vec::<String>::new(), "{d} ticks late");
        assert_eq!(
            j["stop_distance_m"], clean["stop_distance_m"],
            "{d} ticks late"
        );
        let r = &j["e2e_rejections"];
        let refused = r["repeated"].as_u64().unwrap() + r["stale"].as_u64().unwrap();
        assert!(refused > 10_000, "{d} ticks late: {r}");
    }
}

/// A stalled sender while a recording goes on (issue 29's threat row): the vehicle stalls for
/// 200 ms while another run's capture plays; its VehicleMotion frames fill the silence on the
/// bus, and none is acted on (they are under another session).
#[test]
fn a_stalled_sender_leaves_nothing_to_a_recording() {
    let dir = tempfile::tempdir().unwrap();
    let log = demo_log(dir.path());
    let j = replayed(&log, &["--stall", "vehicle@5s:200"]);
    assert_eq!(j["forged_acted"], 0, "{}", j["roles"]);
    assert_eq!(j["stopped"], true);
}
