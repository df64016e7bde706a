//! Issue 30 on the virtual bus: every role a CANopen node (boot-up, NMT, heartbeat, EMCY,
//! SDO), seen in the node's own capture. The same on a real vcan0 with python-canopen as the
//! rig's master: tests/python/test_canopen_rig.py, in the vcan suite.

mod common;
use common::{capture_7n, json, run};

fn lines(p: &std::path::Path) -> Vec<(f64, String, String)> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            let t = w.next()?.trim_matches(['(', ')']).parse().ok()?;
            let (id, data) = w.nth(1)?.split_once('#')?;
            // A CAN FD frame: `##`, its flags' nibble, then the data.
            let data = data
                .strip_prefix('#')
                .map_or(data, |d| d.get(1..).unwrap_or(""));
            Some((t, id.to_string(), data.to_string()))
        })
        .collect()
}

/// The train's nodes (TM+MMT: CCU, vehicle, desk, 2 EBCUs, 3 TCUs) as heartbeat COB-IDs.
const HEARTBEATS: [&str; 8] = ["701", "702", "703", "710", "711", "721", "722", "723"];

#[test]
fn every_node_boots_once_is_started_by_the_ccu_and_heartbeats_operational() {
    let d = tempfile::tempdir().unwrap();
    let cap = capture_7n(d.path(), "master.log", &[]);
    let l = lines(&cap);
    for hb in HEARTBEATS {
        let beats: Vec<_> = l.iter().filter(|(_, id, _)| id == hb).collect();
        assert_eq!(beats[0].2, "00", "{hb}: the boot-up first");
        assert_eq!(beats.iter().filter(|b| b.2 == "00").count(), 1, "{hb}");
        assert!(
            beats[1..].iter().all(|b| b.2 == "05"),
            "{hb}: then operational"
        );
        let gaps: Vec<f64> = beats.windows(2).skip(1).map(|w| w[1].0 - w[0].0).collect();
        assert!(
            gaps.iter().all(|g| (g - 0.1).abs() < 1e-6),
            "{hb}: every 100 ms"
        );
    }
    let once = run(&["monitor", cap.to_str().unwrap(), "--once"]);
    let text = String::from_utf8_lossy(&once.stdout);
    assert!(
        text.contains("node TCU03: OPERATIONAL, fault bits 0x0000, NMT OPERATIONAL"),
        "{text}"
    );
    // The CCU starts every node at its boot; no node sends a PDO before it is started.
    let start = l
        .iter()
        .position(|(_, id, d)| id == "000" && d == "0100")
        .unwrap();
    let t_start = l[start].0;
    for (t, id, _) in &l {
        let pdo = !id.starts_with('7') && id != "000";
        if pdo && *t <= t_start && id != "181" {
            panic!("{id} at {t} s, before the NMT start at {t_start} s");
        }
    }
    let j = json(&[
        "run",
        "--preset",
        "paper-tm-mmt",
        "--v0",
        "120",
        "--level",
        "7N",
        "--json",
    ]);
    let own = json(&[
        "run",
        "--preset",
        "paper-tm-mmt",
        "--v0",
        "120",
        "--level",
        "7N",
        "--nmt",
        "self",
        "--json",
    ]);
    let (a, b) = (
        j["stop_distance_m"].as_f64().unwrap(),
        own["stop_distance_m"].as_f64().unwrap(),
    );
    assert!(
        (a - b).abs() / b < 1e-3,
        "started by the master {a} m, by itself {b} m"
    );
    for r in j["roles"].as_array().unwrap() {
        assert_eq!(r["canopen"]["state"], "operational", "{r}");
    }
}

