//! The node on the virtual bus and clock, through the real binary: equivalence with `simulate`,
//! the safety reactions, bad frames, the shipped scenario, and a shutdown on SIGTERM.

mod common;
use common::*;
use emu_brake::wire::{MessageDef, candump, codec, e2e, sig};

fn col(h: &[String], name: &str) -> usize {
    h.iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn demo_matches_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(&["demo", "--out-dir", dir.path().to_str().unwrap(), "--json"]);
    let sim = j["simulate"]["stop_distance_m"].as_f64().unwrap();
    let node = j["node"]["stop_distance_m"].as_f64().unwrap();
    // Measured +0.01 %; the node's loop delays are one tick each way, 0.1 % bounds them.
    assert!(
        ((node - sim) / sim).abs() < 0.001,
        "node {node} m vs simulate {sim} m"
    );
    assert_eq!(j["node"]["stopped"], true);
    let s = j["simulate"]["pneumatic_integral_kns"].as_array().unwrap();
    let n = j["node_pneumatic_integral_kns"].as_array().unwrap();
    assert_eq!(s.len(), 5);
    for (car, (s, n)) in s.iter().zip(n).enumerate() {
        let (s, n) = (s.as_f64().unwrap(), n.as_f64().unwrap());
        assert!(s > 10.0, "car {} has a real air integral", car + 1);
        // Measured: within 0.34 % (the README's table); 0.5 % is that with the 0.1 kN
        // feedback LSB's share of the smallest integral (62 kN·s) on top.
        assert!(
            ((n - s) / s).abs() < 0.005,
            "car {}: node {n} kN·s vs simulate {s} kN·s",
            car + 1
        );
    }
    // Its files are where it says, and the log decodes with no E2E failure.
    let log = dir.path().join("demo.candump.log");
    assert!(
        dir.path().join("demo.node.csv").exists() && dir.path().join("demo.simulate.csv").exists()
    );
    let out = ok_stdout(&["decode", log.to_str().unwrap()]);
    assert!(!out.contains("E2E-FAIL") && !out.contains("UNKNOWN"));
    assert_eq!(j["node"]["e2e_rejections"]["crc_or_data_id"], 0);
    assert!(j["virtual_speedup"].as_f64().unwrap() > 10.0);
}

/// `run` with its trace, on paper-tm-mmt.
fn run_trace(extra: &[&str]) -> (serde_json::Value, Vec<String>, Vec<Vec<f64>>) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("trace.csv");
    let mut args = vec![
        "run",
        "--preset",
        "paper-tm-mmt",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let j = json(&args);
    let (h, rows) = read_csv(&csv);
    (j, h, rows)
}

#[test]
fn a_tcu_fault_is_covered_by_air_within_two_ticks() {
    let (clean, h, clean_rows) = run_trace(&["--level", "EB", "--v0", "300"]);
    let (faulty, _, rows) = run_trace(&["--level", "EB", "--v0", "300", "--fault", "tcu:3@20s"]);
    let t0 = faulty["applied_at_s"].as_f64().unwrap();
    let t_fault = 20.0 - t0;
    let (t, feb3) = (col(&h, "t_s"), col(&h, "car3_feb_kn"));
    let unit2 = |r: &Vec<f64>| -> f64 {
        (3..=5)
            .map(|n| r[col(&h, &format!("car{n}_feb_kn"))] + r[col(&h, &format!("car{n}_fab_kn"))])
            .sum()
    };
    let before = rows.iter().rev().find(|r| r[t] < t_fault).unwrap();
    assert!(
        before[feb3] > 50.0,
        "car 3 brakes electrically before the fault"
    );
    let mut checked = 0;
    for (r, c) in rows.iter().zip(&clean_rows) {
        assert!((r[t] - c[t]).abs() < 1e-9);
        if r[t] >= t_fault + 0.02 - 1e-9 && r[t] < t_fault + 10.0 {
            assert_eq!(
                r[feb3], 0.0,
                "car 3 gives no electric brake after its fault"
            );
            // Within two ticks the unit's air brake makes up for it: the unit's total force is
            // the fault-free one to the wire's resolution: the pressure signal's 1 kPa LSB is
            // 0.32 kN of brake force (eqn 10's gain times A), rounded to the nearest on the
            // unit's three cars in each run: up to 0.96 kN apart.
            assert!(
                (unit2(r) - unit2(c)).abs() < 1.0,
                "t {}: {} kN vs {} kN",
                r[t],
                unit2(r),
                unit2(c)
            );
            checked += 1;
        }
    }
    assert!(checked > 900);
    let (d0, d1) = (
        clean["stop_distance_m"].as_f64().unwrap(),
        faulty["stop_distance_m"].as_f64().unwrap(),
    );
    // The air makes up for car 3 within two ticks: the stop moves by a few ticks of travel at
    // most (measured 0.01 %); the bound is 1 %.
    assert!(((d1 - d0) / d0).abs() < 0.01, "{d1} m vs {d0} m");
    let tcu = role(&faulty, "TCU03");
    let fault = events(tcu, "converter_fault");
    assert_eq!(fault.len(), 1, "{tcu}");
    // The fault is injected at 20 s: the converter reports it at that very tick.
    assert_eq!(fault[0]["k"], 2000, "{tcu}");
}

