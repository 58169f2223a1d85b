//! Exact stiction (docs/model.md §11): at rest under constant forces whose friction demand is
//! inside the static cones the robot does not move (≤ 1e-9 m over 1 s); under a linear force
//! ramp on one leg the prismatic joint breaks away when the needed friction reaches μ_s·N_P
//! (the locked structure's lateral force N_P does not depend on the axial load split) if the
//! passive joints have no Coulomb friction, and later, with every cone holding until then, if
//! they do (the stuck friction is statically indeterminate: §11.2).

use nalgebra::Vector3;
use rps3::dynamics::forward_drive::Drive;
use rps3::dynamics::forward_run::{Settings, Simulator};
use rps3::model::presets::preset;
use rps3::model::Robot;

#[path = "common/at_rest.rs"]
mod at_rest;
use at_rest::{locked_rest as equilibrium, rest_pose, start_at_rest};

fn robot() -> Robot {
    let mut r = preset("zhang2018-regular").unwrap();
    for c in rps3::model::JointClass::ALL {
        let k = r.friction.class_mut(c);
        k.stiction = 0.15;
    }
    r
}

#[test]
fn at_rest_inside_the_static_cone_the_robot_stays_put() {
    let r = robot();
    let (tau_b, np) = equilibrium(&r);
    // 80 % of each prismatic cone, alternating signs.
    let d = Vector3::new(0.8 * 0.15 * np[0], -0.8 * 0.15 * np[1], 0.8 * 0.15 * np[2]);
    let drive = Drive::Constant(tau_b + d);
    let x0 = rest_pose();
    let mut sim = start_at_rest(&r, &drive, Settings::default());
    assert!(sim.stuck().iter().all(|&s| s), "{:?}", sim.states());
    sim.advance_to(1.0, &drive).unwrap();
    let moved = (sim.y().fixed_rows::<3>(0) - x0).amax();
    eprintln!("moved {moved:.3e} m/rad over 1 s in {} steps", sim.steps);
    assert!(moved <= 1e-9, "{moved}");
    assert!(sim.events.is_empty(), "{:?}", sim.events);
    // 20 % beyond the cone of P1 the passive joints' cones take up the rest (the friction is
    // statically indeterminate, docs/model.md §11.2): still stuck, with every cone holding.
    let drive = Drive::Constant(tau_b + Vector3::new(1.2 * 0.15 * np[0], 0.0, 0.0));
    let sim = start_at_rest(&r, &drive, Settings::default());
    assert!(sim.stuck().iter().all(|&s| s), "{:?}", sim.states());
    assert_cones_hold(&r, sim.current());
    // Three times the cone of P1: beyond every distribution, P1 slips at once.
    let drive = Drive::Constant(tau_b + Vector3::new(3.0 * 0.15 * np[0], 0.0, 0.0));
    let sim = start_at_rest(&r, &drive, Settings::default());
    assert!(!sim.stuck()[3], "{:?}", sim.states());
}

/// Every stuck joint's friction inside its static cone (relative 1e-9), checked from the
/// evaluation's loads and normals, and the platform's acceleration zero.
fn assert_cones_hold(r: &Robot, e: &rps3::dynamics::forward_run::Eval) {
    use rps3::friction::stiction::{cone_coefficients, part};
    let stuck: Vec<usize> = (0..9).collect();
    for j in stuck {
        let (_, mu_s) = cone_coefficients(&r.friction, j);
        let lam = part(&e.fw.loads, j).norm();
        assert!(
            lam <= (1.0 + 1e-9) * mu_s * e.fw.normals[j],
            "joint {j}: |λ| = {lam}, cone {}",
            mu_s * e.fw.normals[j]
        );
    }
    assert!(e.fw.acc.amax() < 1e-9, "{}", e.fw.acc);
}

