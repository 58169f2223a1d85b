//! Forward kinematics (docs/model.md §3): IK → FK round trips, completeness of `assembly_modes`
//! against multi-start Newton, mode counts (≤ 6; ≤ 4 for collinear joints), degenerate and
//! singular cases, bad input.

use nalgebra::Vector3;
use proptest::prelude::*;
use rps3::kinematics::forward::*;
use rps3::kinematics::{inverse_kinematics, leg_lengths, Pose, State};
use rps3::model::presets::preset;
use rps3::model::Robot;
use rps3::Error;
use std::f64::consts::{FRAC_PI_2, PI};

/// X => q = ρ(X) − L (paper eq. 7).
fn q_of(robot: &Robot, pose: Pose) -> Vector3<f64> {
    let rho = leg_lengths(robot, pose);
    let l = robot.geometry.zero_lengths;
    Vector3::new(rho[0] - l[0], rho[1] - l[1], rho[2] - l[2])
}

/// Pose distance max(|Δx|, |Δz|, |Δθ mod 2π|) (m and rad).
fn dist(a: &Pose, b: &Pose) -> f64 {
    (a.x - b.x)
        .abs()
        .max((a.z - b.z).abs())
        .max(wrap_angle(a.theta - b.theta).abs())
}

/// Non-dimensional cond(J_q) at a pose (θ column over L_c).
fn cond_at(robot: &Robot, pose: Pose) -> f64 {
    let k = inverse_kinematics(robot, &State::at_rest(pose));
    jacobian_condition(&k.jq, robot.geometry.characteristic_length())
}

/// A robot with every joint in the plane y = 0 (base b_n and platform s_n given in xz), L = 0.
fn planar_robot(b: [[f64; 2]; 3], s: [[f64; 2]; 3]) -> Robot {
    let mut r = preset("zhang2018-regular").unwrap();
    r.geometry.base_joints = std::array::from_fn(|n| Vector3::new(b[n][0], 0.0, b[n][1]));
    r.geometry.platform_joints = std::array::from_fn(|n| Vector3::new(s[n][0], 0.0, s[n][1]));
    r.geometry.zero_lengths = [0.0; 3];
    // q is the whole leg length here: the preset's stroke (about its own zero lengths) does
    // not apply.
    r.geometry.stroke = None;
    r
}

