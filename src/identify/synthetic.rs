//! Synthetic "measurements" from the project's own model, for tests and the worked example:
//! `(true robot with a harmonic [trajectory], duration, rate, noise) => Measurements`.
//!
//! t_i = i/rate, i = 0 … round(duration·rate); q_i from the inverse kinematics of the exact
//! trajectory state, τ_i from the real-time solver (the robot's coupling, normally coupled),
//! then independent Gaussian noise of σ_q on every q and σ_τ on every τ. The noise generator is
//! SplitMix64 with the Box–Muller transform: seeded, the same numbers on every machine.

use super::data::Measurements;
use crate::kinematics::inverse_kinematics;
use crate::model::Robot;
use crate::realtime::{Output, Solver};
use crate::{Error, Result};
use nalgebra::Vector3;

/// Noise added to the exact values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// σ of the drive-force noise, N.
    pub tau: f64,
    /// σ of the encoder (q) noise, m.
    pub q: f64,
    /// Seed of the generator.
    pub seed: u64,
}

impl Noise {
    /// No noise.
    pub fn none() -> Self {
        Noise {
            tau: 0.0,
            q: 0.0,
            seed: 0,
        }
    }
}

/// A seeded standard-normal generator (SplitMix64 + Box–Muller).
#[derive(Debug, Clone)]
pub struct Gaussian {
    state: u64,
    spare: Option<f64>,
}

impl Gaussian {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Gaussian {
            state: seed ^ 0x9E37_79B9_7F4A_7C15,
            spare: None,
        }
    }

    /// A uniform number in (0, 1).
    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// The next N(0, 1) sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u, v) = (self.uniform(), self.uniform());
        let r = (-2.0 * u.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * v;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

/// `(truth, duration s, rate Hz, noise) => measurements` (module doc). Errors: no harmonic
/// trajectory (exit 3), a sample where the model has no drive forces (exit 4, names t).
pub fn measurements(
    truth: &Robot,
    duration: f64,
    rate: f64,
    noise: &Noise,
) -> Result<Measurements> {
    let n = (duration * rate).round() as usize + 1;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
    measurements_along(truth, &times, noise, &|t| {
        crate::trajectory::state_at(truth, t).ok_or_else(|| {
            Error::config(
                &truth.name,
                "trajectory",
                "synthetic measurements need a harmonic [trajectory]",
            )
        })
    })
}

/// `(truth, times s, noise, exact state at t) => measurements` along any motion with exact
/// states (e.g. an excitation, [`super::fourier::Fourier::state_at`]); noise as in the module
/// doc. Errors: those of `state`, a sample where the model has no drive forces (exit 4, names t).
pub fn measurements_along(
    truth: &Robot,
    times: &[f64],
    noise: &Noise,
    state: &dyn Fn(f64) -> Result<crate::kinematics::State>,
) -> Result<Measurements> {
    let n = times.len();
    let sv = Solver::new(truth);
    let mut out = Output::default();
    let mut g = Gaussian::new(noise.seed);
    let mut m = Measurements {
        file: format!("synthetic({})", truth.name),
        t: Vec::with_capacity(n),
        q: Vec::with_capacity(n),
        tau: Vec::with_capacity(n),
    };
    for &t in times {
        let st = state(t)?;
        let kin = inverse_kinematics(truth, &st);
        sv.solve(&st, &mut out)
            .map_err(|e| Error::Infeasible(format!("synthetic measurements: t = {t} s: {e}")))?;
        m.t.push(t);
        m.q.push(Vector3::from_fn(|k, _| {
            kin.legs[k].q + noise.q * g.sample()
        }));
        m.tau
            .push(Vector3::from_fn(|k, _| out.tau[k] + noise.tau * g.sample()));
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_has_unit_variance_and_is_seeded() {
        let mut g = Gaussian::new(7);
        let x: Vec<f64> = (0..200_000).map(|_| g.sample()).collect();
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        let mut h = Gaussian::new(7);
        assert_eq!(h.sample(), x[0]);
    }
}
