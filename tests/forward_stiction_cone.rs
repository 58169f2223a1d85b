//! The cone test of exact stiction at its tolerance (docs/model.md §11, §11.2): a stuck joint
//! whose needed friction is just inside μ_s·N stays stuck, just outside it breaks away, at the
//! relative margins ε = 1e-9 (the size of the cone tolerance, [`CONE_TOL`]) and 1e-3.
//!
//! Analytic reference: `zhang2018-regular` at rest in the locked pose, μ_s = 0.15 in the
//! prismatic joints and no Coulomb friction in the passive ones, so the stuck prismatic joints
//! carry the locked structure's friction alone: with τ = τ_b + F e₁ the friction P1 needs is
//! exactly F (τ_b the frictionless static forces) and its cone is C = μ_s N_P1, N_P1 the
//! locked structure's lateral force, which does not depend on the axial load
//! (tests/forward_stiction.rs). So
//! - F = (1 − ε) C held constant: P1 stays stuck for 1 s (no event, no motion > 1e-9 m);
//! - F = (1 + ε) C held constant: P1 slips at t = 0;
//! - F(t) = (1 − ε) C + r t (r = 20 N/s): P1 breaks away at t* = ε C / r (1e-9: ≈ 2e-9 s,
//!   1e-3: ≈ 2e-3 s), to the event bracket plus the round-off of the switching function
//!   μ_s N − |λ| (≈ 1e-13 N, i.e. 1e-14 s at this rate): tested to 1e-11 s.

use nalgebra::Vector3;
use rps3::dynamics::forward_drive::Drive;
use rps3::dynamics::forward_run::{Settings, Simulator};
use rps3::friction::stiction_search::CONE_TOL;
use rps3::model::presets::preset;
use rps3::model::{ClassFriction, Robot};

#[path = "common/at_rest.rs"]
mod at_rest;
use at_rest::{locked_rest, rest_pose, start_at_rest};

const MU_S: f64 = 0.15;
/// Ramp rate on leg 1, N/s.
const RATE: f64 = 20.0;

fn robot() -> Robot {
    let mut r = preset("zhang2018-regular").unwrap();
    r.friction.prismatic.stiction = MU_S;
    r.friction.revolute = ClassFriction::new(0.0, 0.0);
    r.friction.spherical = ClassFriction::new(0.0, 0.0);
    r
}

/// `robot => (τ_b (N), C = μ_s N_P1 (N))` of the locked structure at rest.
fn cone(r: &Robot) -> (Vector3<f64>, f64) {
    let (tau_b, np) = locked_rest(r);
    (tau_b, MU_S * np[0])
}

fn start(r: &Robot, drive: &Drive) -> Simulator {
    start_at_rest(r, drive, Settings::default())
}

#[test]
fn the_margin_is_the_size_of_the_cone_tolerance() {
    assert_eq!(CONE_TOL, 1e-9);
}

#[test]
fn just_inside_the_cone_p1_stays_stuck_for_a_second() {
    let r = robot();
    let (tau_b, c) = cone(&r);
    for eps in [1e-9, 1e-3] {
        let drive = Drive::Constant(tau_b + Vector3::new((1.0 - eps) * c, 0.0, 0.0));
        let mut sim = start(&r, &drive);
        assert!(
            sim.stuck()[3..6].iter().all(|&s| s),
            "ε = {eps}: {:?}",
            sim.states()
        );
        // The stuck friction of P1 is the demand, inside the cone by ε.
        let lam = sim.current().fw.loads[3].abs();
        let n = sim.current().fw.normals[3];
        assert!(
            ((MU_S * n - lam) / c - eps).abs() <= 1e-11,
            "ε = {eps}: margin {}",
            (MU_S * n - lam) / c
        );
        sim.advance_to(1.0, &drive).unwrap();
        let moved = (sim.y().fixed_rows::<3>(0) - rest_pose()).amax();
        eprintln!(
            "ε = {eps}: (1 − ε)·C with C = {c:.9} N: moved {moved:.2e} m/rad over 1 s, {} steps, \
             {} events",
            sim.steps,
            sim.events.len()
        );
        assert!(sim.events.is_empty(), "ε = {eps}: {:?}", sim.events);
        assert!(sim.stuck()[3], "ε = {eps}");
        assert!(moved <= 1e-9, "ε = {eps}: {moved}");
    }
}

#[test]
fn just_outside_the_cone_p1_slips_at_once() {
    let r = robot();
    let (tau_b, c) = cone(&r);
    for eps in [1e-9, 1e-3] {
        let drive = Drive::Constant(tau_b + Vector3::new((1.0 + eps) * c, 0.0, 0.0));
        let mut sim = start(&r, &drive);
        eprintln!("ε = {eps}: (1 + ε)·C: states at t = 0 {:?}", sim.stuck());
        assert!(!sim.stuck()[3], "ε = {eps}: P1 stuck");
        // It slides along +u_1 (the excess pushes the rod out) and keeps going.
        sim.advance_to(1e-3, &drive).unwrap();
        assert!(sim.current().af.v[3] > 0.0, "ε = {eps}");
    }
}

#[test]
fn a_ramp_from_just_inside_breaks_away_at_the_analytic_instant() {
    let r = robot();
    let (tau_b, c) = cone(&r);
    for eps in [1e-9, 1e-3] {
        let t_star = eps * c / RATE;
        let t_end = 2.0 * t_star + 1e-3;
        let f0 = (1.0 - eps) * c;
        let drive = Drive::Table {
            t: vec![0.0, t_end],
            tau: vec![
                tau_b + Vector3::new(f0, 0.0, 0.0),
                tau_b + Vector3::new(f0 + RATE * t_end, 0.0, 0.0),
            ],
        };
        let mut sim = start(&r, &drive);
        assert!(sim.stuck()[3], "ε = {eps}");
        sim.advance_to(t_end, &drive).unwrap();
        let first = sim
            .events
            .iter()
            .find(|e| e.kind == "slip")
            .unwrap_or_else(|| panic!("ε = {eps}: no breakaway: {:?}", sim.events))
            .clone();
        eprintln!(
            "ε = {eps}: breakaway of joint {} at {:.15e} s, analytic ε C / r = {t_star:.15e} s \
             (error {:.2e} s); events {:?}",
            first.joint,
            first.t,
            first.t - t_star,
            sim.events
        );
        assert_eq!(first.joint, 3);
        assert!(
            (first.t - t_star).abs() <= 1e-11,
            "ε = {eps}: {} vs {t_star}",
            first.t
        );
    }
}
