//! `--key-file` and `--session`: what a run authenticates its frames with (`wire::secoc`).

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
