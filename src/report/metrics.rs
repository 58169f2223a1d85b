//! Friction-effect metrics (docs/model.md §8): `(τ0, τ) over samples => peak, rms, mean and max pointwise`.
//!
//! With Δ = τ − τ0 per leg over the samples t_i = i·T/(N−1):
//! peak = max|Δ| / max|τ0|; rms = √mean(Δ²) / √mean(τ0²); mean pointwise = mean of |Δ|/|τ0| and
//! max pointwise = max of |Δ|/|τ0|, both over the samples with |τ0| ≥ 0.01·max|τ0|.

use serde::Serialize;

/// Fraction of max|τ0| below which a sample is left out of the pointwise metrics.
pub const POINTWISE_FLOOR: f64 = 0.01;

/// The four metrics of one leg (fractions, not percent).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrictionEffect {
    /// max|Δ| / max|τ0|.
    pub peak: f64,
    /// √mean(Δ²) / √mean(τ0²).
    pub rms: f64,
    /// mean |Δ|/|τ0| over the kept samples.
    pub mean_pointwise: f64,
    /// max |Δ|/|τ0| over the kept samples.
    pub max_pointwise: f64,
    /// Samples left out of the pointwise metrics (|τ0| < 0.01·max|τ0|).
    pub excluded: usize,
    /// Samples used.
    pub samples: usize,
}

/// `(τ0, τ) => metrics`; `None` for empty input.
pub fn friction_effect(tau0: &[f64], tau: &[f64]) -> Option<FrictionEffect> {
    let n = tau0.len().min(tau.len());
    if n == 0 {
        return None;
    }
    let (max0, rms0) = peak_rms(&tau0[..n]);
    let d: Vec<f64> = (0..n).map(|i| tau[i] - tau0[i]).collect();
    let (maxd, rmsd) = peak_rms(&d);
    let floor = POINTWISE_FLOOR * max0;
    let kept: Vec<f64> = (0..n)
        .filter(|&i| tau0[i].abs() >= floor && tau0[i] != 0.0)
        .map(|i| d[i].abs() / tau0[i].abs())
        .collect();
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    Some(FrictionEffect {
        peak: ratio(maxd, max0),
        rms: ratio(rmsd, rms0),
        mean_pointwise: if kept.is_empty() {
            f64::NAN
        } else {
            kept.iter().sum::<f64>() / kept.len() as f64
        },
        max_pointwise: kept.iter().cloned().fold(f64::NAN, f64::max),
        excluded: n - kept.len(),
        samples: n,
    })
}

/// Peak |v| and RMS √mean(v²) of a series (units of v); NaN for an empty series.
pub fn peak_rms(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let peak = v.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    (peak, rms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_by_hand() {
        let t0 = [100.0, -200.0, 0.5, 50.0];
        let t = [110.0, -180.0, 1.5, 50.0];
        let e = friction_effect(&t0, &t).unwrap();
        assert!((e.peak - 20.0 / 200.0).abs() < 1e-15);
        let rms_d = ((100.0 + 400.0 + 1.0) / 4.0f64).sqrt();
        let rms_0 = ((1e4 + 4e4 + 0.25 + 2500.0) / 4.0f64).sqrt();
        assert!((e.rms - rms_d / rms_0).abs() < 1e-15);
        // |τ0| = 0.5 < 0.01·200 = 2 is left out.
        assert_eq!(e.excluded, 1);
        assert!((e.mean_pointwise - (0.1 + 0.1 + 0.0) / 3.0).abs() < 1e-15);
        assert!((e.max_pointwise - 0.1).abs() < 1e-15);
        let (p, r) = peak_rms(&t0);
        assert_eq!(p, 200.0);
        assert!((r - rms_0).abs() < 1e-12);
    }
}
