//! Built-in robots (docs/model.md §2, §4, §8). Each preset is the paper's data with stated changes.
//!
//! | name | what |
//! |---|---|
//! | `zhang2018` | the paper's robot and case, default load reading F = (100, 0, 100) N |
//! | `zhang2018-load-b` | the same with the other load reading F = (100, 100, 0) N |
//! | `zhang2018-regular` | canonical regular variant: S1 dropped 0.2 m, θ held at 65° |
//! | `zhang2018-regular-load-b` | the regular variant with the other load reading |
//! | `zhang2018-near-singular` | S1 dropped only 0.05 m, θ = 65°: near a constraint singularity |

use super::*;
use std::f64::consts::FRAC_PI_2;

/// Names and one-line descriptions of the built-in robots.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "zhang2018",
        "the paper's robot and case (Zhang et al. 2018 §6), load F=(100,0,100) N, M=(80,80,80) N·m; \
         singular: type II at θ=90° and constraint rank 2 (docs/model.md §4)",
    ),
    (
        "zhang2018-load-b",
        "as zhang2018 with the other load reading F=(100,100,0) N (docs/model.md §8)",
    ),
    (
        "zhang2018-regular",
        "canonical regular variant (docs/model.md §4): two changes to zhang2018 — S1 dropped 0.2 m below the \
         platform plane (s1=(0, 2k/√3, −0.2)) and θ held at 65° instead of 90°",
    ),
    (
        "zhang2018-regular-load-b",
        "zhang2018-regular with the other load reading F=(100,100,0) N",
    ),
    (
        "zhang2018-near-singular",
        "zhang2018 with S1 dropped only 0.05 m and θ=65°: near a constraint singularity, \
         coupled friction hard (docs/model.md §7)",
    ),
];

/// Half base side l, m (paper §6: 2l = 900 mm).
pub const L_HALF_BASE: f64 = 0.45;
/// Half platform side k, m (paper §6: 2k = 300 mm).
pub const K_HALF_PLATFORM: f64 = 0.15;

/// The built-in robot called `name`, or `None`.
pub fn preset(name: &str) -> Option<Robot> {
    match name {
        "zhang2018" => Some(zhang2018(0.0, FRAC_PI_2, false, name)),
        "zhang2018-load-b" => Some(zhang2018(0.0, FRAC_PI_2, true, name)),
        "zhang2018-regular" => Some(zhang2018(0.2, 65f64.to_radians(), false, name)),
        "zhang2018-regular-load-b" => Some(zhang2018(0.2, 65f64.to_radians(), true, name)),
        "zhang2018-near-singular" => Some(zhang2018(0.05, 65f64.to_radians(), false, name)),
        _ => None,
    }
}

/// The paper's robot (§6) with S1 dropped by `drop` (m) along the platform normal and θ held
/// at `theta` (rad); `load_b` selects the load reading F = (100, 100, 0) N.
pub fn zhang2018(drop: f64, theta: f64, load_b: bool, name: &str) -> Robot {
    let (l, k) = (L_HALF_BASE, K_HALF_PLATFORM);
    let s3 = 3f64.sqrt();
    let diag = |v: f64| Matrix3::from_diagonal_element(v);
    Robot {
        name: name.to_string(),
        gravity: Vector3::new(0.0, 0.0, -9.80665),
        geometry: Geometry {
            base_joints: [
                Vector3::new(0.0, s3 * k, 0.0),
                Vector3::new(l, 0.0, 0.0),
                Vector3::new(-l, 0.0, 0.0),
            ],
            revolute_axes: Geometry::parallel_y_axes(),
            platform_joints: [
                Vector3::new(0.0, 2.0 * k / s3, -drop),
                Vector3::new(k, -k / s3, 0.0),
                Vector3::new(-k, -k / s3, 0.0),
            ],
            // Paper §6; inconsistent with the side lengths (docs/model.md §8), only offsets q_n.
            zero_lengths: [0.505, 0.54316, 0.54316],
            stroke: None,
        },
        platform: PlatformBody {
            mass: 5.83,
            inertia: diag(0.0142),
            com: Vector3::zeros(),
        },
        base: LegBody {
            mass: 5.15,
            com_offset: 0.17465,
            inertia: diag(0.0502),
        },
        rod: LegBody {
            mass: 2.07,
            com_offset: 0.12848,
            inertia: diag(0.0185),
        },
        friction: Friction::uniform(0.12, 0.02, 0.0125, 0.025),
        load: Load {
            force: if load_b {
                Vector3::new(100.0, 100.0, 0.0)
            } else {
                Vector3::new(100.0, 0.0, 100.0)
            },
            moment: Vector3::new(80.0, 80.0, 80.0),
        },
        // Paper eq. (29): x = 5 sin 2πt mm, z = 10 cos 2πt mm about z0 = L1 (docs/model.md §8).
        trajectory: Some(TrajectorySpec::paper(
            1.0,
            1001,
            Harmonic {
                offset: 0.0,
                amplitude: 0.005,
                frequency: 1.0,
                phase: 0.0,
            },
            Harmonic {
                offset: 0.505,
                amplitude: 0.010,
                frequency: 1.0,
                phase: FRAC_PI_2,
            },
            Harmonic::constant(theta),
        )),
        control: None,
        plant: None,
    }
}
