//! The filter-bias check of `identify` (docs/model.md §13): `(nominal robot, measurements,
//! settings, identification) => per-parameter shift of the one-pass estimate when the
//! Savitzky–Golay window is shortened, its own noise, and a warning when the shift is both
//! beyond that noise and beyond the reported std`.
//!
//! The rates and accelerations come from the measured q through the filter of
//! [`super::filter`], whose bias grows like (ω m Δt)^(order + 1 − k): on a fast, large
//! excitation it dominates the estimates and the reported std (noise only) does not cover it.
//! The check prepares the same measurements again with the window scaled by
//! [`SHORT_WINDOW_FACTOR`] (same order), takes the one-pass linear least-squares friction
//! coefficients on both over the same samples (those the fit used; the bias of the coupling
//! approximation is common to both and cancels, the filter's bias does not: the shorter
//! window's is smaller by about 2^(order + 1 − k)), per identifiable friction parameter (the
//! others held at nominal, as in the result: an unidentifiable column would make the regressor
//! ill conditioned): shift = short − long (SI).
//!
//! **The shift's own noise.** Both estimates come from the same data, so the noise of the shift
//! is neither that of one estimate nor their sum: the measurement noise common to both cancels,
//! the extra derivative noise of the shorter window (encoder noise amplified ≈ 2^(k + 1/2)
//! times) does not, and std_correlated (a force-residual measure) counts neither. The check
//! estimates it by the delete-a-block jackknife: the used samples are cut into B contiguous
//! blocks ([`JACKKNIFE_BLOCKS`], fewer when a block would be shorter than
//! [`JACKKNIFE_BLOCK_WINDOWS`] filter windows: blocks much longer than the window carry
//! nearly independent noise), shift_(b) is the shift with block b left out of both fits, and
//! noise² = (B − 1)/B · Σ_b (shift_(b) − mean)² (the jackknife variance of a smooth statistic of
//! block-independent data; no noise model needed). A deterministic filter bias is alike in
//! every block and barely moves shift_(b), so it does not inflate the noise.
//!
//! **Verdict.** A parameter is reported as biased when |shift| > [`BIAS_THRESHOLD`]·noise (the
//! shift is not noise) and |shift| > [`BIAS_THRESHOLD`]·std_correlated (it matters: a bias
//! within a few reported error bars changes no conclusion; on noise-free data the noise is
//! tiny and this alone decides). It is named in a warning that suggests a shorter
//! `--window`. The check is a diagnostic: it never fails the run; when the shorter window
//! cannot be used (too few samples for the order, a failed one-pass fit) it is skipped and says
//! why; with fewer than [`MIN_BLOCKS`] blocks the noise is unknown (∞) and nothing is flagged.
//! The payload parameters are not checked (the one-pass fit holds them at nominal).

pub use super::bias_result::{FilterBias, Shift};
use super::data::Measurements;
use super::estimate::{Identification, OnePass};
use super::prepare::{prepare, Prepare, Prepared};

/// The shorter window is this fraction of `--window` (same order).
pub const SHORT_WINDOW_FACTOR: f64 = 0.5;
/// An identifiable parameter whose estimate shifts by more than this many standard deviations
/// of the shift's own noise and by more than this many std_correlated between the two windows
/// is reported as biased by the filter.
pub const BIAS_THRESHOLD: f64 = 3.0;
/// Blocks of the delete-a-block jackknife of the shift's noise (module doc).
pub const JACKKNIFE_BLOCKS: usize = 10;
/// Each jackknife block spans at least this many filter windows (2m + 1 samples of the
/// `--window` filter); fewer blocks are used otherwise.
pub const JACKKNIFE_BLOCK_WINDOWS: usize = 4;
/// Fewest jackknife blocks for a noise estimate.
pub const MIN_BLOCKS: usize = 4;

/// `(prepared samples, times to keep) => the former restricted to those times`: applied both
/// ways, both fits see the same samples, so only the filter differs (the one-pass model's own
/// misfit, sample by sample, cancels). Both time lists are increasing and taken from the same
/// file, so equal times are bit-identical.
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

