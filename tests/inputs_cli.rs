//! Inputs that were accepted and made no sense (issue 15's list), now refused by name or said.

mod common;
use common::*;

fn refused(args: &[&str], says: &str) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(says), "{args:?}: {err}");
}

#[test]
fn a_log_iface_that_its_own_decode_would_reject_is_refused() {
    refused(&["run", "--log-iface", "my if"], "--log-iface `my if`");
    refused(&["run", "--log-iface", ""], "--log-iface");
    refused(&["run", "--log-iface", "a#b"], "'#'");
    // A good name goes into the log, and decode reads it back.
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("x.log");
    ok_stdout(&[
        "run",
        "--v0",
        "40",
        "--log-iface",
        "rig_can1",
        "--candump",
        log.to_str().unwrap(),
    ]);
    let out = ok_stdout(&["decode", log.to_str().unwrap()]);
    assert!(
        out.lines().next().unwrap().contains(" rig_can1 "),
        "{}",
        out.lines().next().unwrap()
    );
}

#[test]
fn a_level_beside_a_scenario_is_refused_not_ignored() {
    let s = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/scenario-tcu-lost.toml"
    );
    refused(
        &["run", "--level", "7N", "--scenario", s],
        "--level and --scenario",
    );
}

#[test]
fn sweep_takes_code_arrays_with_their_commas() {
    let out = ok_stdout(&[
        "sweep",
        "--consists",
        "[0,1]+[1,1,0],TM",
        "--levels",
        "EB",
        "--v0",
        "100",
    ]);
    let rows: Vec<&str> = out.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{out}");
    assert!(
        rows[0].starts_with("TM+MMT,EB,100") && rows[1].starts_with("TM,EB,100"),
        "{out}"
    );
}

#[test]
fn busload_says_when_the_bus_cannot_carry_the_train() {
    let out = ok_stdout(&[
        "busload",
        "--consist",
        "TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT",
        "--tick-ms",
        "1",
    ]);
    assert!(out.contains("OVERLOAD: 495 %"), "{out}");
    let out = ok_stdout(&["busload", "--consist", "TM+MMT"]);
    assert!(!out.contains("OVERLOAD"), "{out}");
}

