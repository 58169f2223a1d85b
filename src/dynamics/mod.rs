//! Dynamics (paper §3–4, docs/model.md §5–6): energies, Lagrange's equations by automatic
//! differentiation, and the 42-equation Newton–Euler reaction solve.

pub mod energy;
pub mod forward;
pub mod forward_affine;
pub mod forward_bench;
pub mod forward_drive;
pub mod forward_inverse;
pub mod forward_job;
pub mod forward_run;
pub mod forward_structured;
pub mod lagrange;
pub mod lagrange_general;
pub mod newton_euler;
pub mod solve;
