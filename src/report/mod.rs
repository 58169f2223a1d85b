//! Reports: the friction-effect metrics, `timeseries.csv`, `summary.json`, `drive_forces.svg`
//! and the reproduction report of the paper's case.

pub mod identification;
pub mod metrics;
pub mod outputs;
pub mod plot;
pub mod reproduce;
pub mod summary;
pub mod timeseries;
