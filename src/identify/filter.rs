//! Zero-phase Savitzky–Golay differentiation of uniformly sampled signals (docs/model.md §13):
//! `(f_i, Δt) => (f̂_i, ḟ_i, f̈_i)` at the interior samples i = m … n − m − 1.
//!
//! At each sample the polynomial of degree `order` that fits the 2m + 1 samples i − m … i + m in
//! the least-squares sense is evaluated (and differentiated) at its centre. The window is
//! symmetric, so the filter has zero phase: a sinusoid is scaled, never delayed. The first and
//! last m samples have no full window and are dropped (never extrapolated). The filter is exact
//! for polynomials of degree ≤ `order` (tested), and for a sinusoid of angular frequency ω the
//! relative error of the k-th derivative grows like (ω m Δt)^(order + 1 − k) for small ω m Δt.
//! White noise of σ on f gives σ·‖w_k‖₂ on the k-th derivative ([`SavitzkyGolay::noise_gain`]).

use crate::{Error, Result};
use nalgebra::DMatrix;

/// The default polynomial degree.
pub const DEFAULT_ORDER: usize = 5;
/// The default window duration 2mΔt, s (at 1 kHz: m = 80, 161 samples). With
/// [`DEFAULT_ORDER`] it suits motion below about 2 Hz: at 1 Hz the acceleration's relative bias
/// is about 1e-4 (8e-5, tested) and 1 µm of encoder noise at 1 kHz gives about 3e-4 m/s² (gain 286 s⁻²).
pub const DEFAULT_WINDOW_S: f64 = 0.16;

/// Weights of a Savitzky–Golay filter: value, first and second derivative at the window centre.
#[derive(Debug, Clone, PartialEq)]
pub struct SavitzkyGolay {
    /// Half-width m: the window is 2m + 1 samples.
    pub half_width: usize,
    /// Polynomial degree (2 ≤ order ≤ 2m).
    pub order: usize,
    /// Sample spacing Δt, s.
    pub dt: f64,
    /// w\[k\]\[j\], j = 0 … 2m: f⁽ᵏ⁾(t_i) ≈ Σ_j w\[k\]\[j\] f_{i − m + j}, k = 0, 1, 2 (units 1, 1/s, 1/s²).
    pub weights: [Vec<f64>; 3],
}

impl SavitzkyGolay {
    /// `(m, order, Δt) => weights` by the least-squares fit of a polynomial in the scaled
    /// abscissa s = j/m ∈ [−1, 1] (well conditioned): c = (AᵀA)⁻¹Aᵀf, f⁽ᵏ⁾(0) = k!·c_k/(mΔt)ᵏ.
    /// Errors (as a config error on `key`): m = 0, order < 2 or order > 2m, Δt not positive.
    pub fn new(half_width: usize, order: usize, dt: f64, key: &str) -> Result<Self> {
        let bad = |r: String| Error::config("command line", key, r);
        if half_width == 0 {
            return Err(bad("the filter window needs at least 3 samples".into()));
        }
        if order < 2 || order > 2 * half_width {
            return Err(bad(format!(
                "polynomial order {order} must be in 2 ..= {} (window of {} samples)",
                2 * half_width,
                2 * half_width + 1
            )));
        }
        if !(dt > 0.0) || !dt.is_finite() {
            return Err(bad(format!("sample spacing {dt} s is not positive")));
        }
        let m = half_width;
        let rows = 2 * m + 1;
        let a = DMatrix::from_fn(rows, order + 1, |r, c| {
            let s = (r as f64 - m as f64) / m as f64;
            s.powi(c as i32)
        });
        let ata = a.transpose() * &a;
        let inv = ata
            .try_inverse()
            .ok_or_else(|| bad("singular Savitzky–Golay normal matrix".into()))?;
        let p = inv * a.transpose(); // (order+1) × rows
        let h = m as f64 * dt;
        let weights = [
            p.row(0).iter().copied().collect(),
            p.row(1).iter().map(|w| w / h).collect(),
            p.row(2).iter().map(|w| 2.0 * w / (h * h)).collect(),
        ];
        Ok(SavitzkyGolay {
            half_width,
            order,
            dt,
            weights,
        })
    }

