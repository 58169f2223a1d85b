//! Kinematics (paper §2, docs/model.md §3): poses, inverse kinematics, Jacobians, body motion,
//! forward kinematics.

pub mod forward;
pub mod inverse;
pub mod parasitic;
pub mod pose;
pub mod rpy;

pub use inverse::{
    drive_inputs_of_pose, inverse_kinematics, inverse_kinematics_general, leg_lengths,
    leg_lengths_of_pose, leg_plane_basis, Kinematics, LegKinematics,
};
pub use pose::{Coordinate, FullPose, FullState, TaskCoordinates};

use nalgebra::{Matrix3, Vector3};

/// Type-I threshold shared by every path: a leg with ρ_n ≤ `MIN_LEG_LENGTH_REL`·L_c has no
/// defined direction u_n (the pose is unreachable). Dimensionless.
pub const MIN_LEG_LENGTH_REL: f64 = 1e-9;

/// Why a pose is unreachable for a leg (type I): shared by the dense and real-time paths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReachError {
    /// A leg at (or through) zero length, or a non-finite length: type-I singularity.
    LegLength {
        /// Leg index 0..3.
        leg: usize,
        /// ρ_n, m.
        rho: f64,
    },
    /// A drive input outside the stroke limits.
    Stroke {
        /// Leg index 0..3.
        leg: usize,
        /// q_n, m.
        q: f64,
        /// The limits, m.
        limits: [f64; 2],
    },
}

impl std::fmt::Display for ReachError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReachError::LegLength { leg, rho } => {
                write!(
                    f,
                    "leg {}: length ρ = {rho:.3e} m: type-I singularity",
                    leg + 1
                )
            }
            ReachError::Stroke { leg, q, limits } => write!(
                f,
                "leg {}: drive input q = {q:.6} m outside the stroke [{}, {}] m",
                leg + 1,
                limits[0],
                limits[1]
            ),
        }
    }
}

/// `(leg n, ρ_n) => ok or ReachError::LegLength`: ρ_n > `min_rho` (m) and finite (type I).
pub fn check_length(leg: usize, rho: f64, min_rho: f64) -> Result<(), ReachError> {
    if !(rho > min_rho) || !rho.is_finite() {
        return Err(ReachError::LegLength { leg, rho });
    }
    Ok(())
}

/// `(leg n, q_n) => ok or ReachError::Stroke`: q_min ≤ q_n ≤ q_max (m) when `stroke` is set
/// (a NaN q_n is outside).
pub fn check_stroke(leg: usize, q: f64, stroke: Option<[f64; 2]>) -> Result<(), ReachError> {
    if let Some(limits) = stroke {
        if !(q >= limits[0] && q <= limits[1]) {
            return Err(ReachError::Stroke { leg, q, limits });
        }
    }
    Ok(())
}

/// `(leg n, ρ_n, q_n) => ok or ReachError`: [`check_length`] then [`check_stroke`].
pub fn check_leg(
    leg: usize,
    rho: f64,
    q: f64,
    min_rho: f64,
    stroke: Option<[f64; 2]>,
) -> Result<(), ReachError> {
    check_length(leg, rho, min_rho)?;
    check_stroke(leg, q, stroke)
}

/// `J_q => (J̃_q, cond)`: the non-dimensionalised J̃_q = J_q·diag(1, 1, 1/L_c) (θ column divided
/// by L_c, m) and its 2-norm condition number σ_max/σ_min (∞ when singular or not finite).
/// The one measure of type-II closeness used by the Lagrange path, forward kinematics and the
/// singularity report.
pub fn jq_condition(jq: &Matrix3<f64>, lc: f64) -> (Matrix3<f64>, f64) {
    let mut jn = *jq;
    let c = jn.column(2) / lc;
    jn.set_column(2, &c);
    if !jn.iter().all(|a| a.is_finite()) {
        return (jn, f64::INFINITY);
    }
    let cond = match jn.try_svd(false, false, f64::EPSILON, 200) {
        Some(svd) => {
            let (mx, mn) = (svd.singular_values.max(), svd.singular_values.min());
            if mn > 0.0 {
                mx / mn
            } else {
                f64::INFINITY
            }
        }
        None => f64::INFINITY,
    };
    (jn, cond)
}

