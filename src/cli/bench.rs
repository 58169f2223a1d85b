//! `rps3 bench [--config FILE] [--json]`: times the per-sample paths over the robot's
//! trajectory (default robot `zhang2018-regular`) with [`rps3::realtime::bench::run`].
//!
//! With `--json` it prints exactly one JSON object with exactly the keys `ideal_ns`,
//! `friction_ns`, `dense_ns`, `lagrange_ns` (median ns per sample), `fk_ns` (median ns per
//! all-modes forward kinematics call, general elimination), `batch_samples_per_s`,
//! `threads` (rayon batch over 10^6 samples on all cores), `batch_speedup` (vs one thread),
//! `control_period_ns` (median ns per controller period: reference, measurement, coupled
//! feedforward and PD, [`rps3::control::bench::period_ns`]) and `control_wall_s` (wall time of
//! a 2 s closed-loop run at 1 kHz on the default plant, robot without friction,
//! [`rps3::control::bench::run_wall_s`]; with `RPS3_BENCH_BUDGET_S=0`, 0.02 s scaled to 2 s),
//! `control_wall_friction_s` (the same run with the robot's friction on its configured plant,
//! default exact stiction, [`rps3::control::bench::run_wall_friction_s`]),
//! and the general structured path (any revolute axes) on the `tsai-3rps` preset:
//! `solve_general_ideal_ns`, `solve_general_ns` (coupled friction), `dense_general_ns` and
//! `fk_general_ns` ([`rps3::realtime::bench::GeneralBench`]); forward dynamics on the robot
//! ([`rps3::dynamics::forward_bench`]): `forward_step_ns` (one coupled acceleration
//! evaluation), `forward_affine_ns` (its affine build), `forward_1s_wall_s` (wall time of 1 s
//! of motion, exact stiction, rtol 1e-9; with `RPS3_BENCH_BUDGET_S=0`, 0.02 s scaled to 1 s)
//! and `forward_realtime_factor` (1 s / that wall time).
//! Without it, a table. Hidden knobs for fast tests (environment): `RPS3_BENCH_BATCH` (batch
//! samples, default 10^6) and `RPS3_BENCH_BUDGET_S` (time budget per path, default 2 s).

use rps3::dynamics::forward_bench::ForwardFigures;
use rps3::realtime::bench::{run as bench_run, BenchReport, BenchSettings};
use rps3::Result;

/// The controller's figures beside the per-sample paths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlFigures {
    /// Median ns per controller period (coupled feedforward + PD).
    pub period_ns: f64,
    /// Wall time of a 2 s closed-loop run at 1 kHz, frictionless robot, s.
    pub wall_s: f64,
    /// The same with the robot's friction on its configured plant, s.
    pub wall_friction_s: f64,
}

/// The robot timed when `--config` is not given.
pub const DEFAULT_ROBOT: &str = "zhang2018-regular";

/// Settings from the defaults and the hidden environment knobs. env => settings.
fn settings() -> BenchSettings {
    let mut st = BenchSettings::default();
    if let Some(n) = std::env::var("RPS3_BENCH_BATCH")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        st.batch_samples = n.max(1);
    }
    if let Some(b) = std::env::var("RPS3_BENCH_BUDGET_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|b| b.is_finite() && *b >= 0.0)
    {
        st.budget_s = b;
    }
    st
}

/// `report => JSON object` with exactly the keys of the module notes.
pub fn to_json(r: &BenchReport, c: &ControlFigures, f: &ForwardFigures) -> String {
    let v = serde_json::json!({
        "ideal_ns": r.ideal_ns,
        "friction_ns": r.friction_ns,
        "dense_ns": r.dense_ns,
        "lagrange_ns": r.lagrange_ns,
        "fk_ns": r.fk_ns,
        "batch_samples_per_s": r.batch_samples_per_s,
        "threads": r.threads,
        "batch_speedup": r.batch_speedup,
        "control_period_ns": c.period_ns,
        "control_wall_s": c.wall_s,
        "control_wall_friction_s": c.wall_friction_s,
        "solve_general_ideal_ns": r.general.ideal_ns,
        "solve_general_ns": r.general.friction_ns,
        "dense_general_ns": r.general.dense_ns,
        "fk_general_ns": r.general.fk_ns,
        "forward_step_ns": f.step_ns,
        "forward_affine_ns": f.affine_ns,
        "forward_1s_wall_s": f.wall_s,
        "forward_realtime_factor": f.realtime_factor,
    });
    format!("{v}\n")
}