#[test]
fn simulate_stops_at_its_time_limit_not_a_step_past_it() {
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("t.csv");
    let out = ok_stdout(&[
        "simulate",
        "--t-max",
        "0.015",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(out.contains("time limit 0.015 s"), "{out}");
    let (_, rows) = read_csv(&csv);
    assert_eq!(
        rows.last().map(|r| r[0]),
        Some(0.01),
        "the last step at or before 0.015 s"
    );
    let (_, rows) = {
        ok_stdout(&[
            "simulate",
            "--t-max",
            "0.03",
            "--csv",
            csv.to_str().unwrap(),
        ]);
        read_csv(&csv)
    };
    assert_eq!(rows.len(), 3);
    refused(&["simulate", "--t-max", "0.005"], "run.t_max_s");
}

#[test]
fn a_parameter_set_the_wire_cannot_carry_is_refused_by_run() {
    // Issue 15: 200 t cars (inside docs/parameters.md's ranges) need cylinders beyond PressureCar's
    // 1 023 kPa; `run` stopped 17 % longer than `simulate`, exit 0.
    let d = tempfile::tempdir().unwrap();
    let cfg = write_file(
        d.path(),
        "heavy.toml",
        "[mass]\nmotor_t = 200.0\ntrailer_t = 200.0\ngamma = 1.0\n",
    );
    let c = cfg.to_str().unwrap();
    for args in [
        vec!["run", "--config", c, "--level", "7N", "--v0", "120"],
        vec![
            "run", "--config", c, "--level", "7N", "--v0", "120", "--bus", "vcan9",
        ],
    ] {
        refused(&args, "UnitBrakeCommand.PressureCar");
        refused(&args, "[0, 1023] kPa");
    }
    // `simulate` has no wire: it runs.
    ok_stdout(&["simulate", "--config", c, "--level", "7N", "--v0", "120"]);
}

#[test]
fn injected_error_and_29_bit_frames_are_counted_not_dropped_silently() {
    let d = tempfile::tempdir().unwrap();
    let log = write_file(
        d.path(),
        "e.log",
        "(0.010000) vcan0 20000040#0000000000000000\n(0.020000) vcan0 00000080#00\n(0.030000) vcan0 7AB#DEADBEEF\n",
    );
    let l = log.to_str().unwrap();
    let out = ok_stdout(&["run", "--bus", "virtual", "--v0", "100", "--inject", l]);
    assert!(
        out.contains("inject: 1 frames sent;") && out.contains("1 error frames, 1 29-bit frames"),
        "{out}"
    );
    let j = json(&["run", "--v0", "100", "--inject", l, "--json"]);
    assert_eq!(j["injected"]["error_frames"], 1);
    assert_eq!(j["injected"]["extended"], 1);
    assert_eq!(j["injected"]["sent"], 1);
}

#[test]
fn options_that_would_be_ignored_are_refused() {
    refused(
        &["run", "--fault", "tcu:2@1s", "--roles", "ccu,vehicle"],
        "--fault TCU02: that role does not run in this process",
    );
    refused(
        &["run", "--units", "2", "--fault", "ebcu:1@1s"],
        "--fault EBCU01",
    );
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("t.csv");
    ok_stdout(&["simulate", "--csv", csv.to_str().unwrap()]);
    let png = d.path().join("t.png");
    refused(
        &[
            "plot",
            csv.to_str().unwrap(),
            "--preset",
            "r1",
            "--out",
            png.to_str().unwrap(),
        ],
        "--preset with",
    );
}

#[test]
fn messages_name_the_field_once_in_plain_numbers() {
    refused(
        &["simulate", "--v0", "1e308"],
        "`--v0 (run.v0_kmh)` = 1e308:",
    );
    let d = tempfile::tempdir().unwrap();
    let cfg = d.path().join("b.toml");
    std::fs::write(&cfg, "[mass]\nmotor_t = \"heavy\"\n").unwrap();
    let o = run(&["simulate", "--config", cfg.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.contains("`[mass] motor_t`, line 2: invalid type"),
        "{err}"
    );
    assert_eq!(err.matches("invalid type").count(), 1, "said once: {err}");
    let s = d.path().join("s.toml");
    std::fs::write(
        &s,
        "end_s = 10\n[[step]]\nt_s = 0\nlevel = \"7N\"\n[[step]]\nt_s = 1\nlevl = \"REL\"\n",
    )
    .unwrap();
    refused(
        &["run", "--scenario", s.to_str().unwrap()],
        "`step[1] levl`, line 7",
    );
    let o = run(&["run", "--bus", ""]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.matches("os error").count(), 1, "said once: {err}");
}

#[test]
fn one_exit_code_rule_for_output_files() {
    // A path that cannot be created is the user's (2), named; nothing is left behind.
    let d = tempfile::tempdir().unwrap();
    let missing = d.path().join("no/such");
    let p = |f: &str| missing.join(f).to_str().unwrap().to_string();
    let scen = format!(
        "{}/scripts/scenario-tcu-lost.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    for args in [
        vec!["simulate".to_string(), "--csv".into(), p("x.csv")],
        vec!["plot".into(), "--out".into(), p("x.png")],
        vec![
            "run".into(),
            "--v0".into(),
            "40".into(),
            "--candump".into(),
            p("x.log"),
        ],
        vec![
            "run".into(),
            "--v0".into(),
            "40".into(),
            "--csv".into(),
            p("x.csv"),
        ],
        vec![
            "scenario".into(),
            scen.clone(),
            "--to-candump".into(),
            p("x.log"),
        ],
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, "no/such/x.");
    }
    // A write the system fails (a full disk) is the system's (1), naming the file.
    for args in [
        vec!["simulate", "--csv", "/dev/full"],
        vec!["scenario", scen.as_str(), "--to-candump", "/dev/full"],
        vec!["run", "--v0", "40", "--csv", "/dev/full"],
    ] {
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("`/dev/full`") && err.contains("No space left"),
            "{err}"
        );
    }
    // The output appears whole, and no temporary file stays beside it.
    let csv = d.path().join("t.csv");
    ok_stdout(&["simulate", "--csv", csv.to_str().unwrap()]);
    let names: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["t.csv"],
        "nothing else, and no folder made for the refused paths"
    );
}

#[test]
fn a_file_takes_a_level_in_exactly_its_documented_spelling() {
    let d = tempfile::tempdir().unwrap();
    let cfg = d.path().join("l.toml");
    std::fs::write(&cfg, "[run]\nlevel = \"7n\"\n").unwrap();
    refused(
        &["simulate", "--config", cfg.to_str().unwrap()],
        "`[run] level`, line 2: level `7n`: expected exactly one of",
    );
    let s = d.path().join("s.toml");
    std::fs::write(&s, "end_s = 10\n[[step]]\nt_s = 0\nlevel = \"eb\"\n").unwrap();
    refused(
        &["run", "--scenario", s.to_str().unwrap()],
        "`step[0] level`",
    );
    // The command line stays as forgiving as it was.
    ok_stdout(&["simulate", "--level", "7n"]);
}

#[test]
fn a_session_that_is_not_1_to_16_hex_digits_is_refused_by_name() {
    for bad in ["", "xyz", "00112233445566778", "-1"] {
        refused(&["run", "--t-max", "1", "--session", bad], "--session");
    }
    let o = run(&["run", "--t-max", "0.5", "--session", "DEADBEEF"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_scenario_is_read_once_so_a_pipe_serves() {
    // A FIFO gives its text to one reader once: a run that read the scenario a second time (for
    // its train, its couplings, its rail) would wait for a writer that never comes.
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("scenario.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/scenario-4n-7n-eb.toml"),
    )
    .unwrap();
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::write(fifo, text))
    };
    let mut child = bin()
        .args(["run", "--json", "--scenario", fifo.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("the run waited on its scenario pipe: it read the scenario twice");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    writer.join().unwrap().unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{out:?}");
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["stopped"].as_bool().unwrap(), "{j}");
}
