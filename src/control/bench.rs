//! Timing of the controller (docs/model.md §12) behind `rps3 bench`'s `control_period_ns` and
//! the closed-loop wall time.
//!
//! - `control_period_ns`: one controller period of the `coupled` law as the loop runs it — the
//!   reference state X_ref(t_k) (harmonic, exact derivatives), the encoder reading and
//!   backward-difference velocity estimate, the lean inverse kinematics of the reference, the
//!   coupled feedforward by the real-time solver and the PD law ([`Controller::command`]) —
//!   over the periods of the robot's trajectory at the configured rate (default 1 kHz), fed
//!   with the reference's own leg displacements as measurements (the cost does not depend on
//!   the plant). One round = all periods; the figure is the median over rounds of round time /
//!   periods, at least [`MIN_ROUNDS`] rounds and until the budget is spent.
//! - `control_wall_s`: the wall time of one closed-loop run of the `coupled` law on the default
//!   plant ([`super::plant_for`]) of the robot **without friction** (the plant's rigid-body
//!   cost alone) at [`WALL_RATE`] Hz,
//!   scaled to [`WALL_DURATION`] s of motion (the run itself lasts `duration` s: 2 s normally,
//!   less for quick checks): controller, plant, metrics and rows, no file output.
//! - `control_wall_friction_s`: the same run with the robot's own friction on its configured
//!   plant (default: exact stiction, rtol 1e-9), what `rps3 control` runs.

use super::gains::choose;
use super::law::Controller;
use super::measure::Encoder;
use super::run::{run_law, Settings};
use crate::model::{ControlSpec, Feedforward, Robot};
use crate::{Error, Result};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

/// Minimum number of timed rounds of [`period_ns`].
pub const MIN_ROUNDS: usize = 5;
/// Duration of the wall-time run, s.
pub const WALL_DURATION: f64 = 2.0;
/// Rate of the wall-time run, Hz.
pub const WALL_RATE: f64 = 1000.0;

/// `robot => (its [control] or the defaults, the gains)`; errors as `rps3 control`'s (exit 3/4).
fn setup(robot: &Robot) -> Result<(ControlSpec, super::Gains)> {
    let spec = robot.control.clone().unwrap_or_default();
    if crate::trajectory::state_at(robot, 0.0).is_none() {
        return Err(Error::Infeasible(
            "the control bench needs a harmonic [trajectory]".into(),
        ));
    }
    let gains = choose(robot, &spec)
        .map_err(|(key, reason)| Error::Infeasible(format!("control bench: {key}: {reason}")))?;
    Ok((spec, gains))
}

/// `(robot with a harmonic trajectory, time budget in s) => median ns per controller period`
/// (module doc). Errors where the controller fails on the reference (exit 4).
pub fn period_ns(robot: &Robot, budget_s: f64) -> Result<f64> {
    let (spec, gains) = setup(robot)?;
    let duration = robot.trajectory.as_ref().map_or(0.0, |t| t.duration);
    let periods = ((duration * spec.rate).round() as usize).max(1);
    let mut ctl = Controller::new(robot, Feedforward::Coupled, &gains);
    // The reference legs, precomputed: the measurements fed to the timed loop.
    let reference = |t: f64| {
        crate::trajectory::state_at(robot, t)
            .ok_or_else(|| Error::Infeasible("no harmonic reference".into()))
    };
    let mut q: Vec<Vector3<f64>> = Vec::with_capacity(periods);
    for k in 0..periods {
        q.push(ctl.reference_legs(&reference(k as f64 / spec.rate)?)?.0);
    }
    let start = Instant::now();
    let mut per = Vec::new();
    while per.len() < MIN_ROUNDS || start.elapsed().as_secs_f64() < budget_s {
        let mut enc = Encoder::new(spec.noise, spec.seed, spec.rate);
        let round = Instant::now();
        for (k, qk) in q.iter().enumerate() {
            let t = k as f64 / spec.rate;
            let rf = reference(black_box(t))?;
            let (qm, qd) = if k == 0 {
                enc.first(qk, &Vector3::zeros())
            } else {
                enc.next(qk)
            };
            black_box(ctl.command(t, &rf, &qm, &qd)?);
        }
        per.push(round.elapsed().as_nanos() as f64 / periods as f64);
        if per.len() >= 10_000 {
            break;
        }
    }
    per.sort_by(f64::total_cmp);
    Ok(per[per.len() / 2])
}

/// `(robot, duration in s) => wall time (s) per [`WALL_DURATION`] s of closed loop` (module
/// doc): the frictionless robot, the trajectory cut or extended to `duration`, [`WALL_RATE`].
/// Errors: as `rps3 control`, and a run that fails part-way (exit 4, with its cause).
pub fn run_wall_s(robot: &Robot, duration: f64) -> Result<f64> {
    let mut r = robot.clone();
    r.friction = crate::model::Friction::none();
    closed_loop_wall_s(r, duration)
}

/// `(robot, duration in s) => wall time (s) per [`WALL_DURATION`] s of closed loop` as
/// [`run_wall_s`] but with the robot's own friction on its configured plant (default: exact
/// stiction, rtol 1e-9): what `rps3 control` runs (`control_wall_friction_s`).
pub fn run_wall_friction_s(robot: &Robot, duration: f64) -> Result<f64> {
    closed_loop_wall_s(robot.clone(), duration)
}

/// `(robot, duration in s) => wall time per [`WALL_DURATION`] s` of one `coupled` run at
/// [`WALL_RATE`] on the plant of `r` without `[plant]` overrides (the model is the plant),
/// the trajectory cut or extended to `duration`.
fn closed_loop_wall_s(mut r: Robot, duration: f64) -> Result<f64> {
    r.plant = None;
    if let Some(t) = r.trajectory.as_mut() {
        t.duration = duration;
    }
    let mut spec = r.control.clone().unwrap_or_default();
    spec.rate = WALL_RATE;
    r.control = Some(spec);
    let (spec, gains) = setup(&r)?;
    let settings = Settings {
        rate: spec.rate,
        duration,
        gains,
        noise: spec.noise,
        seed: spec.seed,
    };
    let mut plant = super::plant_for(&r)?;
    let wall = Instant::now();
    let run = run_law(&r, &settings, Feedforward::Coupled, plant.as_mut())?;
    let s = wall.elapsed().as_secs_f64();
    match run.failure {
        Some(f) => Err(Error::Infeasible(format!("control bench run: {f}"))),
        None => Ok(s * WALL_DURATION / duration),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    #[test]
    fn period_cost_is_measured() {
        let mut r = preset("zhang2018-regular").unwrap();
        r.trajectory.as_mut().unwrap().duration = 0.05;
        let ns = period_ns(&r, 0.0).unwrap();
        assert!(ns > 0.0 && ns < 1e7, "{ns}");
    }
}
