//! The layout of the 15 friction-load (or joint-velocity) components shared by forward
//! dynamics and stiction (docs/model.md §11): R1..R3, P1..P3, then S1..S3 with three components
//! each, and the conversions to and from [`FrictionLoads`].

use crate::friction::FrictionLoads;
use nalgebra::SVector;

/// Number of friction-load components: 3 revolute torques, 3 prismatic forces, 3 × 3 ball
/// torques.
pub const NF: usize = 15;

/// The 15 friction-load (or joint-velocity) components: R1..R3 (about a_n; N·m or rad/s),
/// P1..P3 (along u_n; N or m/s), S1..S3 (x, y, z each, fixed frame; N·m or rad/s).
pub type LoadVector = SVector<f64, NF>;

/// The first component of joint j (R1..R3, P1..P3, S1..S3) in a [`LoadVector`] and how many
/// it has (1 or 3).
pub fn components(j: usize) -> (usize, usize) {
    match j / 3 {
        0 | 1 => (j, 1),
        _ => (6 + 3 * (j % 3), 3),
    }
}

/// `FrictionLoads => LoadVector` (layout of [`LoadVector`]).
pub fn load_vector(f: &FrictionLoads) -> LoadVector {
    let mut v = LoadVector::zeros();
    for n in 0..3 {
        v[n] = f.revolute[n];
        v[3 + n] = f.prismatic[n];
        v.fixed_rows_mut::<3>(6 + 3 * n).copy_from(&f.spherical[n]);
    }
    v
}

/// `LoadVector => FrictionLoads` (inverse of [`load_vector`]).
pub fn friction_loads(v: &LoadVector) -> FrictionLoads {
    FrictionLoads {
        revolute: [v[0], v[1], v[2]],
        prismatic: [v[3], v[4], v[5]],
        spherical: std::array::from_fn(|n| v.fixed_rows::<3>(6 + 3 * n).into_owned()),
    }
}
