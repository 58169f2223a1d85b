//! Statics and singularities (paper §1, docs/model.md §4): screws, mobility by screw theory,
//! type I / type II / constraint singularity diagnostics.

pub mod mobility;
pub mod screw;
pub mod singularity;
