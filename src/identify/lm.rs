//! A small Levenberg–Marquardt least-squares solver over nalgebra (docs/model.md §13):
//! `(model φ => ŷ, data y, φ₀) => φ* = argmin ½‖y − ŷ(φ)‖²`, with the Jacobian by central
//! differences and the covariance helper σ²(JᵀJ)⁻¹.
//!
//! Written by hand because the well-kept `levenberg-marquardt` crate is built on another
//! nalgebra major version than the project's (types do not mix); it is ~100 lines and tested on
//! a nonlinear problem with a known minimum. Step: (JᵀJ + λ·diag(JᵀJ)) δ = Jᵀr (Marquardt's
//! scaling), λ divided by 3 after an accepted step and multiplied by 4 after a rejected one.
//! Convergence: max |δ_k| ≤ [`Options::x_tol`] (in the caller's scaled units) or a relative
//! cost decrease below [`Options::f_tol`]; at most [`Options::max_iter`] Jacobians.

use nalgebra::{DMatrix, DVector};

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Central-difference step in φ (the caller's scaled units). Default 1e-4.
    pub step: f64,
    /// Stop when max |δ| ≤ this. Default 1e-10.
    pub x_tol: f64,
    /// Stop when (cost − cost')/cost ≤ this after an accepted step. Default 1e-15.
    pub f_tol: f64,
    /// At most this many Jacobian evaluations. Default 30.
    pub max_iter: usize,
    /// At most this many consecutive rejected steps before giving up. Default 30.
    pub max_reject: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            step: 1e-4,
            x_tol: 1e-10,
            f_tol: 1e-15,
            max_iter: 30,
            max_reject: 30,
        }
    }
}

/// One accepted iteration: the cost ½‖r‖² after it and the damping used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// ½‖r‖² after the step.
    pub cost: f64,
    /// λ of the accepted step.
    pub lambda: f64,
}

/// The result.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// φ*.
    pub x: Vec<f64>,
    /// ½‖y − ŷ(φ*)‖².
    pub cost: f64,
    /// ŷ(φ*).
    pub prediction: DVector<f64>,
    /// ∂ŷ/∂φ at φ* (central differences).
    pub jacobian: DMatrix<f64>,
    /// Jacobian evaluations.
    pub iterations: usize,
    /// The cost at the start, then after every accepted step.
    pub record: Vec<Step>,
    /// True when a tolerance was met (false: iteration cap or stalled damping).
    pub converged: bool,
}

/// `(model, φ, h) => ∂ŷ/∂φ` by central differences; `None` when the model fails at a point.
pub fn jacobian(
    model: &dyn Fn(&[f64]) -> Option<DVector<f64>>,
    x: &[f64],
    h: f64,
) -> Option<DMatrix<f64>> {
    let mut cols = Vec::with_capacity(x.len());
    for k in 0..x.len() {
        let mut a = x.to_vec();
        let mut b = x.to_vec();
        a[k] += h;
        b[k] -= h;
        cols.push((model(&a)? - model(&b)?) / (2.0 * h));
    }
    Some(DMatrix::from_columns(&cols))
}

/// `(model, y, φ₀, options) => outcome`; `None` when the model fails at φ₀ or while the
/// Jacobian is formed (a trial step where it fails is rejected like an uphill step).
pub fn minimize(
    model: &dyn Fn(&[f64]) -> Option<DVector<f64>>,
    y: &DVector<f64>,
    x0: &[f64],
    o: &Options,
) -> Option<Outcome> {
    let mut x = x0.to_vec();
    let mut pred = model(&x)?;
    let mut cost = 0.5 * (y - &pred).norm_squared();
    let mut record = vec![Step { cost, lambda: 0.0 }];
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    let mut jac = jacobian(model, &x, o.step)?;
    while iterations < o.max_iter {
        iterations += 1;
        let r = y - &pred;
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * &r;
        let mut rejects = 0;
        let mut accepted = false;
        while rejects < o.max_reject {
            let mut a = jtj.clone();
            for i in 0..a.nrows() {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12 * jtj.max());
            }
            let Some(delta) = a.cholesky().map(|c| c.solve(&g)) else {
                lambda *= 4.0;
                rejects += 1;
                continue;
            };
            let cand: Vec<f64> = x.iter().zip(delta.iter()).map(|(a, d)| a + d).collect();
            let trial = model(&cand).map(|p| (0.5 * (y - &p).norm_squared(), p));
            match trial {
                Some((c, p)) if c.is_finite() && c <= cost => {
                    let rel = (cost - c) / cost.max(f64::MIN_POSITIVE);
                    let small = delta.amax() <= o.x_tol;
                    x = cand;
                    pred = p;
                    cost = c;
                    record.push(Step { cost, lambda });
                    lambda = (lambda / 3.0).max(1e-12);
                    accepted = true;
                    converged = small || rel <= o.f_tol;
                    break;
                }
                _ => {
                    if delta.amax() <= o.x_tol {
                        // Already at the minimum to the tolerance: an uphill step this small is
                        // round-off.
                        converged = true;
                        break;
                    }
                    lambda *= 4.0;
                    rejects += 1;
                }
            }
        }
        if accepted {
            jac = jacobian(model, &x, o.step)?;
        }
        if converged || !accepted {
            break;
        }
    }
    Some(Outcome {
        x,
        cost,
        prediction: pred,
        jacobian: jac,
        iterations,
        record,
        converged,
    })
}

