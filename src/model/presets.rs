//! Built-in robots (docs/model.md §2, §4, §8). Each preset is the paper's data with stated changes.
//!
//! | name | what |
//! |---|---|
//! | `zhang2018` | the paper's robot and case, default load reading F = (100, 0, 100) N |
//! | `zhang2018-load-b` | the same with the other load reading F = (100, 100, 0) N |
//! | `zhang2018-regular` | canonical regular variant: S1 dropped 0.2 m, θ held at 65° |
//! | `zhang2018-regular-load-b` | the regular variant with the other load reading |
//! | `zhang2018-near-singular` | S1 dropped only 0.05 m, θ = 65°: near a constraint singularity |
//! | `tsai-3rps` | the textbook 3-RPS (Lee & Shah; Tsai): revolute axes tangent to the base circle |
//!
//! Every `zhang2018*` preset has the stroke [`ZHANG_STROKE`] = [−0.3, 0.3] m (the paper gives
//! none; why there), `tsai-3rps` [−0.12, 0.15] m.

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
    (
        "tsai-3rps",
        "the textbook 3-RPS (Lee & Shah 1988, Tsai 1999): joints at 0°/120°/240° on circles of 0.30 m \
         (base) and 0.15 m (platform), every revolute axis tangent to the base circle; driven in \
         (z, roll, pitch), the parasitic x, y, yaw solved; the paper's friction model and load \
         (docs/model.md §10)",
    ),
];

/// `tsai-3rps`: base circumradius r_b, m.
pub const TSAI_BASE_RADIUS: f64 = 0.30;
/// `tsai-3rps`: platform circumradius h, m (half the base, the textbook proportion).
pub const TSAI_PLATFORM_RADIUS: f64 = 0.15;
/// `tsai-3rps`: height of O2 above the base at the home pose (q = 0), m.
pub const TSAI_HOME_HEIGHT: f64 = 0.45;

/// Stroke of every `zhang2018*` preset, [q_min, q_max] in m of leg displacement q = ρ − L from
/// the zero lengths (docs/interface.md `geometry.stroke`). The paper gives none. These legs are
/// about 0.5 m long at q = 0 (L = 0.505, 0.543 m); a 0.6 m stroke centred there keeps every
/// leg between 0.2 and 0.85 m — never near zero length — and holds every pose the paper and
/// rps3's examples use (the paper's trajectory in the regular variants moves q from −0.18 to
/// +0.12 m, at least 0.12 m from either end), while a pose such as z = 1.5 m (q ≈ +1 m) is
/// refused as out of stroke rather than answered.
pub const ZHANG_STROKE: [f64; 2] = [-0.3, 0.3];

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
        "tsai-3rps" => Some(tsai_3rps(name)),
        _ => None,
    }
}

/// The paper's robot (§6) with S1 dropped by `drop` (m) along the platform normal and θ held
/// at `theta` (rad); `load_b` selects the load reading F = (100, 100, 0) N; stroke
/// [`ZHANG_STROKE`].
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
            stroke: Some(ZHANG_STROKE),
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
        forward: None,
        identify: None,
    }
}

/// The textbook 3-RPS of Lee & Shah (1988) and Tsai (Robot Analysis, 1999) with dimensions
/// chosen here (docs/model.md §10; the textbooks give the layout and proportions, not one
/// robot's data):
///
/// - base joints R_n at ψ_n = 0°, 120°, 240° on a circle of [`TSAI_BASE_RADIUS`] = 0.30 m
///   (z = 0), platform joints s_n at the same angles on [`TSAI_PLATFORM_RADIUS`] = 0.15 m (joint
///   1 on +x, the platform x axis towards s_1), every revolute axis tangent to the base circle,
///   a_n = (−sin ψ_n, cos ψ_n, 0), so each leg moves in the vertical plane through the centre;
/// - zero lengths L_n = √((r_b − h)² + z0²) = 0.474342 m: q = 0 at the home pose
///   (O2 at z0 = 0.45 m, level); stroke q ∈ [−0.12, 0.15] m;
/// - bodies: platform 6.0 kg, a disc of radius h (I = diag(m h²/4, m h²/4, m h²/2) =
///   (0.03375, 0.03375, 0.0675) kg·m²); cylinder 3.0 kg, COM 0.12 m from R_n, 0.30 m long,
///   radius 0.04 m (I = (0.0237, 0.0237, 0.0024) kg·m² in the leg frame, z along the leg); rod
///   1.5 kg, COM 0.15 m from S_n, 0.30 m long, radius 0.02 m (I = (0.0114, 0.0114, 0.0003));
/// - the paper's friction model and numbers (μ_c = 0.12, f_v = 0.02 N·s/m, r_R = 0.0125 m,
///   r_S = 0.025 m, coupled) and the paper's load F = (100, 0, 100) N, M = (80, 80, 80) N·m,
///   so `reproduce` compares the same friction model on the two robots;
/// - trajectory in (z, roll, pitch) over 2 s, 2001 samples: z = 0.45 + 0.02 sin πt m,
///   roll = 0.08 sin πt rad, pitch = 0.10 cos πt rad (the example of docs/interface.md) —
///   regular at every sample (a test), with the classic parasitic motion x, y, yaw.
pub fn tsai_3rps(name: &str) -> Robot {
    let (rb, h, z0) = (TSAI_BASE_RADIUS, TSAI_PLATFORM_RADIUS, TSAI_HOME_HEIGHT);
    let ang = |n: usize| (120.0 * n as f64).to_radians();
    let on = |r: f64, n: usize| Vector3::new(r * ang(n).cos(), r * ang(n).sin(), 0.0);
    let l0 = ((rb - h) * (rb - h) + z0 * z0).sqrt();
    let harmonic = |offset: f64, amplitude: f64, phase: f64| Harmonic {
        offset,
        amplitude,
        frequency: 0.5,
        phase,
    };
    Robot {
        name: name.to_string(),
        gravity: Vector3::new(0.0, 0.0, -9.80665),
        geometry: Geometry {
            base_joints: std::array::from_fn(|n| on(rb, n)),
            revolute_axes: std::array::from_fn(|n| Vector3::new(-ang(n).sin(), ang(n).cos(), 0.0)),
            platform_joints: std::array::from_fn(|n| on(h, n)),
            zero_lengths: [l0; 3],
            stroke: Some([-0.12, 0.15]),
        },
        platform: PlatformBody {
            mass: 6.0,
            inertia: Matrix3::from_diagonal(&Vector3::new(0.03375, 0.03375, 0.0675)),
            com: Vector3::zeros(),
        },
        base: LegBody {
            mass: 3.0,
            com_offset: 0.12,
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0237, 0.0237, 0.0024)),
        },
        rod: LegBody {
            mass: 1.5,
            com_offset: 0.15,
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0114, 0.0114, 0.0003)),
        },
        friction: Friction::uniform(0.12, 0.02, 0.0125, 0.025),
        load: Load {
            force: Vector3::new(100.0, 0.0, 100.0),
            moment: Vector3::new(80.0, 80.0, 80.0),
        },
        trajectory: Some(TrajectorySpec {
            duration: 2.0,
            samples: 2001,
            source: TrajectorySource::Harmonic {
                coords: [
                    harmonic(z0, 0.02, 0.0),
                    harmonic(0.0, 0.08, 0.0),
                    harmonic(0.0, 0.10, FRAC_PI_2),
                ],
            },
            task: crate::kinematics::TaskCoordinates::HEAVE_ROLL_PITCH,
            guess: [0.0; 3],
        }),
        control: None,
        plant: None,
        forward: None,
        identify: None,
    }
}
