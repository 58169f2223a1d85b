//! The filter-bias check of `identify` (docs/model.md §13): `(nominal robot, measurements,
//! settings, identification) => per-parameter shift of the one-pass estimate when the
//! Savitzky–Golay window is shortened, and a warning when it exceeds the reported std`.
//!
//! The rates and accelerations come from the measured q through the filter of
//! [`super::filter`], whose bias grows like (ω m Δt)^(order + 1 − k): on a fast, large
//! excitation it dominates the estimates and the reported std (noise only) does not cover it.
//! The check prepares the same measurements again with the window scaled by
//! [`SHORT_WINDOW_FACTOR`] (same order), takes the one-pass linear least-squares friction
//! coefficients on both over the same samples (those the fit used; the bias of the coupling approximation is common to both and cancels,
//! the filter's bias does not: the shorter window's is smaller by about 2^(order + 1 − k)), and
//! reports per identifiable friction parameter (the others held at nominal, as in the result:
//! an unidentifiable column would make the regressor ill conditioned) shift = short − long
//! (SI) and shift/std_correlated. A parameter with |shift| > [`BIAS_THRESHOLD`]·std_correlated is named in a
//! warning that suggests a shorter `--window`. The check is a diagnostic: it never fails the
//! run; when the shorter window cannot be used (too few samples for the order, a failed
//! one-pass fit) it is skipped and says why. The payload parameters are not checked (the
//! one-pass fit holds them at nominal).

use super::data::Measurements;
use super::estimate::{one_pass_start, Identification};
use super::prepare::{prepare, Prepare, Prepared};

/// The shorter window is this fraction of `--window` (same order).
pub const SHORT_WINDOW_FACTOR: f64 = 0.5;
/// An identifiable parameter whose estimate shifts by more than this many std_correlated
/// between the two windows is reported as biased by the filter.
pub const BIAS_THRESHOLD: f64 = 3.0;

/// The shift of one friction parameter between the two windows.
#[derive(Debug, Clone, PartialEq)]
pub struct Shift {
    /// The parameter's name (as in `parameters`).
    pub name: String,
    /// One-pass estimate with the `--window` filter (over the checked parameters), SI.
    pub one_pass: f64,
    /// One-pass estimate with the shorter window, SI.
    pub one_pass_short: f64,
    /// one_pass_short − one_pass, SI.
    pub shift: f64,
    /// shift / std_correlated of the reported estimate (∞ when that std is 0).
    pub shift_std: f64,
    /// |shift_std| > [`BIAS_THRESHOLD`].
    pub biased: bool,
}

/// The result of the check.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterBias {
    /// The shorter window actually used, s (2m'Δt).
    pub short_window_s: f64,
    /// The threshold in std_correlated ([`BIAS_THRESHOLD`]).
    pub threshold_std: f64,
    /// One entry per identifiable friction parameter (empty when skipped).
    pub shifts: Vec<Shift>,
    /// Why the check was not run (`None`: it was).
    pub skipped: Option<String>,
    /// The warning (`None`: no identifiable parameter shifted beyond the threshold).
    pub warning: Option<String>,
}

/// `(samples prepared with the shorter window, times kept with the window used) => the former
/// restricted to those times`: both fits then see the same samples, so only the filter
/// differs (the one-pass model's own misfit, sample by sample, cancels). Both time lists are
/// increasing and taken from the same file, so equal times are bit-identical.
fn same_samples(mut short: Prepared, keep: &[f64]) -> Prepared {
    let mut j = 0;
    let mut w = 0;
    for i in 0..short.t.len() {
        while j < keep.len() && keep[j] < short.t[i] {
            j += 1;
        }
        if j < keep.len() && keep[j] == short.t[i] {
            short.t[w] = short.t[i];
            short.states[w] = short.states[i];
            short.tau[w] = short.tau[i];
            w += 1;
        }
    }
    short.t.truncate(w);
    short.states.truncate(w);
    short.tau.truncate(w);
    short
}

/// `(nominal, measurements, settings, prepared with settings, its identification) => check`
/// (module doc). Never an error: a shorter window that cannot be used gives `skipped`.
pub fn filter_bias(
    nominal: &crate::Robot,
    meas: &Measurements,
    settings: &Prepare,
    prep: &Prepared,
    id: &Identification,
) -> FilterBias {
    // Identifiable friction parameters only: the unidentifiable ones (held at nominal in the
    // result) would make the one-pass regressor ill conditioned and amplify small changes of
    // the rates into the others.
    let checked: Vec<_> = id
        .parameters
        .iter()
        .filter(|e| e.param.is_friction() && e.identifiable)
        .collect();
    let params: Vec<_> = checked.iter().map(|e| e.param).collect();
    let short = Prepare {
        window_s: settings.window_s * SHORT_WINDOW_FACTOR,
        ..settings.clone()
    };
    let mut out = FilterBias {
        short_window_s: short.window_s,
        threshold_std: BIAS_THRESHOLD,
        shifts: Vec::new(),
        skipped: None,
        warning: None,
    };
    let values = prepare(nominal, meas, &short).and_then(|p| {
        if let Some(f) = &p.filter {
            out.short_window_s = 2.0 * f.half_width as f64 * f.dt;
        }
        let s = one_pass_start(nominal, &same_samples(p, &prep.t), &params)?;
        Ok((one_pass_start(nominal, prep, &params)?, s))
    });
    let (long, short_values) = match values {
        Ok(v) => v,
        Err(e) => {
            out.skipped = Some(format!(
                "the shorter window ({:.4} s) could not be used: {e}",
                out.short_window_s
            ));
            return out;
        }
    };
    for (k, e) in checked.iter().enumerate() {
        let shift = short_values[k] - long[k];
        let shift_std = if e.std_correlated > 0.0 {
            shift / e.std_correlated
        } else {
            f64::INFINITY * shift.signum()
        };
        out.shifts.push(Shift {
            name: e.param.name(),
            one_pass: long[k],
            one_pass_short: short_values[k],
            shift,
            shift_std,
            biased: shift_std.abs() > BIAS_THRESHOLD,
        });
    }
    let biased: Vec<String> = out
        .shifts
        .iter()
        .filter(|s| s.biased)
        .map(|s| {
            format!(
                "{} by {:.3e} ({:.1} std_correlated)",
                s.name, s.shift, s.shift_std
            )
        })
        .collect();
    if !biased.is_empty() {
        let window = prep
            .filter
            .as_ref()
            .map_or(settings.window_s, |f| 2.0 * f.half_width as f64 * f.dt);
        out.warning = Some(format!(
            "filter bias: with the Savitzky–Golay window shortened from {window:.4} s to {:.4} s \
             (order {}) the one-pass estimates move by more than {BIAS_THRESHOLD} std_correlated: \
             {}; the derivative filter biases these estimates beyond their reported std (motion \
             too fast or too large for the window): rerun with a shorter --window (e.g. \
             --window {:.4}) and check that the noise warnings stay quiet",
            out.short_window_s,
            settings.order,
            biased.join(", "),
            out.short_window_s
        ));
    }
    out
}