#[test]
fn a_silent_ccu_brings_every_ebcu_to_eb_within_four_ticks_and_it_stays() {
    let (normal, _, _) = run_trace(&["--level", "7N", "--v0", "300"]);
    let (j, _, _) = run_trace(&["--level", "7N", "--v0", "300", "--fault", "ccu@20s"]);
    assert_eq!(j["stopped"], true);
    assert!(j["stop_distance_m"].as_f64().unwrap() < normal["stop_distance_m"].as_f64().unwrap());
    for unit in ["EBCU01", "EBCU02"] {
        let r = role(&j, unit);
        let latch = events(r, "command_lost");
        assert_eq!(latch.len(), 1, "{unit}: {r}");
        let t = latch[0]["t_s"].as_f64().unwrap();
        assert!(
            t > 20.0 && t <= 20.0 + 4.0 * 0.01 + 1e-9,
            "{unit} latched at {t} s"
        );
        assert!(
            events(r, "local_eb_released").is_empty(),
            "{unit} stays latched: {r}"
        );
    }
}

/// The role of that name in a run's JSON report.
fn role<'a>(report: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    report["roles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == name)
        .unwrap_or_else(|| panic!("no role {name} in {report}"))
}

/// A role's events of one cause.
fn events<'a>(role: &'a serde_json::Value, cause: &str) -> Vec<&'a serde_json::Value> {
    role["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["cause"] == cause)
        .collect()
}

/// A BrakeCommand frame with the given counter, optionally corrupted or under another Data ID.
fn brake_command(level: f64, counter: u8, flip: bool, data_id_xor: u16) -> Vec<u8> {
    let m = MessageDef::by_id(sig::brake_command::FIRST_ID).unwrap();
    let mut v = [0.0; sig::brake_command::SIGNALS];
    v[sig::brake_command::LEVEL] = level;
    let mut buf = [0u8; 8];
    let n = codec::encode(m, &v, &mut buf).unwrap();
    e2e::protect(m.e2e_data_id.unwrap() ^ data_id_xor, counter, &mut buf[..n]);
    if flip {
        buf[2] ^= 0x10;
    }
    // An FD frame of the DBC's length, its SecOC trailer zero: nobody with the key sent it.
    let mut frame = buf[..n].to_vec();
    frame.resize(usize::from(m.dlc), 0);
    frame
}