/// `(samples n, filter window in samples) => jackknife blocks`: [`JACKKNIFE_BLOCKS`], fewer so
/// that each block spans [`JACKKNIFE_BLOCK_WINDOWS`] windows; 0 when that leaves fewer than
/// [`MIN_BLOCKS`].
pub fn jackknife_blocks(n: usize, window_samples: usize) -> usize {
    let b = JACKKNIFE_BLOCKS.min(n / (JACKKNIFE_BLOCK_WINDOWS * window_samples.max(1)));
    if b >= MIN_BLOCKS {
        b
    } else {
        0
    }
}

/// `(one-pass problems with the long and the short window over the same samples, blocks) =>
/// (shift per parameter, its jackknife std)` (module doc); std ∞ when `blocks` is 0.
pub fn shift_and_noise(
    long: &OnePass,
    short: &OnePass,
    blocks: usize,
) -> crate::Result<(Vec<f64>, Vec<f64>)> {
    let n = long.samples();
    let shift = |keep: &[usize]| -> crate::Result<Vec<f64>> {
        let (a, b) = (long.solve(keep)?, short.solve(keep)?);
        Ok(b.iter().zip(&a).map(|(s, l)| s - l).collect())
    };
    let all: Vec<usize> = (0..n).collect();
    let full = shift(&all)?;
    if blocks == 0 {
        return Ok((full.clone(), vec![f64::INFINITY; full.len()]));
    }
    let mut left_out = Vec::with_capacity(blocks);
    for b in 0..blocks {
        let (lo, hi) = (b * n / blocks, (b + 1) * n / blocks);
        let keep: Vec<usize> = (0..lo).chain(hi..n).collect();
        left_out.push(shift(&keep)?);
    }
    let k = blocks as f64;
    let noise = (0..full.len())
        .map(|p| {
            let mean = left_out.iter().map(|s| s[p]).sum::<f64>() / k;
            let ss = left_out.iter().map(|s| (s[p] - mean).powi(2)).sum::<f64>();
            ((k - 1.0) / k * ss).sqrt()
        })
        .collect();
    Ok((full, noise))
}

