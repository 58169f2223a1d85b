//! A genuinely jammed case (docs/model.md §11, §11.2): a configuration where no consistent
//! stick/slip mode exists. `zhang2018-near-singular` (S1 dropped only 0.05 m: near a
//! constraint singularity, where the reactions per unit of friction are large) moving along its
//! trajectory, every joint sliding (no joint at zero speed: the only admissible mode is the
//! sliding one), its Coulomb coefficients scaled by k. The sliding mode's normal forces solve
//! N = g(z₀ + k Y₁ N); the loop gain ρ (spectral radius of the map's Jacobian at the solution)
//! grows in proportion to k, and the solution branch from k = 0 ends in a fold where ρ = 1.
//! Beyond the fold no normal-force solution exists, so no mode is consistent: the forward
//! model must stop with jamming at that time, naming the joint (exit 4 through
//! [`rps3::Error::Infeasible`]), neither looping nor returning a state.
//!
//! Analytic reference: like the 1-DOF wedge N = |a − bN|, which has no solution for b ≤ −1,
//! the normals here follow N ≈ (I − k P Y₁)⁻¹ P z₀ (P: the fixed directions of the joints'
//! reaction components), so ρ is linear in k and N has a pole where ρ = 1 (the self-locking
//! limit: infinite normal force), predicted at k* = k₀/ρ(k₀) from one solvable k₀ (k₀ = 2:
//! ρ = 0.855, k* = 2.340). The test requires: solvable at 0.9 k* with ρ within 0.15 of 0.9
//! (measured 0.9000); the largest normal growing like 1/(1 − k/k*), ×8–12 from 0.9 k* to
//! 0.99 k* (measured 1.40e5 → 1.41e6 N, ×10.05; 1.3e4 N without friction); jamming at 1.1 k*
//! and at 4 k*, the reported fold μ*/μ_c = s* giving s*·k = k* to 2 % (measured to 1e-4), at
//! t = 0, joint S1.

use rps3::dynamics::forward_drive::Drive;
use rps3::dynamics::forward_run::{Settings, SimError, Simulator};
use rps3::dynamics::solve::solve_kinematics;
use rps3::kinematics::{inverse_kinematics, TaskCoordinates};
use rps3::model::presets::preset;
use rps3::model::Robot;

/// `k => the simulator started at t = 0 on the trajectory state under the frictionless
/// inverse forces held constant, friction scaled by k`.
fn start(k: f64) -> Result<Simulator, SimError> {
    let r0: Robot = preset("zhang2018-near-singular").unwrap();
    let st = rps3::trajectory::state_at(&r0, 0.0).unwrap();
    let mut r = r0.clone();
    r.friction = r0.friction.scaled(0.0);
    let tau = solve_kinematics(&r, inverse_kinematics(&r, &st))
        .unwrap()
        .ideal
        .drive();
    r.friction = r0.friction.scaled(k);
    Simulator::new(
        &r,
        TaskCoordinates::PAPER,
        Settings::default(),
        0.0,
        &st.pos,
        &st.vel,
        &Drive::Constant(tau),
        [0.0; 3],
    )
}

/// The fold parameter s* = μ*/μ_c in a jamming message.
fn s_star(msg: &str) -> f64 {
    let i = msg.find("μ/μ_c = ").expect(msg) + "μ/μ_c = ".len();
    msg[i..]
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn beyond_the_fold_of_the_sliding_normals_the_forward_run_jams() {
    let k0 = 2.0;
    let sim = start(k0).unwrap();
    assert!(sim.stuck().iter().all(|s| !s), "every joint slides");
    let rho0 = sim.current().fw.loop_gain();
    let k_star = k0 / rho0;
    eprintln!("k0 = {k0}: loop gain {rho0:.4}, predicted fold k* = {k_star:.4}");
    assert!(rho0 > 0.5 && rho0 < 1.0, "{rho0}");
    // Below the fold: solvable, loop gain ≈ 0.9.
    let below = start(0.9 * k_star).unwrap();
    let rho = below.current().fw.loop_gain();
    eprintln!("k = 0.9 k*: loop gain {rho:.4}");
    assert!((rho - 0.9).abs() < 0.15, "{rho}");
    // The normals grow like 1/(1 − k/k*) towards the fold (the self-locking pole of
    // N = |z₀ + k Y₁ N|): from 0.9 k* to 0.99 k* by about 10×.
    let n90 = below.current().fw.normals.amax();
    let n99 = start(0.99 * k_star).unwrap().current().fw.normals.amax();
    let n0 = start(0.0).unwrap().current().fw.normals.amax();
    eprintln!("largest normal: k = 0: {n0:.1} N, 0.9 k*: {n90:.1} N, 0.99 k*: {n99:.1} N");
    assert!((8.0..12.0).contains(&(n99 / n90)), "{}", n99 / n90);
    // Beyond it: jamming at t = 0 naming S1, the fold where predicted.
    for f in [1.1, 4.0] {
        let k = f * k_star;
        let e = match start(k) {
            Ok(_) => panic!("k = {f} k*: a state was returned beyond the fold"),
            Err(e) => e,
        };
        let s = s_star(&e.cause);
        eprintln!(
            "k = {f} k*: {e}; s*·k = {:.4} against k* = {k_star:.4}",
            s * k
        );
        assert!(e.jamming, "{e}");
        assert_eq!(e.t, 0.0);
        assert!(e.cause.contains("joint S1"), "{e}");
        assert!(e.cause.contains("every joint sliding"), "{e}");
        assert!(
            (s * k - k_star).abs() <= 0.02 * k_star,
            "{} vs {k_star}",
            s * k
        );
        assert!(matches!(rps3::Error::from(e), rps3::Error::Infeasible(_)));
    }
}
