//! Real-time inverse dynamics with coupled friction (issue 4): a [`Solver`] built once from a
//! robot, then a per-sample call `(X, Ẋ, Ẍ) => τ_ideal, τ (friction), normals, reactions` that
//! allocates nothing on the heap and returns errors (singular, jamming), never panics.
//!
//! - [`solver`]: the structured solve of MODEL §6 (per-leg elimination, a block
//!   lower-triangular 6 × 6 platform system: in-plane 3 × 3, then out-of-plane 3 × 3) and the
//!   Newton fixed point on the nine normals (MODEL §7), with the dense reference
//!   ([`crate::dynamics::solve`]) as the diagnostic path and the fallback for hard samples.
//! - [`batch`]: a rayon batch over many samples.
//! - [`bench`]: the timing harness behind `rps3 bench` (median ns per sample).

pub mod batch;
pub mod bench;
pub mod kin;
pub mod planar;
pub mod solver;

pub use batch::{solve_batch, BatchOutput};
pub use solver::{Options, Output, RtError, Solver, Status};