    /// `(window duration 2mΔt in s, order, Δt) => filter` with m = round(duration/(2Δt)) ≥ 1.
    pub fn with_duration(window_s: f64, order: usize, dt: f64, key: &str) -> Result<Self> {
        if !(window_s > 0.0) || !window_s.is_finite() {
            return Err(Error::config(
                "command line",
                key,
                format!("window {window_s} s is not positive"),
            ));
        }
        let m = ((window_s / (2.0 * dt)).round() as usize).max(1);
        Self::new(m, order, dt, key)
    }

    /// The noise gain ‖w_k‖₂ of derivative k (σ_out = gain · σ_in for white noise).
    pub fn noise_gain(&self, k: usize) -> f64 {
        self.weights[k].iter().map(|w| w * w).sum::<f64>().sqrt()
    }

    /// `ω (rad/s) => [g₁, g₂]`: the filter's rate and acceleration of a sinusoid of angular
    /// frequency ω relative to the exact ones (1 for an exact filter). The weights are odd
    /// (k = 1) and even (k = 2) about the centre, so the filter has zero phase and
    /// g₁ = Σ_j w₁\[j\] sin(ωτ_j)/ω, g₂ = −Σ_j w₂\[j\] cos(ωτ_j)/ω², τ_j = (j − m)Δt; the relative
    /// errors g − 1 grow like (ω m Δt)^(order + 1 − k) (module doc).
    pub fn gains(&self, omega: f64) -> [f64; 2] {
        let m = self.half_width as f64;
        let tau = |j: usize| omega * (j as f64 - m) * self.dt;
        let g1: f64 = (self.weights[1].iter().enumerate())
            .map(|(j, w)| w * tau(j).sin())
            .sum();
        let g2: f64 = (self.weights[2].iter().enumerate())
            .map(|(j, w)| w * tau(j).cos())
            .sum();
        [g1 / omega, -g2 / (omega * omega)]
    }

