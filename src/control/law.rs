//! The control laws (docs/model.md §12): joint PD with a feedforward, and computed torque.
//!
//! Per period, `(reference X_ref, Ẋ_ref, Ẍ_ref; measured q_meas, q̇_est) => τ`:
//! - q_ref, q̇_ref from the reference by the inverse kinematics (real-time lean kinematics for
//!   the paper's family);
//! - PD + feedforward: τ = τ_ff + K_p (q_ref − q_meas) + K_d (q̇_ref − q̇_est) with τ_ff one of
//!   none (0), ideal (τ_ideal at the reference), one-pass (τ with one-pass friction at the
//!   reference), coupled (τ with coupled friction at the reference);
//! - computed torque: τ = τ_ideal(X̂, X̂̇, Ẍ_ref) + Δτ_f(X_ref, Ẋ_ref, Ẍ_ref) + K_p e + K_d ė,
//!   with X̂ the forward kinematics of q_meas (Newton continued from the previous period's X̂,
//!   [`ModelEval::forward`]), X̂̇ = J_q(X̂)⁻¹ q̇_est, and Δτ_f = τ_coupled − τ_ideal the
//!   friction part of the coupled model at the *reference* state: the rigid-body dynamics is
//!   linearised where the robot is, the friction — discontinuous in the sliding velocity — is
//!   evaluated where the velocity is known exactly. (Evaluated at X̂̇, which lags by half a
//!   period and carries the loop's error, the friction signs flip late at every velocity
//!   reversal: on `zhang2018-regular`, regularized plant, 0.2 s, that made computed torque 2.3–3.9×
//!   worse than `coupled`, 129/75/85 µm RMS against 49/19/37 µm; docs/model.md §12.)
//!
//! Every feedforward is computed inside the loop, as a controller would, by the model
//! evaluator ([`super::model_eval`], built once per law with the law's coupling): the real-time
//! solver for the paper's family (the PD + feedforward path allocates nothing), the dense
//! reference path for other geometries.

use super::gains::Gains;
use super::model_eval::ModelEval;
use crate::kinematics::State;
use crate::model::{Coupling, Feedforward, Robot};
use crate::{Error, Result};
use nalgebra::Vector3;

/// One period's command and what it was made of.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Commanded drive forces τ, N (held over the period).
    pub tau: Vector3<f64>,
    /// The feedforward part τ_ff, N (for computed torque: τ_ideal at the estimated state plus
    /// the friction part at the reference).
    pub tau_ff: Vector3<f64>,
    /// q_ref, m.
    pub q_ref: Vector3<f64>,
    /// q̇_ref, m/s.
    pub qd_ref: Vector3<f64>,
}

/// A controller for one law (module doc).
#[derive(Debug, Clone)]
pub struct Controller {
    law: Feedforward,
    kp: Vector3<f64>,
    kd: Vector3<f64>,
    /// The model's kinematics (reference legs, forward kinematics of the measured q).
    kin: ModelEval,
    /// The model's drive forces of the law's feedforward (`None` for `none`).
    ff: Option<ModelEval>,
    /// Computed torque: the model's frictionless drive forces at the estimated state.
    rigid: Option<ModelEval>,
    /// Last X̂ (computed torque's forward-kinematics continuation).
    xhat: Vector3<f64>,
}

impl Controller {
    /// `(model robot, law, gains) => controller`; the solvers are built here (once).
    pub fn new(model: &Robot, law: Feedforward, gains: &Gains) -> Self {
        let ff = match law {
            Feedforward::None => None,
            Feedforward::Ideal => Some(ModelEval::new(model, false)),
            Feedforward::OnePass | Feedforward::Coupled | Feedforward::ComputedTorque => {
                let mut r = model.clone();
                r.friction.coupling = if law == Feedforward::OnePass {
                    Coupling::OnePass
                } else {
                    Coupling::Coupled
                };
                Some(ModelEval::new(&r, true))
            }
        };
        Controller {
            law,
            kp: Vector3::from(gains.kp),
            kd: Vector3::from(gains.kd),
            kin: ModelEval::new(model, false),
            ff,
            rigid: (law == Feedforward::ComputedTorque).then(|| ModelEval::new(model, false)),
            xhat: Vector3::zeros(),
        }
    }

    /// The law.
    pub fn law(&self) -> Feedforward {
        self.law
    }

    /// Start a run at X0 (the forward-kinematics continuation of computed torque starts there).
    pub fn reset(&mut self, x0: &Vector3<f64>) {
        self.xhat = *x0;
    }

    /// `reference state => (q_ref, q̇_ref)` by the model's inverse kinematics (lean kinematics
    /// for the paper's family). Errors (exit 4): no parasitic solution at the reference.
    pub fn reference_legs(&mut self, reference: &State) -> Result<(Vector3<f64>, Vector3<f64>)> {
        self.kin
            .legs(reference)
            .map_err(|e| Error::Infeasible(format!("controller reference: {e}")))
    }

    /// `(t, reference, q_meas, q̇_est) => command` (module doc). Errors (exit 4) name the time:
    /// the inverse model has no solution at the reference (or at X̂), or the forward kinematics
    /// of q_meas fails.
    pub fn command(
        &mut self,
        t: f64,
        reference: &State,
        q_meas: &Vector3<f64>,
        qd_est: &Vector3<f64>,
    ) -> Result<Command> {
        let (q_ref, qd_ref) = self.reference_legs(reference)?;
        let at = |e: String| Error::Infeasible(format!("controller at t = {t:.6} s: {e}"));
        let tau_ff = match (&mut self.ff, self.law) {
            (None, _) => Vector3::zeros(),
            (Some(ff), Feedforward::ComputedTorque) => {
                let xhat = self
                    .kin
                    .forward(q_meas, &self.xhat)
                    .map_err(|e| at(format!("forward kinematics of the measured q: {e}")))?;
                let jq = self
                    .kin
                    .kinematics(&State {
                        pos: xhat,
                        vel: Vector3::zeros(),
                        acc: Vector3::zeros(),
                    })
                    .map_err(|e| at(format!("kinematics at the estimated pose: {e}")))?
                    .jq;
                let xdhat = jq
                    .lu()
                    .solve(qd_est)
                    .ok_or_else(|| at("J_q singular at the estimated pose".into()))?;
                self.xhat = xhat;
                let st = State {
                    pos: xhat,
                    vel: xdhat,
                    acc: reference.acc,
                };
                let rigid = match self.rigid.as_mut() {
                    Some(r) => r
                        .tau(&st)
                        .map_err(|e| at(format!("rigid-body model at the estimated state: {e}")))?,
                    None => return Err(at("computed torque without its rigid-body model".into())),
                };
                let (with, without) = ff
                    .tau_split(reference)
                    .map_err(|e| at(format!("friction model at the reference: {e}")))?;
                rigid + (with - without)
            }
            (Some(ff), _) => ff
                .tau(reference)
                .map_err(|e| at(format!("inverse model at the reference: {e}")))?,
        };
        let tau = tau_ff
            + self.kp.component_mul(&(q_ref - q_meas))
            + self.kd.component_mul(&(qd_ref - qd_est));
        if !tau.iter().all(|v| v.is_finite()) {
            return Err(at("non-finite drive force".into()));
        }
        Ok(Command {
            tau,
            tau_ff,
            q_ref,
            qd_ref,
        })
    }
}
