//! The parasitic coordinates (docs/model.md §10): given the three task coordinates and their
//! rates, the other three pose coordinates from the leg-plane constraints
//! c_n = (O2 + R s_n − R_n)·a_n = 0, their rates from C ṗ = 0 and accelerations from
//! C p̈ + b = 0 (C = ∂c/∂p, b the velocity-product terms).
//!
//! Data flow: `(geometry, task coordinates, X, Ẋ, Ẍ, guess) => (p, ṗ, p̈, ∂p/∂X)`.

use super::pose::{angular_rate_terms, euler_rate_matrix, AngleTrig, FullState, TaskCoordinates};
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

/// [`constraints`] with r_n = R s_n ([`platform_joints`]) and the rate matrix E at p formed
/// (inlined: the real-time path's hot loop).
#[inline(always)]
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
        let (cn, ra) = leg_plane(g, &o2, &r[n], n);
        c[n] = cn;
        let era = e.tr_mul(&ra);
        for k in 0..3 {
            jac[(n, k)] = a[k];
            jac[(n, 3 + k)] = era[k];
        }
    }
    (c, jac)
}

/// `(geometry, O2, r_n = R s_n, leg n) => (c_n, r_n × a_n)`: the leg-plane constraint
/// c_n = (O2 + r_n − R_n)·a_n (m) and the moment arm product r_n × a_n (m) whose components
/// along the angle-rate axes are the angle columns of C (row n of C = [a_nᵀ, (Eᵀ (r_n × a_n))ᵀ])
/// and which the acceleration terms b_n reuse ([`acceleration_rhs_from`]).
#[inline(always)]
pub fn leg_plane(
    g: &Geometry,
    o2: &Vector3<f64>,
    r: &Vector3<f64>,
    n: usize,
) -> (f64, Vector3<f64>) {
    let a = &g.revolute_axes[n];
    ((o2 + r - g.base_joints[n]).dot(a), r.cross(a))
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
    let (p, v, a) = task_state_unchecked(map, par, state, guess);
    if !p.iter().chain(&v).chain(&a).all(|x| x.is_finite()) {
        return Err(ParasiticError::NonFinite);
    }
    Ok((p, v, a))
}

/// [`task_state_with`] without the finiteness test, for a caller that tests its results
/// (the real-time path tests p, ṗ, p̈ after the solve; a non-finite entry fails there).
#[allow(clippy::type_complexity)]
#[inline(always)]
pub fn task_state_unchecked(
    map: &[(usize, f64, f64); 3],
    par: &[usize; 3],
    state: &State,
    guess: [f64; 3],
) -> ([f64; 6], [f64; 6], [f64; 6]) {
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
    (p, v, a)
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
    let (omega, edot) = angular_rate_terms(e, &rates);
    let r = platform_joints(g, rot);
    let ra = std::array::from_fn(|n| r[n].cross(&g.revolute_axes[n]));
    let ct = row_products(jac, task_idx, a);
    acceleration_rhs_from(g, &r, &ra, &omega, &edot, &ct)
}

/// [`acceleration_rhs`] with r_n = R s_n, r_n × a_n ([`leg_plane`]), the platform's ω, the rate
/// term Ė ȧ (the angular acceleration at zero angle accelerations, [`angular_rate_terms`]) and
/// C_t p̈_t (the task columns' part, [`row_products`]) formed. Per leg
/// b_n = (Ė ȧ)·(r_n × a_n) + (ω·a_n)(ω·r_n) − (a_n·r_n)|ω|² (the triple product and
/// ω × (ω × r) = ω (ω·r) − r |ω|² written out). Inlined (the real-time path's hot loop).
#[inline(always)]
pub fn acceleration_rhs_from(
    g: &Geometry,
    r: &[Vector3<f64>; 3],
    ra: &[Vector3<f64>; 3],
    omega: &Vector3<f64>,
    edot: &Vector3<f64>,
    ct: &Vector3<f64>,
) -> Vector3<f64> {
    let ww = omega.dot(omega);
    let mut out = Vector3::zeros();
    for n in 0..3 {
        let an = &g.revolute_axes[n];
        let rn = &r[n];
        let b = edot.dot(&ra[n]) + omega.dot(an) * omega.dot(rn) - an.dot(rn) * ww;
        out[n] = -(b + ct[n]);
    }
    out
}

