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
//! 5. The same friction model on the textbook 3-RPS (`tsai-3rps`, revolute axes tangent to the
//!    base circle): check diagnostics, drive forces with and without friction
//!    ([`super::reproduce_tsai`]).

use super::plot::{
    self,
    paper_chart::{paper_chart_figure, BarSeries},
    singular_pose::{singular_pose_figure, PoseSketch},
};
use super::summary::Summary;
use super::variant_run::{metrics_table, VariantRun, PAPER_PERCENT};
use crate::dynamics::energy::{kinetic_energy, paper_kinetic_energy};
use crate::kinematics::{inverse_kinematics, Pose};
use crate::model::presets::preset;
use crate::model::{Coupling, Robot};
use crate::statics::singularity::analyse;
use crate::{simulate, trajectory, Error, Result};
use plotters::style::RGBColor;
use std::fmt::Write as _;
use std::path::Path;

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

/// What `reproduce` produced.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// Evidence on the paper's case (both load readings).
    pub evidence: Vec<SingularEvidence>,
    /// The regular runs.
    pub runs: Vec<VariantRun>,
    /// The textbook 3-RPS (`tsai-3rps`, section 5): its runs (coupled, one-pass) and check.
    pub tsai: Vec<VariantRun>,
    /// `tsai-3rps`'s singularity check along its trajectory.
    pub tsai_check: super::reproduce_tsai::TsaiCheck,
    /// The markdown report text (also written to `report.md`).
    pub markdown: String,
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

/// The paper's pose and the regular variant's at t = 0, xz projection (singular_pose.svg).
fn singular_pose_svg(paper: &Robot) -> Result<String> {
    let regular = preset("zhang2018-regular").expect("preset");
    let sketch = |robot: &Robot, title: &str| -> Result<PoseSketch> {
        let st = trajectory::state_at(robot, 0.0)
            .ok_or_else(|| Error::config(&robot.name, "trajectory", "no state at t = 0"))?;
        Ok(PoseSketch::new(
            title,
            robot,
            &inverse_kinematics(robot, &st),
        ))
    };
    singular_pose_figure(&[
        sketch(paper, "paper, θ = 90°: singular")?,
        sketch(&regular, "regular variant, θ = 65°")?,
    ])
    .map_err(|e| Error::output("singular_pose.svg", e))
}

/// The paper's 18.1 / 12.6 / 16.5 % beside our rms and peak metrics of the coupled runs under
/// both load readings (paper_vs_ours.svg).
fn paper_chart_svg(runs: &[VariantRun]) -> Result<String> {
    let mut series = vec![BarSeries {
        label: "paper (metric not defined)".into(),
        color: plot::PAPER,
        values: PAPER_PERCENT,
        legend_row: 0,
    }];
    let shades = [
        (plot::WITH_FRICTION, RGBColor(140, 180, 225)),
        (RGBColor(0, 120, 120), RGBColor(130, 200, 195)),
    ];
    for (row, (run, (dark, light))) in runs
        .iter()
        .filter(|r| r.coupling == Coupling::Coupled)
        .zip(shades)
        .enumerate()
    {
        let fe = &run.summary.friction_effect;
        let get = |f: &dyn Fn(usize) -> f64| {
            std::array::from_fn(|n| if n < fe.len() { f(n) } else { f64::NAN })
        };
        let short = run.robot.trim_start_matches("zhang2018-");
        series.push(BarSeries {
            label: format!("{short}: rms"),
            color: dark,
            values: get(&|n| 100.0 * fe[n].rms),
            legend_row: row + 1,
        });
        series.push(BarSeries {
            label: format!("{short}: peak"),
            color: light,
            values: get(&|n| 100.0 * fe[n].peak),
            legend_row: row + 1,
        });
    }
    paper_chart_figure("Friction's effect on the drive force, per leg", &series)
        .map_err(|e| Error::output("paper_vs_ours.svg", e))
}

