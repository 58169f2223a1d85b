//! Dynamics (paper §3–4, docs/model.md §5–6): energies, Lagrange's equations by automatic
//! differentiation, and the 42-equation Newton–Euler reaction solve.

pub mod energy;
pub mod forward;
pub mod forward_affine;
pub mod forward_bench;
pub mod forward_drive;
pub mod forward_inverse;
pub mod forward_job;
pub mod forward_run;
pub mod forward_structured;
pub mod lagrange;
pub mod lagrange_general;
pub mod load_vector;
pub mod newton_euler;
pub mod solve;

/// A regular-preset robot with full inertia tensors and an off-centre platform COM, for the
/// cross-checks of the energies and the Lagrangian (tests only).
#[cfg(test)]
pub(crate) fn full_robot() -> crate::model::Robot {
    let mut robot = crate::model::presets::preset("zhang2018-regular").unwrap();
    robot.platform.inertia = nalgebra::Matrix3::new(
        0.02, 0.001, -0.002, 0.001, 0.0142, 0.003, -0.002, 0.003, 0.03,
    );
    robot.platform.com = nalgebra::Vector3::new(0.01, -0.005, 0.02);
    robot.base.inertia = nalgebra::Matrix3::new(
        0.04, 0.002, 0.001, 0.002, 0.0502, -0.001, 0.001, -0.001, 0.01,
    );
    robot.rod.inertia =
        nalgebra::Matrix3::new(0.015, -0.001, 0.0, -0.001, 0.0185, 0.002, 0.0, 0.002, 0.005);
    robot
}