    /// `f => [(f̂, ḟ, f̈)]` at samples m … n − m − 1 (empty when n < 2m + 1); entry i of the
    /// result belongs to sample i + m.
    pub fn apply(&self, f: &[f64]) -> Vec<[f64; 3]> {
        let w = 2 * self.half_width + 1;
        if f.len() < w {
            return Vec::new();
        }
        f.windows(w)
            .map(|win| {
                std::array::from_fn(|k| {
                    self.weights[k]
                        .iter()
                        .zip(win)
                        .map(|(a, b)| a * b)
                        .sum::<f64>()
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_polynomials_up_to_the_order() {
        let dt = 1e-3;
        for order in [2, 3, 5, 7] {
            let sg = SavitzkyGolay::new(20, order, dt, "k").unwrap();
            let c = [0.3, -1.2, 2.5, 0.7, -3.0, 1.1, 0.4, -0.9];
            let p = |t: f64| (0..=order).map(|k| c[k] * t.powi(k as i32)).sum::<f64>();
            let dp = |t: f64| {
                (1..=order)
                    .map(|k| k as f64 * c[k] * t.powi(k as i32 - 1))
                    .sum::<f64>()
            };
            let ddp = |t: f64| {
                (2..=order)
                    .map(|k| (k * (k - 1)) as f64 * c[k] * t.powi(k as i32 - 2))
                    .sum::<f64>()
            };
            let f: Vec<f64> = (0..100).map(|i| p(i as f64 * dt)).collect();
            let out = sg.apply(&f);
            assert_eq!(out.len(), 100 - 40);
            for (i, o) in out.iter().enumerate() {
                let t = (i + 20) as f64 * dt;
                assert!((o[0] - p(t)).abs() < 1e-12, "order {order}");
                assert!((o[1] - dp(t)).abs() < 1e-8 * dp(t).abs().max(1.0));
                assert!((o[2] - ddp(t)).abs() < 1e-6 * ddp(t).abs().max(1.0));
            }
        }
    }

    #[test]
    fn zero_phase_and_stated_error_on_a_sinusoid() {
        // 1 Hz sinusoid at 1 kHz with the default window: value, rate and acceleration within
        // the stated small-ωmΔt error, no delay (an odd signal about the centre stays odd).
        let dt = 1e-3;
        let sg = SavitzkyGolay::with_duration(DEFAULT_WINDOW_S, DEFAULT_ORDER, dt, "k").unwrap();
        let w = 2.0 * std::f64::consts::PI;
        let f: Vec<f64> = (0..2001).map(|i| (w * i as f64 * dt).sin()).collect();
        let out = sg.apply(&f);
        let m = sg.half_width;
        let mut err = [0.0f64; 3];
        for (i, o) in out.iter().enumerate() {
            let t = (i + m) as f64 * dt;
            err[0] = err[0].max((o[0] - (w * t).sin()).abs());
            err[1] = err[1].max((o[1] - w * (w * t).cos()).abs() / w);
            err[2] = err[2].max((o[2] + w * w * (w * t).sin()).abs() / (w * w));
        }
        let x = w * m as f64 * dt;
        for (k, e) in err.iter().enumerate() {
            assert!(*e < x.powi((sg.order + 1 - k) as i32), "k = {k}: {e}");
        }
        assert!(err[2] < 1e-4, "{err:?}");
        assert!((sg.noise_gain(2) - 285.65).abs() < 0.1);
    }

    #[test]
    fn gains_are_the_filter_s_response_to_a_sinusoid() {
        // The filter is linear: on sin(ωt + φ) its rate and acceleration are exactly g₁ and g₂
        // times the true ones, at every interior sample (fast enough for the error to show).
        let dt = 1e-3;
        let sg = SavitzkyGolay::with_duration(DEFAULT_WINDOW_S, DEFAULT_ORDER, dt, "k").unwrap();
        let (w, phi) = (2.0 * std::f64::consts::PI * 3.0, 0.4);
        let f: Vec<f64> = (0..1000).map(|i| (w * i as f64 * dt + phi).sin()).collect();
        let [g1, g2] = sg.gains(w);
        assert!(g1 < 1.0 - 1e-4 && g2 < 1.0 - 1e-3, "{g1} {g2}");
        for (i, o) in sg.apply(&f).iter().enumerate() {
            let t = (i + sg.half_width) as f64 * dt;
            assert!((o[1] - g1 * w * (w * t + phi).cos()).abs() < 1e-9 * w);
            assert!((o[2] + g2 * w * w * (w * t + phi).sin()).abs() < 1e-7 * w * w);
        }
        // The default filter at 1.5 Hz: the acceleration is 4.1e-4 low (docs/model.md §13).
        let [g1, g2] = sg.gains(2.0 * std::f64::consts::PI * 1.5);
        assert!(
            (g2 - 1.0 + 4.12e-4).abs() < 1e-5 && (g1 - 1.0).abs() < 1e-5,
            "{g2}"
        );
    }

    #[test]
    fn noise_gain_matches_monte_carlo() {
        let sg = SavitzkyGolay::new(10, 3, 1e-3, "k").unwrap();
        // Deterministic pseudo-random ±1 noise (unit variance): the output variance matches ‖w‖².
        let mut s: u64 = 12345;
        let f: Vec<f64> = (0..20000)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                if (s >> 33) & 1 == 0 {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        let out = sg.apply(&f);
        for k in 0..3 {
            let var = out.iter().map(|o| o[k] * o[k]).sum::<f64>() / out.len() as f64;
            let g = sg.noise_gain(k);
            assert!(
                (var.sqrt() / g - 1.0).abs() < 0.05,
                "k {k}: {} vs {g}",
                var.sqrt()
            );
        }
    }

    #[test]
    fn bad_settings_are_errors() {
        assert!(SavitzkyGolay::new(0, 2, 1e-3, "k").is_err());
        assert!(SavitzkyGolay::new(2, 5, 1e-3, "k").is_err());
        assert!(SavitzkyGolay::new(5, 1, 1e-3, "k").is_err());
        assert!(SavitzkyGolay::new(5, 3, 0.0, "k").is_err());
        assert!(SavitzkyGolay::with_duration(f64::NAN, 3, 1e-3, "k").is_err());
        assert!(SavitzkyGolay::new(5, 3, 1e-3, "k")
            .unwrap()
            .apply(&[1.0; 10])
            .is_empty());
    }
}
