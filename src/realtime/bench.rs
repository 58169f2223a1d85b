//! Timing harness behind `rps3 bench`: `(robot, settings) => median ns per sample`
//! of four per-sample paths over the robot's trajectory, and a rayon batch throughput.
//!
//! `ideal_ns` times `Options { friction: false, reactions: false }`, `friction_ns` the
//! controller's call `Options::default()` (coupled friction, reactions off), `reactions_ns`
//! friction plus all 42 reactions. [`GeneralBench`] times the general structured path (any
//! revolute axes) on the `tsai-3rps` preset, whatever robot the rest times. A general robot
//! given to [`run`] is timed on its own paths (general real-time, dense and Lagrange), each
//! sample's parasitic solve started from the previous sample's solution (as a controller
//! continues it with [`Solver::solve_from`]).
//!
//! Method: the trajectory's samples (t_i, X_i, Ẋ_i, Ẍ_i) are evaluated in one pass per round;
//! a round's time divided by the sample count is one per-sample figure; the reported value is
//! the median over rounds (at least [`BenchSettings::min_rounds`], more until the time budget of
//! that path is used). Results go through `std::hint::black_box`. The batch solves
//! `batch_samples` states (the trajectory repeated) on a one-thread pool and on all cores,
//! interleaved, best of [`BATCH_RUNS`] runs each; `batch_speedup` is the ratio of the two throughputs.

use super::batch::{solve_batch, BatchOutput};

/// Timed runs of each side (one thread, all cores) of the batch measurement; the best counts.
pub const BATCH_RUNS: usize = 4;
use super::common::{Options, Output};
use super::solver::Solver;
use crate::dynamics::lagrange::drive_forces;
use crate::dynamics::lagrange_general::drive_forces_general;
use crate::dynamics::solve::{solve_sample, solve_sample_general};
use crate::friction::FrictionLoads;
use crate::kinematics::State;
use crate::model::Robot;
use crate::{Error, Result};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// How long and how much to measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchSettings {
    /// Minimum number of timed rounds per path.
    pub min_rounds: usize,
    /// Time budget per path, s (rounds continue until it is spent, after `min_rounds`).
    pub budget_s: f64,
    /// Number of samples of the batch run (10^6 by default).
    pub batch_samples: usize,
}

impl Default for BenchSettings {
    /// 5 rounds minimum, 2 s per path, 10^6 batch samples.
    fn default() -> Self {
        BenchSettings {
            min_rounds: 5,
            budget_s: 2.0,
            batch_samples: 1_000_000,
        }
    }
}

/// The measured figures (the keys of `rps3 bench --json` and a few extra).
#[derive(Debug, Clone, PartialEq)]
pub struct BenchReport {
    /// Real-time path, frictionless (τ_ideal only): median ns per sample.
    pub ideal_ns: f64,
    /// Real-time path, friction with the configured coupling, reactions off (the controller's
    /// call): median ns per sample.
    pub friction_ns: f64,
    /// Real-time path, friction with the configured coupling and all 42 reactions (both sets):
    /// median ns per sample (table only, not a JSON key).
    pub reactions_ns: f64,
    /// Dense reference path (42 × 42 SVD, coupled friction): median ns per sample.
    pub dense_ns: f64,
    /// Lagrange automatic-differentiation path, frictionless: median ns per sample.
    pub lagrange_ns: f64,
    /// Forward kinematics, every real assembly mode by the general elimination
    /// ([`crate::kinematics::forward::general::solve`]) at the leg lengths of every 10th
    /// trajectory sample: median ns per call.
    pub fk_ns: f64,
    /// Batch throughput on all cores, samples per second.
    pub batch_samples_per_s: f64,
    /// Rayon threads of the batch.
    pub threads: usize,
    /// Throughput on all cores over throughput on one thread (same run).
    pub batch_speedup: f64,
    /// Trajectory samples per round.
    pub samples: usize,
    /// Batch size.
    pub batch_samples: usize,
    /// Samples the real-time path refused (singular, jamming) in one pass.
    pub failed: usize,
    /// Mean fixed-point iterations per sample on the real-time path.
    pub mean_iterations: f64,
    /// The general structured path ([`super::general`], any revolute axes), always on the
    /// [`GENERAL_BENCH_ROBOT`] preset's trajectory whatever robot the rest times.
    pub general: GeneralBench,
}

/// The robot the general-path figures are measured on: the textbook 3-RPS, revolute axes
/// tangent to the base circle, task (z, roll, pitch).
pub const GENERAL_BENCH_ROBOT: &str = "tsai-3rps";

/// Median ns of the general path on [`GENERAL_BENCH_ROBOT`] (each sample continued from the
/// previous one's parasitic coordinates, as `simulate` and a controller call it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GeneralBench {
    /// Frictionless (`solve_general_ideal_ns`), ns per sample.
    pub ideal_ns: f64,
    /// Coupled friction, reactions off (`solve_general_ns`), ns per sample.
    pub friction_ns: f64,
    /// Dense 42 × 42 reference path of the same robot, coupled (`dense_general_ns`).
    pub dense_ns: f64,
    /// Forward kinematics, every real assembly mode (`fk_general_ns`), ns per call.
    pub fk_ns: f64,
}

