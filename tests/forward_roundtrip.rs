//! Round trip (docs/model.md §11): the inverse model's drive forces (coupled friction,
//! evaluated at any t, μ_s = μ_c) fed to the forward model reproduce the trajectory —
//! ≤ 1e-8 m and 1e-8 rad at rtol 1e-10 over 1 s on zhang2018-regular and over 0.5 s on a
//! tangent-axis robot (open loop unstable, e^{λT} ≲ 10³), frictionless and with friction.

use nalgebra::Vector3;
use rps3::dynamics::forward_drive::{Drive, InverseDrive, Reference};
use rps3::dynamics::forward_run::{Settings, Simulator, Stiction};
use rps3::integrate::Tolerances;
use rps3::kinematics::TaskCoordinates;
use rps3::model::presets::preset;
use rps3::{Robot, State};

#[path = "common/random_robot.rs"]
mod random_robot;

fn settings() -> Settings {
    Settings {
        stiction: Stiction::Exact,
        tol: Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
        },
        max_step: f64::INFINITY,
    }
}

/// Worst |X − X_ref| over `rows` output rows (m and rad together: both tolerances are 1e-8).
fn round_trip(
    robot: &Robot,
    task: TaskCoordinates,
    reference: fn(f64) -> State,
    duration: f64,
    rows: usize,
) -> (f64, usize, usize) {
    let r: Reference = Box::new(reference);
    let drive = Drive::Inverse(Box::new(
        InverseDrive::new(robot, task, r, duration, [0.0; 3]).unwrap(),
    ));
    let s0 = reference(0.0);
    let mut sim = Simulator::new(
        robot,
        task,
        settings(),
        0.0,
        &s0.pos,
        &s0.vel,
        &drive,
        [0.0; 3],
    )
    .unwrap();
    let mut worst = 0.0f64;
    for i in 1..rows {
        let t = duration * i as f64 / (rows - 1) as f64;
        sim.advance_to(t, &drive).unwrap();
        assert_eq!(sim.t(), t);
        let want = reference(t);
        let err = (sim.y().fixed_rows::<3>(0) - want.pos).amax();
        worst = worst.max(err);
    }
    // No joint sticks on this trajectory (μ_s = μ_c: the friction needed to stop exceeds the
    // cone) for longer than an instant (a ball joint whose speed is tied to its revolute joint's
    // may stop on its cone's boundary when both reverse together, and slide on at once).
    for (i, e) in sim.events.iter().enumerate() {
        if e.kind == "stick" {
            let end = sim.events[i..]
                .iter()
                .find(|f| f.joint == e.joint && f.kind == "slip")
                .map_or(f64::INFINITY, |f| f.t);
            assert!(end - e.t < 1e-9, "{e:?} stuck until {end}");
        }
    }
    (worst, sim.steps, sim.events.len())
}

fn regular(t: f64) -> State {
    let robot = preset("zhang2018-regular").unwrap();
    rps3::trajectory::state_at(&robot, t).unwrap()
}

#[test]
fn regular_preset_frictionless_and_with_coupled_friction() {
    let robot = preset("zhang2018-regular").unwrap();
    let mut ideal = robot.clone();
    ideal.friction = robot.friction.scaled(0.0);
    let (e0, steps0, _) = round_trip(&ideal, TaskCoordinates::PAPER, regular, 1.0, 101);
    eprintln!("regular, frictionless: max error {e0:.3e} ({steps0} steps)");
    assert!(e0 <= 1e-8, "{e0}");
    let (e1, steps1, events) = round_trip(&robot, TaskCoordinates::PAPER, regular, 1.0, 101);
    eprintln!("regular, coupled friction: max error {e1:.3e} ({steps1} steps, {events} events)");
    assert!(e1 <= 1e-8, "{e1}");
    assert!(events >= 2, "the velocity reversals are events");
}

/// Joints at 0°, 120°, 240° (joint 1 on +x) on circles of radius 0.3 m (base) and 0.12 m
/// (platform), axes tangent to the base circle; the preset's bodies, friction and load.
fn tangent_robot() -> Robot {
    let mut r = random_robot::tangent_robot(0.3, 0.12);
    r.load.force = Vector3::new(20.0, -10.0, 30.0);
    r.load.moment = Vector3::new(2.0, 3.0, -1.0);
    r
}

/// (z, roll, pitch) = (0.45 + 0.02 sin 2πt, 0.08 sin 2πt·0.8, 0.1 cos 2π·0.6t).
fn tangent_motion(t: f64) -> State {
    use std::f64::consts::PI;
    let (a, w) = (
        Vector3::new(0.02, 0.08, 0.1),
        Vector3::new(2.0 * PI, 1.6 * PI, 1.2 * PI),
    );
    let ph = Vector3::new(0.0, 0.3, 1.0);
    State {
        pos: Vector3::new(0.45, 0.0, 0.0)
            + Vector3::from_fn(|i, _| a[i] * (w[i] * t + ph[i]).sin()),
        vel: Vector3::from_fn(|i, _| a[i] * w[i] * (w[i] * t + ph[i]).cos()),
        acc: Vector3::from_fn(|i, _| -a[i] * w[i] * w[i] * (w[i] * t + ph[i]).sin()),
    }
}

#[test]
fn tangent_robot_frictionless_and_with_coupled_friction() {
    let robot = tangent_robot();
    let task = TaskCoordinates::HEAVE_ROLL_PITCH;
    let mut ideal = robot.clone();
    ideal.friction = robot.friction.scaled(0.0);
    let (e0, steps0, _) = round_trip(&ideal, task, tangent_motion, 0.5, 51);
    eprintln!("tangent, frictionless: max error {e0:.3e} ({steps0} steps)");
    assert!(e0 <= 1e-8, "{e0}");
    let (e1, steps1, events) = round_trip(&robot, task, tangent_motion, 0.5, 51);
    eprintln!("tangent, coupled friction: max error {e1:.3e} ({steps1} steps, {events} events)");
    assert!(e1 <= 1e-8, "{e1}");
}
