//! The threat campaign's subset on vcan0 (issues 15 and 29): babbling idiots from can-utils'
//! cangen, and canplayer replaying another run's whole capture.

use super::*;

const STOP: [&str; 4] = ["--level", "7N", "--v0", "60"];

/// A 7N stop from 60 km/h (short: the guest's time is the full suite's critical path), its
/// own capture to `cap`, with one cangen a `babblers` entry babbling from 1 s on.
fn stop_with_babblers(babblers: &[&[&str]], cap: &str) -> serde_json::Value {
    let i = iface();
    let node = spawn_node(&[&STOP[..], &["--candump", cap]].concat());
    std::thread::sleep(Duration::from_secs(1));
    let tools: Vec<Child> = babblers
        .iter()
        .enumerate()
        .map(|(n, b)| {
            let args = [&[i.as_str()][..], b].concat();
            spawn_tool("cangen", &args, &out_dir().join(format!("cangen{n}.txt")))
        })
        .collect();
    let report = finish(node);
    tools.into_iter().for_each(stop_tool);
    report
}

/// Every UnitBrakeCommand_01 frame in a capture, whole, in bus order. A random-ID flood's
/// classic frames that land on its ID are not of its kind and length, and are not its.
fn unit_commands(cap: &str) -> Vec<Vec<u8>> {
    let text = std::fs::read_to_string(cap).unwrap();
    let id = emu_brake::wire::sig::unit_brake_command::IDS[0];
    emu_brake::wire::candump::parse(&text)
        .unwrap()
        .into_iter()
        .filter(|f| f.id == id && f.fd && f.data.len() == 16)
        .map(|f| f.data)
        .collect()
}

/// Their data (the pressures and modes, after the E2E CRC and counter and before the SecOC
/// trailer, whose freshness and MAC are the run's own).
fn data_of(frames: &[Vec<u8>]) -> Vec<Vec<u8>> {
    frames.iter().map(|f| f[2..8].to_vec()).collect()
}

fn unit_command_stream(cap: &str) -> Vec<Vec<u8>> {
    data_of(&unit_commands(cap))
}

/// The stream is the clean run's, frame for frame (a frame a tick).
fn same_stream(cap: &str, clean: &[Vec<u8>], what: &str) {
    same_frames(&unit_command_stream(cap), clean, what);
}

/// From the first frame that commands a brake on. NMT is CANopen's unauthenticated service
/// (CiA 301 gives it no security): a copy of a start makes a pre-operational node operational
/// before its master starts it, which moves where a node's stream begins (its idle frames
/// before the command), never what it carries. That is all a copy of an NMT frame can do to a
/// moving train (`Slave::on_nmt` refuses the rest); the stop and the report are checked whole.
fn from_onset(v: &[Vec<u8>]) -> &[Vec<u8>] {
    let idle = v.first().map(|f| v.iter().take_while(|g| *g == f).count());
    v.get(idle.unwrap_or(0)..).unwrap_or(&[])
}

