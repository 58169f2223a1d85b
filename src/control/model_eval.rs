//! The controller's model at a state, for every geometry (docs/model.md §10, §12):
//! `(X, Ẋ, Ẍ) => leg displacements and rates, kinematics, drive forces`, and the forward
//! kinematics of measured leg displacements.
//!
//! - The paper's family (every revolute axis ŷ, task coordinates x, z, θ): the real-time paths
//!   — lean kinematics ([`crate::realtime::kin`]) for q, q̇ and the allocation-free structured
//!   solver ([`crate::realtime::Solver`]) for τ; the Part I inverse kinematics for the full
//!   kinematics; Newton on the Part I forward kinematics for X̂.
//! - Any other robot (e.g. revolute axes tangent to the base circle): the general inverse
//!   kinematics with the parasitic solve continued from the previous call
//!   ([`crate::kinematics::inverse_kinematics_general`]) and the dense reference path
//!   ([`crate::dynamics::solve::solve_kinematics`]: 42 × 42 SVD, ≈ 0.3 ms) for τ with friction,
//!   Lagrange in the task coordinates ([`drive_forces_general`]) for τ_ideal — the real-time
//!   solver serves the paper's family only so far; X̂ by Newton on q(X) = q_meas in the task
//!   coordinates, X ← X + J_q⁻¹(q_meas − q(X)), from the previous estimate.

use crate::dynamics::lagrange_general::drive_forces_general;
use crate::dynamics::newton_euler::joint_name;
use crate::dynamics::solve::solve_kinematics;
use crate::friction::coupled::Failure;
use crate::friction::FrictionLoads;
use crate::kinematics::forward::forward_newton;
use crate::kinematics::{inverse_kinematics, inverse_kinematics_general, Kinematics, Pose};
use crate::kinematics::{State, TaskCoordinates};
use crate::model::Robot;
use crate::realtime::kin::{lean_kinematics_into, Lean};
use crate::realtime::{Options, Output, Solver};
use nalgebra::Vector3;

/// Newton iterations of the general forward kinematics, at most.
pub const FK_MAX_ITER: usize = 30;
/// Convergence of the general forward kinematics: max |q(X) − q_meas| ≤ this × L_c.
pub const FK_TOL: f64 = 1e-13;

/// The model evaluator (module doc). One per use (its parasitic continuation follows the
/// states it is given).
#[derive(Debug, Clone)]
pub struct ModelEval {
    robot: Robot,
    task: TaskCoordinates,
    paper: bool,
    friction: bool,
    solver: Option<Solver>,
    guess: [f64; 3],
    out: Output,
    lean: Lean,
}

impl ModelEval {
    /// `(robot, friction on?) => evaluator`; with friction, the robot's coupling is used.
    pub fn new(robot: &Robot, friction: bool) -> Self {
        let (task, guess) = (robot.task_coordinates(), robot.parasitic_guess());
        let paper = robot.is_paper_family();
        ModelEval {
            robot: robot.clone(),
            task,
            paper,
            friction,
            solver: paper.then(|| {
                Solver::with_options(
                    robot,
                    Options {
                        friction,
                        reactions: false,
                    },
                )
            }),
            guess,
            out: Output::default(),
            lean: Lean::default(),
        }
    }