/// `report => table` for people.
pub fn to_table(name: &str, r: &BenchReport, c: &ControlFigures, f: &ForwardFigures) -> String {
    let mut s = format!(
        "rps3 bench: robot `{name}`, {} trajectory samples per round, median per sample\n",
        r.samples
    );
    s += &format!("  {:<44} {:>12}\n", "path", "ns/sample");
    for (what, v) in [
        ("real-time, frictionless (ideal_ns)", r.ideal_ns),
        ("real-time, coupled friction (friction_ns)", r.friction_ns),
        ("real-time, coupled friction + 42 reactions", r.reactions_ns),
        ("dense 42x42 SVD, coupled (dense_ns)", r.dense_ns),
        ("Lagrange AD, frictionless (lagrange_ns)", r.lagrange_ns),
        ("forward kinematics, all modes (fk_ns, per call)", r.fk_ns),
    ] {
        s += &format!("  {what:<44} {v:>12.1}\n");
    }
    s += &format!(
        "  general path on `{}` (revolute axes tangent to the base circle):\n",
        rps3::realtime::bench::GENERAL_BENCH_ROBOT
    );
    for (what, v) in [
        (
            "real-time, frictionless (solve_general_ideal_ns)",
            r.general.ideal_ns,
        ),
        (
            "real-time, coupled friction (solve_general_ns)",
            r.general.friction_ns,
        ),
        (
            "dense 42x42 SVD, coupled (dense_general_ns)",
            r.general.dense_ns,
        ),
        (
            "forward kinematics, all modes (fk_general_ns)",
            r.general.fk_ns,
        ),
    ] {
        s += &format!("  {what:<44} {v:>12.1}\n");
    }
    s += &format!(
        "  batch: {} samples, {} threads: {:.3e} samples/s, speedup {:.2} vs 1 thread\n",
        r.batch_samples, r.threads, r.batch_samples_per_s, r.batch_speedup
    );
    s += &format!(
        "  real-time path: {} refused samples, {:.2} fixed-point iterations per sample\n",
        r.failed, r.mean_iterations
    );
    s += &format!(
        "  controller, coupled feedforward + PD (control_period_ns, per period) {:>10.1}\n",
        c.period_ns
    );
    s += &format!(
        "  closed loop, 2 s at 1 kHz on the plant, frictionless (control_wall_s): {:.4} s wall\n",
        c.wall_s
    );
    s += &format!(
        "  closed loop, 2 s at 1 kHz on the plant, with friction (control_wall_friction_s): {:.4} s wall\n",
        c.wall_friction_s
    );
    s += &format!(
        "  forward dynamics, one coupled evaluation (forward_step_ns)     {:>10.1}\n",
        f.step_ns
    );
    s += &format!(
        "  forward dynamics, affine build (forward_affine_ns)             {:>10.1}\n",
        f.affine_ns
    );
    s += &format!(
        "  forward dynamics, 1 s of motion, exact stiction, rtol 1e-9 (forward_1s_wall_s): {:.4} s wall, {:.1}x real time ({} steps, {} evaluations)\n",
        f.wall_s, f.realtime_factor, f.steps, f.evaluations
    );
    s
}

/// Runs `rps3 bench`: args => exit code 0 (config errors exit 3 through the caller).
pub fn run(args: &super::BenchArgs) -> Result<i32> {
    let spec = args.config.as_deref().unwrap_or(DEFAULT_ROBOT);
    let robot = rps3::model::config::load_robot(spec)?;
    let st = settings();
    let r = bench_run(&robot, &st)?;
    // A quick check (budget 0) runs 0.02 s of closed loop and scales it to 2 s.
    let wall_duration = if st.budget_s > 0.0 {
        rps3::control::bench::WALL_DURATION
    } else {
        0.02
    };
    let c = ControlFigures {
        period_ns: rps3::control::bench::period_ns(&robot, st.budget_s)?,
        wall_s: rps3::control::bench::run_wall_s(&robot, wall_duration)?,
        wall_friction_s: rps3::control::bench::run_wall_friction_s(&robot, wall_duration)?,
    };
    let f = rps3::dynamics::forward_bench::figures(&robot, st.budget_s)?;
    if args.json {
        super::print(&to_json(&r, &c, &f))?;
    } else {
        super::print(&to_table(&robot.name, &r, &c, &f))?;
    }
    Ok(0)
}