/// `(C, columns k, x) => C_k x_k`, the products of the 3 × 6 constraint Jacobian's columns
/// `cols` (the task columns) with those entries of x, written out: C x when the other entries
/// of x are 0.
#[inline(always)]
pub fn row_products(jac: &SMatrix<f64, 3, 6>, cols: &[usize; 3], x: &[f64; 6]) -> Vector3<f64> {
    let [k0, k1, k2] = *cols;
    let row = |n: usize| jac[(n, k0)] * x[k0] + jac[(n, k1)] * x[k1] + jac[(n, k2)] * x[k2];
    Vector3::new(row(0), row(1), row(2))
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

/// Smallest admissible |h_x × h_y|² / (|h_x|² |h_y|²) (the squared sine of the angle between
/// the two columns of H, rows (a_n,x, a_n,y)) for [`XyYaw`]: below it x and y are not both
/// fixed by the leg planes and the closed form is not used.
pub const XY_YAW_MIN_SIN2: f64 = 1e-6;

/// The parasitic coordinates (x, y, yaw) in closed form, for any robot driven in (z, roll,
/// pitch) whose revolute axes fix x and y (docs/model.md §10; the tangent layout is one).
///
/// With R = R_z(ψ)·M, M = R_y(pitch)·R_x(roll) known from the task coordinates and
/// w_n = M s_n, each leg-plane constraint c_n = (O2 + R s_n − R_n)·a_n = 0 reads
/// x a_n,x + y a_n,y + cos ψ A_n + sin ψ B_n + K_n = 0 with A_n = w_n,x a_n,x + w_n,y a_n,y,
/// B_n = w_n,x a_n,y − w_n,y a_n,x, K_n = (z + w_n,z) a_n,z − R_n·a_n: linear in
/// (x, y, cos ψ, sin ψ). λ = h_x × h_y (h_x, h_y the columns (a_n,x), (a_n,y)) annihilates the
/// x, y terms: P cos ψ + Q sin ψ = ρ with P = λ·A, Q = λ·B, ρ = −λ·K, a line met by the unit
/// circle at (cos ψ, sin ψ) = (ρ P ∓ Q √d, ρ Q ± P √d)/(P² + Q²), d = P² + Q² − ρ². The root
/// nearer the guess is taken (the one Newton continues to from a nearby start); then
/// (x, y) = −H⁺ (cos ψ A + sin ψ B + K) with H⁺ = (HᵀH)⁻¹Hᵀ (exact: the system is consistent).
/// Data flow: `(geometry constants, p with z, roll, pitch and the guess) => p with x, y, yaw`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct XyYaw {
    /// The columns h_x = (a_n,x), h_y = (a_n,y) of H (the x and y columns of C), and
    /// λ = h_x × h_y, the left null vector of H.
    hx: Vector3<f64>,
    hy: Vector3<f64>,
    lambda: Vector3<f64>,
    /// H⁺ = (HᵀH)⁻¹Hᵀ, rows x, y (1).
    pinv: [[f64; 3]; 2],
    /// R_n·a_n, m.
    ra: [f64; 3],
    /// ‖h_x‖₁, ‖h_y‖₁ (the constant columns' part of ‖C_p‖₁).
    l1_h: [f64; 2],
}

impl XyYaw {
    /// `(geometry, parasitic indices) => constants`, `None` unless the parasitic coordinates
    /// are (x, y, yaw) and the axes fix x and y (|h_x × h_y|² ≥ [`XY_YAW_MIN_SIN2`]·|h_x|²|h_y|²).
    pub fn new(g: &Geometry, par: &[usize; 3]) -> Option<Self> {
        if *par != [0, 1, 5] {
            return None;
        }
        let a = &g.revolute_axes;
        let hx = Vector3::new(a[0].x, a[1].x, a[2].x);
        let hy = Vector3::new(a[0].y, a[1].y, a[2].y);
        let lambda = hx.cross(&hy);
        let (xx, yy, xy) = (hx.norm_squared(), hy.norm_squared(), hx.dot(&hy));
        let det = xx * yy - xy * xy;
        if !(lambda.norm_squared() >= XY_YAW_MIN_SIN2 * xx * yy) || !(det > 0.0) {
            return None;
        }
        // (HᵀH)⁻¹ = [[yy, −xy], [−xy, xx]]/det.
        let pinv = std::array::from_fn(|i| {
            std::array::from_fn(|n| {
                if i == 0 {
                    (yy * hx[n] - xy * hy[n]) / det
                } else {
                    (xx * hy[n] - xy * hx[n]) / det
                }
            })
        });
        Some(XyYaw {
            hx,
            hy,
            lambda,
            pinv,
            ra: std::array::from_fn(|n| g.base_joints[n].dot(&a[n])),
            l1_h: [hx.abs().sum(), hy.abs().sum()],
        })
    }

