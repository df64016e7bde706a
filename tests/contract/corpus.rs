//! The capture corpus in each reader's format.

use super::table::FRAME_KINDS;
use std::path::{Path, PathBuf};

/// A case in the shape of its reader's format: candump text as it is; for ASC, each line as
/// an ASC line under a valid header (so that the case reaches the line parser); for BLF, a file
/// the library's encoder wrote, cut short, or with an absurd header size.
pub fn capture_case(dir: &Path, case: &str, text: &str, ext: &str) -> PathBuf {
    let path = dir.join(format!("{}.{ext}", case.replace(' ', "_")));
    let text = if case == "a 5 kB line" {
        "1".repeat(5000)
    } else {
        text.to_string()
    };
    let body: Vec<u8> = match (ext, case) {
        (_, "empty" | "garbage" | "binary") | ("log", _) => text.into_bytes(),
        ("asc", "truncated line") => {
            (ASC_HEAD.to_string() + "   1.000000 1  100 Rx d 3 00").into_bytes()
        }
        ("asc", _) => {
            let lines: String = text.lines().map(asc_line).collect();
            (ASC_HEAD.to_string() + &lines).into_bytes()
        }
        (_, c) => blf_case(c),
    };
    std::fs::write(&path, body).expect("the case is written");
    path
}

const ASC_HEAD: &str = "date Mon Dec 15 02:30:00.000 pm 2025\nbase hex  timestamps absolute\n";

/// `(T) vcan0 ID#DATA` as Vector writes it: `T 1 ID Rx d N B…`, `ID Rx r`, `ErrorFrame`, `CANFD`.
fn asc_line(l: &str) -> String {
    let mut w = l.split_whitespace();
    let t = w.next().unwrap_or("").trim_matches(['(', ')']);
    let frame = w.nth(1).unwrap_or("");
    let (id, data) = frame.split_once('#').unwrap_or((frame, ""));
    let id = if id.len() == 8 {
        format!("{}x", id.trim_start_matches('0'))
    } else {
        id.to_string()
    };
    let line = match data {
        "R" => format!("{id} Rx r"),
        // `ID##F DATA`: a CANFD line (BRS, ESI, DLC code, length, bytes); flags that are no
        // hex digit give a length its bytes do not fill, which the reader refuses.
        d if d.starts_with('#') => {
            let bytes: Vec<String> = (0..d.len().saturating_sub(2) / 2)
                .map(|i| d[2 + 2 * i..4 + 2 * i].to_string())
                .collect();
            let n = if d[1..2].chars().all(|c| c.is_ascii_hexdigit()) {
                bytes.len()
            } else {
                12
            };
            let dlc = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]
                .iter()
                .position(|l| *l >= n)
                .unwrap_or(15);
            return format!(
                "{t:>11} CANFD   1 Rx {id} 1 0 {dlc:x} {n} {}\n",
                bytes.join(" ")
            );
        }
        _ if id.starts_with("2000") => "ErrorFrame".to_string(),
        d => {
            let bytes: Vec<String> = (0..d.len() / 2)
                .map(|i| d[2 * i..2 * i + 2].to_string())
                .collect();
            format!("{id} Rx d {} {}", bytes.len(), bytes.join(" "))
        }
    };
    format!("{t:>11} 1  {line}\n")
}

fn blf_case(case: &str) -> Vec<u8> {
    use emu_brake::wire::{blf, candump::LogFrame};
    let frame = |id, extended| LogFrame {
        time_us: Some(1_797_345_000_000_000),
        iface: "can0".into(),
        id,
        extended,
        fd: false,
        data: vec![0x11],
    };
    let mut e = blf::Encoder::new();
    let mut body = Vec::new();
    e.push(&frame(0x18FE_F100, true), &mut body);
    e.push(&frame(0x7F0, false), &mut body);
    e.push(
        &LogFrame {
            fd: true,
            data: (0..12).collect(),
            ..frame(0x7F1, false)
        },
        &mut body,
    );
    let mut file = e.finish(&mut body).to_vec();
    file.extend_from_slice(&body);
    match case {
        FRAME_KINDS => file,
        "truncated line" => file[..file.len() - 7].to_vec(),
        // Every other case: a header whose size field is absurd (0xF0000000).
        _ => {
            let mut f = file[..16].to_vec();
            f[4..8].copy_from_slice(&0xF000_0000u32.to_le_bytes());
            f
        }
    }
}
