//! emu-brake: the braking-process simulation of flexible-marshalling EMUs (Ma, Wu & Tian), as a
//! pure core that the offline simulator and the CAN node both call.
//!
//! **The core never does I/O**: it reads no clock, socket or file. Time and inputs are arguments.

pub mod blending;
pub mod bus;
pub mod clock;
pub mod consist;
pub mod curves;
pub mod cylinder;
pub mod dynamics;
pub mod en14531;
pub mod error;
pub mod node;
pub mod params;
pub mod plot;
pub mod presets;
pub mod protocol;
pub mod simulator;
pub mod sweep;
pub mod traction;
pub mod validation;
