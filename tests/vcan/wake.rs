//! Issue 10's wake paths on vcan0: what a role gets must not depend on the order in which the
//! tasks of one tick ran.

use super::*;

/// validation-4m4t at 7N from 100 km/h, with `extra`, on `bus`.
fn validation(bus: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = validation_7n_args("run", &["--bus", bus, "--json"]);
    args.extend_from_slice(extra);
    let o = bin().args(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn rejected(j: &serde_json::Value) -> u64 {
    j["e2e_rejections"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum()
}

/// Stamped with the time they were read, a sender's frames came two in one read whenever its
/// receiver ran before it in one tick and after it in the next, and the guards took the second
/// for a recording: 3 400 genuine frames rejected in this stop on one thread in the icount
/// guest, 67 on two. Stamped with their arrival, every wake path gets the virtual bus's frames,
/// with one socket for the process (two threads reading it in turn) or a socket a role.
#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn every_wake_path_stops_like_the_virtual_bus_and_rejects_no_genuine_frame() {
    let virt = validation("virtual", &[]);
    let want = virt["stop_distance_m"].as_f64().unwrap();
    let iface = iface();
    // The default reads one socket for the process; `--sockets per-role` a socket a role.
    let paths: [&[&str]; 5] = [
        &[],
        &["--workers", "2"],
        &["--phases", "aligned"],
        &["--sockets", "per-role"],
        &["--sockets", "per-role", "--workers", "2"],
    ];
    for extra in paths {
        let j = validation(&iface, extra);
        timing(&j);
        let got = j["stop_distance_m"].as_f64().unwrap();
        assert_eq!(j["stopped"], true, "{extra:?}: {j}");
        assert_eq!(safety_events(&j), Vec::<String>::new(), "{extra:?}");
        assert!(
            ((got - want) / want).abs() < 0.002,
            "{extra:?}: {got} m against the virtual bus's {want} m"
        );
        if std::env::var_os("EMU_BRAKE_VCAN_ICOUNT").is_some() {
            // Where the guest's clock follows its instructions no tick is late, so a rejected
            // frame can only be the reader's order at work.
            assert_eq!(rejected(&j), 0, "{extra:?}: {}", j["e2e_rejections"]);
        }
    }
}
