//! The general structured real-time path (docs/model.md §6, §7, §10; `src/realtime/general.rs`)
//! against the dense reference path (`solve_sample_general`, the 42 × 42 SVD) on random general
//! robots: random axis directions, non-equilateral triangles, off-centre COMs, full inertia
//! tensors, a load, per-class friction, random task coordinates — τ_ideal, τ (coupled and
//! one-pass), the nine normals, every reaction and the affine normal map agree to 1e-10
//! relative. Also: the tangent layout through a whole trajectory, a singular parametrisation
//! is an error (never forces), and the paper's family is untouched by the general path.

use nalgebra::Vector3;
use proptest::prelude::*;
use rps3::dynamics::solve::{friction_response, solve_sample_general};
use rps3::friction::model::FrictionLaw;
use rps3::kinematics::{Coordinate, TaskCoordinates};
use rps3::model::presets::preset;
use rps3::model::Coupling;
use rps3::realtime::{Options, Output, RtError, Solver};
use rps3::{Robot, State};

#[path = "common/random_robot.rs"]
mod random_robot;

/// A smooth motion of three task coordinates about `x0` with exact derivatives.
fn motion(x0: Vector3<f64>, amp: Vector3<f64>, t: f64) -> State {
    let w = Vector3::new(1.0, 1.7, 2.3);
    State {
        pos: x0 + Vector3::from_fn(|i, _| amp[i] * (w[i] * t).sin()),
        vel: Vector3::from_fn(|i, _| 3.0 * amp[i] * w[i] * (w[i] * t).cos()),
        acc: Vector3::from_fn(|i, _| -9.0 * amp[i] * w[i] * w[i] * (w[i] * t).sin()),
    }
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

/// Compare the real-time and the dense solution of one sample; returns the worst relative
/// difference (τ, normals and every reaction component over max|τ| or the largest normal).
fn compare(robot: &Robot, st: &State, guess: [f64; 3]) -> Option<f64> {
    let task = robot.task_coordinates();
    let (dense, _) = solve_sample_general(robot, task, st, guess).ok()?;
    let fr = dense.friction.as_ref().ok()?;
    let sv = Solver::with_options(
        robot,
        Options {
            friction: true,
            reactions: true,
        },
    );
    let mut out = Output::default();
    sv.solve_from(st, guess, &mut out)
        .unwrap_or_else(|e| panic!("real-time refused a sample the dense path solves: {e}"));
    // τ_ideal alone (friction and reactions off: the general path's ideal route).
    let ideal = Solver::with_options(
        robot,
        Options {
            friction: false,
            reactions: false,
        },
    );
    let mut out_ideal = Output::default();
    ideal
        .solve_from(st, guess, &mut out_ideal)
        .unwrap_or_else(|e| panic!("the ideal route refused a sample the dense path solves: {e}"));
    assert_eq!(out_ideal.pose, out.pose);
    let tau = fr.reactions.drive();
    let scale = tau.amax().max(dense.ideal.drive().amax()).max(1.0);
    let mut worst = 0.0f64;
    for n in 0..3 {
        worst = worst.max(rel(out.tau[n], tau[n], scale));
        worst = worst.max(rel(out.tau_ideal[n], dense.ideal.drive()[n], scale));
        worst = worst.max(rel(out_ideal.tau_ideal[n], dense.ideal.drive()[n], scale));
    }
    let (na, nb) = (out.normals.to_array(), fr.normals.to_array());
    let nscale = nb.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for j in 0..9 {
        worst = worst.max(rel(na[j], nb[j], nscale));
    }
    let (ra, rb) = (out.reactions.components(), fr.reactions.components());
    let (ia, ib) = (out.reactions_ideal.components(), dense.ideal.components());
    let rscale = rb.iter().chain(&ib).fold(1.0f64, |m, v| m.max(v.abs()));
    for k in 0..ra.len() {
        worst = worst.max(rel(ra[k], rb[k], rscale));
        worst = worst.max(rel(ia[k], ib[k], rscale));
    }
    // The full pose is the dense path's.
    let p = dense.kin.platform_state().0;
    let pd = [p.position.x, p.position.y, p.position.z];
    for i in 0..3 {
        assert!((out.pose[i] - pd[i]).abs() < 1e-12);
    }
    Some(worst)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7e57_0a11), ..ProptestConfig::default() })]

    #[test]
    fn realtime_equals_dense_on_random_general_robots(
        base in prop::array::uniform3((0.15f64..0.45, -0.3f64..0.3)),
        plat in prop::array::uniform3((0.06f64..0.2, -0.3f64..0.3, -0.05f64..0.05)),
        p0 in (-0.03f64..0.03, -0.03f64..0.03, 0.35f64..0.6, -0.2f64..0.2, -0.2f64..0.2, -0.2f64..0.2),
        dirs in prop::array::uniform3((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)),
        com in (-0.02f64..0.02, -0.02f64..0.02, -0.02f64..0.02),
        which in 0usize..4,
        one_pass in any::<bool>(),
        t in 0.0f64..3.0,
    ) {
        let p0 = [p0.0, p0.1, p0.2, p0.3, p0.4, p0.5];
        // The robot of random_robot::held_at, moved about p0 by `motion` with these amplitudes.
        let made = random_robot::held_at(base, plat, p0, dirs, which, com);
        prop_assume!(made.is_some());
        let (mut robot, x0, guess) = made.unwrap();
        let task = robot.trajectory.as_ref().unwrap().task;
        let amp = Vector3::from_fn(|i, _| if task.0[i].is_angle() { 0.01 } else { 0.003 });
        if one_pass {
            robot.friction.coupling = Coupling::OnePass;
        }
        prop_assume!(!robot.is_paper_family());
        let st = motion(x0, amp, t);
        let worst = compare(&robot, &st, guess);
        prop_assume!(worst.is_some());
        let worst = worst.unwrap();
        prop_assert!(worst <= 1e-10, "real-time vs dense {worst:e}");
        // The affine normal map equals the dense one (at the robot's own guess).
        let task = robot.task_coordinates();
        let (kin, _) = rps3::kinematics::inverse_kinematics_general(&robot, task, &st, guess).unwrap();
        let sys = rps3::dynamics::newton_euler::DenseSystem::new(&robot, &kin);
        let dr = friction_response(&robot, &kin, &sys, &FrictionLaw::new(&robot.friction, &kin));
        let r = Solver::new(&robot).response(&st).unwrap();
        prop_assert!((r.z0 - dr.z0).amax() <= 1e-10 * dr.z0.amax().max(1.0));
        prop_assert!((r.y - dr.y).amax() <= 1e-10 * dr.y.amax().max(1.0));
    }
}