/// `a / b`, ±∞ (the sign of a) when b is 0.
fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        f64::INFINITY * a.signum()
    }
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
    let window = prep
        .filter
        .as_ref()
        .map_or(settings.window_s, |f| 2.0 * f.half_width as f64 * f.dt);
    let window_samples = prep.filter.as_ref().map_or(1, |f| 2 * f.half_width + 1);
    let mut out = FilterBias {
        short_window_s: short.window_s,
        threshold_std: BIAS_THRESHOLD,
        jackknife_blocks: 0,
        shifts: Vec::new(),
        skipped: None,
        warning: None,
    };
    let values = prepare(nominal, meas, &short).and_then(|p| {
        if let Some(f) = &p.filter {
            out.short_window_s = 2.0 * f.half_width as f64 * f.dt;
        }
        // The samples both preparations kept (the reversal rule may drop a few differently).
        let short_prep = same_samples(p, &prep.t);
        let long_prep = same_samples(prep.clone(), &short_prep.t);
        let s = OnePass::new(nominal, &short_prep, &params)?;
        let l = OnePass::new(nominal, &long_prep, &params)?;
        let all: Vec<usize> = (0..l.samples()).collect();
        out.jackknife_blocks = jackknife_blocks(l.samples(), window_samples);
        let (shift, noise) = shift_and_noise(&l, &s, out.jackknife_blocks)?;
        Ok((l.solve(&all)?, shift, noise))
    });
    let (long, shift, noise) = match values {
        Ok(v) => v,
        Err(e) => {
            out.skipped = Some(format!(
                "the shorter window ({:.4} s) could not be used: {e}",
                out.short_window_s
            ));
            out.jackknife_blocks = 0;
            return out;
        }
    };
    for (k, e) in checked.iter().enumerate() {
        let shift_z = ratio(shift[k], noise[k]);
        out.shifts.push(Shift {
            name: e.param.name(),
            one_pass: long[k],
            one_pass_short: long[k] + shift[k],
            shift: shift[k],
            shift_std: ratio(shift[k], e.std_correlated),
            shift_noise_std: noise[k],
            shift_z,
            biased: shift_z.abs() > BIAS_THRESHOLD
                && shift[k].abs() > BIAS_THRESHOLD * e.std_correlated,
        });
    }
    let biased: Vec<String> = out
        .shifts
        .iter()
        .filter(|s| s.biased)
        .map(|s| {
            format!(
                "{} by {:.3e} ({:.1} times its noise, {:.1} std_correlated)",
                s.name, s.shift, s.shift_z, s.shift_std
            )
        })
        .collect();
    if !biased.is_empty() {
        out.warning = Some(format!(
            "filter bias: with the Savitzky–Golay window shortened from {window:.4} s to {:.4} s \
             (order {}) the one-pass estimates move by more than {BIAS_THRESHOLD} times the \
             shift's own noise (jackknife over {} blocks) and by more than \
             {BIAS_THRESHOLD} std_correlated: {}; the derivative filter biases these estimates beyond their \
             reported std (motion too fast or too large for the window): rerun with a shorter \
             --window (e.g. --window {:.4}) and check that the noise warnings stay quiet",
            out.short_window_s,
            settings.order,
            out.jackknife_blocks,
            biased.join(", "),
            out.short_window_s
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::synthetic::Gaussian;
    use nalgebra::{DMatrix, DVector};

    /// A one-pass problem rhs = W·d + noise with nominal 0 and unit scales (θ = d).
    fn problem(w: &DMatrix<f64>, rhs: DVector<f64>) -> OnePass {
        OnePass {
            w: w.clone(),
            rhs,
            nom: vec![0.0; w.ncols()],
            scale: vec![1.0; w.ncols()],
        }
    }

    #[test]
    fn the_jackknife_std_is_the_shift_s_own_noise() {
        // Two "windows" over the same samples: noise common to both (σ = 5, cancels in the
        // shift) plus extra noise in the second (σ = 1): the shift's std is
        // √((WᵀW)⁻¹_kk), far below either estimate's. The jackknife must find it (mean
        // variance over trials within 15 %), and a constant offset of the second (a bias,
        // alike in every block) must not inflate it.
        let mut g = Gaussian::new(7);
        let n = 1200;
        let w = DMatrix::from_fn(3 * n, 2, |r, c| {
            let t = (r / 3) as f64 * 0.01;
            if c == 0 {
                (t * (1.0 + (r % 3) as f64)).sin().signum()
            } else {
                (0.7 * t).cos() + 0.1 * (r % 3) as f64
            }
        });
        let truth = (w.transpose() * &w).try_inverse().unwrap();
        let (mut var, mut biased_var, trials) = ([0.0; 2], [0.0; 2], 100);
        let blocks = jackknife_blocks(n, 21);
        assert_eq!(blocks, 10);
        for _ in 0..trials {
            let common = DVector::from_fn(3 * n, |_, _| 5.0 * g.sample());
            let extra = DVector::from_fn(3 * n, |_, _| g.sample());
            let long = problem(&w, &w * DVector::from_vec(vec![0.3, -1.0]) + &common);
            let short = problem(&w, &long.rhs + &extra);
            let (_, noise) = shift_and_noise(&long, &short, blocks).unwrap();
            let offset = problem(&w, &short.rhs + &w.column(0) * 0.2);
            let (shift_b, noise_b) = shift_and_noise(&long, &offset, blocks).unwrap();
            assert!(shift_b[0] > 0.1, "{shift_b:?}");
            for k in 0..2 {
                var[k] += noise[k] * noise[k] / trials as f64;
                biased_var[k] += noise_b[k] * noise_b[k] / trials as f64;
            }
        }
        for k in 0..2 {
            let r = var[k] / truth[(k, k)];
            assert!(
                (r - 1.0).abs() < 0.15,
                "k {k}: jackknife / true variance {r}"
            );
            assert!(
                (biased_var[k] / var[k] - 1.0).abs() < 1e-6,
                "{biased_var:?} {var:?}"
            );
        }
        // Too few samples for 4 blocks of 4 windows: no noise estimate, nothing flagged.
        assert_eq!(jackknife_blocks(100, 21), 0);
        let few = problem(&w, DVector::zeros(3 * n));
        let (_, inf) = shift_and_noise(&few, &few, 0).unwrap();
        assert!(inf.iter().all(|v| v.is_infinite()));
    }
}
