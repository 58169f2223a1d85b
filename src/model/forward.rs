//! The forward-dynamics settings of a config (docs/interface.md `[forward]`; docs/model.md §11):
//! how long, how many output rows, which drive forces, from which state, which stiction model
//! and tolerances. Plain data; the simulation is [`crate::dynamics::forward_run`].

/// Default relative tolerance of the integrator.
pub const DEFAULT_RTOL: f64 = 1e-9;
/// Default absolute tolerance of the integrator (state units m, rad, m/s, rad/s, J).
pub const DEFAULT_ATOL: f64 = 1e-12;
/// Default number of output rows without a trajectory.
pub const DEFAULT_SAMPLES: usize = 1001;

/// Stiction model (`stiction`, docs/model.md §11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stiction {
    /// Set-valued Coulomb friction with event-driven stick/slip switching.
    Exact,
    /// ADAMS-style smooth law with transition velocity v_s (m/s at the sliding surface).
    Regularized {
        /// v_s, m/s.
        transition_velocity: f64,
    },
}

impl Stiction {
    /// The config spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Stiction::Exact => "exact",
            Stiction::Regularized { .. } => "regularized",
        }
    }
}

/// The drive forces (`drive`).
#[derive(Debug, Clone, PartialEq)]
pub enum DriveSpec {
    /// τ(t) of the inverse model with coupled friction along `[trajectory]` (the round trip).
    Inverse,
    /// τ constant (`forces`, N).
    Constant([f64; 3]),
    /// τ linear in t between the rows of a CSV file (`file`: columns t, tau_1, tau_2, tau_3 in
    /// s and N), already loaded.
    File {
        /// The path as written in the config.
        path: String,
        /// Row times, s (strictly increasing).
        t: Vec<f64>,
        /// Row forces, N.
        tau: Vec<[f64; 3]>,
    },
}

/// The initial state (`start`).
#[derive(Debug, Clone, PartialEq)]
pub enum StartSpec {
    /// The trajectory's state at t = 0.
    Trajectory,
    /// Task coordinates and their rates (m, rad, m/s, rad/s), in the robot's task order.
    State {
        /// X₀.
        pos: [f64; 3],
        /// Ẋ₀.
        vel: [f64; 3],
    },
}

/// `[forward]` (docs/interface.md).
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardSpec {
    /// Simulated time, s. Default: the trajectory's duration (required without one).
    pub duration: f64,
    /// Output rows at t_i = i·duration/(samples − 1) (≥ 2). Default: the trajectory's samples,
    /// else [`DEFAULT_SAMPLES`].
    pub samples: usize,
    /// Drive forces. Default [`DriveSpec::Inverse`].
    pub drive: DriveSpec,
    /// Initial state. Default [`StartSpec::Trajectory`].
    pub start: StartSpec,
    /// Stiction model. Default [`Stiction::Exact`].
    pub stiction: Stiction,
    /// Relative tolerance. Default [`DEFAULT_RTOL`].
    pub rtol: f64,
    /// Absolute tolerance. Default [`DEFAULT_ATOL`].
    pub atol: f64,
}