#[test]
fn tangent_layout_trajectory_equals_dense() {
    // The tangent config of tests/data through its whole trajectory, continued sample to
    // sample with Output::pose.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let robot = rps3::model::config::load_config(&dir.join("tangent_3rps.toml")).unwrap();
    let samples = rps3::trajectory::samples(robot.trajectory.as_ref().unwrap());
    let sv = Solver::new(&robot);
    let par = robot.task_coordinates().parasitic_indices();
    let mut out = Output::default();
    let mut guess = robot.parasitic_guess();
    let mut worst = 0.0f64;
    for s in &samples {
        sv.solve_from(&s.state, guess, &mut out).unwrap();
        guess = par.map(|k| out.pose[k]);
        let (d, _) =
            solve_sample_general(&robot, robot.task_coordinates(), &s.state, guess).unwrap();
        let tau = d.friction.unwrap().reactions.drive();
        worst = worst.max((out.tau - tau).amax() / tau.amax());
    }
    assert!(worst <= 1e-10, "{worst:e}");
}

#[test]
fn singular_parametrisation_is_an_error_not_forces() {
    // Tangent axes driven in (x, y, yaw): ∂c/∂(z, roll, pitch) is singular at the level pose.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut robot = rps3::model::config::load_config(&dir.join("tangent_3rps.toml")).unwrap();
    let spec = robot.trajectory.as_mut().unwrap();
    spec.task = TaskCoordinates::new([Coordinate::X, Coordinate::Y, Coordinate::Yaw]).unwrap();
    spec.guess = [0.45, 0.0, 0.0];
    let st = State::at_rest(rps3::Pose::new(0.0, 0.0, 0.0));
    let mut out = Output::default();
    match Solver::new(&robot).solve(&st, &mut out) {
        Err(e @ RtError::Parametrisation(_)) => assert_eq!(e.tag(), "parametrisation"),
        other => panic!("expected a singular parametrisation, got {other:?}"),
    }
}

#[test]
fn paper_family_keeps_its_paths() {
    // ŷ axes and task (x, z, θ): the planar fast path; the pose column is the paper's.
    let robot = preset("zhang2018-regular").unwrap();
    let sv = Solver::new(&robot);
    assert!(sv.has_fast_path());
    let st = rps3::trajectory::state_at(&robot, 0.3).unwrap();
    let mut out = Output::default();
    sv.solve(&st, &mut out).unwrap();
    assert_eq!(out.pose[0], st.pos[0]);
    assert_eq!(out.pose[2], st.pos[1]);
    assert_eq!(out.pose[4], std::f64::consts::FRAC_PI_2 - st.pos[2]);
    // The same robot driven in other task coordinates takes the general path, with the same
    // forces at the same pose: task (x, z, pitch) with pitch = π/2 − θ.
    let mut other = robot.clone();
    let spec = other.trajectory.as_mut().unwrap();
    spec.task = TaskCoordinates::new([Coordinate::X, Coordinate::Z, Coordinate::Pitch]).unwrap();
    spec.guess = [robot.geometry.platform_y(), 0.0, 0.0];
    let sg = Solver::new(&other);
    assert!(!sg.has_fast_path());
    let mut st2 = st;
    st2.pos[2] = std::f64::consts::FRAC_PI_2 - st.pos[2];
    st2.vel[2] = -st.vel[2];
    st2.acc[2] = -st.acc[2];
    let mut o2 = Output::default();
    // The regular variant's parasitic y, roll, yaw are regular: the general path (6 × 6
    // platform system, any axes) gives the planar fast path's forces.
    sg.solve(&st2, &mut o2).unwrap();
    assert!(
        (o2.tau - out.tau).amax() <= 1e-10 * out.tau.amax(),
        "{} {}",
        o2.tau,
        out.tau
    );
    assert!((o2.tau_ideal - out.tau_ideal).amax() <= 1e-10 * out.tau.amax());
    assert!((o2.pose[1] - robot.geometry.platform_y()).abs() < 1e-12);
    assert!(o2.pose[3].abs() < 1e-12 && o2.pose[5].abs() < 1e-12);
    // The paper's own layout is a constraint singularity: refused as a singular
    // parametrisation, never forces.
    let mut paper = preset("zhang2018").unwrap();
    paper.trajectory.as_mut().unwrap().task = other.trajectory.as_ref().unwrap().task;
    let st0 = rps3::trajectory::state_at(&robot, 0.0).unwrap();
    let mut st3 = st0;
    st3.pos[2] = 0.0;
    match Solver::new(&paper).solve(&st3, &mut o2) {
        Err(RtError::Parametrisation(_)) => {}
        other => panic!("expected a singular parametrisation, got {other:?}"),
    }
}
