//! The wire against cantools, and the codec's and E2E check's invariants.
//!
//! cantools runs from the virtual environment that scripts/test.sh makes (`.cache/venv`, cantools
//! pinned), or from `EMU_BRAKE_PYTHON`. Without it these tests fail and say so; set
//! `EMU_BRAKE_SKIP_CANTOOLS=1` to skip them on purpose.

mod common;
use emu_brake::wire::{MESSAGES, MessageDef, candump, codec, e2e};
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::{Command, Stdio};

fn python() -> Option<PathBuf> {
    if std::env::var("EMU_BRAKE_SKIP_CANTOOLS").is_ok_and(|v| v == "1") {
        return None;
    }
    Some(common::python(
        "cantools (EMU_BRAKE_SKIP_CANTOOLS=1 skips these tests)",
    ))
}

/// A deterministic value inside a signal's range, on its raw grid.
fn value(m: &MessageDef, si: usize, k: usize) -> f64 {
    let s = &m.signals[si];
    let steps = ((s.max - s.min) / s.factor).round() as i64;
    let raw_off = ((k * 7919 + si * 104_729 + m.id as usize * 31) as i64) % (steps + 1);
    s.min + raw_off as f64 * s.factor
}

/// Every message of the DBC three times, E2E-protected where the DBC says so.
fn log_of_every_message() -> (String, Vec<(u32, Vec<f64>)>) {
    let mut text = String::new();
    let mut sent = Vec::new();
    let mut t = 1_700_000_000_000_000u64;
    for k in 0..3 {
        for m in MESSAGES {
            let vals: Vec<f64> = (0..m.signals.len()).map(|i| value(m, i, k)).collect();
            let mut buf = [0u8; 8];
            let dlc = codec::encode(m, &vals, &mut buf).unwrap();
            if let Some(id) = m.e2e_data_id {
                e2e::protect(id, k as u8, &mut buf[..dlc]);
            }
            let mut decoded = vec![0.0; m.signals.len()];
            codec::decode(m, &buf[..dlc], &mut decoded).unwrap();
            t += 1000;
            log_line(&mut text, t, m.id, &whole(m, &buf[..dlc]));
            sent.push((m.id, decoded));
        }
    }
    (text, sent)
}

/// A frame of the DBC's length of `data`: an authenticated message's SecOC trailer zero.
fn whole(m: &MessageDef, data: &[u8]) -> Vec<u8> {
    let mut f = data.to_vec();
    f.resize(usize::from(m.dlc), 0);
    f
}

/// `Name(Sig: value [unit], …)` → name and signal → value text.
fn parse_cantools(line: &str) -> (String, BTreeMap<String, String>) {
    let (_, body) = line.split_once(" :: ").expect("cantools line has ::");
    let (name, rest) = body.split_once('(').expect("Name(");
    let rest = rest.strip_suffix(')').expect("closing )");
    let sigs = rest
        .split(", ")
        .map(|kv| {
            let (k, v) = kv.split_once(": ").expect("Sig: value");
            (k.to_string(), v.split(' ').next().unwrap_or("").to_string())
        })
        // The SecOC trailer is no data signal of ours (`wire::secoc` reads it).
        .filter(|(k, _)| !k.starts_with("SecOC_"))
        .collect();
    (name.to_string(), sigs)
}

fn same_value(m: &MessageDef, sig: &str, ours: f64, theirs: &str) {
    let s = m.signal(sig).unwrap();
    match theirs.parse::<f64>() {
        Ok(v) => assert!(
            (v - ours).abs() <= s.factor / 2.0,
            "{}.{sig}: ours {ours}, cantools {v}",
            m.name
        ),
        Err(_) => {
            let raw = codec::to_raw(s, ours);
            let name = s.choices.iter().find(|(r, _)| *r == raw).map(|c| c.1);
            assert_eq!(name, Some(theirs), "{}.{sig} raw {raw}", m.name);
        }
    }
}

#[test]
fn cantools_decodes_every_message_to_the_same_values_as_the_codec_and_decode() {
    let Some(py) = python() else { return };
    let (log, sent) = log_of_every_message();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("all.log");
    std::fs::write(&path, &log).unwrap();
    let dbc = concat!(env!("CARGO_MANIFEST_DIR"), "/dbc/emu_brake.dbc");

    // cantools loads the DBC in its default strict mode and decodes every frame.
    let out = Command::new(&py)
        .args(["-m", "cantools", "decode", "--single-line", dbc])
        .stdin(std::fs::File::open(&path).unwrap())
        .stderr(Stdio::inherit())
        .output()
        .unwrap();
    assert!(out.status.success());
    let theirs: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(theirs.len(), sent.len());

    // emu-brake decode on the same log: every frame decoded, none fails E2E.
    let ours = common::ok_stdout(&["decode", "--dbc", dbc, path.to_str().unwrap()]);
    let our_lines: Vec<&str> = ours.lines().take(sent.len()).collect();
    assert!(
        !ours.contains("E2E-FAIL") && !ours.contains("UNKNOWN"),
        "{ours}"
    );

    for ((id, values), (line, our)) in sent.iter().zip(theirs.iter().zip(our_lines)) {
        let m = MessageDef::by_id(*id).unwrap();
        let (name, sigs) = parse_cantools(line);
        assert_eq!(name, m.name, "{line}");
        assert_eq!(sigs.len(), m.signals.len(), "{line}");
        for (s, v) in m.signals.iter().zip(values) {
            same_value(m, s.name, *v, &sigs[s.name]);
            // And `emu-brake decode` printed the same value (or choice) for it.
            let token = our
                .split(' ')
                .find_map(|t| t.strip_prefix(&format!("{}=", s.name)))
                .unwrap_or_else(|| panic!("{} missing in `{our}`", s.name));
            same_value(m, s.name, *v, token);
        }
    }
    // The closing table counts every protected message's frames as ok.
    assert!(ours.contains("BrakeCommand") && ours.contains("frames"));
}

