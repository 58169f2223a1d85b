//! The coupled friction problem (docs/model.md §7): normals ↔ friction to a fixed point.
//!
//! Reactions are affine in the friction loads, and the loads are affine in the normals
//! (`FrictionLaw`), so the normal-force components z of the reactions (per leg: F_R,x, F_R,z,
//! the prismatic lateral force, F_S; 8 per leg, 24 in all) are z(N) = z0 + Y·N, with z0 the
//! reactions under the viscous part alone and column j of Y the response to joint j's
//! Coulomb load per newton of normal force. The fixed point is
//!
//!   N = g(z0 + s·Y·N),   g = the nine norms (docs/model.md §7), s = 1 (s scales μ_c for continuation).
//!
//! Solvers: plain substitution (the paper's idea, iterated), Newton on F(N) = N − g(z(N)) with
//! a backtracking line search, and natural-parameter continuation in s from the frictionless
//! solution (s = 0) that tells "no fixed point" (a fold at s* < 1, μ* = s*·μ_c) from "not found".
//! Loop gain: spectral radius of ∂g/∂N = G·Y at the returned point (G = ∂g/∂z); plain
//! substitution converges only while it is below 1.

use nalgebra::{SMatrix, SVector};

/// Normal-force components of the reactions: 8 per leg.
pub type NormalComponents = SVector<f64, 24>;
/// Response of the normal-force components to unit Coulomb loads, 24 × 9.
pub type Response = SMatrix<f64, 24, 9>;
/// Nine normals, ordered (R1..R3, P1..P3, S1..S3), N.
pub type NormalVector = SVector<f64, 9>;

/// Relative residual at which a fixed point counts as converged:
/// ‖N − g(z(N))‖∞ ≤ FP_TOL · max(1 N, ‖N‖∞).
pub const FP_TOL: f64 = 1e-12;
/// Iteration cap of Newton's method (per call).
pub const NEWTON_MAX_ITER: usize = 50;
/// Iteration cap of the chord iteration ([`LinearResponse::chord`]).
pub const CHORD_MAX_ITER: usize = 12;
/// Largest ‖∂g/∂N‖∞ at the chord's start for which the chord inverts I − ∂g/∂N by its
/// Neumann series I + M + M² instead of LU factors ([`LinearResponse::chord`]).
pub const CHORD_NEUMANN_MAX: f64 = 0.5;
/// Iteration cap of plain substitution.
pub const SUBSTITUTION_MAX_ITER: usize = 2000;
/// Smallest continuation step in s before a fold is declared.
pub const CONTINUATION_MIN_STEP: f64 = 1e-5;
/// At a fold the continuation's Jacobian I − s·G·Y is singular: σ_min below this (at the last
/// converged point) marks "no fixed point exists"; above it the failure is "not found".
pub const FOLD_SIGMA: f64 = 0.05;

/// The affine map z(N) = z0 + Y·N of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearResponse {
    /// Normal components under the viscous friction alone, N.
    pub z0: NormalComponents,
    /// Response per newton of normal force in each joint.
    pub y: Response,
}

/// Indices into z of joint j's components (R: 2, P: 3, S: 3): `j => (offset, length)`.
pub(crate) fn group(j: usize) -> (usize, usize) {
    let leg = j % 3;
    let o = 8 * leg;
    match j / 3 {
        0 => (o, 2),
        1 => (o + 2, 3),
        _ => (o + 5, 3),
    }
}

/// ‖v‖∞ that propagates NaN (nalgebra's `amax` skips NaN, which would let a NaN residual
/// pass a convergence test).
pub fn max_abs<const N: usize>(v: &SVector<f64, N>) -> f64 {
    v.iter().fold(0.0_f64, |m, x| {
        if x.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(x.abs())
        }
    })
}

/// `z => N`: the nine norms (per leg the revolute pair, the prismatic and the ball triple:
/// [`group`]).
pub fn norms(z: &NormalComponents) -> NormalVector {
    let z = z.as_slice();
    let mut n = NormalVector::zeros();
    for leg in 0..3 {
        let o = 8 * leg;
        let q = |i: usize| z[o + i] * z[o + i];
        n[leg] = (q(0) + q(1)).sqrt();
        n[3 + leg] = (q(2) + q(3) + q(4)).sqrt();
        n[6 + leg] = (q(5) + q(6) + q(7)).sqrt();
    }
    n
}

/// `z => G = ∂N/∂z` (9 × 24); the derivative of a zero norm is taken as 0.
fn norm_jacobian(z: &NormalComponents) -> SMatrix<f64, 9, 24> {
    let mut g = SMatrix::<f64, 9, 24>::zeros();
    for j in 0..9 {
        let (o, len) = group(j);
        let nrm = z.rows(o, len).norm();
        if nrm > 0.0 {
            for i in 0..len {
                g[(j, o + i)] = z[o + i] / nrm;
            }
        }
    }
    g
}

