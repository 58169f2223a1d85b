//! `summary.json` and the printed summary table: `records => Summary`.
//!
//! Peak and RMS of each drive force (with and without friction), the friction effect by the
//! four metrics of docs/model.md §8 ([`super::metrics`]), the worst energy-audit residual, the worst
//! Newton–Euler vs Lagrange difference, the friction iterations and loop gains, the viscous
//! share of the friction dissipation, and the failed samples.

use super::metrics::{friction_effect, peak_rms, FrictionEffect};
use crate::model::Robot;
use crate::simulate::{Record, Status};
use serde::Serialize;
use std::collections::BTreeMap;

/// Peak and RMS per leg, N.
#[derive(Debug, Clone, Serialize)]
pub struct PeakRms {
    /// max |τ_n| per leg, N.
    pub peak: [f64; 3],
    /// RMS of τ_n per leg, N.
    pub rms: [f64; 3],
}

/// One failed sample.
#[derive(Debug, Clone, Serialize)]
pub struct FailedSample {
    /// Time, s.
    pub t: f64,
    /// Status tag.
    pub status: String,
    /// Explanation (time, joint or leg, measure).
    pub message: String,
}

/// Everything `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Robot name.
    pub robot: String,
    /// Coupling used ("coupled" / "one-pass").
    pub coupling: String,
    /// Coulomb coefficient μ_c.
    pub coulomb: f64,
    /// Number of samples.
    pub samples: usize,
    /// Samples with status other than ok.
    pub failed: usize,
    /// Count per status tag.
    pub status_counts: BTreeMap<String, usize>,
    /// Frictionless drive forces over the samples with forces.
    pub tau_ideal: PeakRms,
    /// Drive forces with friction over the ok samples.
    pub tau: PeakRms,
    /// Friction effect per leg over the ok samples (docs/model.md §8).
    pub friction_effect: Vec<FrictionEffect>,
    /// Worst |audit residual|, W.
    pub audit_worst_residual_w: f64,
    /// Worst audit residual relative to the largest power term of its sample.
    pub audit_worst_relative: f64,
    /// Time of the worst relative audit residual, s.
    pub audit_worst_t: f64,
    /// Worst max_n |τ_NE − τ_Lagrange| / max|τ_NE|.
    pub ne_vs_lagrange_worst: f64,
    /// Mean friction fixed-point iterations per ok sample.
    pub friction_iterations_mean: f64,
    /// Max friction fixed-point iterations.
    pub friction_iterations_max: usize,
    /// Count of ok samples per fixed-point method.
    pub friction_methods: BTreeMap<String, usize>,
    /// Largest loop gain over the ok samples.
    pub loop_gain_max: f64,
    /// Viscous share of the friction energy dissipated over the run (∫P_viscous / ∫P_friction).
    pub viscous_share: f64,
    /// The failed samples (at most the first 50).
    pub failures: Vec<FailedSample>,
}

