//! The integrator's in-place paths against the by-value reference (docs/model.md §11):
//!
//! - [`evaluate_into`] on a record last filled at another state equals [`evaluate`]
//!   (affine build, modes, coupled solve, switching functions, powers) to 1e-14 relative, with
//!   the joints sliding and with the prismatic joints stuck, on the paper's family and on a
//!   tangent-axis robot (general kinematics with the parasitic solve);
//! - [`Affine::update`] equals [`Affine::new`] entry by entry (the same tolerance);
//! - [`Simulator::hold`] re-solves on the current affine data only (they do not depend on τ):
//!   its evaluation under a new τ equals a whole new evaluation at the same state to 1e-9
//!   relative (Newton's tolerance on the normals);
//! - without any Coulomb term (μ = 0, viscous friction kept) the solve takes N = |z0| without
//!   iterating: the same normals as Newton from a perturbed start to 1e-12 relative, and the
//!   fixed-point residual at round-off.

use nalgebra::Vector3;
use rps3::dynamics::forward_affine::Affine;
use rps3::dynamics::forward_drive::Drive;
use rps3::dynamics::forward_run::{evaluate, evaluate_into, Eval, Settings, Simulator, Y};
use rps3::friction::stiction::{initial_states, JointState};
use rps3::kinematics::TaskCoordinates;
use rps3::model::presets::preset;
use rps3::realtime::{Output, Solver};

/// `(a, b) => max |a − b| / max(1, max |b|)` over two slices.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// Every field of two evaluations, as `(name, relative difference)`.
fn differences(a: &Eval, b: &Eval) -> Vec<(&'static str, f64)> {
    vec![
        ("tau_b", rel(a.af.tau_b.as_slice(), b.af.tau_b.as_slice())),
        ("a_inv", rel(a.af.a_inv.as_slice(), b.af.a_inv.as_slice())),
        ("t", rel(a.af.t.as_slice(), b.af.t.as_slice())),
        ("z_b", rel(a.af.z_b.as_slice(), b.af.z_b.as_slice())),
        ("z_a", rel(a.af.z_a.as_slice(), b.af.z_a.as_slice())),
        ("z_f", rel(a.af.z_f.as_slice(), b.af.z_f.as_slice())),
        ("w", rel(a.af.w.as_slice(), b.af.w.as_slice())),
        ("v", rel(a.af.v.as_slice(), b.af.v.as_slice())),
        ("w_b", rel(a.af.w_b.as_slice(), b.af.w_b.as_slice())),
        ("parasitic", rel(&a.af.parasitic, &b.af.parasitic)),
        ("acc", rel(a.fw.acc.as_slice(), b.fw.acc.as_slice())),
        (
            "normals",
            rel(a.fw.normals.as_slice(), b.fw.normals.as_slice()),
        ),
        ("loads", rel(a.fw.loads.as_slice(), b.fw.loads.as_slice())),
        (
            "z0",
            rel(a.fw.response.z0.as_slice(), b.fw.response.z0.as_slice()),
        ),
        (
            "y",
            rel(a.fw.response.y.as_slice(), b.fw.response.y.as_slice()),
        ),
        ("g", rel(&a.g, &b.g)),
        ("dy", rel(a.dy.as_slice(), b.dy.as_slice())),
        ("power", rel(&a.power, &b.power)),
    ]
}

/// `preset name => (robot, its task coordinates, the default settings, its real-time solver)`.
fn setup(name: &str) -> (rps3::Robot, TaskCoordinates, Settings, Solver) {
    let robot = preset(name).unwrap();
    let task = robot.task_coordinates();
    let solver = Solver::new(&robot);
    (robot, task, Settings::default(), solver)
}

fn y_of(pos: &Vector3<f64>, vel: &Vector3<f64>) -> Y {
    let mut y = Y::zeros();
    y.fixed_rows_mut::<3>(0).copy_from(pos);
    y.fixed_rows_mut::<3>(3).copy_from(vel);
    y
}

