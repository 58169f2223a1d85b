//! rps3: kinematics and dynamics of 3-RPS parallel robots with load-dependent friction in
//! every joint (Zhang et al. 2018, "Dynamic modeling of 3-RPS parallel robot considering
//! joint friction"). See `README.md` for a tour and `docs/model.md` for the equations.
//!
//! Data flow: [`model`] (robot and config) → [`trajectory`] → [`kinematics`] → [`statics`]
//! (screws, mobility, singularities) → [`dynamics`] (Lagrange, Newton–Euler) → [`friction`]
//! → [`simulate`] / [`control`] (closed loop) → [`report`]. The CLI (`src/main.rs`, `src/cli/`) is a thin layer on top.

pub mod control;
pub mod dynamics;
pub mod error;
pub mod friction;
pub mod kinematics;
pub mod model;
pub mod realtime;
pub mod report;
pub mod simulate;
pub mod statics;
pub mod trajectory;

pub use error::{Error, Result};
pub use kinematics::{Pose, State};
pub use model::Robot;