/// Median of a non-empty list (the mean of the two middle values for even length).
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// `(pass, samples, settings) => median ns per sample` of `pass` (one call = one pass).
fn time_pass<F: FnMut()>(mut pass: F, samples: usize, st: &BenchSettings) -> f64 {
    pass(); // warm-up
    let budget = Duration::from_secs_f64(st.budget_s.max(0.0));
    let start = Instant::now();
    let mut per = Vec::new();
    while per.len() < st.min_rounds.max(1) || (start.elapsed() < budget && per.len() < 10_000) {
        let t0 = Instant::now();
        pass();
        per.push(t0.elapsed().as_nanos() as f64 / samples as f64);
    }
    median(&mut per)
}

/// `(robot, settings) => report`. Errors: the robot has no trajectory or none of its samples.
pub fn run(robot: &Robot, st: &BenchSettings) -> Result<BenchReport> {
    let spec = robot.trajectory.as_ref().ok_or_else(|| {
        Error::config(
            &robot.name,
            "trajectory",
            "`rps3 bench` needs a trajectory to time",
        )
    })?;
    let smp = crate::trajectory::samples(spec);
    let states: Vec<State> = smp.iter().map(|s| s.state).collect();
    let guess = previous_starts(robot, &smp);
    let task = robot.task_coordinates();
    if states.is_empty() {
        return Err(Error::config(
            &robot.name,
            "trajectory.samples",
            "no samples to time",
        ));
    }
    let ns = states.len();
    let ideal = Solver::with_options(
        robot,
        Options {
            friction: false,
            reactions: false,
        },
    );
    let fric = Solver::new(robot);
    let full = Solver::with_options(
        robot,
        Options {
            friction: true,
            reactions: true,
        },
    );
    let mut out = Output::default();
    let mut failed = 0;
    let mut iters = 0usize;
    for (s, g) in states.iter().zip(&guess) {
        match fric.solve_from(s, *g, &mut out) {
            Ok(()) => iters += out.iterations,
            Err(_) => failed += 1,
        }
    }
    // One timed pass of a solver over every state, each call warm-started from its guess.
    let mut pass = |solver: &Solver| {
        time_pass(
            || {
                for (s, g) in states.iter().zip(&guess) {
                    let _ = black_box(solver.solve_from(black_box(s), *g, &mut out));
                }
                black_box(&out);
            },
            ns,
            st,
        )
    };
    let ideal_ns = pass(&ideal);
    let friction_ns = pass(&fric);
    let reactions_ns = pass(&full);
    let dense_ns = time_pass(
        || {
            for (s, g) in states.iter().zip(&guess) {
                if robot.is_paper_family() {
                    let _ = black_box(solve_sample(robot, black_box(s)));
                } else {
                    let _ = black_box(solve_sample_general(robot, task, black_box(s), *g));
                }
            }
        },
        ns,
        st,
    );
    let zero = FrictionLoads::zero();
    let lagrange_ns = time_pass(
        || {
            for (s, g) in states.iter().zip(&guess) {
                if robot.is_paper_family() {
                    let _ = black_box(drive_forces(robot, black_box(s), &zero));
                } else {
                    let _ = black_box(drive_forces_general(robot, task, black_box(s), *g, &zero));
                }
            }
        },
        ns,
        st,
    );
    // Forward kinematics, all modes, at the leg lengths of every 10th sample.
    let legs = crate::kinematics::forward::general::LegData::from_robot(robot);
    let rhos: Vec<[f64; 3]> = states
        .iter()
        .zip(&guess)
        .step_by(10)
        .filter_map(|(s, g)| leg_lengths(robot, s, *g))
        .collect();
    let fk_ns = time_pass(
        || {
            for r in &rhos {
                let _ = black_box(crate::kinematics::forward::general::solve(
                    &legs,
                    black_box(r),
                ));
            }
        },
        rhos.len().max(1),
        st,
    );
    let general = run_general(st)?;
    // Batch: the trajectory repeated up to batch_samples states.
    let nb = st.batch_samples.max(1);
    let batch: Vec<State> = (0..nb).map(|i| states[i % ns]).collect();
    let mut bout = vec![BatchOutput::default(); nb];
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| Error::Infeasible(format!("cannot build a one-thread pool: {e}")))?;
    let threads = rayon::current_num_threads();
    let run = |pool: Option<&rayon::ThreadPool>, out: &mut [BatchOutput]| {
        let t0 = Instant::now();
        match pool {
            Some(p) => p.install(|| black_box(solve_batch(&fric, &batch, out))),
            None => black_box(solve_batch(&fric, &batch, out)),
        };
        t0.elapsed().as_secs_f64()
    };
    // One-thread and all-core runs interleaved, best of BATCH_RUNS each, so that a burst of
    // noise from the host (2 vCPUs under KVM here) hits both sides alike.
    let (mut t1, mut tn) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..BATCH_RUNS {
        t1 = t1.min(run(Some(&one), &mut bout));
        tn = tn.min(run(None, &mut bout));
    }
    Ok(BenchReport {
        ideal_ns,
        friction_ns,
        reactions_ns,
        dense_ns,
        lagrange_ns,
        fk_ns,
        batch_samples_per_s: nb as f64 / tn,
        threads,
        batch_speedup: t1 / tn,
        samples: ns,
        batch_samples: nb,
        failed,
        mean_iterations: iters as f64 / (ns - failed).max(1) as f64,
        general,
    })
}

