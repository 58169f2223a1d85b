//! The Nelder–Mead simplex minimiser (derivative-free) used by the excitation design:
//! `(f: ℝⁿ → ℝ ∪ {+∞}, x₀, initial step, evaluation budget) => best point and a record`.
//!
//! Standard coefficients (reflection 1, expansion 2, contraction ½, shrink ½); the initial
//! simplex is x₀ and x₀ + step·e_k. A point where f is not finite (an infeasible trajectory)
//! is worse than every finite one, so the simplex moves away from it. Stops after
//! `max_evaluations` evaluations of f, or when the spread of f over the simplex is below
//! `f_tol` (absolute). Bounded: never more than `max_evaluations` + n + 1 calls.

/// One iteration of the record: evaluations so far and the best value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Evaluations of f so far.
    pub evaluations: usize,
    /// The best f so far.
    pub best: f64,
}

/// The result.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The best point found.
    pub x: Vec<f64>,
    /// f at it.
    pub value: f64,
    /// Evaluations of f.
    pub evaluations: usize,
    /// The best value after every iteration (the first entry: the initial simplex).
    pub record: Vec<Step>,
    /// True when the simplex spread fell below `f_tol` (false: budget spent).
    pub converged: bool,
}

/// Order key: non-finite values last.
fn key(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::INFINITY
    }
}

/// `(f, x₀, step, budget, f_tol) => outcome` (module doc).
pub fn minimize(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    max_evaluations: usize,
    f_tol: f64,
) -> Outcome {
    let n = x0.len();
    let mut evals = 0;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        key(f(x))
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let v0 = eval(x0, &mut evals);
    simplex.push((x0.to_vec(), v0));
    for k in 0..n {
        let mut x = x0.to_vec();
        x[k] += step;
        let v = eval(&x, &mut evals);
        simplex.push((x, v));
    }
    let sort = |s: &mut Vec<(Vec<f64>, f64)>| s.sort_by(|a, b| a.1.total_cmp(&b.1));
    sort(&mut simplex);
    let mut record = vec![Step {
        evaluations: evals,
        best: simplex[0].1,
    }];
    let mut converged = false;
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect()
    };
    while n > 0 && evals < max_evaluations {
        let (best, worst) = (simplex[0].1, simplex[n].1);
        if best.is_finite() && worst.is_finite() && worst - best <= f_tol {
            converged = true;
            break;
        }
        // Centroid of all but the worst.
        let mut c = vec![0.0; n];
        for (x, _) in &simplex[..n] {
            for i in 0..n {
                c[i] += x[i] / n as f64;
            }
        }
        let xw = simplex[n].0.clone();
        // Reflection x_r = c + (c − x_w).
        let xr = lerp(&c, &xw, -1.0);
        let fr = eval(&xr, &mut evals);
        if fr < simplex[0].1 {
            let xe = lerp(&c, &xw, -2.0);
            let fe = eval(&xe, &mut evals);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            // Contraction: outside if the reflection beats the worst, else inside.
            let (xc, fc) = if fr < simplex[n].1 {
                let xc = lerp(&c, &xw, -0.5);
                let fc = eval(&xc, &mut evals);
                (xc, fc)
            } else {
                let xc = lerp(&c, &xw, 0.5);
                let fc = eval(&xc, &mut evals);
                (xc, fc)
            };
            if fc < fr.min(simplex[n].1) {
                simplex[n] = (xc, fc);
            } else {
                // Shrink towards the best.
                let xb = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    let x = lerp(&xb, &s.0, 0.5);
                    let v = eval(&x, &mut evals);
                    *s = (x, v);
                }
            }
        }
        sort(&mut simplex);
        record.push(Step {
            evaluations: evals,
            best: simplex[0].1,
        });
    }
    Outcome {
        x: simplex[0].0.clone(),
        value: simplex[0].1,
        evaluations: evals,
        record,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_rosenbrock_minimum() {
        let mut f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let o = minimize(&mut f, &[-1.2, 1.0], 0.5, 2000, 1e-16);
        assert!(
            (o.x[0] - 1.0).abs() < 1e-4 && (o.x[1] - 1.0).abs() < 1e-4,
            "{o:?}"
        );
        assert!(o.converged);
        // The record is monotone.
        assert!(o.record.windows(2).all(|w| w[1].best <= w[0].best));
    }

    #[test]
    fn avoids_infeasible_points_and_respects_the_budget() {
        // Minimum of the quadratic at (2, 2) lies in the infeasible region x₀ > 1: the answer
        // is on the boundary, and no returned point is infeasible.
        let mut calls = 0;
        let mut f = |x: &[f64]| {
            calls += 1;
            if x[0] > 1.0 {
                f64::NAN
            } else {
                (x[0] - 2.0).powi(2) + (x[1] - 2.0).powi(2)
            }
        };
        let o = minimize(&mut f, &[0.0, 0.0], 0.3, 300, 0.0);
        assert!(o.value.is_finite() && o.x[0] <= 1.0);
        assert!(
            (o.x[0] - 1.0).abs() < 1e-2 && (o.x[1] - 2.0).abs() < 1e-2,
            "{o:?}"
        );
        assert!(calls <= 300 + 3, "{calls}");
        assert_eq!(calls, o.evaluations);
    }
}
