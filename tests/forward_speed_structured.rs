//! The structured build of the forward-dynamics affine data (`src/dynamics/forward_structured.rs`,
//! docs/model.md §11) against the dense build (`Affine::new_dense`: one SVD of the 42 × 42
//! Newton–Euler system and 19 solves) at random states: every coefficient (τ_b, A, A⁻¹, T, z_b,
//! Z_a, Z_f, W, the joint velocities and w_b) agrees to 1e-9 relative to its matrix's largest
//! entry, on `zhang2018-regular` (the paper's family), `tsai-3rps` (tangent axes, task
//! z, roll, pitch) and random general robots (random axes, non-equilateral triangles, off-centre
//! COM, full inertias, a load, random task coordinates). Near singularities the dense build
//! decides, with the same error.
//!
//! The output rows of `rps3 forward` (`forward_job::row_reactions`: the structured elimination's
//! 42 reactions at (X, Ẋ, Ẍ) under given friction loads) against the dense 42 × 42 solve
//! (`forward_job::dense_reactions`): every component to 1e-10 relative to the largest, at random
//! states, accelerations and friction loads on the same robots, and on every row of a run.

use nalgebra::Vector3;
use proptest::prelude::*;
use rps3::dynamics::forward_affine::{kinematics_with_jacobian, Affine};
use rps3::dynamics::forward_job::{self, dense_reactions, row_reactions};
use rps3::dynamics::forward_structured::{coefficients_into, reactions};
use rps3::dynamics::newton_euler::Reactions;
use rps3::dynamics::solve::SampleError;
use rps3::friction::FrictionLoads;
use rps3::kinematics::State;
use rps3::model::presets::preset;
use rps3::Robot;

#[path = "common/random_robot.rs"]
mod random_robot;

/// Relative tolerance of the comparison (of each matrix's largest entry, floor 1).
const TOL: f64 = 1e-9;

