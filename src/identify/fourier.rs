//! A finite Fourier series trajectory in the three task coordinates (docs/model.md §13,
//! excitation design): `(centre, base frequency f₀, coefficients, t) => (X, Ẋ, Ẍ)` exactly.
//!
//! X_k(t) = c_k + Σ_{l=1..N} [a_kl·sin(l ω₀ t) + b_kl·cos(l ω₀ t)], ω₀ = 2π f₀ (rad/s), for
//! k = x, z, θ (m, m, rad); Ẋ and Ẍ are the term-by-term derivatives. The motion is periodic
//! with period 1/f₀, so one period carries all of its information for identification.

use crate::kinematics::State;
use nalgebra::Vector3;

/// A Fourier trajectory (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Fourier {
    /// The centre c (task coordinates: m, m, rad).
    pub centre: Vector3<f64>,
    /// Base frequency f₀, Hz.
    pub base_frequency: f64,
    /// a_kl: `sine[k][l − 1]`, coordinate units.
    pub sine: [Vec<f64>; 3],
    /// b_kl: `cosine[k][l − 1]`, coordinate units.
    pub cosine: [Vec<f64>; 3],
}

impl Fourier {
    /// The number of harmonics N.
    pub fn harmonics(&self) -> usize {
        self.sine[0].len()
    }

    /// The period 1/f₀, s.
    pub fn period(&self) -> f64 {
        1.0 / self.base_frequency
    }

    /// `t (s) => (X, Ẋ, Ẍ)` exactly (module doc).
    pub fn state_at(&self, t: f64) -> State {
        let w0 = 2.0 * std::f64::consts::PI * self.base_frequency;
        let mut pos = self.centre;
        let mut vel = Vector3::zeros();
        let mut acc = Vector3::zeros();
        for k in 0..3 {
            for l in 0..self.sine[k].len() {
                let w = w0 * (l + 1) as f64;
                let (s, c) = (w * t).sin_cos();
                let (a, b) = (self.sine[k][l], self.cosine[k][l]);
                pos[k] += a * s + b * c;
                vel[k] += w * (a * c - b * s);
                acc[k] -= w * w * (a * s + b * c);
            }
        }
        State { pos, vel, acc }
    }

    /// `g => the series with harmonic l scaled by g(l ω₀)` (centre kept): with the gains of a
    /// linear zero-phase filter ([`super::filter::SavitzkyGolay::gains`]) its rate or
    /// acceleration is the filtered one of this series.
    pub fn scaled(&self, g: &dyn Fn(f64) -> f64) -> Fourier {
        let w0 = 2.0 * std::f64::consts::PI * self.base_frequency;
        let mut out = self.clone();
        for k in 0..3 {
            for l in 0..self.sine[k].len() {
                let s = g(w0 * (l + 1) as f64);
                out.sine[k][l] *= s;
                out.cosine[k][l] *= s;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Fourier {
        Fourier {
            centre: Vector3::new(0.01, 0.5, 1.1),
            base_frequency: 0.7,
            sine: [vec![0.01, -0.002], vec![0.003, 0.004], vec![0.05, 0.01]],
            cosine: [vec![0.0, 0.001], vec![-0.002, 0.0], vec![0.02, -0.03]],
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        let f = example();
        let h = 1e-5;
        for &t in &[0.0, 0.3, 1.7, 4.2] {
            let (m, s, p) = (f.state_at(t - h), f.state_at(t), f.state_at(t + h));
            let vel = (p.pos - m.pos) / (2.0 * h);
            let acc = (p.vel - m.vel) / (2.0 * h);
            assert!((vel - s.vel).norm() < 1e-8, "{vel} {}", s.vel);
            assert!((acc - s.acc).norm() < 1e-7, "{acc} {}", s.acc);
        }
    }

    #[test]
    fn scaled_by_the_filter_gains_is_the_filtered_series() {
        // Sampled at 1 kHz and filtered, the series' rate and acceleration are those of the
        // series scaled by the filter's gains (the filter is linear and the series a sum of
        // sinusoids).
        use crate::identify::filter::SavitzkyGolay;
        let mut f = example();
        f.base_frequency = 2.0;
        let dt = 1e-3;
        let sg = SavitzkyGolay::with_duration(0.16, 5, dt, "k").unwrap();
        let (fv, fa) = (f.scaled(&|w| sg.gains(w)[0]), f.scaled(&|w| sg.gains(w)[1]));
        let x: Vec<f64> = (0..600).map(|i| f.state_at(i as f64 * dt).pos[2]).collect();
        let mut moved = 0.0f64;
        for (i, o) in sg.apply(&x).iter().enumerate() {
            let t = (i + sg.half_width) as f64 * dt;
            let (exact, v, a) = (f.state_at(t), fv.state_at(t).vel[2], fa.state_at(t).acc[2]);
            assert!(
                (o[1] - v).abs() < 1e-10 && (o[2] - a).abs() < 1e-7,
                "{o:?} {v} {a}"
            );
            moved = moved.max((a - exact.acc[2]).abs());
        }
        assert!(moved > 1e-3, "the filter's error should show: {moved}");
    }

    #[test]
    fn periodic_and_centred() {
        let f = example();
        let (a, b) = (f.state_at(0.4), f.state_at(0.4 + f.period()));
        assert!((a.pos - b.pos).norm() < 1e-12 && (a.vel - b.vel).norm() < 1e-12);
        // The mean over one period is the centre.
        let n = 1000;
        let mean = (0..n)
            .map(|i| f.state_at(i as f64 * f.period() / n as f64).pos)
            .fold(Vector3::zeros(), |s, p| s + p)
            / n as f64;
        assert!((mean - f.centre).norm() < 1e-12, "{mean}");
    }
}
