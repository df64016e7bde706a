//! The key file (`--key-file`): the senders' AES-128 keys, as a rig's key management hands
//! them out.
//!
//! ```toml
//! # Every sender not named below gets AES-CMAC(master, "emu-brake key " + its name).
//! master = "000102030405060708090a0b0c0d0e0f"
//! [keys]
//! CCU = "00112233445566778899aabbccddeeff"
//! EBCU01 = "…"
//! ```
//!
//! A file with neither a master nor a key is refused: it would sign with nothing.

use crate::node::keys::Keys;
use crate::wire::secoc::Key;
use serde::Deserialize;
use std::collections::BTreeMap;
use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum KeyFileError {
    /// A file that is not TOML, or a key that is unknown: the key, its line, what TOML said.
    #[error("{}line {line}: {message}", field.as_ref().map(|f| format!("`{f}`, ")).unwrap_or_default())]
    Toml {
        field: Option<String>,
        line: usize,
        message: String,
    },
    #[error("{field} = {value:?}: expected 32 hex digits (an AES-128 key)")]
    Key { field: String, value: String },
    #[error(
        "[keys].{name}: no such sender; expected CCU, Vehicle, DriverDesk, EBCU01-EBCU16 or TCU01-TCU32"
    )]
    Sender { name: String },
    #[error("neither `master` nor a [keys] entry: expected at least one key")]
    Empty,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    master: Option<String>,
    #[serde(default)]
    keys: BTreeMap<String, String>,
}

fn key(field: &str, hex: &str) -> Result<Key, KeyFileError> {
    let bad = || KeyFileError::Key {
        field: field.into(),
        value: if hex.len() > 40 {
            format!("{}…", hex.chars().take(40).collect::<String>())
        } else {
            hex.into()
        },
    };
    if hex.len() != 32 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let mut k = [0u8; 16];
    for (i, b) in k.iter_mut().enumerate() {
        *b = hex
            .get(2 * i..2 * i + 2)
            .and_then(|h| u8::from_str_radix(h, 16).ok())
            .ok_or_else(bad)?;
    }
    Ok(Key(k))
}

/// Whether `name` is a sender of the node (a key file's `[keys]` entry).
fn sender(name: &str) -> bool {
    let numbered = |prefix: &str, max: u32| {
        name.strip_prefix(prefix)
            .filter(|n| n.len() == 2)
            .and_then(|n| n.parse::<u32>().ok())
            .is_some_and(|n| (1..=max).contains(&n))
    };
    matches!(name, "CCU" | "Vehicle" | "DriverDesk") || numbered("EBCU", 16) || numbered("TCU", 32)
}

/// The keys of a key file's text.
pub fn parse(text: &str) -> Result<Keys, KeyFileError> {
    let f: File = toml::from_str(text).map_err(|e| match super::ConfigError::toml(text, &e) {
        super::ConfigError::Toml {
            field,
            line,
            message,
        } => KeyFileError::Toml {
            field,
            line,
            message,
        },
        other => KeyFileError::Toml {
            field: None,
            line: 1,
            message: other.to_string(),
        },
    })?;
    let master = f.master.as_deref().map(|h| key("master", h)).transpose()?;
    let mut named = Vec::new();
    for (name, hex) in &f.keys {
        if !sender(name) {
            return Err(KeyFileError::Sender { name: name.clone() });
        }
        named.push((name.clone(), key(&format!("[keys].{name}"), hex)?));
    }
    if master.is_none() && named.is_empty() {
        return Err(KeyFileError::Empty);
    }
    Ok(Keys::new(master, named))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_file_names_what_is_wrong() {
        let ok = parse("master = \"000102030405060708090a0b0c0d0e0f\"\n[keys]\nCCU = \"00112233445566778899aabbccddeeff\"\n").unwrap();
        assert!(!ok.demo);
        assert_eq!(ok.key_of("CCU").0[1], 0x11);
        assert_eq!(
            parse("master = \"0011\""),
            Err(KeyFileError::Key {
                field: "master".into(),
                value: "0011".into()
            })
        );
        assert_eq!(
            parse("[keys]\nTCU33 = \"00112233445566778899aabbccddeeff\""),
            Err(KeyFileError::Sender {
                name: "TCU33".into()
            })
        );
        assert_eq!(parse(""), Err(KeyFileError::Empty));
        let e = parse("mastr = 1").unwrap_err();
        assert!(matches!(e, KeyFileError::Toml { line: 1, .. }), "{e}");
        assert!(
            e.to_string().starts_with("`mastr`, line 1: unknown field"),
            "{e}"
        );
    }
}