#[test]
fn bad_frames_change_nothing_and_are_counted() {
    // The CCU sends BrakeCommand at tick k with counter (k-1) mod 15. Half a tick after tick 500
    // its latest counter is 499 mod 15 = 4: a copy of that counter is a replay.
    let mut log = String::new();
    let mut add = |t_us: u64, id: u32, data: Vec<u8>| {
        candump::write_line(
            &mut log,
            &candump::LogFrame {
                time_us: Some(t_us),
                iface: "vcan0".into(),
                id,
                extended: false,
                fd: data.len() > 8,
                data,
            },
        );
    };
    add(0, 0x7AB, vec![0xDE, 0xAD]); // an unknown ID, at t = 0
    add(
        5_005_000,
        sig::brake_command::FIRST_ID,
        brake_command(0.0, 4, false, 0),
    ); // replayed
    add(
        6_005_000,
        sig::brake_command::FIRST_ID,
        brake_command(0.0, 5, true, 0),
    ); // corrupted
    add(
        7_005_000,
        sig::brake_command::FIRST_ID,
        brake_command(0.0, 6, false, 0x0100),
    ); // masquerade
    let dir = tempfile::tempdir().unwrap();
    let inject = dir.path().join("inject.log");
    std::fs::write(&inject, &log).unwrap();
    let (clean, _, clean_rows) = run_trace(&["--level", "EB", "--v0", "200"]);
    let (j, _, rows) = run_trace(&[
        "--level",
        "EB",
        "--v0",
        "200",
        "--inject",
        inject.to_str().unwrap(),
    ]);
    // Nothing changed: the same stop, to the last bit (the virtual clock is deterministic).
    assert_eq!(j["stop_distance_m"], clean["stop_distance_m"]);
    assert_eq!(rows, clean_rows);
    // Each is refused by the three BrakeCommand receivers (two EBCUs, the vehicle) before
    // its CRC is looked at: nobody with the CCU's key signed it.
    let r = &j["e2e_rejections"];
    assert_eq!(r["unauthentic"], 9, "{r}");
    assert_eq!(r["crc_or_data_id"], 0, "{r}");
    assert_eq!(r["out_of_sequence"], 0, "{r}");
    assert_eq!(clean["e2e_rejections"]["repeated"], 0);
}

