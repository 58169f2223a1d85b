//! The parasitic coordinates (docs/model.md §10): given the three task coordinates and their
//! rates, the other three pose coordinates from the leg-plane constraints
//! c_n = (O2 + R s_n − R_n)·a_n = 0, their rates from C ṗ = 0 and accelerations from
//! C p̈ + b = 0 (C = ∂c/∂p, b the velocity-product terms).
//!
//! Data flow: `(geometry, task coordinates, X, Ẋ, Ẍ, guess) => (p, ṗ, p̈, ∂p/∂X)`.

use super::pose::{angular_motion_with, euler_rate_matrix, FullState, TaskCoordinates};
use super::State;
use crate::dynamics::lagrange::JQ_COND_MAX;
use crate::model::Geometry;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Largest number of Newton steps of the parasitic solve.
pub const PARASITIC_MAX_ITER: usize = 50;

/// Largest accepted constraint residual max_n |c_n| after the solve, m.
pub const CONSTRAINT_TOL: f64 = 1e-12;

/// Why the parasitic coordinates could not be found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParasiticError {
    /// ∂c/∂(parasitic), non-dimensionalised (angle columns divided by L_c), has condition
    /// number `cond` > [`JQ_COND_MAX`]: the task coordinates do not fix the pose here
    /// (a singularity of the parametrisation).
    Singular {
        /// The condition number (∞ if exactly singular or not finite).
        cond: f64,
    },
    /// Newton did not bring max |c_n| below [`CONSTRAINT_TOL`] in [`PARASITIC_MAX_ITER`] steps.
    NotConverged {
        /// The last residual, m.
        residual: f64,
    },
    /// A non-finite input or intermediate value.
    NonFinite,
}

impl std::fmt::Display for ParasiticError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParasiticError::Singular { cond } => write!(
                f,
                "singular parametrisation: the task coordinates do not fix the pose \
                 (cond of ∂c/∂(parasitic) = {cond:.3e} > {JQ_COND_MAX:.0e}, angle columns / L_c)"
            ),
            ParasiticError::NotConverged { residual } => write!(
                f,
                "the parasitic coordinates did not converge: leg-plane residual {residual:.3e} m \
                 after {PARASITIC_MAX_ITER} Newton steps"
            ),
            ParasiticError::NonFinite => write!(f, "non-finite pose in the parasitic solve"),
        }
    }
}

/// The solved full pose and its sensitivity to the task coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parasitic {
    /// p, ṗ, p̈.
    pub full: FullState,
    /// ∂p/∂X (6 × 3): rows x, y, z, roll, pitch, yaw; columns the task coordinates.
    pub dp_dx: SMatrix<f64, 6, 3>,
    /// Condition number of the non-dimensionalised ∂c/∂(parasitic) at the solution.
    pub cond: f64,
    /// Newton steps taken.
    pub iterations: usize,
}

/// `(geometry, p) => (c, C)`: the constraints c_n = (O2 + R s_n − R_n)·a_n (m) and their
/// Jacobian C = ∂c/∂p, row n = [a_nᵀ, ((R s_n) × a_n)·e_k for k = roll, pitch, yaw].
pub fn constraints(g: &Geometry, p: &[f64; 6]) -> (Vector3<f64>, SMatrix<f64, 3, 6>) {
    let rot = super::pose::rotation(p[3], p[4], p[5]);
    let e = euler_rate_matrix(p[4], p[5]);
    constraints_with(g, p, &rot, &e)
}

/// [`constraints`] with R and the rate matrix E at p already formed.
#[inline]
pub fn constraints_with(
    g: &Geometry,
    p: &[f64; 6],
    rot: &Matrix3<f64>,
    e: &Matrix3<f64>,
) -> (Vector3<f64>, SMatrix<f64, 3, 6>) {
    constraints_from(g, p, &platform_joints(g, rot), e)
}

