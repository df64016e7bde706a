//! The values of `run`'s options that are more than a number: `--key-file` and `--session`
//! (what a run authenticates its frames with, `wire::secoc`), and `--miss-ticks`.

use super::InputError;
use anyhow::Result;
use emu_brake::node::keys::Keys;
use std::path::Path;

/// The keys of `--key-file` (the demo key without one).
pub fn keys(file: Option<&Path>) -> Result<Keys> {
    let Some(p) = file else {
        return Ok(Keys::demo());
    };
    let text = std::fs::read_to_string(p)
        .map_err(|e| InputError(format!("--key-file {}: {e}", p.display())))?;
    emu_brake::config::keys::parse(&text)
        .map_err(|e| InputError(format!("--key-file {}: {e}", p.display())).into())
}

/// `--session`: 1 to 16 hex digits.
pub fn session(s: Option<&str>) -> Result<Option<u64>> {
    let Some(s) = s else { return Ok(None) };
    if s.is_empty() || s.len() > 16 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(InputError(format!("--session `{s}`: expected 1 to 16 hex digits")).into());
    }
    Ok(u64::from_str_radix(s, 16).ok())
}

/// `P[:SEED]`: a share of ticks from 0 to 0.5, and a seed (default 1).
pub fn parse_miss_ticks(s: &str) -> Result<(f64, u64)> {
    let bad = || {
        InputError(format!(
            "--miss-ticks `{s}`: expected P[:SEED], P from 0 to 0.5, e.g. 0.2:42"
        ))
    };
    let (p, seed) = s.split_once(':').unwrap_or((s, "1"));
    let p: f64 = p.parse().map_err(|_| bad())?;
    let seed: u64 = seed.parse().map_err(|_| bad())?;
    if !(0.0..=0.5).contains(&p) {
        return Err(bad().into());
    }
    Ok((p, seed))
}
