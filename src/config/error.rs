//! Errors of turning a parameter or scenario file into a runnable model.

use crate::model::error::{ConsistError, FieldError, LevelError};
use thiserror::Error;

impl ConfigError {
    /// A TOML error of `text`, with the key it is about (from its span).
    pub fn toml(text: &str, e: &toml::de::Error) -> Self {
        let at = e.span().map_or(0, |s| s.start).min(text.len());
        let before = text.get(..at).unwrap_or("");
        let line = before.matches('\n').count() + 1;
        ConfigError::Toml {
            field: key_at(text, line),
            line,
            message: e.message().trim().to_string(),
        }
    }
}

/// The key on line `line` (1-based) of a TOML text, with its table: `[mass] motor_t`, or
/// `step[1] level` in the second `[[step]]`.
fn key_at(text: &str, line: usize) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let here = lines.get(line.checked_sub(1)?)?.trim();
    let key = here.split('=').next()?.trim();
    let key = (!key.is_empty() && !key.starts_with('[') && here.contains('=')).then_some(key);
    let mut table = None;
    for (i, l) in lines.iter().enumerate().take(line).rev() {
        let l = l.trim();
        if let Some(name) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let n = lines
                .iter()
                .take(i)
                .filter(|x| x.trim().starts_with(&format!("[[{name}]]")))
                .count();
            table = Some(format!("{name}[{n}]"));
            break;
        }
        if let Some(name) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = Some(format!("[{name}]"));
            break;
        }
    }
    match (table, key) {
        (Some(t), Some(k)) => Some(format!("{t} {k}")),
        (None, Some(k)) => Some(k.to_string()),
        (Some(t), None) => Some(t),
        (None, None) => None,
    }
}

/// Everything that can go wrong turning user input into a runnable model.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error(transparent)]
    Consist(#[from] ConsistError),
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A TOML file that does not parse, or a key that is unknown or of the wrong type: the
    /// key as the file spells it (`[mass] motor_t`, `step[2] level`), its line, and what TOML
    /// said.
    #[error("{}line {line}: {message}", field.as_ref().map(|f| format!("`{f}`, ")).unwrap_or_default())]
    Toml {
        field: Option<String>,
        line: usize,
        message: String,
    },
    #[error("config is not valid JSON or has an unknown or mistyped key: {0}")]
    Json(#[from] serde_json::Error),
    #[error("unknown preset `{name}`; known presets: {known}")]
    UnknownPreset { name: String, known: String },
    #[error(transparent)]
    Level(#[from] LevelError),
    #[error(transparent)]
    WireFit(#[from] super::wirefit::WireFitError),
}