/// `(robot, samples) => the start of each sample's parasitic solve` as a controller continues
/// it: the previous sample's solution (the configured guess for the first), so that the timed
/// solve takes its Newton steps (zeros for the paper's family).
fn previous_starts(robot: &Robot, smp: &[crate::trajectory::Sample]) -> Vec<[f64; 3]> {
    let start = robot.parasitic_guess();
    let (sol, _) = crate::trajectory::parasitic_starts(robot, smp, start);
    std::iter::once(start)
        .chain(sol.iter().copied())
        .take(sol.len())
        .collect()
}

/// `(robot, X, guess) => ρ_1..3` (m) by the robot's inverse kinematics (closed form for the
/// paper's family, general otherwise); `None` where the parasitic solve fails.
fn leg_lengths(robot: &Robot, s: &State, guess: [f64; 3]) -> Option<[f64; 3]> {
    if robot.is_paper_family() {
        return Some(
            crate::kinematics::inverse_kinematics(robot, s)
                .legs
                .map(|l| l.rho),
        );
    }
    crate::kinematics::inverse_kinematics_general(robot, robot.task_coordinates(), s, guess)
        .ok()
        .map(|(k, _)| k.legs.map(|l| l.rho))
}

/// `settings => GeneralBench` on [`GENERAL_BENCH_ROBOT`]: the general path frictionless and
/// with coupled friction, the dense path, and the all-modes forward kinematics at every 10th
/// sample.
pub fn run_general(st: &BenchSettings) -> Result<GeneralBench> {
    let robot = crate::model::presets::preset(GENERAL_BENCH_ROBOT)
        .ok_or_else(|| Error::Infeasible(format!("no preset {GENERAL_BENCH_ROBOT}")))?;
    let spec = robot.trajectory.as_ref().expect("preset trajectory");
    let smp = crate::trajectory::samples(spec);
    let guess = previous_starts(&robot, &smp);
    let task = robot.task_coordinates();
    let ns = smp.len();
    let ideal = Solver::with_options(
        &robot,
        Options {
            friction: false,
            reactions: false,
        },
    );
    let fric = Solver::new(&robot);
    let mut out = Output::default();
    let mut pass = |sv: &Solver| {
        for (s, g) in smp.iter().zip(&guess) {
            let _ = black_box(sv.solve_from(black_box(&s.state), *g, &mut out));
        }
    };
    let ideal_ns = time_pass(|| pass(&ideal), ns, st);
    let friction_ns = time_pass(|| pass(&fric), ns, st);
    let dense_ns = time_pass(
        || {
            for (s, g) in smp.iter().zip(&guess).step_by(10) {
                let _ = black_box(solve_sample_general(&robot, task, black_box(&s.state), *g));
            }
        },
        ns.div_ceil(10),
        st,
    );
    let legs = crate::kinematics::forward::general::LegData::from_robot(&robot);
    let rhos: Vec<[f64; 3]> = smp
        .iter()
        .zip(&guess)
        .step_by(10)
        .filter_map(|(s, g)| leg_lengths(&robot, &s.state, *g))
        .collect();
    let fk_ns = time_pass(
        || {
            for r in &rhos {
                let _ = black_box(crate::kinematics::forward::general::solve(
                    &legs,
                    black_box(r),
                ));
            }
        },
        rhos.len().max(1),
        st,
    );
    Ok(GeneralBench {
        ideal_ns,
        friction_ns,
        dense_ns,
        fk_ns,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn tiny_run_gives_positive_figures() {
        let mut robot = crate::model::presets::preset("zhang2018-regular").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 11;
        let st = BenchSettings {
            min_rounds: 1,
            budget_s: 0.0,
            batch_samples: 100,
        };
        let r = run(&robot, &st).unwrap();
        for v in [
            r.ideal_ns,
            r.friction_ns,
            r.reactions_ns,
            r.dense_ns,
            r.lagrange_ns,
            r.fk_ns,
            r.batch_samples_per_s,
            r.general.ideal_ns,
            r.general.friction_ns,
            r.general.dense_ns,
            r.general.fk_ns,
        ] {
            assert!(v > 0.0 && v.is_finite());
        }
        assert_eq!((r.samples, r.batch_samples, r.failed), (11, 100, 0));
        robot.trajectory = None;
        assert!(run(&robot, &st).is_err());
    }
}