/// `(J, σ²) => (std_k, cond)`: std_k = √(σ² [(JᵀJ)⁻¹]_kk) from the eigen-decomposition of JᵀJ
/// (∞ for a parameter with a component along a null direction, eigenvalue ≤ 1e-14·λ_max), and
/// cond(J) = √(λ_max/λ_min) (∞ when singular).
pub fn covariance(j: &DMatrix<f64>, sigma2: f64) -> (Vec<f64>, f64) {
    let p = j.ncols();
    if p == 0 {
        return (Vec::new(), 1.0);
    }
    let jtj = j.transpose() * j;
    let eig = jtj.symmetric_eigen();
    let lmax = eig.eigenvalues.max();
    let floor = 1e-14 * lmax;
    let mut std = vec![0.0; p];
    for k in 0..p {
        let mut v = 0.0;
        for i in 0..p {
            let l = eig.eigenvalues[i];
            let c = eig.eigenvectors[(k, i)];
            if l <= floor || !(l > 0.0) {
                if c * c > 1e-12 {
                    v = f64::INFINITY;
                }
            } else {
                v += c * c / l;
            }
        }
        std[k] = (sigma2 * v).sqrt();
    }
    let lmin = eig.eigenvalues.min();
    let cond = if lmin > floor && lmin > 0.0 {
        (lmax / lmin).sqrt()
    } else {
        f64::INFINITY
    };
    (std, cond)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = a·exp(−b t) + c on 50 points: a nonlinear least-squares problem with a known answer.
    fn model(p: &[f64]) -> Option<DVector<f64>> {
        Some(DVector::from_fn(50, |i, _| {
            let t = i as f64 * 0.1;
            p[0] * (-p[1] * t).exp() + p[2]
        }))
    }

    #[test]
    fn recovers_a_nonlinear_model_exactly() {
        let truth = [2.5, 0.7, -0.3];
        let y = model(&truth).unwrap();
        let out = minimize(&model, &y, &[1.0, 2.0, 0.0], &Options::default()).unwrap();
        assert!(out.converged, "{out:?}");
        for k in 0..3 {
            assert!((out.x[k] - truth[k]).abs() < 1e-9, "{:?}", out.x);
        }
        assert!(out.record.windows(2).all(|w| w[1].cost <= w[0].cost));
    }

    #[test]
    fn jacobian_matches_analytic_derivatives() {
        let p = [2.5, 0.7, -0.3];
        let j = jacobian(&model, &p, 1e-5).unwrap();
        for i in 0..50 {
            let t = i as f64 * 0.1;
            let e = (-p[1] * t).exp();
            assert!((j[(i, 0)] - e).abs() < 1e-9);
            assert!((j[(i, 1)] + p[0] * t * e).abs() < 1e-8);
            assert!((j[(i, 2)] - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn covariance_of_a_linear_fit_and_a_null_direction() {
        // Straight line y = a + b t: (JᵀJ)⁻¹ in closed form.
        let n = 11;
        let j = DMatrix::from_fn(n, 2, |i, c| if c == 0 { 1.0 } else { i as f64 });
        let (std, cond) = covariance(&j, 4.0);
        let (s1, s2) = (
            (0..n).map(|i| i as f64).sum::<f64>(),
            (0..n).map(|i| (i * i) as f64).sum::<f64>(),
        );
        let det = n as f64 * s2 - s1 * s1;
        assert!((std[0] - (4.0 * s2 / det).sqrt()).abs() < 1e-12);
        assert!((std[1] - (4.0 * n as f64 / det).sqrt()).abs() < 1e-12);
        assert!(cond > 1.0 && cond.is_finite());
        // A duplicated column: both stds infinite, cond infinite.
        let j2 = DMatrix::from_fn(n, 2, |_, _| 1.0);
        let (std, cond) = covariance(&j2, 1.0);
        assert!(std.iter().all(|s| s.is_infinite()) && cond.is_infinite());
    }

    #[test]
    fn a_failing_model_is_none_at_the_start() {
        let bad = |_: &[f64]| -> Option<DVector<f64>> { None };
        assert!(minimize(&bad, &DVector::zeros(3), &[0.0], &Options::default()).is_none());
    }
}
