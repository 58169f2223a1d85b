//! Random general 3-RPS robots for the property tests (shared by `tests/general_geometry.rs`,
//! `tests/realtime_general.rs`, `tests/forward_speed_structured.rs`, `tests/fk_general.rs` and
//! `tests/forward_roundtrip.rs`): joints on perturbed
//! circles, each revolute axis normal to its leg at a chosen full pose p0 (so that p0 is an
//! assembly of the robot) and otherwise in a random direction, and one of four task-coordinate
//! choices; and the symmetric tangent layout. Include with `#[path = "common/random_robot.rs"] mod random_robot;`.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use rps3::kinematics::parasitic::solve;
use rps3::kinematics::{Coordinate, FullPose, TaskCoordinates};
use rps3::model::presets::preset;
use rps3::model::{ClassFriction, Harmonic, TrajectorySource};
use rps3::{Robot, State};

/// `(base (radius m, angle offset rad) per joint, platform (radius m, angle offset rad, height
/// m) per joint, p0 = (x, y, z, roll, pitch, yaw) in m and rad, axis directions) => (robot,
/// FullPose p0)`: `zhang2018-regular`'s masses and friction with this geometry; joint n sits at
/// 120°·n + offset; axis n is `dirs[n]` minus its component along leg n at p0, normalised; the
/// zero lengths L_n are the leg lengths at p0. `None` when an axis is nearly along its leg or
/// `dirs[n]` is too short (|a| ≤ 0.1 |v| or |v| ≤ 0.1).
pub fn assembled_at(
    base: [(f64, f64); 3],
    plat: [(f64, f64, f64); 3],
    p0: [f64; 6],
    dirs: [(f64, f64, f64); 3],
) -> Option<(Robot, FullPose)> {
    let mut robot = preset("zhang2018-regular").unwrap();
    let ang = |n: usize, d: f64| (120.0 * n as f64).to_radians() + d;
    let g = &mut robot.geometry;
    g.base_joints = std::array::from_fn(|n| {
        let (r, d) = base[n];
        Vector3::new(r * ang(n, d).cos(), r * ang(n, d).sin(), 0.0)
    });
    g.platform_joints = std::array::from_fn(|n| {
        let (r, d, zz) = plat[n];
        Vector3::new(r * ang(n, d).cos(), r * ang(n, d).sin(), zz)
    });
    let pose0 = FullPose::from_array(p0);
    let leg = |g: &rps3::model::Geometry, n: usize| {
        pose0.position + pose0.rotation() * g.platform_joints[n] - g.base_joints[n]
    };
    for n in 0..3 {
        let d = leg(g, n);
        let v = Vector3::new(dirs[n].0, dirs[n].1, dirs[n].2);
        let a = v - d * (v.dot(&d) / d.norm_squared());
        if !(a.norm() > 0.1 * v.norm() && v.norm() > 0.1) {
            return None;
        }
        g.revolute_axes[n] = a.normalize();
    }
    g.zero_lengths = std::array::from_fn(|n| leg(g, n).norm());
    Some((robot, pose0))
}

/// `which` (0..4) => task coordinates: (z, roll, pitch), the paper's (x, z, θ), (x, y, yaw),
/// (z, pitch, yaw).
pub fn task_number(which: usize) -> TaskCoordinates {
    use Coordinate::*;
    [
        TaskCoordinates::HEAVE_ROLL_PITCH,
        TaskCoordinates::PAPER,
        TaskCoordinates::new([X, Y, Yaw]).unwrap(),
        TaskCoordinates::new([Z, Pitch, Yaw]).unwrap(),
    ][which]
}

