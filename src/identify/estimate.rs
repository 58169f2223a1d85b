//! The estimator of docs/model.md §13: `(nominal robot, prepared samples, parameter set) =>
//! estimates with standard deviations, residuals, cond`.
//!
//! 1. **Start: one-pass linear least squares.** With the normals of the frictionless reactions
//!    (the paper's one-pass procedure) τ is linear in the six friction coefficients:
//!    τ = τ_ideal + W·θ_f, column k of the regressor W the one-pass drive forces with
//!    coefficient k = 1 and the others 0, minus τ_ideal (computed by the real-time solver, so
//!    exact to round-off). θ_f = θ_nominal + W⁺(τ_meas − τ_ideal − W θ_nominal) (minimum-norm
//!    change where W is rank deficient); the payload stays nominal.
//! 2. **Finish: Levenberg–Marquardt** ([`super::lm`]) on the configured coupling (normally the
//!    coupled fixed point, [`crate::realtime::Solver`]: τ nonlinear in θ because the normals
//!    follow the friction), in scaled parameters φ_k = θ_k/s_k (s_k the plausible magnitude,
//!    [`super::params`]); Jacobian by central differences (step 1e-4 in φ).
//! 3. **Uncertainty**: σ² = ‖r‖²/(3n − p), Cov = σ²(JᵀJ)⁻¹ at the solution, std_k = √Cov_kk,
//!    %σ = 100·std/|θ|. A parameter whose std ≥ [`IDENTIFIABLE_FRACTION`]·s_k is *not
//!    identifiable*: it is held at its nominal value, the others are refitted, and it is
//!    reported with the std of the full fit. `cond` is that of the scaled Jacobian J·diag(s)
//!    over the identifiable parameters (√ of the eigenvalue ratio of its Gram matrix).
//!    The std assumes independent residuals (measurement noise). A systematic model error (the
//!    filter's bias on noise-free data, an unmodelled effect) leaves smooth, serially
//!    correlated residuals, and the estimates are then biased by many such std. So the
//!    identifiability test uses `std_correlated` = std·√((1 + ρ)/(1 − ρ)), ρ the largest lag-1
//!    autocorrelation of the residual per leg (clamped to [0, 1)): the std for n(1 − ρ)/(1 + ρ)
//!    effective independent samples (at least one) — equal to std for white residuals, larger
//!    the more the residual is a smooth model error ([`serial_inflation`]).
//! 4. **Not exciting** (exit 4): when no Coulomb coefficient is identifiable. When the residual
//!    is smooth (std inflation > [`SMOOTH_INFLATION`]) the message says instead that the model
//!    does not fit the data (a systematic model error: a richer motion would not help).
//!
//! Every model evaluation that fails at a sample (singular, unreachable, jamming) makes the
//! trial point infeasible (Levenberg–Marquardt rejects it); when the coupled model fails at the
//! one-pass start the fit starts from the nominal values; failing there too is an error naming
//! the time (exit 4).

use super::lm;
use super::params::{with_values, Param, ParamSet, IDENTIFIABLE_FRACTION};
use super::prepare::Prepared;
use crate::kinematics::State;
use crate::model::{Coupling, Robot};
use crate::realtime::{solve_batch, BatchOutput, Solver};
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector, Vector3};

/// Above this std inflation (lag-1 autocorrelation ρ ≈ 0.8) a fit with nothing identifiable is
/// reported as a model that does not fit the data rather than as data that do not excite it.
pub const SMOOTH_INFLATION: f64 = 3.0;

/// One reported parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Which parameter.
    pub param: Param,
    /// The estimate (the nominal value when not identifiable), SI.
    pub estimate: f64,
    /// Standard deviation, SI (∞ when the data do not determine it at all).
    pub std: f64,
    /// 100·std/|estimate|, %.
    pub rel_std_percent: f64,
    /// The value in the input config.
    pub nominal: f64,
    /// The std for serially correlated residuals (module doc, step 3), SI: std·√((1+ρ)/(1−ρ)).
    pub std_correlated: f64,
    /// std_correlated < [`IDENTIFIABLE_FRACTION`]·plausible.
    pub identifiable: bool,
    /// The plausible magnitude s_k used for scaling and the identifiability test.
    pub plausible: f64,
    /// The one-pass linear least-squares value (the start), SI.
    pub one_pass: f64,
}

