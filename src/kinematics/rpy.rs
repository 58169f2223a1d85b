//! Roll, pitch, yaw of a rotation matrix (docs/model.md §10): R = R_z(yaw)·R_y(pitch)·R_x(roll).
//!
//! The inverse of [`super::pose::rotation`]; shared by the forward kinematics (which gets R from
//! three points) and anyone else who needs the six pose coordinates from a rotation matrix.

use nalgebra::Matrix3;

/// Below this |cos pitch| the pose counts as gimbal-locked (pitch = ±π/2): roll is set to 0
/// and the whole rotation about the vertical goes into yaw. Dimensionless.
pub const GIMBAL_COS: f64 = 1e-12;

/// R => (roll, pitch, yaw) (rad) with R = R_z(yaw)·R_y(pitch)·R_x(roll):
/// pitch = atan2(−r₃₁, √(r₁₁² + r₂₁²)) ∈ [−π/2, π/2], yaw = atan2(r₂₁, r₁₁),
/// roll = atan2(r₃₂, r₃₃), both in (−π, π]. At gimbal lock (cos pitch ≤ [`GIMBAL_COS`])
/// roll = 0 and yaw = atan2(−r₁₂, r₂₂). `R` is assumed orthonormal with det +1; a rotation
/// that is not gives the angles of its nearest reading of these formulas, not an error.
pub fn rpy_from_rotation(r: &Matrix3<f64>) -> [f64; 3] {
    let cp = r[(0, 0)].hypot(r[(1, 0)]);
    let pitch = (-r[(2, 0)]).atan2(cp);
    if cp <= GIMBAL_COS {
        let yaw = (-r[(0, 1)]).atan2(r[(1, 1)]);
        return [0.0, pitch, yaw];
    }
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    [roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    use super::super::pose::rotation as rotation_from_rpy;
    use super::*;
    use nalgebra::Vector3;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn round_trip_and_factors() {
        let rot = |axis: Vector3<f64>, a: f64| -> Matrix3<f64> {
            *nalgebra::Rotation3::new(a * axis).matrix()
        };
        let rx = |a: f64| rot(Vector3::x(), a);
        let ry = |a: f64| rot(Vector3::y(), a);
        let rz = |a: f64| rot(Vector3::z(), a);
        for &(r, p, y) in &[
            (0.1, -0.2, 0.3),
            (-2.9, 1.4, 3.0),
            (3.1, -1.5, -0.7),
            (0.0, 0.0, 0.0),
        ] {
            let m = rotation_from_rpy(r, p, y);
            assert!((m - rz(y) * ry(p) * rx(r)).amax() < 1e-15);
            let a = rpy_from_rotation(&m);
            assert!(
                (a[0] - r).abs() < 1e-12 && (a[1] - p).abs() < 1e-12,
                "{a:?}"
            );
            assert!((a[2] - y).abs() < 1e-12, "{a:?}");
        }
        // Gimbal lock: the angles reproduce R.
        for &p in &[FRAC_PI_2, -FRAC_PI_2] {
            let m = rotation_from_rpy(0.4, p, -0.9);
            let a = rpy_from_rotation(&m);
            assert_eq!(a[0], 0.0);
            assert!((rotation_from_rpy(a[0], a[1], a[2]) - m).amax() < 1e-12);
        }
    }
}