/// `(geometry, R) => R s_n` for n = 1..3, m: the platform joints relative to O2, fixed frame.
#[inline]
pub fn platform_joints(g: &Geometry, rot: &Matrix3<f64>) -> [Vector3<f64>; 3] {
    g.platform_joints.map(|s| rot * s)
}

/// [`constraints`] with r_n = R s_n ([`platform_joints`]) and the rate matrix E at p formed.
#[inline]
pub fn constraints_from(
    g: &Geometry,
    p: &[f64; 6],
    r: &[Vector3<f64>; 3],
    e: &Matrix3<f64>,
) -> (Vector3<f64>, SMatrix<f64, 3, 6>) {
    let o2 = Vector3::new(p[0], p[1], p[2]);
    let mut c = Vector3::zeros();
    let mut jac = SMatrix::<f64, 3, 6>::zeros();
    for n in 0..3 {
        let a = g.revolute_axes[n];
        c[n] = (o2 + r[n] - g.base_joints[n]).dot(&a);
        let era = e.tr_mul(&r[n].cross(&a));
        for k in 0..3 {
            jac[(n, k)] = a[k];
            jac[(n, 3 + k)] = era[k];
        }
    }
    (c, jac)
}

/// `(task coordinates, X, Ẋ, Ẍ, guess) => (p, ṗ, p̈)` with the task entries set
/// (p_k = o + s·X_i, ṗ_k = s·Ẋ_i, p̈_k = s·Ẍ_i) and the parasitic entries of p from the guess
/// (their rates 0 until solved). Error: anything non-finite.
#[allow(clippy::type_complexity)]
pub fn task_state(
    task: TaskCoordinates,
    state: &State,
    guess: [f64; 3],
) -> Result<([f64; 6], [f64; 6], [f64; 6]), ParasiticError> {
    task_state_with(
        &task.0.map(|c| c.map()),
        &task.parasitic_indices(),
        state,
        guess,
    )
}

/// [`task_state`] with each task coordinate's (index k, sign s, offset o)
/// ([`super::pose::Coordinate::map`]) and the parasitic indices given (built once by a caller
/// that solves many samples).
#[allow(clippy::type_complexity)]
#[inline]
pub fn task_state_with(
    map: &[(usize, f64, f64); 3],
    par: &[usize; 3],
    state: &State,
    guess: [f64; 3],
) -> Result<([f64; 6], [f64; 6], [f64; 6]), ParasiticError> {
    let mut p = [0.0; 6];
    let mut v = [0.0; 6];
    let mut a = [0.0; 6];
    for (i, &(k, s, o)) in map.iter().enumerate() {
        p[k] = o + s * state.pos[i];
        v[k] = s * state.vel[i];
        a[k] = s * state.acc[i];
    }
    for (j, &k) in par.iter().enumerate() {
        p[k] = guess[j];
    }
    if !p.iter().chain(&v).chain(&a).all(|x| x.is_finite()) {
        return Err(ParasiticError::NonFinite);
    }
    Ok((p, v, a))
}

/// `(geometry, task indices, p, ṗ (complete), p̈ (task entries), C) => −(C_t p̈_t + b)`, the
/// right-hand side of C_p p̈_par = −(C_t p̈_t + b) with b_n = a_n·((Ė ṗ_ang) × r_n + ω × (ω × r_n))
/// (docs/model.md §10), m/s².
pub fn acceleration_rhs(
    g: &Geometry,
    task_idx: &[usize; 3],
    p: &[f64; 6],
    v: &[f64; 6],
    a: &[f64; 6],
    jac: &SMatrix<f64, 3, 6>,
) -> Vector3<f64> {
    let rot = super::pose::rotation(p[3], p[4], p[5]);
    let e = euler_rate_matrix(p[4], p[5]);
    acceleration_rhs_with(g, task_idx, &rot, &e, v, a, jac)
}