/// The result of an identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// Every requested parameter.
    pub parameters: Vec<Estimate>,
    /// Residual RMS per leg, N.
    pub residual_rms: [f64; 3],
    /// σ = √(‖r‖²/(3n − p)), N.
    pub sigma: f64,
    /// cond of the scaled Jacobian over the identifiable parameters.
    pub cond: f64,
    /// Lag-1 autocorrelation of the residual per leg (final fit).
    pub residual_autocorrelation: [f64; 3],
    /// √((1+ρ)/(1−ρ)) of the final fit (module doc, step 3): std_correlated / std.
    pub std_inflation: f64,
    /// Samples used by the fit.
    pub samples_used: usize,
    /// Which estimator produced the numbers.
    pub method: String,
    /// Levenberg–Marquardt Jacobian evaluations (final fit).
    pub iterations: usize,
    /// The optimiser's record (cost ½‖r‖² in N², damping) of the final fit.
    pub record: Vec<lm::Step>,
    /// True when Levenberg–Marquardt met its tolerance.
    pub converged: bool,
    /// The nominal robot with the estimates.
    pub robot: Robot,
    /// The model's drive forces at the samples used, N.
    pub tau_model: Vec<Vector3<f64>>,
    /// The filter-bias check ([`super::bias`]); `None` from [`estimate`] alone (filled in by
    /// [`super::identify`], which has the measurements).
    pub filter_bias: Option<super::bias_result::FilterBias>,
}

/// `(robot, states) => stacked τ (3n)` by the real-time solver (the robot's coupling), in
/// parallel; `Err(index)` of the first failed sample.
pub fn model_forces(robot: &Robot, states: &[State]) -> std::result::Result<DVector<f64>, usize> {
    let sv = Solver::new(robot);
    let mut out = vec![BatchOutput::default(); states.len()];
    let failed = solve_batch(&sv, states, &mut out);
    if failed > 0 {
        return Err(out.iter().position(|o| !o.ok).unwrap_or(0));
    }
    let mut y = DVector::zeros(3 * states.len());
    for (i, o) in out.iter().enumerate() {
        for n in 0..3 {
            y[3 * i + n] = o.tau[n];
        }
    }
    Ok(y)
}

/// The error for a failed sample: the solver's message with the sample's time (exit 4).
fn sample_error(robot: &Robot, prep: &Prepared, i: usize, what: &str) -> Error {
    let mut out = crate::realtime::Output::default();
    let why = match Solver::new(robot).solve(&prep.states[i], &mut out) {
        Err(e) => e.to_string(),
        Ok(()) => "the model failed".into(),
    };
    Error::Infeasible(format!(
        "{what}: the model has no drive forces at t = {} s: {why}",
        prep.t[i]
    ))
}

/// The stacked measured forces (3n), N.
fn stacked(tau: &[Vector3<f64>]) -> DVector<f64> {
    DVector::from_fn(3 * tau.len(), |k, _| tau[k / 3][k % 3])
}

/// The one-pass linear least-squares problem of module doc step 1 over a subset of the friction
/// parameters: rhs = W·d in the least-squares sense, θ_k = (nom_k + d_k)·s_k.
#[derive(Debug, Clone)]
pub struct OnePass {
    /// The regressor W (3n × p, row 3i + leg for sample i), its columns scaled by s_k, N.
    pub w: DMatrix<f64>,
    /// τ_meas − τ_ideal − W·nom (3n), N.
    pub rhs: DVector<f64>,
    /// The nominal values in scaled units, nom_k = θ_nominal,k/s_k.
    pub nom: Vec<f64>,
    /// The plausible magnitudes s_k.
    pub scale: Vec<f64>,
}

impl OnePass {
    /// `(nominal, prepared, friction subset) => the problem` (module doc, step 1): 1 + p
    /// one-pass model evaluations over the samples. Errors name the failed sample (exit 4).
    pub fn new(nominal: &Robot, prep: &Prepared, friction: &[Param]) -> Result<Self> {
        let mut base = nominal.clone();
        base.friction.coupling = Coupling::OnePass;
        let zero = vec![0.0; friction.len()];
        let r0 = with_values(&base, friction, &zero);
        let tau0 = model_forces(&r0, &prep.states)
            .map_err(|i| sample_error(&r0, prep, i, "one-pass regressor"))?;
        let scale: Vec<f64> = friction.iter().map(|p| p.plausible(nominal)).collect();
        let mut w = DMatrix::zeros(tau0.len(), friction.len());
        for k in 0..friction.len() {
            let mut e = zero.clone();
            e[k] = 1.0;
            let rk = with_values(&base, friction, &e);
            let tk = model_forces(&rk, &prep.states)
                .map_err(|i| sample_error(&rk, prep, i, "one-pass regressor"))?;
            w.set_column(k, &((tk - &tau0) * scale[k]));
        }
        let nom: Vec<f64> = friction
            .iter()
            .zip(&scale)
            .map(|(p, s)| p.get(nominal) / s)
            .collect();
        let rhs = stacked(&prep.tau) - &tau0 - &w * DVector::from_column_slice(&nom);
        Ok(OnePass { w, rhs, nom, scale })
    }