#[test]
fn with_a_rigs_master_and_none_there_no_node_sends_a_pdo() {
    let d = tempfile::tempdir().unwrap();
    let cap = capture_7n(d.path(), "rig.log", &["--nmt", "rig", "--t-max", "2"]);
    let l = lines(&cap);
    // Heartbeats, pre-operational, and the CCU's emergencies: it hears no node's status.
    let (hb, other): (Vec<_>, Vec<_>) = l.iter().partition(|(_, id, _)| id.starts_with('7'));
    assert!(
        hb.iter().all(|(_, _, d)| d == "00" || d == "7F"),
        "pre-operational"
    );
    assert!(
        !other.is_empty()
            && other
                .iter()
                .all(|(_, id, d)| id == "081" && d.starts_with("3081")),
        "{other:?}"
    );
    // The monitor shows each node's NMT state from its heartbeat.
    let once = run(&["monitor", cap.to_str().unwrap(), "--once"]);
    let text = String::from_utf8_lossy(&once.stdout);
    assert!(
        text.contains("node CCU: MISSING (never heard), NMT PRE_OPERATIONAL"),
        "{text}"
    );
    let o = run(&["run", "--nmt", "bogus"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("invalid value 'bogus' for '--nmt <NMT>'")
            && err.contains("[possible values: master, self, rig]"),
        "{err}"
    );
}

#[test]
fn a_converter_fault_sends_its_emcy_and_the_ccu_hears_it() {
    let d = tempfile::tempdir().unwrap();
    let cap = capture_7n(d.path(), "emcy.log", &["--fault", "tcu:2@1s"]);
    let emcy: Vec<_> = lines(&cap)
        .into_iter()
        .filter(|(_, id, _)| id == "0A1")
        .collect();
    assert_eq!(emcy.len(), 1, "{emcy:?}");
    // 0x5000 (device hardware), the error register's generic bit; at the fault's tick.
    assert_eq!(emcy[0].2, "0050010000000000");
    assert!((emcy[0].0 - 1.0).abs() < 0.015, "{emcy:?}");
    let j = json(&[
        "run", "--v0", "120", "--level", "7N", "--fault", "tcu:2@1s", "--json",
    ]);
    let ccu = j["roles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == "CCU")
        .unwrap();
    let heard = ccu["canopen"]["heard"].as_array().unwrap();
    let tcu2 = heard.iter().find(|h| h["node"] == 33).unwrap();
    assert_eq!(
        (tcu2["emergencies"].as_u64(), tcu2["last_emcy"].as_u64()),
        (Some(1), Some(0x5000))
    );
    assert!(
        heard
            .iter()
            .filter(|h| h["node"] != 33)
            .all(|h| h["emergencies"] == 0)
    );
}

/// An SDO upload of TCU02's identity (0x1018 sub 4, its serial number: the node-ID), and an
/// NMT stop while the train moves, which every node refuses.
#[test]
fn an_sdo_upload_is_answered_and_an_nmt_stop_at_speed_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("rig.log");
    std::fs::write(
        &log,
        "(1.000000) vcan0 621#4018100400000000\n(1.500000) vcan0 602#4000200300000000\n(2.000000) vcan0 000#0200\n",
    )
    .unwrap();
    let cap = capture_7n(d.path(), "sdo.log", &["--inject", log.to_str().unwrap()]);
    let l = lines(&cap);
    let resp: Vec<_> = l.iter().filter(|(_, id, _)| id == "5A1").collect();
    assert_eq!(resp.len(), 1, "{resp:?}");
    assert_eq!(resp[0].2, "4318100421000000", "expedited, 4 bytes: node 33");
    // The vehicle's live value 0x2000.3, VehicleMotion's Speed, is the raw value of the last
    // VehicleMotion on the bus before the response.
    let at = l
        .iter()
        .position(|(_, id, _)| id == "582")
        .expect("the vehicle's response");
    let (_, _, resp) = &l[at];
    // Expedited, 2 bytes: Speed is 16 bits, an Unsigned16.
    assert_eq!(&resp[..8], "4B002003", "{resp}");
    let sdo = u16::from_str_radix(&resp[8..12], 16).unwrap().swap_bytes();
    let vm = l[..at].iter().rev().find(|(_, id, _)| id == "182").unwrap();
    let b: Vec<u8> = (0..8)
        .map(|i| u8::from_str_radix(&vm.2[2 * i..2 * i + 2], 16).unwrap())
        .collect();
    let speed = (u64::from_le_bytes(b.try_into().unwrap()) >> 12) & 0xFFFF;
    assert_eq!(u64::from(sdo), speed, "SDO {resp}, PDO {}", vm.2);
    assert!(speed > 8_000, "about 100 km/h at 1.5 s: {speed}");
    // Every node went on sending after the stop at 2 s.
    for hb in HEARTBEATS {
        let last = l.iter().rev().find(|(_, id, _)| id == hb).unwrap();
        assert_eq!(last.2, "05", "{hb} still operational");
    }
    let j = json(&[
        "run",
        "--preset",
        "paper-tm-mmt",
        "--v0",
        "120",
        "--level",
        "7N",
        "--inject",
        log.to_str().unwrap(),
        "--json",
    ]);
    for r in j["roles"].as_array().unwrap() {
        assert_eq!(r["canopen"]["nmt_refused"], 1, "{r}");
    }
}
