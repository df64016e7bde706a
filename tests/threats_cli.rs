//! Issue 15: the EN 50159 campaign (`emu-brake threats`), each of the seven threats against
//! each protected family during a 7N stop from 100 km/h on the virtual bus.

mod common;

use common::json;

#[test]
fn every_threat_is_caught_and_no_forged_frame_is_acted_on() {
    let rows = json(&common::validation_7n_args(
        "threats",
        &["--rows", "threats", "--json"],
    ));
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 7 * 6);
    for r in rows {
        let what = format!("{} on {}", r["threat"], r["message"]);
        assert_eq!(r["forged_acted"], 0, "{what}: {r}");
        let caught: Vec<&str> = r["defences"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d.as_str().unwrap())
            .collect();
        // A frame held back comes after its successor (sequence) or past the window (freshness).
        let must: &[&str] = match r["threat"].as_str().unwrap() {
            "repetition" => &["sequence"],
            "resequencing" => &["sequence", "freshness"],
            "deletion" => &["timeout"],
            "delay" => &["freshness"],
            "insertion" | "corruption" | "masquerade" => &["MAC"],
            t => panic!("unknown threat {t}"),
        };
        assert!(
            must.iter().any(|m| caught.contains(m)),
            "{what}: caught by {caught:?}"
        );
        // Without a safety reaction the stop is the clean one; with one, it is on the safe side.
        let delta = r["delta_pct"].as_f64().unwrap();
        if r["reactions"].as_array().unwrap().is_empty() {
            assert!(delta.abs() <= 0.5, "{what}: {delta} %");
        } else {
            assert!(delta <= 0.5, "{what}: {delta} %");
            assert!(r["latency_ticks"].as_u64().unwrap() <= 40, "{what}: {r}");
        }
    }
    // The reactions the bus caused are the designed ones.
    let find = |t: &str, m: &str| {
        rows.iter()
            .find(|r| r["threat"] == t && r["message"] == m)
            .unwrap()
    };
    let d = find("deletion", "BrakeCommand");
    assert!(d["reactions"].to_string().contains("command_lost"), "{d}");
    let d = find("deletion", "DriverCommandAuth");
    assert!(d["reactions"].to_string().contains("eb_latched"), "{d}");
    assert!(
        d["delta_pct"].as_f64().unwrap() < -1.0,
        "EB shortens the stop: {d}"
    );
    let r = find("repetition", "BrakeCommand");
    assert!(r["reactions"].as_array().unwrap().is_empty(), "{r}");
}

#[test]
fn the_matrix_is_printed_as_a_table() {
    let out = common::ok_stdout(&common::validation_7n_args("threats", &[]));
    assert!(out.contains("| threat | message | caught by |"), "{out}");
    assert_eq!(
        out.lines()
            .filter(|l| l.starts_with("| masquerade |"))
            .count(),
        6
    );
    assert!(out.contains("forged frames acted on, in all: 0"), "{out}");
}

/// Issue 29's rows: the bus recorded and replayed 1-3 ticks late (and into a stalled sender's
/// silence), another run's capture in phase from the first tick, and a run under another key
/// with the same session. None passes, on either clock (the real one with `--ignored`: each
/// stop takes its own 40 s).
fn replays_are_refused(clock: &str) {
    let rows = json(&common::validation_7n_args(
        "threats",
        &["--rows", "replays", "--clock", clock, "--json"],
    ));
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 6, "{rows:?}");
    for r in rows {
        let what = format!("{} ({clock} clock)", r["threat"]);
        assert_eq!(r["forged_acted"], 0, "{what}: {r}");
        assert_eq!(r["message"], "every ID");
        assert!(r["reactions"].as_array().unwrap().is_empty(), "{what}: {r}");
        let delta = r["delta_pct"].as_f64().unwrap();
        assert!(delta.abs() <= 0.5, "{what}: {delta} %");
        let caught = r["defences"].to_string();
        let threat = r["threat"].as_str().unwrap();
        let must = if threat.starts_with("replay") {
            // Within the window a copy repeats a freshness value; past it, it is too old.
            ["sequence", "freshness"]
        } else if threat.starts_with("another run") {
            // Another session on the virtual clock; on the real one, every run's session is 0
            // and its freshness the Unix time's ticks: the copy is authentic, and old.
            ["MAC", "freshness"]
        } else {
            ["MAC", "MAC"]
        };
        assert!(must.iter().any(|m| caught.contains(m)), "{what}: {caught}");
    }
}

#[test]
fn recordings_replayed_steer_nothing_on_the_virtual_clock() {
    replays_are_refused("virtual");
}

#[test]
#[ignore = "the real clock: six stops of 40 s each"]
fn recordings_replayed_steer_nothing_on_the_real_clock() {
    replays_are_refused("real");
}

#[test]
fn the_campaigns_options_are_refused_by_name() {
    for (args, says) in [
        (
            ["--rows", "some"],
            "invalid value 'some' for '--rows <ROWS>'",
        ),
        (
            ["--clock", "wall"],
            "invalid value 'wall' for '--clock <CLOCK>'",
        ),
    ] {
        let o = common::run(&[&["threats"][..], &args].concat());
        assert_eq!(o.status.code(), Some(2));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(says),
            "{args:?}"
        );
    }
}

#[test]
fn a_bad_attack_time_is_refused_by_name() {
    let o = common::run(&["threats", "--at", "nan"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--at NaN"));
}

/// Ctrl-C during the campaign ends it: the interrupted run's stop ended on the signal's safe
/// state, so printing it as a threat's outcome (as the campaign did, with exit 0, before
/// `shell::shutdown::Listening`) would be a wrong result. Either the run took the signal (exit
/// 130, naming the run) or it came between two runs (the process ends on it); no matrix either
/// way.
#[test]
fn a_ctrl_c_ends_the_campaign_without_a_matrix() {
    use std::os::unix::process::ExitStatusExt;
    // About 5 s of campaign on an idle host: the signal at 1 s comes in its middle.
    let child = common::bin()
        .args(["threats", "--preset", "r1", "--level", "7N"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1000));
    let pid = child.id().to_string();
    let mut kill = std::process::Command::new("kill");
    assert!(kill.args(["-INT", &pid]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    match out.status.code() {
        // In the clean stop or a threat's run, as fast as the build is.
        Some(130) => assert!(
            stderr.contains("interrupted by SIGINT or SIGTERM during the run of")
                || stderr.contains("interrupted by SIGINT or SIGTERM during the clean stop"),
            "{stderr}"
        ),
        None => assert_eq!(out.status.signal(), Some(2), "{stderr}"),
        Some(c) => panic!("exit {c}, not 130: {stderr}"),
    }
    assert!(!stdout.contains("| threat |"), "{stdout}");
}
