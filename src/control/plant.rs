//! The plant interface of the closed loop (docs/model.md §12): a simulated robot that holds the
//! commanded drive forces over one controller period (zero-order hold) and reports its state,
//! its friction and which joints stick.

use crate::friction::FrictionLoads;
use nalgebra::Vector3;

/// What the plant reports at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantSample {
    /// Time, s.
    pub t: f64,
    /// Task coordinates X (m, rad).
    pub pos: Vector3<f64>,
    /// Their rates Ẋ (m/s, rad/s).
    pub vel: Vector3<f64>,
    /// Their accelerations Ẍ (m/s², rad/s²) under the held drive forces (at a period's end:
    /// the left limit, under the τ held over the period that ends there).
    pub acc: Vector3<f64>,
    /// The friction loads acting in the nine joints under the held drive forces (the plant's
    /// friction law; revolute torque N·m, prismatic force N, spherical torque N·m).
    pub loads: FrictionLoads,
    /// Stuck flags P1..3, R1..3, S1..3 (true while the joint's sliding speed is held at zero by
    /// friction).
    pub stuck: [bool; 9],
}

/// Why the plant cannot go on (exit 4): the time and the cause (naming the leg or joint and
/// the measure).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantFailure {
    /// Time, s.
    pub t: f64,
    /// The cause.
    pub cause: String,
    /// True for friction jamming (no consistent stick/slip mode).
    pub jamming: bool,
}

impl std::fmt::Display for PlantFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "plant at t = {:.6} s: {}", self.t, self.cause)
    }
}

impl From<PlantFailure> for crate::Error {
    /// A plant failure is an infeasible request (exit 4).
    fn from(p: PlantFailure) -> Self {
        crate::Error::Infeasible(p.to_string())
    }
}

/// A plant the controller drives.
///
/// Data flow: `start(t0, X0, Ẋ0, τ0) => sample at t0` (friction and stuck flags under τ0,
/// which is held from t0 on), then per period `step(τ, t_next) => sample at t_next` with τ held
/// over [t, t_next] (friction and stuck flags at t_next under τ: the left limit). `start`
/// resets the plant, so one plant serves several runs.
pub trait Plant {
    /// A name for reports (e.g. `"forward dynamics, exact stiction"`).
    fn describe(&self) -> String;
    /// Reset to `(t0, X0, Ẋ0)` with `tau` (N) held from t0.
    fn start(
        &mut self,
        t0: f64,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<PlantSample, PlantFailure>;
    /// Hold `tau` (N) from the current time to `t_next` (s) and report the state there.
    fn step(&mut self, tau: &Vector3<f64>, t_next: f64) -> Result<PlantSample, PlantFailure>;
}