/// A converged fixed point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedPoint {
    /// The normals, N.
    pub normals: NormalVector,
    /// Iterations used (substitution steps, or Newton steps summed over continuation steps).
    pub iterations: usize,
    /// Spectral radius of G·Y at the fixed point.
    pub loop_gain: f64,
    /// Which solver produced it.
    pub method: Method,
}

/// Solver that produced a fixed point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Normals from the frictionless reactions (the paper's one-pass procedure).
    OnePass,
    /// Plain substitution N ← g(z(N)).
    Substitution,
    /// Newton from the frictionless normals.
    Newton,
    /// Continuation in μ from the frictionless solution.
    Continuation,
}

impl Method {
    /// The spelling used in `timeseries.csv` and `summary.json`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Method::OnePass => "one-pass",
            Method::Substitution => "substitution",
            Method::Newton => "newton",
            Method::Continuation => "continuation",
        }
    }
}

/// Why no fixed point was returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Failure {
    /// The branch continued from μ = 0 folds at μ* = s*·μ_c < μ_c: no fixed point on it
    /// (jamming / self-locking).
    NoFixedPoint {
        /// Fold parameter s* ∈ (0, 1).
        s_star: f64,
        /// The joint with the largest component of the critical mode (index R1..S3).
        joint: usize,
        /// Loop gain at the last converged point.
        loop_gain: f64,
    },
    /// The solver stopped without converging and without evidence of a fold.
    NotFound {
        /// Iterations spent.
        iterations: usize,
        /// Relative residual at the end.
        residual: f64,
        /// The joint with the largest residual.
        joint: usize,
        /// Loop gain at the last iterate.
        loop_gain: f64,
    },
}

impl LinearResponse {
    /// `N => z0 + s·Y·N` (nine axpys over Y's contiguous columns). Kept out of line: inlined
    /// into the forward chord it cost ≈ 220 instructions more per evaluation (register
    /// pressure; callgrind, `examples/forward_profile step`).
    #[inline(never)]
    pub fn z(&self, n: &NormalVector, s: f64) -> NormalComponents {
        let mut z = self.z0;
        let zs = &mut z.data.0[0];
        for (col, &nc) in self.y.data.0.iter().zip(&n.data.0[0]) {
            let k = nc * s;
            for (zi, yi) in zs.iter_mut().zip(col) {
                *zi += yi * k;
            }
        }
        z
    }

    /// `N => F(N) = N − g(z(N))`.
    pub fn residual(&self, n: &NormalVector, s: f64) -> NormalVector {
        n - norms(&self.z(n, s))
    }

    /// Relative residual ‖F‖∞ / max(1, ‖N‖∞).
    pub fn relative_residual(&self, n: &NormalVector, s: f64) -> f64 {
        max_abs(&self.residual(n, s)) / max_abs(n).max(1.0)
    }

    /// `N => ∂g/∂N = s·G·Y` (9 × 9), with G's ≤ 3 non-zeros per row (joint j's own
    /// components) used alone: row j = s·Σ_k (z_k/|z_j|) Y_k over the group of joint j.
    pub fn map_jacobian(&self, n: &NormalVector, s: f64) -> SMatrix<f64, 9, 9> {
        self.map_jacobian_at(&self.z(n, s), s)
    }

    /// [`LinearResponse::map_jacobian`] from z = z(N; s) already computed (the chord's start:
    /// one z for the residual and the Jacobian). The same operations: bit-identical. Column c
    /// of the result from Y's contiguous column c: per leg the revolute pair and the prismatic
    /// and ball triples ([`group`]), each a dot product with its unit vector z_j/|z_j|.
    fn map_jacobian_at(&self, z: &NormalComponents, s: f64) -> SMatrix<f64, 9, 9> {
        let zs = &z.data.0[0];
        // q: each component of z over its joint's norm (z's layout, [`group`]); `live[j]` false
        // for a zero (or NaN) norm: that row is 0.
        let mut q = [0.0; 24];
        let mut live = [true; 9];
        for (j, l) in live.iter_mut().enumerate() {
            let (o, len) = group(j);
            let g = &zs[o..o + len];
            let nrm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            if nrm > 0.0 {
                for (qi, zi) in q[o..o + len].iter_mut().zip(g) {
                    *qi = zi / nrm;
                }
            } else {
                *l = false;
            }
        }
        // Column c: the 24 products q_i Y_ic (one vector pass), summed per group in the order
        // of the dot products (r[0] y[o] + r[1] y[o + 1], ...).
        let mut m = SMatrix::<f64, 9, 9>::zeros();
        for (mc, yc) in m.data.0.iter_mut().zip(&self.y.data.0) {
            let mut e = [0.0; 24];
            for ((ei, qi), yi) in e.iter_mut().zip(&q).zip(yc) {
                *ei = qi * yi;
            }
            for leg in 0..3 {
                let o = 8 * leg;
                mc[leg] = e[o] + e[o + 1];
                mc[3 + leg] = e[o + 2] + e[o + 3] + e[o + 4];
                mc[6 + leg] = e[o + 5] + e[o + 6] + e[o + 7];
            }
        }
        if s != 1.0 {
            m *= s;
        }
        for (j, _) in live.iter().enumerate().filter(|(_, &l)| !l) {
            for c in 0..9 {
                m[(j, c)] = 0.0;
            }
        }
        m
    }

