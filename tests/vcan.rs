//! The vcan suite: the real `emu-brake` binary and can-utils on a real SocketCAN interface, with
//! the real clock and a 10 ms tick. These tests are `#[ignore]`d under a plain `cargo test`
//! because they need a vcan interface: `scripts/test.sh` runs them, directly where the kernel has
//! vcan, and in a QEMU guest (`scripts/vm-test.sh`) where it does not.
//!
//! `EMU_BRAKE_VCAN` names the interface (default vcan0); captures for the host's cantools check
//! go to `EMU_BRAKE_VCAN_OUT` (default a temporary folder).

mod common;
use common::*;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn iface() -> String {
    std::env::var("EMU_BRAKE_VCAN").unwrap_or_else(|_| "vcan0".into())
}

fn out_dir() -> PathBuf {
    let d = std::env::var_os("EMU_BRAKE_VCAN_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("emu-brake-vcan"));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A can-utils tool writing its stdout to `path`.
fn spawn_tool(tool: &str, args: &[&str], path: &PathBuf) -> Child {
    let f = std::fs::File::create(path).unwrap();
    let c = Command::new(tool)
        .args(args)
        .stdout(f)
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {tool}: {e} (is can-utils installed?)"));
    std::thread::sleep(Duration::from_millis(300));
    c
}

/// Ends a tool with SIGTERM, so that it flushes its output.
fn stop_tool(mut c: Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &c.id().to_string()])
        .status();
    let _ = c.wait();
}

/// `emu-brake run` on the interface, paper-tm-mmt, a JSON report, and `args`.
fn node_command(args: &[&str]) -> Command {
    let mut c = bin();
    c.args([
        "run",
        "--bus",
        &iface(),
        "--preset",
        "paper-tm-mmt",
        "--json",
    ])
    .args(args);
    c
}

