//! The controller's measurement (docs/model.md §12): encoder readings of the leg displacements
//! with optional Gaussian noise, and the velocity estimate.
//!
//! `q_meas,k = q_k + σ·ε_k` with ε_k independent standard normal per leg and period, drawn
//! from a seeded `rand` StdRng (the same seed gives the same run with the same build);
//! `q̇_est,k = (q_meas,k − q_meas,k−1)·f_c`, the backward difference (no filter). At k = 0 the
//! previous reading is taken as q_meas,0 − q̇_ref(0)/f_c, i.e. the estimate starts at the
//! reference rate (the run starts on the reference state).

use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// The encoder and the velocity estimate (module doc). No heap use per call.
#[derive(Debug)]
pub struct Encoder {
    noise: Option<Normal<f64>>,
    rng: StdRng,
    rate: f64,
    prev: Vector3<f64>,
}

impl Encoder {
    /// `(σ in m, seed, f_c in Hz) => encoder`; σ must be finite and ≥ 0 (checked by the config).
    pub fn new(sigma: f64, seed: u64, rate: f64) -> Self {
        Encoder {
            noise: (sigma > 0.0).then(|| Normal::new(0.0, sigma).expect("σ finite and > 0")),
            rng: StdRng::seed_from_u64(seed),
            rate,
            prev: Vector3::zeros(),
        }
    }

    /// `(q, q̇_ref(0)) => q_meas,0` and the start of the backward difference (module doc).
    pub fn first(
        &mut self,
        q: &Vector3<f64>,
        qd_ref0: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let m = self.read(q);
        self.prev = m - qd_ref0 / self.rate;
        self.estimate(&m)
    }

    /// `q => (q_meas, q̇_est)` for the next period.
    pub fn next(&mut self, q: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let m = self.read(q);
        self.estimate(&m)
    }

    fn read(&mut self, q: &Vector3<f64>) -> Vector3<f64> {
        match &self.noise {
            None => *q,
            Some(d) => Vector3::from_fn(|n, _| q[n] + d.sample(&mut self.rng)),
        }
    }

    fn estimate(&mut self, m: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let qd = (m - self.prev) * self.rate;
        self.prev = *m;
        (*m, qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noiseless_backward_difference() {
        let mut e = Encoder::new(0.0, 1, 1000.0);
        let (m, v) = e.first(&Vector3::new(0.1, 0.2, 0.3), &Vector3::new(1.0, -2.0, 0.5));
        assert_eq!(m, Vector3::new(0.1, 0.2, 0.3));
        assert!((v - Vector3::new(1.0, -2.0, 0.5)).amax() < 1e-12);
        let (_, v) = e.next(&Vector3::new(0.101, 0.2, 0.299));
        assert!((v - Vector3::new(1.0, 0.0, -1.0)).amax() < 1e-9);
    }

    #[test]
    fn noise_is_seeded_with_the_stated_sigma() {
        let sigma = 1e-5;
        let draw = |seed| {
            let mut e = Encoder::new(sigma, seed, 1000.0);
            (0..20_000)
                .map(|_| e.next(&Vector3::zeros()).0)
                .collect::<Vec<_>>()
        };
        let a = draw(7);
        assert_eq!(a, draw(7), "same seed, same readings");
        assert_ne!(a, draw(8));
        for n in 0..3 {
            let x: Vec<f64> = a.iter().map(|v| v[n]).collect();
            let mean = x.iter().sum::<f64>() / x.len() as f64;
            let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt();
            assert!(mean.abs() < 4.0 * sigma / (x.len() as f64).sqrt(), "{mean}");
            assert!((sd / sigma - 1.0).abs() < 0.03, "{sd}");
        }
    }
}