impl Summary {
    /// `(robot, records) => summary`.
    pub fn new(robot: &Robot, records: &[Record]) -> Self {
        let mut status_counts = BTreeMap::new();
        for r in records {
            *status_counts.entry(r.status.tag().to_string()).or_insert(0) += 1;
        }
        let ideal: Vec<_> = records.iter().filter_map(|r| r.tau_ideal()).collect();
        let ok: Vec<_> = records
            .iter()
            .filter_map(|r| Some((r.tau_ideal()?, r.tau()?)))
            .collect();
        let leg =
            |v: &[nalgebra::Vector3<f64>], n: usize| v.iter().map(|t| t[n]).collect::<Vec<_>>();
        let pr = |v: &[nalgebra::Vector3<f64>]| {
            let a: [(f64, f64); 3] = std::array::from_fn(|n| peak_rms(&leg(v, n)));
            PeakRms {
                peak: a.map(|x| x.0),
                rms: a.map(|x| x.1),
            }
        };
        let t0: Vec<_> = ok.iter().map(|p| p.0).collect();
        let t1: Vec<_> = ok.iter().map(|p| p.1).collect();
        let friction_effect = (0..3)
            .filter_map(|n| friction_effect(&leg(&t0, n), &leg(&t1, n)))
            .collect();
        let (mut aw, mut arel, mut at) = (0.0f64, 0.0f64, f64::NAN);
        let (mut pv, mut pf) = (0.0, 0.0);
        for r in records {
            if let Some(a) = &r.audit {
                aw = aw.max(a.residual.abs());
                if a.relative >= arel {
                    arel = a.relative;
                    at = r.t;
                }
                if r.status == Status::Ok {
                    pv += a.viscous;
                    pf += a.friction;
                }
            }
        }
        let nel = records
            .iter()
            .filter_map(|r| r.ne_vs_lagrange)
            .fold(0.0, f64::max);
        let fps: Vec<_> = records
            .iter()
            .filter_map(|r| {
                r.solution
                    .as_ref()?
                    .friction
                    .as_ref()
                    .ok()
                    .map(|f| f.fixed_point)
            })
            .collect();
        let mut friction_methods = BTreeMap::new();
        for f in &fps {
            *friction_methods
                .entry(f.method.as_str().to_string())
                .or_insert(0) += 1;
        }
        let failures = records
            .iter()
            .filter(|r| r.status != Status::Ok)
            .take(50)
            .map(|r| FailedSample {
                t: r.t,
                status: r.status.tag().into(),
                message: r
                    .failure_message(robot.friction.reference_coulomb())
                    .unwrap_or_default(),
            })
            .collect();
        Summary {
            robot: robot.name.clone(),
            coupling: robot.friction.coupling.as_str().into(),
            coulomb: robot.friction.reference_coulomb(),
            samples: records.len(),
            failed: records.iter().filter(|r| r.status != Status::Ok).count(),
            status_counts,
            tau_ideal: pr(&ideal),
            tau: pr(&t1),
            friction_effect,
            audit_worst_residual_w: aw,
            audit_worst_relative: arel,
            audit_worst_t: at,
            ne_vs_lagrange_worst: nel,
            friction_iterations_mean: if fps.is_empty() {
                0.0
            } else {
                fps.iter().map(|f| f.iterations as f64).sum::<f64>() / fps.len() as f64
            },
            friction_iterations_max: fps.iter().map(|f| f.iterations).max().unwrap_or(0),
            friction_methods,
            loop_gain_max: fps.iter().map(|f| f.loop_gain).fold(0.0, f64::max),
            viscous_share: if pf != 0.0 { pv / pf } else { 0.0 },
            failures,
        }
    }

    /// The summary as pretty JSON (NaN written as null).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// A readable table for the terminal.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let pct = |v: f64| {
            if v.is_finite() {
                format!("{:7.2} %", 100.0 * v)
            } else {
                "      —  ".into()
            }
        };
        s += &format!(
            "robot {}  coupling {}  μ_c = {}  samples {} ({} failed)\n",
            self.robot, self.coupling, self.coulomb, self.samples, self.failed
        );
        s += "leg | peak τ0 (N) | peak τ (N) | rms τ0 (N) | rms τ (N) |   peak Δ  |   rms Δ   | mean pw Δ | max pw Δ\n";
        s += "----|-------------|------------|------------|-----------|-----------|-----------|-----------|----------\n";
        for n in 0..3 {
            let e = self.friction_effect.get(n);
            s += &format!(
                " {}  | {:11.2} | {:10.2} | {:10.2} | {:9.2} | {} | {} | {} | {}\n",
                n + 1,
                self.tau_ideal.peak[n],
                self.tau.peak[n],
                self.tau_ideal.rms[n],
                self.tau.rms[n],
                pct(e.map_or(f64::NAN, |e| e.peak)),
                pct(e.map_or(f64::NAN, |e| e.rms)),
                pct(e.map_or(f64::NAN, |e| e.mean_pointwise)),
                pct(e.map_or(f64::NAN, |e| e.max_pointwise)),
            );
        }
        s += &format!(
            "energy audit: worst residual {:.2e} W ({:.2e} of the largest power term, t = {:.3} s); \
             Newton–Euler vs Lagrange: {:.2e}\n",
            self.audit_worst_residual_w, self.audit_worst_relative, self.audit_worst_t, self.ne_vs_lagrange_worst
        );
        s += &format!(
            "friction fixed point: {:.1} iterations on average (max {}), loop gain ≤ {:.3}; viscous share of dissipation {:.2e}\n",
            self.friction_iterations_mean, self.friction_iterations_max, self.loop_gain_max, self.viscous_share
        );
        s
    }
}
