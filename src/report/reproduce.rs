//! `rps3 reproduce`: the paper's case end to end (docs/model.md §8).
//!
//! 1. Evidence that the paper's example cannot be computed: at every sample of its trajectory
//!    (29) it is type-II singular (det J_q = 0 at θ = 90°, leg lines concurrent) with a
//!    non-zero moment of the required generalised force about the concurrency point, and
//!    constraint singular (the three constraint forces coplanar, rank 2; one uncontrolled
//!    twist ξ*; the 42-equation system has rank 41 and one self-stress). No forces are printed.
//! 2. The zero-input data inconsistency (docs/model.md §8).
//! 3. The documented regular variants under both load readings and both couplings, with the
//!    paper's 18.1 / 12.6 / 16.5 % beside the four metrics of docs/model.md §8, and their plots.
//! 4. The near-singular variant, to show jamming (no friction fixed point) being reported.

use super::summary::Summary;
use crate::dynamics::energy::{kinetic_energy, paper_kinetic_energy};
use crate::kinematics::{inverse_kinematics, Pose};
use crate::model::presets::preset;
use crate::model::{Coupling, Robot};
use crate::statics::singularity::analyse;
use crate::{simulate, trajectory, Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The paper's relative differences of the drive forces with and without friction, legs 1–3.
pub const PAPER_PERCENT: [f64; 3] = [18.1, 12.6, 16.5];

/// Singularity evidence over one preset's trajectory.
#[derive(Debug, Clone)]
pub struct SingularEvidence {
    /// Preset name.
    pub robot: String,
    /// Samples examined.
    pub samples: usize,
    /// Samples flagged singular.
    pub singular: usize,
    /// Smallest cond of the non-dimensional J̃_q over the samples (∞ when every one is exactly
    /// singular): the report's "cond ≥".
    pub cond_min: f64,
    /// Largest |det J̃_q| over the samples (dimensionless): the report's "|det| ≤".
    pub det_max: f64,
    /// Range of |G·ξ| (moment about the concurrency point), N·m.
    pub moment_range: (f64, f64),
    /// Range of the constraint-wrench rank.
    pub constraint_rank: (usize, usize),
    /// Range of the reaction-system rank.
    pub reaction_rank: (usize, usize),
    /// Range of |ξ* residual| (W per rad/s).
    pub xi_residual_range: (f64, f64),
    /// Full rendered report of the first sample.
    pub first_report: String,
}

fn gather_evidence(name: &str, stride: usize) -> Result<SingularEvidence> {
    let robot = preset(name).ok_or_else(|| Error::config(name, "", "unknown preset"))?;
    let samples = trajectory::samples(robot.trajectory.as_ref().expect("preset has a trajectory"));
    let mut e = SingularEvidence {
        robot: name.into(),
        samples: 0,
        singular: 0,
        cond_min: f64::INFINITY,
        det_max: 0.0,
        moment_range: (f64::INFINITY, 0.0),
        constraint_rank: (usize::MAX, 0),
        reaction_rank: (usize::MAX, 0),
        xi_residual_range: (f64::INFINITY, 0.0),
        first_report: String::new(),
    };
    for (i, s) in samples.iter().enumerate().step_by(stride.max(1)) {
        let r = analyse(&robot, &s.state);
        if i == 0 {
            e.first_report = r.render();
        }
        e.samples += 1;
        e.singular += r.is_singular() as usize;
        if let Some(t) = &r.type_ii {
            e.cond_min = e.cond_min.min(t.cond);
            e.det_max = e.det_max.max(t.det_nd.abs());
            let m = t.unbalanced.abs();
            e.moment_range = (e.moment_range.0.min(m), e.moment_range.1.max(m));
        }
        if let Some(c) = &r.constraint {
            e.constraint_rank = (
                e.constraint_rank.0.min(c.rank),
                e.constraint_rank.1.max(c.rank),
            );
        }
        if let Some(d) = &r.reaction_system {
            e.reaction_rank = (e.reaction_rank.0.min(d.rank), e.reaction_rank.1.max(d.rank));
        }
        if let Some(u) = &r.uncontrolled {
            let m = u.residual.abs();
            e.xi_residual_range = (e.xi_residual_range.0.min(m), e.xi_residual_range.1.max(m));
        }
    }
    Ok(e)
}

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

/// What `reproduce` produced.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// Evidence on the paper's case (both load readings).
    pub evidence: Vec<SingularEvidence>,
    /// The regular runs.
    pub runs: Vec<VariantRun>,
    /// The markdown report text (also written to `report.md`).
    pub markdown: String,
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

/// Zero-input inconsistency (docs/model.md §8): leg lengths and angles at x = 0, z = L1, θ = 90°.
fn zero_input_text(robot: &Robot) -> String {
    let pose = Pose::new(
        0.0,
        robot.geometry.zero_lengths[0],
        std::f64::consts::FRAC_PI_2,
    );
    let kin = inverse_kinematics(robot, &crate::State::at_rest(pose));
    let rho = kin.legs.map(|l| l.rho);
    let phi: Vec<String> = kin
        .legs
        .iter()
        .map(|l| format!("{:.2}°", l.phi.to_degrees()))
        .collect();
    format!(
        "At the zero-input pose (x = 0, z = L1 = {:.1} mm, θ = 90°) the stated side lengths give leg \
         lengths {:.2}, {:.2}, {:.2} mm and leg angles {}, against the paper's L = 505, 543.16, 543.16 mm \
         and φ2, φ3 = 109.82°, 70.18°. No reading of the side lengths that keeps the legs planar makes \
         them consistent; L_n only offsets q_n, so we keep the stated side lengths (docs/model.md §8).\n",
        1e3 * robot.geometry.zero_lengths[0],
        1e3 * rho[0],
        1e3 * rho[1],
        1e3 * rho[2],
        phi.join(", ")
    )
}

/// `out => report.md + one directory per regular run`. `progress(label)` is called at each stage.
pub fn reproduce(out: &Path, progress: &dyn Fn(&str)) -> Result<Reproduction> {
    let top = super::out_dir::OutDir::open(out)?;
    let mut md = String::new();
    md += "# Reproducing Zhang et al. 2018, \"Dynamic modeling of 3-RPS parallel robot considering joint friction\"\n\n";
    md += "The paper reports that friction changes the drive forces of legs 1, 2, 3 by **18.1 %, 12.6 %, 16.5 %** \
           over one period of its trajectory (29) (x = 5 sin 2πt mm, z = 505 + 10 cos 2πt mm, θ = 90°), \
           with μ_c = 0.12, f_v = 0.02 and the load [100 N, 100 N, 80, 80, 80 N·m]. \
           This report shows why those numbers cannot be computed from the paper's data, then what the \
           same model gives on documented regular variants of the robot.\n\n";
    md += "## 1. The paper's case is singular at every instant\n\n";
    progress("singularity evidence (paper's case)");
    let mut evidence = Vec::new();
    for name in ["zhang2018", "zhang2018-load-b"] {
        let e = gather_evidence(name, 10)?;
        let _ = write!(
            md,
            "**{}** ({} samples of the trajectory examined, {} flagged singular):\n\n\
             - *Type II (parallel) singularity*: cond of the non-dimensional J_q ≥ {:.2e}, |det| ≤ {:.2e}. \
             At θ = 90° the platform line is parallel to the base line and the three leg lines meet in one \
             point; drive forces exist only if the required generalised force (inertia, gravity, load) has \
             no moment about it. That moment is **{:.2} – {:.2} N·m** along the trajectory, so the drive \
             forces are unbounded.\n\
             - *Constraint singularity*: the rank of the three legs' constraint wrenches is {}–{} (not 3 as \
             the paper claims, eq. 3): the three y-forces through S1, S2, S3 are coplanar. The 42-equation \
             Newton–Euler system has rank {}–{} with one self-stress (y-forces (F, −F/2, −F/2) at S1, S2, \
             S3), so even the friction normals are indeterminate. The total wrench does work \
             {:.2} – {:.2} W per rad/s on the uncontrolled twist ξ*.\n\n",
            e.robot,
            e.samples,
            e.singular,
            e.cond_min,
            e.det_max,
            e.moment_range.0,
            e.moment_range.1,
            e.constraint_rank.0,
            e.constraint_rank.1,
            e.reaction_rank.0,
            e.reaction_rank.1,
            e.xi_residual_range.0,
            e.xi_residual_range.1,
        );
        evidence.push(e);
    }
    md += "The full report at t = 0 (`rps3 check --config zhang2018` prints it for every sample):\n\n```text\n";
    md += &evidence[0].first_report;
    md += "```\n\nNo drive forces are printed for the paper's case: any number would come from a singular solve.\n\n";
    let paper = preset("zhang2018").expect("preset");
    md += "## 2. Other inconsistencies of the paper's data\n\n";
    md += &zero_input_text(&paper);
    let st0 = trajectory::state_at(&paper, 0.25).expect("harmonic trajectory");
    let k0 = inverse_kinematics(&paper, &st0);
    let _ = write!(
        md,
        "\nThe paper's kinetic energy (eqs 8, 16, 17) adds m·d² to each inertia while also keeping ½ m v² \
         (double counting) and takes bases 2 and 3 about O1y1: at t = 0.25 s it gives T = {:.4} J where the \
         correct T is {:.4} J. We use the correct T (docs/model.md §5).\n\n",
        paper_kinetic_energy(&paper, &k0),
        kinetic_energy(&paper, &k0)
    );
    md += "## 3. The friction effect on regular variants\n\n";
    md += "`zhang2018-regular` is the paper's robot with two changes (docs/model.md §4): S1 dropped 0.2 m below the \
           platform plane (constraint rank 3) and θ held at 65° (away from the type-II singularity); \
           everything else, including the trajectory's x and z, μ_c, f_v and the load, is the paper's. \
           `-load-b` takes the other reading of the five load numbers, F = (100, 100, 0) N. \
           Metrics per leg over the samples t_i = i·T/(N−1), with Δ = τ − τ0 (docs/model.md §8): \
           peak = max|Δ|/max|τ0|, rms = √mean(Δ²)/√mean(τ0²), pointwise = |Δ|/|τ0| over the samples with \
           |τ0| ≥ 1 % of max|τ0| (the excluded count is shown). The paper does not define its metric.\n\n";
    let mut runs = Vec::new();
    for name in ["zhang2018-regular", "zhang2018-regular-load-b"] {
        for coupling in [Coupling::Coupled, Coupling::OnePass] {
            let mut robot = preset(name).expect("preset");
            robot.friction.coupling = coupling;
            let dir = format!("{name}-{}", coupling.as_str());
            progress(&format!("simulating {dir}"));
            let recs = simulate::run(&robot, &|| {})?;
            let run_dir = super::out_dir::OutDir::open(&out.join(&dir))?;
            let summary = super::outputs::write_run(&run_dir, &robot, &recs)?;
            let _ = write!(
                md,
                "### {name}, friction coupling `{}`\n\n{}\n{} samples, {} failed; energy audit worst {:.1e} of the largest \
                 power term; Newton–Euler vs Lagrange worst {:.1e}; friction fixed point {:.1} iterations \
                 on average, loop gain ≤ {:.3}; viscous share of the dissipation {:.1e}.\n\n\
                 ![drive forces]({dir}/drive_forces.svg)\n\n",
                coupling.as_str(),
                metrics_table(&summary),
                summary.samples,
                summary.failed,
                summary.audit_worst_relative,
                summary.ne_vs_lagrange_worst,
                summary.friction_iterations_mean,
                summary.loop_gain_max,
                summary.viscous_share
            );
            runs.push(VariantRun {
                robot: name.into(),
                coupling,
                dir,
                summary,
            });
        }
    }
    md += "## 4. Near a constraint singularity friction can jam\n\n";
    progress("simulating zhang2018-near-singular");
    let near = preset("zhang2018-near-singular").expect("preset");
    let recs = simulate::run(&near, &|| {})?;
    let s = Summary::new(&near, &recs);
    let _ = write!(
        md,
        "`zhang2018-near-singular` drops S1 by only 0.05 m (θ = 65°). With the paper's load, {} of {} samples \
         have no friction fixed point on the branch continued from μ = 0 (self-locking); the tool reports \
         them instead of returning a number. The largest loop gain among the solved samples is {:.2} (plain \
         substitution diverges above 1; the coupled solver uses Newton and continuation). First failures:\n\n",
        s.failed, s.samples, s.loop_gain_max
    );
    for f in s.failures.iter().take(3) {
        let _ = writeln!(md, "- {}", f.message);
    }
    md += "\n";
    top.write("report.md", md.as_bytes())?;
    Ok(Reproduction {
        evidence,
        runs,
        markdown: md,
    })
}