/// The words the report uses, explained before the symbols appear.
const TERMS: &str = "## Terms used\n\n\
- **Drive force** τ_n: the force the actuator of leg n exerts along the leg, positive when it pushes \
  the rod out of its cylinder; τ0_n is the same without friction, and Δτ_n = τ_n − τ0_n is the part \
  friction adds.\n\
- **Parallel (type-II) singularity, cond J̃_q**: J_q maps the platform's velocity to the three \
  leg-extension rates. J̃_q is that matrix made dimensionless (rotations measured as L_c·θ̇, with L_c \
  the platform's radius). Its condition number cond J̃_q, the largest over the smallest singular \
  value, says how much the drives amplify a small change of the load; it is infinite when the \
  platform can move a little with all three legs held at fixed length. There the drive forces exist \
  only for loads that happen to do no work on that motion, and are unbounded otherwise.\n\
- **Constraint singularity, ξ***: besides its drive, each RPS leg resists one force through its ball \
  joint, parallel to its revolute axis. With the three drives locked the platform should not move at \
  all; ξ* (\"xi-star\") is the one motion (twist) it can still make when those three constraint forces \
  are not independent. If gravity, inertia and the load do work on ξ*, nothing in the legs can \
  balance them.\n\
- **Self-stress**: a set of forces the legs can exert on each other with no drive force and no load — \
  here y-forces (F, −F/2, −F/2) at the three ball joints. Where one exists, equilibrium does not fix \
  the joint reactions, so the normal forces that set the Coulomb friction are undetermined too.\n\
- **Metrics** (the paper does not define its own): per leg over the samples of one period, \
  peak = max|Δτ| / max|τ0|, rms = √mean(Δτ²) / √mean(τ0²), and the pointwise ratio |Δτ|/|τ0| \
  averaged (mean) or maximised (max) over the samples where |τ0| is at least 1 % of its peak.\n\n";

/// "In short": the argument in four sentences with this run's numbers.
fn in_short_text(evidence: &[SingularEvidence], runs: &[VariantRun]) -> String {
    let mut t = String::from("## In short\n\n");
    if let Some(e) = evidence.first() {
        let _ = writeln!(
            t,
            "1. **The paper's numbers cannot be computed from its data.** Its robot and trajectory sit on \
             a parallel singularity at every instant (the three leg lines meet in one point; the load has \
             a moment of {:.1}–{:.1} N·m about it that no drive force can balance) and on a constraint \
             singularity (one uncontrolled motion ξ*, one self-stress). Any drive force printed for \
             that case would come from a singular solve.",
            e.moment_range.0, e.moment_range.1
        );
    }
    if let Some(r) = runs.first() {
        let fe = &r.summary.friction_effect;
        if fe.len() == 3 {
            let _ = write!(
                t,
                "2. **On the nearest regular robot the same model gives an effect of the paper's order for legs 1 \
                 and 2**: {:.1} % and {:.1} % rms ({:.1} % and {:.1} % peak) against the paper's 18.1 % and \
                 12.6 %, in `{}` with coupled friction.\n\
                 3. **Leg 3's share is {:.1} times leg 1's ({:.1} % rms) because its frictionless drive \
                 force is small**, not because its friction is large (section 3).\n\
                 4. Friction matters for this robot (one tenth to one third of the drive force), and the \
                 coupled solution (normals and friction solved together) gives up to {:.0} % more than the \
                 paper's one-pass procedure in the peak; near a constraint singularity friction can lock \
                 the mechanism, which the tool reports instead of returning a number.\n\n",
                100.0 * fe[0].rms,
                100.0 * fe[1].rms,
                100.0 * fe[0].peak,
                100.0 * fe[1].peak,
                r.robot,
                fe[2].rms / fe[0].rms,
                100.0 * fe[2].rms,
                coupled_gain_percent(runs),
            );
        }
    }
    t
}

/// Largest relative increase of the peak metric, coupled over one-pass, for one robot, %.
fn coupled_gain_percent(runs: &[VariantRun]) -> f64 {
    let mut g: f64 = 0.0;
    for c in runs.iter().filter(|r| r.coupling == Coupling::Coupled) {
        if let Some(o) = runs
            .iter()
            .find(|r| r.robot == c.robot && r.coupling == Coupling::OnePass)
        {
            for (a, b) in c
                .summary
                .friction_effect
                .iter()
                .zip(&o.summary.friction_effect)
            {
                if b.peak > 0.0 {
                    g = g.max(100.0 * (a.peak / b.peak - 1.0));
                }
            }
        }
    }
    g
}

