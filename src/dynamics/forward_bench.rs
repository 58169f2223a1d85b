//! Timing of forward dynamics for `rps3 bench` (docs/interface.md):
//!
//! - `forward_step_ns`: the median cost of one coupled acceleration evaluation
//!   ([`super::forward_run::evaluate_into`], in place as the integrator runs it: kinematics,
//!   the affine build of
//!   [`super::forward_affine::Affine`], the friction modes and the coupled solve of
//!   [`super::forward::solve`]) at the robot's trajectory states, under the drive forces the
//!   inverse model (real-time solver, coupled friction) gives there, exact stiction with the
//!   joints sliding as the trajectory's velocities say, continued from the previous state's
//!   parasitic coordinates and normals (as the integrator does);
//! - `forward_affine_ns`: the affine build alone, at the same states;
//! - `forward_1s_wall_s`: the wall time of 1 s of motion under the inverse drive with exact
//!   stiction at rtol 1e-9, atol 1e-12 ([`wall_s`]: the integration itself, without the
//!   output rows of `rps3 forward`), and its real-time factor 1 s / wall.
//!
//! Data flow: `(robot with a harmonic trajectory, time budget) => figures`.

use super::forward_affine::Affine;
use super::forward_drive::{Drive, InverseDrive};
use super::forward_run::{evaluate, evaluate_into, Settings, Simulator, Y};
use crate::friction::coupled::NormalVector;
use crate::friction::stiction::{initial_states, JointState};
use crate::integrate::Tolerances;
use crate::kinematics::State;
use crate::model::forward::Stiction;
use crate::model::Robot;
use crate::realtime::{Output, Solver};
use crate::{Error, Result};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

/// Simulated time of the wall-time run, s.
pub const WALL_DURATION: f64 = 1.0;

/// Largest number of trajectory states per timing round.
pub const MAX_STATES: usize = 201;

/// The forward figures of `rps3 bench`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardFigures {
    /// Median ns per coupled acceleration evaluation.
    pub step_ns: f64,
    /// Median ns per affine build.
    pub affine_ns: f64,
    /// Wall time of 1 s of motion, s.
    pub wall_s: f64,
    /// Simulated time per wall time (1 s / `wall_s`).
    pub realtime_factor: f64,
    /// Accepted steps of the wall-time run.
    pub steps: usize,
    /// Right-hand-side evaluations of the wall-time run.
    pub evaluations: usize,
}

/// One prepared evaluation: the integrator state, the applied τ (N), the joint states, the
/// parasitic guess and the previous normals.
struct Input {
    y: Y,
    tau: Vector3<f64>,
    states: [JointState; 9],
    guess: [f64; 3],
    warm: Option<NormalVector>,
    t: f64,
}

/// `robot => the evaluations timed` (module doc). Errors: no harmonic trajectory, no state the
/// forward model and the inverse model both take.
fn inputs(robot: &Robot) -> Result<Vec<Input>> {
    let spec = robot
        .trajectory
        .as_ref()
        .ok_or_else(|| Error::Infeasible("forward bench: no [trajectory]".into()))?;
    let task = robot.task_coordinates();
    let n = spec.samples.clamp(2, MAX_STATES);
    let solver = Solver::new(robot);
    let mut out = Output::default();
    let mut guess = robot.parasitic_guess();
    let mut warm = None;
    let mut v = Vec::with_capacity(n);
    for i in 0..n {
        let t = spec.duration * i as f64 / (n - 1) as f64;
        let st: State = crate::trajectory::state_at(robot, t).ok_or_else(|| {
            Error::Infeasible("forward bench: needs a harmonic [trajectory]".into())
        })?;
        if solver.solve_from(&st, guess, &mut out).is_err() {
            continue;
        }
        let Ok(af) = Affine::new(robot, task, &st.pos, &st.vel, guess) else {
            continue;
        };
        let (states, _) = initial_states(&robot.friction, &af.v);
        let mut y = Y::zeros();
        y.fixed_rows_mut::<3>(0).copy_from(&st.pos);
        y.fixed_rows_mut::<3>(3).copy_from(&st.vel);
        let input = Input {
            y,
            tau: out.tau,
            states,
            guess,
            warm,
            t,
        };
        // The next state continues from this one's parasitic coordinates and normals.
        let Ok(e) = evaluate(
            robot,
            task,
            &Settings::default(),
            &input.states,
            input.guess,
            input.warm.as_ref(),
            t,
            &input.y,
            input.tau,
        ) else {
            continue;
        };
        guess = e.af.parasitic;
        warm = Some(e.fw.normals);
        v.push(input);
    }
    if v.is_empty() {
        return Err(Error::Infeasible(
            "forward bench: no trajectory state evaluated".into(),
        ));
    }
    Ok(v)
}

