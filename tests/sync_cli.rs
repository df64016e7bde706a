//! Issue 30: SYNC as the tick (`--tick-source sync`), on the in-process bus with the real
//! clock: the CCU's producer, or a rig's SYNC (here, injected frames) with one lost, one
//! doubled and one late. Each stop is 40 km/h at 7N, 12 s of real time.

mod common;
use common::{json, run};

const STOP: [&str; 7] = ["run", "--v0", "40", "--level", "7N", "--json", "--clock"];

fn distance(j: &serde_json::Value) -> f64 {
    j["stop_distance_m"].as_f64().unwrap()
}

#[test]
fn the_ccus_sync_drives_the_stop_the_virtual_clock_makes() {
    let own = json(&["run", "--v0", "40", "--level", "7N", "--json"]);
    let d = tempfile::tempdir().unwrap();
    let cap = d.path().join("sync.log");
    let args = [
        &STOP[..],
        &[
            "real",
            "--tick-source",
            "sync",
            "--candump",
            cap.to_str().unwrap(),
        ],
    ]
    .concat();
    let j = json(&args);
    assert!(j["stopped"].as_bool().unwrap(), "{j}");
    let (a, b) = (distance(&j), distance(&own));
    assert!(
        (a - b).abs() / b < 0.005,
        "SYNC {a} m, the virtual clock {b} m"
    );
    // The SYNC's counter runs 1..=240, then again from 1: the tick index.
    let text = std::fs::read_to_string(&cap).unwrap();
    let counters: Vec<u8> = text
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2)?.strip_prefix("080#"))
        .map(|d| u8::from_str_radix(d, 16).unwrap())
        .collect();
    assert!(counters.len() > 1000, "{}", counters.len());
    // A producer's late wake skips the counters of the ticks it missed (a busy host: 10 on,
    // with a stall of 100 ms, was seen with 3 builds beside the suite on 2 cores), so each SYNC
    // is one or more on; never the same, never back (a step of more than half the cycle of 240
    // would be one back).
    assert_eq!(counters[0], 1);
    let steps: Vec<u16> = counters
        .windows(2)
        .map(|w| (u16::from(w[1]) + 240 - u16::from(w[0])) % 240)
        .collect();
    assert!(steps.iter().all(|s| (1..120).contains(s)), "{steps:?}");
    let wraps = counters.windows(2).filter(|w| w[1] < w[0]).count();
    assert!(wraps >= 4, "the counter wraps at 240: {wraps}");
}

/// A rig's SYNC, 0x080 every 10 ms with its counter from 1 s on, but the one of tick 300 lost,
/// tick 500's doubled, and tick 700's 8 ms late: the node steps over the lost tick at the next, ignores
/// the copy, and is late once. The stop is the one the CCU's own SYNC gives.
#[test]
fn a_lost_a_doubled_and_a_late_sync_do_not_change_the_stop() {
    let d = tempfile::tempdir().unwrap();
    let mut log = String::new();
    for k in 1..=1500u64 {
        let c = (k - 1) % 240 + 1;
        // A second after the node's start, as a rig's master starts its SYNC when it will.
        let t = 1.0 + k as f64 * 0.01 + if k == 700 { 0.008 } else { 0.0 };
        match k {
            300 => continue,
            500 => log.push_str(&format!(
                "({t:.6}) vcan0 080#{c:02X}\n({t:.6}) vcan0 080#{c:02X}\n"
            )),
            _ => log.push_str(&format!("({t:.6}) vcan0 080#{c:02X}\n")),
        }
    }
    let rig = d.path().join("rig-sync.log");
    std::fs::write(&rig, log).unwrap();
    let base = [&STOP[..], &["real", "--tick-source", "sync"]].concat();
    let own = json(&base);
    let j = json(
        &[
            &base[..],
            &["--sync", "rig", "--inject", rig.to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(j["stopped"].as_bool().unwrap(), "{j}");
    let (a, b) = (distance(&j), distance(&own));
    assert!(
        (a - b).abs() / b < 0.005,
        "the rig's SYNC {a} m, the CCU's {b} m"
    );
    assert!(
        j["missed_ticks"].as_u64().unwrap() >= 1,
        "the lost SYNC: {j}"
    );
    assert_eq!(j["e2e_rejections"]["stale"], 0, "stamped in SYNC time: {j}");
}

#[test]
fn sync_needs_the_real_clock_and_its_producer() {
    let err = |args: &[&str]| {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = err(&["run", "--tick-source", "sync"]);
    assert!(e.contains("--tick-source sync needs the real clock"), "{e}");
    let e = err(&[
        "run",
        "--clock",
        "real",
        "--tick-source",
        "sync",
        "--roles",
        "ebcu,tcu",
    ]);
    assert!(e.contains("--sync ccu needs the CCU in --roles"), "{e}");
    let e = err(&["run", "--tick-source", "clock"]);
    assert!(
        e.contains("invalid value 'clock' for '--tick-source <TICK_SOURCE>'")
            && e.contains("[possible values: per-role, shared, sync]"),
        "{e}"
    );
    let e = err(&["run", "--sync", "desk"]);
    assert!(e.contains("--sync"), "{e}");
}
