//! The real-time structured path (src/realtime) against the dense reference path
//! (src/dynamics/solve.rs): τ_ideal, τ, normals and all 42 reactions agree to 1e-10 relative on
//! random regular states; singular and jamming samples give the same verdict; `rps3 bench
//! --json` prints exactly its keys.
//!
//! Filter (regular, away from folds): dense system full rank with σ_min/σ_max ≥ 1e-4
//! (condition ≤ 1e4, non-dimensionalised as in newton_euler.rs) and dense loop gain ≤ 0.9.
//! Relative error: ‖a − b‖∞ ≤ 1e-10 · max(1, ‖b‖∞) per quantity (τ_ideal, τ, the nine normals,
//! the 42 reactions together). τ_ideal, τ and the normals are checked for both real-time paths:
//! the controller's call (reactions off) and the full call (reactions on); on these robots
//! both take the planar fast path. The general path is checked against dense on a robot
//! whose legs are planar only to the config tolerance (and against the fast path to 1e-12 in
//! `src/realtime/planar.rs`).

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use rps3::dynamics::newton_euler::{right_hand_side, DenseSystem};
use rps3::dynamics::solve::{solve_sample, SampleError};
use rps3::friction::coupled::{Failure, SUBSTITUTION_MAX_ITER};
use rps3::friction::FrictionLoads;
use rps3::kinematics::inverse_kinematics;
use rps3::model::presets::preset;
use rps3::model::Coupling;
use rps3::realtime::{Options, Output, RtError, Solver, Status};
use rps3::{Robot, State};

const TOL: f64 = 1e-10;

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn traj_state(robot: &Robot, t: f64) -> State {
    rps3::trajectory::state_at(robot, t).expect("harmonic trajectory")
}

/// Compare both paths at one state; `None` when the state is outside the filter.
fn compare(robot: &Robot, st: &State) -> Option<(f64, f64, f64, f64)> {
    let kin = inverse_kinematics(robot, st);
    let sys = DenseSystem::new(robot, &kin);
    let d = sys.diagnose(&right_hand_side(robot, &kin, &FrictionLoads::zero()));
    if !d.is_regular() || d.sigma_min_rel < 1e-4 {
        return None;
    }
    let dense = solve_sample(robot, st).ok()?;
    let df = dense.friction.as_ref().ok()?;
    if df.fixed_point.loop_gain > 0.9 {
        return None;
    }
    let sv = Solver::with_options(
        robot,
        Options {
            friction: true,
            reactions: true,
        },
    );
    let mut out = Output::default();
    sv.solve(st, &mut out).expect("regular state must solve");
    // The controller's call (reactions off): the planar fast path on these robots.
    let fast = Solver::new(robot);
    assert!(fast.has_fast_path());
    let mut fo = Output::default();
    fast.solve(st, &mut fo).expect("regular state must solve");
    let mut e_ideal = rel(out.tau_ideal.as_slice(), dense.ideal.drive().as_slice());
    let mut e_tau = rel(out.tau.as_slice(), df.reactions.drive().as_slice());
    let mut e_n = rel(&out.normals.to_array(), &df.normals.to_array());
    e_ideal = e_ideal.max(rel(fo.tau_ideal.as_slice(), dense.ideal.drive().as_slice()));
    e_tau = e_tau.max(rel(fo.tau.as_slice(), df.reactions.drive().as_slice()));
    e_n = e_n.max(rel(&fo.normals.to_array(), &df.normals.to_array()));
    let e_r = rel(&out.reactions.components(), &df.reactions.components()).max(rel(
        &out.reactions_ideal.components(),
        &dense.ideal.components(),
    ));
    Some((e_ideal, e_tau, e_n, e_r))
}