    /// `(geometry, p, trig of p) => p, trig` with x, y, yaw (entries 0, 1, 5) solved and the
    /// yaw's sine and cosine set in `trig` (roll and pitch as given there); yaw continues the
    /// guess (ψ = ψ_guess + atan2 of the rotation between them, no 2π jump). `false` (p, trig
    /// untouched) when the leg planes admit no real yaw (d < 0) or the result is not finite.
    #[inline]
    pub fn solve(&self, g: &Geometry, p: &mut [f64; 6], trig: &mut AngleTrig) -> bool {
        self.solve_joints(g, p, trig).is_some()
    }

    /// `(yaw column k = ∂c/∂ψ, L_c) => (C_p⁻¹, κ₁)` of the parasitic block C_p = \[h_x h_y k\]
    /// (columns x, y, yaw) by cofactors: the rows of C_p⁻¹ are (h_y × k, k × h_x, h_x × h_y)/det
    /// with det = λ·k; κ₁ = ‖C_p D⁻¹‖₁ ‖D C_p⁻¹‖₁ of the non-dimensional block (D = diag(1, 1,
    /// L_c): the yaw column / L_c), as the general real-time path ([`crate::realtime::general`])
    /// forms it from the whole Jacobian. `None` for det = 0 or a non-finite κ₁.
    #[inline(always)]
    pub fn block_inverse(&self, k: &Vector3<f64>, lc: f64) -> Option<(Matrix3<f64>, f64)> {
        let det = self.lambda.dot(k);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let id = 1.0 / det;
        let (r0, r1, r2) = (
            self.hy.cross(k) * id,
            k.cross(&self.hx) * id,
            self.lambda * id,
        );
        let inv = Matrix3::from_rows(&[r0.transpose(), r1.transpose(), r2.transpose()]);
        let l1 = |v: &Vector3<f64>| v.x.abs() + v.y.abs() + v.z.abs();
        let ([nx, ny], nk) = (self.l1_h, l1(k) / lc);
        let n_c = nx.max(ny).max(nk) + 0.0 * (nx + ny + nk);
        let col = |j: usize| r0[j].abs() + r1[j].abs() + lc * r2[j].abs();
        let (i0, i1, i2) = (col(0), col(1), col(2));
        let n_i = i0.max(i1).max(i2) + 0.0 * (i0 + i1 + i2);
        let cond = n_c * n_i;
        cond.is_finite().then_some((inv, cond))
    }

    /// [`XyYaw::solve`], returning on success the joints at yaw 0, w_n = M s_n (m, fixed
    /// frame; R s_n = R_z(ψ) w_n).
    #[inline(always)]
    pub fn solve_joints(
        &self,
        g: &Geometry,
        p: &mut [f64; 6],
        trig: &mut AngleTrig,
    ) -> Option<[Vector3<f64>; 3]> {
        let (s, c) = (trig.sin, trig.cos);
        // w = M s with M = R_y(pitch) R_x(roll) (R at yaw 0) = [[cp, sp sr, sp cr], [0, cr, −sr],
        // [−sp, cp sr, cp cr]]: with t = sr s_y + cr s_z, w = (cp s_x + sp t, cr s_y − sr s_z,
        // cp t − sp s_x).
        let ([sr, sp, _], [cr, cp, _]) = (s, c);
        let (mut av, mut bv, mut kv) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        let w = g.platform_joints.map(|s| {
            let t = sr * s.y + cr * s.z;
            Vector3::new(cp * s.x + sp * t, cr * s.y - sr * s.z, cp * t - sp * s.x)
        });
        for n in 0..3 {
            let a = &g.revolute_axes[n];
            let w = w[n];
            av[n] = w.x * a.x + w.y * a.y;
            bv[n] = w.x * a.y - w.y * a.x;
            kv[n] = (p[2] + w.z) * a.z - self.ra[n];
        }
        let l = &self.lambda;
        let dot = |v: &[f64; 3]| l.x * v[0] + l.y * v[1] + l.z * v[2];
        let (pp, qq, rr) = (dot(&av), dot(&bv), -dot(&kv));
        let h = pp * pp + qq * qq;
        let d = h - rr * rr;
        if !(d >= 0.0 && h > 0.0) {
            return None;
        }
        let sd = d.sqrt();
        let (c0, s0) = (rr * pp / h, rr * qq / h);
        let (dc, ds) = (-qq * sd / h, pp * sd / h);
        let (cg, sg) = (c[2], s[2]);
        // The root nearer the guess: larger cos(ψ − ψ_guess) = cos ψ cos ψ_g + sin ψ sin ψ_g.
        let sign = if dc * cg + ds * sg >= 0.0 { 1.0 } else { -1.0 };
        let (cy, sy) = (c0 + sign * dc, s0 + sign * ds);
        let yaw = p[5] + angle_of(sy * cg - cy * sg, cy * cg + sy * sg);
        let en: [f64; 3] = std::array::from_fn(|n| cy * av[n] + sy * bv[n] + kv[n]);
        let xy: [f64; 2] = std::array::from_fn(|i| {
            -(self.pinv[i][0] * en[0] + self.pinv[i][1] * en[1] + self.pinv[i][2] * en[2])
        });
        if !(xy[0].is_finite() && xy[1].is_finite() && yaw.is_finite()) {
            return None;
        }
        p[0] = xy[0];
        p[1] = xy[1];
        p[5] = yaw;
        trig.angle[2] = yaw;
        trig.sin[2] = sy;
        trig.cos[2] = cy;
        Some(w)
    }
}

