//! Closed-loop control with friction compensation (docs/model.md §12): a discrete controller
//! at rate f_c with zero-order hold on a plant, measuring the leg displacements.
//!
//! - [`plant`]: the [`Plant`] interface (hold τ over a period, report state, friction, stuck
//!   joints);
//! - [`rigid`]: a frictionless rigid-body plant (tests, cross-checks);
//! - [`forward_plant`]: the forward-dynamics plant with coupled friction and stiction;
//! - [`mod@bench`]: the controller's cost per period and the closed-loop wall time;
//! - [`bound`]: the zero-order-hold bound of the tracking error with a perfect model;
//! - [`gains`]: the joint-space model, default gains and the discrete stability check;
//! - [`model_eval`]: the model at a state for every geometry (real-time paths for the paper's
//!   family, general kinematics and the dense path otherwise);
//! - [`measure`]: encoder noise and the velocity estimate;
//! - [`law`]: the PD + feedforward laws and computed torque, feedforward by the real-time solver;
//! - [`row`]: one row of a run;
//! - [`run`]: one run of one law, rows at t_k = k/f_c;
//! - [`session`]: a whole job: gains once, the configured law or every law;
//! - [`select`]: the plant a job runs on (the model with its `[plant]` overrides);
//! - [`metrics`]: RMS/max tracking error, effort, platform errors, improvement.

pub mod bench;
pub mod bound;
pub mod forward_plant;
pub mod gains;
pub mod law;
pub mod measure;
pub mod metrics;
pub mod model_eval;
pub mod plant;
pub mod rigid;
pub mod row;
pub mod run;
pub mod select;
pub mod session;

pub use forward_plant::ForwardPlant;
pub use gains::Gains;
pub use law::{Command, Controller};
pub use metrics::{improvement, Metrics};
pub use plant::{Plant, PlantFailure, PlantSample};
pub use rigid::RigidPlant;
pub use row::Row;
pub use run::{run_law, LawRun, Settings};
pub use select::plant_for;
pub use session::{run_session, Session};