    /// Spectral radius of ∂g/∂N at N.
    pub fn loop_gain(&self, n: &NormalVector, s: f64) -> f64 {
        spectral_radius(&self.map_jacobian(n, s))
    }

    /// The frictionless normals g(z0).
    pub fn start(&self) -> NormalVector {
        norms(&self.z0)
    }

    /// Plain substitution N ← g(z(N)) from the frictionless normals, at most `max_iter` steps.
    pub fn substitution(&self, max_iter: usize) -> Result<FixedPoint, Failure> {
        if !self.is_finite() {
            return Err(Self::non_finite());
        }
        let mut n = self.start();
        for k in 1..=max_iter {
            let next = norms(&self.z(&n, 1.0));
            let done = max_abs(&(next - n)) <= FP_TOL * max_abs(&next).max(1.0);
            n = next;
            if !n.iter().all(|v| v.is_finite()) {
                break;
            }
            if done {
                return Ok(FixedPoint {
                    normals: n,
                    iterations: k,
                    loop_gain: self.loop_gain(&n, 1.0),
                    method: Method::Substitution,
                });
            }
        }
        Err(self.not_found(&n, 1.0, max_iter))
    }

    /// True when z0, Y are finite (a NaN would make the eigenvalue and SVD routines spin).
    fn is_finite(&self) -> bool {
        self.z0.iter().chain(self.y.iter()).all(|v| v.is_finite())
    }

    /// The failure for non-finite input: nothing is iterated.
    fn non_finite() -> Failure {
        Failure::NotFound {
            iterations: 0,
            residual: f64::NAN,
            joint: 0,
            loop_gain: f64::NAN,
        }
    }

    fn not_found(&self, n: &NormalVector, s: f64, iterations: usize) -> Failure {
        if !n.iter().all(|v| v.is_finite()) {
            return Failure::NotFound {
                iterations,
                residual: f64::NAN,
                joint: 0,
                loop_gain: f64::NAN,
            };
        }
        let r = self.residual(n, s);
        Failure::NotFound {
            iterations,
            residual: self.relative_residual(n, s),
            joint: r.iamax(),
            loop_gain: self.loop_gain(n, s),
        }
    }

    /// Newton on F(N; s) = 0 from `n0`, with backtracking on ‖F‖. Returns the point and the
    /// number of steps, or `None` after the cap / a singular Jacobian / no descent.
    pub fn newton(&self, n0: &NormalVector, s: f64) -> Option<(NormalVector, usize)> {
        let mut n = *n0;
        let mut f = self.residual(&n, s);
        for k in 0..NEWTON_MAX_ITER {
            if max_abs(&f) <= FP_TOL * max_abs(&n).max(1.0) {
                return Some((n, k));
            }
            let j = SMatrix::<f64, 9, 9>::identity() - self.map_jacobian(&n, s);
            let step = solve9(&j, &f)?;
            let mut lambda = 1.0;
            let f0 = f.norm();
            loop {
                let cand = n - step * lambda;
                let fc = self.residual(&cand, s);
                if fc.norm() < (1.0 - 1e-4 * lambda) * f0
                    || max_abs(&fc) <= FP_TOL * max_abs(&cand).max(1.0)
                {
                    n = cand;
                    f = fc;
                    break;
                }
                lambda *= 0.5;
                if lambda < 1e-6 {
                    return None;
                }
            }
        }
        (max_abs(&f) <= FP_TOL * max_abs(&n).max(1.0)).then_some((n, NEWTON_MAX_ITER))
    }