/// Why our legs differ from the paper's, from the coupled runs' own numbers: the absolute
/// friction share Δτ is comparable in the three legs while leg 3's τ0 is several times smaller.
fn why_leg3_text(runs: &[VariantRun]) -> String {
    let mut t = String::from(
        "### Why our figures differ from the paper's, and why leg 3's share is higher\n\n",
    );
    t += "The regular variant is not the paper's robot: to leave both singularities the ball joint S1 was \
          lowered by 0.2 m and the platform is held at θ = 65° instead of 90°. At 90° legs 2 and 3 are \
          geometric mirror images of each other; tilted to 65°, the platform puts most of the load on legs 1 and 2, \
          so no leg-by-leg agreement with the paper is to be expected. What the percentages mean is seen by \
          splitting them into their numerator and denominator (rms over the period, coupled friction):\n\n\
          | run | leg | rms τ0 (N) | rms Δτ (N) | rms Δτ / rms τ0 |\n|---|---|---|---|---|\n";
    for r in runs.iter().filter(|r| r.coupling == Coupling::Coupled) {
        for (n, e) in r.summary.friction_effect.iter().enumerate() {
            let tau0 = r.summary.tau_ideal.rms[n];
            let _ = writeln!(
                t,
                "| {} | {} | {:.1} | {:.1} | {:.1} % |",
                r.robot,
                n + 1,
                tau0,
                e.rms * tau0,
                100.0 * e.rms
            );
        }
    }
    if let Some(r) = runs.iter().find(|r| r.coupling == Coupling::Coupled) {
        let s = &r.summary;
        if s.friction_effect.len() == 3 {
            let d: Vec<f64> = (0..3)
                .map(|n| s.friction_effect[n].rms * s.tau_ideal.rms[n])
                .collect();
            let _ = write!(
                t,
                "\nIn `{}` the friction adds {:.0}, {:.0} and {:.0} N (rms) to legs 1, 2, 3 — the same order in \
                 every leg, because friction acts in all nine joints and the drives share its effect through \
                 the mechanism (J_q⁻ᵀ), not leg by leg — while leg 3's frictionless force is {:.1} times \
                 smaller than leg 1's ({:.0} N against {:.0} N). The same few tens of newtons are therefore a \
                 {:.1}× larger fraction of leg 3's force than of leg 1's. The paper's 16.5 % for leg 3 \
                 belongs to the symmetric robot, where legs 2 and 3 mirror each other; ours is not symmetric.\n\n",
                r.robot,
                d[0],
                d[1],
                d[2],
                s.tau_ideal.rms[0] / s.tau_ideal.rms[2],
                s.tau_ideal.rms[2],
                s.tau_ideal.rms[0],
                s.friction_effect[2].rms / s.friction_effect[0].rms,
            );
        }
    }
    t
}

/// The conclusion, with the numbers of this run.
fn conclusion_text(evidence: &[SingularEvidence], runs: &[VariantRun], near: &Summary) -> String {
    let mut t = String::from("## Conclusion\n\n");
    let singular = evidence.iter().all(|e| e.singular == e.samples);
    let legs12 = runs
        .iter()
        .filter(|r| r.coupling == Coupling::Coupled)
        .flat_map(|r| r.summary.friction_effect.iter().take(2))
        .map(|e| 100.0 * e.rms)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let _ = writeln!(
        t,
        "{} The paper's model — Lagrange dynamics with Coulomb and viscous friction in all nine joints, the \
         normal forces taken from the Newton–Euler reactions — is sound and is what this tool computes; its \
         example is not: at θ = 90° it is singular at every instant, so its drive forces are not \
         determined by its data. On documented regular variants the model gives friction shares of {:.0}–{:.0} % \
         (rms, coupled) for legs 1 and 2, in line with the paper's order of magnitude, and a larger share for \
         the lightly loaded leg 3; the energy audit closes to {:.0e} of the largest power term and Newton–Euler agrees \
         with Lagrange to {:.0e}. Two lessons carry over to any 3-RPS design: check the singularities of the \
         pose and of the constraint before trusting drive forces, and solve the friction and the normal \
         forces together — near a constraint singularity ({} of {} samples of `zhang2018-near-singular`) \
         there is no consistent friction state at all.",
        if singular {
            "The paper's 18.1 / 12.6 / 16.5 % cannot be reproduced, and should not be cited as a property of its robot."
        } else {
            "Some samples of the paper's case were regular; see section 1."
        },
        legs12.0,
        legs12.1,
        runs.iter()
            .map(|r| r.summary.audit_worst_relative)
            .fold(0.0, f64::max),
        runs.iter()
            .map(|r| r.summary.ne_vs_lagrange_worst)
            .fold(0.0, f64::max),
        near.failed,
        near.samples
    );
    t
}

