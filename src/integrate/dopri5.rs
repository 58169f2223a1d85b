//! The Dormand–Prince 5(4) pair (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.5), one step:
//! `(f, t, y, f(t, y), h) => (y(t + h) to 5th order, scaled error estimate, f(t + h, y_new))`.
//!
//! Seven stages, the last at the new point (first-same-as-last: its derivative starts the next
//! step). The error estimate is the difference of the embedded 4th-order solution, measured in
//! the norm ‖e‖ = √(mean_i (e_i / (atol + rtol·max(|y_i|, |y_new,i|)))²): a step is accepted
//! when ‖e‖ ≤ 1. Step-size control: h_new = h·min(5, max(0.2, 0.9·‖e‖^(−1/5))), no increase
//! right after a rejection. Order 5 (local error O(h⁶)).

use nalgebra::SVector;

/// Error tolerances: relative and absolute (in the units of each state component).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

/// One attempted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<const N: usize> {
    /// The 5th-order solution at t + h.
    pub y: SVector<f64, N>,
    /// Its derivative f(t + h, y) (the next step's first stage).
    pub dy: SVector<f64, N>,
    /// Scaled error norm (accept when ≤ 1).
    pub err: f64,
}

/// The Dormand–Prince 5(4) stepper with its statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5 {
    /// Tolerances.
    pub tol: Tolerances,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A2: [f64; 1] = [0.2];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// 5th − 4th order weights (the error estimate).
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl Dopri5 {
    /// A stepper with tolerances `tol`.
    pub fn new(tol: Tolerances) -> Self {
        Dopri5 {
            tol,
            evaluations: 0,
        }
    }

    /// `(f, t, y, f(t, y), h) => step` (module doc). `f` may fail (the state left the domain):
    /// its error is returned and the step counts as not taken.
    pub fn step<const N: usize, E, F>(
        &mut self,
        f: &mut F,
        t: f64,
        y: &SVector<f64, N>,
        k1: &SVector<f64, N>,
        h: f64,
    ) -> Result<Step<N>, E>
    where
        F: FnMut(f64, &SVector<f64, N>) -> Result<SVector<f64, N>, E>,
    {
        let comb = |ks: &[SVector<f64, N>], a: &[f64]| combine(y, ks, a, h);
        let mut ks: [SVector<f64, N>; 7] = [*k1; 7];
        self.evaluations += 6;
        ks[1] = f(t + C[1] * h, &comb(&ks[..1], &A2))?;
        ks[2] = f(t + C[2] * h, &comb(&ks[..2], &A3))?;
        ks[3] = f(t + C[3] * h, &comb(&ks[..3], &A4))?;
        ks[4] = f(t + C[4] * h, &comb(&ks[..4], &A5))?;
        ks[5] = f(t + h, &comb(&ks[..5], &A6))?;
        let y_new = comb(&ks[..6], &B);
        ks[6] = f(t + h, &y_new)?;
        let mut err = SVector::<f64, N>::zeros();
        for (k, &e) in ks.iter().zip(&E) {
            if e != 0.0 {
                err += k * (h * e);
            }
        }
        let mut sum = 0.0;
        for i in 0..N {
            sum += (err[i] / error_scale(&self.tol, y, &y_new, i)).powi(2);
        }
        let norm = (sum / N as f64).sqrt();
        Ok(Step {
            y: y_new,
            dy: ks[6],
            err: finite_or_reject(norm),
        })
    }

    /// `(h, error norm, rejected just before) => next step length` (module doc).
    pub fn next_h(h: f64, err: f64, after_reject: bool) -> f64 {
        next_step(h, err, after_reject, 0.2)
    }

    /// `(f, t0, y0, rates) => initial step`: Hairer's estimate from the first derivatives
    /// (h = 0.01·‖y‖/‖f‖ in the scaled norm, at most `h_max`).
    pub fn initial_h<const N: usize>(
        &self,
        y: &SVector<f64, N>,
        dy: &SVector<f64, N>,
        h_max: f64,
    ) -> f64 {
        initial_step(&self.tol, y, dy, h_max)
    }
}

