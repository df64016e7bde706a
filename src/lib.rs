//! emu-brake: the braking-process simulation of flexible-marshalling EMUs (Ma, Wu & Tian), as a
//! pure core that the offline simulator and the CAN node both call.
//!
//! The layers, from the inside out (ARCHITECTURE.md has the map):
//! - [`model`]: eqns 1-10 and the offline simulator — pure;
//! - [`wire`]: the DBC's messages, the codec, E2E and logs — pure;
//! - [`node`]: the roles as state machines over the wire — pure;
//! - [`harness`]: the test bench's instruments (a man in the middle, babblers, lateness) — pure;
//! - [`config`]: the parameter and scenario files, resolved into the model;
//! - [`analysis`]: validation, EN 14531, sweeps and plots;
//! - [`shell`]: buses, clocks and the tokio tasks.
//!
//! **The core (model, wire, node) never does I/O**: it reads no clock, socket or file. Time and
//! inputs are arguments.

pub mod analysis;
pub mod config;
pub mod harness;
pub mod model;
pub mod node;
pub mod shell;
pub mod wire;