/// Random states of the regular variant's workspace: x ±4 cm, z 0.45–0.58 m, θ 50°–80°,
/// speeds up to 0.2 m/s and 1 rad/s, accelerations up to 3 m/s² and 10 rad/s².
fn states() -> impl Strategy<Value = State> {
    (
        (-0.04f64..0.04, 0.45f64..0.58, 50f64..80.0),
        (-0.2f64..0.2, -0.2f64..0.2, -1.0f64..1.0),
        (-3.0f64..3.0, -3.0f64..3.0, -10.0f64..10.0),
    )
        .prop_map(|(p, v, a)| State {
            pos: Vector3::new(p.0, p.1, p.2.to_radians()),
            vel: Vector3::new(v.0, v.1, v.2),
            acc: Vector3::new(a.0, a.1, a.2),
        })
}

/// A symmetric positive-definite tensor: diag(d) + ε(AᵀA) with the given entries.
fn spd(d: [f64; 3], off: [f64; 6]) -> Matrix3<f64> {
    let a = Matrix3::new(
        off[0], off[1], off[2], 0.0, off[3], off[4], 0.0, 0.0, off[5],
    );
    Matrix3::from_diagonal(&Vector3::from(d)) + a.transpose() * a
}

/// The regular robot with non-zero platform COM, full inertia tensors, other masses and COM
/// offsets along the legs, and different friction coefficients per joint class.
fn perturbed() -> impl Strategy<Value = Robot> {
    (
        (-0.04f64..0.04, -0.04f64..0.04, -0.04f64..0.04),
        prop::array::uniform3(0.005f64..0.05),
        prop::array::uniform6(-0.1f64..0.1),
        prop::array::uniform6(-0.1f64..0.1),
        prop::array::uniform6(-0.1f64..0.1),
        (2.0f64..8.0, 1.0f64..4.0, 3.0f64..8.0),
        (0.05f64..0.3, 0.05f64..0.3),
        (
            prop::array::uniform3(0.02f64..0.15),
            prop::array::uniform3(0.0f64..50.0),
        ),
    )
        .prop_map(|(com, d, op, ob, or, (mp, mr, mb), (pb, pr), (mu, fv))| {
            let mut r = preset("zhang2018-regular").unwrap();
            r.platform.com = Vector3::new(com.0, com.1, com.2);
            r.platform.inertia = spd(d, op);
            r.platform.mass = mp;
            r.base.inertia = spd([0.05, 0.05, 0.01], ob);
            r.rod.inertia = spd([0.02, 0.02, 0.005], or);
            r.rod.mass = mr;
            r.base.mass = mb;
            r.base.com_offset = pb;
            r.rod.com_offset = pr;
            // Per-class friction coefficients (prismatic, revolute, spherical).
            r.friction.prismatic = rps3::model::ClassFriction::new(mu[0], fv[0]);
            r.friction.revolute = rps3::model::ClassFriction::new(mu[1], fv[1]);
            r.friction.spherical = rps3::model::ClassFriction::new(mu[2], fv[2]);
            r
        })
}

// A fixed seed keeps CI deterministic (30 runs with random seeds, 6000 cases, passed).
proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x3a5f_9c21),
        ..ProptestConfig::default()
    })]

    #[test]
    fn agrees_with_dense_on_regular_states(st in states()) {
        let robot = preset("zhang2018-regular").unwrap();
        let e = compare(&robot, &st);
        prop_assume!(e.is_some());
        let (a, b, c, d) = e.unwrap();
        prop_assert!(a <= TOL && b <= TOL && c <= TOL && d <= TOL, "{a:e} {b:e} {c:e} {d:e}");
    }

    #[test]
    fn agrees_with_dense_on_perturbed_robots(robot in perturbed(), st in states()) {
        let e = compare(&robot, &st);
        prop_assume!(e.is_some());
        let (a, b, c, d) = e.unwrap();
        prop_assert!(a <= TOL && b <= TOL && c <= TOL && d <= TOL, "{a:e} {b:e} {c:e} {d:e}");
    }
}