    /// The chord iteration on F(N) = N − g(z(N)) = 0 from `n0` (s = 1): the Jacobian
    /// J₀ = I − M₀, M₀ = ∂g/∂N at `n0`, inverted once and reused for every step,
    /// N ← N − J₀⁻¹ F(N) — by its Neumann series I + M₀ + … + M₀⁴ when ‖M₀‖∞ ≤
    /// [`CHORD_NEUMANN_MAX`] (four 9 × 9 products per step by Horner's rule, no factorisation;
    /// the step then contracts the error by ‖M₀⁵‖ ≤ 1/32 more than the exact chord: on the
    /// regular preset ≈ 3e-4, and the chord takes the exact chord's two steps where I + M₀ + M₀²
    /// took three), else by the LU factors ([`Lu9`]). Near a fixed point that `n0` approximates (the previous evaluation's normals
    /// along a motion: docs/model.md §11.1) it converges linearly at a rate far below 1 (on the
    /// regular preset ‖M₀‖∞ ≈ 0.2). The same stopping test as [`LinearResponse::newton`]
    /// (‖F‖∞ ≤ [`FP_TOL`]·max(1, ‖N‖∞)); `None` (Newton decides) for a singular Jacobian, a
    /// step that does not halve ‖F‖₂, a non-finite iterate or after [`CHORD_MAX_ITER`] steps.
    /// Returns the point and the number of steps. Pure: the result depends on (z0, Y, n0)
    /// alone.
    pub fn chord(&self, n0: &NormalVector) -> Option<(NormalVector, usize)> {
        let mut n = n0.data.0[0];
        let z = self.z(n0, 1.0);
        let mut f = self.residual_at(&n, &z);
        if converged(&f, &n) {
            return Some((*n0, 0));
        }
        let m = self.map_jacobian_at(&z, 1.0);
        // ‖M₀‖∞: the row sums of |M₀| accumulated over its contiguous columns.
        let mut row_sums = [0.0_f64; 9];
        for col in &m.data.0 {
            for (r, v) in row_sums.iter_mut().zip(col) {
                *r += v.abs();
            }
        }
        let m_inf = row_sums.iter().fold(0.0_f64, |a, &b| a.max(b));
        let lu = if m_inf <= CHORD_NEUMANN_MAX {
            None
        } else {
            Some(Lu9::new(&(SMatrix::<f64, 9, 9>::identity() - m))?)
        };
        let norm = |v: &[f64; 9]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut f_norm = norm(&f);
        for k in 1..=CHORD_MAX_ITER {
            let step = match &lu {
                Some(lu) => lu.solve(&NormalVector::from(f)).data.0[0],
                None => neumann4(&m, &f),
            };
            for (ni, si) in n.iter_mut().zip(&step) {
                *ni -= si;
            }
            let nv = NormalVector::from(n);
            f = self.residual_at(&n, &self.z(&nv, 1.0));
            if converged(&f, &n) {
                return Some((nv, k));
            }
            let next = norm(&f);
            if !(next <= 0.5 * f_norm) {
                return None;
            }
            f_norm = next;
        }
        None
    }

    /// `(N, z = z(N)) => F = N − g(z)` as an array (the chord's residual).
    #[inline(always)]
    fn residual_at(&self, n: &[f64; 9], z: &NormalComponents) -> [f64; 9] {
        let g = norms(z).data.0[0];
        std::array::from_fn(|i| n[i] - g[i])
    }

    /// Natural-parameter continuation in s ∈ [0, 1] from the frictionless solution, with a
    /// tangent predictor and step halving. Reaches s = 1 or reports a fold.
    pub fn continuation(&self) -> Result<FixedPoint, Failure> {
        if !self.is_finite() {
            return Err(Self::non_finite());
        }
        let id = SMatrix::<f64, 9, 9>::identity();
        let mut s = 0.0;
        let mut n = self.start();
        let mut ds = 0.125;
        let mut iters = 0;
        let mut steps = 0;
        while s < 1.0 {
            steps += 1;
            if steps > 10_000 {
                return Err(self.not_found(&n, s, iters));
            }
            let s_new = (s + ds).min(1.0);
            // Tangent: (I − s G Y) dN/ds = G Y N
            let gy = norm_jacobian(&self.z(&n, s)) * self.y;
            let pred = (id - gy * s)
                .lu()
                .solve(&(gy * n))
                .map(|t| n + t * (s_new - s))
                .unwrap_or(n);
            match self.newton(&pred, s_new) {
                Some((m, k)) => {
                    iters += k;
                    n = m;
                    s = s_new;
                    ds = (ds * 1.5).min(0.25);
                }
                None => {
                    ds *= 0.5;
                    if ds < CONTINUATION_MIN_STEP {
                        let jac = id - self.map_jacobian(&n, s);
                        let Some(svd) = jac
                            .iter()
                            .all(|v| v.is_finite())
                            .then(|| jac.try_svd(false, true, f64::EPSILON, 10_000))
                            .flatten()
                        else {
                            return Err(self.not_found(&n, s, iters));
                        };
                        let (imin, smin) = svd
                            .singular_values
                            .iter()
                            .enumerate()
                            .fold((0, f64::MAX), |a, (i, &v)| if v < a.1 { (i, v) } else { a });
                        let gain = self.loop_gain(&n, s);
                        if smin < FOLD_SIGMA {
                            let vt = svd.v_t.expect("v_t computed");
                            let joint = vt.row(imin).transpose().iamax();
                            return Err(Failure::NoFixedPoint {
                                s_star: s,
                                joint,
                                loop_gain: gain,
                            });
                        }
                        return Err(self.not_found(&n, s, iters));
                    }
                }
            }
        }
        Ok(FixedPoint {
            normals: n,
            iterations: iters,
            loop_gain: self.loop_gain(&n, 1.0),
            method: Method::Continuation,
        })
    }