/// [`acceleration_rhs`] with R and the rate matrix E at p already formed.
#[inline]
pub fn acceleration_rhs_with(
    g: &Geometry,
    task_idx: &[usize; 3],
    rot: &Matrix3<f64>,
    e: &Matrix3<f64>,
    v: &[f64; 6],
    a: &[f64; 6],
    jac: &SMatrix<f64, 3, 6>,
) -> Vector3<f64> {
    let rates = Vector3::new(v[3], v[4], v[5]);
    let (omega, edot) = angular_motion_with(e, &rates, &Vector3::zeros());
    acceleration_rhs_from(g, task_idx, &platform_joints(g, rot), &omega, &edot, a, jac)
}

/// [`acceleration_rhs`] with r_n = R s_n, the platform's ω and the rate term Ė ȧ (the angular
/// acceleration at zero angle accelerations, [`angular_motion_with`]) formed.
#[inline]
pub fn acceleration_rhs_from(
    g: &Geometry,
    task_idx: &[usize; 3],
    r: &[Vector3<f64>; 3],
    omega: &Vector3<f64>,
    edot: &Vector3<f64>,
    a: &[f64; 6],
    jac: &SMatrix<f64, 3, 6>,
) -> Vector3<f64> {
    Vector3::from_fn(|n, _| {
        let an = g.revolute_axes[n];
        let rn = &r[n];
        let b = an.dot(&(edot.cross(rn) + omega.cross(&omega.cross(rn))));
        let ct: f64 = task_idx.iter().map(|&k| jac[(n, k)] * a[k]).sum();
        -(b + ct)
    })
}

/// `(p holding the guess, parasitic indices, L_c, constraint evaluation p => (c, C), Newton
/// step (C, c) => C_p⁻¹ c) => (c, C, steps)` at the solution, p updated in place: Newton on
/// c(p) = 0 over the parasitic coordinates, at most [`PARASITIC_MAX_ITER`] steps. It stops at
/// round-off: max |c_n| ≤ 1e-15·max(L_c, 1) m, or a step that no longer halves a residual
/// already below [`CONSTRAINT_TOL`]. Both the dense solve ([`solve`]) and the real-time path
/// run it, each with its own block solve (no heap either way).
#[inline]
pub fn newton<E, S>(
    p: &mut [f64; 6],
    par: &[usize; 3],
    lc: f64,
    mut eval: E,
    mut step: S,
) -> Result<(Vector3<f64>, SMatrix<f64, 3, 6>, usize), ParasiticError>
where
    E: FnMut(&[f64; 6]) -> (Vector3<f64>, SMatrix<f64, 3, 6>),
    S: FnMut(&SMatrix<f64, 3, 6>, &Vector3<f64>) -> Result<Vector3<f64>, ParasiticError>,
{
    let mut iterations = 0;
    let (mut c, mut jac) = eval(p);
    loop {
        let res = c.amax();
        if !res.is_finite() {
            return Err(ParasiticError::NonFinite);
        }
        if res <= 1e-15 * lc.max(1.0) {
            break;
        }
        if iterations >= PARASITIC_MAX_ITER {
            if res <= CONSTRAINT_TOL {
                break;
            }
            return Err(ParasiticError::NotConverged { residual: res });
        }
        let dx = step(&jac, &c)?;
        for j in 0..3 {
            p[par[j]] -= dx[j];
        }
        iterations += 1;
        (c, jac) = eval(p);
        // At round-off Newton no longer halves the residual: stop there (below the tolerance)
        // instead of stepping on noise.
        if c.amax() > 0.5 * res && c.amax() <= CONSTRAINT_TOL {
            break;
        }
    }
    Ok((c, jac, iterations))
}

