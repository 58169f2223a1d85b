//! Identification of the friction (and optionally the payload) from measured leg displacements
//! and drive forces (docs/model.md §13), and the design of exciting trajectories.
//!
//! Data flow: [`data`] (the measurement CSV, validated) → [`mod@prepare`] (forward kinematics along
//! the samples, zero-phase [`filter`] for the rates, velocity-reversal handling) → [`mod@estimate`]
//! (one-pass linear least squares, then Levenberg–Marquardt [`lm`] on the coupled model; std,
//! identifiability, cond) over the parameters of [`params`]. [`excite`] designs a [`fourier`]
//! trajectory that makes the estimator's Jacobian well conditioned ([`nelder_mead`]).
//! [`bias`] checks the estimates against a shorter filter window (the filter's own bias).

pub mod bias;
pub mod bias_result;
pub mod data;
pub mod estimate;
pub mod excite;
pub mod filter;
pub mod fourier;
pub mod lm;
pub mod nelder_mead;
pub mod params;
pub mod prepare;
pub mod synthetic;

pub use data::{read_measurements, Measurements};
pub use estimate::{estimate, Estimate, Identification};
pub use params::{Param, ParamSet};
pub use prepare::{prepare, Prepare, Prepared};

/// `(nominal robot, measurements, settings, parameter set) => identification`:
/// [`fn@prepare`] then [`fn@estimate`], then the filter-bias check of [`bias`] (its result in
/// `filter_bias`, its warning, if any, appended to the prepared samples' `warnings`).
pub fn identify(
    robot: &crate::Robot,
    meas: &Measurements,
    settings: &Prepare,
    set: ParamSet,
) -> crate::Result<(Prepared, Identification)> {
    let mut prep = prepare(robot, meas, settings)?;
    let mut id = estimate(robot, &prep, set)?;
    let check = bias::filter_bias(robot, meas, settings, &prep, &id);
    prep.warnings.extend(check.warning.clone());
    id.filter_bias = Some(check);
    Ok((prep, id))
}
