//! Forward kinematics, every real assembly mode (docs/model.md §10), by the general elimination
//! `rps3::kinematics::forward::general::solve`: on the textbook tangent layout (base and
//! platform circumradii 0.3 m and 0.12 m, joints at 0°/120°/240°, each revolute axis tangent to
//! the base circle) at leg lengths with 12 and with 16 real modes, and on the paper's regular
//! variant `zhang2018-regular` (parallel axes) with the general elimination and with `fk_all`
//! (the planar solver plus mirror assemblies). One iteration = one all-modes call.
//! `cargo bench --bench fk`.

use nalgebra::Vector3;
use rps3::kinematics::forward::general::{fk_all, solve, LegData};
use rps3::model::presets::preset;
use std::f64::consts::PI;
use std::hint::black_box;

fn main() {
    divan::main();
}

/// The tangent layout of the module notes.
fn tangent() -> LegData {
    let ang = |k: usize| 2.0 * PI * k as f64 / 3.0;
    LegData {
        base: std::array::from_fn(|k| Vector3::new(0.3 * ang(k).cos(), 0.3 * ang(k).sin(), 0.0)),
        axes: std::array::from_fn(|k| Vector3::new(-ang(k).sin(), ang(k).cos(), 0.0)),
        platform: std::array::from_fn(|k| {
            Vector3::new(0.12 * ang(k).cos(), 0.12 * ang(k).sin(), 0.0)
        }),
    }
}

#[divan::bench]
fn tangent_12_modes(b: divan::Bencher) {
    let legs = tangent();
    let rho = [0.45, 0.47, 0.5];
    assert_eq!(solve(&legs, &rho).unwrap().0.len(), 12);
    b.bench_local(|| black_box(solve(black_box(&legs), black_box(&rho))));
}

#[divan::bench]
fn tangent_16_modes(b: divan::Bencher) {
    let legs = tangent();
    let t: f64 = 0.1;
    let rho = [
        0.45 + 0.04 * (2.0 * PI * t).sin(),
        0.47 + 0.03 * (2.0 * PI * t).cos() - 0.03,
        0.50 - 0.05 * (PI * t).sin(),
    ];
    assert_eq!(solve(&legs, &rho).unwrap().0.len(), 16);
    b.bench_local(|| black_box(solve(black_box(&legs), black_box(&rho))));
}

#[divan::bench]
fn regular_variant_elimination(b: divan::Bencher) {
    let robot = preset("zhang2018-regular").expect("preset");
    let legs = LegData::from_robot(&robot);
    let l = robot.geometry.zero_lengths;
    let rho = [l[0] + 0.01, l[1] - 0.01, l[2]];
    b.bench_local(|| black_box(solve(black_box(&legs), black_box(&rho))));
}

#[divan::bench]
fn regular_variant_fk_all(b: divan::Bencher) {
    let robot = preset("zhang2018-regular").expect("preset");
    let q = Vector3::new(0.01, -0.01, 0.0);
    b.bench_local(|| black_box(fk_all(black_box(&robot), black_box(&q))));
}