/// `out => report.md + one directory per regular run`. `progress(label)` is called at each stage.
pub fn reproduce(out: &Path, progress: &dyn Fn(&str)) -> Result<Reproduction> {
    reproduce_into(&super::out_dir::OutDir::open(out)?, progress)
}

/// [`reproduce`] into an opened output directory (its rasterizer, if any, renders every figure
/// of every run as PNG too).
pub fn reproduce_into(
    top: &super::out_dir::OutDir,
    progress: &dyn Fn(&str),
) -> Result<Reproduction> {
    let out = top.path();
    let mut md = String::new();
    md += "# Reproducing Zhang et al. 2018, \"Dynamic modeling of 3-RPS parallel robot considering joint friction\"\n\n";
    md += "The paper reports that friction changes the drive forces of legs 1, 2, 3 by **18.1 %, 12.6 %, 16.5 %** \
           over one period of its trajectory (29) (x = 5 sin 2πt mm, z = 505 + 10 cos 2πt mm, θ = 90°), \
           with μ_c = 0.12, f_v = 0.02 and the load [100 N, 100 N, 80, 80, 80 N·m]. \
           This report shows why those numbers cannot be computed from the paper's data, then what the \
           same model gives on documented regular variants of the robot.\n\n";
    let intro_len = md.len();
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
    let pose_svg = singular_pose_svg(&paper)?;
    top.write("singular_pose.svg", pose_svg.as_bytes())?;
    md +=
        "![The paper's pose at t = 0 in the xz projection: the three leg lines meet in one point \
           (type-II singular); the regular variant's do not](singular_pose.svg)\n\n";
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
            let run_dir = top.child(&dir)?;
            let summary = super::outputs::write_run(&run_dir, &robot, &recs)?;
            let _ = write!(
                md,
                "### {name}, friction coupling `{}`\n\n{}\n{} samples, {} failed; energy audit worst {:.1e} of the largest \
                 power term; Newton–Euler vs Lagrange worst {:.1e}; friction fixed point {:.1} iterations \
                 on average, loop gain ≤ {:.3}; viscous share of the dissipation {:.1e}.\n\n\
                 ![drive forces]({dir}/drive_forces.svg)\n\n\
                 The run's files: [interactive report]({dir}/report.html) (3D view, plots, diagnostics), \
                 [timeseries.csv]({dir}/timeseries.csv), [summary.json]({dir}/summary.json).\n\n",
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
    let chart = paper_chart_svg(&runs)?;
    top.write("paper_vs_ours.svg", chart.as_bytes())?;
    md += "![The paper's relative drive-force differences beside ours](paper_vs_ours.svg)\n\n";
    md += &why_leg3_text(&runs);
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
    let (tsai_md, tsai, tsai_check) = super::reproduce_tsai::tsai_section(top, progress)?;
    md += &tsai_md;
    md += &conclusion_text(&evidence, &runs, &s);
    md.insert_str(intro_len, &(in_short_text(&evidence, &runs) + TERMS));
    top.write("report.md", md.as_bytes())?;
    let page =
        super::html::markdown_page::markdown_page("Reproducing Zhang et al. 2018 — rps3", &md, out);
    top.write("report.html", page.as_bytes())?;
    Ok(Reproduction {
        evidence,
        runs,
        tsai,
        tsai_check,
        markdown: md,
    })
}