    /// `samples (indices into the prepared samples, increasing) => θ` (SI, in the order of the
    /// subset): the minimum-norm least-squares solution over the rows of those samples (SVD,
    /// singular values below 1e-12 of the largest treated as zero).
    pub fn solve(&self, samples: &[usize]) -> Result<Vec<f64>> {
        let rows: Vec<usize> = samples
            .iter()
            .flat_map(|&i| [3 * i, 3 * i + 1, 3 * i + 2])
            .collect();
        let w = self.w.select_rows(rows.iter());
        let rhs = self.rhs.select_rows(rows.iter());
        let svd = w.svd(true, true);
        let tol = 1e-12 * svd.singular_values.max();
        let d = svd
            .solve(&rhs, tol)
            .map_err(|e| Error::Infeasible(format!("one-pass least squares failed: {e}")))?;
        Ok((0..self.nom.len())
            .map(|k| (self.nom[k] + d[k]) * self.scale[k])
            .collect())
    }

    /// The number of samples (rows / 3).
    pub fn samples(&self) -> usize {
        self.rhs.len() / 3
    }
}

/// `(nominal, prepared) => the one-pass least-squares friction coefficients` (module doc,
/// step 1), in the order of `friction` (a subset of the friction parameters).
pub fn one_pass_start(nominal: &Robot, prep: &Prepared, friction: &[Param]) -> Result<Vec<f64>> {
    let p = OnePass::new(nominal, prep, friction)?;
    p.solve(&(0..p.samples()).collect::<Vec<_>>())
}

/// `(stacked residual y − ŷ of n samples × 3 legs) => (lag-1 autocorrelation per leg, the
/// std inflation √((1+ρ)/(1−ρ)) for ρ = the largest, clamped to [0, 1))`, capped at √n (one
/// effective sample). Module doc, step 3.
pub fn serial_inflation(residual: &DVector<f64>) -> ([f64; 3], f64) {
    let n = residual.len() / 3;
    let mut rho = [0.0; 3];
    for (leg, r) in rho.iter_mut().enumerate() {
        let at = |i: usize| residual[3 * i + leg];
        let ss: f64 = (0..n).map(|i| at(i) * at(i)).sum();
        let lag: f64 = (1..n).map(|i| at(i) * at(i - 1)).sum();
        *r = if ss > 0.0 { lag / ss } else { 0.0 };
    }
    let worst = rho.iter().fold(0.0f64, |a, &b| a.max(b)).min(1.0);
    let factor = if worst >= 1.0 {
        f64::INFINITY
    } else {
        ((1.0 + worst) / (1.0 - worst)).sqrt()
    };
    (rho, factor.min((n.max(1) as f64).sqrt()))
}

/// One Levenberg–Marquardt fit of `free` (others as in `base`) from `start` (SI values).
struct FitOut {
    values: Vec<f64>,
    std: Vec<f64>,
    cond: f64,
    sigma: f64,
    rho: [f64; 3],
    inflation: f64,
    out: lm::Outcome,
}

fn fit_free(
    base: &Robot,
    prep: &Prepared,
    free: &[Param],
    start: &[f64],
    y: &DVector<f64>,
) -> Result<FitOut> {
    let scale: Vec<f64> = free.iter().map(|p| p.plausible(base)).collect();
    let to_robot = |phi: &[f64]| {
        let v: Vec<f64> = phi.iter().zip(&scale).map(|(a, s)| a * s).collect();
        with_values(base, free, &v)
    };
    let model = |phi: &[f64]| model_forces(&to_robot(phi), &prep.states).ok();
    let phi0: Vec<f64> = start.iter().zip(&scale).map(|(a, s)| a / s).collect();
    if let Err(i) = model_forces(&to_robot(&phi0), &prep.states) {
        return Err(sample_error(
            &to_robot(&phi0),
            prep,
            i,
            "coupled model at the start",
        ));
    }
    let out = lm::minimize(&model, y, &phi0, &lm::Options::default()).ok_or_else(|| {
        Error::Infeasible(
            "Levenberg–Marquardt: the model failed while forming the Jacobian".to_string(),
        )
    })?;
    let dof = y.len().saturating_sub(free.len()).max(1);
    let sigma2 = 2.0 * out.cost / dof as f64;
    let (std_phi, cond) = lm::covariance(&out.jacobian, sigma2);
    let (rho, inflation) = serial_inflation(&(y - &out.prediction));
    Ok(FitOut {
        values: out.x.iter().zip(&scale).map(|(a, s)| a * s).collect(),
        std: std_phi.iter().zip(&scale).map(|(a, s)| a * s).collect(),
        cond,
        sigma: sigma2.sqrt(),
        rho,
        inflation,
        out,
    })
}