/// `(rounds of ns per item) => median`.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `(time budget s, one timed pass returning its item count) => median ns per item` over
/// passes (at least 3, at most 1000, until the budget is spent).
fn time_passes(budget_s: f64, mut pass: impl FnMut() -> usize) -> f64 {
    let started = Instant::now();
    let mut per_item = Vec::new();
    while per_item.len() < 3
        || (started.elapsed().as_secs_f64() < budget_s && per_item.len() < 1000)
    {
        let t0 = Instant::now();
        let items = pass();
        per_item.push(t0.elapsed().as_nanos() as f64 / items.max(1) as f64);
    }
    median(per_item)
}

/// `(robot, time budget s) => (median ns per evaluation, median ns per affine build)` (module
/// doc). Both are timed as the integrator runs them: written in place into one reused record
/// ([`evaluate_into`], [`Affine::update`]).
pub fn step_ns(robot: &Robot, budget_s: f64) -> Result<(f64, f64)> {
    let inputs = inputs(robot)?;
    let task = robot.task_coordinates();
    let settings = Settings::default();
    let x0 = &inputs[0];
    let mut rec = evaluate(
        robot, task, &settings, &x0.states, x0.guess, None, x0.t, &x0.y, x0.tau,
    )?;
    let step = time_passes(budget_s * 0.5, || {
        for x in &inputs {
            let _ = black_box(evaluate_into(
                &mut rec,
                robot,
                task,
                &settings,
                &x.states,
                None,
                x.guess,
                x.warm.as_ref(),
                x.t,
                black_box(&x.y),
                x.tau,
            ));
        }
        inputs.len()
    });
    let mut af = rec.af;
    let affine = time_passes(budget_s * 0.5, || {
        for x in &inputs {
            let pos = x.y.fixed_rows::<3>(0).into_owned();
            let vel = x.y.fixed_rows::<3>(3).into_owned();
            let _ = black_box(af.update(robot, task, black_box(&pos), &vel, x.guess));
        }
        inputs.len()
    });
    Ok((step, affine))
}

/// `(robot, simulated time s) => (wall time s, accepted steps, evaluations)` of the motion of
/// that length under the inverse drive from the trajectory's state at t = 0, exact stiction,
/// rtol 1e-9, atol 1e-12: [`Simulator::new`] and one [`Simulator::advance_to`] (the
/// integrator's own steps, its events; not the drive's set-up, its reversal scan, nor the
/// output rows of `rps3 forward`, whose dense reaction solves are reported in its
/// `summary.json` `wall_time_s`). Errors: no harmonic trajectory; a run that stops early
/// (exit 4).
pub fn wall_s(robot: &Robot, duration: f64) -> Result<(f64, usize, usize)> {
    let task = robot.task_coordinates();
    let r = robot.clone();
    let reference = move |t: f64| {
        crate::trajectory::state_at(&r, t)
            .unwrap_or(State::at_rest(crate::Pose::new(0.0, 0.0, 0.0)))
    };
    let st0 = crate::trajectory::state_at(robot, 0.0)
        .ok_or_else(|| Error::Infeasible("forward bench: needs a harmonic [trajectory]".into()))?;
    let drive = Drive::Inverse(Box::new(
        InverseDrive::new(
            robot,
            task,
            Box::new(reference),
            duration,
            robot.parasitic_guess(),
        )
        .map_err(Error::Infeasible)?,
    ));
    let settings = Settings {
        stiction: Stiction::Exact,
        tol: Tolerances {
            rtol: 1e-9,
            atol: 1e-12,
        },
        max_step: f64::INFINITY,
    };
    let started = Instant::now();
    let mut sim = Simulator::new(
        robot,
        task,
        settings,
        0.0,
        &st0.pos,
        &st0.vel,
        &drive,
        robot.parasitic_guess(),
    )?;
    sim.advance_to(duration, &drive)?;
    let wall = started.elapsed().as_secs_f64();
    Ok((wall, sim.steps, sim.evaluations()))
}

/// `(robot, time budget s) => figures` (module doc). With a zero budget (quick checks) the
/// wall-time run covers 0.02 s and is scaled to 1 s.
pub fn figures(robot: &Robot, budget_s: f64) -> Result<ForwardFigures> {
    let (step_ns, affine_ns) = step_ns(robot, budget_s)?;
    let duration = if budget_s > 0.0 { WALL_DURATION } else { 0.02 };
    let (wall, steps, evaluations) = wall_s(robot, duration)?;
    let wall_s = wall * WALL_DURATION / duration;
    Ok(ForwardFigures {
        step_ns,
        affine_ns,
        wall_s,
        realtime_factor: WALL_DURATION / wall_s,
        steps,
        evaluations,
    })
}
