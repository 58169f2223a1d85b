//! General geometry (docs/model.md §10): the full pose, the parasitic solve and the general
//! inverse kinematics.
//!
//! - On the paper's family with task (x, z, θ) the general kinematics equals the Part I one
//!   (every field, 1e-12).
//! - The paper's own layout is a singular parametrisation for (x, z, θ) (its constraint
//!   singularity): reported, not solved.
//! - Tangent layout (joints at 0°/120°/240°, axes tangent to the base circle), task
//!   (z, roll, pitch): the classic parasitic motion γ = −α, x_c = −(h/2)(1 − cos β) cos 2α,
//!   y_c = (h/2)(1 − cos β) sin 2α (ZYZ angles) to 1e-12; leg-plane residual ≤ 1e-12 m.
//! - Random general robots (random axes, non-equilateral triangles, off-centre COM): residual
//!   ≤ 1e-12 m, J_q against finite differences of the IK, parasitic rates and accelerations,
//!   leg rates and every body's motion against finite differences along a smooth motion;
//!   with full inertia tensors, a load and per-class friction: energy audit ≤ 1e-9 and
//!   Newton–Euler = Lagrange ≤ 1e-9 relative (ideal and with coupled friction).
//! - Tangent layout: each leg's constraint wrench is a force along a_n through S_n, rank 3.

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use rps3::dynamics::lagrange_general::drive_forces_general;
use rps3::dynamics::solve::solve_sample_general;
use rps3::kinematics::parasitic::{constraints, solve, ParasiticError};
use rps3::kinematics::{
    drive_inputs_of_pose, inverse_kinematics, inverse_kinematics_general, BodyMotion, Kinematics,
    TaskCoordinates,
};
use rps3::model::presets::preset;
use rps3::simulate::audit_sample;
use rps3::{Robot, State};

#[path = "common/angles.rs"]
mod angles;
#[path = "common/random_robot.rs"]
mod random_robot;
use angles::{wrap, zyz};

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

fn close_m(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64, what: &str) {
    assert!((a - b).amax() <= tol, "{what}: {a} vs {b}");
}

fn close_body(a: &BodyMotion, b: &BodyMotion, tol: f64, what: &str) {
    for (x, y, k) in [
        (a.pos, b.pos, "pos"),
        (a.vel, b.vel, "vel"),
        (a.acc, b.acc, "acc"),
        (a.omega, b.omega, "omega"),
        (a.alpha, b.alpha, "alpha"),
    ] {
        assert!((x - y).amax() <= tol, "{what}.{k}: {x} vs {y}");
    }
    close_m(&a.rot, &b.rot, tol, what);
}

/// A smooth motion of three task coordinates about `x0` with exact derivatives.
fn motion(x0: Vector3<f64>, amp: Vector3<f64>, t: f64) -> State {
    let w = Vector3::new(1.0, 1.7, 2.3);
    State {
        pos: x0 + Vector3::from_fn(|i, _| amp[i] * (w[i] * t).sin()),
        vel: Vector3::from_fn(|i, _| amp[i] * w[i] * (w[i] * t).cos()),
        acc: Vector3::from_fn(|i, _| -amp[i] * w[i] * w[i] * (w[i] * t).sin()),
    }
}

#[test]
fn paper_family_general_equals_part_one() {
    let robot = preset("zhang2018-regular").unwrap();
    for i in 0..8 {
        let st = motion(
            Vector3::new(0.0, 0.51, 65f64.to_radians()),
            Vector3::new(0.01, 0.01, 0.1),
            0.4 * i as f64,
        );
        let k1 = inverse_kinematics(&robot, &st);
        let (k2, sol) =
            inverse_kinematics_general(&robot, TaskCoordinates::PAPER, &st, [0.0; 3]).unwrap();
        let p = sol.full.pos;
        close(p[1], robot.geometry.platform_y(), 1e-12, "y");
        close(p[3], 0.0, 1e-12, "roll");
        close(p[5], 0.0, 1e-12, "yaw");
        compare_kinematics(&k1, &k2, 1e-11);
    }
}

