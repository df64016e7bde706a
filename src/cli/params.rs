//! Where a command's parameters come from: a preset, a file, and the overrides of the command
//! line, validated like the file.

use super::InputError;
use anyhow::{Context, Result};
use clap::Args;
use emu_brake::config::{ConfigError, Params, presets};
use emu_brake::model::consist::Consist;
use emu_brake::model::curves::BrakeLevel;
use std::path::{Path, PathBuf};

/// Where the parameters come from, and what a run may override.
#[derive(Args, Clone)]
pub struct ParamArgs {
    /// A built-in parameter set (see `emu-brake presets`). Default: paper-tm-mmt.
    #[arg(long, conflicts_with = "config")]
    pub preset: Option<String>,
    /// A TOML parameter file (see docs/parameters.md), or the JSON of `config --json`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the consist, e.g. `TM+MMT` or `[0,1]+[1,1,0]`.
    #[arg(long)]
    pub consist: Option<String>,
    /// Override the brake level: REL, 1N…7N, EB.
    #[arg(long)]
    pub level: Option<String>,
    /// Override the initial speed, km/h.
    #[arg(long, allow_negative_numbers = true)]
    pub v0: Option<f64>,
    /// Override the step, s.
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Override the time limit, s.
    #[arg(long, allow_negative_numbers = true)]
    pub t_max: Option<f64>,
}

/// The largest parameter or scenario file read, bytes: a parameter file is a few kB; this stops
/// `--config /dev/zero` from reading until the kernel kills the process.
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// A text file of at most [`MAX_FILE_BYTES`], or an error naming it and what was wrong.
pub fn read_bounded(path: &Path, what: &str) -> Result<String> {
    read_at_most(path, what, MAX_FILE_BYTES, "a text file of parameters")
}

/// A text file of at most `limit` bytes (`expected`: what such a file is), or an error naming it.
pub fn read_at_most(path: &Path, what: &str, limit: u64, expected: &str) -> Result<String> {
    use std::io::Read;
    let f = std::fs::File::open(path)
        .map_err(|e| InputError(format!("cannot read {what} `{}`: {e}", path.display())))?;
    let mut text = String::new();
    f.take(limit + 1)
        .read_to_string(&mut text)
        .map_err(|e| InputError(format!("cannot read {what} `{}`: {e}", path.display())))?;
    if text.len() as u64 > limit {
        return Err(InputError(format!(
            "{what} `{}` is larger than {} MiB: expected {expected}",
            path.display(),
            limit >> 20
        ))
        .into());
    }
    Ok(text)
}

impl ParamArgs {
    /// The first parameter option given, if any (for a command that would ignore them).
    pub fn given(&self) -> Option<&'static str> {
        [
            (self.preset.is_some(), "--preset"),
            (self.config.is_some(), "--config"),
            (self.consist.is_some(), "--consist"),
            (self.level.is_some(), "--level"),
            (self.v0.is_some(), "--v0"),
            (self.dt.is_some(), "--dt"),
            (self.t_max.is_some(), "--t-max"),
        ]
        .into_iter()
        .find_map(|(on, name)| on.then_some(name))
    }
}

pub fn read_params_file(path: &Path) -> Result<Params> {
    let text = read_bounded(path, "config file")?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let p = if json {
        Params::from_json(&text)
    } else {
        Params::from_toml(&text)
    };
    p.with_context(|| format!("in config file `{}`", path.display()))
}

pub fn base_params(preset: Option<&str>, config: Option<&Path>, default: &str) -> Result<Params> {
    match (preset, config) {
        (_, Some(path)) => read_params_file(path),
        (Some(name), None) => Ok(presets::load(name)?),
        (None, None) => Ok(presets::load(default)?),
    }
}

/// The label a run is reported under.
pub fn source_name(a: &ParamArgs, default: &str) -> String {
    match (&a.preset, &a.config) {
        (_, Some(p)) => p.display().to_string(),
        (Some(n), None) => n.clone(),
        (None, None) => default.to_string(),
    }
}

pub fn resolve(a: &ParamArgs) -> Result<Params> {
    let mut p = base_params(a.preset.as_deref(), a.config.as_deref(), "paper-tm-mmt")?;
    if let Some(c) = &a.consist {
        p.consist = Consist::parse(c).map_err(ConfigError::from)?;
    }
    if let Some(l) = &a.level {
        p.run.level = BrakeLevel::parse(l).map_err(ConfigError::from)?;
    }
    if let Some(v) = a.v0 {
        p.run.v0_kmh = v;
    }
    if let Some(dt) = a.dt {
        p.run.dt_s = dt;
    }
    if let Some(t) = a.t_max {
        p.run.t_max_s = t;
    }
    // Overrides are validated like the file; one that is wrong is named by its option too.
    p.validate().map_err(|mut e| {
        let flag = [
            ("run.v0_kmh", "--v0", a.v0.is_some()),
            ("run.dt_s", "--dt", a.dt.is_some()),
            ("run.t_max_s", "--t-max", a.t_max.is_some()),
        ]
        .into_iter()
        .find(|(field, _, given)| *given && e.field == *field);
        if let Some((field, flag, _)) = flag {
            e.field = format!("{flag} ({field})");
        }
        ConfigError::from(e)
    })?;
    Ok(p)
}
