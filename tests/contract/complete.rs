//! The table is complete: every option that takes a value, in every command's `--help`, has a
//! row (a number, a reader, a writer, or an option checked elsewhere, named with where).

use super::emu;
use super::table::*;
use std::path::Path;

/// Every option that takes a value, in every command's `--help`, and whether the table has it.
fn options_of(command: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = command.iter().map(|s| s.to_string()).collect();
    args.push("--help".into());
    let o = emu(&args, Path::new("."));
    o.stdout
        .lines()
        .filter_map(|l| {
            let w = l.split_whitespace().find(|w| w.starts_with("--"))?;
            l.contains(&format!("{w} <")).then(|| w.to_string())
        })
        .collect()
}

#[test]
fn every_option_of_every_command_has_a_row() {
    let commands: &[&[&str]] = &[
        &["simulate"],
        &["config"],
        &["validate"],
        &["decode"],
        &["diff"],
        &["monitor"],
        &["busload"],
        &["run"],
        &["demo"],
        &["scenario"],
        &["plot"],
        &["sweep"],
        &["montecarlo"],
        &["montecarlo", "merge"],
        &["montecarlo", "rare"],
        &["montecarlo", "rare-merge"],
        &["sweep", "merge"],
        &["eds"],
        &["threats"],
    ];
    let mut missing = Vec::new();
    for c in commands {
        let name = c.join(" ");
        for opt in options_of(c) {
            let uses = |args: &[&str]| args.first() == c.first() && args.contains(&opt.as_str());
            let covered = NUMBERS.iter().any(|(_, a)| uses(a))
                || READERS.iter().chain(TEXT_READERS).any(|r| uses(r.args))
                || WRITERS.iter().any(|w| uses(w.args))
                || OTHER_OPTIONS
                    .iter()
                    .any(|(k, o, _)| (*k == "*" || *k == name) && *o == opt)
                || (name == "montecarlo merge"
                    && WRITERS
                        .iter()
                        .any(|w| w.args.contains(&opt.as_str()) && w.args[0] == "montecarlo"));
            if !covered {
                missing.push(format!("{name} {opt}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "options without a row in tests/contract/table.rs: {missing:?}"
    );
}