    /// The coupled solve (default): Newton from the frictionless normals; accepted directly
    /// when its loop gain is below 1 (a contraction: the branch from μ = 0). Otherwise the
    /// continuation decides, so that a point on another branch is never returned as the
    /// solution and a fold is reported as "no fixed point".
    pub fn solve(&self) -> Result<FixedPoint, Failure> {
        if !self.is_finite() {
            return Err(Self::non_finite());
        }
        if let Some((n, k)) = self.newton(&self.start(), 1.0) {
            let gain = self.loop_gain(&n, 1.0);
            if gain < 1.0 {
                return Ok(FixedPoint {
                    normals: n,
                    iterations: k,
                    loop_gain: gain,
                    method: Method::Newton,
                });
            }
        }
        self.continuation()
    }

    /// The paper's one-pass procedure: N from the frictionless reactions g(z0) (no iteration).
    pub fn one_pass(&self, frictionless: &NormalComponents) -> FixedPoint {
        let n = norms(frictionless);
        FixedPoint {
            normals: n,
            iterations: 0,
            loop_gain: self.loop_gain(&n, 1.0),
            method: Method::OnePass,
        }
    }
}

/// `(M, f) => (I + M + M² + M³ + M⁴) f` by Horner's rule, f + M(f + M(f + M(f + M f))) (the
/// chord's step, [`LinearResponse::chord`]), over M's contiguous columns.
fn neumann4(m: &SMatrix<f64, 9, 9>, f: &[f64; 9]) -> [f64; 9] {
    let mut v = *f;
    for _ in 0..4 {
        v = mul_add9(m, &v, *f);
    }
    v
}

/// `(F, N) => ‖F‖∞ ≤ FP_TOL·max(1, ‖N‖∞)`, the test of [`LinearResponse::newton`] on arrays
/// (any length: the nine normals here, a reduced set elsewhere); false when F has a NaN (a NaN
/// in N or g makes F NaN), as the NaN-propagating [`max_abs`] decides.
#[inline(always)]
pub(crate) fn converged<const K: usize>(f: &[f64; K], n: &[f64; K]) -> bool {
    let tol = FP_TOL * n.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
    f.iter().all(|v| v.abs() <= tol)
}

/// `(M (9 × 9), v, b) => b + M v` over M's contiguous columns (nalgebra's generic product
/// costs ≈ 2× the instructions here).
#[inline(always)]
pub(crate) fn mul_add9(m: &SMatrix<f64, 9, 9>, v: &[f64; 9], b: [f64; 9]) -> [f64; 9] {
    let mut y = b;
    for (col, &vc) in m.data.0.iter().zip(v) {
        for (yi, mi) in y.iter_mut().zip(col) {
            *yi += mi * vc;
        }
    }
    y
}

/// `(A, b) => A⁻¹ b` for a 9 × 9 system by Gaussian elimination with partial pivoting on
/// plain arrays (Newton's step; nalgebra's generic LU costs ≈ 3× more here). `None` for an
/// exactly zero pivot (a singular matrix), as `A.lu().solve(b)`. The factorisation and the
/// substitution of [`Lu9`] (the operations of row-wise elimination in the same order).
pub fn solve9(a: &SMatrix<f64, 9, 9>, b: &NormalVector) -> Option<NormalVector> {
    Some(Lu9::new(a)?.solve(b))
}

/// The LU factors of a 9 × 9 matrix with partial pivoting, kept for several right-hand sides
/// (the chord iteration of [`LinearResponse::chord`]): `A => (P, L, U)` with P A = L U; the
/// multipliers of L below the diagonal, U on and above it, row-major.
#[derive(Debug, Clone, Copy)]
pub struct Lu9 {
    m: [[f64; 9]; 9],
    /// The row exchanged with row k at elimination step k.
    swaps: [usize; 9],
}

