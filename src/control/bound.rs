//! The zero-order-hold discretisation bound of the tracking error (docs/model.md §12).
//!
//! With a perfect model, no noise and the exact feedforward τ*(t) (the drive forces of the
//! inverse model along the reference), the held command differs from τ* over period k by
//! d(t) = τ*(t) − τ*(t_k) (|d| ≤ Δτ*_k = |τ*(t_{k+1}) − τ*(t_k)|, mean ≈ Δτ*_k/2: τ* lags half a
//! period), and the derivative term adds K_d(q̇_ref(t_k) − q̇_est,k) ≈ K_d q̈_ref T/2 (the backward
//! difference lags half a period too). The PD loop answers a slow force disturbance
//! quasi-statically, e ≈ K_p⁻¹ d (overshoot ≤ 5 % for ζ ≥ 0.7). The bound stated and tested is
//! twice that first-order estimate:
//!
//! |e_n| ≤ B_n = (max_k Δτ*_n,k + K_d,n T max_k |q̈_ref,n|) / K_p,n,   T = 1/f_c,
//!
//! and the error is first order in T (halving T halves it). A Coulomb flip of τ* (a joint's
//! velocity reversal) enters as one large Δτ*: the bound then covers a pulse shorter than one
//! period with the step it would cause if held, which it is not (conservative).

use super::model_eval::ModelEval;
use super::run::Settings;
use crate::model::Robot;
use crate::Result;

/// `(model robot, settings) => B_n` per leg, m (module doc), with τ* the coupled inverse model
/// (the robot's friction) at t_k = k/f_c. Errors where the inverse model fails (exit 4).
pub fn zoh_bound(robot: &Robot, settings: &Settings) -> Result<[f64; 3]> {
    let mut r = robot.clone();
    r.friction.coupling = crate::model::Coupling::Coupled;
    let mut tau_model = ModelEval::new(&r, true);
    let mut kin_model = ModelEval::new(robot, false);
    let periods = (settings.duration * settings.rate).round() as usize;
    let (mut dtau, mut qdd) = ([0.0f64; 3], [0.0f64; 3]);
    let mut prev: Option<nalgebra::Vector3<f64>> = None;
    for k in 0..=periods {
        let t = k as f64 / settings.rate;
        let st = crate::trajectory::state_at(robot, t).ok_or_else(|| {
            crate::Error::Infeasible("the bound needs a harmonic [trajectory]".into())
        })?;
        let tau = tau_model
            .tau(&st)
            .map_err(|e| crate::Error::Infeasible(format!("ZOH bound at t = {t} s: {e}")))?;
        let kin = kin_model
            .kinematics(&st)
            .map_err(|e| crate::Error::Infeasible(format!("ZOH bound at t = {t} s: {e}")))?;
        for n in 0..3 {
            qdd[n] = qdd[n].max(kin.legs[n].qdd.abs());
            if let Some(p) = prev {
                dtau[n] = dtau[n].max((tau[n] - p[n]).abs());
            }
        }
        prev = Some(tau);
    }
    let g = &settings.gains;
    Ok(std::array::from_fn(|n| {
        (dtau[n] + g.kd[n] * qdd[n] / settings.rate) / g.kp[n]
    }))
}
