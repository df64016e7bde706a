//! What every role is built from: the model, the tick, the receivers' timeouts and the keys.

use super::keys::Auth;
use super::role::Tick;
use crate::model::Model;
use std::sync::Arc;

/// The node's defaults, which `run` also offers as its options' defaults.
pub const DEFAULT_TIMEOUT_TICKS: u32 = 3;
/// Frames that may be lost in a row with the next one still acted on (AUTOSAR MaxDeltaCounter − 1).
pub const DEFAULT_MAX_LOST: u8 = 1;
/// Ticks from an EBCU's electric request to the feedback it blends with: request out at k,
/// TCU at k+1, feedback read at k+2.
pub const FEEDBACK_DELAY_TICKS: usize = 2;

/// What every role is built from.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    pub model: Arc<Model>,
    /// The tick, s.
    pub tick_s: f64,
    pub v0_kmh: f64,
    /// Ticks without a valid frame before a receiver declares its source lost.
    pub timeout_ticks: u32,
    /// Frames that may be lost in a row and the next one still acted on.
    pub max_lost: u8,
    /// The TCUs' first-order response time constant, s (0 = immediate).
    pub tcu_time_constant_s: f64,
    /// Ticks from an EBCU's electric request to the feedback it blends with.
    pub feedback_delay_ticks: usize,
    /// The keys, freshness and window every sender signs and every receiver verifies with.
    pub auth: Arc<Auth>,
    /// Who starts the nodes (`--nmt`).
    pub nmt: super::canopen::slave::Startup,
    /// The tick is SYNC's (`--tick-source sync`): the PDOs are synchronous ones.
    pub sync_pdos: bool,
}

impl NodeConfig {
    /// The tick, µs: node time is counted in whole ticks of it.
    pub fn tick_us(&self) -> u64 {
        ((self.tick_s * 1e6).round() as u64).max(1)
    }

    /// The first tick at or after node time `t_s` (times in files are converted once, here).
    pub fn tick_at(&self, t_s: f64) -> Tick {
        let t_us = crate::wire::us_of(t_s);
        Tick(t_us.div_ceil(self.tick_us()))
    }

    /// A cycle of `ms` (a DBC cycle time) in ticks, at least one.
    pub fn cycle_ticks(&self, ms: u32) -> u64 {
        (u64::from(ms) * 1000).div_ceil(self.tick_us()).max(1)
    }

    /// The ticks a role must look back over: its longest timeout (N cycles of the slowest
    /// message on the bus), one cycle more for a frame that arrives late in its cycle, and a
    /// little more.
    pub fn window(&self) -> usize {
        let slowest = crate::wire::MESSAGES
            .iter()
            .map(|m| m.cycle_ms)
            .max()
            .unwrap_or(0);
        ((u64::from(self.timeout_ticks) + 1) * self.cycle_ticks(slowest) + 4) as usize
    }

    /// The node's defaults around a model, a tick and a starting speed.
    pub fn new(model: Arc<Model>, tick_s: f64, v0_kmh: f64) -> Self {
        Self {
            model,
            tick_s,
            v0_kmh,
            timeout_ticks: DEFAULT_TIMEOUT_TICKS,
            max_lost: DEFAULT_MAX_LOST,
            tcu_time_constant_s: 0.0,
            feedback_delay_ticks: FEEDBACK_DELAY_TICKS,
            auth: Arc::new(Auth::default()),
            nmt: Default::default(),
            sync_pdos: false,
        }
    }
}
