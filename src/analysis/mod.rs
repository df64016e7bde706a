//! What an engineer reads off runs: the paper's Table 3 validation, the EN 14531-1 mean-value
//! cross-check, sweeps over consists, levels, speeds and loads, Monte-Carlo studies and their rare
//! exceedances, the Fig. 4 plot, and the verdicts
//! of a scenario's expectations.

pub mod busview;
pub mod diff;
pub mod en14531;
pub mod exceedance;
pub mod mcplot;
pub mod montecarlo;
pub mod plot;
pub mod slideplot;
pub mod subset;
pub mod sweep;
pub mod validation;
pub mod verdict;
