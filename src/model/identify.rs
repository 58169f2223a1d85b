//! The identification settings of a config (docs/interface.md `[identify]`; docs/model.md §13):
//! where the forward kinematics along the measured samples starts. Plain data; the estimator is
//! [`crate::identify`].

/// `[identify]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IdentifySpec {
    /// `guess`: a pose near the robot's pose at the first measured sample, in the task
    /// coordinates (m, rad; the order of [`crate::Robot::task_coordinates`]). The first sample
    /// takes the assembly mode nearest it (docs/model.md §13). `None`: the `[trajectory]` pose
    /// at t = 0.
    pub guess: Option<[f64; 3]>,
}
