//! What an engineer writes: the parameter file (TOML or the JSON of `config --json`), the presets
//! compiled in, and the scenario file. Everything is validated here, once, and resolved into the
//! core's [`Model`](crate::model::Model) and [`Scenario`](crate::node::scenario::Scenario).
//!
//! **Architecture invariant: the schema is not the model.** The core does not import this
//! module; it takes the resolved values.

mod adhesion;
pub mod error;
pub mod expect;
pub mod grammar;
pub mod keys;
mod montecarlo;
pub mod params;
pub mod presets;
mod resolve;
pub mod run;
pub mod scenario;
mod validate;
pub mod wirefit;

pub use error::ConfigError;
pub use params::Params;