/// `(nominal, prepared, set) => identification` (module doc, steps 1–4).
pub fn estimate(nominal: &Robot, prep: &Prepared, set: ParamSet) -> Result<Identification> {
    let params = set.params();
    let friction: Vec<Param> = params.iter().copied().filter(|p| p.is_friction()).collect();
    let start_f = one_pass_start(nominal, prep, &friction)?;
    let start: Vec<f64> = params
        .iter()
        .map(|p| match friction.iter().position(|f| f == p) {
            Some(k) => start_f[k],
            None => p.get(nominal),
        })
        .collect();
    let y = stacked(&prep.tau);
    // A start where the coupled model has no solution at some sample (e.g. a one-pass estimate
    // far off on noisy data, beyond a jamming limit) falls back to the nominal values.
    let nominal_values: Vec<f64> = params.iter().map(|p| p.get(nominal)).collect();
    let full = match fit_free(nominal, prep, &params, &start, &y) {
        Ok(f) => f,
        Err(Error::Infeasible(first)) if start != nominal_values => {
            fit_free(nominal, prep, &params, &nominal_values, &y).map_err(|e| {
                Error::Infeasible(format!("{e} (and from the one-pass start: {first})"))
            })?
        }
        Err(e) => return Err(e),
    };
    let plausible: Vec<f64> = params.iter().map(|p| p.plausible(nominal)).collect();
    let ident: Vec<bool> = (0..params.len())
        .map(|k| full.std[k] * full.inflation < IDENTIFIABLE_FRACTION * plausible[k])
        .collect();
    if !params
        .iter()
        .zip(&ident)
        .any(|(p, &ok)| ok && matches!(p, Param::Coulomb(_)))
    {
        let list: Vec<String> = params
            .iter()
            .zip(&full.std)
            .map(|(p, s)| format!("{} std {:.3e}", p.name(), s * full.inflation))
            .collect();
        let rho = full.rho.iter().fold(0.0f64, |a, &b| a.max(b));
        if full.inflation > SMOOTH_INFLATION {
            // The residual is a smooth model error, not noise: more motion would not help.
            return Err(Error::Infeasible(format!(
                "the model does not fit these data: no Coulomb coefficient is identifiable from \
                 these {} samples because the residual is serially correlated (lag-1 \
                 autocorrelation up to {rho:.3}, std × {:.1}), a systematic model error rather \
                 than noise (the wrong coupling or friction law, an unmodelled effect, or the \
                 filter's bias on noise-free data) (identifiable: std (for correlated residuals) \
                 < {IDENTIFIABLE_FRACTION} × plausible magnitude; {}; cond {:.3e}; residual σ {:.3e} N)",
                prep.states.len(),
                full.inflation,
                list.join(", "),
                full.cond,
                full.sigma,
            )));
        }
        return Err(Error::Infeasible(format!(
            "not exciting: no Coulomb coefficient is identifiable from these {} samples \
             (identifiable: std (for correlated residuals) < {IDENTIFIABLE_FRACTION} × plausible magnitude; {}; cond {:.3e}); \
             record a richer motion (e.g. `rps3 excite`)",
            prep.states.len(),
            list.join(", "),
            full.cond
        )));
    }
    let (values, std, std_corr, cond, sigma, rho, inflation, out) = if ident.iter().all(|&b| b) {
        (
            full.values.clone(),
            full.std.clone(),
            full.std
                .iter()
                .map(|s| s * full.inflation)
                .collect::<Vec<_>>(),
            full.cond,
            full.sigma,
            full.rho,
            full.inflation,
            full.out,
        )
    } else {
        let free: Vec<Param> = params
            .iter()
            .zip(&ident)
            .filter(|(_, &ok)| ok)
            .map(|(p, _)| *p)
            .collect();
        let fstart: Vec<f64> = params
            .iter()
            .zip(&ident)
            .zip(&full.values)
            .filter(|((_, &ok), _)| ok)
            .map(|(_, v)| *v)
            .collect();
        let red = fit_free(nominal, prep, &free, &fstart, &y)?;
        let mut values = Vec::new();
        let mut std = Vec::new();
        let mut std_corr = Vec::new();
        let mut c = 0;
        for k in 0..params.len() {
            if ident[k] {
                values.push(red.values[c]);
                std.push(red.std[c]);
                std_corr.push(red.std[c] * red.inflation);
                c += 1;
            } else {
                values.push(params[k].get(nominal));
                std.push(full.std[k]);
                std_corr.push(full.std[k] * full.inflation);
            }
        }
        (
            values,
            std,
            std_corr,
            red.cond,
            red.sigma,
            red.rho,
            red.inflation,
            red.out,
        )
    };
    let robot = with_values(nominal, &params, &values);
    let tau_model: Vec<Vector3<f64>> = (0..prep.states.len())
        .map(|i| Vector3::from_fn(|n, _| out.prediction[3 * i + n]))
        .collect();
    let mut residual_rms = [0.0; 3];
    for n in 0..3 {
        let ss: f64 = (0..prep.states.len())
            .map(|i| (prep.tau[i][n] - tau_model[i][n]).powi(2))
            .sum();
        residual_rms[n] = (ss / prep.states.len() as f64).sqrt();
    }
    let parameters = params
        .iter()
        .enumerate()
        .map(|(k, p)| Estimate {
            param: *p,
            estimate: values[k],
            std: std[k],
            std_correlated: std_corr[k],
            rel_std_percent: 100.0 * std[k] / values[k].abs(),
            nominal: p.get(nominal),
            identifiable: ident[k],
            plausible: plausible[k],
            one_pass: start[k],
        })
        .collect();
    let rates = match &prep.filter {
        Some(f) => format!(
            "rates by Savitzky–Golay, order {}, window {} samples ({:.4} s), {} edge samples dropped",
            f.order,
            2 * f.half_width + 1,
            2.0 * f.half_width as f64 * f.dt,
            prep.dropped_edges
        ),
        None => "exact states given".to_string(),
    };
    let method = format!(
        "one-pass linear least squares (start), Levenberg–Marquardt on the {} model (finish); \
         {rates}; {} samples near a velocity reversal dropped",
        nominal.friction.coupling.as_str(),
        prep.dropped_reversal
    );
    Ok(Identification {
        parameters,
        residual_rms,
        sigma,
        cond,
        residual_autocorrelation: rho,
        std_inflation: inflation,
        samples_used: prep.states.len(),
        method,
        iterations: out.iterations,
        record: out.record.clone(),
        converged: out.converged,
        robot,
        tau_model,
        filter_bias: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serial_inflation_is_one_for_white_and_large_for_smooth_residuals() {
        // White: SplitMix64 uniform noise, ρ ≈ 0 (|ρ| < 4/√n), inflation ≈ 1.
        let n = 10_000;
        let mut x = 7u64;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let white = DVector::from_fn(3 * n, |_, _| next());
        let (rho, f) = serial_inflation(&white);
        assert!(rho.iter().all(|r| r.abs() < 0.04), "{rho:?}");
        assert!((f - 1.0).abs() < 0.05, "{f}");
        // AR(1) with a = 0.9: ρ ≈ 0.9, inflation ≈ √19 ≈ 4.36.
        let mut ar = DVector::zeros(3 * n);
        for leg in 0..3 {
            let mut v = 0.0;
            for i in 0..n {
                v = 0.9 * v + next();
                ar[3 * i + leg] = v;
            }
        }
        let (rho, f) = serial_inflation(&ar);
        assert!(rho.iter().all(|r| (r - 0.9).abs() < 0.02), "{rho:?}");
        assert!((f - 19f64.sqrt()).abs() < 0.5, "{f}");
        // A smooth model error (a slow sine): ρ → 1, capped at √n (one effective sample).
        let smooth = DVector::from_fn(3 * n, |k, _| ((k / 3) as f64 * 1e-4).sin());
        let (_, f) = serial_inflation(&smooth);
        assert!(f > 50.0 && f <= (n as f64).sqrt(), "{f}");
    }
}
