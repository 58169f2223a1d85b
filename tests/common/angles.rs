//! Angle helpers for the tangent-layout tests (shared by `tests/general_geometry.rs` and
//! `tests/tsai_preset.rs`): ZYZ angles of a rotation and wrapping to (−π, π]. Include with
//! `#[path = "common/angles.rs"] mod angles;`.
#![allow(dead_code)]

use nalgebra::Matrix3;

/// ZYZ angles (α, β, γ) of R = R_z(α) R_y(β) R_z(γ), β ∈ (0, π), rad.
pub fn zyz(r: &Matrix3<f64>) -> (f64, f64, f64) {
    let beta = r[(2, 2)].clamp(-1.0, 1.0).acos();
    let alpha = r[(1, 2)].atan2(r[(0, 2)]);
    let gamma = r[(2, 1)].atan2(-r[(2, 0)]);
    (alpha, beta, gamma)
}

/// An angle wrapped to (−π, π], rad.
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * (a / t).round()
}