/// `(structured, dense) =>` the worst relative difference over all coefficients.
fn worst(s: &Affine, d: &Affine) -> f64 {
    fn rel<const R: usize, const C: usize>(
        a: &nalgebra::SMatrix<f64, R, C>,
        b: &nalgebra::SMatrix<f64, R, C>,
    ) -> f64 {
        (a - b).amax() / b.amax().max(1e-300)
    }
    [
        rel(&s.tau_b, &d.tau_b),
        rel(&s.a, &d.a),
        rel(&s.a_inv, &d.a_inv),
        rel(&s.t, &d.t),
        rel(&s.z_b, &d.z_b),
        rel(&s.z_a, &d.z_a),
        rel(&s.z_f, &d.z_f),
        rel(&s.w, &d.w),
        rel(&s.v, &d.v),
        rel(&s.w_b, &d.w_b),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// Relative tolerance of the output rows' reactions (of the largest component).
const ROW_TOL: f64 = 1e-10;

/// `(a, b) =>` max |a − b| over the 48 components / max |b|.
fn rel_reactions(a: &Reactions, b: &Reactions) -> f64 {
    let (a, b) = (a.components(), b.components());
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// Friction loads from 15 numbers in [−1, 1]: revolute and ball torques up to 5 N·m, prismatic
/// forces up to 20 N.
fn loads(r: &[f64; 15]) -> FrictionLoads {
    FrictionLoads {
        revolute: [5.0 * r[0], 5.0 * r[1], 5.0 * r[2]],
        prismatic: [20.0 * r[3], 20.0 * r[4], 20.0 * r[5]],
        spherical: std::array::from_fn(|n| {
            5.0 * Vector3::new(r[6 + 3 * n], r[7 + 3 * n], r[8 + 3 * n])
        }),
    }
}

/// The row reactions at (X, Ẋ, Ẍ) under `fl`, structured vs dense: the worst relative difference
/// of the frictionless and the loaded reactions; the structured elimination must serve the state
/// (no silent dense fallback). None when the kinematics refuse the state.
fn compare_rows(robot: &Robot, st: &State, guess: [f64; 3], fl: &FrictionLoads) -> Option<f64> {
    let kin = if robot.is_paper_family() {
        rps3::kinematics::inverse_kinematics(robot, st)
    } else {
        let task = robot.task_coordinates();
        rps3::kinematics::inverse_kinematics_general(robot, task, st, guess)
            .ok()?
            .0
    };
    assert!(reactions(robot, &kin, fl).is_some(), "structured refused");
    let (si, sf) = row_reactions(robot, &kin, fl);
    let (di, df) = dense_reactions(robot, &kin, fl);
    Some(rel_reactions(&si, &di).max(rel_reactions(&sf, &df)))
}

/// Both builds at (X, Ẋ): `Some(worst relative difference)`, `None` when both refuse with the
/// same error; a panic when only one refuses or they refuse differently.
fn compare(robot: &Robot, pos: Vector3<f64>, vel: Vector3<f64>, guess: [f64; 3]) -> Option<f64> {
    let task = robot.task_coordinates();
    let s = Affine::new(robot, task, &pos, &vel, guess);
    let d = Affine::new_dense(robot, task, &pos, &vel, guess);
    match (s, d) {
        (Ok(s), Ok(d)) => {
            // The structured build served this pose (no silent dense fallback).
            let st = State {
                pos,
                vel,
                acc: Vector3::zeros(),
            };
            let (_, _, jac) = kinematics_with_jacobian(robot, task, &st, guess).unwrap();
            let mut rec = d.clone();
            let (kin, out) = rec.coefficients_mut();
            assert!(coefficients_into(robot, kin, &jac, out));
            // Written in place over the dense record: every entry the structured one.
            assert_eq!((rec.tau_b, rec.a, rec.t), (s.tau_b, s.a, s.t));
            assert_eq!(
                (rec.z_b, rec.z_a, rec.z_f, rec.w),
                (s.z_b, s.z_a, s.z_f, s.w)
            );
            assert_eq!(s.parasitic, d.parasitic);
            assert_eq!(s.kin, d.kin);
            Some(worst(&s, &d))
        }
        (Err(a), Err(b)) => {
            assert_eq!(a.to_string(), b.to_string());
            None
        }
        (s, d) => panic!(
            "structured {:?} vs dense {:?}",
            s.map(|_| ()).map_err(|e| e.to_string()),
            d.map(|_| ()).map_err(|e| e.to_string())
        ),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0xf0_5eed), ..ProptestConfig::default() })]

    #[test]
    fn row_reactions_equal_dense_on_the_regular_preset_and_tsai(
        t in 0.0f64..1.0,
        dv in prop::array::uniform3(-1.0f64..1.0),
        da in prop::array::uniform3(-1.0f64..1.0),
        r in prop::array::uniform15(-1.0f64..1.0),
    ) {
        for name in ["zhang2018-regular", "tsai-3rps"] {
            let robot = preset(name).unwrap();
            let mut st = rps3::trajectory::state_at(&robot, t).unwrap();
            st.vel += Vector3::new(0.05 * dv[0], 0.2 * dv[1], 0.3 * dv[2]);
            st.acc += Vector3::new(2.0 * da[0], 2.0 * da[1], 5.0 * da[2]);
            let w = compare_rows(&robot, &st, robot.parasitic_guess(), &loads(&r));
            prop_assert!(w.is_some(), "{name} refused at t = {t}");
            let w = w.unwrap();
            prop_assert!(w <= ROW_TOL, "{name}: row reactions structured vs dense {w:e} at t = {t}");
        }
    }

    #[test]
    fn structured_equals_dense_on_the_regular_preset(
        t in 0.0f64..1.0,
        dx in prop::array::uniform3(-1.0f64..1.0),
        dv in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let robot = preset("zhang2018-regular").unwrap();
        let st = rps3::trajectory::state_at(&robot, t).unwrap();
        let pos = st.pos + Vector3::new(0.01 * dx[0], 0.01 * dx[1], 0.05 * dx[2]);
        let vel = st.vel + Vector3::new(0.2 * dv[0], 0.2 * dv[1], 1.0 * dv[2]);
        let w = compare(&robot, pos, vel, [0.0; 3]);
        prop_assert!(w.is_some(), "the regular preset refused at t = {t}");
        let w = w.unwrap();
        prop_assert!(w <= TOL, "structured vs dense {w:e} at t = {t}");
    }

    #[test]
    fn structured_equals_dense_on_tsai(
        t in 0.0f64..1.0,
        dv in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let robot = preset("tsai-3rps").unwrap();
        let st = rps3::trajectory::state_at(&robot, t).unwrap();
        let vel = st.vel + Vector3::new(0.05 * dv[0], 0.3 * dv[1], 0.3 * dv[2]);
        let w = compare(&robot, st.pos, vel, robot.parasitic_guess());
        prop_assert!(w.is_some(), "tsai-3rps refused at t = {t}");
        let w = w.unwrap();
        prop_assert!(w <= TOL, "structured vs dense {w:e} at t = {t}");
    }

    #[test]
    fn structured_equals_dense_on_random_general_robots(
        base in prop::array::uniform3((0.15f64..0.45, -0.3f64..0.3)),
        plat in prop::array::uniform3((0.06f64..0.2, -0.3f64..0.3, -0.05f64..0.05)),
        p0 in (-0.03f64..0.03, -0.03f64..0.03, 0.35f64..0.6, -0.2f64..0.2, -0.2f64..0.2, -0.2f64..0.2),
        dirs in prop::array::uniform3((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)),
        com in (-0.02f64..0.02, -0.02f64..0.02, -0.02f64..0.02),
        which in 0usize..4,
        vel in prop::array::uniform3(-0.3f64..0.3),
        acc in prop::array::uniform3(-2.0f64..2.0),
        r in prop::array::uniform15(-1.0f64..1.0),
    ) {
        let p0 = [p0.0, p0.1, p0.2, p0.3, p0.4, p0.5];
        let made = random_robot::held_at(base, plat, p0, dirs, which, com);
        prop_assume!(made.is_some());
        let (robot, x0, guess) = made.unwrap();
        prop_assume!(!robot.is_paper_family());
        let w = compare(&robot, x0, Vector3::from(vel), guess);
        prop_assume!(w.is_some());
        let w = w.unwrap();
        prop_assert!(w <= TOL, "structured vs dense {w:e}");
        // The output rows' reactions at the same pose, with an acceleration and friction loads.
        let st = State { pos: x0, vel: Vector3::from(vel), acc: Vector3::from(acc) };
        let w = compare_rows(&robot, &st, guess, &loads(&r)).unwrap();
        prop_assert!(w <= ROW_TOL, "row reactions structured vs dense {w:e}");
    }
}

