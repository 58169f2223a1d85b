//! `rps3 reproduce`, section 5: the same friction model on the textbook 3-RPS (`tsai-3rps`,
//! revolute axes tangent to the base circle, docs/model.md §10): its singularity check along
//! the trajectory, the parasitic motion, and the drive forces with and without friction under
//! both couplings. `(output directory, progress) => (markdown section, runs, check)`.

use super::out_dir::OutDir;
use super::variant_run::{metrics_table, VariantRun};
use crate::model::presets::preset;
use crate::model::Coupling;
use crate::statics::singularity::analyse_from;
use crate::{simulate, trajectory, Result};
use rayon::prelude::*;
use std::fmt::Write as _;

/// The preset this section runs.
pub const TSAI: &str = "tsai-3rps";

/// `rps3 check` over the textbook robot's trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct TsaiCheck {
    /// Samples analysed, and those flagged singular.
    pub samples: usize,
    /// Samples flagged singular (0 for a regular trajectory).
    pub singular: usize,
    /// Smallest and largest singularity margin (dimensionless, docs/model.md §4).
    pub margin: (f64, f64),
    /// Range of the constraint-wrench rank (3 for the tangent layout).
    pub constraint_rank: (usize, usize),
    /// Largest cond of J̃_q (angle columns / L_c).
    pub cond_max: f64,
    /// Largest |x|, |y| (m) and |yaw| (rad) of the parasitic motion.
    pub parasitic: [f64; 3],
}

/// `(output directory, progress) => (section 5 markdown, runs, check)`.
pub fn tsai_section(
    out: &OutDir,
    progress: &dyn Fn(&str),
) -> Result<(String, Vec<VariantRun>, TsaiCheck)> {
    let robot = preset(TSAI).expect("preset");
    let spec = robot.trajectory.as_ref().expect("trajectory");
    progress("checking tsai-3rps");
    let samples = trajectory::samples(spec);
    let (guess, _) = trajectory::parasitic_starts(&robot, &samples, robot.parasitic_guess());
    let reports: Vec<_> = samples
        .par_iter()
        .zip(guess.par_iter())
        .map(|(s, g)| analyse_from(&robot, &s.state, *g))
        .collect();
    let mut check = TsaiCheck {
        samples: reports.len(),
        singular: reports.iter().filter(|r| r.is_singular()).count(),
        margin: (f64::INFINITY, f64::NEG_INFINITY),
        constraint_rank: (usize::MAX, 0),
        cond_max: 0.0,
        parasitic: [0.0; 3],
    };
    for r in &reports {
        let m = r.margin();
        check.margin = (check.margin.0.min(m), check.margin.1.max(m));
        if let Some(c) = &r.constraint {
            check.constraint_rank = (
                check.constraint_rank.0.min(c.rank),
                check.constraint_rank.1.max(c.rank),
            );
        }
        if let Some(t) = &r.type_ii {
            check.cond_max = check.cond_max.max(t.cond);
        }
        if let Some(p) = &r.full {
            for (i, k) in [0, 1, 5].into_iter().enumerate() {
                check.parasitic[i] = check.parasitic[i].max(p[k].abs());
            }
        }
    }
    let g = &robot.geometry;
    let mut md = String::from("## 5. The same friction model on the textbook 3-RPS\n\n");
    let _ = write!(
        md,
        "`{TSAI}` is the 3-RPS of Lee & Shah and of Tsai's textbook: joints at 0°, 120°, 240° on circles of \
         {:.2} m (base) and {:.2} m (platform), **every revolute axis tangent to the base circle** (the paper's \
         robot has all three parallel to y). Its masses and inertias are plausible values we chose (documented \
         in `src/model/presets.rs`); the friction model and its numbers (μ_c = {}, f_v = {} N·s/m, r_R = {} m, \
         r_S = {} m) and the load are the paper's. It is driven in (z, roll, pitch) — z = 0.45 + 0.02 sin πt m, \
         roll = 0.08 sin πt, pitch = 0.10 cos πt rad over 2 s — and x, y, yaw are its parasitic motion, solved \
         at every sample (docs/model.md §10).\n\n",
        g.base_joints[0].norm(),
        g.platform_joints[0].norm(),
        robot.friction.prismatic.coulomb,
        robot.friction.prismatic.viscous,
        robot.friction.revolute_radius,
        robot.friction.spherical_radius,
    );
    let _ = write!(
        md,
        "**Check** (`rps3 check --config {TSAI}`): {} of {} samples singular; constraint-wrench rank {}–{} \
         (3: each leg's constraint force lies along its axis, and the three are independent); cond J̃_q ≤ {:.2} \
         (angle columns divided by L_c); singularity margin {:.3} – {:.3}. The parasitic motion reaches \
         |x| = {:.3} mm, |y| = {:.3} mm, |yaw| = {:.3}°.\n\n",
        check.singular,
        check.samples,
        check.constraint_rank.0,
        check.constraint_rank.1,
        check.cond_max,
        check.margin.0,
        check.margin.1,
        1e3 * check.parasitic[0],
        1e3 * check.parasitic[1],
        check.parasitic[2].to_degrees(),
    );
    let mut runs = Vec::new();
    for coupling in [Coupling::Coupled, Coupling::OnePass] {
        let mut r = robot.clone();
        r.friction.coupling = coupling;
        let dir = format!("{TSAI}-{}", coupling.as_str());
        progress(&format!("simulating {dir}"));
        let recs = simulate::run(&r, &|| {})?;
        let run_dir = out.child(&dir)?;
        let summary = super::outputs::write_run(&run_dir, &r, &recs)?;
        let _ = write!(
            md,
            "### {TSAI}, friction coupling `{}`\n\n{}\n{} samples, {} failed; energy audit worst {:.1e} of the \
             largest power term; Newton–Euler vs Lagrange worst {:.1e}; friction fixed point {:.1} iterations \
             on average, loop gain ≤ {:.3}.\n\n\
             ![drive forces with and without friction]({dir}/drive_forces.svg)\n\n\
             The run's files: [interactive report]({dir}/report.html), [timeseries.csv]({dir}/timeseries.csv), \
             [summary.json]({dir}/summary.json).\n\n",
            coupling.as_str(),
            metrics_table(&summary),
            summary.samples,
            summary.failed,
            summary.audit_worst_relative,
            summary.ne_vs_lagrange_worst,
            summary.friction_iterations_mean,
            summary.loop_gain_max,
        );
        runs.push(VariantRun {
            robot: TSAI.into(),
            coupling,
            dir,
            summary,
        });
    }
    md += "The textbook robot is regular along its whole trajectory, so — unlike the paper's case — its drive \
           forces with and without friction exist and are computed with the same checks (energy audit, \
           Newton–Euler against Lagrange).\n\n";
    Ok((md, runs, check))
}
