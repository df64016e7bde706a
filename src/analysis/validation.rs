//! The paper's Table 3: field tests of a 200 km/h-class 4M4T train (Zhu et al. 2017), against the
//! simulation of the `validation-4m4t` preset.

use crate::config::ConfigError;
use crate::config::params::Params;
use crate::model::curves::BrakeLevel;
use crate::model::simulator::{self, RunSpec};
use serde::Serialize;

/// (level, v0 km/h, measured stopping distance m).
pub const TABLE_3: [(BrakeLevel, f64, f64); 3] = [
    (BrakeLevel::Service(7), 200.3, 1526.8),
    (BrakeLevel::Service(7), 159.9, 953.0),
    (BrakeLevel::Service(6), 139.5, 827.4),
];

/// The paper's own simulated distances, for the side-by-side.
pub const PAPER_SIM_M: [f64; 3] = [1520.2, 946.6, 824.8];

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub level: BrakeLevel,
    pub v0_kmh: f64,
    pub test_m: f64,
    pub paper_sim_m: f64,
    pub sim_m: f64,
    pub error_pct: f64,
}

/// Runs each Table 3 condition on `params` (its level and v0 replaced by the test's).
pub fn table_3(params: &Params) -> Result<Vec<Row>, ConfigError> {
    let model = params.model()?;
    Ok(TABLE_3
        .iter()
        .zip(PAPER_SIM_M)
        .map(|(&(level, v0_kmh, test_m), paper_sim_m)| {
            let spec = RunSpec {
                level,
                v0_kmh,
                ..params.run.spec()
            };
            let sim_m = simulator::run(&model, spec, |_| {}).stop_distance_m;
            Row {
                level,
                v0_kmh,
                test_m,
                paper_sim_m,
                sim_m,
                error_pct: (sim_m - test_m) / test_m * 100.0,
            }
        })
        .collect())
}
