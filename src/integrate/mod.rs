//! Numerical integration of ordinary differential equations for forward dynamics
//! (docs/model.md §11): explicit embedded Runge–Kutta pairs with error control — Verner's 9(8)
//! ([`vern9`], what forward dynamics integrates with), Dormand–Prince 5(4) ([`dopri5`], its short
//! landings) and DOP853 ([`dop853`], what it integrated with before; the reference of
//! `vern9`'s agreement test) —
//! and the event location built on their exact steps ([`event`]).
//!
//! The integrator never interpolates: the driver clips each step to land exactly on every
//! output time and every break of the drive input, and an event (a sign change of a switching
//! function between two accepted steps) is located by re-taking the step from its start with
//! the step length as the unknown ([`event::locate`]), so every reported state carries the
//! integrator's local accuracy, not a dense-output approximation.

pub mod dop853;
pub mod dopri5;
pub mod event;
pub mod vern9;

pub use dop853::Dop853;
pub use dopri5::{Dopri5, Step, Tolerances};
pub use vern9::Vern9;
