//! Property tests of Lagrange's equations (src/dynamics/lagrange.rs) against the body-kinematics
//! energies (src/dynamics/energy.rs) at random states of `zhang2018-regular` (docs/model.md §5, §7).

use nalgebra::Vector3;
use proptest::prelude::*;
use rps3::dynamics::energy::{
    kinetic_energy, kinetic_energy_rate, potential_energy, potential_energy_rate,
};
use rps3::dynamics::lagrange::{
    drive_forces, energies_generic, euler_lagrange, lagrange_terms, mass_matrix,
};
use rps3::friction::FrictionLoads;
use rps3::kinematics::inverse_kinematics;
use rps3::model::presets::preset;
use rps3::{Robot, State};

fn robot() -> Robot {
    preset("zhang2018-regular").unwrap()
}

/// Random states around the regular variant's workspace: x ±5 cm, z 0.40–0.60 m,
/// θ 55°–75°, speeds up to 0.5 m/s and 1 rad/s, accelerations up to 5 m/s² and 10 rad/s².
fn states() -> impl Strategy<Value = State> {
    (
        (-0.05f64..0.05, 0.40f64..0.60, 55f64..75.0),
        (-0.5f64..0.5, -0.5f64..0.5, -1.0f64..1.0),
        (-5.0f64..5.0, -5.0f64..5.0, -10.0f64..10.0),
    )
        .prop_map(|(p, v, a)| State {
            pos: Vector3::new(p.0, p.1, p.2.to_radians()),
            vel: Vector3::new(v.0, v.1, v.2),
            acc: Vector3::new(a.0, a.1, a.2),
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// EL·Ẋ = dT/dt + dV/dt (T homogeneous quadratic in Ẋ), with the rates from the body
    /// kinematics, relative 1e-10 of the largest power term.
    #[test]
    fn power_balance(s in states()) {
        let r = robot();
        let k = inverse_kinematics(&r, &s);
        let el = euler_lagrange(&r, &s);
        let lhs = el.dot(&s.vel);
        let (dt, dv) = (kinetic_energy_rate(&r, &k), potential_energy_rate(&r, &k));
        let scale = (0..3).map(|i| (el[i] * s.vel[i]).abs()).fold(dt.abs().max(dv.abs()), f64::max);
        prop_assert!((lhs - (dt + dv)).abs() <= 1e-10 * scale, "{} vs {} (scale {})", lhs, dt + dv, scale);
    }

    /// M symmetric positive definite; ½ ẊᵀMẊ = T.
    #[test]
    fn mass_matrix_spd(s in states()) {
        let r = robot();
        let m = mass_matrix(&r, &s.pos);
        prop_assert!((m - m.transpose()).amax() <= 1e-14 * m.amax());
        let eig = m.symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0, "eigenvalues {:?}", eig);
        let t = kinetic_energy(&r, &inverse_kinematics(&r, &s));
        prop_assert!((0.5 * s.vel.dot(&(m * s.vel)) - t).abs() <= 1e-12 * t.max(1e-300));
    }

    /// The generic energies evaluated at f64 equal the body-kinematics energies (1e-12).
    #[test]
    fn generic_energies_equal_body_energies(s in states()) {
        let r = robot();
        let k = inverse_kinematics(&r, &s);
        let (t, v) = energies_generic::<f64>(&r, &s.pos, &s.vel);
        let (tk, vk) = (kinetic_energy(&r, &k), potential_energy(&r, &k));
        prop_assert!((t - tk).abs() <= 1e-12 * tk.max(1e-300), "{} vs {}", t, tk);
        prop_assert!((v - vk).abs() <= 1e-12 * vk.abs(), "{} vs {}", v, vk);
    }

    /// EL = M Ẍ + velocity terms + gravity, and EL is affine in Ẍ with slope M.
    #[test]
    fn euler_lagrange_affine_in_acceleration(s in states()) {
        let r = robot();
        let lt = lagrange_terms(&r, &s.pos, &s.vel);
        let el = euler_lagrange(&r, &s);
        prop_assert!((lt.euler_lagrange(&s.acc) - el).norm() <= 1e-11 * el.norm());
        let s0 = State { acc: Vector3::zeros(), ..s };
        let el0 = euler_lagrange(&r, &s0);
        prop_assert!(((el - el0) - lt.mass * s.acc).norm() <= 1e-10 * el.norm().max(el0.norm()));
    }

    /// Drive-force power: τ·q̇ = (EL − Q_W)·Ẋ without friction, away from singularities.
    #[test]
    fn drive_power(s in states()) {
        let r = robot();
        let k = inverse_kinematics(&r, &s);
        let tau = drive_forces(&r, &s, &FrictionLoads::zero()).unwrap();
        let qd = k.jq * s.vel;
        let el = euler_lagrange(&r, &s);
        let qw = rps3::dynamics::lagrange::load_generalized_force(&r);
        let p = (el - qw).dot(&s.vel);
        let scale = (0..3).map(|n| (tau[n] * qd[n]).abs()).fold(p.abs(), f64::max);
        prop_assert!((tau.dot(&qd) - p).abs() <= 1e-9 * scale.max(1e-300));
    }
}

/// Time per `euler_lagrange` call (printed; run with `--nocapture`). No timed assertion.
#[test]
fn euler_lagrange_timing() {
    let r = robot();
    let n = 20_000;
    let mut acc = Vector3::zeros();
    let t0 = std::time::Instant::now();
    for i in 0..n {
        let t = i as f64 / n as f64;
        let s = State {
            pos: Vector3::new(0.005 * t.sin(), 0.505 + 0.01 * t.cos(), 65f64.to_radians()),
            vel: Vector3::new(0.03, -0.02, 0.1),
            acc: Vector3::new(0.1, 0.2, -0.3),
        };
        acc += euler_lagrange(&r, &s);
    }
    let dt = t0.elapsed();
    assert!(acc.iter().all(|a| a.is_finite()));
    println!(
        "euler_lagrange: {:.2} µs per call ({} calls)",
        dt.as_secs_f64() * 1e6 / n as f64,
        n
    );
}
