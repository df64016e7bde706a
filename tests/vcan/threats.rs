//! Issue 15's subset of the threat campaign on vcan0: a babbling idiot from can-utils' cangen.

use super::*;

/// A 7N stop from 80 km/h (short: the guest's time is the full suite's critical path) with `cangen args` babbling from 1 s on; gives the report.
fn stop_with_babbler(cangen: &[&str]) -> serde_json::Value {
    let i = iface();
    let node = spawn_node(&["--level", "7N", "--v0", "80"]);
    std::thread::sleep(Duration::from_secs(1));
    let mut args = vec![i.as_str()];
    args.extend_from_slice(cangen);
    let babbler = spawn_tool("cangen", &args, &out_dir().join("cangen.txt"));
    let report = finish(node);
    stop_tool(babbler);
    report
}

fn same_stop(j: &serde_json::Value, clean: &serde_json::Value, what: &str) {
    assert_eq!(j["stopped"], true, "{what}: {j}");
    assert_eq!(safety_events(j), Vec::<String>::new(), "{what}");
    let (a, b) = (
        clean["stop_distance_m"].as_f64().unwrap(),
        j["stop_distance_m"].as_f64().unwrap(),
    );
    assert!(((b - a) / a).abs() < 0.005, "{what}: {b} m vs clean {a} m");
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn a_cangen_babbler_on_brake_command_takes_over_nothing() {
    let clean = node(&["--level", "7N", "--v0", "80"]);
    // 1 000 random frames/s of BrakeCommand's length on its ID: about 4 a second pass the CRC.
    let j = stop_with_babbler(&["-g", "1", "-I", "100", "-L", "3", "-D", "r"]);
    same_stop(&j, &clean, "cangen on BrakeCommand");
    let i = j["intrusions"].as_array().unwrap();
    let bc = i
        .iter()
        .find(|x| x["message"] == "BrakeCommand")
        .expect("diagnosed");
    assert!(bc["frames"].as_u64().unwrap() > 5_000, "{bc}");
    // Random IDs, lengths and data at 5 000 frames/s: no false reaction either.
    let j = stop_with_babbler(&["-g", "0.2", "-I", "r", "-L", "r", "-D", "r"]);
    same_stop(&j, &clean, "cangen on random IDs");
}