#[test]
fn the_shipped_scenario_log_drives_a_stop_at_its_levels() {
    let root = env!("CARGO_MANIFEST_DIR");
    let toml = format!("{root}/scripts/scenario-4n-7n-eb.toml");
    let shipped = format!("{root}/scripts/scenario-4n-7n-eb.log");
    let dir = tempfile::tempdir().unwrap();
    // The shipped log is what `scenario` makes of the shipped timeline.
    let again = dir.path().join("again.log");
    let o = run(&["scenario", &toml, "--to-candump", again.to_str().unwrap()]);
    assert!(o.status.success());
    assert_eq!(
        std::fs::read_to_string(&again).unwrap(),
        std::fs::read_to_string(&shipped).unwrap()
    );
    // Replayed onto the bus with every role but the driver, it drives the stop.
    let cap = dir.path().join("cap.log");
    let j = json(&[
        "run",
        "--preset",
        "paper-tm-mmt",
        "--v0",
        "120",
        "--roles",
        "ccu,ebcu,tcu,vehicle",
        "--inject",
        &shipped,
        "--candump",
        cap.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(j["stopped"], true);
    let frames = candump::parse(&std::fs::read_to_string(&cap).unwrap()).unwrap();
    let m = MessageDef::by_id(sig::brake_command::FIRST_ID).unwrap();
    let mut changes: Vec<(f64, String)> = Vec::new();
    for f in frames.iter().filter(|f| f.id == m.id) {
        let mut v = [0.0; sig::brake_command::SIGNALS];
        codec::decode(m, &f.data, &mut v).unwrap();
        let level =
            emu_brake::wire::frame::level_from_code(v[sig::brake_command::LEVEL]).to_string();
        if changes.last().is_none_or(|(_, l)| *l != level) {
            changes.push((f.time_us.unwrap() as f64 / 1e6, level));
        }
    }
    let levels: Vec<&str> = changes.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(levels, ["REL", "4N", "7N", "EB"], "{changes:?}");
    // The desk samples its timeline at its 20 ms cycle and the CCU passes it on at the next
    // 10 ms tick: a change shows within 30 ms of the scenario's time.
    for ((t, _), want) in changes.iter().skip(1).zip([1.0, 8.0, 16.0]) {
        assert!(
            (t - want).abs() <= 0.03,
            "level change at {t} s, the scenario says {want} s"
        );
    }
}

#[test]
fn sigterm_puts_the_safe_state_on_the_bus_and_exits_0() {
    // The real clock on the virtual bus, a stop that takes far longer than we wait.
    sigterm_ends_with_the_safe_state(&["--clock", "real"], 100);
}

#[test]
fn sigterm_ends_a_virtual_run_too() {
    // The virtual clock's runtime has no signal driver (shell::shutdown): the same ending, from
    // a flag. Released, the train coasts on past the 1.5 s we wait, on any host.
    sigterm_ends_with_the_safe_state(&["--clock", "virtual", "--tick-ms", "1"], 1000);
}

fn sigterm_ends_with_the_safe_state(clock: &[&str], min_ticks: u64) {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("cap.log");
    let child = bin()
        .args([
            "run",
            "--preset",
            "paper-tm-mmt",
            "--level",
            "REL",
            "--v0",
            "300",
            "--t-max",
            "3600",
            "--candump",
            cap.to_str().unwrap(),
            "--json",
        ])
        .args(clock)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(
        std::process::Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["shutdown"], true);
    assert_eq!(j["stopped"], false, "{j}");
    assert!(
        j["latency_us"]["ticks"].as_u64().unwrap() > min_ticks,
        "{j}"
    );
    // The last BrakeCommand on the bus is EB in SAFE mode, and every node said SAFE_STATE.
    let decoded = ok_stdout(&["decode", cap.to_str().unwrap()]);
    let last_cmd = decoded
        .lines()
        .rfind(|l| l.contains(" BrakeCommand "))
        .unwrap();
    assert!(
        last_cmd.contains("Level=EB") && last_cmd.contains("Mode=SAFE"),
        "{last_cmd}"
    );
    for node in [
        "NodeStatus_CCU",
        "NodeStatus_EBCU01",
        "NodeStatus_EBCU02",
        "NodeStatus_TCU02",
        "NodeStatus_Vehicle",
    ] {
        let last = last_decoded(&decoded, node);
        assert!(last.contains("State=SAFE_STATE"), "{last}");
    }
}

#[test]
fn run_rejects_bad_node_options_with_exit_2() {
    for (args, needle) in [
        (vec!["run", "--tick-ms", "0.5"], "--tick-ms"),
        (vec!["run", "--roles", "ccu,pump"], "pump"),
        (vec!["run", "--fault", "tcu@3"], "--fault"),
        (
            vec!["run", "--fault", "tcu:1@3"],
            "car 1 of consist TM+MMT is a trailer",
        ),
        (vec!["run", "--fault", "tcu:9@3"], "car 9 does not exist"),
        (vec!["run", "--fault", "ebcu:3@3"], "unit 3 does not exist"),
        (vec!["run", "--units", "3"], "unit 3 does not exist"),
        (vec!["run", "--units", "1,1"], "unit 1 is listed twice"),
        (vec!["run", "--roles", ""], "no role"),
        (
            vec!["run", "--hold", "nan"],
            "--hold NaN: expected 0 to 60 s",
        ),
        (
            vec!["run", "--hold", "inf"],
            "--hold inf: expected 0 to 60 s",
        ),
        (vec!["run", "--stall", "ccu@1"], "--stall"),
        (vec!["run", "--miss-ticks", "0.9"], "--miss-ticks"),
        (vec!["run", "--workers", "0"], "--workers 0"),
        (
            vec!["run", "--sockets", "one"],
            "invalid value 'one' for '--sockets <SOCKETS>'",
        ),
        (
            vec!["run", "--bus", "vcan0", "--shuffle-senders", "1"],
            "--shuffle-senders orders the virtual bus's frames: it needs --bus virtual",
        ),
        (
            vec!["run", "--phases", "late"],
            "invalid value 'late' for '--phases <PHASES>'",
        ),
        (
            vec!["run", "--bus", "vcan0", "--clock", "virtual"],
            "--clock virtual",
        ),
        (
            vec!["run", "--scenario", "/nonexistent.toml"],
            "cannot read scenario",
        ),
    ] {
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// `run` of validation-4m4t at 7N from 100 km/h, with more arguments.
fn validation_7n_args<'a>(more: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "run",
        "--preset",
        "validation-4m4t",
        "--level",
        "7N",
        "--v0",
        "100",
    ];
    a.extend_from_slice(more);
    a
}

fn validation_7n(more: &[&str]) -> serde_json::Value {
    let mut a = validation_7n_args(more);
    a.push("--json");
    json(&a)
}

#[test]
fn a_fifth_of_every_roles_ticks_missed_changes_neither_the_stop_nor_the_safety_state() {
    let mut args = validation_7n_args(&["--json"]);
    args[0] = "simulate";
    let sim = json(&args);
    let sim = sim["stop_distance_m"].as_f64().unwrap();
    for seed in ["1", "42"] {
        let j = validation_7n(&["--miss-ticks", &format!("0.2:{seed}")]);
        assert_eq!(j["stopped"], true);
        let d = j["stop_distance_m"].as_f64().unwrap();
        // The bound: within 0.5 % of simulate (the on-time node is at +0.13 %).
        assert!(
            ((d - sim) / sim).abs() < 0.005,
            "seed {seed}: {d} m vs simulate {sim} m"
        );
        assert_eq!(safety_events(&j), Vec::<String>::new(), "seed {seed}");
        let missed = j["missed_ticks"].as_u64().unwrap();
        let all = missed
            + j["roles"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r["ticks"].as_u64().unwrap())
                .sum::<u64>();
        let share = missed as f64 / all as f64;
        assert!(
            (0.15..0.25).contains(&share),
            "{missed} of {all} ticks missed"
        );
        assert_eq!(j["kept_real_time"], false);
    }
}

#[test]
fn a_stalled_sender_gets_its_reaction_and_a_stalled_receiver_none() {
    // The CCU stalls for 100 ms (10 ticks, more than the 3-tick timeout): every EBCU latches EB
    // as documented, and the CCU itself, late but not deaf, reports nothing.
    let j = validation_7n(&["--stall", "ccu@5s:100"]);
    let ev = safety_events(&j);
    for u in 1..=4 {
        assert!(
            ev.contains(&format!("\"EBCU{u:02}\" \"command_lost\"")),
            "{ev:?}"
        );
    }
    assert!(!ev.iter().any(|e| e.starts_with("\"CCU\"")), "{ev:?}");
    let eb = events(role(&j, "EBCU01"), "command_lost");
    let t = eb[0]["t_s"].as_f64().unwrap();
    // Silent from 5.00 s: lost at the fourth tick without a BrakeCommand.
    assert!((t - 5.03).abs() < 1e-9, "latched at {t} s");
    // EBCU01 stalls as long: its TCU and the vehicle react to its silence, it does not react.
    let j = validation_7n(&["--stall", "ebcu:1@5s:100"]);
    let ev = safety_events(&j);
    assert!(!ev.iter().any(|e| e.starts_with("\"EBCU01\"")), "{ev:?}");
    assert!(
        ev.contains(&"\"TCU02\" \"request_lost\"".to_string()),
        "{ev:?}"
    );
    assert!(
        ev.contains(&"\"vehicle\" \"unit_command_lost\"".to_string()),
        "{ev:?}"
    );
    // And it is taken back when it sends again: its counters skipped what it did not send,
    // so its receivers tell it from a delayed stream (issue 15).
    let back = events(role(&j, "vehicle"), "unit_command_lost");
    assert!(back.iter().any(|e| e["lost"] == false), "{back:?}");
}

#[test]
fn a_whole_host_stall_is_an_overrun_and_no_source_is_lost() {
    let clean = validation_7n(&[]);
    let j = validation_7n(&["--stall", "all@5s:200"]);
    assert_eq!(safety_events(&j), Vec::<String>::new());
    for r in j["roles"].as_array().unwrap() {
        assert_eq!(r["missed_ticks"], 20, "{r}");
        assert_eq!(r["host_stalls"], 1, "{r}");
        assert_eq!(r["dead_ticks"], 20, "{r}");
    }
    let (a, b) = (
        clean["stop_distance_m"].as_f64().unwrap(),
        j["stop_distance_m"].as_f64().unwrap(),
    );
    // Every role steps the 20 ticks it missed with what it knew: the stop barely moves.
    assert!(((b - a) / a).abs() < 0.005, "{b} m vs {a} m");
}

#[test]
fn require_realtime_refuses_a_run_that_missed_ticks() {
    let base = validation_7n_args(&["--require-realtime"]);
    let o = run(&base);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut late = base.clone();
    late.extend(["--stall", "vehicle@3s:50"]);
    let o = run(&late);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--require-realtime: WARNING: THIS RUN DID NOT KEEP REAL TIME: 5 of"),
        "{err}"
    );
    assert!(
        out.contains("WARNING: THIS RUN DID NOT KEEP REAL TIME"),
        "the report says it too: {out}"
    );
}