fn compare_kinematics(k1: &Kinematics, k2: &Kinematics, tol: f64) {
    assert!((k1.o2 - k2.o2).amax() <= tol);
    close_body(&k1.platform, &k2.platform, tol, "platform");
    close_m(&k1.jq, &k2.jq, tol, "jq");
    assert!((k1.jqd_xd - k2.jqd_xd).amax() <= tol, "jqd_xd");
    for n in 0..3 {
        let (a, b) = (&k1.legs[n], &k2.legs[n]);
        for (x, y, w) in [
            (a.q, b.q, "q"),
            (a.qd, b.qd, "qd"),
            (a.qdd, b.qdd, "qdd"),
            (a.rho, b.rho, "rho"),
            (a.phi, b.phi, "phi"),
            (a.phid, b.phid, "phid"),
            (a.phidd, b.phidd, "phidd"),
        ] {
            close(x, y, tol, w);
        }
        close_m(&a.js, &b.js, tol, "js");
        assert!((a.u - b.u).amax() <= tol);
        close_body(&a.base, &b.base, tol, "base");
        close_body(&a.rod, &b.rod, tol, "rod");
    }
}

#[test]
fn paper_layout_is_a_singular_parametrisation() {
    let robot = preset("zhang2018").unwrap();
    let st = motion(Vector3::new(0.0, 0.505, 1.3), Vector3::zeros(), 0.0);
    match solve(&robot.geometry, TaskCoordinates::PAPER, &st, [0.0; 3]) {
        Err(ParasiticError::Singular { cond }) => assert!(cond > 1e8),
        other => panic!("expected a singular parametrisation, got {other:?}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7e57_0001), ..ProptestConfig::default() })]

    #[test]
    fn tangent_layout_parasitic_motion(
        z in 0.3f64..0.6, roll in -0.3f64..0.3, pitch in -0.3f64..0.3,
        rb in 0.2f64..0.4, h in 0.08f64..0.18,
    ) {
        prop_assume!(roll.abs() + pitch.abs() > 1e-3);
        let robot = random_robot::tangent_robot(rb, h);
        let st = State { pos: Vector3::new(z, roll, pitch), vel: Vector3::zeros(), acc: Vector3::zeros() };
        let sol = solve(&robot.geometry, TaskCoordinates::HEAVE_ROLL_PITCH, &st, [0.0; 3]).unwrap();
        let (c, _) = constraints(&robot.geometry, &sol.full.pos);
        prop_assert!(c.amax() <= 1e-12, "residual {}", c.amax());
        let pose = sol.full.pose();
        let (a, b, g) = zyz(&pose.rotation());
        prop_assert!(wrap(g + a).abs() <= 1e-12, "γ + α = {}", wrap(g + a));
        let k = 0.5 * h * (1.0 - b.cos());
        prop_assert!((pose.position.x + k * (2.0 * a).cos()).abs() <= 1e-12, "x_c");
        prop_assert!((pose.position.y - k * (2.0 * a).sin()).abs() <= 1e-12, "y_c");
        prop_assert!((pose.position.z - z).abs() == 0.0);
    }

    #[test]
    fn random_general_robots(
        base in prop::array::uniform3((0.15f64..0.45, -0.3f64..0.3)),
        plat in prop::array::uniform3((0.06f64..0.2, -0.3f64..0.3, -0.05f64..0.05)),
        p0 in (-0.03f64..0.03, -0.03f64..0.03, 0.35f64..0.6, -0.2f64..0.2, -0.2f64..0.2, -0.2f64..0.2),
        dirs in prop::array::uniform3((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)),
        com in (-0.02f64..0.02, -0.02f64..0.02, -0.02f64..0.02),
        which in 0usize..4,
    ) {
        let made = random_robot::assembled_at(base, plat, [p0.0, p0.1, p0.2, p0.3, p0.4, p0.5], dirs);
        // Axes normal to each leg at the pose p0 (so that p0 is assembled), otherwise random.
        prop_assume!(made.is_some());
        let (mut robot, pose0) = made.unwrap();
        robot.trajectory = None;
        robot.platform.com = Vector3::new(com.0, com.1, com.2);
        let task = random_robot::task_number(which);
        let p0a = pose0.to_array();
        let x0 = Vector3::from_fn(|i, _| pose0.get(task.0[i]));
        let guess0 = task.parasitic_indices().map(|k| p0a[k]);
        let amp = Vector3::from_fn(|i, _| if task.0[i].is_angle() { 0.02 } else { 0.005 });
        let t0 = 0.3;
        // Continue from p0 at t = 0 to t0 (the guess follows the solution).
        let mut guess = guess0;
        let mut ok = true;
        for i in 0..=10 {
            let st = motion(x0, amp, t0 * i as f64 / 10.0);
            match solve(&robot.geometry, task, &st, guess) {
                Ok(s) => guess = task.parasitic_indices().map(|k| s.full.pos[k]),
                Err(_) => { ok = false; break; }
            }
        }
        prop_assume!(ok);
        let at = |t: f64, guess: [f64; 3]| {
            inverse_kinematics_general(&robot, task, &motion(x0, amp, t), guess)
        };
        let solved = at(t0, guess);
        prop_assume!(solved.is_ok());
        let (k, sol) = solved.unwrap();
        prop_assume!(sol.cond < 1e3);
        // Keep well-parametrised poses (|∂p/∂X| ≤ 10): near a singular parametrisation the
        // derivatives grow without bound and finite differences need ever smaller steps.
        prop_assume!(sol.dp_dx.amax() <= 10.0);
        let (c, _) = constraints(&robot.geometry, &sol.full.pos);
        prop_assert!(c.amax() <= 1e-12, "residual {}", c.amax());
        let h = 1e-5;
        let (kp, sp) = at(t0 + h, guess).unwrap();
        let (km, sm) = at(t0 - h, guess).unwrap();
        // Parasitic rates and accelerations.
        for j in 0..6 {
            let fdv = (sp.full.pos[j] - sm.full.pos[j]) / (2.0 * h);
            let fda = (sp.full.vel[j] - sm.full.vel[j]) / (2.0 * h);
            prop_assert!((fdv - sol.full.vel[j]).abs() < 1e-8, "ṗ[{j}] {fdv} {}", sol.full.vel[j]);
            prop_assert!((fda - sol.full.acc[j]).abs() < 1e-6, "p̈[{j}] {fda} {}", sol.full.acc[j]);
        }
        // Leg rates, J_q, J̇_qẊ and every body's motion.
        for n in 0..3 {
            let l = &k.legs[n];
            prop_assert!(((kp.legs[n].q - km.legs[n].q) / (2.0 * h) - l.qd).abs() < 1e-8);
            prop_assert!(((kp.legs[n].qd - km.legs[n].qd) / (2.0 * h) - l.qdd).abs() < 1e-6);
            prop_assert!(((kp.legs[n].phi - km.legs[n].phi) / (2.0 * h) - l.phid).abs() < 1e-8);
            // Leg frame: orthonormal, y = a_n, z = u_n; ω along a_n.
            let rot = l.base.rot;
            prop_assert!((rot.transpose() * rot - Matrix3::identity()).amax() < 1e-12);
            prop_assert!((rot.column(1) - robot.geometry.revolute_axes[n]).amax() < 1e-15);
            prop_assert!(l.base.omega.cross(&robot.geometry.revolute_axes[n]).amax() < 1e-12);
        }
        prop_assert!((k.jq * k.state.vel - Vector3::from_fn(|n, _| k.legs[n].qd)).amax() < 1e-12);
        prop_assert!((k.jq * k.state.acc + k.jqd_xd - Vector3::from_fn(|n, _| k.legs[n].qdd)).amax() < 1e-12);
        let st = motion(x0, amp, t0);
        // Fourth-order central differences.
        let hh = 1e-5;
        for c in 0..3 {
            let mut e = Vector3::zeros();
            e[c] = hh;
            let q = |d: Vector3<f64>| {
                let s = State { pos: st.pos + d, vel: Vector3::zeros(), acc: Vector3::zeros() };
                let p = solve(&robot.geometry, task, &s, guess).unwrap();
                drive_inputs_of_pose(&robot.geometry, &p.full.pose())
            };
            let (qp, qm, qp2, qm2) = (q(e), q(-e), q(2.0 * e), q(-2.0 * e));
            for n in 0..3 {
                let fd = (-qp2[n] + 8.0 * qp[n] - 8.0 * qm[n] + qm2[n]) / (12.0 * hh);
                let j = k.jq[(n, c)];
                prop_assert!((fd - j).abs() < 1e-7 * j.abs().max(1.0), "J_q[{n}][{c}] {fd} {j} task {} cond {} jq {}", task.names(), sol.cond, k.jq);
            }
        }
        type Pick = fn(&Kinematics) -> BodyMotion;
        let picks: [Pick; 7] = [
            |k| k.platform,
            |k| k.legs[0].base, |k| k.legs[1].base, |k| k.legs[2].base,
            |k| k.legs[0].rod, |k| k.legs[1].rod, |k| k.legs[2].rod,
        ];
        for pick in picks {
            let (b, bp, bm) = (pick(&k), pick(&kp), pick(&km));
            prop_assert!(((bp.pos - bm.pos) / (2.0 * h) - b.vel).amax() < 1e-8);
            prop_assert!(((bp.vel - bm.vel) / (2.0 * h) - b.acc).amax() < 1e-6);
            prop_assert!(((bp.omega - bm.omega) / (2.0 * h) - b.alpha).amax() < 1e-6);
            let w = (bp.rot - bm.rot) / (2.0 * h) * b.rot.transpose();
            let w = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            prop_assert!((w - b.omega).amax() < 1e-8);
        }
    }

    /// Newton–Euler (dense, 42 × 42) on random general robots with full inertia tensors,
    /// off-centre COMs, per-class friction and a load: the energy audit closes to 1e-9 of the
    /// largest power term, ideal and with coupled friction; friction power ≤ 0 in every joint.
    #[test]
    fn general_robots_energy_audit(
        base in prop::array::uniform3((0.25f64..0.4, -0.2f64..0.2)),
        plat in prop::array::uniform3((0.1f64..0.18, -0.2f64..0.2, -0.03f64..0.03)),
        p0 in (-0.02f64..0.02, -0.02f64..0.02, 0.4f64..0.55, -0.15f64..0.15, -0.15f64..0.15, -0.15f64..0.15),
        dirs in prop::array::uniform3((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)),
        inertia in prop::array::uniform6(-0.3f64..0.3),
        mu in prop::array::uniform3(0.02f64..0.15),
        t0 in 0.0f64..3.0,
    ) {
        let built = general_robot(base, plat, p0, dirs, 0, t0);
        prop_assume!(built.is_some());
        let (mut robot, task, x0, amp, guess) = built.unwrap();
        let a = Matrix3::new(inertia[0], inertia[1], inertia[2], 0.0, inertia[3], inertia[4], 0.0, 0.0, inertia[5]);
        robot.platform.inertia = Matrix3::from_diagonal(&Vector3::new(0.03, 0.02, 0.04)) + 0.01 * a.transpose() * a;
        robot.platform.com = Vector3::new(0.01, -0.015, 0.02);
        robot.friction.prismatic = rps3::model::ClassFriction::new(mu[0], 20.0);
        robot.friction.revolute = rps3::model::ClassFriction::new(mu[1], 0.5);
        robot.friction.spherical = rps3::model::ClassFriction::new(mu[2], 0.1);
        robot.load.force = Vector3::new(20.0, -10.0, 30.0);
        robot.load.moment = Vector3::new(2.0, 3.0, -1.0);
        let st = motion(x0, amp, t0);
        let solved = solve_sample_general(&robot, task, &st, guess);
        prop_assume!(solved.is_ok());
        let (sol, _) = solved.unwrap();
        // Ideal: the frictionless audit.
        let mut ideal = robot.clone();
        ideal.friction = robot.friction.scaled(0.0);
        let (sol0, _) = solve_sample_general(&ideal, task, &st, guess).unwrap();
        let a0 = audit_sample(&ideal, &sol0);
        prop_assert!(a0.relative <= 1e-9, "ideal audit {a0:?}");
        prop_assert!(a0.energy_rate.abs() > 1e-6, "{a0:?}");
        if let Ok(f) = &sol.friction {
            let au = audit_sample(&robot, &sol);
            prop_assert!(au.relative <= 1e-9, "friction audit {au:?}");
            for p in sol.law.velocities.joint_powers(&f.loads) {
                prop_assert!(p <= 1e-15, "{p}");
            }
            // The normals used are those of the reactions they produce (fixed point).
            let n2 = f.reactions.normals().to_array();
            let n1 = f.normals.to_array();
            for j in 0..9 {
                prop_assert!((n1[j] - n2[j]).abs() <= 1e-9 * n2.iter().fold(1.0f64, |m, v| m.max(v.abs())));
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7e57_0001), ..ProptestConfig::default() })]

    /// Newton–Euler (dense 42 × 42 with revolute moments ⟂ a_n) = Lagrange (hyper-dual AD in
    /// the task coordinates, parasitic coordinates eliminated in the dual type) to 1e-9
    /// relative on random general robots with full inertia tensors and off-centre COMs, for
    /// each choice of task coordinates; ideal and with the coupled friction loads.
    #[test]
    fn newton_euler_equals_lagrange_on_general_robots(
        base in prop::array::uniform3((0.25f64..0.4, -0.2f64..0.2)),
        plat in prop::array::uniform3((0.1f64..0.18, -0.2f64..0.2, -0.03f64..0.03)),
        p0 in (-0.02f64..0.02, -0.02f64..0.02, 0.4f64..0.55, -0.15f64..0.15, -0.15f64..0.15, -0.15f64..0.15),
        dirs in prop::array::uniform3((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)),
        inertia in prop::array::uniform6(-0.3f64..0.3),
        which in 0usize..4,
        t0 in 0.0f64..3.0,
    ) {
        let built = general_robot(base, plat, p0, dirs, which, t0);
        prop_assume!(built.is_some());
        let (mut robot, task, x0, amp, guess) = built.unwrap();
        let a = Matrix3::new(inertia[0], inertia[1], inertia[2], 0.0, inertia[3], inertia[4], 0.0, 0.0, inertia[5]);
        robot.platform.inertia = Matrix3::from_diagonal(&Vector3::new(0.03, 0.02, 0.04)) + 0.01 * a.transpose() * a;
        robot.base.inertia = Matrix3::from_diagonal(&Vector3::new(0.05, 0.05, 0.01)) + 0.01 * a * a.transpose();
        robot.rod.inertia = Matrix3::new(0.02, 0.001, -0.002, 0.001, 0.018, 0.0005, -0.002, 0.0005, 0.005);
        robot.platform.com = Vector3::new(0.01, -0.015, 0.02);
        robot.load.force = Vector3::new(20.0, -10.0, 30.0);
        robot.load.moment = Vector3::new(2.0, 3.0, -1.0);
        let st = motion(x0, amp, t0);
        let solved = solve_sample_general(&robot, task, &st, guess);
        prop_assume!(solved.is_ok());
        let (sol, _) = solved.unwrap();
        let tau_ne = sol.ideal.drive();
        let tl = drive_forces_general(&robot, task, &st, guess, &rps3::friction::FrictionLoads::zero());
        prop_assume!(tl.is_ok());
        let tl = tl.unwrap();
        let rel = (tl - tau_ne).amax() / tau_ne.amax();
        prop_assert!(rel <= 1e-9, "ideal: NE {tau_ne} Lagrange {tl} rel {rel:e} ({})", task.names());
        if let Ok(f) = &sol.friction {
            let tau_f = f.reactions.drive();
            let tlf = drive_forces_general(&robot, task, &st, guess, &f.loads).unwrap();
            let rel = (tlf - tau_f).amax() / tau_f.amax();
            prop_assert!(rel <= 1e-9, "friction: NE {tau_f} Lagrange {tlf} rel {rel:e}");
        }
    }
}

/// A random general robot assembled at the full pose p0 (axes normal to each leg there,
/// otherwise in the random directions `dirs`), task coordinates number `which`, a smooth
/// motion about p0 continued to t0: (robot, task, x0, amplitudes, parasitic guess at t0).
#[allow(clippy::type_complexity)]
fn general_robot(
    base: [(f64, f64); 3],
    plat: [(f64, f64, f64); 3],
    p0: (f64, f64, f64, f64, f64, f64),
    dirs: [(f64, f64, f64); 3],
    which: usize,
    t0: f64,
) -> Option<(Robot, TaskCoordinates, Vector3<f64>, Vector3<f64>, [f64; 3])> {
    let (mut robot, pose0) =
        random_robot::assembled_at(base, plat, [p0.0, p0.1, p0.2, p0.3, p0.4, p0.5], dirs)?;
    robot.trajectory = None;
    let task = random_robot::task_number(which);
    let p0a = pose0.to_array();
    let x0 = Vector3::from_fn(|i, _| pose0.get(task.0[i]));
    let mut guess = task.parasitic_indices().map(|k| p0a[k]);
    let amp = Vector3::from_fn(|i, _| if task.0[i].is_angle() { 0.02 } else { 0.005 });
    for i in 0..=10 {
        let st = motion(x0, amp, t0 * i as f64 / 10.0);
        let s = solve(&robot.geometry, task, &st, guess).ok()?;
        if s.cond > 1e3 {
            return None;
        }
        guess = task.parasitic_indices().map(|k| s.full.pos[k]);
    }
    Some((robot, task, x0, amp, guess))
}

/// Tangent layout at regular poses of (z, roll, pitch): each leg's constraint wrench is one
/// force along a_n through S_n, and the three have rank 3 (docs/model.md §10); the paper's
/// parallel layout has rank 2 (docs/model.md §4b).
#[test]
fn tangent_layout_constraint_wrenches_have_rank_three() {
    let robot = random_robot::tangent_robot(0.3, 0.12);
    let lc = robot.geometry.characteristic_length();
    let mut checked = 0;
    for (z, roll, pitch) in [(0.45, 0.0, 0.0), (0.4, 0.1, -0.05), (0.5, -0.2, 0.15)] {
        let st = State {
            pos: Vector3::new(z, roll, pitch),
            vel: Vector3::zeros(),
            acc: Vector3::zeros(),
        };
        let (kin, _) =
            inverse_kinematics_general(&robot, TaskCoordinates::HEAVE_ROLL_PITCH, &st, [0.0; 3])
                .unwrap();
        let m = rps3::statics::mobility::mobility_at(&robot, &kin).unwrap();
        assert_eq!(m.constraint_rank, 3, "{:?}", m.constraint_singular_values);
        for n in 0..3 {
            let w = &m.legs[n].constraint_wrenches;
            assert_eq!(w.len(), 1, "leg {n}");
            let a = robot.geometry.revolute_axes[n];
            let want = rps3::statics::screw::Wrench::force(a, kin.legs[n].s, kin.o2);
            // Parallel as non-dimensional six-vectors (f; m/L_c).
            let v = |w: &rps3::statics::screw::Wrench| {
                nalgebra::SVector::<f64, 6>::from_iterator(
                    w.f.iter().copied().chain(w.m.iter().map(|x| x / lc)),
                )
            };
            let (g, h) = (v(&w[0]).normalize(), v(&want).normalize());
            assert!((g.dot(&h).abs() - 1.0).abs() < 1e-12, "leg {n}: {g} vs {h}");
        }
        checked += 1;
    }
    assert_eq!(checked, 3);
    // The paper's layout: rank 2.
    let paper = preset("zhang2018").unwrap();
    let k = inverse_kinematics(&paper, &State::at_rest(rps3::Pose::new(0.0, 0.505, 1.2)));
    assert_eq!(
        rps3::statics::mobility::mobility_at(&paper, &k)
            .unwrap()
            .constraint_rank,
        2
    );
}