/// `(J_q, L_c, task coordinates) => (J̃_q, cond)`: as [`jq_condition`] with every angle
/// column of J_q (one per angular task coordinate, m/rad) divided by L_c (m); for the paper's
/// (x, z, θ) the same as [`jq_condition`].
pub fn jq_condition_task(jq: &Matrix3<f64>, lc: f64, task: TaskCoordinates) -> (Matrix3<f64>, f64) {
    let mut jn = *jq;
    for (i, c) in task.0.iter().enumerate() {
        if c.is_angle() {
            let col = jn.column(i) / lc;
            jn.set_column(i, &col);
        }
    }
    let (_, cond) = jq_condition(&jn, 1.0);
    (jn, cond)
}

/// Generalised coordinates X = (x, z, θ): O2's x and z in the fixed frame (m) and the angle
/// of the platform's outer normal from the fixed x axis (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// O2_x, m.
    pub x: f64,
    /// O2_z, m.
    pub z: f64,
    /// θ, rad (π/2: platform parallel to the base).
    pub theta: f64,
}

impl Pose {
    /// A pose from x (m), z (m), θ (rad).
    pub fn new(x: f64, z: f64, theta: f64) -> Self {
        Pose { x, z, theta }
    }
    /// As the vector X.
    pub fn to_vector(self) -> Vector3<f64> {
        Vector3::new(self.x, self.z, self.theta)
    }
    /// From the vector X.
    pub fn from_vector(v: &Vector3<f64>) -> Self {
        Pose::new(v[0], v[1], v[2])
    }
}

/// A point of a trajectory: X, Ẋ, Ẍ (m, m, rad and their time derivatives).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// X = (x, z, θ).
    pub pos: Vector3<f64>,
    /// Ẋ, m/s and rad/s.
    pub vel: Vector3<f64>,
    /// Ẍ, m/s² and rad/s².
    pub acc: Vector3<f64>,
}

impl State {
    /// A state at rest at `pose`.
    pub fn at_rest(pose: Pose) -> Self {
        State {
            pos: pose.to_vector(),
            vel: Vector3::zeros(),
            acc: Vector3::zeros(),
        }
    }
}

/// Motion of one rigid body: COM position, velocity, acceleration (m, m/s, m/s²), rotation
/// matrix body → fixed, angular velocity and acceleration (rad/s, rad/s²), fixed frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMotion {
    /// COM position, m.
    pub pos: Vector3<f64>,
    /// COM velocity, m/s.
    pub vel: Vector3<f64>,
    /// COM acceleration, m/s².
    pub acc: Vector3<f64>,
    /// Rotation body frame → fixed frame.
    pub rot: Matrix3<f64>,
    /// Angular velocity, rad/s.
    pub omega: Vector3<f64>,
    /// Angular acceleration, rad/s².
    pub alpha: Vector3<f64>,
}

/// R_y(a) = [[cos a, 0, sin a], [0, 1, 0], [−sin a, 0, cos a]] (docs/model.md §1).
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// The platform rotation for θ: R_y(π/2 − θ).
pub fn platform_rotation(theta: f64) -> Matrix3<f64> {
    rot_y(std::f64::consts::FRAC_PI_2 - theta)
}

/// Unit vector of the revolute axes (fixed y).
pub fn axis() -> Vector3<f64> {
    Vector3::y()
}

/// A smooth test motion with all three coordinates moving near the regular workspace
/// (x ≈ 0, z ≈ 0.5 m, θ ≈ 1.2 rad) and its exact derivatives; shared by the unit tests that
/// compare rates with finite differences.
#[cfg(test)]
pub(crate) fn smooth_test_state(t: f64) -> State {
    State {
        pos: Vector3::new(
            0.01 * t.sin(),
            0.5 + 0.02 * t.cos(),
            1.2 + 0.1 * (2.0 * t).sin(),
        ),
        vel: Vector3::new(0.01 * t.cos(), -0.02 * t.sin(), 0.2 * (2.0 * t).cos()),
        acc: Vector3::new(-0.01 * t.sin(), -0.02 * t.cos(), -0.4 * (2.0 * t).sin()),
    }
}
