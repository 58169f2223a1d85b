//! Regularized stiction (docs/model.md §11): at rest under constant forces inside the static
//! cones the smooth law creeps (no true sticking) — the creep is reported — and it tends to the
//! exact model's standstill as v_s → 0: the creep falls in proportion to v_s. Beyond the cones
//! the regularized motion converges to the exact model's (breakaway, P2 and P3 stuck) as
//! v_s → 0.

use nalgebra::Vector3;
use rps3::dynamics::forward_drive::Drive;
use rps3::dynamics::forward_run::{Settings, Stiction};
use rps3::integrate::Tolerances;
use rps3::model::presets::preset;

#[path = "common/at_rest.rs"]
mod at_rest;
use at_rest::{locked_rest, rest_pose, start_at_rest};

#[test]
fn creep_vanishes_as_the_transition_velocity_goes_to_zero() {
    let mut r = preset("zhang2018-regular").unwrap();
    for c in rps3::model::JointClass::ALL {
        r.friction.class_mut(c).stiction = 0.15;
    }
    let x0 = rest_pose();
    let (tau_b, np) = locked_rest(&r);
    let d = Vector3::new(0.5 * 0.15 * np[0], 0.0, 0.0);
    let drive = Drive::Constant(tau_b + d);
    let duration = 0.05;
    let creep = |vs: f64| {
        let settings = Settings {
            stiction: Stiction::Regularized {
                transition_velocity: vs,
            },
            tol: Tolerances {
                rtol: 1e-8,
                atol: 1e-12,
            },
            max_step: f64::INFINITY,
        };
        let mut sim = start_at_rest(&r, &drive, settings);
        sim.advance_to(duration, &drive).unwrap();
        let c = (sim.y().fixed_rows::<3>(0) - x0).amax();
        eprintln!(
            "v_s = {vs:e} m/s: creep {c:.3e} m/rad over {duration} s ({} steps)",
            sim.steps
        );
        c
    };
    let (c1, c2, c3) = (creep(1e-2), creep(1e-3), creep(1e-4));
    assert!(c1 > 0.0, "the smooth law creeps");
    // Creep speed ≈ v_s·F/(μ_s N): linear in v_s.
    assert!(c2 < 0.2 * c1 && c3 < 0.2 * c2, "{c1} {c2} {c3}");
    // The exact model does not move at all (tests/forward_stiction.rs: ≤ 1e-9 m over 1 s).
    let mut sim = start_at_rest(&r, &drive, Settings::default());
    sim.advance_to(duration, &drive).unwrap();
    assert!((sim.y().fixed_rows::<3>(0) - x0).amax() <= 1e-12);
}

/// `(robot, settings, drive, duration) => X at the end`, from the locked rest.
fn end_pose(
    r: &rps3::model::Robot,
    settings: Settings,
    drive: &Drive,
    duration: f64,
) -> (Vector3<f64>, usize) {
    let mut sim = start_at_rest(r, drive, settings);
    sim.advance_to(duration, drive).unwrap();
    (sim.y().fixed_rows::<3>(0).into_owned(), sim.steps)
}

#[test]
fn regularized_motion_converges_to_the_exact_model() {
    // Passive joints without Coulomb friction: beyond the cone of P1 only P1 slips in the exact
    // model, P2 and P3 stay stuck (in the regularized one they creep).
    let mut r = preset("zhang2018-regular").unwrap();
    for c in rps3::model::JointClass::ALL {
        r.friction.class_mut(c).stiction = 0.15;
    }
    r.friction.revolute = rps3::model::ClassFriction::new(0.0, 0.0);
    r.friction.spherical = rps3::model::ClassFriction::new(0.0, 0.0);
    let x0 = rest_pose();
    let (tau_b, np) = locked_rest(&r);
    let drive = Drive::Constant(tau_b + Vector3::new(1.5 * 0.15 * np[0], 0.0, 0.0));
    let duration = 0.02;
    let tol = Tolerances {
        rtol: 1e-8,
        atol: 1e-12,
    };
    let (exact, steps) = end_pose(
        &r,
        Settings {
            tol,
            ..Settings::default()
        },
        &drive,
        duration,
    );
    let moved = (exact - x0).amax();
    eprintln!("exact: moved {moved:.4e} m/rad in {duration} s ({steps} steps)");
    assert!(moved > 1e-5, "P1 slips");
    let mut last = f64::INFINITY;
    for vs in [1e-2, 1e-3, 1e-4] {
        let (x, steps) = end_pose(
            &r,
            Settings {
                stiction: Stiction::Regularized {
                    transition_velocity: vs,
                },
                tol,
                max_step: f64::INFINITY,
            },
            &drive,
            duration,
        );
        let d = (x - exact).amax();
        eprintln!(
            "v_s = {vs:e} m/s: |X_reg − X_exact| = {d:.3e} m/rad ({:.2} % of the motion, {steps} \
             steps)",
            100.0 * d / moved
        );
        assert!(d < 0.5 * last, "v_s = {vs}: {d} vs {last}");
        last = d;
    }
    assert!(last < 0.05 * moved);
}
