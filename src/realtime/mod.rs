//! Real-time inverse dynamics with coupled friction: a [`Solver`] built once from a
//! robot, then a per-sample call `(X, Ẋ, Ẍ) => τ_ideal, τ (friction), normals, reactions` that
//! allocates nothing on the heap and returns errors (singular, jamming), never panics.
//!
//! - [`solver`]: the public API and the general structured solve of docs/model.md §6 (per-leg
//!   elimination, a block lower-triangular 6 × 6 platform system: in-plane 3 × 3, then
//!   out-of-plane 3 × 3) with the chord/Newton fixed point on the six revolute and spherical
//!   normals (docs/model.md §7), and the reference continuation ([`crate::friction::coupled`]) for hard
//!   samples. It serves robots whose legs are planar only to the config tolerance, and every
//!   sample the fast path hands over (errors, fallbacks).
//! - [`planar`]: the fast path for planar legs (every body rotates about ŷ): the same solve in
//!   the leg bases (u, ŷ × u, ŷ), the friction entering through four scalars, the chord through a
//!   4 × 4 matrix. Agrees with the general path to 1e-12.
//! - [`kin`]: lean kinematics for the general path.
//! - [`batch`]: a rayon batch over many samples.
//! - [`mod@bench`]: the timing harness behind `rps3 bench` (median ns per sample).

pub mod batch;
pub mod bench;
pub mod kin;
pub mod planar;
pub mod solver;

pub use batch::{solve_batch, BatchOutput};
pub use solver::{Options, Output, RtError, Solver, Status};
