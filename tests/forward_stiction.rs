//! Exact stiction (docs/model.md §11): at rest under constant forces whose friction demand is
//! inside the static cones the robot does not move (≤ 1e-9 m over 1 s); under a linear force
//! ramp on one leg the prismatic joint breaks away when the needed friction reaches μ_s·N_P
//! (the locked structure's lateral force N_P does not depend on the axial load split).

use nalgebra::Vector3;
use rps3::dynamics::forward::{solve, Mode};
use rps3::dynamics::forward_affine::{Affine, LoadVector};
use rps3::dynamics::forward_drive::Drive;
use rps3::dynamics::forward_run::{Settings, Simulator};
use rps3::kinematics::TaskCoordinates;
use rps3::model::presets::preset;
use rps3::model::Robot;

fn robot() -> Robot {
    let mut r = preset("zhang2018-regular").unwrap();
    for c in rps3::model::JointClass::ALL {
        let k = r.friction.class_mut(c);
        k.stiction = 0.15;
    }
    r
}

fn rest_pose() -> Vector3<f64> {
    Vector3::new(0.0, 0.515, 65f64.to_radians())
}

/// τ_b (static equilibrium at rest, no friction) and N_P of the locked structure.
fn equilibrium(r: &Robot) -> (Vector3<f64>, [f64; 3]) {
    let af = Affine::new(
        r,
        TaskCoordinates::PAPER,
        &rest_pose(),
        &Vector3::zeros(),
        [0.0; 3],
    )
    .unwrap();
    let mut modes = [Mode::FREE; 9];
    for m in modes.iter_mut().skip(3).take(3) {
        *m = Mode::Stick;
    }
    let fw = solve(&af, &af.tau_b, &modes, &LoadVector::zeros(), None).unwrap();
    (af.tau_b, [fw.normals[3], fw.normals[4], fw.normals[5]])
}

#[test]
fn at_rest_inside_the_static_cone_the_robot_stays_put() {
    let r = robot();
    let (tau_b, np) = equilibrium(&r);
    // 80 % of each prismatic cone, alternating signs.
    let d = Vector3::new(0.8 * 0.15 * np[0], -0.8 * 0.15 * np[1], 0.8 * 0.15 * np[2]);
    let drive = Drive::Constant(tau_b + d);
    let x0 = rest_pose();
    let mut sim = Simulator::new(
        &r,
        TaskCoordinates::PAPER,
        Settings::default(),
        0.0,
        &x0,
        &Vector3::zeros(),
        &drive,
        [0.0; 3],
    )
    .unwrap();
    assert!(sim.stuck().iter().all(|&s| s), "{:?}", sim.states());
    sim.advance_to(1.0, &drive).unwrap();
    let moved = (sim.y().fixed_rows::<3>(0) - x0).amax();
    eprintln!("moved {moved:.3e} m/rad over 1 s in {} steps", sim.steps);
    assert!(moved <= 1e-9, "{moved}");
    assert!(sim.events.is_empty(), "{:?}", sim.events);
    // Beyond the cone of P1: it slips at once.
    let drive = Drive::Constant(tau_b + Vector3::new(1.2 * 0.15 * np[0], 0.0, 0.0));
    let sim = Simulator::new(
        &r,
        TaskCoordinates::PAPER,
        Settings::default(),
        0.0,
        &x0,
        &Vector3::zeros(),
        &drive,
        [0.0; 3],
    )
    .unwrap();
    assert!(!sim.stuck()[3], "{:?}", sim.states());
}

/// The passive joints without Coulomb friction here (μ_R = μ_S = 0): after the breakaway the
/// freed mechanism's passive joints need no stick/slip decision of their own.
#[test]
fn breakaway_under_a_linear_ramp_at_the_predicted_time() {
    let mut r = robot();
    r.friction.revolute = rps3::model::ClassFriction::new(0.0, 0.0);
    r.friction.spherical = rps3::model::ClassFriction::new(0.0, 0.0);
    let (tau_b, np) = equilibrium(&r);
    let rate = 20.0; // N/s on leg 1
    let t_star = 0.15 * np[0] / rate;
    let t_end = 2.0 * t_star;
    let drive = Drive::Table {
        t: vec![0.0, t_end],
        tau: vec![tau_b, tau_b + Vector3::new(rate * t_end, 0.0, 0.0)],
    };
    let x0 = rest_pose();
    let mut sim = Simulator::new(
        &r,
        TaskCoordinates::PAPER,
        Settings::default(),
        0.0,
        &x0,
        &Vector3::zeros(),
        &drive,
        [0.0; 3],
    )
    .unwrap();
    let stop = t_star * 1.2;
    sim.advance_to(stop, &drive).unwrap();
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