    /// The task coordinates X is written in.
    pub fn task(&self) -> TaskCoordinates {
        self.task
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// True when the real-time paths serve (the paper's family).
    pub fn is_paper(&self) -> bool {
        self.paper
    }

    /// `(X, Ẋ) => (q, q̇)`, m and m/s. Errors: a parasitic solve that fails (general robots).
    pub fn legs(&mut self, st: &State) -> Result<(Vector3<f64>, Vector3<f64>), String> {
        if self.paper {
            lean_kinematics_into(&self.robot, st, &mut self.lean);
            let l = &self.lean.legs;
            return Ok((
                Vector3::new(l[0].q, l[1].q, l[2].q),
                Vector3::new(l[0].qd, l[1].qd, l[2].qd),
            ));
        }
        let k = self.kinematics(st)?;
        Ok((
            Vector3::from_fn(|n, _| k.legs[n].q),
            Vector3::from_fn(|n, _| k.legs[n].qd),
        ))
    }

    /// `(X, Ẋ, Ẍ) => kinematics` (every body's motion, J_q). Errors: a failed parasitic solve.
    pub fn kinematics(&mut self, st: &State) -> Result<Kinematics, String> {
        if self.paper {
            return Ok(inverse_kinematics(&self.robot, st));
        }
        let (k, par) = inverse_kinematics_general(&self.robot, self.task, st, self.guess)
            .map_err(|e| e.to_string())?;
        let idx = self.task.parasitic_indices();
        self.guess = idx.map(|i| par.full.pos[i]);
        Ok(k)
    }

    /// `(X, Ẋ, Ẍ) => τ` (N): τ_ideal, or τ with the robot's friction and coupling. Errors (the
    /// cause): unreachable, singular, jamming, no fixed point.
    pub fn tau(&mut self, st: &State) -> Result<Vector3<f64>, String> {
        if let Some(s) = &self.solver {
            s.solve(st, &mut self.out).map_err(|e| e.to_string())?;
            return Ok(if self.friction {
                self.out.tau
            } else {
                self.out.tau_ideal
            });
        }
        if !self.friction {
            // Lagrange in the task coordinates (≈ 25 µs; the dense path would solve the friction
            // problem too).
            return drive_forces_general(
                &self.robot,
                self.task,
                st,
                self.guess,
                &FrictionLoads::zero(),
            )
            .map_err(|e| e.to_string());
        }
        let k = self.kinematics(st)?;
        let sol = solve_kinematics(&self.robot, k).map_err(|e| e.to_string())?;
        Self::friction_drive(sol.friction)
    }

    /// `(X, Ẋ, Ẍ) => (τ with the robot's friction and coupling, τ_ideal)` (N) of one solve,
    /// for an evaluator with friction (without: τ_ideal twice). Errors as [`Self::tau`].
    pub fn tau_split(&mut self, st: &State) -> Result<(Vector3<f64>, Vector3<f64>), String> {
        if let Some(s) = &self.solver {
            s.solve(st, &mut self.out).map_err(|e| e.to_string())?;
            let ideal = self.out.tau_ideal;
            return Ok((if self.friction { self.out.tau } else { ideal }, ideal));
        }
        if !self.friction {
            let t = self.tau(st)?;
            return Ok((t, t));
        }
        let k = self.kinematics(st)?;
        let sol = solve_kinematics(&self.robot, k).map_err(|e| e.to_string())?;
        let ideal = sol.ideal.drive();
        let with = Self::friction_drive(sol.friction)?;
        Ok((with, ideal))
    }

    /// The drive forces of a friction solution, or the failure's message.
    fn friction_drive(
        f: Result<crate::dynamics::solve::FrictionSolution, Failure>,
    ) -> Result<Vector3<f64>, String> {
        f.map(|f| f.reactions.drive()).map_err(|e| match e {
            Failure::NoFixedPoint { s_star, joint, .. } => format!(
                "friction jamming: no fixed point beyond μ* = {:.4}·μ_c (joint {})",
                s_star,
                joint_name(joint)
            ),
            Failure::NotFound {
                iterations, joint, ..
            } => format!(
                "friction fixed point not found in {iterations} iterations (joint {})",
                joint_name(joint)
            ),
        })
    }

    /// `(q_meas, X near the answer) => X̂` with q(X̂) = q_meas (module doc). Errors: no
    /// convergence, singular J_q.
    pub fn forward(
        &mut self,
        q: &Vector3<f64>,
        guess: &Vector3<f64>,
    ) -> Result<Vector3<f64>, String> {
        if self.paper {
            return forward_newton(&self.robot, q, Pose::from_vector(guess))
                .map(|p| p.to_vector())
                .map_err(|e| e.to_string());
        }
        let tol = FK_TOL * self.robot.geometry.characteristic_length();
        let mut x = *guess;
        for _ in 0..FK_MAX_ITER {
            let k = self.kinematics(&State {
                pos: x,
                vel: Vector3::zeros(),
                acc: Vector3::zeros(),
            })?;
            let r = q - Vector3::from_fn(|n, _| k.legs[n].q);
            if r.amax() <= tol {
                return Ok(x);
            }
            x +=
                k.jq.lu()
                    .solve(&r)
                    .ok_or_else(|| "J_q singular in the forward kinematics".to_string())?;
        }
        Err(format!(
            "forward kinematics of q = ({}, {}, {}) m did not converge in {FK_MAX_ITER} Newton steps",
            q[0], q[1], q[2]
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::config::load_robot;
    use crate::model::presets::preset;

    /// `tau_split` is the friction evaluator's τ and the frictionless evaluator's τ_ideal, on
    /// the paper's family (one real-time solve) and on the tangent layout (the dense path
    /// against Lagrange), and friction acts.
    #[test]
    fn tau_split_is_tau_and_tau_ideal() {
        for robot in [
            load_robot("tests/data/tangent_3rps.toml").unwrap(),
            preset("zhang2018-regular").unwrap(),
        ] {
            let st = crate::trajectory::state_at(&robot, 0.3).unwrap();
            let (with, without) = ModelEval::new(&robot, true).tau_split(&st).unwrap();
            let tau = ModelEval::new(&robot, true).tau(&st).unwrap();
            let ideal = ModelEval::new(&robot, false).tau(&st).unwrap();
            assert!((with - tau).amax() <= 1e-12 * tau.amax(), "{}", robot.name);
            assert!(
                (without - ideal).amax() <= 1e-9 * ideal.amax(),
                "{}: {without} vs {ideal}",
                robot.name
            );
            assert!((with - without).amax() > 1.0, "{}", robot.name);
        }
    }

    /// Forward kinematics inverts the legs (general Newton on the tangent layout; Part I's on
    /// the paper's family), from a guess 1 mm / 10 mrad away; τ_ideal of the general path by
    /// Lagrange equals the dense Newton–Euler path's.
    #[test]
    fn forward_inverts_legs_and_paths_agree() {
        for robot in [
            load_robot("tests/data/tangent_3rps.toml").unwrap(),
            preset("zhang2018-regular").unwrap(),
        ] {
            let mut m = ModelEval::new(&robot, false);
            let st = crate::trajectory::state_at(&robot, 0.3).unwrap();
            let (q, _) = m.legs(&st).unwrap();
            let guess = st.pos + Vector3::new(1e-3, 1e-2, -1e-2);
            let x = m.forward(&q, &guess).unwrap();
            assert!(
                (x - st.pos).amax() < 1e-10,
                "{}: {x} vs {}",
                robot.name,
                st.pos
            );
            let tau = m.tau(&st).unwrap();
            let k = m.kinematics(&st).unwrap();
            let dense = solve_kinematics(&robot, k).unwrap().ideal.drive();
            assert!(
                (tau - dense).amax() <= 1e-9 * dense.amax(),
                "{}: {tau} vs {dense}",
                robot.name
            );
        }
    }
}
