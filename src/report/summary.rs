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
        let mut b = SummaryBuilder::new(robot);
        for r in records {
            b.push(r);
        }
        b.finish()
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

/// A [`Summary`] built one record at a time (a streamed run): everything is accumulated on the
/// fly except the drive forces (τ_ideal and τ per sample, 48 bytes each), which the
/// friction-effect metrics need twice (their pointwise threshold is 1 % of max|τ0|).
#[derive(Debug, Clone)]
pub struct SummaryBuilder {
    robot: String,
    coupling: String,
    coulomb: f64,
    samples: usize,
    failed: usize,
    status_counts: BTreeMap<String, usize>,
    ideal: Vec<nalgebra::Vector3<f64>>,
    ok: Vec<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>)>,
    aw: f64,
    arel: f64,
    at: f64,
    pv: f64,
    pf: f64,
    nel: f64,
    iter_sum: f64,
    iter_n: usize,
    iter_max: usize,
    friction_methods: BTreeMap<String, usize>,
    loop_gain_max: f64,
    failures: Vec<FailedSample>,
    /// The first sample whose status is `singular` (for the CLI's hint).
    pub first_singular: Option<crate::kinematics::State>,
}

impl SummaryBuilder {
    /// An empty summary of `robot`'s run.
    pub fn new(robot: &Robot) -> Self {
        SummaryBuilder {
            robot: robot.name.clone(),
            coupling: robot.friction.coupling.as_str().into(),
            coulomb: robot.friction.reference_coulomb(),
            samples: 0,
            failed: 0,
            status_counts: BTreeMap::new(),
            ideal: Vec::new(),
            ok: Vec::new(),
            aw: 0.0,
            arel: 0.0,
            at: f64::NAN,
            pv: 0.0,
            pf: 0.0,
            nel: 0.0,
            iter_sum: 0.0,
            iter_n: 0,
            iter_max: 0,
            friction_methods: BTreeMap::new(),
            loop_gain_max: 0.0,
            failures: Vec::new(),
            first_singular: None,
        }
    }

    /// Add one record (in sample order).
    pub fn push(&mut self, r: &Record) {
        self.samples += 1;
        *self
            .status_counts
            .entry(r.status.tag().to_string())
            .or_insert(0) += 1;
        if let Some(ti) = r.tau_ideal() {
            self.ideal.push(ti);
            if let Some(t) = r.tau() {
                self.ok.push((ti, t));
            }
        }
        if let Some(a) = &r.audit {
            self.aw = self.aw.max(a.residual.abs());
            if a.relative >= self.arel {
                self.arel = a.relative;
                self.at = r.t;
            }
            if r.status == Status::Ok {
                self.pv += a.viscous;
                self.pf += a.friction;
            }
        }
        if let Some(d) = r.ne_vs_lagrange {
            self.nel = self.nel.max(d);
        }
        if let Some(f) = r
            .solution
            .as_ref()
            .and_then(|s| s.friction.as_ref().ok())
            .map(|f| f.fixed_point)
        {
            *self
                .friction_methods
                .entry(f.method.as_str().to_string())
                .or_insert(0) += 1;
            self.iter_sum += f.iterations as f64;
            self.iter_n += 1;
            self.iter_max = self.iter_max.max(f.iterations);
            self.loop_gain_max = self.loop_gain_max.max(f.loop_gain);
        }
        if r.status != Status::Ok {
            self.failed += 1;
            if r.status.tag() == "singular" && self.first_singular.is_none() {
                self.first_singular = Some(r.state);
            }
            if self.failures.len() < 50 {
                self.failures.push(FailedSample {
                    t: r.t,
                    status: r.status.tag().into(),
                    message: r.failure_message(self.coulomb).unwrap_or_default(),
                });
            }
        }
    }

    /// The summary.
    pub fn finish(self) -> Summary {
        let leg =
            |v: &[nalgebra::Vector3<f64>], n: usize| v.iter().map(|t| t[n]).collect::<Vec<_>>();
        let pr = |v: &[nalgebra::Vector3<f64>]| {
            let a: [(f64, f64); 3] = std::array::from_fn(|n| peak_rms(&leg(v, n)));
            PeakRms {
                peak: a.map(|x| x.0),
                rms: a.map(|x| x.1),
            }
        };
        let t0: Vec<_> = self.ok.iter().map(|p| p.0).collect();
        let t1: Vec<_> = self.ok.iter().map(|p| p.1).collect();
        let friction_effect = (0..3)
            .filter_map(|n| friction_effect(&leg(&t0, n), &leg(&t1, n)))
            .collect();
        Summary {
            robot: self.robot,
            coupling: self.coupling,
            coulomb: self.coulomb,
            samples: self.samples,
            failed: self.failed,
            status_counts: self.status_counts,
            tau_ideal: pr(&self.ideal),
            tau: pr(&t1),
            friction_effect,
            audit_worst_residual_w: self.aw,
            audit_worst_relative: self.arel,
            audit_worst_t: self.at,
            ne_vs_lagrange_worst: self.nel,
            friction_iterations_mean: if self.iter_n == 0 {
                0.0
            } else {
                self.iter_sum / self.iter_n as f64
            },
            friction_iterations_max: self.iter_max,
            friction_methods: self.friction_methods,
            loop_gain_max: self.loop_gain_max,
            viscous_share: if self.pf != 0.0 {
                self.pv / self.pf
            } else {
                0.0
            },
            failures: self.failures,
        }
    }
}