/// `(robot, ramp rate on leg 1 (N/s), run to) => (simulator, τ_b, N_P)` from the locked rest.
fn ramp(r: &Robot, rate: f64, stop: f64) -> (Simulator, Drive, [f64; 3]) {
    let (tau_b, np) = equilibrium(r);
    let drive = Drive::Table {
        t: vec![0.0, 2.0 * stop],
        tau: vec![tau_b, tau_b + Vector3::new(rate * 2.0 * stop, 0.0, 0.0)],
    };
    let mut sim = start_at_rest(r, &drive, Settings::default());
    sim.advance_to(stop, &drive).unwrap();
    (sim, drive, np)
}

/// Passive joints without Coulomb friction (μ_R = μ_S = 0): the prismatic joints carry the
/// locked structure's friction alone and P1 breaks away exactly when τ_1 − τ_b,1 reaches
/// μ_s N_P1 (N_P1 of the locked structure, independent of the axial load split).
#[test]
fn breakaway_under_a_linear_ramp_at_the_predicted_time() {
    let mut r = robot();
    r.friction.revolute = rps3::model::ClassFriction::new(0.0, 0.0);
    r.friction.spherical = rps3::model::ClassFriction::new(0.0, 0.0);
    let rate = 20.0; // N/s on leg 1
    let (_, np) = equilibrium(&r);
    let t_star = 0.15 * np[0] / rate;
    let (sim, _, _) = ramp(&r, rate, 1.2 * t_star);
    let first = sim
        .events
        .iter()
        .find(|e| e.kind == "slip")
        .expect("a breakaway");
    eprintln!(
        "breakaway of joint {} at {:.12} s, predicted {:.12} s (N_P1 = {:.3} N); events {:?}",
        first.joint, first.t, t_star, np[0], sim.events
    );
    assert_eq!(first.joint, 3, "P1 breaks away first");
    assert!((first.t - t_star).abs() <= 1e-9, "{} vs {t_star}", first.t);
}

/// Coulomb friction in every joint (μ_c = 0.12, μ_s = 0.15). Beyond P1's cone the passive
/// joints' cones take up part of the load (the feasibility correction, docs/model.md §11.2):
/// the robot stays put, every cone holding, until no distribution is found; then P1 breaks
/// away together with the joints of the freed mechanism (a consistent slip mode — formerly
/// reported as jamming), with no jamming and no motion before.
#[test]
fn breakaway_with_passive_friction_after_the_prismatic_cone() {
    let r = robot();
    let rate = 20.0;
    let (_, np) = equilibrium(&r);
    let t_p = 0.15 * np[0] / rate;
    // Past the prismatic-only prediction: stuck, every cone holding, not moving, checked every
    // 10 ms until the breakaway.
    let (mut sim, drive, _) = ramp(&r, rate, 1.1 * t_p);
    let mut checked = 0;
    while sim.events.is_empty() && sim.t() < 2.0 * t_p {
        assert!(sim.stuck().iter().all(|&s| s));
        assert_cones_hold(&r, sim.current());
        assert!((sim.y().fixed_rows::<3>(0) - rest_pose()).amax() <= 1e-9);
        checked += 1;
        let t = sim.t() + 0.01;
        sim.advance_to(t, &drive).unwrap();
    }
    let first = sim
        .events
        .iter()
        .find(|e| e.kind == "slip")
        .expect("a breakaway")
        .clone();
    let slipping: Vec<usize> = sim
        .events
        .iter()
        .filter(|e| e.t == first.t)
        .map(|e| e.joint)
        .collect();
    eprintln!(
        "passive friction on: breakaway at {:.9} s (prismatic cone alone: {:.9} s, ratio {:.4}); \
         joints slipping then {:?}; stuck state checked at {checked} times",
        first.t,
        t_p,
        first.t / t_p,
        slipping,
    );
    assert!(first.t > 1.1 * t_p, "the passive cones add capacity");
    assert!(
        slipping.contains(&3),
        "P1 among the joints that slip: {slipping:?}"
    );
}