#[test]
fn agrees_along_the_regular_trajectory_and_one_pass() {
    let mut robot = preset("zhang2018-regular").unwrap();
    let mut compared = 0;
    for i in 0..=50 {
        let st = traj_state(&robot, i as f64 / 50.0);
        if let Some((a, b, c, d)) = compare(&robot, &st) {
            assert!(
                a <= TOL && b <= TOL && c <= TOL && d <= TOL,
                "t={i}: {a:e} {b:e} {c:e} {d:e}"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 51);
    robot.friction.coupling = Coupling::OnePass;
    let sv = Solver::new(&robot);
    let mut out = Output::default();
    for i in 0..10 {
        let st = traj_state(&robot, i as f64 / 10.0);
        sv.solve(&st, &mut out).unwrap();
        assert_eq!(out.status, Status::OnePass);
        let d = solve_sample(&robot, &st).unwrap().friction.unwrap();
        assert!(rel(out.tau.as_slice(), d.reactions.drive().as_slice()) <= TOL);
        assert!(rel(&out.normals.to_array(), &d.normals.to_array()) <= TOL);
    }
}

#[test]
fn robot_planar_only_to_the_config_tolerance_uses_the_general_path() {
    // Leg 3's ball raised by 1e-7 m (accepted by the config, PLANARITY_TOL = 1e-6·L_c): the
    // legs are not exactly planar, the fast path is off and the general path agrees with dense.
    let mut robot = preset("zhang2018-regular").unwrap();
    robot.geometry.platform_joints[2].y += 1e-7;
    let sv = Solver::with_options(
        &robot,
        Options {
            friction: true,
            reactions: true,
        },
    );
    assert!(!sv.has_fast_path());
    let mut out = Output::default();
    for i in 0..10 {
        let st = traj_state(&robot, i as f64 / 10.0);
        sv.solve(&st, &mut out).unwrap();
        let d = solve_sample(&robot, &st).unwrap();
        let df = d.friction.unwrap();
        assert!(rel(out.tau_ideal.as_slice(), d.ideal.drive().as_slice()) <= TOL);
        assert!(rel(out.tau.as_slice(), df.reactions.drive().as_slice()) <= TOL);
        assert!(rel(&out.normals.to_array(), &df.normals.to_array()) <= TOL);
        assert!(rel(&out.reactions.components(), &df.reactions.components()) <= TOL);
        assert!(rel(&out.reactions_ideal.components(), &d.ideal.components()) <= TOL);
    }
}

#[test]
fn singular_paper_robot_gives_an_error_not_forces() {
    let robot = preset("zhang2018").unwrap();
    let sv = Solver::new(&robot);
    let mut out = Output::default();
    for i in 0..20 {
        let st = traj_state(&robot, i as f64 / 20.0);
        let e = sv.solve(&st, &mut out).unwrap_err();
        assert!(
            matches!(e, RtError::TypeII { .. } | RtError::Constraint { .. }),
            "{e:?}"
        );
        assert!(matches!(
            solve_sample(&robot, &st),
            Err(SampleError::Singular(_))
        ));
        // Off θ = 90° the type-II block is regular; the constraint block stays singular.
        let mut st2 = st;
        st2.pos[2] = 65f64.to_radians();
        assert!(matches!(
            sv.solve(&st2, &mut out),
            Err(RtError::Constraint { .. })
        ));
    }
    assert_eq!(out, Output::default(), "no forces written on failure");
}

#[test]
fn near_singular_jamming_and_hard_samples_match_the_dense_path() {
    let robot = preset("zhang2018-near-singular").unwrap();
    let sv = Solver::with_options(
        &robot,
        Options {
            friction: true,
            reactions: true,
        },
    );
    let mut out = Output::default();
    // t = 0: no fixed point on the branch from μ = 0 (docs/model.md §7: μ* ≈ 0.062).
    let st = traj_state(&robot, 0.0);
    let dense = solve_sample(&robot, &st).unwrap().friction.unwrap_err();
    match (sv.solve(&st, &mut out), dense) {
        (
            Err(RtError::Friction(Failure::NoFixedPoint {
                s_star: a,
                joint: ja,
                ..
            })),
            Failure::NoFixedPoint {
                s_star: b,
                joint: jb,
                ..
            },
        ) => {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
            assert_eq!(ja, jb);
            assert!((a * robot.friction.reference_coulomb() - 0.062).abs() < 0.004);
        }
        other => panic!("expected the same fold, got {other:?}"),
    }
    // t = 0.5 s: loop gain ≈ 1.7, substitution diverges; same fixed point as the dense path.
    // t = 0.3 s: loop gain ≈ 0.89.
    for t in [0.3, 0.5] {
        let st = traj_state(&robot, t);
        sv.solve(&st, &mut out).unwrap();
        let d = solve_sample(&robot, &st).unwrap().friction.unwrap();
        assert!(rel(out.tau.as_slice(), d.reactions.drive().as_slice()) <= 1e-9);
        assert!(rel(&out.normals.to_array(), &d.normals.to_array()) <= 1e-9);
        if t == 0.5 {
            assert!(out.loop_gain_bound > 1.0);
            assert_ne!(out.status, Status::Newton);
        }
    }
}

#[test]
fn newton_needs_fewer_iterations_than_substitution() {
    // Same fixed point, iteration counts over the regular trajectory (101 samples).
    let robot = preset("zhang2018-regular").unwrap();
    let sv = Solver::new(&robot);
    let mut out = Output::default();
    let (mut newton, mut subst, mut max_newton) = (0, 0, 0);
    for i in 0..=100 {
        let st = traj_state(&robot, i as f64 / 100.0);
        sv.solve(&st, &mut out).unwrap();
        assert_eq!(out.status, Status::Newton, "sample {i}");
        let s = sv
            .response(&st)
            .unwrap()
            .substitution(SUBSTITUTION_MAX_ITER)
            .unwrap();
        let n = nalgebra::SVector::<f64, 9>::from(out.normals.to_array());
        assert!((s.normals - n).amax() <= 1e-10 * n.amax());
        newton += out.iterations;
        subst += s.iterations;
        max_newton = max_newton.max(out.iterations);
    }
    eprintln!(
        "iterations over 101 samples: Newton {newton} (max {max_newton}), substitution {subst}"
    );
    assert!(newton * 3 < subst, "{newton} vs {subst}");
}

#[test]
fn bench_json_has_exactly_the_keys() {
    let dir = tempfile::tempdir().unwrap();
    let mut robot = preset("zhang2018-regular").unwrap();
    robot.trajectory.as_mut().unwrap().samples = 21;
    let path = dir.path().join("small.toml");
    std::fs::write(&path, rps3::model::config::to_toml(&robot)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rps3"))
        .args(["bench", "--json", "--config"])
        .arg(&path)
        .env("RPS3_BENCH_BATCH", "2000")
        .env("RPS3_BENCH_BUDGET_S", "0")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "{text}");
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "batch_samples_per_s",
            "batch_speedup",
            "control_period_ns",
            "control_wall_friction_s",
            "control_wall_s",
            "dense_general_ns",
            "dense_ns",
            "fk_general_ns",
            "fk_ns",
            "forward_1s_wall_s",
            "forward_affine_ns",
            "forward_realtime_factor",
            "forward_step_ns",
            "friction_ns",
            "ideal_ns",
            "lagrange_ns",
            "solve_general_ideal_ns",
            "solve_general_ns",
            "threads"
        ]
    );
    for (k, x) in obj {
        let x = x.as_f64().unwrap();
        assert!(x > 0.0 && x.is_finite(), "{k} = {x}");
    }
    // Without --json: a table; an unknown config: exit 3.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rps3"))
        .args(["bench", "--config"])
        .arg(&path)
        .env("RPS3_BENCH_BATCH", "100")
        .env("RPS3_BENCH_BUDGET_S", "0")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("friction_ns"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rps3"))
        .args(["bench", "--config", "no-such-robot"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3));
}