/// `(robot, platform COM offset (m)) => robot` with full (non-diagonal) inertias of the platform,
/// base cylinders and rods (kg·m²), an off-centre platform COM, a load (N, N·m) and distinct
/// per-class friction (Coulomb μ, viscous: N·s/m for prismatic, N·m·s/rad for the others):
/// every term of the dynamics non-zero.
pub fn with_full_dynamics(robot: &mut Robot, com: (f64, f64, f64)) {
    robot.platform.com = Vector3::new(com.0, com.1, com.2);
    robot.platform.inertia = Matrix3::new(
        0.03, 0.002, -0.001, 0.002, 0.025, 0.0015, -0.001, 0.0015, 0.04,
    );
    robot.base.inertia = Matrix3::new(0.05, 0.001, 0.0, 0.001, 0.048, -0.002, 0.0, -0.002, 0.01);
    robot.rod.inertia = Matrix3::new(0.02, -0.001, 0.0005, -0.001, 0.021, 0.0, 0.0005, 0.0, 0.004);
    robot.load.force = Vector3::new(30.0, -20.0, -80.0);
    robot.load.moment = Vector3::new(5.0, -3.0, 8.0);
    robot.friction.prismatic = ClassFriction::new(0.1, 30.0);
    robot.friction.revolute = ClassFriction::new(0.15, 0.02);
    robot.friction.spherical = ClassFriction::new(0.08, 0.01);
}

/// `(base, plat, p0, dirs as for [`assembled_at`], task choice `which` as for [`task_number`],
/// platform COM offset (m)) => (robot, X at p0, the parasitic guess at p0)`: the robot of
/// [`assembled_at`] with [`with_full_dynamics`], its trajectory held at rest at p0 in those task
/// coordinates. `None` when the draw is degenerate or p0 is near a singular parametrisation
/// (condition of the parasitic solve > 1e3 or a parasitic sensitivity |∂p/∂X| > 10).
pub fn held_at(
    base: [(f64, f64); 3],
    plat: [(f64, f64, f64); 3],
    p0: [f64; 6],
    dirs: [(f64, f64, f64); 3],
    which: usize,
    com: (f64, f64, f64),
) -> Option<(Robot, Vector3<f64>, [f64; 3])> {
    let (mut robot, pose0) = assembled_at(base, plat, p0, dirs)?;
    with_full_dynamics(&mut robot, com);
    let task = task_number(which);
    let spec = robot.trajectory.as_mut().unwrap();
    spec.task = task;
    let x0 = Vector3::from_fn(|i, _| pose0.get(task.0[i]));
    spec.source = TrajectorySource::Harmonic {
        coords: [0, 1, 2].map(|i| Harmonic::constant(x0[i])),
    };
    let p0a = pose0.to_array();
    let guess = task.parasitic_indices().map(|k| p0a[k]);
    spec.guess = guess;
    let sol = solve(
        &robot.geometry,
        task,
        &State::at_rest(rps3::Pose::from_vector(&x0)),
        guess,
    )
    .ok()?;
    if sol.cond > 1e3 || sol.dp_dx.amax() > 10.0 {
        return None;
    }
    Some((robot, x0, guess))
}

/// `(base circumradius rb (m), platform circumradius h (m)) => robot`: joints at 0°, 120°, 240°
/// (joint 1 on +x) on the two circles, every revolute axis tangent to the base circle (the
/// textbook layout, docs/model.md §10), zero lengths 0.4 m, `zhang2018-regular`'s bodies,
/// friction and load, no trajectory.
pub fn tangent_robot(rb: f64, h: f64) -> Robot {
    let mut r = preset("zhang2018-regular").unwrap();
    let ang = |n: usize| (120.0 * n as f64).to_radians();
    let g = &mut r.geometry;
    g.base_joints =
        std::array::from_fn(|n| Vector3::new(rb * ang(n).cos(), rb * ang(n).sin(), 0.0));
    g.platform_joints =
        std::array::from_fn(|n| Vector3::new(h * ang(n).cos(), h * ang(n).sin(), 0.0));
    g.revolute_axes = std::array::from_fn(|n| Vector3::new(-ang(n).sin(), ang(n).cos(), 0.0));
    g.zero_lengths = [0.4; 3];
    r.trajectory = None;
    r
}