#[test]
fn the_dense_build_decides_at_a_singular_pose() {
    // zhang2018 is rank deficient at every pose (docs/model.md §4): the structured build
    // defers, and the error is the dense build's diagnosis, word for word.
    let robot = preset("zhang2018").unwrap();
    let st = rps3::trajectory::state_at(&robot, 0.2).unwrap();
    let task = robot.task_coordinates();
    let s = Affine::new(&robot, task, &st.pos, &st.vel, [0.0; 3]).unwrap_err();
    let d = Affine::new_dense(&robot, task, &st.pos, &st.vel, [0.0; 3]).unwrap_err();
    assert!(matches!(s, SampleError::Singular(_)), "{s}");
    assert_eq!(s.to_string(), d.to_string());
}

#[test]
fn structured_equals_dense_along_the_preset_trajectories() {
    // Every 10 ms of each preset's trajectory (velocity included); prints the worst difference.
    for name in ["zhang2018-regular", "tsai-3rps", "zhang2018-near-singular"] {
        let robot = preset(name).unwrap();
        let mut w = 0.0f64;
        let mut guess = robot.parasitic_guess();
        for i in 0..=100 {
            let st = rps3::trajectory::state_at(&robot, 0.01 * i as f64).unwrap();
            let task = robot.task_coordinates();
            let af = Affine::new(&robot, task, &st.pos, &st.vel, guess).unwrap();
            w = w.max(compare(&robot, st.pos, st.vel, guess).unwrap());
            guess = af.parasitic;
        }
        eprintln!("{name}: structured vs dense, worst relative difference {w:.2e}");
        assert!(w <= TOL, "{name}: {w:e}");
    }
}

#[test]
fn every_row_of_a_forward_run_equals_the_dense_solve() {
    // 0.2 s of the regular preset under the inverse drive with coupled friction: each row's
    // reactions (frictionless and with the row's friction loads) against the dense solve at the
    // row's kinematics; the drive column is the applied τ in both (the row replaces τ_NE by it).
    use rps3::model::forward::{DriveSpec, ForwardSpec, StartSpec, Stiction};
    let mut robot = preset("zhang2018-regular").unwrap();
    robot.forward = Some(ForwardSpec {
        duration: 0.2,
        samples: 21,
        drive: DriveSpec::Inverse,
        start: StartSpec::Trajectory,
        stiction: Stiction::Exact,
        rtol: 1e-9,
        atol: 1e-12,
    });
    let run = forward_job::run(&robot, &|| {}).unwrap();
    assert!(run.failure.is_none());
    assert_eq!(run.rows.len(), 21);
    let mut w = 0.0f64;
    for row in &run.rows {
        let sol = row.record.solution.as_ref().unwrap();
        let fs = sol.friction.as_ref().unwrap();
        let (di, mut df) = dense_reactions(&robot, &sol.kin, &fs.loads);
        for n in 0..3 {
            df.legs[n].drive = row.tau[n];
        }
        w = w
            .max(rel_reactions(&sol.ideal, &di))
            .max(rel_reactions(&fs.reactions, &df));
        assert!(row.tau_residual <= 1e-8, "{}", row.tau_residual);
    }
    eprintln!("forward rows: structured vs dense, worst relative difference {w:.2e}");
    assert!(w <= ROW_TOL, "{w:e}");
}