/// `(sin δ, cos δ) of a unit vector => δ = atan2(sin δ, cos δ)`, rad; a Newton-sized δ
/// (|sin δ| ≤ [`super::pose::ANGLE_STEP_SERIES_MAX`], cos δ > 0) by the series
/// asin s = s + s³/6 + 3s⁵/40 + 5s⁷/112 (remainder below 1e-28 there), else atan2.
#[inline]
fn angle_of(sd: f64, cd: f64) -> f64 {
    if sd.abs() <= super::pose::ANGLE_STEP_SERIES_MAX && cd > 0.0 {
        let s2 = sd * sd;
        sd * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0))))
    } else {
        sd.atan2(cd)
    }
}

/// Largest |angle| (rad) for which [`small_sin_cos`] sums its series instead of calling
/// `sin_cos` (the real-time path's roll, pitch and parasitic yaw are well inside it on the
/// tangent preset, docs/model.md §10).
pub const SMALL_ANGLE_MAX: f64 = 0.2;

/// `x (rad) => (sin x, cos x)`: for |x| ≤ [`SMALL_ANGLE_MAX`] the Taylor series through x¹¹
/// and x¹⁰ by Horner (truncation below |x|¹³/13! ≤ 7e-19·|x| and x¹²/12! ≤ 9e-18 there, under
/// half an ulp), else `sin_cos`.
#[inline(always)]
pub fn small_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= SMALL_ANGLE_MAX {
        let x2 = x * x;
        let s = x
            * (1.0
                + x2 * (-1.0 / 6.0
                    + x2 * (1.0 / 120.0
                        + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362880.0 - x2 / 39916800.0)))));
        let c = 1.0
            + x2 * (-0.5
                + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0 - x2 / 3628800.0))));
        (s, c)
    } else {
        x.sin_cos()
    }
}

