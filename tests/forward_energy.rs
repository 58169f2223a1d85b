//! Energy (docs/model.md §11): frictionless under constant τ, T + V − τ·q − ∫(F·v_O2 + M·ω)dt is
//! conserved (≤ 1e-8 relative; the load term matters); with friction, the power audit holds at
//! every output row and the friction power is ≤ 0; the integrated work balances T + V.

use nalgebra::Vector3;
use rps3::dynamics::forward_job;
use rps3::model::forward::{DriveSpec, ForwardSpec, StartSpec, Stiction};
use rps3::model::presets::preset;
use rps3::{Robot, Solver, State};

fn spec(drive: DriveSpec, duration: f64, samples: usize) -> ForwardSpec {
    ForwardSpec {
        duration,
        samples,
        drive,
        start: StartSpec::Trajectory,
        stiction: Stiction::Exact,
        rtol: 1e-10,
        atol: 1e-12,
    }
}

/// τ at the trajectory's start state (real-time inverse model; `friction` on or off).
fn tau0(robot: &Robot, friction: bool) -> Vector3<f64> {
    let st: State = rps3::trajectory::state_at(robot, 0.0).unwrap();
    let mut out = rps3::Output::default();
    Solver::with_options(
        robot,
        rps3::Options {
            friction,
            reactions: false,
        },
    )
    .solve(&st, &mut out)
    .unwrap();
    out.tau
}

#[test]
fn frictionless_constant_forces_conserve_the_energy_balance() {
    let mut robot = preset("zhang2018-regular").unwrap();
    robot.friction = robot.friction.scaled(0.0);
    let tau = tau0(&robot, false) + Vector3::new(2.0, -3.0, 1.5);
    robot.forward = Some(spec(DriveSpec::Constant(tau.into()), 0.3, 61));
    let run = forward_job::run(&robot, &|| {}).unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    // E = T + V − τ·(q − q0) − ∫ load power, from the CSV-level quantities.
    let q = |r: &forward_job::Row| {
        let k = &r.record.solution.as_ref().unwrap().kin;
        Vector3::from_fn(|n, _| k.legs[n].q)
    };
    let (first, last) = (&run.rows[0], run.rows.last().unwrap());
    let drive_work = tau.dot(&(q(last) - q(first)));
    let load_work: f64 = last.work - drive_work; // W = drive + load work (no friction)
    let de = last.energy - first.energy;
    eprintln!(
        "Δ(T+V) = {de:.6} J, drive work {drive_work:.6} J, load work {load_work:.6} J, drift {:.3e}, {} steps",
        run.energy_drift, run.steps
    );
    assert!(load_work.abs() > 0.1, "the load term matters: {load_work}");
    assert!(run.energy_drift <= 1e-8, "{}", run.energy_drift);
    for r in &run.rows {
        let a = r.record.audit.unwrap();
        assert!(a.relative <= 1e-9, "t = {}: {a:?}", r.record.t);
    }
}

#[test]
fn with_friction_the_audit_holds_at_every_row_and_friction_dissipates() {
    let mut robot = preset("zhang2018-regular").unwrap();
    robot.forward = Some(spec(DriveSpec::Inverse, 1.0, 201));
    let run = forward_job::run(&robot, &|| {}).unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    assert_eq!(run.rows.len(), 201);
    for r in &run.rows {
        let a = r.record.audit.unwrap();
        assert!(a.relative <= 1e-9, "t = {}: {a:?}", r.record.t);
        assert!(
            a.friction <= 0.0,
            "t = {}: friction power {}",
            r.record.t,
            a.friction
        );
        let sol = r.record.solution.as_ref().unwrap();
        let f = sol.friction.as_ref().unwrap();
        for p in sol.law.velocities.joint_powers(&f.loads) {
            assert!(p <= 1e-12, "t = {}: joint power {p}", r.record.t);
        }
        assert!(r.tau_residual <= 1e-8 * r.tau.amax(), "{}", r.tau_residual);
    }
    eprintln!(
        "with friction: energy drift {:.3e}, {} steps, {} events",
        run.energy_drift,
        run.steps,
        run.events.len()
    );
    assert!(run.energy_drift <= 1e-8, "{}", run.energy_drift);
}
