//! Errors of turning a parameter or scenario file into a runnable model.

use crate::model::error::{ConsistError, FieldError, LevelError};
use thiserror::Error;

/// Everything that can go wrong turning user input into a runnable model.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error(transparent)]
    Consist(#[from] ConsistError),
    #[error(transparent)]
    Field(#[from] FieldError),
    #[error("config is not valid TOML or has an unknown or mistyped key: {0}")]
    Toml(#[from] toml::de::Error),
    #[error("config is not valid JSON or has an unknown or mistyped key: {0}")]
    Json(String),
    #[error("unknown preset `{name}`; known presets: {known}")]
    UnknownPreset { name: String, known: String },
    #[error(transparent)]
    Level(#[from] LevelError),
    #[error(transparent)]
    WireFit(#[from] super::wirefit::WireFitError),
}
