//! The layers' rules, checked on the sources: the core (model, wire, node) does no I/O and
//! knows nothing of the schema or the shell, the model knows nothing of the wire, and no CAN ID
//! is written in Rust outside the code build.rs generates from the DBC.

use std::path::{Path, PathBuf};

fn sources(dir: &str) -> Vec<(PathBuf, String)> {
    fn walk(p: &Path, out: &mut Vec<(PathBuf, String)>) {
        for e in std::fs::read_dir(p).expect("a source folder") {
            let p = e.expect("an entry").path();
            // Unit tests in their own files (`node/tests/`) may build fixtures from the schema.
            if p.is_dir() && p.file_name().is_some_and(|n| n == "tests") {
                continue;
            }
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).expect("a source file");
                out.push((p, text));
            }
        }
    }
    let mut out = Vec::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join(dir), &mut out);
    assert!(!out.is_empty(), "no sources under {dir}");
    out
}

/// The code of a file without its comments, so that prose may name what code may not use, and
/// without its unit tests (a trailing `#[cfg(test)]` module), which may build fixtures from the
/// parameter file.
fn code(text: &str) -> String {
    let text = match text.find("\n#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn offenders(dirs: &[&str], forbidden: &[&str]) -> Vec<String> {
    let mut bad = Vec::new();
    for dir in dirs {
        for (path, text) in sources(dir) {
            let code = code(&text);
            for f in forbidden {
                if code.contains(f) {
                    bad.push(format!("{} uses `{f}`", path.display()));
                }
            }
        }
    }
    bad
}

#[test]
fn the_core_does_no_io_and_knows_neither_the_schema_nor_the_shell() {
    let io = [
        "tokio",
        "nix::",
        "socketcan",
        "std::fs",
        "std::time",
        "Instant",
        "SystemTime",
        "std::env",
        "std::net",
        "std::thread",
        "std::process",
        "std::io::Read",
        "rayon",
        "plotters",
        "toml::",
        "serde_json",
        "crate::config",
        "crate::shell",
        "crate::analysis",
    ];
    let bad = offenders(&["src/model", "src/wire", "src/node", "src/harness"], &io);
    assert!(bad.is_empty(), "{bad:#?}");
    // And the paper's method stands alone: it knows nothing of frames.
    let bad = offenders(&["src/model"], &["crate::wire", "crate::node"]);
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn each_layer_imports_only_the_layers_to_its_left() {
    // model ◄ wire ◄ node ◄ harness ◄ config ◄ {analysis, shell} ◄ cli (ARCHITECTURE.md).
    let right_of_config = ["crate::analysis", "crate::shell"];
    let bad = offenders(&["src/config", "src/harness"], &right_of_config);
    assert!(bad.is_empty(), "{bad:#?}");
    let bad = offenders(&["src/harness"], &["crate::config"]);
    assert!(bad.is_empty(), "{bad:#?}");
    let bad = offenders(&["src/shell"], &["crate::analysis"]);
    assert!(bad.is_empty(), "{bad:#?}");
    let bad = offenders(&["src/analysis"], &["crate::shell"]);
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn nothing_in_the_production_path_knows_the_harness() {
    // The man in the middle, babblers and lateness on purpose plug in through the shell's tap;
    // a role, the wire or the method that knew them would carry a test concept into a train.
    let bad = offenders(&["src/model", "src/wire", "src/node"], &["crate::harness"]);
    assert!(bad.is_empty(), "{bad:#?}");
    assert!(!offenders(&["src/shell"], &["crate::harness"]).is_empty());
}

#[test]
fn the_check_itself_sees_a_forbidden_import() {
    // The shell does I/O: the same check must find it there, or it proves nothing.
    assert!(!offenders(&["src/shell"], &["tokio"]).is_empty());
    assert!(code("use tokio; // tokio").contains("tokio"));
    assert!(!code("// tokio").contains("tokio"));
    assert!(!code("fn a() {}\n#[cfg(test)]\nmod tests { use tokio; }").contains("tokio"));
}

/// Every ID the DBC defines.
fn dbc_ids() -> Vec<u32> {
    let dbc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("dbc/emu_brake.dbc"))
            .expect("the DBC");
    let ids: Vec<u32> = dbc
        .lines()
        .filter_map(|l| l.strip_prefix("BO_ "))
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect();
    assert!(ids.len() > 100, "{} messages", ids.len());
    ids
}

fn hex_literals(text: &str) -> Vec<u32> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 2 < b.len() {
        let start = i == 0 || !b[i - 1].is_ascii_alphanumeric();
        if start && b[i] == b'0' && (b[i + 1] == b'x' || b[i + 1] == b'X') {
            let digits: String = text[i + 2..]
                .chars()
                .take_while(|c| c.is_ascii_hexdigit() || *c == '_')
                .filter(|c| *c != '_')
                .collect();
            // A CAN ID is written with three hex digits or more (0x080, 0x701); two are a byte
            // or a bit mask (`c & 0x80`).
            if digits.len() >= 3
                && let Ok(v) = u32::from_str_radix(&digits, 16)
            {
                out.push(v);
            }
            i += 2 + digits.len();
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn no_can_id_is_written_by_hand() {
    let ids = dbc_ids();
    // CiA 301's bases (heartbeat, SDO) are the DBC's too: node 1's ID less one.
    let is_id = |v: u32| ids.contains(&v) || [0x700, 0x580, 0x600].contains(&v);
    let mut bad = Vec::new();
    for (path, text) in sources("src") {
        for v in hex_literals(&code(&text)) {
            if is_id(v) {
                bad.push(format!("{}: 0x{v:03X}", path.display()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "CAN IDs as literals outside the generated code: {bad:#?}"
    );
    // The scan finds what it looks for.
    assert_eq!(
        hex_literals("let a = 0x181; b(0x7_01) & 0x80"),
        vec![0x181, 0x701]
    );
    assert!(is_id(0x181) && is_id(0x701) && is_id(0x600) && !is_id(0x100));
}
