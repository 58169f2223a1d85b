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
//! - [`general`]: the general structured path for any revolute axes and task coordinates
//!   (docs/model.md §10): lean parasitic solve, one 6 × 6 platform system per sample, the same
//!   friction driver. Serves every robot outside the paper's family.
//! - [`structured`]: what the ŷ-axis path of `solver.rs` and [`general`] share: the reduced
//!   normal map, the chord / Newton fixed point and the per-sample driver.
//! - [`common`]: options, output, status and errors of a sample, the small LU and 3 × 3
//!   inverse, norms and the loop-gain bound (the planar, ŷ and general paths stand side by
//!   side over it; none of them imports another).
//! - [`kin`]: lean kinematics for the structured paths.
//! - [`batch`]: a rayon batch over many samples.
//! - [`mod@bench`]: the timing harness behind `rps3 bench` (median ns per sample).

pub mod batch;
pub mod bench;
pub mod common;
pub mod general;
pub mod kin;
pub mod planar;
pub mod solver;
pub mod structured;

pub use batch::{solve_batch, BatchOutput};
pub use common::{Options, Output, RtError, Status};
pub use solver::Solver;
