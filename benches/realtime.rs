//! Per-sample inverse dynamics over a paper-like trajectory (the `zhang2018-regular` preset's
//! trajectory (29) at θ = 65°, 1001 samples): real-time frictionless, real-time coupled
//! friction (reactions off), real-time coupled friction with all 42 reactions, dense reference
//! (42 × 42 SVD, coupled), Lagrange automatic differentiation (frictionless). Each benchmark iteration is one pass over all samples; divide by 1001 for
//! the per-sample time. `cargo bench --bench realtime`.

use rps3::dynamics::lagrange::drive_forces;
use rps3::dynamics::solve::solve_sample;
use rps3::friction::FrictionLoads;
use rps3::model::presets::preset;
use rps3::realtime::{Options, Output, Solver};
use rps3::{Robot, State};
use std::hint::black_box;

fn main() {
    divan::main();
}

fn setup() -> (Robot, Vec<State>) {
    let robot = preset("zhang2018-regular").expect("preset");
    let states = rps3::trajectory::samples(robot.trajectory.as_ref().expect("trajectory"))
        .iter()
        .map(|s| s.state)
        .collect();
    (robot, states)
}

/// One pass of [`Solver::solve`] with `options` over the trajectory's samples.
fn realtime(b: divan::Bencher, options: Options) {
    let (robot, states) = setup();
    let sv = Solver::with_options(&robot, options);
    let mut out = Output::default();
    b.counter(divan::counter::ItemsCount::new(states.len()))
        .bench_local(|| {
            for s in &states {
                let _ = black_box(sv.solve(black_box(s), &mut out));
            }
        });
}

#[divan::bench]
fn realtime_ideal(b: divan::Bencher) {
    let options = Options {
        friction: false,
        reactions: false,
    };
    realtime(b, options);
}

#[divan::bench]
fn realtime_coupled(b: divan::Bencher) {
    realtime(b, Options::default());
}

#[divan::bench]
fn realtime_coupled_reactions(b: divan::Bencher) {
    let options = Options {
        friction: true,
        reactions: true,
    };
    realtime(b, options);
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn dense_coupled(b: divan::Bencher) {
    let (robot, states) = setup();
    b.counter(divan::counter::ItemsCount::new(states.len()))
        .bench_local(|| {
            for s in &states {
                let _ = black_box(solve_sample(&robot, black_box(s)));
            }
        });
}

#[divan::bench(sample_count = 20, sample_size = 1)]
fn lagrange_ad(b: divan::Bencher) {
    let (robot, states) = setup();
    let zero = FrictionLoads::zero();
    b.counter(divan::counter::ItemsCount::new(states.len()))
        .bench_local(|| {
            for s in &states {
                let _ = black_box(drive_forces(&robot, black_box(s), &zero));
            }
        });
}