/// A right-hand side `(t (s), y) => dy/dt` that may fail (the state left the domain), as the
/// steppers take it.
pub trait Rhs<const N: usize, E>:
    FnMut(f64, &SVector<f64, N>) -> Result<SVector<f64, N>, E>
{
}

impl<const N: usize, E, F> Rhs<N, E> for F where
    F: FnMut(f64, &SVector<f64, N>) -> Result<SVector<f64, N>, E>
{
}

/// `(tolerances, y, y_new, component i) => atol + rtol·max(|y_i|, |y_new,i|)`: the scale of
/// component i in the error norms of both steppers.
#[inline]
pub fn error_scale<const N: usize>(
    tol: &Tolerances,
    y: &SVector<f64, N>,
    y_new: &SVector<f64, N>,
    i: usize,
) -> f64 {
    tol.atol + tol.rtol * y[i].abs().max(y_new[i].abs())
}

/// An error norm as a step reports it: a non-finite norm becomes ∞, so the step is rejected.
#[inline]
pub fn finite_or_reject(norm: f64) -> f64 {
    if norm.is_finite() {
        norm
    } else {
        f64::INFINITY
    }
}

/// `(tolerances, y, v) => ‖v‖ = √Σ (v_i/sc_i)²` with sc_i = atol + rtol·|y_i|: the norm of
/// Hairer's initial-step estimates ([`initial_step`], [`refined_initial_step`]).
fn scaled_norm<const N: usize>(tol: &Tolerances, y: &SVector<f64, N>, v: &SVector<f64, N>) -> f64 {
    (0..N)
        .map(|i| (v[i] / (tol.atol + tol.rtol * y[i].abs())).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// `(tolerances, y, f(t, y), h_max) => initial step`: Hairer's estimate from the first
/// derivatives (h = 0.01·‖y‖/‖f‖ in the scaled norm, 1e-6 s when either is tiny, at most
/// `h_max`).
pub fn initial_step<const N: usize>(
    tol: &Tolerances,
    y: &SVector<f64, N>,
    dy: &SVector<f64, N>,
    h_max: f64,
) -> f64 {
    let d0 = scaled_norm(tol, y, y);
    let d1 = scaled_norm(tol, y, dy);
    let h = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h.min(h_max)
}

/// `(tolerances, y₀, f₀ = f(t₀, y₀), h₀ of` [`initial_step`]`, f₁ = f(t₀ + h₀, y₀ + h₀ f₀),
/// order q, h_max) => initial step`: the second half of Hairer's estimate (`hinit` of his
/// `dopri5`/`dop853`, *Solving ODEs I* §II.4), in the scaled norm of [`initial_step`]:
/// d₂ = ‖f₁ − f₀‖/h₀ (a second-derivative estimate), h₁ = (0.01/max(‖f₀‖, d₂))^(1/q) (or
/// max(1e-6 s, 1e-3·h₀) when both are ≤ 1e-15), h = min(100·h₀, h₁, h_max). One evaluation
/// more than [`initial_step`] for a first step that fits the order (s).
pub fn refined_initial_step<const N: usize>(
    tol: &Tolerances,
    y: &SVector<f64, N>,
    dy0: &SVector<f64, N>,
    h0: f64,
    dy1: &SVector<f64, N>,
    order: i32,
    h_max: f64,
) -> f64 {
    let d1 = scaled_norm(tol, y, dy0);
    let d2 = scaled_norm(tol, y, &(dy1 - dy0)) / h0;
    let d = d1.max(d2);
    let h1 = if d <= 1e-15 {
        (1e-3 * h0).max(1e-6)
    } else {
        (0.01 / d).powf(1.0 / order as f64)
    };
    let h = (100.0 * h0).min(h1).min(h_max);
    if h.is_finite() && h > 0.0 {
        h
    } else {
        h0
    }
}

/// `(y, stage derivatives k_j, weights a_j, h) => y + h Σ_j a_j k_j` (zero weights skipped): a
/// stage's input or the new solution.
pub fn combine<const N: usize>(
    y: &SVector<f64, N>,
    ks: &[SVector<f64, N>],
    a: &[f64],
    h: f64,
) -> SVector<f64, N> {
    let mut s = *y;
    for (k, &c) in ks.iter().zip(a) {
        if c != 0.0 {
            s += k * (h * c);
        }
    }
    s
}

/// `(h, error norm, rejected just before, exponent 1/(q + 1) of the error estimate's order q)
/// => next step length`: h·min(5, max(0.2, 0.9·err^(−exponent))), not above h right after a
/// rejection.
pub fn next_step(h: f64, err: f64, after_reject: bool, exponent: f64) -> f64 {
    let fac = if err == 0.0 {
        5.0
    } else {
        (0.9 * err.powf(-exponent)).clamp(0.2, 5.0)
    };
    if after_reject {
        h * fac.min(1.0)
    } else {
        h * fac
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Harmonic oscillator y'' = −y over 10 s with adaptive steps: global error near the
    /// tolerance, and fifth order: halving h divides the one-step error by ≈ 64.
    #[test]
    fn oscillator_accuracy_and_order() {
        let mut f = |_t: f64, y: &Vector2<f64>| -> Result<Vector2<f64>, ()> {
            Ok(Vector2::new(y[1], -y[0]))
        };
        let mut rk = Dopri5::new(Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
        });
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        let mut k = f(t, &y).unwrap();
        let mut h = rk.initial_h(&y, &k, 1.0);
        let mut rejected = false;
        while t < 10.0 {
            let hh = h.min(10.0 - t);
            let s = rk.step(&mut f, t, &y, &k, hh).unwrap();
            if s.err <= 1.0 {
                t += hh;
                y = s.y;
                k = s.dy;
                h = Dopri5::next_h(hh, s.err, rejected);
                rejected = false;
            } else {
                h = Dopri5::next_h(hh, s.err, true);
                rejected = true;
            }
        }
        assert!((y[0] - 10f64.cos()).abs() < 1e-8, "{}", y[0] - 10f64.cos());
        // Order: one step of h and h/2 from y(0).
        let y0 = Vector2::new(1.0, 0.0);
        let k0 = f(0.0, &y0).unwrap();
        let mut e = |h: f64, rk: &mut Dopri5| {
            let s = rk.step(&mut f, 0.0, &y0, &k0, h).unwrap();
            (s.y[0] - h.cos()).abs()
        };
        let e1 = e(0.1, &mut rk);
        let e2 = e(0.05, &mut rk);
        let ratio = e1 / e2;
        assert!(ratio > 50.0 && ratio < 80.0, "{ratio}");
    }

    /// The refined initial step on y' = −y from y = 1 (f₀ = −1, f₁ = −(1 − h₀)): h₁ =
    /// (0.01/max(‖f₀‖, d₂))^(1/q) in the scaled norm, capped at 100·h₀ and h_max.
    #[test]
    fn refined_initial_step_follows_hairer() {
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
        };
        let y = nalgebra::Vector1::new(1.0);
        let f0 = -y;
        let h0 = initial_step(&tol, &y, &f0, 1.0);
        let f1 = -(y + f0 * h0);
        let sc = tol.atol + tol.rtol;
        let d = (1.0 / sc).max(h0 / sc / h0);
        let want = (0.01 / d).powf(1.0 / 8.0).min(100.0 * h0);
        let got = refined_initial_step(&tol, &y, &f0, h0, &f1, 8, 1.0);
        assert!((got - want).abs() <= 1e-12 * want, "{got} vs {want}");
        assert!(got > h0);
        assert_eq!(refined_initial_step(&tol, &y, &f0, h0, &f1, 8, 1e-9), 1e-9);
        // A constant solution: max(1e-6, 1e-3·h₀).
        let z = nalgebra::Vector1::new(0.0);
        assert_eq!(refined_initial_step(&tol, &y, &z, 1e-2, &z, 8, 1.0), 1e-5);
    }
}