fn node(args: &[&str]) -> serde_json::Value {
    let o = node_command(args).output().unwrap();
    assert!(
        o.status.success(),
        "node failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    timing(&j);
    j
}

/// Says how the run kept time. In the QEMU guest with -icount (`scripts/vm-test.sh` sets
/// `EMU_BRAKE_VCAN_ICOUNT=1`) the guest's clock follows its own instructions, so a busy host
/// cannot make it late: there every tick must be on time. On a host's own vcan0 the host's load
/// decides, and the rules for late ticks keep the results right; it is only said.
fn timing(j: &serde_json::Value) {
    let l = &j["latency_us"];
    eprintln!(
        "node timing: wake p50 {} µs, p99 {} µs, max {} µs; {} ticks missed, {} late",
        l["p50"], l["p99"], l["max"], j["missed_ticks"], j["late_ticks"]
    );
    if std::env::var_os("EMU_BRAKE_VCAN_ICOUNT").is_some() {
        assert_eq!(j["missed_ticks"], 0, "the icount guest missed ticks: {j}");
    }
}

fn spawn_node(args: &[&str]) -> Child {
    node_command(args).stdout(Stdio::piped()).spawn().unwrap()
}

fn finish(c: Child) -> serde_json::Value {
    let o = c.wait_with_output().unwrap();
    assert!(o.status.success(), "node failed");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    timing(&j);
    j
}

fn simulate_distance(v0: &str) -> f64 {
    json(&paper_eb(v0, &["--json"]))["stop_distance_m"]
        .as_f64()
        .unwrap()
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn node_on_vcan_stops_like_simulate_and_its_capture_decodes() {
    let out = out_dir();
    let cap = out.join("node.log");
    let i = iface();
    let candump = spawn_tool("candump", &["-L", &i], &cap);
    let all = node(&["--level", "EB", "--v0", "120"]);
    stop_tool(candump);
    assert_eq!(all["stopped"], true, "{all}");
    assert_eq!(
        safety_events(&all),
        Vec::<String>::new(),
        "a clean run reacts to nothing"
    );
    let d = all["stop_distance_m"].as_f64().unwrap();
    let sim = simulate_distance("120");
    // On a real clock the loop's delays vary by a tick (measured −0.08 %); 1 % is the bound.
    assert!(
        ((d - sim) / sim).abs() < 0.01,
        "vcan0 {d} m vs simulate {sim} m; {all}"
    );

    // The capture decodes completely and every protected frame passes the E2E check.
    let text = std::fs::read_to_string(&cap).unwrap();
    let frames = text.lines().count();
    assert!(frames > 10_000, "only {frames} frames captured");
    let decoded = ok_stdout(&["decode", cap.to_str().unwrap()]);
    assert!(
        !decoded.contains("E2E-FAIL")
            && !decoded.contains("UNKNOWN")
            && !decoded.contains("MALFORMED")
    );

    // The capture carries the frames per second `emu-brake busload` counts for this consist
    // (less the RailAdhesion frames that only a run with adhesion sends), within 2 %.
    // can-utils 2020.11's canbusload counts no CAN FD frame (it read 0 % of this bus), so
    // the capture is the measure: its frames over the seconds they span.
    let load = json(&["busload", "--consist", "TM+MMT", "--json"]);
    let rail: f64 = load["rows"]
        .as_array()
        .unwrap()
        .iter()
        // Not sent in this run: the rails (no adhesion), SYNC (the roles' own timers).
        .filter(|r| r["family"] == "RailAdhesion" || r["family"] == "SYNC")
        .map(|r| r["frames_per_s"].as_f64().unwrap())
        .sum();
    let expect = load["frames_per_s"].as_f64().unwrap() - rail;
    let times: Vec<f64> = text
        .lines()
        .filter_map(|l| l.strip_prefix('(')?.split(')').next()?.parse().ok())
        .collect();
    // The steady middle: from 1 s after the first frame to 1 s before the last.
    let (t0, t1) = (times[0] + 1.0, times[times.len() - 1] - 1.0);
    let n = times.iter().filter(|t| (t0..t1).contains(*t)).count();
    let measured = n as f64 / (t1 - t0);
    assert!(
        ((measured - expect) / expect).abs() <= 0.02,
        "{measured:.1} frames/s on vcan0 vs emu-brake busload's {expect:.1}"
    );
    std::fs::write(out.join("node.json"), all.to_string()).unwrap();
}

/// Issue 14: a low rail. The vehicle sends each unit's adhesion limits and slides on vcan0,
/// the EBCUs blend within them and say which cars their WSP holds, and the stop is
/// `simulate`'s with the same adhesion.
#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn a_low_rail_puts_the_slides_on_vcan0_and_stops_like_simulate() {
    let out = out_dir();
    let cap = out.join("low-rail.log");
    let candump = spawn_tool("candump", &["-L", &iface()], &cap);
    let all = node(&["--level", "EB", "--v0", "40", "--rail", "low"]);
    stop_tool(candump);
    assert_eq!(all["stopped"], true, "{all}");
    assert_eq!(safety_events(&all), Vec::<String>::new());
    let d = all["stop_distance_m"].as_f64().unwrap();
    let sim = json(&paper_eb("40", &["--rail", "low", "--json"]))["stop_distance_m"]
        .as_f64()
        .unwrap();
    assert!(
        ((d - sim) / sim).abs() < 0.005,
        "vcan0 {d} m vs simulate {sim} m"
    );
    let text = std::fs::read_to_string(&cap).unwrap();
    let decoded = {
        let o = bin()
            .args(["decode", cap.to_str().unwrap()])
            .output()
            .unwrap();
        String::from_utf8(o.stdout).unwrap()
    };
    assert!(!decoded.contains("E2E-FAIL"), "{text:.300}");
    assert!(
        decoded
            .lines()
            .filter(|l| l.contains("RailAdhesion_01"))
            .count()
            > 20
    );
    assert!(
        decoded
            .lines()
            .any(|l| l.contains("CarBrakeStatus_03") && l.contains("Slide=YES")),
        "the slide state is on the bus"
    );
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn roles_split_over_processes_stop_like_all_in_one() {
    let all = node(&["--level", "EB", "--v0", "120"]);
    // The units' EBCUs and TCUs in one process, the driver, CCU and vehicle in another.
    let units = spawn_node(&["--roles", "ebcu,tcu", "--level", "EB", "--v0", "120"]);
    std::thread::sleep(Duration::from_millis(500));
    let train = node(&[
        "--roles",
        "driver,ccu,vehicle",
        "--level",
        "EB",
        "--v0",
        "120",
    ]);
    let units = finish(units);
    assert_eq!(train["stopped"], true, "{train}");
    assert_eq!(
        units["stopped"], true,
        "the units' process saw the standstill too: {units}"
    );
    let (a, b) = (
        all["stop_distance_m"].as_f64().unwrap(),
        train["stop_distance_m"].as_f64().unwrap(),
    );
    // Two processes add no delay on the bus; what differs is the real clock's wake jitter.
    assert!(
        ((b - a) / a).abs() < 0.005,
        "split {b} m vs all-in-one {a} m"
    );
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn canplayer_replays_the_shipped_driver_log_and_the_train_stops_at_its_levels() {
    let out = out_dir();
    let cap = out.join("replay.log");
    let i = iface();
    let log = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/scenario-4n-7n-eb.log");
    let node = spawn_node(&[
        "--roles",
        "ccu,ebcu,tcu,vehicle",
        "--v0",
        "120",
        "--candump",
        cap.to_str().unwrap(),
    ]);
    std::thread::sleep(Duration::from_millis(500));
    let player = Command::new("canplayer")
        .args(["-I", log, &format!("{i}=vcan0")])
        .spawn()
        .expect("canplayer runs");
    let report = finish(node);
    stop_tool(player);
    assert_eq!(report["stopped"], true, "{report}");
    let decoded = ok_stdout(&["decode", cap.to_str().unwrap()]);
    let mut levels: Vec<String> = Vec::new();
    for l in decoded.lines().filter(|l| l.contains(" BrakeCommand ")) {
        let lv = l
            .split_whitespace()
            .find_map(|t| t.strip_prefix("Level="))
            .unwrap()
            .to_string();
        if levels.last() != Some(&lv) {
            levels.push(lv);
        }
    }
    assert_eq!(levels, ["REL", "4N", "7N", "EB"], "{levels:?}");
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn injected_bad_frames_and_a_bus_off_error_frame_change_nothing_and_are_counted() {
    let i = iface();
    let clean = node(&["--level", "EB", "--v0", "120"]);
    let watch = out_dir().join("inject-watch.log");
    let candump = spawn_tool("candump", &["-L", &i], &watch);
    let node = spawn_node(&["--level", "EB", "--v0", "120"]);
    std::thread::sleep(Duration::from_secs(3));
    // A real BrakeCommand seen on the bus, to replay a second later.
    let seen = std::fs::read_to_string(&watch).unwrap();
    let old = seen
        .lines()
        .rev()
        .find_map(|l| {
            l.split_whitespace()
                .nth(2)
                .filter(|f| f.starts_with("181#"))
        })
        .expect("a BrakeCommand on the bus")
        .to_string();
    std::thread::sleep(Duration::from_millis(1010));
    let send = |frame: &str| {
        assert!(
            Command::new("cansend")
                .args([i.as_str(), frame])
                .status()
                .unwrap()
                .success(),
            "cansend {frame}"
        );
    };
    send(&old); // replayed, a second late: past the freshness window
    send("181#FF0108"); // the old classic layout, a REL level: not the message's kind
    send("7AB#DEADBEEF"); // unknown ID
    send("20000040#0000000000000000"); // an error frame: bus-off
    let report = finish(node);
    stop_tool(candump);
    assert_eq!(report["stopped"], true, "{report}");
    let (a, b) = (
        clean["stop_distance_m"].as_f64().unwrap(),
        report["stop_distance_m"].as_f64().unwrap(),
    );
    // The bad frames are rejected; what differs is the real clock's wake jitter between runs.
    assert!(
        ((b - a) / a).abs() < 0.005,
        "with bad frames {b} m vs clean {a} m"
    );
    let r = &report["e2e_rejections"];
    let n = |classes: &[&str]| classes.iter().map(|c| r[*c].as_u64().unwrap()).sum::<u64>();
    // Two EBCUs and the vehicle receive BrakeCommand.
    assert!(
        n(&["implausible", "unauthentic"]) >= 3,
        "the classic frame not counted by every receiver: {r}"
    );
    assert!(
        n(&["stale", "repeated"]) >= 3,
        "replayed frame not counted by every receiver: {r}"
    );
    // The documented reaction to bus-off: each role reports it and degrades its heartbeat.
    for r in report["roles"].as_array().unwrap() {
        let bus_off = r["events"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["cause"] == "bus_off")
            .count();
        assert!(
            bus_off >= 1,
            "{} did not report the bus-off: {r}",
            r["name"]
        );
    }
    let decoded = ok_stdout(&["decode", watch.to_str().unwrap()]);
    for node in [
        "NodeStatus_CCU",
        "NodeStatus_EBCU01",
        "NodeStatus_TCU02",
        "NodeStatus_Vehicle",
    ] {
        let last = last_decoded(&decoded, node);
        let bits: u64 = last
            .split_whitespace()
            .find_map(|t| t.strip_prefix("FaultBits="))
            .and_then(|b| b.parse::<f64>().ok())
            .unwrap() as u64;
        assert!(
            bits & (1 << 6) != 0 && last.contains("State=DEGRADED"),
            "{last}"
        );
    }
    let f = &report["frames"];
    assert!(
        f["error_frames"].as_u64().unwrap() >= 1 && f["bus_off"].as_u64().unwrap() >= 1,
        "{f}"
    );
}

#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn the_shipped_scenarios_meet_their_expectations_on_vcan() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, n) in [("4n-7n-eb", 7), ("tcu-lost", 6), ("driver-silent", 5)] {
        let scenario = root.join(format!("scripts/scenario-{name}.toml"));
        let junit = out_dir().join(format!("verdicts-{name}.xml"));
        let o = node_command(&[
            "--v0",
            "120",
            "--scenario",
            scenario.to_str().unwrap(),
            "--junit",
            junit.to_str().unwrap(),
        ])
        .output()
        .unwrap();
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_default();
        let verdicts = j["verdicts"].as_array().cloned().unwrap_or_default();
        for v in &verdicts {
            eprintln!(
                "{name}: {} {}: {}",
                if v["pass"] == true { "PASS" } else { "FAIL" },
                v["name"],
                v["measured"]
            );
        }
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        timing(&j);
        assert_eq!(verdicts.len(), n, "{name}");
        let xml = std::fs::read_to_string(&junit).unwrap();
        let r = quick_junit::Report::deserialize_from_str(&xml).unwrap();
        assert_eq!((r.tests, r.failures), (n, 0), "{name}");
    }
}

/// A pytest of tests/vcan/python against the real binary on the interface; its stdout, once
/// it passed with `passed` (pytest's summary, e.g. `9 passed`).
fn pytest(file: &str, passed: &str) -> String {
    let test = format!("{}/tests/vcan/python/{file}", env!("CARGO_MANIFEST_DIR"));
    let o = Command::new(python("python-canopen and pytest"))
        .args(["-m", "pytest", "-x", "-v", "-p", "no:cacheprovider", &test])
        .env("EMU_BRAKE_BIN", env!("CARGO_BIN_EXE_emu-brake"))
        .env("EMU_BRAKE_VCAN", iface())
        .env("EMU_BRAKE_VCAN_OUT", out_dir())
        .output()
        .unwrap_or_else(|e| panic!("cannot start python: {e}"));
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr),
    );
    println!("{out}");
    assert!(o.status.success(), "pytest failed:\n{out}\n{err}");
    assert!(out.contains(passed), "{out}");
    out
}

#[path = "vcan/canopen.rs"]
mod canopen;
#[path = "vcan/inauguration.rs"]
mod inauguration;
#[path = "vcan/threats.rs"]
mod threats;
#[path = "vcan/wake.rs"]
mod wake;
