//! One run of `rps3 reproduce` (a preset under one coupling) and its friction-effect table
//! beside the paper's figures (docs/model.md §8): shared by the paper-family sections
//! ([`super::reproduce`]) and the textbook 3-RPS section ([`super::reproduce_tsai`]).

use super::summary::Summary;
use crate::model::Coupling;
use std::fmt::Write as _;

/// The paper's relative differences of the drive forces with and without friction, legs 1–3.
pub const PAPER_PERCENT: [f64; 3] = [18.1, 12.6, 16.5];

/// One regular run of the reproduction.
#[derive(Debug, Clone)]
pub struct VariantRun {
    /// Preset name.
    pub robot: String,
    /// Coupling.
    pub coupling: Coupling,
    /// Output sub-directory (relative to the report directory).
    pub dir: String,
    /// Its summary.
    pub summary: Summary,
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1} %", 100.0 * v)
    } else {
        "—".into()
    }
}

/// The metrics table of one run, legs as rows, paper beside.
pub fn metrics_table(s: &Summary) -> String {
    let mut t = String::from(
        "| leg | paper | peak Δ | rms Δ | mean pointwise Δ | max pointwise Δ | excluded | peak τ0 (N) | peak τ (N) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for n in 0..3 {
        if let Some(e) = s.friction_effect.get(n) {
            let _ = writeln!(
                t,
                "| {} | {:.1} % | {} | {} | {} | {} | {} | {:.1} | {:.1} |",
                n + 1,
                PAPER_PERCENT[n],
                pct(e.peak),
                pct(e.rms),
                pct(e.mean_pointwise),
                pct(e.max_pointwise),
                e.excluded,
                s.tau_ideal.peak[n],
                s.tau.peak[n]
            );
        }
    }
    t
}
