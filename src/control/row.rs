//! One row of a closed-loop run: the state, reference, measurement, error, command and the
//! plant's friction at t_k (docs/model.md §12; the columns of docs/interface.md).

use crate::friction::FrictionLoads;
use crate::kinematics::FullPose;
use nalgebra::Vector3;

/// The platform's full state in the fixed frame (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformState {
    /// O2 and the ZYX angles (m, rad).
    pub pose: FullPose,
    /// Velocity of O2, m/s.
    pub v: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub omega: Vector3<f64>,
    /// Acceleration of O2, m/s².
    pub a: Vector3<f64>,
    /// Angular acceleration, rad/s².
    pub alpha: Vector3<f64>,
}

impl Default for PlatformState {
    fn default() -> Self {
        PlatformState {
            pose: FullPose::from_array([0.0; 6]),
            v: Vector3::zeros(),
            omega: Vector3::zeros(),
            a: Vector3::zeros(),
            alpha: Vector3::zeros(),
        }
    }
}

/// One row of a run (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Row {
    /// t_k = k/f_c, s.
    pub t: f64,
    /// The plant's X at t_k.
    pub pos: Vector3<f64>,
    /// The plant's Ẋ at t_k.
    pub vel: Vector3<f64>,
    /// The plant's Ẍ at t_k (left limit: under τ_{k−1}; at k = 0 under τ_0).
    pub acc: Vector3<f64>,
    /// The platform's full state in the fixed frame at t_k (docs/interface.md "Output columns
    /// added"): pose (O2, ZYX angles), velocity of O2 (m/s), angular velocity (rad/s),
    /// acceleration of O2 (m/s²), angular acceleration (rad/s²).
    pub platform: PlatformState,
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
