//! Issue 15: fuzzing, by seeded random and mutated inputs, of everything that reads what others
//! send: every role's `on_frame` (on the lockstep bus, ticking), the candump, ASC and BLF
//! readers, and the parameter and scenario parsers. No panic, no hang, memory bounded.
//!
//! The suite runs a short form (`EMU_FUZZ_N` inputs a target, 100 000 by default; a tenth of it for TOML); the long form
//! is `cargo test --release --test fuzz -- --ignored` (10 million a target), which prints its
//! counts and times.

use emu_brake::config::{Params, scenario};
use emu_brake::node::NodeConfig;
use emu_brake::node::lockstep::Lockstep;
use emu_brake::node::plan::{Plan, RoleSet};
use emu_brake::node::scenario::Scenario;
use emu_brake::wire::candump::{self, LogFrame};
use emu_brake::wire::frame::Frame;
use emu_brake::wire::{MESSAGES, asc, blf, e2e};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn n_default() -> u64 {
    std::env::var("EMU_FUZZ_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000)
}

/// Resident memory, kB (Linux), to show that it stays bounded.
fn rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

/// Runs `n` inputs of one target; each must finish in well under a second, and memory must not
/// grow by more than 64 MB. Prints the count, the time and the memory.
fn campaign(name: &str, n: u64, mut one: impl FnMut(&mut fastrand::Rng)) {
    let mut rng = fastrand::Rng::with_seed(0x15_2026);
    let (t0, m0) = (Instant::now(), rss_kb());
    let mut slowest = Duration::ZERO;
    for _ in 0..n {
        let t = Instant::now();
        one(&mut rng);
        slowest = slowest.max(t.elapsed());
    }
    let (dt, m1) = (t0.elapsed(), rss_kb());
    eprintln!(
        "fuzz {name}: {n} inputs in {:.1} s, slowest {:.2} ms, RSS {m0} -> {m1} kB",
        dt.as_secs_f64(),
        slowest.as_secs_f64() * 1e3
    );
    assert!(
        slowest < Duration::from_secs(1),
        "{name}: an input took {slowest:?}"
    );
    assert!(
        m1 < m0 + 64 * 1024,
        "{name}: memory grew from {m0} to {m1} kB"
    );
}

/// A frame: random, or (half the time) a protected message of ours with a valid CRC and
/// random content, which gets past the CRC into the roles' logic.
fn frame(rng: &mut fastrand::Rng) -> Frame {
    let mut data = [0u8; 64];
    rng.fill(&mut data);
    if rng.bool() {
        let m = &MESSAGES[rng.usize(..MESSAGES.len())];
        let len = usize::from(m.dlc);
        if let Some(id) = m.e2e_data_id {
            e2e::protect(id, rng.u8(..16), &mut data[..m.data_len()]);
        }
        return if m.fd {
            Frame::fd(m.id, &data[..len]).unwrap()
        } else {
            Frame::from_parts(m.id, &data[..len]).unwrap()
        };
    }
    if rng.bool() {
        let len = [12, 16, 20, 24, 32, 48, 64][rng.usize(..7)];
        return Frame::fd(rng.u32(..0x800), &data[..len]).unwrap();
    }
    let len = rng.usize(..=8);
    Frame::from_parts(rng.u32(..0x800), &data[..len]).unwrap()
}

fn frames_to_every_role(n: u64) {
    let p = emu_brake::config::presets::load("paper-tm-mmt").unwrap();
    let cfg = NodeConfig::new(Arc::new(p.model().unwrap()), 0.01, 300.0);
    let plan = Plan {
        roles: RoleSet::ALL,
        units: None,
        scenario: Scenario::constant(emu_brake::model::curves::BrakeLevel::Service(7), 1e6),
        faults: Vec::new(),
        train: Default::default(),
    };
    let roles = plan.build(&cfg).unwrap();
    let mut bus = Lockstep::new(roles);
    let mut i = 0u64;
    campaign("frames to every role", n, |rng| {
        bus.inject(frame(rng));
        i += 1;
        // Ten foreign frames a tick, among the roles' own.
        if i.is_multiple_of(10) {
            bus.step();
        }
    });
    for r in &bus.roles {
        // Bounded: the events a role keeps are state changes, not frames.
        assert!(
            r.events().len() < 10_000,
            "{}: {} events",
            r.id(),
            r.events().len()
        );
    }
}

fn candump_sample() -> Vec<String> {
    let mut out = Vec::new();
    for (i, m) in MESSAGES.iter().take(40).enumerate() {
        let mut s = String::new();
        candump::write_line(
            &mut s,
            &LogFrame {
                time_us: Some(1_700_000_000_000_000 + i as u64 * 10_000),
                iface: "vcan0".into(),
                id: m.id,
                extended: false,
                fd: m.fd,
                data: vec![0xA5; usize::from(m.dlc)],
            },
        );
        out.push(s.trim_end().to_string());
    }
    out
}

/// A valid line, mutated: bytes changed, cut, doubled or replaced by random text.
fn mutate(rng: &mut fastrand::Rng, line: &str) -> String {
    let mut b = line.as_bytes().to_vec();
    for _ in 0..rng.usize(1..4) {
        let at = rng.usize(..=b.len());
        match rng.u8(..5) {
            0 if !b.is_empty() => {
                let i = rng.usize(..b.len());
                b[i] = rng.u8(..);
            }
            1 => b.truncate(at),
            2 => {
                let tail = b[at..].to_vec();
                b.extend_from_slice(&tail);
            }
            3 => b
                .splice(at..at, (0..rng.usize(..12)).map(|_| rng.u8(32..127)))
                .for_each(drop),
            _ => b.insert(at, b" #()x.-:9eE\t"[rng.usize(..12)]),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// The encoder's one zlib container as an uncompressed one (method 0), so that the mutations
/// reach the CAN objects inside, not only the deflate stream.
fn uncompressed(body: &[u8]) -> Vec<u8> {
    use std::io::Read;
    let size = u32::from_le_bytes(body[8..12].try_into().unwrap()) as usize;
    let mut inner = Vec::new();
    flate2::read::ZlibDecoder::new(&body[32..size])
        .read_to_end(&mut inner)
        .unwrap();
    let mut out = body[..32].to_vec();
    let size = 32 + inner.len();
    out[8..12].copy_from_slice(&(size as u32).to_le_bytes());
    out[16..18].copy_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&inner);
    out.extend(std::iter::repeat_n(0u8, size % 4));
    out
}

fn log_readers(n: u64) {
    let lines = candump_sample();
    campaign("candump lines", n, |rng| {
        let i = rng.usize(..lines.len());
        let l = mutate(rng, &lines[i]);
        let _ = candump::parse_line(1, &l);
    });
    let mut text = String::new();
    let start = asc::write_header(&mut text, 1_700_000_000_000_000);
    for l in &lines {
        let f = candump::parse_line(1, l).unwrap().unwrap();
        asc::write_line(&mut text, start, &f);
    }
    asc::write_footer(&mut text);
    let asc_lines: Vec<String> = text.lines().map(String::from).collect();
    let mut reader = asc::Reader::new();
    campaign("ASC lines", n, |rng| {
        let i = rng.usize(..asc_lines.len());
        let l = mutate(rng, &asc_lines[i]);
        let _ = reader.line(&l);
    });
    let mut enc = blf::Encoder::new();
    let mut body = Vec::new();
    for l in &lines {
        enc.push(&candump::parse_line(1, l).unwrap().unwrap(), &mut body);
    }
    let header = enc.finish(&mut body);
    let mut blf_frames = 0u64;
    let mut file = header.to_vec();
    file.extend_from_slice(&uncompressed(&body));
    campaign("BLF files", n, |rng| {
        let mut bytes = file.clone();
        for _ in 0..rng.usize(1..8) {
            let i = rng.usize(..bytes.len());
            bytes[i] = rng.u8(..);
        }
        if rng.u8(..4) == 0 {
            bytes.truncate(rng.usize(bytes.len() / 2..=bytes.len()));
        }
        let mut d = blf::Decoder::new();
        for chunk in bytes.chunks(rng.usize(1..4096)) {
            d.feed(chunk);
            while let Ok(Some(_)) = d.next_frame() {
                blf_frames += 1;
            }
        }
        let _ = d.finish();
    });
    eprintln!("fuzz BLF files: {blf_frames} frames decoded from the mutated files");
    assert!(blf_frames > 0, "no mutated BLF file got past its header");
}

fn toml_parsers(n: u64) {
    let root = env!("CARGO_MANIFEST_DIR");
    let params =
        std::fs::read_to_string(format!("{root}/src/config/presets/paper-tm-mmt.toml")).unwrap();
    let param_lines: Vec<&str> = params.lines().collect();
    let scen = std::fs::read_to_string(format!("{root}/scripts/scenario-tcu-lost.toml")).unwrap();
    let scen_lines: Vec<&str> = scen.lines().collect();
    for (name, lines) in [
        ("parameter TOML", &param_lines),
        ("scenario TOML", &scen_lines),
    ] {
        campaign(name, n, |rng| {
            // The file with one to three of its lines mutated.
            let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            for _ in 0..rng.usize(1..4) {
                let i = rng.usize(..v.len());
                v[i] = mutate(rng, &v[i]);
            }
            let text = v.join("\n");
            if name.starts_with("parameter") {
                if let Ok(p) = Params::from_toml(&text) {
                    let _ = p.model();
                }
            } else {
                let _ = scenario::parse_file(&text);
            }
        });
    }
}

#[test]
fn fuzz_frames_to_every_role() {
    frames_to_every_role(n_default());
}

#[test]
fn fuzz_log_readers() {
    log_readers(n_default());
}

#[test]
fn fuzz_toml_parsers() {
    toml_parsers(n_default() / 10);
}

#[test]
#[ignore = "the long form: 10 million inputs a target"]
fn fuzz_ten_million_frames() {
    frames_to_every_role(10_000_000);
}

#[test]
#[ignore = "the long form: 10 million inputs a target"]
fn fuzz_ten_million_log_lines_and_files() {
    log_readers(10_000_000);
}

#[test]
#[ignore = "the long form: 10 million inputs a target"]
fn fuzz_ten_million_toml_files() {
    toml_parsers(10_000_000);
}
