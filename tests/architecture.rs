//! ARCHITECTURE.md stays true to the code: each invariant names the test that checks it, and
//! that test exists.

use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every file of the tree under `dir` with one of `exts`, read.
fn sources(dir: &Path, exts: &[&str], out: &mut String) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let p = entry.path();
        if p.is_dir() {
            sources(&p, exts, out);
        } else if p.extension().is_some_and(|x| exts.iter().any(|e| x == *e)) {
            out.push_str(&read(&p));
        }
    }
}

#[test]
fn every_test_architecture_md_names_exists() {
    // An invariant names the test that checks it: a renamed or deleted test must not leave the
    // map pointing at nothing. A name is a code span of snake_case of 16 characters or more.
    let root = root();
    let text = read(&root.join("ARCHITECTURE.md"));
    let mut code = String::new();
    for dir in ["src", "tests"] {
        sources(&root.join(dir), &["rs", "py"], &mut code);
    }
    let named: Vec<&str> = text
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|n| {
            n.len() >= 16
                && n.starts_with(|c: char| c.is_ascii_lowercase())
                && n.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        })
        .collect();
    assert!(named.len() >= 12, "{} test names found", named.len());
    let missing: Vec<&&str> = named
        .iter()
        .filter(|n| !code.contains(&format!("fn {n}(")) && !code.contains(&format!("def {n}(")))
        .collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names tests that do not exist: {missing:?}"
    );
}