/// Every mode reproduces q to 1e-10 m, θ is in (−π, π], they are sorted by θ and distinct.
fn check_modes(robot: &Robot, q: &Vector3<f64>, modes: &[Pose]) {
    for m in modes {
        let r = drive_residual(robot, q, *m);
        assert!(r.amax() <= 1e-10, "mode {m:?} residual {r:?}");
        // Independent of drive_residual: through leg_lengths directly.
        assert!((q_of(robot, *m) - q).amax() <= 1e-10);
        assert!(m.theta > -PI && m.theta <= PI);
    }
    for w in modes.windows(2) {
        assert!(w[0].theta <= w[1].theta, "not sorted: {modes:?}");
        assert!(dist(&w[0], &w[1]) > 1e-9, "duplicate: {modes:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// zhang2018-regular: IK → forward_newton from a guess a few mm / degrees off recovers the
    /// pose; the true pose is one of assembly_modes; every mode reproduces q; at most 6 modes.
    #[test]
    fn regular_round_trip(
        x in -0.05f64..0.05, z in 0.45f64..0.6, th_deg in 50f64..80.0,
        dx in -0.004f64..0.004, dz in -0.004f64..0.004, dth in -3f64..3.0,
    ) {
        let robot = preset("zhang2018-regular").unwrap();
        let truth = Pose::new(x, z, th_deg.to_radians());
        let q = q_of(&robot, truth);
        let guess = Pose::new(x + dx, z + dz, (th_deg + dth).to_radians());
        let modes = assembly_modes(&robot, &q);
        prop_assert!(!modes.is_empty() && modes.len() <= 6, "{} modes", modes.len());
        check_modes(&robot, &q, &modes);
        prop_assert!(modes.iter().any(|m| dist(m, &truth) <= 1e-10), "truth {truth:?} not in {modes:?}");
        let got = forward_newton(&robot, &q, guess).unwrap();
        prop_assert!(drive_residual(&robot, &q, got).amax() <= RESIDUAL_TOL);
        // Newton recovers the true pose when the guess is clearly in its neighbourhood: no
        // other mode within twice the guess error (near x = 0.05, θ = 80° a second mode sits
        // only 3.5° away, and a guess 3° off may legitimately converge to it).
        let lc = robot.geometry.characteristic_length();
        let d = |a: &Pose, b: &Pose| (a.x - b.x).abs().max((a.z - b.z).abs()).max(lc * wrap_angle(a.theta - b.theta).abs());
        let d_true = d(&guess, &truth);
        let d_other = modes.iter().filter(|m| dist(m, &truth) > 1e-10).map(|m| d(&guess, m)).fold(f64::MAX, f64::min);
        let cond = cond_at(&robot, truth);
        if d_other > 2.0 * d_true {
            // Pose error ≲ cond × round-off of ρ (≈ 1e-16 m): 1e-10 covers cond up to 1e5.
            prop_assert!(dist(&got, &truth) <= 1e-10_f64.max(1e-15 * cond), "{got:?} vs {truth:?}, cond {cond}");
        } else {
            prop_assert!(modes.iter().any(|m| dist(m, &got) <= 1e-9), "Newton gave {got:?}, not a mode");
        }
        // mode_near returns a mode at least as near to the guess as the true pose.
        let near = mode_near(&robot, &q, guess).unwrap();
        prop_assert!(modes.iter().any(|m| dist(m, &near) <= 1e-12));
        prop_assert!(d(&guess, &near) <= d_true + 1e-12);
        if d_other > d_true {
            prop_assert!(dist(&near, &truth) <= 1e-10);
        }
    }

    /// The paper's robot (collinear joints, det A ≡ 0): at most 4 modes, mirror pairs
    /// (x, z, θ) ↔ (x, −z, π − θ), the true pose among them (θ ≠ 90°).
    #[test]
    fn paper_robot_modes(x in -0.05f64..0.05, z in 0.45f64..0.6, th_deg in 50f64..130.0) {
        prop_assume!((th_deg - 90.0).abs() > 0.5);
        let robot = preset("zhang2018").unwrap();
        let truth = Pose::new(x, z, th_deg.to_radians());
        let q = q_of(&robot, truth);
        let modes = assembly_modes(&robot, &q);
        prop_assert!(!modes.is_empty() && modes.len() <= 4, "{} modes: {modes:?}", modes.len());
        check_modes(&robot, &q, &modes);
        prop_assert!(modes.iter().any(|m| dist(m, &truth) <= 1e-10), "truth {truth:?} not in {modes:?}");
        for m in &modes {
            let mirror = Pose::new(m.x, -m.z, wrap_angle(PI - m.theta));
            prop_assert!(modes.iter().any(|o| dist(o, &mirror) <= 1e-9), "no mirror of {m:?}");
        }
    }
}

/// Multi-start Newton from a grid of guesses (an independent route to the modes) finds only
/// poses that `assembly_modes` lists — and, for a 6-mode robot, all six of them.
#[test]
fn modes_complete_against_multistart_newton() {
    // A 6-mode planar 3-RPR found by random search over geometries (the search is not part of
    // the suite); its count is checked here by a second method.
    let robot = planar_robot(
        [
            [0.0, 0.0],
            [-0.4603386998440493, 0.07125772899322902],
            [-0.8718463767423819, 0.0781930247071485],
        ],
        [
            [-0.31105951796003384, -0.0965226664103368],
            [0.31536875950585297, -0.3170608628263806],
            [0.028328455896743154, 0.29675997759875894],
        ],
    );
    let q = Vector3::new(0.6103884103560485, 0.8541033956621354, 0.7870896965892661);
    let cases = [
        (robot, q),
        {
            let r = preset("zhang2018-regular").unwrap();
            let q = q_of(&r, Pose::new(0.02, 0.5, 60f64.to_radians()));
            (r, q)
        },
        {
            let r = preset("zhang2018").unwrap();
            let q = q_of(&r, Pose::new(-0.03, 0.55, 75f64.to_radians()));
            (r, q)
        },
    ];
    for (i, (robot, q)) in cases.iter().enumerate() {
        let modes = assembly_modes(robot, q);
        check_modes(robot, q, &modes);
        let mut found: Vec<Pose> = Vec::new();
        for ix in -4..=4 {
            for iz in -4..=4 {
                for it in 0..16 {
                    let g = Pose::new(
                        0.25 * ix as f64,
                        0.25 * iz as f64,
                        -PI + PI / 8.0 * it as f64,
                    );
                    if let Ok(p) = forward_newton(robot, q, g) {
                        assert!(
                            modes.iter().any(|m| dist(m, &p) <= 1e-8),
                            "case {i}: Newton found {p:?}, not in {modes:?}"
                        );
                        if !found.iter().any(|f| dist(f, &p) <= 1e-8) {
                            found.push(p);
                        }
                    }
                }
            }
        }
        if i == 0 {
            assert_eq!(modes.len(), 6, "{modes:?}");
            assert_eq!(found.len(), 6, "multi-start found {found:?}");
        } else {
            assert_eq!(
                found.len(),
                modes.len(),
                "case {i}: multistart {found:?} vs {modes:?}"
            );
        }
    }
}

/// Random planar 3-RPR geometries: never more than 6 modes, always an even number (real roots
/// of the degree-6 polynomial), the true pose always found.
#[test]
fn random_planar_robots_at_most_six_modes() {
    let mut seed = 0x2545F4914F6CDD1Du64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut hist = [0usize; 7];
    for _ in 0..400 {
        let b = [
            [0.0, 0.0],
            [rnd() * 2.0 - 1.0, rnd() * 2.0 - 1.0],
            [rnd() * 2.0 - 1.0, rnd() * 2.0 - 1.0],
        ];
        let s = [
            [rnd() - 0.5, rnd() - 0.5],
            [rnd() - 0.5, rnd() - 0.5],
            [rnd() - 0.5, rnd() - 0.5],
        ];
        let robot = planar_robot(b, s);
        let truth = Pose::new(rnd() - 0.5, rnd() - 0.5, (rnd() * 2.0 - 1.0) * 3.1);
        let q = q_of(&robot, truth);
        let modes = assembly_modes(&robot, &q);
        assert!(
            modes.len() <= 6 && modes.len().is_multiple_of(2),
            "{} modes",
            modes.len()
        );
        check_modes(&robot, &q, &modes);
        let cond = cond_at(&robot, truth);
        let tol = 1e-9_f64.max(1e-14 * cond);
        assert!(
            modes.iter().any(|m| dist(m, &truth) <= tol),
            "truth {truth:?} (cond {cond:.2e}) not in {modes:?}"
        );
        hist[modes.len()] += 1;
    }
    // Random geometries do reach 6 (about 6 % in this family) and also give 2 and 4.
    assert!(hist[6] > 0 && hist[4] > 0 && hist[2] > 0, "{hist:?}");
}

/// Collinear base and platform joints with S1 *not* at the platform's midpoint: det A(θ) = 0
/// only at θ = ±90°, where the pose lies; the line–circle branch must find it to full precision.
#[test]
fn isolated_degenerate_theta_is_handled() {
    let robot = planar_robot(
        [[0.0, 0.0], [0.45, 0.0], [-0.45, 0.0]],
        [[0.05, 0.0], [0.15, 0.0], [-0.15, 0.0]],
    );
    for &(x, z) in &[(0.0, 0.5), (0.02, 0.52), (-0.04, 0.47)] {
        let truth = Pose::new(x, z, FRAC_PI_2);
        let q = q_of(&robot, truth);
        let modes = assembly_modes(&robot, &q);
        assert!(modes.len() <= 4, "{modes:?}");
        check_modes(&robot, &q, &modes);
        assert!(cond_at(&robot, truth) < 1e6);
        assert!(
            modes.iter().any(|m| dist(m, &truth) <= 1e-10),
            "truth {truth:?} not in {modes:?}"
        );
    }
}

/// The paper's own trajectory (θ = 90°) is a type-II singularity at every pose (docs/model.md §4a):
/// the true pose is a double root; it is still found (to √ε-level accuracy) and every mode
/// reproduces q; Newton near it converges or fails with a message naming cond(J_q).
#[test]
fn paper_trajectory_on_type_two_singularity() {
    let robot = preset("zhang2018").unwrap();
    for i in 0..5 {
        let t = 0.2 * i as f64;
        let truth = Pose::new(
            0.005 * (2.0 * PI * t).sin(),
            0.505 + 0.01 * (2.0 * PI * t).cos(),
            FRAC_PI_2,
        );
        assert!(cond_at(&robot, truth) > 1e12);
        let q = q_of(&robot, truth);
        let modes = assembly_modes(&robot, &q);
        assert!(!modes.is_empty() && modes.len() <= 4, "{modes:?}");
        check_modes(&robot, &q, &modes);
        assert!(
            modes.iter().any(|m| dist(m, &truth) <= 1e-6),
            "t={t}: truth {truth:?} not in {modes:?}"
        );
        let guess = Pose::new(truth.x + 0.002, truth.z - 0.002, truth.theta + 0.02);
        match forward_newton(&robot, &q, guess) {
            Ok(p) => assert!(drive_residual(&robot, &q, p).amax() <= RESIDUAL_TOL),
            Err(e) => assert!(e.to_string().contains("cond(J_q)"), "{e}"),
        }
    }
}

/// Bad input: unreachable q, non-finite q or guess, stroke limits — errors, never panics.
#[test]
fn bad_input_is_an_error_not_a_panic() {
    let limited_preset = preset("zhang2018-regular").unwrap();
    let guess = Pose::new(0.0, 0.5, 65f64.to_radians());
    // The preset's stroke [−0.3, 0.3] m refuses q = −0.4 m first, naming the leg; the
    // unreachable and negative-length paths below are those of the same robot without it.
    let short = Vector3::new(-0.4, -0.4, -0.4);
    let e = forward_newton(&limited_preset, &short, guess).unwrap_err();
    assert!(
        e.to_string().contains("leg 1") && e.to_string().contains("stroke"),
        "{e}"
    );
    assert!(assembly_modes(&limited_preset, &short).is_empty());
    let mut robot = limited_preset.clone();
    robot.geometry.stroke = None;
    // Legs far too short to span the base: no mode, Newton fails naming residual and cond.
    assert!(assembly_modes(&robot, &short).is_empty());
    let e = forward_newton(&robot, &short, guess).unwrap_err();
    assert!(
        matches!(e, Error::Infeasible(_)) && e.to_string().contains("cond(J_q)"),
        "{e}"
    );
    assert!(matches!(
        mode_near(&robot, &short, guess),
        Err(Error::Infeasible(_))
    ));
    // Negative leg length.
    let e = forward_newton(&robot, &Vector3::new(0.0, 0.0, -1.0), guess).unwrap_err();
    assert!(e.to_string().contains("leg 3"), "{e}");
    // Not finite.
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(forward_newton(&robot, &nan, guess)
        .unwrap_err()
        .to_string()
        .contains("leg 1"));
    assert!(assembly_modes(&robot, &nan).is_empty());
    let q = q_of(&robot, guess);
    assert!(forward_newton(&robot, &q, Pose::new(f64::INFINITY, 0.5, 1.0)).is_err());
    assert!(forward_newton(&robot, &Vector3::new(f64::INFINITY, 0.0, 0.0), guess).is_err());
    // Stroke limits on q.
    let mut limited = robot.clone();
    limited.geometry.stroke = Some([-0.01, 0.01]);
    let q_out = q_of(&limited, Pose::new(0.0, 0.58, 65f64.to_radians()));
    let e = forward_newton(&limited, &q_out, guess).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("stroke") && msg.contains("leg"), "{msg}");
    assert!(assembly_modes(&limited, &q_out).is_empty());
    // A degenerate robot (every joint at one point: infinitely many modes) returns no panic.
    let point = planar_robot([[0.0, 0.0]; 3], [[0.0, 0.0]; 3]);
    let _ = assembly_modes(&point, &Vector3::new(0.5, 0.5, 0.5));
    let _ = forward_newton(&point, &Vector3::new(0.5, 0.5, 0.5), guess);
}

/// A guess on the paper robot's type-II singularity (θ = 90°, J_q singular) cannot give a
/// Newton step: the error says so and names the residual and cond(J_q); mode_near still works.
#[test]
fn singular_guess_is_reported() {
    let robot = preset("zhang2018").unwrap();
    let truth = Pose::new(0.01, 0.52, 80f64.to_radians());
    let q = q_of(&robot, truth);
    let guess = Pose::new(0.0, 0.5, FRAC_PI_2);
    let e = forward_newton(&robot, &q, guess).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::Infeasible(_)), "{msg}");
    assert!(
        msg.contains("singular")
            && msg.contains("cond(J_q)")
            && msg.contains("max |ρ(X) − ρ_target|"),
        "{msg}"
    );
    let near = mode_near(&robot, &q, guess).unwrap();
    assert!(drive_residual(&robot, &q, near).amax() <= 1e-10);
    // A guess near the truth converges to it to round-off.
    let got = forward_newton(&robot, &q, Pose::new(0.012, 0.518, 79f64.to_radians())).unwrap();
    assert!(dist(&got, &truth) <= 1e-12, "{got:?}");
}
