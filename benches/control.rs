//! One controller period of `rps3 control` (docs/model.md §12) on the `zhang2018-regular`
//! preset at 1 kHz: reference state, lean inverse kinematics, the feedforward by the real-time
//! solver and the PD law ([`rps3::control::Controller::command`]). Each iteration is one pass
//! over the 1000 periods of the preset's 1 s trajectory, measured at the reference's own leg
//! displacements. `cargo bench --bench control`.

use rps3::control::gains::choose;
use rps3::control::Controller;
use rps3::model::presets::preset;
use rps3::model::{ControlSpec, Feedforward};
use std::hint::black_box;

fn main() {
    divan::main();
}

fn pass(b: divan::Bencher, law: Feedforward) {
    let robot = preset("zhang2018-regular").expect("preset");
    let spec = ControlSpec::default();
    let gains = choose(&robot, &spec).expect("gains");
    let mut ctl = Controller::new(&robot, law, &gains);
    let periods: usize = 1000;
    let states: Vec<_> = (0..periods)
        .map(|k| rps3::trajectory::state_at(&robot, k as f64 / spec.rate).expect("harmonic"))
        .collect();
    let legs: Vec<_> = states
        .iter()
        .map(|s| ctl.reference_legs(s).expect("reference legs"))
        .collect();
    b.counter(divan::counter::ItemsCount::new(periods))
        .bench_local(|| {
            for (k, s) in states.iter().enumerate() {
                let (q, qd) = &legs[k];
                let _ = black_box(ctl.command(k as f64 / spec.rate, black_box(s), q, qd));
            }
        });
}

#[divan::bench]
fn period_none(b: divan::Bencher) {
    pass(b, Feedforward::None);
}

#[divan::bench]
fn period_ideal(b: divan::Bencher) {
    pass(b, Feedforward::Ideal);
}

#[divan::bench]
fn period_coupled(b: divan::Bencher) {
    pass(b, Feedforward::Coupled);
}

#[divan::bench]
fn period_computed_torque(b: divan::Bencher) {
    pass(b, Feedforward::ComputedTorque);
}