/// 2-norm condition number of a 3×3 matrix (∞ when singular or not finite).
fn cond3(m: &Matrix3<f64>) -> f64 {
    if !m.iter().all(|v| v.is_finite()) {
        return f64::INFINITY;
    }
    match m.try_svd(false, false, f64::EPSILON, 200) {
        Some(svd) => {
            let (mx, mn) = (svd.singular_values.max(), svd.singular_values.min());
            if mn > 0.0 {
                mx / mn
            } else {
                f64::INFINITY
            }
        }
        None => f64::INFINITY,
    }
}

/// The parasitic columns of C, non-dimensionalised (angle columns / L_c), and their condition.
fn parasitic_block(jac: &SMatrix<f64, 3, 6>, par: &[usize; 3], lc: f64) -> (Matrix3<f64>, f64) {
    let cp = Matrix3::from_fn(|i, j| jac[(i, par[j])]);
    let nd = Matrix3::from_fn(|i, j| cp[(i, j)] / if par[j] >= 3 { lc } else { 1.0 });
    (cp, cond3(&nd))
}

/// `(geometry, task coordinates, X, Ẋ, Ẍ, guess of the parasitic coordinates) => Parasitic`:
/// Newton on c(p) = 0 over the parasitic coordinates (at most [`PARASITIC_MAX_ITER`] steps, from
/// `guess`, in the order of [`TaskCoordinates::parasitic_indices`]), then
/// ṗ_par = −C_p⁻¹ C_t ṗ_t and p̈_par = −C_p⁻¹ (C_t p̈_t + b) with
/// b_n = a_n·((Ė ȧ) × r_n + ω × (ω × r_n)) (docs/model.md §10).
pub fn solve(
    g: &Geometry,
    task: TaskCoordinates,
    state: &State,
    guess: [f64; 3],
) -> Result<Parasitic, ParasiticError> {
    let lc = g.characteristic_length();
    let par = task.parasitic_indices();
    let (mut p, mut v, mut a) = task_state(task, state, guess)?;
    let (_, jac, iterations) = newton(
        &mut p,
        &par,
        lc,
        |p| constraints(g, p),
        |jac, c| {
            let (cp, cond) = parasitic_block(jac, &par, lc);
            if cond > JQ_COND_MAX {
                return Err(ParasiticError::Singular { cond });
            }
            cp.lu().solve(c).ok_or(ParasiticError::Singular {
                cond: f64::INFINITY,
            })
        },
    )?;
    let (cp, cond) = parasitic_block(&jac, &par, lc);
    if cond > JQ_COND_MAX {
        return Err(ParasiticError::Singular { cond });
    }
    let lu = cp.lu();
    // ∂p/∂X: task rows ±1, parasitic rows −C_p⁻¹ (C_k s).
    let mut dp_dx = SMatrix::<f64, 6, 3>::zeros();
    for (i, cc) in task.0.iter().enumerate() {
        let (k, s, _) = cc.map();
        dp_dx[(k, i)] = s;
        let rhs = jac.column(k) * s;
        let sol = lu.solve(&rhs).ok_or(ParasiticError::Singular {
            cond: f64::INFINITY,
        })?;
        for j in 0..3 {
            dp_dx[(par[j], i)] = -sol[j];
        }
    }
    // Rates.
    let xd = state.vel;
    for j in 0..3 {
        v[par[j]] = (0..3).map(|i| dp_dx[(par[j], i)] * xd[i]).sum();
    }
    // Accelerations: C p̈ = −b; with the task part of p̈ known.
    let rhs = acceleration_rhs(g, &task.task_indices(), &p, &v, &a, &jac);
    let ap = lu.solve(&rhs).ok_or(ParasiticError::Singular {
        cond: f64::INFINITY,
    })?;
    for j in 0..3 {
        a[par[j]] = ap[j];
    }
    if !p.iter().chain(&v).chain(&a).all(|x| x.is_finite()) {
        return Err(ParasiticError::NonFinite);
    }
    Ok(Parasitic {
        full: FullState {
            pos: p,
            vel: v,
            acc: a,
        },
        dp_dx,
        cond,
        iterations,
    })
}
