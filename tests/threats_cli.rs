//! Issue 15: the EN 50159 campaign (`emu-brake threats`), each of the seven threats against
//! each protected family during a 7N stop from 100 km/h on the virtual bus.

mod common;

use common::json;

#[test]
fn every_threat_is_caught_and_no_forged_frame_is_acted_on() {
    let rows = json(&common::validation_7n_args("threats", &["--json"]));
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
        let must = match r["threat"].as_str().unwrap() {
            "repetition" | "resequencing" => "counter",
            "deletion" | "delay" => "timeout",
            "insertion" | "corruption" | "masquerade" => "CRC/Data ID",
            t => panic!("unknown threat {t}"),
        };
        assert!(caught.contains(&must), "{what}: caught by {caught:?}");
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
    let d = find("deletion", "DriverCommand");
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

#[test]
fn a_bad_attack_time_is_refused_by_name() {
    let o = common::run(&["threats", "--at", "nan"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--at NaN"));
}