fn same_frames(got: &[Vec<u8>], clean: &[Vec<u8>], what: &str) {
    let (got, clean) = (from_onset(got), from_onset(clean));
    let first_diff = got.iter().zip(clean).position(|(a, b)| a != b);
    if let Some(i) = first_diff {
        let around = |v: &[Vec<u8>]| v[i.saturating_sub(2)..(i + 3).min(v.len())].to_vec();
        panic!(
            "{what}: UnitBrakeCommand_01 differs from the clean run's at frame {i}: {:02x?} against the clean {:02x?}",
            around(got),
            around(clean)
        );
    }
    assert!(
        got.len().abs_diff(clean.len()) <= 2 && got.len() > 1_400,
        "{what}: {} frames against the clean run's {}",
        got.len(),
        clean.len()
    );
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

/// Issue 29: cangen babbling CAN FD frames of each safety message's length and kind, random
/// data, 100 frames/s on each of DriverCommandAuth, BrakeCommand, UnitBrakeCommand_02,
/// ElectricBrakeFeedback_02 and VehicleMotion, classic frames on the rig's DriverCommand, and
/// a 2 000 frames/s flood of random IDs, lengths and data, all at once: their MACs fail (or, on
/// the rig's desk, which this node's own desk replaces, nothing takes them), so the stop and
/// the UnitBrakeCommand_01 stream, which no one babbles on, are the clean run's, tick for
/// tick. (One run for all of them: the guest's wall time is the full suite's critical path.)
#[test]
#[ignore = "needs a vcan interface: scripts/test.sh runs it (directly or in the QEMU guest)"]
fn cangen_babblers_on_every_safety_id_take_over_nothing() {
    let out = out_dir();
    let path = |n: &str| out.join(n).to_str().unwrap().to_string();
    let clean = node(&[&STOP[..], &["--candump", &path("clean.log")]].concat());
    let stream = unit_command_stream(&path("clean.log"));
    let fd = |id: &'static str, len: &'static str| -> Vec<&'static str> {
        vec!["-f", "-g", "10", "-I", id, "-L", len, "-D", "r"]
    };
    let babblers: Vec<Vec<&str>> = vec![
        fd("183", "12"),
        fd("181", "12"),
        fd("191", "16"),
        fd("1A1", "16"),
        fd("182", "16"),
        vec!["-g", "10", "-I", "201", "-L", "3", "-D", "r"],
        vec!["-g", "0.5", "-I", "r", "-L", "r", "-D", "r"],
    ];
    let refs: Vec<&[&str]> = babblers.iter().map(Vec::as_slice).collect();
    let j = stop_with_babblers(&refs, &path("babbled.log"));
    same_stop(&j, &clean, "cangen on every safety ID");
    same_stream(&path("babbled.log"), &stream, "cangen on every safety ID");
    let refused = j["e2e_rejections"]["unauthentic"].as_u64().unwrap();
    assert!(refused > 5_000, "the babblers' frames fail their MAC: {j}");
    for m in ["DriverCommandAuth", "BrakeCommand", "VehicleMotion"] {
        let i = j["intrusions"].as_array().unwrap();
        assert!(i.iter().any(|x| x["message"] == m), "{m} diagnosed: {i:?}");
    }
    // A real bus does not say who sent a frame: the report says it does not know.
    assert!(j["forged_acted"].is_null(), "{}", j["forged_acted"]);

    // Another run's whole capture, replayed in phase by canplayer as this run starts: every
    // frame of it is under freshness values older than this run's window, and is refused.
    let node = spawn_node(&[&STOP[..], &["--candump", &path("replayed.log")]].concat());
    let player = Command::new("canplayer")
        .args(["-I", &path("clean.log")])
        .spawn()
        .expect("canplayer runs");
    let j = finish(node);
    stop_tool(player);
    let what = "canplayer replaying another run's capture";
    same_stop(&j, &clean, what);
    // The capture holds the copies too, byte for byte the clean run's frames (the node's own
    // carry this run's freshness, and so another trailer): the node's stream is the rest.
    let copies: std::collections::HashSet<Vec<u8>> =
        unit_commands(&path("clean.log")).into_iter().collect();
    let all = unit_commands(&path("replayed.log"));
    let own: Vec<Vec<u8>> = all
        .iter()
        .filter(|f| !copies.contains(*f))
        .cloned()
        .collect();
    assert!(
        all.len() - own.len() > 800,
        "the copies were on the bus: {} of {}",
        all.len() - own.len(),
        all.len()
    );
    same_frames(&data_of(&own), &stream, what);
    let r = &j["e2e_rejections"];
    let refused = r["stale"].as_u64().unwrap() + r["unauthentic"].as_u64().unwrap();
    assert!(refused > 3_000, "the replayed frames are refused: {r}");
}