impl Lu9 {
    /// `A => factors`, `None` for an exactly zero pivot (a singular matrix). Right-looking
    /// elimination on the columns (contiguous in the row index): each entry receives its
    /// updates in the order of the pivots, as in row-wise Gaussian elimination.
    pub fn new(a: &SMatrix<f64, 9, 9>) -> Option<Self> {
        // c[j][i] = A[i][j] (the column-major storage as it is).
        let mut c = [[0.0_f64; 9]; 9];
        for (col, src) in c.iter_mut().zip(a.as_slice().chunks_exact(9)) {
            col.copy_from_slice(src);
        }
        let mut swaps = [0usize; 9];
        for k in 0..9 {
            let mut p = k;
            let mut best = c[k][k].abs();
            for (i, v) in c[k].iter().enumerate().skip(k + 1) {
                if v.abs() > best {
                    best = v.abs();
                    p = i;
                }
            }
            if best == 0.0 {
                return None;
            }
            if p != k {
                for col in c.iter_mut() {
                    col.swap(k, p);
                }
            }
            swaps[k] = p;
            // The multipliers, kept in the eliminated entries of column k.
            let inv = 1.0 / c[k][k];
            for v in c[k][k + 1..].iter_mut() {
                *v *= inv;
            }
            let (done, rest) = c.split_at_mut(k + 1);
            let l = &done[k];
            for col in rest.iter_mut() {
                let ukj = col[k];
                for (v, li) in col[k + 1..].iter_mut().zip(&l[k + 1..]) {
                    *v -= li * ukj;
                }
            }
        }
        // Row-major for the substitutions.
        let mut m = [[0.0_f64; 9]; 9];
        for (j, col) in c.iter().enumerate() {
            for (row, &v) in m.iter_mut().zip(col) {
                row[j] = v;
            }
        }
        Some(Lu9 { m, swaps })
    }

    /// `b => A⁻¹ b` (the row exchanges in elimination order, forward substitution column by
    /// column, back substitution).
    pub fn solve(&self, b: &NormalVector) -> NormalVector {
        let m = &self.m;
        let mut y = [0.0_f64; 9];
        y.copy_from_slice(b.as_slice());
        // The multipliers moved with their rows at later exchanges: all exchanges first.
        for k in 0..9 {
            y.swap(k, self.swaps[k]);
        }
        for k in 0..9 {
            let yk = y[k];
            for i in k + 1..9 {
                let l = m[i][k];
                if l != 0.0 {
                    y[i] -= l * yk;
                }
            }
        }
        let mut x = NormalVector::zeros();
        for i in (0..9).rev() {
            let mut acc = y[i];
            for j in i + 1..9 {
                acc -= m[i][j] * x[j];
            }
            x[i] = acc / m[i][i];
        }
        x
    }
}

