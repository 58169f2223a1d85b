//! The locked rest of `zhang2018-regular` shared by the stiction tests (docs/model.md §11):
//! the rest pose, the frictionless static forces and the prismatic normals of the locked
//! structure there, and a forward simulator started at rest. Used through
//! `#[path = "common/at_rest.rs"] mod at_rest;`.
#![allow(dead_code)]

use nalgebra::Vector3;
use rps3::dynamics::forward::{solve, Mode};
use rps3::dynamics::forward_affine::{Affine, LoadVector};
use rps3::dynamics::forward_drive::Drive;
use rps3::dynamics::forward_run::{Settings, Simulator};
use rps3::kinematics::TaskCoordinates;
use rps3::model::Robot;

/// The rest pose in the paper's task coordinates: x = 0 m, z = 0.515 m, θ = 65°.
pub fn rest_pose() -> Vector3<f64> {
    Vector3::new(0.0, 0.515, 65f64.to_radians())
}

/// `robot => (τ_b (N), N_P (N))` at the rest pose: the frictionless static drive forces and
/// the lateral normal forces of the three prismatic joints of the locked structure (P1..P3
/// stuck, every other joint free), which do not depend on the axial load split.
pub fn locked_rest(r: &Robot) -> (Vector3<f64>, [f64; 3]) {
    let af = Affine::new(
        r,
        TaskCoordinates::PAPER,
        &rest_pose(),
        &Vector3::zeros(),
        [0.0; 3],
    )
    .unwrap();
    let mut modes = [Mode::FREE; 9];
    for m in modes.iter_mut().skip(3).take(3) {
        *m = Mode::Stick;
    }
    let fw = solve(&af, &af.tau_b, &modes, &LoadVector::zeros(), None).unwrap();
    (af.tau_b, [fw.normals[3], fw.normals[4], fw.normals[5]])
}

/// `(robot, drive, settings) => simulator` at rest at [`rest_pose`], t = 0, paper's task
/// coordinates.
pub fn start_at_rest(r: &Robot, drive: &Drive, settings: Settings) -> Simulator {
    Simulator::new(
        r,
        TaskCoordinates::PAPER,
        settings,
        0.0,
        &rest_pose(),
        &Vector3::zeros(),
        drive,
        [0.0; 3],
    )
    .unwrap()
}
