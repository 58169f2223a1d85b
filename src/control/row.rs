//! One row of a closed-loop run: the state, reference, measurement, error, command and the
//! plant's friction at t_k (docs/model.md §12; the columns of docs/interface.md).

use crate::friction::FrictionLoads;
use nalgebra::Vector3;

/// One row of a run (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Row {
    /// t_k = k/f_c, s.
    pub t: f64,
    /// The plant's X at t_k.
    pub pos: Vector3<f64>,
    /// The plant's Ẋ at t_k.
    pub vel: Vector3<f64>,
    /// True leg displacements q_k, m.
    pub q: Vector3<f64>,
    /// True q̇_k, m/s.
    pub qd: Vector3<f64>,
    /// Reference q_ref,k, m.
    pub q_ref: Vector3<f64>,
    /// Reference q̇_ref,k, m/s.
    pub qd_ref: Vector3<f64>,
    /// The encoder reading, m.
    pub q_meas: Vector3<f64>,
    /// The velocity estimate, m/s.
    pub qd_est: Vector3<f64>,
    /// Tracking error e = q_ref − q, m.
    pub e: Vector3<f64>,
    /// Feedforward part of the command, N.
    pub tau_ff: Vector3<f64>,
    /// Commanded (and, over the next period, applied) drive forces, N.
    pub tau: Vector3<f64>,
    /// The plant's friction loads at t_k.
    pub loads: FrictionLoads,
    /// The plant's stuck flags at t_k (P1..3, R1..3, S1..3).
    pub stuck: [bool; 9],
    /// |O2 − O2_ref|, m.
    pub position_error: f64,
    /// Rotation angle of R_refᵀ R, rad.
    pub orientation_error: f64,
}