/// Spectral radius of a 9 × 9 real matrix (largest |eigenvalue|, complex ones included).
/// ∞ for a matrix with a non-finite entry or when the (bounded) Schur iteration does not
/// converge: nalgebra's unbounded eigenvalue iteration would not return on inf/NaN.
pub fn spectral_radius(m: &SMatrix<f64, 9, 9>) -> f64 {
    if !m.iter().all(|v| v.is_finite()) {
        return f64::INFINITY;
    }
    match nalgebra::linalg::Schur::try_new(*m, f64::EPSILON, 10_000) {
        Some(schur) => schur
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max),
        None => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic response with a known fixed point: z0 and Y random-ish, scaled by `gain`.
    fn synthetic(gain: f64) -> LinearResponse {
        let z0 =
            NormalComponents::from_fn(|i, _| 10.0 + ((i * 7) % 5) as f64 - 2.0 * (i % 3) as f64);
        let y = Response::from_fn(|i, j| gain * (((i * 3 + j * 5) % 7) as f64 - 3.0) / 30.0);
        LinearResponse { z0, y }
    }

    #[test]
    fn newton_and_substitution_agree_on_a_contraction() {
        let r = synthetic(0.5);
        let a = r.substitution(SUBSTITUTION_MAX_ITER).unwrap();
        let b = r.solve().unwrap();
        assert!(a.loop_gain < 1.0);
        assert!((a.normals - b.normals).amax() < 1e-9 * a.normals.amax());
        assert!(b.iterations < a.iterations);
        assert!(r.relative_residual(&b.normals, 1.0) <= FP_TOL);
    }

    #[test]
    fn non_finite_input_is_not_found_never_converged() {
        let mut r = synthetic(0.5);
        r.z0[3] = f64::NAN;
        assert!(
            r.newton(&r.start(), 1.0).is_none(),
            "a NaN residual must not pass the test"
        );
        assert!(matches!(
            r.solve(),
            Err(Failure::NotFound { iterations: 0, .. })
        ));
        assert!(r.substitution(10).is_err());
        assert!(r.continuation().is_err());
        assert!(max_abs(&NormalVector::from_element(f64::NAN)).is_nan());
    }

    #[test]
    fn loop_gain_matches_finite_difference_jacobian() {
        let r = synthetic(1.0);
        let n = r.start();
        let j = r.map_jacobian(&n, 1.0);
        let h = 1e-6;
        for c in 0..9 {
            let mut e = NormalVector::zeros();
            e[c] = h;
            let d = (norms(&r.z(&(n + e), 1.0)) - norms(&r.z(&(n - e), 1.0))) / (2.0 * h);
            assert!((d - j.column(c)).amax() < 1e-7);
        }
    }

    #[test]
    fn strong_coupling_folds_and_reports_mu_star() {
        // A scalar-like problem N = a + b N with b > 1 for part: a single joint coupling
        // z = a + c·N along one component: N = |a + c N| has the fixed point a/(1 − c) for c < 1
        // and, for the sign chosen, none for c ≥ 1 (fold at s* = 1/c).
        let mut z0 = NormalComponents::zeros();
        z0[0] = 10.0; // R1
        let mut y = Response::zeros();
        y[(0, 0)] = 2.0; // c = 2 at s = 1, so fixed point needs 1 − 2s > 0: fold at s* = 0.5
        let r = LinearResponse { z0, y };
        match r.solve() {
            Err(Failure::NoFixedPoint { s_star, joint, .. }) => {
                // N(s) = 10/(1 − 2s) blows up at s = 0.5; natural continuation stops close to it.
                assert!(s_star > 0.45 && s_star < 0.5, "{s_star}");
                assert_eq!(joint, 0);
            }
            other => panic!("expected a fold, got {other:?}"),
        }
    }

    #[test]
    fn solve9_equals_nalgebra_lu() {
        // A general matrix (pivoting needed: zero leading entry), a Newton matrix I − G·Y, and
        // a singular one.
        let mut a =
            SMatrix::<f64, 9, 9>::from_fn(|i, j| (((i * 5 + j * 7) % 11) as f64 - 5.0) / 3.0);
        a[(0, 0)] = 0.0;
        let b = NormalVector::from_fn(|i, _| i as f64 - 4.0);
        let r = synthetic(0.7);
        let n = r.start();
        let newton = SMatrix::<f64, 9, 9>::identity() - r.map_jacobian(&n, 1.0);
        for m in [a, newton] {
            let want = m.lu().solve(&b).unwrap();
            let got = solve9(&m, &b).unwrap();
            assert!(
                (got - want).amax() <= 1e-12 * want.amax(),
                "{got} vs {want}"
            );
            assert!((m * got - b).amax() <= 1e-12 * b.amax());
        }
        let mut sing = a;
        for j in 0..9 {
            sing[(8, j)] = 0.0;
        }
        assert!(solve9(&sing, &b).is_none());
    }

    #[test]
    fn sparse_map_jacobian_equals_the_dense_product() {
        // map_jacobian (G's non-zeros only) = s·G·Y with the full 9 × 24 G, to round-off.
        let r = synthetic(0.7);
        let n = r.solve().unwrap().normals;
        for s in [0.3, 1.0] {
            let dense = norm_jacobian(&r.z(&n, s)) * r.y * s;
            let sparse = r.map_jacobian(&n, s);
            assert!((dense - sparse).amax() <= 1e-15 * dense.amax());
        }
    }

    #[test]
    fn neumann_step_and_column_product_equal_nalgebra() {
        let r = synthetic(0.7);
        let m = r.map_jacobian(&r.start(), 1.0);
        let f = NormalVector::from_fn(|i, _| i as f64 - 3.5);
        let want = f + m * (f + m * (f + m * (f + m * f)));
        let got = NormalVector::from(neumann4(&m, &f.data.0[0]));
        assert!((got - want).amax() <= 1e-14 * want.amax());
        let b = [2.0; 9];
        let got = NormalVector::from(mul_add9(&m, &f.data.0[0], b));
        let want = NormalVector::from(b) + m * f;
        assert!((got - want).amax() <= 1e-14 * want.amax());
    }

    #[test]
    fn array_convergence_test_is_the_nan_propagating_one() {
        let reference = |f: &[f64; 9], n: &[f64; 9]| {
            max_abs(&NormalVector::from(*f)) <= FP_TOL * max_abs(&NormalVector::from(*n)).max(1.0)
        };
        let n = [300.0, 0.5, 120.0, 800.0, 0.0, 42.0, 7.0, 1e3, 2.0];
        for scale in [1e-13, 1e-12, 9.99e-10, 1.001e-9, 1e-6] {
            for small in [1.0, 1e-4] {
                let nn = n.map(|v| v * small);
                let f: [f64; 9] = std::array::from_fn(|i| scale * 1e3 * (i as f64 - 4.0) / 4.0);
                assert_eq!(converged(&f, &nn), reference(&f, &nn), "{scale} {small}");
            }
        }
        let mut f = [0.0; 9];
        assert!(converged(&f, &n));
        f[3] = f64::NAN;
        assert!(!converged(&f, &n) && !reference(&f, &n));
        let mut nn = n;
        nn[1] = f64::NAN;
        let fx: [f64; 9] = std::array::from_fn(|i| nn[i] - n[i]);
        assert!(!converged(&fx, &nn) && !reference(&fx, &nn));
    }

    #[test]
    fn a_zero_norm_gives_a_zero_jacobian_row() {
        // Joint P2 (z rows 10..13) and S3 (rows 21..24) with zero components: rows 4 and 8 of
        // ∂g/∂N are zero, the others the dense G·Y's.
        let mut r = synthetic(0.7);
        for i in (10..13).chain(21..24) {
            r.z0[i] = 0.0;
            for c in 0..9 {
                r.y[(i, c)] = 0.0;
            }
        }
        let n = NormalVector::from_element(0.0);
        let m = r.map_jacobian(&n, 1.0);
        let dense = norm_jacobian(&r.z(&n, 1.0)) * r.y;
        for c in 0..9 {
            assert_eq!(m[(4, c)], 0.0);
            assert_eq!(m[(8, c)], 0.0);
        }
        assert!((m - dense).amax() <= 1e-15 * dense.amax());
        assert!(m.row(0).amax() > 0.0);
    }

    #[test]
    fn chord_equals_newton_from_a_near_start_and_refuses_a_far_one() {
        let r = synthetic(0.7);
        let fp = r.solve().unwrap();
        let near = fp.normals * 1.01;
        let (a, ka) = r.chord(&near).unwrap();
        let (b, _) = r.newton(&near, 1.0).unwrap();
        assert!((a - b).amax() <= 1e-12 * b.amax(), "{a} vs {b}");
        assert!(r.relative_residual(&a, 1.0) <= FP_TOL && ka >= 1);
        // At the fixed point itself: no step.
        assert_eq!(r.chord(&a).map(|(_, k)| k), Some(0));
        // The fold problem: a start far from any fixed point does not contract.
        let mut z0 = NormalComponents::zeros();
        z0[0] = 10.0;
        let mut y = Response::zeros();
        y[(0, 0)] = 2.0;
        let fold = LinearResponse { z0, y };
        assert!(fold.chord(&NormalVector::from_element(1.0)).is_none());
    }

    #[test]
    fn lu9_solves_like_solve9_for_several_right_hand_sides() {
        let r = synthetic(0.7);
        let m = SMatrix::<f64, 9, 9>::identity() - r.map_jacobian(&r.start(), 1.0);
        let lu = Lu9::new(&m).unwrap();
        for k in 0..3 {
            let b = NormalVector::from_fn(|i, _| (i * (k + 2)) as f64 - 3.0);
            let x = lu.solve(&b);
            assert!((m * x - b).amax() <= 1e-12 * b.amax());
            assert_eq!(x, solve9(&m, &b).unwrap());
        }
    }

    #[test]
    fn chord_by_neumann_series_and_by_lu_reach_the_same_point() {
        // Weak coupling: ‖M‖∞ ≤ 1/2, the Neumann branch; strong: the LU branch.
        for gain in [0.1, 1.5] {
            let r = synthetic(gain);
            let fp = r.solve().unwrap();
            let m = r.map_jacobian(&fp.normals, 1.0);
            let m_inf = (0..9)
                .map(|i| (0..9).map(|j| m[(i, j)].abs()).sum::<f64>())
                .fold(0.0_f64, f64::max);
            assert_eq!(m_inf <= CHORD_NEUMANN_MAX, gain < 1.0, "{gain}: {m_inf}");
            let near = fp.normals * 1.02;
            let (a, k) = r.chord(&near).unwrap();
            let (b, _) = r.newton(&near, 1.0).unwrap();
            assert!((a - b).amax() <= 1e-12 * b.amax(), "{gain}: {a} vs {b}");
            assert!(r.relative_residual(&a, 1.0) <= FP_TOL && k >= 1);
        }
    }
}
