//! Forward kinematics q => X.
