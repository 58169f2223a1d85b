//! Friction in all nine joints (paper §5, MODEL §7).