/// `p = (x, y, z, roll, pitch, yaw) => the angles' sines and cosines` by [`small_sin_cos`]
/// (as [`AngleTrig::new`], which calls `sin_cos`).
#[inline(always)]
pub fn angle_trig(p: &[f64; 6]) -> AngleTrig {
    let ((s0, c0), (s1, c1), (s2, c2)) = (
        small_sin_cos(p[3]),
        small_sin_cos(p[4]),
        small_sin_cos(p[5]),
    );
    AngleTrig {
        angle: [p[3], p[4], p[5]],
        sin: [s0, s1, s2],
        cos: [c0, c1, c2],
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::pose::Coordinate;
    use crate::model::presets::preset;

    /// A deterministic pseudo-random number in [−1, 1).
    fn rnd(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn small_sin_cos_equals_sin_cos() {
        // Within an ulp or two of libm over the series range (both ends), libm outside it.
        for i in -2000..=2000 {
            let x = i as f64 * (SMALL_ANGLE_MAX / 2000.0) + 1.3e-7;
            let (s, c) = small_sin_cos(x);
            let (sr, cr) = x.sin_cos();
            assert!(
                (s - sr).abs() <= 2.5e-16 * sr.abs(),
                "sin {x:e}: {s:e} vs {sr:e}"
            );
            assert!((c - cr).abs() <= 2.5e-16, "cos {x:e}: {c:e} vs {cr:e}");
        }
        for x in [SMALL_ANGLE_MAX, -SMALL_ANGLE_MAX] {
            let ((s, c), (sr, cr)) = (small_sin_cos(x), x.sin_cos());
            assert!((s - sr).abs() <= 2.5e-16 * sr.abs() && (c - cr).abs() <= 2.5e-16);
        }
        for x in [0.2000001, -0.3, 1.0, 3.0, -7.5] {
            assert_eq!(small_sin_cos(x), x.sin_cos());
        }
        let p = [0.1, 0.2, 0.3, 0.05, -0.15, 2.0];
        let (t, r) = (angle_trig(&p), AngleTrig::new(&p));
        assert_eq!(t.angle, r.angle);
        for k in 0..3 {
            assert!((t.sin[k] - r.sin[k]).abs() < 1e-16 && (t.cos[k] - r.cos[k]).abs() < 1e-16);
        }
    }

    #[test]
    fn small_angle_equals_atan2() {
        for i in -200..=200 {
            let d = i as f64 * 5e-6 + 1e-7;
            let (s, c) = d.sin_cos();
            assert!((angle_of(s, c) - d).abs() <= 4e-16 * d.abs(), "{d:e}");
            assert!(
                (angle_of(s, c) - s.atan2(c)).abs() <= 4e-16 * d.abs(),
                "{d:e}"
            );
        }
        // Outside the series range: atan2.
        assert_eq!(angle_of(0.5, 0.8), 0.5f64.atan2(0.8));
        assert_eq!(angle_of(1e-4, -1.0), 1e-4f64.atan2(-1.0));
    }

    #[test]
    fn xy_yaw_closed_form_equals_newton() {
        // The tangent preset and robots with its joints but random axes, driven in
        // (z, roll, pitch): the closed form from a guess near the solution gives Newton's
        // solution to round-off, with a leg-plane residual at round-off.
        let task =
            TaskCoordinates::new([Coordinate::Z, Coordinate::Roll, Coordinate::Pitch]).unwrap();
        let par = task.parasitic_indices();
        let base = preset("tsai-3rps").unwrap();
        let mut seed = 7u64;
        let mut checked = 0;
        for r in 0..40 {
            let mut g = base.geometry.clone();
            if r > 0 {
                for a in g.revolute_axes.iter_mut() {
                    *a = (*a + 0.5 * Vector3::from_fn(|_, _| rnd(&mut seed))).normalize();
                }
            }
            let cf = XyYaw::new(&g, &par).expect("axes fix x and y");
            for _ in 0..10 {
                let st = State {
                    pos: Vector3::new(
                        0.45 + 0.03 * rnd(&mut seed),
                        0.1 * rnd(&mut seed),
                        0.1 * rnd(&mut seed),
                    ),
                    vel: Vector3::zeros(),
                    acc: Vector3::zeros(),
                };
                let Ok(newton) = solve(&g, task, &st, [0.0; 3]) else {
                    continue;
                };
                let pn = newton.full.pos;
                // Far starts (atan2) and Newton-sized ones (the asin series).
                let off = if checked % 2 == 0 { 0.01 } else { 5e-4 };
                let guess = par.map(|k| pn[k] + off * rnd(&mut seed));
                let (mut p, _, _) = task_state(task, &st, guess).unwrap();
                let mut trig = AngleTrig::new(&p);
                assert!(cf.solve(&g, &mut p, &mut trig));
                for k in 0..6 {
                    assert!(
                        (p[k] - pn[k]).abs() < 1e-12,
                        "robot {r}, p[{k}]: {} vs {}",
                        p[k],
                        pn[k]
                    );
                }
                assert_eq!(trig.angle[2], p[5]);
                assert!((trig.sin[2] - p[5].sin()).abs() < 1e-14);
                assert!((trig.cos[2] - p[5].cos()).abs() < 1e-14);
                let (c, _) = constraints(&g, &p);
                assert!(c.amax() < 1e-14, "residual {:e}", c.amax());
                checked += 1;
            }
        }
        assert!(checked > 300, "{checked}");
        // Not applicable: other parasitic sets, or axes that leave x, y unfixed (all along ŷ).
        assert!(XyYaw::new(&base.geometry, &[0, 2, 5]).is_none());
        let mut g = base.geometry.clone();
        g.revolute_axes = [Vector3::y(); 3];
        assert!(XyYaw::new(&g, &par).is_none());
    }
}
