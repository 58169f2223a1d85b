//! Trajectory sampling (INTERFACE.md [trajectory]).
