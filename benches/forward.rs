//! Forward dynamics (docs/model.md §11) on the `zhang2018-regular` preset, over 201 states of its
//! trajectory (θ = 65°, the trajectory's velocities): the affine build of one evaluation by the
//! structured elimination ([`rps3::dynamics::forward_affine::Affine::new`]) and by the dense
//! 42 × 42 SVD ([`rps3::dynamics::forward_affine::Affine::new_dense`]), and one coupled
//! acceleration evaluation ([`rps3::dynamics::forward_run::evaluate_into`], in place as the
//! integrator runs it: affine build, modes, coupled solve) under the inverse model's drive forces with the joints sliding. Each
//! iteration is one pass over the states; divan reports per state. `cargo bench --bench forward`.

use rps3::dynamics::forward_affine::Affine;
use rps3::dynamics::forward_run::{evaluate, evaluate_into, Settings, Y};
use rps3::friction::stiction::{initial_states, JointState};
use rps3::kinematics::TaskCoordinates;
use rps3::model::presets::preset;
use rps3::realtime::{Output, Solver};
use rps3::{Robot, State};
use std::hint::black_box;

fn main() {
    divan::main();
}

/// Number of trajectory states per pass.
const STATES: usize = 201;

/// `=> (robot, states, applied τ, joint states)` over the preset's 1 s trajectory.
#[allow(clippy::type_complexity)]
fn setup() -> (
    Robot,
    Vec<State>,
    Vec<nalgebra::Vector3<f64>>,
    Vec<[JointState; 9]>,
) {
    let robot = preset("zhang2018-regular").expect("preset");
    let solver = Solver::new(&robot);
    let mut out = Output::default();
    let (mut states, mut taus, mut modes) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..STATES {
        let st = rps3::trajectory::state_at(&robot, i as f64 / (STATES - 1) as f64)
            .expect("harmonic trajectory");
        solver.solve(&st, &mut out).expect("inverse model");
        let af = Affine::new(&robot, TaskCoordinates::PAPER, &st.pos, &st.vel, [0.0; 3])
            .expect("affine data");
        states.push(st);
        taus.push(out.tau);
        modes.push(initial_states(&robot.friction, &af.v).0);
    }
    (robot, states, taus, modes)
}

fn affine(b: divan::Bencher, dense: bool) {
    let (robot, states, _, _) = setup();
    let build = if dense {
        Affine::new_dense
    } else {
        Affine::new
    };
    b.counter(divan::counter::ItemsCount::new(states.len()))
        .bench_local(|| {
            for s in &states {
                let _ = black_box(build(
                    &robot,
                    TaskCoordinates::PAPER,
                    black_box(&s.pos),
                    &s.vel,
                    [0.0; 3],
                ));
            }
        });
}

#[divan::bench]
fn affine_structured(b: divan::Bencher) {
    affine(b, false);
}

#[divan::bench(sample_count = 10)]
fn affine_dense(b: divan::Bencher) {
    affine(b, true);
}

#[divan::bench]
fn evaluation(b: divan::Bencher) {
    let (robot, states, taus, modes) = setup();
    let settings = Settings::default();
    let ys: Vec<Y> = states
        .iter()
        .map(|s| {
            let mut y = Y::zeros();
            y.fixed_rows_mut::<3>(0).copy_from(&s.pos);
            y.fixed_rows_mut::<3>(3).copy_from(&s.vel);
            y
        })
        .collect();
    // One record reused, as the integrator writes it (evaluate_into).
    let mut rec = evaluate(
        &robot,
        TaskCoordinates::PAPER,
        &settings,
        &modes[0],
        [0.0; 3],
        None,
        0.0,
        &ys[0],
        taus[0],
    )
    .expect("evaluation");
    b.counter(divan::counter::ItemsCount::new(states.len()))
        .bench_local(|| {
            for k in 0..ys.len() {
                let _ = black_box(evaluate_into(
                    &mut rec,
                    &robot,
                    TaskCoordinates::PAPER,
                    &settings,
                    &modes[k],
                    None,
                    [0.0; 3],
                    None,
                    k as f64,
                    black_box(&ys[k]),
                    taus[k],
                ));
            }
        });
}
