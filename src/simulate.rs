//! Running a trajectory.
