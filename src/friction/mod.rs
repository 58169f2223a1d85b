//! Friction in all nine joints (paper §5, docs/model.md §7): "Coulomb + viscous" with the normal
//! force taken from the joint reactions. [`model`] is the law, [`coupled`] the fixed point
//! between normals and friction.

pub mod coupled;
pub mod model;
pub mod stiction;
pub mod stiction_regularized;
pub mod stiction_search;

use nalgebra::Vector3;

/// Friction loads in the nine joints at one sample, as applied pairs between bodies.
/// Signs: each is the load on the *upper* body of the joint; the lower body gets the opposite.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionLoads {
    /// Revolute n: torque on the base n about +a_n (the revolute axis; +y for the paper's
    /// layout), N·m. Ground gets −.
    pub revolute: [f64; 3],
    /// Prismatic n: force on the rod n along +u_n, N. Base n gets −.
    pub prismatic: [f64; 3],
    /// Spherical n: torque on the platform (fixed-frame components), N·m. Rod n gets −.
    pub spherical: [Vector3<f64>; 3],
}

impl FrictionLoads {
    /// No friction.
    pub fn zero() -> Self {
        Self::default()
    }
}
