//! The paper's method as pure functions and state machines: the consist (§3.1), the target
//! deceleration (eqn 1), the response, resistance and motion (eqns 2-5), the electric brake
//! capacity, the blending of one unit (eqns 6-9), the cylinder pressure (eqn 10), and the offline
//! simulator that steps them.
//!
//! **Architecture invariant: the model never does I/O.** It reads no clock, socket, file or
//! environment and knows nothing of the parameter file, the wire or tokio: time and inputs are
//! arguments. `tests/layers.rs` checks it.

pub mod adhesion;
pub mod blending;
pub mod consist;
pub mod curves;
pub mod cylinder;
pub mod dynamics;
pub mod error;
pub mod grip;
pub mod simulator;
pub mod trace;
pub mod traction;
pub mod unit;

use consist::Consist;
use curves::BrakeCurves;
use cylinder::Cylinder;
use dynamics::Resistance;
use traction::ElectricBrake;

/// The resolved, validated model the core runs on. Masses are per car, in kg, already dynamic.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub consist: Consist,
    pub mass_dyn_kg: Vec<f64>,
    pub total_mass_dyn_kg: f64,
    pub curves: BrakeCurves,
    pub tau_s: f64,
    pub t1_s: f64,
    pub t2_s: f64,
    pub resistance: Resistance,
    pub electric: ElectricBrake,
    pub cylinder: Cylinder,
    /// Wheel–rail adhesion and WSP; `None` (the default) is the paper's method, unlimited.
    pub adhesion: Option<adhesion::Adhesion>,
}
