//! Reports: the friction-effect metrics, `timeseries.csv`, `summary.json`, `drive_forces.svg`
//! and the reproduction report of the paper's case. The plots and the modules that write them
//! ([`plot`], [`outputs`], [`reproduce`]) need the default `cli` feature.

pub mod control_csv;
#[cfg(feature = "cli")]
pub mod control_plot;
#[cfg(feature = "cli")]
pub mod control_run;
pub mod control_summary;
pub mod excitation;
pub mod float_text;
// The CSV rows and summary of a forward run are library (the Python binding uses them); its
// `write` (with the plot) needs the `cli` feature.
pub mod forward_run;
#[cfg(feature = "cli")]
pub mod html;
// identification.json, identified.toml and the table are library (the Python binding returns
// them); the plot and `write` need the `cli` feature.
pub mod identification;
pub mod metrics;
pub mod out_dir;
#[cfg(feature = "cli")]
pub mod outputs;
#[cfg(feature = "cli")]
pub mod plot;
#[cfg(feature = "cli")]
pub mod reproduce;
#[cfg(feature = "cli")]
pub mod reproduce_tsai;
pub mod summary;
pub mod timeseries;
#[cfg(feature = "cli")]
pub mod variant_run;