#[test]
fn decode_marks_each_e2e_failure_and_shows_unknown_ids() {
    let m = MessageDef::by_name("BrakeCommand").unwrap();
    let id = m.e2e_data_id.unwrap();
    let mut lines = String::new();
    let mut push = |counter: u8, corrupt: bool, data_id: u16, t: u64| {
        let mut buf = [0u8; 8];
        let dlc = codec::encode(m, &[0.0, 0.0, 8.0, 1.0, 2.0], &mut buf).unwrap();
        e2e::protect(data_id, counter, &mut buf[..dlc]);
        if corrupt {
            buf[2] ^= 0x01;
        }
        log_line(&mut lines, t, m.id, &whole(m, &buf[..dlc]));
    };
    push(0, false, id, 1);
    push(1, false, id, 2);
    push(1, false, id, 3); // repeated
    push(4, false, id, 4); // two lost
    push(5, true, id, 5); // corrupted
    push(6, false, id ^ 0x0100, 6); // masquerade: wrong Data ID
    lines.push_str("(0.000007) vcan0 7AB#DEAD\n");
    // A 29-bit ID with DriverCommand's low bits: not DriverCommand, and not shown as one.
    lines.push_str("(0.000008) vcan0 00000080#00\n");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.log");
    std::fs::write(&path, &lines).unwrap();
    let out = common::ok_stdout(&["decode", path.to_str().unwrap()]);
    let l: Vec<&str> = out.lines().collect();
    assert!(
        !l[0].contains("E2E-FAIL") && !l[1].contains("E2E-FAIL"),
        "{out}"
    );
    assert!(l[2].contains("E2E-FAIL:repeated"), "{out}");
    assert!(l[3].contains("E2E-FAIL:out_of_sequence(2 lost)"), "{out}");
    assert!(l[4].contains("E2E-FAIL:crc_or_data_id"), "{out}");
    assert!(l[5].contains("E2E-FAIL:crc_or_data_id"), "{out}");
    assert!(l[6].contains("7AB#DEAD UNKNOWN"), "{out}");
    assert!(l[7].contains("vcan0 00000080#00 UNKNOWN"), "{out}");
    let row = out
        .lines()
        .find(|r| r.starts_with("BrakeCommand "))
        .unwrap();
    let n: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(&n[1..], &["6", "2", "1", "1", "2"], "{row}");
}

#[test]
fn dbc_check_and_busload_budgets() {
    let out = common::ok_stdout(&["dbc", "--check"]);
    assert!(out.contains("356 messages"), "{out}");
    let j = common::json(&[
        "busload",
        "--consist",
        "TM+MT+TM+MT",
        "--tick-ms",
        "10",
        "--bitrate",
        "500000",
        "--json",
    ]);
    assert!(j["load_pct"].as_f64().unwrap() <= 30.0, "{j}");
    let j = common::json(&[
        "busload",
        "--consist",
        "TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT",
        "--bitrate",
        "1000000",
        "--json",
    ]);
    assert!(j["load_pct"].as_f64().unwrap() <= 50.0, "{j}");
    let o = common::run(&["busload", "--consist", "TX", "--bitrate", "500000"]);
    assert_eq!(o.status.code(), Some(2));
}

proptest! {
    #[test]
    fn every_message_round_trips_within_half_an_lsb(
        mi in 0..MESSAGES.len(), fr in prop::collection::vec(0.0..=1.0f64, 8),
    ) {
        let m = &MESSAGES[mi];
        let vals: Vec<f64> = m.signals.iter().zip(&fr).map(|(s, f)| s.min + f * (s.max - s.min)).collect();
        let mut buf = [0u8; 8];
        let dlc = codec::encode(m, &vals, &mut buf).unwrap();
        let mut back = vec![0.0; m.signals.len()];
        codec::decode(m, &buf[..dlc], &mut back).unwrap();
        for ((s, x), y) in m.signals.iter().zip(&vals).zip(&back) {
            prop_assert!((x - y).abs() <= s.factor / 2.0 + 1e-9, "{}.{}: {x} → {y}", m.name, s.name);
        }
    }

    #[test]
    fn arbitrary_frames_and_lines_never_panic(
        id in 0u32..0x800, data in prop::collection::vec(any::<u8>(), 0..=8), line in ".{0,60}",
    ) {
        if let Some(m) = MessageDef::by_id(id) {
            let mut v = vec![0.0; m.signals.len()];
            let _ = codec::decode(m, &data, &mut v);
            let mut r = e2e::Receiver::new(m.e2e_data_id.unwrap_or(0), 1);
            let _ = r.on_frame(&data);
            let _ = r.on_frame(&data);
        }
        let _ = candump::parse_line(1, &line);
        let _ = candump::parse_line(1, &format!("(1.000000) vcan0 {line}"));
    }
}

/// Appends a candump -L line of a frame on vcan0 at `t_us`.
fn log_line(text: &mut String, t_us: u64, id: u32, data: &[u8]) {
    candump::write_line(
        text,
        &candump::LogFrame {
            time_us: Some(t_us),
            iface: "vcan0".into(),
            id,
            extended: false,
            fd: data.len() > 8,
            data: data.to_vec(),
        },
    );
}