#[test]
fn in_place_evaluation_equals_a_new_one() {
    for name in ["zhang2018-regular", "tsai-3rps"] {
        let (robot, task, settings, solver) = setup(name);
        let mut out = Output::default();
        let mut guess = robot.parasitic_guess();
        let mut rec: Option<Eval> = None;
        let mut compared = 0;
        for i in 0..21 {
            let t = 0.05 * i as f64;
            let st = rps3::trajectory::state_at(&robot, t).unwrap();
            if solver.solve_from(&st, guess, &mut out).is_err() {
                continue;
            }
            let y = y_of(&st.pos, &st.vel);
            let af = Affine::new(&robot, task, &st.pos, &st.vel, guess).unwrap();
            let sliding = initial_states(&robot.friction, &af.v).0;
            let mut stuck = sliding;
            for s in stuck.iter_mut().skip(3).take(3) {
                *s = JointState::Stick;
            }
            for states in [sliding, stuck] {
                let want = evaluate(
                    &robot, task, &settings, &states, guess, None, t, &y, out.tau,
                );
                let Ok(want) = want else {
                    continue;
                };
                // The record reused: filled at the previous state (or this one first).
                let r = rec.get_or_insert_with(|| want.clone());
                evaluate_into(
                    r, &robot, task, &settings, &states, None, guess, None, t, &y, out.tau,
                )
                .unwrap();
                for (what, d) in differences(r, &want) {
                    assert!(d <= 1e-14, "{name} t = {t}: {what} differs by {d:e}");
                }
                compared += 1;
            }
            // Affine::update on a record of another state.
            let mut other = rec.as_ref().unwrap().af.clone();
            let st2 = rps3::trajectory::state_at(&robot, t + 0.013).unwrap();
            other
                .update(&robot, task, &st2.pos, &st2.vel, guess)
                .unwrap();
            other.update(&robot, task, &st.pos, &st.vel, guess).unwrap();
            for (a, b, what) in [
                (other.z_f.as_slice(), af.z_f.as_slice(), "z_f"),
                (other.t.as_slice(), af.t.as_slice(), "t"),
                (other.w.as_slice(), af.w.as_slice(), "w"),
                (other.a.as_slice(), af.a.as_slice(), "a"),
            ] {
                assert!(rel(a, b) <= 1e-14, "{name} t = {t}: update {what}");
            }
            guess = af.parasitic;
        }
        assert!(compared >= 30, "{name}: {compared} comparisons");
    }
}

#[test]
fn hold_re_solves_on_the_current_affine_data() {
    for name in ["zhang2018-regular", "tsai-3rps"] {
        let (robot, task, settings, solver) = setup(name);
        let mut out = Output::default();
        let st = rps3::trajectory::state_at(&robot, 0.2).unwrap();
        solver
            .solve_from(&st, robot.parasitic_guess(), &mut out)
            .unwrap();
        let drive = Drive::Constant(out.tau);
        let mut sim = Simulator::new(
            &robot,
            task,
            settings,
            0.2,
            &st.pos,
            &st.vel,
            &drive,
            robot.parasitic_guess(),
        )
        .unwrap();
        let mut tau = out.tau;
        for k in 1..=5 {
            sim.advance_to(0.2 + 1e-3 * k as f64, &Drive::Constant(tau))
                .unwrap();
            tau += Vector3::new(2.0, -1.5, 0.7);
            let warm = sim.current().fw.normals;
            sim.hold(&Drive::Constant(tau)).unwrap();
            let got = sim.current();
            let want = evaluate(
                &robot,
                task,
                &settings,
                sim.states(),
                got.af.parasitic,
                Some(&warm),
                sim.t(),
                sim.y(),
                tau,
            )
            .unwrap();
            assert_eq!(got.tau, tau);
            for (what, d) in differences(got, &want) {
                assert!(d <= 1e-9, "{name} period {k}: {what} differs by {d:e}");
            }
        }
    }
}

#[test]
fn sparse_product_equals_the_dense_one() {
    use rps3::dynamics::forward_inverse::{mul_sparse, mul_sparse_into};
    let k = nalgebra::SMatrix::<f64, 24, 15>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
    // C with the Coulomb map's pattern (one entry per component) plus a dense column.
    let c = nalgebra::SMatrix::<f64, 15, 9>::from_fn(|i, j| {
        if j == 4 || (i / 3 == j / 3 && i % 2 == 0) {
            0.1 * (i + 1) as f64 - 0.03 * j as f64
        } else {
            0.0
        }
    });
    let want = k * c;
    let mut y = rps3::friction::coupled::Response::from_element(f64::NAN);
    mul_sparse_into(&k, &c, &mut y);
    assert!(rel(y.as_slice(), want.as_slice()) <= 1e-15);
    assert_eq!(mul_sparse(&k, &c), y);
}

#[test]
fn uncoupled_solve_equals_newton() {
    use rps3::dynamics::forward::{solve, Mode};
    use rps3::dynamics::forward_affine::load_vector;
    use rps3::friction::model::FrictionLaw;
    let (robot, task, _, solver) = setup("zhang2018-regular");
    let mut out = Output::default();
    let mut nonzero = 0;
    for i in 0..11 {
        let st = rps3::trajectory::state_at(&robot, 0.1 * i as f64).unwrap();
        solver.solve(&st, &mut out).unwrap();
        // Every joint free (no Coulomb term), the preset's viscous friction kept (f0 ≠ 0).
        let af = Affine::new(&robot, task, &st.pos, &st.vel, [0.0; 3]).unwrap();
        let viscous = load_vector(&FrictionLaw::new(&robot.friction, &af.kin).viscous);
        nonzero += usize::from(viscous.amax() > 0.0);
        let fw = solve(&af, &out.tau, &[Mode::FREE; 9], &viscous, None).unwrap();
        assert_eq!(fw.fixed_point.iterations, 0);
        assert!(fw.response.y.amax() == 0.0);
        let r = &fw.response;
        let (n, _) = r.newton(&(r.start() * 1.3), 1.0).unwrap();
        let scale = n.amax().max(1.0);
        assert!(
            (fw.normals - n).amax() <= 1e-12 * scale,
            "t = {}",
            0.1 * i as f64
        );
        assert!(r.relative_residual(&fw.normals, 1.0) <= 1e-14);
    }
    assert!(nonzero > 0);
}
