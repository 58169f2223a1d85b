//! rps3: kinematics and dynamics of 3-RPS parallel robots with load-dependent friction in
//! every joint (Zhang et al. 2018, "Dynamic modeling of 3-RPS parallel robot considering
//! joint friction"). See `README.md` for a tour and `docs/model.md` for the equations.
//!
//! Data flow: [`model`] (robot and config) → [`trajectory`] → [`kinematics`] → [`statics`]
//! (screws, mobility, singularities) → [`dynamics`] (Lagrange, Newton–Euler) → [`friction`]
//! → [`simulate`] / [`control`] (closed loop) → [`report`]. The CLI (`src/main.rs`, `src/cli/`) is a thin layer on top.
//!
//! The types a controller needs are re-exported here: [`Robot`], [`Pose`], [`State`], the
//! real-time [`Solver`] with its [`Output`], [`Options`] and [`RtError`], the external wrench
//! [`Load`], and [`nalgebra`] itself (so that a user's vectors are the crate's vectors whatever
//! nalgebra version the user's own crate names). The library alone builds with
//! `default-features = false` (no command line, no plots).
//!
//! # Example: drive forces with friction at one state
//!
//! ```
//! use rps3::nalgebra::Vector3;
//! use rps3::{Output, Solver, State};
//!
//! // A built-in robot (or rps3::model::config::load_robot("robot.toml")).
//! let robot = rps3::model::presets::preset("zhang2018-regular").unwrap();
//! let solver = Solver::new(&robot); // once, outside the control loop
//! // X = (x, z, θ) in m, m, rad, with its first and second time derivatives.
//! let state = State {
//!     pos: Vector3::new(0.0, 0.515, 65f64.to_radians()),
//!     vel: Vector3::new(0.0314, 0.0, 0.0),
//!     acc: Vector3::new(0.0, -0.395, 0.0),
//! };
//! let mut out = Output::default();
//! solver.solve(&state, &mut out).unwrap(); // no heap allocation
//! // τ_ideal: frictionless; τ: with coupled friction in all nine joints (N, > 0 pushes out).
//! assert!((out.tau - out.tau_ideal).amax() > 1.0);
//! ```

// The API docs describe the internals too (each module's data flow names the private steps it
// runs): they are built with `cargo doc --document-private-items`, where links to private
// items resolve; `.ci/run` builds them with warnings as errors.
#![allow(rustdoc::private_intra_doc_links)]

pub mod control;
pub mod dynamics;
pub mod error;
pub mod friction;
pub mod identify;
pub mod integrate;
pub mod kinematics;
pub mod model;
pub mod realtime;
pub mod report;
pub mod simulate;
pub mod statics;
pub mod trajectory;

pub use error::{Error, Result};
pub use kinematics::{Pose, State};
pub use model::{Load, Robot};
pub use nalgebra;
pub use realtime::{Options, Output, RtError, Solver};
