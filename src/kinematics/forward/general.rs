//! Forward kinematics of any 3-RPS (docs/model.md §10): ρ => every real assembly mode.
//!
//! # The problem
//! Leg n turns about the revolute axis a_n through R_n, so its ball centre lies on the circle
//! S_n(φ_n) = R_n + ρ_n (cos φ_n e1_n + sin φ_n e2_n), with e1_n = a_n × n_b / |a_n × n_b|
//! (n_b: the base plane's normal, [`LegData::base_normal`]) and e2_n = e1_n × a_n (so φ_n = π/2
//! points "up" in the leg plane). The platform fixes the three distances
//! F_ij(φ_i, φ_j) = |S_i − S_j|² − |s_i − s_j|² = 0, (ij) = (12), (23), (13).
//! Each F_ij = u_iᵀ M_ij u_j with u = (cos φ, sin φ, 1) and
//! M_ij = [[−2ρ_iρ_j E_i·E_j, 2ρ_i E_i·D], [−2ρ_j Dᵀ E_j, |D|² + ρ_i² + ρ_j² − d_ij²]],
//! D = R_i − R_j, E_n = [e1_n e2_n]. With t = tan(φ/2), (1 + t²) u = P (1, t, t²) and each
//! equation becomes a biquadratic: at most 2·2·2·2 = 16 complex solutions (the multihomogeneous
//! Bézout number of three (2,2)-forms on P¹ × P¹ × P¹).
//!
//! # Method (misses no real solution up to round-off)
//! 1. Hide φ_2. For a real φ_2, F_12 = 0 is a quadratic in t_1, F_13 = 0 a biquadratic in
//!    (t_1, t_3), F_23 = 0 a quadratic in t_3. The resultant in t_1 of the first two,
//!    r(t_3) = (α₂γ₀ − α₀γ₂)² − (α₂γ₁ − α₁γ₂)(α₁γ₀ − α₀γ₁) (quartic in t_3), and the 6 × 6
//!    Sylvester resultant of r and F_23 in t_3 give f(φ_2). These are the homogeneous resultants
//!    (formal degrees 2, 4 and 2), so f(φ_2) = 0 exactly when the system has a solution in
//!    (P¹)³ with that φ_2 (roots at t = ∞, i.e. φ = π, included). The coefficients of F_12 and
//!    F_23 are linear in (cos φ_2, sin φ_2), so f is a real trigonometric polynomial of degree 8
//!    in φ_2: 17 real coefficients, up to 16 roots per turn.
//! 2. f is sampled at [`SAMPLES`] equally spaced angles and its Fourier coefficients c_0 … c_8
//!    computed by a DFT (exact for a degree-8 polynomial; the coefficients 9 … [`SAMPLES`]/2 must
//!    vanish, which is checked: [`Elimination::alias`]).
//! 3. With ψ = φ_2 − φ₀, t = tan(ψ/2) and φ₀ + π the sample where |f| is largest,
//!    p(t) = (1 + t²)⁸ f = Σ_k d_k (1 + it)^{8+k} (1 − it)^{8−k} (d_k = c_k e^{ikφ₀}) is a real
//!    polynomial of degree exactly 16 with leading coefficient f(φ₀ + π) ≠ 0: no root at
//!    infinity. Its roots ([`isolated_roots`]): every root by Laguerre's method with deflation,
//!    certified complete by inclusion discs ([`super::laguerre`]); where the certificate fails
//!    (close or multiple roots) the real ones by Rolle isolation ([`super::roots`]); should that
//!    not run, the eigenvalues of the balanced companion matrix (Francis double-shift QR on the
//!    Hessenberg companion, [`HQR_ITER`] iterations per root at most; [`companion_roots`]).
//! 4. A root t is a candidate when the angle ψ = 2 atan t is real to [`NEAR_REAL`]
//!    (|ln |(1 + it)/(1 − it)|| ≤ [`NEAR_REAL`]; double roots of singular poses split into complex
//!    pairs of imaginary part ~√ε, far inside this; Rolle isolation reports them as critical
//!    points with the same test). For each candidate φ_2, F_12 and F_23 are
//!    A cos φ + B sin φ + C = 0 in φ_1 and φ_3, solved in closed form (two angles each, no
//!    tan-half infinity); the ≤ 4 combinations that nearly satisfy F_13 are polished by Newton
//!    on the three original equations in (φ_1, φ_2, φ_3).
//! 5. Each solution gives S_1, S_2, S_3; the pose is the unique proper rigid motion taking
//!    (s_1, s_2, s_3) to them ([`pose_from_points`]); it is kept when its residual
//!    ([`residual`]: leg lengths, leg planes, platform distances) is ≤ [`ACCEPT_TOL`], once
//!    (two solutions are the same when their ball centres agree to [`DEDUP_TOL`]·L).
//!
//! A certified root set holds every root of p (each disc exactly one); Rolle isolation and the
//! eigenvalue solve lose a real solution only by a real root displaced by round-off by more
//! than [`NEAR_REAL`] in imaginary angle, which would need a conditioning of ~1e20 for this
//! degree.
//! The random-restart tests in `tests/fk_general.rs` count against an independent method.
//!
//! If f vanishes identically (to [`DEGENERATE_TOL`] of its Hadamard bound) the elimination says
//! nothing (a continuum of complex solutions for this hidden leg); the other two legs are tried
//! as the hidden one before giving up with [`FkError::Degenerate`].

use super::super::pose::FullPose;
use super::super::rpy::rpy_from_rotation;
use super::super::{check_length, check_stroke};
use crate::error::{Error, Result};
use crate::model::Robot;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use std::sync::OnceLock;

/// Samples of f(φ_2) on one turn (≥ 17 for a degree-8 trigonometric polynomial; the extra ones
/// check the degree).
pub const SAMPLES: usize = 18;
/// A root is a candidate when its angle's imaginary part is at most this, rad.
pub const NEAR_REAL: f64 = 1e-2;
/// A combination (φ_1, φ_3) is polished when |F_13| ≤ this × the size of M_13's entries.
pub const COMBINE_TOL: f64 = 1e-4;
/// Newton polish: at most this many iterations.
pub const POLISH_ITER: usize = 40;
/// A polished solution is kept when its residual is at most this, m.
pub const ACCEPT_TOL: f64 = 1e-10;
/// Two solutions are one mode when their ball centres agree to this × L (L: [`LegData::scale`]).
pub const DEDUP_TOL: f64 = 1e-7;
/// f counts as identically zero when max |f| ≤ this × its Hadamard bound.
pub const DEGENERATE_TOL: f64 = 1e-11;

/// A 3-RPS as plain data, fixed frame (m): everything the forward kinematics needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegData {
    /// Revolute joint centres R_n, fixed frame, m.
    pub base: [Vector3<f64>; 3],
    /// Revolute axes a_n, fixed frame (any non-zero length; normalised here).
    pub axes: [Vector3<f64>; 3],
    /// Ball centres s_n in the platform frame, m.
    pub platform: [Vector3<f64>; 3],
}

/// Why the forward kinematics could not be posed or solved (not "no real mode": that is an empty
/// list).
#[derive(Debug, Clone, PartialEq)]
pub enum FkError {
    /// A leg length is not finite or not positive (type I: ρ_n ≤ 0), m.
    LegLength {
        /// Leg index 0..3.
        leg: usize,
        /// ρ_n, m.
        rho: f64,
    },
    /// The robot's data cannot define the problem: a zero or non-finite axis, non-finite joints,
    /// a degenerate platform triangle.
    Geometry(String),
    /// The elimination vanishes identically for every choice of hidden leg (infinitely many
    /// solutions, or a special geometry this method does not handle).
    Degenerate(String),
}

impl std::fmt::Display for FkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FkError::LegLength { leg, rho } => write!(
                f,
                "leg {}: leg length ρ = {rho:.6e} m is not positive and finite (type-I singular)",
                leg + 1
            ),
            FkError::Geometry(s) => write!(f, "{s}"),
            FkError::Degenerate(s) => write!(f, "{s}"),
        }
    }
}

/// Which side of the base plane O2 is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// (O2 − R̄)·n_b > 0 (R̄: centroid of the base joints).
    Above,
    /// (O2 − R̄)·n_b < 0.
    Below,
    /// |(O2 − R̄)·n_b| ≤ 1e-9·L.
    OnPlane,
}

/// The operation / assembly mode of a solution, as signs (docs/model.md §10).
///
/// Printed as `above/upright/u+u+u-/J+`: the side of the base plane of O2; `upright` when the
/// platform frame's z axis R ẑ points to the same side as n_b, else `inverted`;
/// per leg `u`/`d` when the ball centre is above/below the plane through R_n parallel to the
/// base (sin φ_n ≥ 0 / < 0) and `+`/`-` for the sign of cos φ_n (the leg leans along
/// e1_n = a_n × n_b or against it: this one depends on the sign of a_n); `J+`/`J-` the sign of
/// det ∂(F_12, F_23, F_13)/∂(φ_1, φ_2, φ_3), which changes only where two modes meet
/// (a singularity of the forward problem).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModeLabel {
    /// Side of the base plane of O2.
    pub side: Side,
    /// R ẑ·n_b ≥ 0: the platform frame's z axis on the side of n_b.
    pub upright: bool,
    /// Per leg: (sin φ_n ≥ 0, cos φ_n ≥ 0).
    pub legs: [(bool, bool); 3],
    /// Sign of det ∂F/∂φ: +1, −1, or 0 when it is exactly zero.
    pub jacobian_sign: i8,
}

impl std::fmt::Display for ModeLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let side = match self.side {
            Side::Above => "above",
            Side::Below => "below",
            Side::OnPlane => "on-plane",
        };
        let up = if self.upright { "upright" } else { "inverted" };
        write!(f, "{side}/{up}/")?;
        for (u, c) in self.legs {
            write!(
                f,
                "{}{}",
                if u { 'u' } else { 'd' },
                if c { '+' } else { '-' }
            )?;
        }
        let j = match self.jacobian_sign {
            1 => "+",
            -1 => "-",
            _ => "0",
        };
        write!(f, "/J{j}")
    }
}

/// One real assembly mode.
#[derive(Debug, Clone, PartialEq)]
pub struct AssemblyMode {
    /// The pose: O2 in the fixed frame (m) and (roll, pitch, yaw) with
    /// R = R_z(yaw)·R_y(pitch)·R_x(roll) (rad), from [`rpy_from_rotation`].
    pub pose: FullPose,
    /// Platform rotation, platform frame → fixed frame, as computed from the three ball centres
    /// (equal to `pose.rotation()` to round-off).
    pub rotation: Matrix3<f64>,
    /// Leg angles φ_n in their planes (rad, (−π, π]), from e1_n towards e2_n (module notes).
    pub leg_angles: [f64; 3],
    /// Ball centres S_n = O2 + R s_n, fixed frame, m.
    pub joints: [Vector3<f64>; 3],
    /// Largest violation of leg length, leg plane and platform distance at this pose, m.
    pub residual: f64,
    /// Operation / assembly mode.
    pub label: ModeLabel,
}

/// Diagnostics of the elimination of one call.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Elimination {
    /// The hidden leg (0..3) whose angle the univariate polynomial is in.
    pub hidden: usize,
    /// Largest |c_k|, k > 8, over the largest |c_k|, k ≤ 8: ≈ 1e-15 when f has degree 8.
    pub alias: f64,
    /// Candidate roots (near-real) passed to the back-substitution.
    pub candidates: usize,
}

/// Everything the solver precomputes from (legs, ρ): scaled units (lengths / L).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Circles {
    /// Length unit L, m.
    pub(crate) scale: f64,
    /// Centres R_n / L.
    pub(crate) centre: [Vector3<f64>; 3],
    /// In-plane unit vectors e1_n, e2_n.
    pub(crate) e1: [Vector3<f64>; 3],
    pub(crate) e2: [Vector3<f64>; 3],
    /// Radii ρ_n / L.
    pub(crate) rho: [f64; 3],
    /// Base normal n_b.
    pub(crate) normal: Vector3<f64>,
    /// M_ij for the pairs (0,1), (1,2), (0,2): F_k = u_iᵀ M_k u_j.
    pub(crate) m: [Matrix3<f64>; 3],
    /// Σ |entries| of each M_k ([`Circles::m_size`]).
    pub(crate) sizes: [f64; 3],
    /// The platform triangle's triad and centroid (platform frame, m; [`triad`]), for the
    /// poses of the modes.
    pub(crate) platform: Option<(Matrix3<f64>, Vector3<f64>)>,
}

/// The three pairs (i, j) of the distance equations, in the order of [`Circles::m`].
pub(crate) const PAIRS: [(usize, usize); 3] = [(0, 1), (1, 2), (0, 2)];

impl LegData {
    /// A length scale L (m): the largest of the base and platform joint spreads; 1 m if both are
    /// zero or not finite.
    pub fn scale(&self) -> f64 {
        let mut l = 0.0f64;
        for (i, j) in PAIRS {
            l = l
                .max((self.base[i] - self.base[j]).norm())
                .max((self.platform[i] - self.platform[j]).norm());
        }
        if l.is_finite() && l > 0.0 {
            l
        } else {
            1.0
        }
    }

    /// The base plane's unit normal n_b = (R_2 − R_1) × (R_3 − R_1) / |…|, turned so that
    /// n_b·ẑ ≥ 0; ẑ when the base joints are (nearly) collinear.
    pub fn base_normal(&self) -> Vector3<f64> {
        let n = (self.base[1] - self.base[0]).cross(&(self.base[2] - self.base[0]));
        let l = self.scale();
        if !(n.norm() > 1e-9 * l * l) {
            return Vector3::z();
        }
        let n = n.normalize();
        if n.z < 0.0 {
            -n
        } else {
            n
        }
    }

    /// Checks the data: finite joints, non-zero finite axes, a platform triangle with area.
    pub fn validate(&self) -> std::result::Result<(), FkError> {
        for n in 0..3 {
            if !self.base[n]
                .iter()
                .chain(self.platform[n].iter())
                .all(|v| v.is_finite())
            {
                return Err(FkError::Geometry(format!(
                    "leg {}: joint coordinates are not finite",
                    n + 1
                )));
            }
            let a = self.axes[n].norm();
            if !(a > 0.0) || !a.is_finite() {
                return Err(FkError::Geometry(format!(
                    "leg {}: revolute axis {:?} is zero or not finite",
                    n + 1,
                    self.axes[n].as_slice()
                )));
            }
        }
        let l = self.scale();
        let area = (self.platform[1] - self.platform[0])
            .cross(&(self.platform[2] - self.platform[0]))
            .norm();
        if !(area > 1e-9 * l * l) {
            return Err(FkError::Geometry(
                "the platform joints are collinear: the platform triangle has no area".into(),
            ));
        }
        Ok(())
    }

    /// (legs, ρ) => the circles in scaled units and the matrices M_ij (module notes).
    pub(crate) fn circles(&self, rho: &[f64; 3]) -> std::result::Result<Circles, FkError> {
        self.validate()?;
        for (n, &r) in rho.iter().enumerate() {
            if !(r > 0.0) || !r.is_finite() {
                return Err(FkError::LegLength { leg: n, rho: r });
            }
        }
        let l = self.scale();
        let normal = self.base_normal();
        let axis: [Vector3<f64>; 3] = std::array::from_fn(|n| self.axes[n].normalize());
        let e1: [Vector3<f64>; 3] = std::array::from_fn(|n| {
            let h = axis[n].cross(&normal);
            if h.norm() > 1e-6 {
                h.normalize()
            } else {
                // Axis along the base normal: any in-plane direction.
                let h = axis[n].cross(&Vector3::x());
                if h.norm() > 1e-6 {
                    h.normalize()
                } else {
                    axis[n].cross(&Vector3::y()).normalize()
                }
            }
        });
        let e2: [Vector3<f64>; 3] = std::array::from_fn(|n| e1[n].cross(&axis[n]));
        let centre = self.base.map(|b| b / l);
        let s = self.platform.map(|p| p / l);
        let rho = rho.map(|r| r / l);
        let m = PAIRS.map(|(i, j)| {
            let d = centre[i] - centre[j];
            let dij2 = (s[i] - s[j]).norm_squared();
            let ei = [e1[i], e2[i]];
            let ej = [e1[j], e2[j]];
            let mut m = Matrix3::zeros();
            for a in 0..2 {
                for b in 0..2 {
                    m[(a, b)] = -2.0 * rho[i] * rho[j] * ei[a].dot(&ej[b]);
                }
                m[(a, 2)] = 2.0 * rho[i] * ei[a].dot(&d);
                m[(2, a)] = -2.0 * rho[j] * d.dot(&ej[a]);
            }
            m[(2, 2)] = d.norm_squared() + rho[i] * rho[i] + rho[j] * rho[j] - dij2;
            m
        });
        Ok(Circles {
            scale: l,
            centre,
            e1,
            e2,
            rho,
            normal,
            m,
            sizes: m.map(|mk| mk.iter().map(|v| v.abs()).sum::<f64>()),
            platform: triad(&self.platform),
        })
    }
}

/// (cos φ_n, sin φ_n) of the three legs: how the back-substitution carries the leg angles
/// (module notes, steps 4–5), so that no trigonometric function is called until the reported
/// angles.
pub(crate) type Dirs = [(f64, f64); 3];

/// φ (rad) => (cos φ_n, sin φ_n).
fn dirs_of(phi: &[f64; 3]) -> Dirs {
    phi.map(|p| {
        let (s, c) = p.sin_cos();
        (c, s)
    })
}

/// (cos φ, sin φ) => u = (cos φ, sin φ, 1).
#[inline]
fn u_of((c, s): (f64, f64)) -> Vector3<f64> {
    Vector3::new(c, s, 1.0)
}

/// (cos φ, sin φ) turned by the angle 2 atan(d/2) = d − d³/12 + … (the rational rotation
/// ((1 − τ²), 2τ)/(1 + τ²), τ = d/2: unit length to round-off, no trigonometric call). A Newton
/// step d taken this way keeps its quadratic convergence.
#[inline]
fn turn((c, s): (f64, f64), d: f64) -> (f64, f64) {
    let tau = 0.5 * d;
    let k = 1.0 / (1.0 + tau * tau);
    let (ct, st) = ((1.0 - tau * tau) * k, 2.0 * tau * k);
    (c * ct - s * st, s * ct + c * st)
}

/// P with (1 + t²)(cos φ, sin φ, 1) = P (1, t, t²), t = tan(φ/2).
fn p_matrix() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, -1.0, 0.0, 2.0, 0.0, 1.0, 0.0, 1.0)
}

impl Circles {
    /// φ => S_n(φ_n) / L, the ball centres on their circles (scaled units).
    pub(crate) fn points(&self, phi: &[f64; 3]) -> [Vector3<f64>; 3] {
        self.points_of(&dirs_of(phi))
    }

    /// (cos φ_n, sin φ_n) => S_n / L (scaled units).
    fn points_of(&self, cs: &Dirs) -> [Vector3<f64>; 3] {
        std::array::from_fn(|n| {
            let (c, s) = cs[n];
            self.centre[n] + self.rho[n] * (c * self.e1[n] + s * self.e2[n])
        })
    }

    /// φ => (F_12, F_23, F_13) (scaled units, L²) and ∂F/∂φ.
    pub(crate) fn equations(&self, phi: &[f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        self.equations_of(&dirs_of(phi))
    }

    /// (cos φ_n, sin φ_n) => (F_12, F_23, F_13) (scaled units, L²) and ∂F/∂φ.
    fn equations_of(&self, cs: &Dirs) -> (Vector3<f64>, Matrix3<f64>) {
        let u = cs.map(u_of);
        let du = cs.map(|(c, s)| Vector3::new(-s, c, 0.0));
        let mut f = Vector3::zeros();
        let mut j = Matrix3::zeros();
        for (k, (a, b)) in PAIRS.into_iter().enumerate() {
            let mu = self.m[k] * u[b];
            f[k] = u[a].dot(&mu);
            j[(k, a)] = du[a].dot(&mu);
            j[(k, b)] = u[a].dot(&(self.m[k] * du[b]));
        }
        (f, j)
    }

    /// Size of the entries of M_k (for relative tests): Σ |M_k entries|, stored.
    fn m_size(&self, k: usize) -> f64 {
        self.sizes[k]
    }

    /// Damped Newton on F(φ) = 0 from φ₀ ([`Circles::polish_dirs`]). φ₀ => (φ in (−π, π],
    /// |F|∞).
    pub(crate) fn polish(&self, phi0: [f64; 3]) -> ([f64; 3], f64) {
        let (cs, best, _) = self.polish_dirs(dirs_of(&phi0));
        (angles_of(&cs), best)
    }

    /// Damped Newton on F(φ) = 0 from (cos φ₀, sin φ₀): steps capped at 0.5 rad, each taken as
    /// a rational rotation ([`turn`]), at most [`POLISH_ITER`] iterations; stops at
    /// |F|∞ ≤ 1e-15·size or when |F| stops decreasing. => ((cos φ, sin φ), |F|∞, ∂F/∂φ there).
    fn polish_dirs(&self, cs0: Dirs) -> (Dirs, f64, Matrix3<f64>) {
        let size = self.sizes.iter().fold(0.0, |a: f64, &b| a.max(b));
        let mut phi = cs0;
        let (mut f, mut j) = self.equations_of(&phi);
        let mut best = f.amax();
        for _ in 0..POLISH_ITER {
            if !(best > 1e-15 * size) {
                break;
            }
            let Some(mut d) = solve3(&j, &(-f)) else {
                break;
            };
            let big = d.amax();
            if !big.is_finite() {
                break;
            }
            if big > 0.5 {
                d *= 0.5 / big;
            }
            let trial = [turn(phi[0], d[0]), turn(phi[1], d[1]), turn(phi[2], d[2])];
            let (ft, jt) = self.equations_of(&trial);
            let rt = ft.amax();
            if !(rt < best) {
                // Round-off floor reached (or no progress): keep the best iterate.
                break;
            }
            phi = trial;
            f = ft;
            j = jt;
            best = rt;
        }
        (phi, best, j)
    }
}

/// The 3 × 3 system J d = b by Gaussian elimination with partial pivoting (the algorithm of
/// an LU solve, written out for this size) => d, or None for a zero pivot or a non-finite d.
fn solve3(j: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    let mut a: [[f64; 4]; 3] = std::array::from_fn(|r| [j[(r, 0)], j[(r, 1)], j[(r, 2)], b[r]]);
    for c in 0..3 {
        let mut p = c;
        for r in c + 1..3 {
            if a[r][c].abs() > a[p][c].abs() {
                p = r;
            }
        }
        if a[p][c] == 0.0 {
            return None;
        }
        a.swap(p, c);
        let pr = a[c];
        let inv = 1.0 / pr[c];
        for row in a.iter_mut().skip(c + 1) {
            let f = row[c] * inv;
            for k in c + 1..4 {
                row[k] -= f * pr[k];
            }
        }
    }
    let x2 = a[2][3] / a[2][2];
    let x1 = (a[1][3] - a[1][2] * x2) / a[1][1];
    let x0 = (a[0][3] - a[0][1] * x1 - a[0][2] * x2) / a[0][0];
    let d = Vector3::new(x0, x1, x2);
    d.iter().all(|v| v.is_finite()).then_some(d)
}

/// (cos φ_n, sin φ_n) => φ_n = atan2(sin, cos) (rad, [−π, π]).
fn angles_of(cs: &Dirs) -> [f64; 3] {
    cs.map(|(c, s)| s.atan2(c))
}

/// Product of two polynomials of degree 2 (coefficients in increasing powers) => degree 4.
#[inline]
fn mul22(a: &[f64; 3], b: &[f64; 3]) -> [f64; 5] {
    [
        a[0] * b[0],
        a[0] * b[1] + a[1] * b[0],
        a[0] * b[2] + a[1] * b[1] + a[2] * b[0],
        a[1] * b[2] + a[2] * b[1],
        a[2] * b[2],
    ]
}

/// Determinant of a 6 × 6 matrix by Gaussian elimination with partial pivoting (one
/// reciprocal per pivot; structural zeros skipped). m => det.
fn det6(mut m: [[f64; 6]; 6]) -> f64 {
    let mut det = 1.0;
    for c in 0..6 {
        let mut p = c;
        for r in c + 1..6 {
            if m[r][c].abs() > m[p][c].abs() {
                p = r;
            }
        }
        if m[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            m.swap(p, c);
            det = -det;
        }
        let piv = m[c][c];
        det *= piv;
        let inv = 1.0 / piv;
        let (top, rest) = m.split_at_mut(c + 1);
        let pivot_row = &top[c];
        for row in rest.iter_mut() {
            let f = row[c] * inv;
            if f != 0.0 {
                for k in c + 1..6 {
                    row[k] -= f * pivot_row[k];
                }
            }
        }
    }
    det
}

/// The elimination for one hidden leg: the three legs renamed so that the hidden one is "2".
struct Eliminator {
    /// M for (first, hidden): F = u_firstᵀ A u_hidden.
    a: Matrix3<f64>,
    /// M for (hidden, third): F = u_hiddenᵀ B u_third.
    b: Matrix3<f64>,
    /// Pᵀ M(first, third) P: F (1+t_1²)(1+t_3²) = Σ c\[k\]\[l\] t_1^k t_3^l.
    c13: Matrix3<f64>,
}

impl Eliminator {
    /// (circles, hidden leg h) => the three matrices with leg order (first, h, third).
    fn new(c: &Circles, h: usize) -> Self {
        // Order the other two legs; M for a pair (i, j) in PAIRS order, transposed when needed.
        let (first, third) = others(h);
        // M for a pair (i, j): the stored (min, max) matrix, transposed when i > j.
        let m_of = |i: usize, j: usize| -> Matrix3<f64> {
            let k = match (i.min(j), i.max(j)) {
                (0, 1) => 0,
                (1, 2) => 1,
                _ => 2,
            };
            if i < j {
                c.m[k]
            } else {
                c.m[k].transpose()
            }
        };
        let p = p_matrix();
        Eliminator {
            a: m_of(first, h),
            b: m_of(h, third),
            c13: p.transpose() * m_of(first, third) * p,
        }
    }

    /// (cos φ_h, sin φ_h) => (f(φ_h), Hadamard bound): the resultant of the module notes,
    /// step 1.
    fn f(&self, (co, si): (f64, f64)) -> (f64, f64) {
        let p = p_matrix();
        let u = Vector3::new(co, si, 1.0);
        // F_(first,h) = (1, t1, t1²)·α / (1 + t1²), α = Pᵀ A u.
        let al = p.transpose() * (self.a * u);
        // F_(h,third) = β·(1, t3, t3²) / (1 + t3²), β = Pᵀ Bᵀ u.
        let be = p.transpose() * (self.b.transpose() * u);
        // F_(first,third) as a quadratic in t1 with coefficients γ_k(t3) = Σ_l c13[k][l] t3^l.
        let g: [[f64; 3]; 3] =
            std::array::from_fn(|k| [self.c13[(k, 0)], self.c13[(k, 1)], self.c13[(k, 2)]]);
        let lin = |x: f64, gk: &[f64; 3], y: f64, gl: &[f64; 3]| -> [f64; 3] {
            [
                x * gk[0] - y * gl[0],
                x * gk[1] - y * gl[1],
                x * gk[2] - y * gl[2],
            ]
        };
        let xx = lin(al[2], &g[0], al[0], &g[2]);
        let yy = lin(al[2], &g[1], al[1], &g[2]);
        let zz = lin(al[1], &g[0], al[0], &g[1]);
        let x2 = mul22(&xx, &xx);
        let yz = mul22(&yy, &zz);
        let r: [f64; 5] = std::array::from_fn(|k| x2[k] - yz[k]);
        // Sylvester matrix of r (degree 4) and β (degree 2) in t3, highest powers first.
        let mut s = [[0.0; 6]; 6];
        for row in 0..2 {
            for k in 0..5 {
                s[row][row + k] = r[4 - k];
            }
        }
        for row in 0..4 {
            for k in 0..3 {
                s[2 + row][row + k] = be[2 - k];
            }
        }
        // The Hadamard bound (product of the row norms): two rows of r's coefficients, four
        // of β's.
        let r2: f64 = r.iter().map(|v| v * v).sum();
        let b2: f64 = be.iter().map(|v| v * v).sum();
        (det6(s), r2 * b2 * b2)
    }
}

/// (cos, sin) of 2πk/[`SAMPLES`], k = 0..SAMPLES.
fn twiddles() -> &'static [(f64, f64); SAMPLES] {
    static T: OnceLock<[(f64, f64); SAMPLES]> = OnceLock::new();
    T.get_or_init(|| {
        std::array::from_fn(|k| {
            let a = 2.0 * PI * k as f64 / SAMPLES as f64;
            (a.cos(), a.sin())
        })
    })
}

/// Real coefficients of (1 + it)^{8+k} (1 − it)^{8−k}, k = 0..8, as (re, im) of t^0..t^16.
fn basis() -> &'static [[(f64, f64); 17]; 9] {
    static B: OnceLock<[[(f64, f64); 17]; 9]> = OnceLock::new();
    B.get_or_init(|| {
        let mut out = [[(0.0, 0.0); 17]; 9];
        for (k, row) in out.iter_mut().enumerate() {
            // Multiply out (1 + it)^(8+k) (1 − it)^(8−k) in complex arithmetic.
            let mut poly = vec![(1.0f64, 0.0f64)];
            let mut mul = |sign: f64| {
                let mut next = vec![(0.0, 0.0); poly.len() + 1];
                for (j, &(re, im)) in poly.iter().enumerate() {
                    next[j].0 += re;
                    next[j].1 += im;
                    // (re + i im) · (sign · i) = −sign im + i sign re
                    next[j + 1].0 += -sign * im;
                    next[j + 1].1 += sign * re;
                }
                poly = next;
            };
            for _ in 0..(8 + k) {
                mul(1.0);
            }
            for _ in 0..(8 - k) {
                mul(-1.0);
            }
            for (j, c) in poly.into_iter().enumerate() {
                row[j] = c;
            }
        }
        out
    })
}

/// Parlett–Reinsch balancing of a square matrix in place (Numerical Recipes `balanc`): row i
/// divided and column i multiplied by a power of 2, so the eigenvalues are unchanged exactly.
fn balance<const N: usize>(a: &mut [[f64; N]; N]) {
    const RADIX: f64 = 2.0;
    for _ in 0..40 {
        let mut done = true;
        for i in 0..N {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..N {
                if j != i {
                    c += a[j][i].abs();
                    r += a[i][j].abs();
                }
            }
            if c == 0.0 || r == 0.0 || !(c + r).is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut g = r / RADIX;
            while c < g {
                f *= RADIX;
                c *= RADIX * RADIX;
            }
            g = r * RADIX;
            while c > g {
                f /= RADIX;
                c /= RADIX * RADIX;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                for j in 0..N {
                    a[i][j] /= f;
                    a[j][i] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
}

/// Iterations allowed per eigenvalue in [`hqr`] (an exceptional shift every 10; multiple
/// roots, as on the paper's constraint-singular robot, converge only linearly).
pub const HQR_ITER: usize = 200;

/// Eigenvalues of an upper Hessenberg matrix (destroyed) by the Francis double-shift QR
/// algorithm without the Schur vectors (Numerical Recipes `hqr`, after EISPACK): a =>
/// (re, im) of the N eigenvalues, or None when an eigenvalue needs more than [`HQR_ITER`]
/// iterations or a value is not finite.
fn hqr<const N: usize>(a: &mut [[f64; N]; N]) -> Option<[(f64, f64); N]> {
    let mut out = [(0.0, 0.0); N];
    let mut anorm = 0.0;
    for i in 0..N {
        for j in i.saturating_sub(1)..N {
            anorm += a[i][j].abs();
        }
    }
    if !anorm.is_finite() {
        return None;
    }
    let mut nn = N as isize - 1;
    let mut t = 0.0;
    let at = |i: isize| i as usize;
    while nn >= 0 {
        let mut its = 0;
        loop {
            // A single small subdiagonal element splits the matrix at l.
            let mut l = nn;
            while l >= 1 {
                let (i, j) = (at(l), at(l - 1));
                let mut s = a[j][j].abs() + a[i][i].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[i][j].abs() + s == s {
                    a[i][j] = 0.0;
                    break;
                }
                l -= 1;
            }
            let n = at(nn);
            let mut x = a[n][n];
            if l == nn {
                out[n] = (x + t, 0.0);
                nn -= 1;
                break;
            }
            let mut y = a[n - 1][n - 1];
            let mut w = a[n][n - 1] * a[n - 1][n];
            if l == nn - 1 {
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    let z = p + z.copysign(p);
                    let first = x + z;
                    let second = if z != 0.0 { x - w / z } else { first };
                    out[n - 1] = (first, 0.0);
                    out[n] = (second, 0.0);
                } else {
                    out[n - 1] = (x + p, -z);
                    out[n] = (x + p, z);
                }
                nn -= 2;
                break;
            }
            if its == HQR_ITER {
                return None;
            }
            if its > 0 && its % 10 == 0 {
                // Exceptional shift.
                t += x;
                for i in 0..=n {
                    a[i][i] -= x;
                }
                let s = a[n][n - 1].abs() + a[n - 1][n - 2].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Form the shift and look for two consecutive small subdiagonal elements.
            let l = at(l);
            let mut m = n - 2;
            let (mut p, mut q, mut r);
            loop {
                let z = a[m][m];
                let rr = x - z;
                let ss = y - z;
                p = (rr * ss - w) / a[m + 1][m] + a[m][m + 1];
                q = a[m + 1][m + 1] - z - rr - ss;
                r = a[m + 2][m + 1];
                let s = p.abs() + q.abs() + r.abs();
                if !(s > 0.0) || !s.is_finite() {
                    return None;
                }
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = a[m][m - 1].abs() * (q.abs() + r.abs());
                let v = p.abs() * (a[m - 1][m - 1].abs() + z.abs() + a[m + 1][m + 1].abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=n {
                a[i][i - 2] = 0.0;
                if i != m + 2 {
                    a[i][i - 3] = 0.0;
                }
            }
            // Double QR step on rows l..=n and columns m..=n.
            let mut xk = 0.0;
            for k in m..n {
                if k != m {
                    p = a[k][k - 1];
                    q = a[k + 1][k - 1];
                    r = if k != n - 1 { a[k + 2][k - 1] } else { 0.0 };
                    xk = p.abs() + q.abs() + r.abs();
                    if xk != 0.0 {
                        p /= xk;
                        q /= xk;
                        r /= xk;
                    }
                }
                let s = (p * p + q * q + r * r).sqrt().copysign(p);
                if s != 0.0 {
                    if k == m {
                        if l != m {
                            a[k][k - 1] = -a[k][k - 1];
                        }
                    } else {
                        a[k][k - 1] = -s * xk;
                    }
                    p += s;
                    let (x2, y2, z2) = (p / s, q / s, r / s);
                    q /= p;
                    r /= p;
                    for j in k..=n {
                        let mut pp = a[k][j] + q * a[k + 1][j];
                        if k != n - 1 {
                            pp += r * a[k + 2][j];
                            a[k + 2][j] -= pp * z2;
                        }
                        a[k + 1][j] -= pp * y2;
                        a[k][j] -= pp * x2;
                    }
                    let mmin = if n < k + 3 { n } else { k + 3 };
                    for i in l..=mmin {
                        let mut pp = x2 * a[i][k] + y2 * a[i][k + 1];
                        if k != n - 1 {
                            pp += z2 * a[i][k + 2];
                            a[i][k + 2] -= pp * r;
                        }
                        a[i][k + 1] -= pp * q;
                        a[i][k] -= pp;
                    }
                }
            }
        }
    }
    out.iter()
        .all(|z| z.0.is_finite() && z.1.is_finite())
        .then_some(out)
}

/// The degree-16 polynomial of the hidden leg h (module notes, steps 2–3): the resultant f
/// sampled at [`SAMPLES`] angles, its Fourier coefficients, and p(t) = (1 + t²)⁸ f(φ₀ + 2 atan t).
/// => (p in increasing powers of t, (cos φ₀, sin φ₀)); `diag.alias` is set. Errors: f ≡ 0 (degenerate
/// for this hidden leg), a non-finite f, or a vanishing leading coefficient.
fn hidden_polynomial(
    el: &Eliminator,
    diag: &mut Elimination,
) -> std::result::Result<([f64; 17], (f64, f64)), String> {
    let n = SAMPLES;
    let mut fs = [0.0; SAMPLES];
    let (mut fmax, mut hmax, mut kmax) = (0.0f64, 0.0f64, 0usize);
    for (k, fk) in fs.iter_mut().enumerate() {
        let (v, h) = el.f(twiddles()[k]);
        if !v.is_finite() {
            return Err("the resultant is not finite".into());
        }
        *fk = v;
        hmax = hmax.max(h);
        if v.abs() > fmax {
            fmax = v.abs();
            kmax = k;
        }
    }
    if !(fmax > DEGENERATE_TOL * hmax) {
        return Err(format!(
            "the resultant vanishes identically (max |f| = {fmax:.3e}, bound {hmax:.3e})"
        ));
    }
    // Fourier coefficients c_m = (1/N) Σ f_k e^{−imφ_k}, m = 0..N/2.
    let half = n / 2;
    let tw = twiddles();
    let mut c = [(0.0f64, 0.0f64); SAMPLES / 2 + 1];
    for (m, cm) in c.iter_mut().enumerate().take(half + 1) {
        let (mut re, mut im) = (0.0, 0.0);
        // The twiddle index m·k mod N, advanced by m each sample.
        let mut idx = 0;
        for &fk in fs.iter() {
            let (co, si) = tw[idx];
            re += fk * co;
            im -= fk * si;
            idx += m;
            if idx >= n {
                idx -= n;
            }
        }
        *cm = (re / n as f64, im / n as f64);
    }
    let norm = |z: (f64, f64)| z.0.hypot(z.1);
    let low = c[..=8].iter().map(|&z| norm(z)).fold(0.0, f64::max);
    let high = c[9..=half].iter().map(|&z| norm(z)).fold(0.0, f64::max);
    diag.alias = high / low;
    // Shift: φ₀ + π at the sample of largest |f|, so e^{imφ₀} = (−1)^m e^{2πi mk/N}.
    let b = basis();
    let mut p = [0.0f64; 17];
    for m in 0..=8 {
        let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
        let (co, s) = tw[(m * kmax) % n];
        let (co, s) = (sign * co, sign * s);
        let d = (c[m].0 * co - c[m].1 * s, c[m].0 * s + c[m].1 * co);
        let w = if m == 0 { 1.0 } else { 2.0 };
        for (j, pj) in p.iter_mut().enumerate() {
            let (br, bi) = b[m][j];
            *pj += w * (d.0 * br - d.1 * bi);
        }
    }
    let lead = p[16];
    if !(lead.abs() > 0.0) || !lead.is_finite() {
        return Err("the leading coefficient vanished".into());
    }
    Ok((p, (-tw[kmax].0, -tw[kmax].1)))
}

/// The imaginary part of the angle ψ = 2 atan t at t = x + iy: |ln|w||, w = (1 + it)/(1 − it)
/// = e^{iψ}; ∞ when it cannot be formed.
fn imaginary_angle(x: f64, y: f64) -> f64 {
    let num = ((1.0 - y).powi(2) + x * x).sqrt();
    let den = ((1.0 + y).powi(2) + x * x).sqrt();
    if !(num.is_finite() && den.is_finite()) || den == 0.0 {
        return f64::INFINITY;
    }
    (num / den).ln().abs()
}

/// Candidate roots t of p ([`super::roots::real_roots`]: certified Laguerre roots, else Rolle
/// isolation): the real roots, and the (real parts of, or critical points between) pairs of
/// complex roots within [`NEAR_REAL`] of the circle in angle (module notes, steps 3–4). p => the number of t values written to `out`; None
/// when the isolation cannot run (then [`companion_roots`] is used).
fn isolated_roots(p: &[f64; 17], out: &mut [f64; 16]) -> Option<usize> {
    super::roots::real_roots(p, |x, y| imaginary_angle(x, y) <= NEAR_REAL, out)
}

/// Candidate roots t of p from the eigenvalues of its balanced companion matrix ([`hqr`]): the
/// real parts of those within [`NEAR_REAL`] of the circle in angle (module notes, steps 3–4).
/// p => the number of t values written to `out`; Err when the QR does not converge.
fn companion_roots(p: &[f64; 17], out: &mut [f64; 16]) -> std::result::Result<usize, String> {
    let lead = p[16];
    let mut comp = [[0.0f64; 16]; 16];
    for j in 0..16 {
        comp[0][j] = -p[15 - j] / lead;
    }
    for i in 1..16 {
        comp[i][i - 1] = 1.0;
    }
    balance(&mut comp);
    let Some(eig) = hqr(&mut comp) else {
        return Err("the companion eigenvalue solve did not converge".into());
    };
    let mut k = 0;
    for &(x, y) in eig.iter() {
        if imaginary_angle(x, y) <= NEAR_REAL {
            out[k] = x;
            k += 1;
        }
    }
    Ok(k)
}

/// The candidate angles φ_h of the hidden leg h (module notes, steps 2–4): the polynomial
/// ([`hidden_polynomial`]), its candidate roots t ([`isolated_roots`]: certified Laguerre
/// roots or Rolle isolation) or, should that not run, the companion eigenvalues
/// ([`companion_roots`]), and φ_h = φ₀ + ψ,
/// ψ = 2 atan t, appended to `out` as (cos φ_h, sin φ_h) with
/// (cos ψ, sin ψ) = (1 − t², 2t)/(1 + t²). Errors: those of the two.
fn hidden_angles(
    el: &Eliminator,
    out: &mut Vec<(f64, f64)>,
    diag: &mut Elimination,
) -> std::result::Result<(), String> {
    let (p, (c0, s0)) = hidden_polynomial(el, diag)?;
    let mut t = [0.0; 16];
    let k = match isolated_roots(&p, &mut t) {
        Some(k) => k,
        None => companion_roots(&p, &mut t)?,
    };
    out.extend(t[..k].iter().map(|&x| {
        let w = 1.0 / (1.0 + x * x);
        let (cp, sp) = ((1.0 - x * x) * w, 2.0 * x * w);
        (c0 * cp - s0 * sp, s0 * cp + c0 * sp)
    }));
    diag.candidates = k;
    Ok(())
}

/// A cos φ + B sin φ + C = 0 => its real solutions as (cos φ, sin φ) (0, 1 or 2): with
/// (A, B) = r (cos β, sin β) and cos δ = −C/r, φ = β ± δ, formed without trigonometric calls.
/// |C| may exceed r = √(A² + B²) by a relative 1e-6 (a tangency: one solution).
fn trig_roots(v: &Vector3<f64>, out: &mut [(f64, f64); 2]) -> usize {
    let r = v[0].hypot(v[1]);
    let size = r + v[2].abs();
    if !(r > 1e-12 * size) {
        return 0;
    }
    let c = -v[2] / r;
    if c.abs() > 1.0 + 1e-6 {
        return 0;
    }
    let c = c.clamp(-1.0, 1.0);
    let s = (1.0 - c * c).sqrt();
    let (cb, sb) = (v[0] / r, v[1] / r);
    out[0] = (cb * c - sb * s, sb * c + cb * s);
    if s == 0.0 {
        return 1;
    }
    out[1] = (cb * c + sb * s, sb * c - cb * s);
    2
}

/// The orthonormal triad F = [e_x, e_y, e_z] of a triangle (e_x along p_2 − p_1, e_z along
/// (p_2 − p_1) × (p_3 − p_1)) and its centroid: p => (F, p̄), or None without area.
pub(crate) fn triad(p: &[Vector3<f64>; 3]) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    let ex = (p[1] - p[0]).try_normalize(0.0)?;
    let ez = (p[1] - p[0]).cross(&(p[2] - p[0])).try_normalize(0.0)?;
    let ey = ez.cross(&ex);
    Some((
        Matrix3::from_columns(&[ex, ey, ez]),
        (p[0] + p[1] + p[2]) / 3.0,
    ))
}

/// The unique proper rigid motion (O2, R) with O2 + R s_n ≈ S_n: R = F(S) F(s)ᵀ from the
/// orthonormal triads of the two triangles ([`triad`]), O2 = S̄ − R s̄ (centroids). Exact when
/// the two triangles are congruent. (s, S) => (O2, R), or None for a triangle without area.
pub fn pose_from_points(
    s: &[Vector3<f64>; 3],
    big: &[Vector3<f64>; 3],
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    pose_from_triad(&triad(s)?, big)
}

/// [`pose_from_points`] with the platform's triad and centroid (F(s), s̄) given.
fn pose_from_triad(
    (fs, cs): &(Matrix3<f64>, Vector3<f64>),
    big: &[Vector3<f64>; 3],
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    let (fb, cb) = triad(big)?;
    let r = fb * fs.transpose();
    let o = cb - r * cs;
    if !o.iter().chain(r.iter()).all(|v| v.is_finite()) {
        return None;
    }
    Some((o, r))
}

/// (legs, ρ, pose) => the largest of ||S_n − R_n| − ρ_n|, |(S_n − R_n)·a_n| and
/// ||S_i − S_j| − |s_i − s_j||, m, with S_n = O2 + R s_n (docs/model.md §10).
pub fn residual(legs: &LegData, rho: &[f64; 3], o: &Vector3<f64>, r: &Matrix3<f64>) -> f64 {
    let big: [Vector3<f64>; 3] = std::array::from_fn(|n| o + r * legs.platform[n]);
    let mut e = 0.0f64;
    for n in 0..3 {
        let d = big[n] - legs.base[n];
        let a = legs.axes[n].normalize();
        e = e.max((d.norm() - rho[n]).abs()).max(d.dot(&a).abs());
    }
    for (i, j) in PAIRS {
        let want = (legs.platform[i] - legs.platform[j]).norm();
        e = e.max(((big[i] - big[j]).norm() - want).abs());
    }
    if e.is_nan() {
        f64::INFINITY
    } else {
        e
    }
}

impl Circles {
    /// A solution φ => the assembly mode (pose, residual in m, label).
    pub(crate) fn mode(
        &self,
        legs: &LegData,
        rho: &[f64; 3],
        phi: [f64; 3],
    ) -> Option<AssemblyMode> {
        let cs = dirs_of(&phi);
        let (_, j) = self.equations_of(&cs);
        self.mode_of_dirs(legs, rho, &cs, phi, &j)
    }

    /// A solution as (cos φ_n, sin φ_n), its angles φ (reported as given) and ∂F/∂φ there =>
    /// the assembly mode (pose, residual in m, label).
    fn mode_of_dirs(
        &self,
        legs: &LegData,
        rho: &[f64; 3],
        cs: &Dirs,
        phi: [f64; 3],
        j: &Matrix3<f64>,
    ) -> Option<AssemblyMode> {
        let l = self.scale;
        let pts = self.points_of(cs).map(|p| p * l);
        let (o, r) = pose_from_triad(self.platform.as_ref()?, &pts)?;
        let res = residual(legs, rho, &o, &r);
        let rpy = rpy_from_rotation(&r);
        let det = j.determinant();
        let rbar = (legs.base[0] + legs.base[1] + legs.base[2]) / 3.0;
        let h = (o - rbar).dot(&self.normal);
        let side = if h.abs() <= 1e-9 * l {
            Side::OnPlane
        } else if h > 0.0 {
            Side::Above
        } else {
            Side::Below
        };
        let label = ModeLabel {
            side,
            upright: (r * Vector3::z()).dot(&self.normal) >= 0.0,
            legs: cs.map(|(c, s)| (s >= 0.0, c >= 0.0)),
            jacobian_sign: if det > 0.0 {
                1
            } else if det < 0.0 {
                -1
            } else {
                0
            },
        };
        Some(AssemblyMode {
            pose: FullPose {
                position: o,
                roll: rpy[0],
                pitch: rpy[1],
                yaw: rpy[2],
            },
            rotation: r,
            leg_angles: phi,
            joints: std::array::from_fn(|n| o + r * legs.platform[n]),
            residual: res,
            label,
        })
    }
}

/// (legs, ρ) => every real assembly mode, each once, sorted by (z, x, y) of O2, and the
/// elimination's diagnostics (module notes). An empty list means no real assembly exists.
///
/// Errors: a leg length ρ_n ≤ 0 or not finite ([`FkError::LegLength`]), bad geometry
/// ([`FkError::Geometry`]), or an elimination that vanishes identically for every hidden leg
/// ([`FkError::Degenerate`]). Never panics.
pub fn solve(
    legs: &LegData,
    rho: &[f64; 3],
) -> std::result::Result<(Vec<AssemblyMode>, Elimination), FkError> {
    let c = legs.circles(rho)?;
    let mut diag = Elimination::default();
    let mut cand = Vec::with_capacity(16);
    let mut why = Vec::new();
    let mut chosen = None;
    for h in [1, 0, 2] {
        cand.clear();
        let el = Eliminator::new(&c, h);
        match hidden_angles(&el, &mut cand, &mut diag) {
            Ok(()) => {
                chosen = Some((h, el));
                break;
            }
            Err(e) => why.push(format!("hidden leg {}: {e}", h + 1)),
        }
    }
    let Some((h, el)) = chosen else {
        return Err(FkError::Degenerate(format!(
            "forward kinematics: the elimination is degenerate for this robot and these leg \
             lengths ({})",
            why.join("; ")
        )));
    };
    diag.hidden = h;
    let (first, third) = others(h);
    // F_(first, third) is PAIRS[k13]; its size sets the combination test's scale.
    let k13 = PAIRS.iter().position(|&p| p == (first, third)).unwrap_or(2);
    let size13 = c.m_size(k13);
    let mut modes: Vec<AssemblyMode> = Vec::with_capacity(16);
    let tol = DEDUP_TOL * c.scale;
    let mut tries: Vec<(Dirs, f64)> = Vec::with_capacity(4);
    for &dh in &cand {
        let u = u_of(dh);
        // F(first, h) = u_firstᵀ (A u_h) and F(h, third) = (Bᵀ u_h)ᵀ u_third: A cos + B sin + C.
        let v1 = el.a * u;
        let v3 = el.b.transpose() * u;
        let mut r1 = [(0.0, 0.0); 2];
        let mut r3 = [(0.0, 0.0); 2];
        let n1 = trig_roots(&v1, &mut r1);
        let n3 = trig_roots(&v3, &mut r3);
        tries.clear();
        for &d1 in &r1[..n1] {
            for &d3 in &r3[..n3] {
                let mut cs = [(0.0, 0.0); 3];
                cs[first] = d1;
                cs[h] = dh;
                cs[third] = d3;
                // F(first, third) = u_firstᵀ M u_third.
                tries.push((cs, u_of(d1).dot(&(c.m[k13] * u_of(d3))).abs()));
            }
        }
        let best = tries.iter().map(|t| t.1).fold(f64::INFINITY, f64::min);
        for &(cs, g) in &tries {
            if !(g <= COMBINE_TOL * size13 || g == best) {
                continue;
            }
            let (cs, _, j) = c.polish_dirs(cs);
            // A duplicate of a mode already found (polished to round-off): skip it early.
            let pts = c.points_of(&cs).map(|p| p * c.scale);
            if modes
                .iter()
                .any(|o| (0..3).all(|n| (o.joints[n] - pts[n]).amax() <= tol))
            {
                continue;
            }
            let Some(m) = c.mode_of_dirs(legs, rho, &cs, angles_of(&cs), &j) else {
                continue;
            };
            if m.residual <= ACCEPT_TOL {
                modes.push(m);
            }
        }
    }
    sort_modes(&mut modes);
    Ok((modes, diag))
}

/// Modes => sorted by (z, x, y) of O2 (a stable insertion sort on a key copy, each mode moved
/// once by a cycle-following permutation; at most 16 modes, no allocation).
fn sort_modes(modes: &mut [AssemblyMode]) {
    let n = modes.len();
    if n > 16 {
        modes.sort_by(|a, b| key_cmp(&key_of(a), &key_of(b)));
        return;
    }
    // Keys (z, x, y, original index), insertion-sorted.
    let mut keys = [(0.0, 0.0, 0.0, 0usize); 16];
    for (i, m) in modes.iter().enumerate() {
        let (z, x, y) = key_of(m);
        keys[i] = (z, x, y, i);
        let mut j = i;
        while j > 0 && key_cmp(&(keys[j - 1].0, keys[j - 1].1, keys[j - 1].2), &(z, x, y)).is_gt() {
            keys.swap(j - 1, j);
            j -= 1;
        }
    }
    // Position k takes the mode from keys[k].3: follow each cycle of that permutation.
    let mut done = [false; 16];
    for start in 0..n {
        if done[start] {
            continue;
        }
        let mut k = start;
        loop {
            done[k] = true;
            let from = keys[k].3;
            if from == start {
                break;
            }
            modes.swap(k, from);
            k = from;
        }
    }
}

/// A mode => its sort key (z, x, y) of O2, m.
fn key_of(m: &AssemblyMode) -> (f64, f64, f64) {
    let p = &m.pose.position;
    (p.z, p.x, p.y)
}

/// Lexicographic total order of two keys.
fn key_cmp(a: &(f64, f64, f64), b: &(f64, f64, f64)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0)
        .then(a.1.total_cmp(&b.1))
        .then(a.2.total_cmp(&b.2))
}

/// The hidden leg h => the other two legs (first, third), in increasing order.
fn others(h: usize) -> (usize, usize) {
    match h {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

impl LegData {
    /// The robot's legs as plain data: R_n, a_n (`geometry.revolute_axes`), s_n.
    pub fn from_robot(robot: &Robot) -> Self {
        let g = &robot.geometry;
        LegData {
            base: g.base_joints,
            axes: g.revolute_axes,
            platform: g.platform_joints,
        }
    }
}

/// (robot, q) => ρ_n = q_n + L_n (m) after the shared checks: q finite and inside the stroke
/// ([`check_stroke`]), ρ_n > 0 and finite ([`check_length`], type I). Errors
/// ([`Error::Infeasible`]) name the leg.
pub fn leg_lengths_of(robot: &Robot, q: &Vector3<f64>) -> Result<[f64; 3]> {
    let g = &robot.geometry;
    let mut rho = [0.0; 3];
    for n in 0..3 {
        if !q[n].is_finite() {
            return Err(Error::Infeasible(format!(
                "forward kinematics: leg {}: drive input q = {} is not a finite number",
                n + 1,
                q[n]
            )));
        }
        check_stroke(n, q[n], g.stroke)
            .map_err(|e| Error::Infeasible(format!("forward kinematics: {e}")))?;
        rho[n] = q[n] + g.zero_lengths[n];
        check_length(n, rho[n], 0.0).map_err(|e| {
            Error::Infeasible(format!(
                "forward kinematics: {e} (ρ = q + L must be positive): unreachable"
            ))
        })?;
    }
    Ok(rho)
}

impl Circles {
    /// A pose (O2, R) => its assembly mode (leg angles from S_n = O2 + R s_n, label, residual),
    /// or None when it does not meet [`ACCEPT_TOL`].
    fn mode_of_pose(
        &self,
        legs: &LegData,
        rho: &[f64; 3],
        o: &Vector3<f64>,
        r: &Matrix3<f64>,
    ) -> Option<AssemblyMode> {
        let phi: [f64; 3] = std::array::from_fn(|n| {
            let d = o + r * legs.platform[n] - legs.base[n];
            d.dot(&self.e2[n]).atan2(d.dot(&self.e1[n]))
        });
        let m = self.mode(legs, rho, phi)?;
        (m.residual <= ACCEPT_TOL).then_some(m)
    }
}

/// The paper's family (every axis ŷ, legs in planes y = const): the modes with R ŷ = ŷ are
/// today's planar 3-RPR modes ([`super::assembly_modes`], exact and accurate also on the
/// paper's constraint-singular robot, where the elimination's roots are multiple and spread by
/// round-off); the others are the mirror assemblies: the planar modes of the platform mirrored
/// in its own x (s_n'' = G s_n, G = diag(−1, 1, 1)), S_n = O + R_y G s_n, taken by the proper
/// rotation R' = R_y G K (K = I − 2 n nᵀ: the reflection in the platform triangle's plane, which
/// fixes the s_n) and O2' = O + R_y G s_1 − R' s_1. They exist when the platform joints do not
/// project onto a line in the xz plane (otherwise the mirror is the same assembly).
fn parallel_family(robot: &Robot, q: &Vector3<f64>, rho: &[f64; 3]) -> Result<Vec<AssemblyMode>> {
    let legs = LegData::from_robot(robot);
    let c = legs
        .circles(rho)
        .map_err(|e| Error::Infeasible(format!("forward kinematics: {e}")))?;
    let tol = DEDUP_TOL * c.scale;
    let mut modes: Vec<AssemblyMode> = Vec::new();
    let mut push = |m: Option<AssemblyMode>| {
        if let Some(m) = m {
            if !modes
                .iter()
                .any(|o| (0..3).all(|n| (o.joints[n] - m.joints[n]).amax() <= tol))
            {
                modes.push(m);
            }
        }
    };
    let y0 = robot.geometry.platform_y();
    for p in super::assembly_modes(robot, q) {
        let o = Vector3::new(p.x, y0, p.z);
        push(c.mode_of_pose(&legs, rho, &o, &super::super::platform_rotation(p.theta)));
    }
    let s = legs.platform;
    if let Some(n) = (s[1] - s[0]).cross(&(s[2] - s[0])).try_normalize(0.0) {
        let g = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
        let k = Matrix3::identity() - 2.0 * n * n.transpose();
        let mut mirrored = robot.clone();
        for j in mirrored.geometry.platform_joints.iter_mut() {
            j.x = -j.x;
        }
        for p in super::assembly_modes(&mirrored, q) {
            let ry = super::super::platform_rotation(p.theta);
            let r = ry * g * k;
            let o = Vector3::new(p.x, y0, p.z) + ry * g * s[0] - r * s[0];
            push(c.mode_of_pose(&legs, rho, &o, &r));
        }
    }
    modes.sort_by(|a, b| {
        a.pose
            .position
            .z
            .total_cmp(&b.pose.position.z)
            .then(a.pose.position.x.total_cmp(&b.pose.position.x))
            .then(a.pose.position.y.total_cmp(&b.pose.position.y))
    });
    Ok(modes)
}

/// (robot, q) => every real assembly mode, each once, sorted by (z, x, y) of O2. For the
/// paper's family (every revolute axis ŷ) from today's planar solver and its mirror assemblies
/// ([`parallel_family`]); otherwise [`solve`] on [`LegData::from_robot`]. ρ from
/// [`leg_lengths_of`]. An empty list: no real assembly. Errors ([`Error::Infeasible`]): q
/// invalid or unreachable (names the leg), bad geometry, a degenerate elimination.
pub fn fk_all(robot: &Robot, q: &Vector3<f64>) -> Result<Vec<AssemblyMode>> {
    let rho = leg_lengths_of(robot, q)?;
    if robot.geometry.axes_are_y() {
        return parallel_family(robot, q, &rho);
    }
    let legs = LegData::from_robot(robot);
    solve(&legs, &rho)
        .map(|(m, _)| m)
        .map_err(|e| Error::Infeasible(format!("forward kinematics: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small general robot and a pose it reaches: (legs, ρ, φ of the pose).
    fn example() -> (LegData, [f64; 3]) {
        let legs = LegData {
            base: [
                Vector3::new(0.3, 0.0, 0.0),
                Vector3::new(-0.14, 0.27, 0.01),
                Vector3::new(-0.16, -0.25, -0.02),
            ],
            axes: [
                Vector3::new(0.1, 1.0, 0.2),
                Vector3::new(-0.9, -0.4, 0.1),
                Vector3::new(0.8, -0.5, -0.3),
            ],
            platform: [
                Vector3::new(0.12, 0.0, 0.0),
                Vector3::new(-0.05, 0.1, 0.01),
                Vector3::new(-0.07, -0.09, 0.0),
            ],
        };
        (legs, [0.45, 0.5, 0.48])
    }

    #[test]
    fn resultant_vanishes_at_every_solution_and_nowhere_else() {
        let (legs, rho) = example();
        let (modes, diag) = solve(&legs, &rho).unwrap();
        assert!(!modes.is_empty());
        let c = legs.circles(&rho).unwrap();
        let el = Eliminator::new(&c, diag.hidden);
        let scale = (0..SAMPLES)
            .map(|k| el.f(twiddles()[k]).0.abs())
            .fold(0.0, f64::max);
        for m in &modes {
            let (s, co) = m.leg_angles[diag.hidden].sin_cos();
            assert!(el.f((co, s)).0.abs() < 1e-11 * scale, "{}", m.label);
            // And the leg angles solve the three distance equations.
            let (f, _) = c.equations(&m.leg_angles);
            assert!(f.amax() < 1e-13);
        }
        // Degree 8: the DFT's high coefficients vanish.
        assert!(diag.alias < 1e-12, "{diag:?}");
    }

    #[test]
    fn det6_matches_nalgebra_and_balance_keeps_eigenvalues() {
        let mut m = [[0.0; 6]; 6];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = ((i * 7 + j * 3) % 5) as f64 - 1.7 + (i == j) as u8 as f64 * 2.0;
            }
        }
        let d = nalgebra::Matrix6::from_fn(|i, j| m[i][j]).determinant();
        let mine = det6(m);
        assert!((mine - d).abs() < 1e-12 * d.abs().max(1.0), "{mine} {d}");
        // Companion of (t − 1)(t − 2)…(t − 16) (coefficients up to ~1e13): balancing keeps the
        // roots.
        let mut poly = vec![1.0f64];
        for r in 1..=16 {
            let mut next = vec![0.0; poly.len() + 1];
            for (k, &a) in poly.iter().enumerate() {
                next[k + 1] += a;
                next[k] -= r as f64 * a;
            }
            poly = next;
        }
        let mut comp = [[0.0f64; 16]; 16];
        for j in 0..16 {
            comp[0][j] = -poly[15 - j];
        }
        for i in 1..16 {
            comp[i][i - 1] = 1.0;
        }
        balance(&mut comp);
        let mut ev: Vec<f64> = hqr(&mut comp).unwrap().iter().map(|z| z.0).collect();
        ev.sort_by(f64::total_cmp);
        for (k, e) in ev.iter().enumerate() {
            assert!((e - (k + 1) as f64).abs() < 1e-2, "{ev:?}");
        }
    }

    /// solve3 against nalgebra's LU on random and badly scaled 3 × 3 systems; None when
    /// singular.
    #[test]
    fn solve3_matches_nalgebra_lu() {
        let mut uniform = super::super::test_polys::test_rng(0x0bad_5eed_1234_5678);
        let mut rnd = || uniform() - 0.5;
        for case in 0..200 {
            let scale = 10f64.powi(case % 7 - 3);
            let j = Matrix3::from_fn(|r, c| rnd() * if r == c { scale } else { 1.0 });
            let b = Vector3::new(rnd(), rnd(), rnd());
            let want = j.lu().solve(&b).unwrap();
            let got = solve3(&j, &b).unwrap();
            assert!(
                (got - want).amax() <= 1e-9 * want.amax().max(1.0),
                "{got} {want}"
            );
            assert!((j * got - b).amax() <= 1e-12 * (j.amax() * got.amax() + b.amax()));
        }
        let s = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 0.0);
        assert!(solve3(&s, &Vector3::x()).is_none());
    }

    /// hqr against nalgebra's Schur form on random upper Hessenberg matrices (complex pairs
    /// included): the same eigenvalues.
    #[test]
    fn hqr_matches_nalgebra() {
        let mut uniform = super::super::test_polys::test_rng(0x1234_5678_9abc_def1);
        let mut rnd = || uniform() - 0.5;
        for _ in 0..50 {
            let mut a = [[0.0f64; 8]; 8];
            for i in 0..8usize {
                for j in i.saturating_sub(1)..8 {
                    a[i][j] = rnd();
                }
            }
            let m = nalgebra::SMatrix::<f64, 8, 8>::from_fn(|i, j| a[i][j]);
            let want = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 10_000)
                .unwrap()
                .complex_eigenvalues();
            let got = hqr(&mut a).unwrap();
            for w in want.iter() {
                let d = got
                    .iter()
                    .map(|g| (g.0 - w.re).hypot(g.1 - w.im))
                    .fold(f64::INFINITY, f64::min);
                assert!(d < 1e-9, "{w} not in {got:?}");
            }
        }
    }

    /// The root finding ([`isolated_roots`]: certified Laguerre roots, else Rolle isolation)
    /// and Rolle isolation alone against the companion eigenvalues on the hidden-leg
    /// polynomials of random general robots (every hidden leg) and of the tangent layout along
    /// a path through 12 and 16 real modes (at least 95 % of them certified): every clearly real eigenvalue (|Im ψ| ≤ 1e-9) is among the
    /// isolated roots to 1e-7 rad, every near-real one (|Im ψ| ≤ [`NEAR_REAL`]) has an isolated
    /// candidate within 1e-7 rad + 2 |Im ψ|, and every isolated candidate is near an
    /// eigenvalue the same way: nothing missed, nothing invented.
    #[test]
    fn isolated_roots_match_companion_eigenvalues() {
        let mut uniform = super::super::test_polys::test_rng(0x2545_f491_4f6c_dd1d);
        let mut rnd = || uniform() - 0.5;
        let mut cases = Vec::new();
        let ang = |k: usize| 2.0 * PI * k as f64 / 3.0;
        let tangent = LegData {
            base: std::array::from_fn(|k| {
                Vector3::new(0.3 * ang(k).cos(), 0.3 * ang(k).sin(), 0.0)
            }),
            axes: std::array::from_fn(|k| Vector3::new(-ang(k).sin(), ang(k).cos(), 0.0)),
            platform: std::array::from_fn(|k| {
                Vector3::new(0.12 * ang(k).cos(), 0.12 * ang(k).sin(), 0.0)
            }),
        };
        for i in 0..40 {
            let t = i as f64 / 40.0;
            let rho = [
                0.45 + 0.04 * (2.0 * PI * t).sin(),
                0.47 + 0.03 * (2.0 * PI * t).cos() - 0.03,
                0.50 - 0.05 * (PI * t).sin(),
            ];
            cases.push((tangent, rho));
        }
        for _ in 0..150 {
            let v = |r: &mut dyn FnMut() -> f64, s: f64| Vector3::new(r() * s, r() * s, r() * s);
            let base = std::array::from_fn(|k| {
                Vector3::new(0.3 * ang(k).cos(), 0.3 * ang(k).sin(), 0.0) + v(&mut rnd, 0.15)
            });
            let platform = std::array::from_fn(|k| {
                Vector3::new(0.12 * ang(k).cos(), 0.12 * ang(k).sin(), 0.0) + v(&mut rnd, 0.06)
            });
            let axes = std::array::from_fn(|_| v(&mut rnd, 1.0));
            let rho = std::array::from_fn(|_| 0.45 + 0.3 * rnd());
            cases.push((
                LegData {
                    base,
                    axes,
                    platform,
                },
                rho,
            ));
        }
        let psi = |t: f64| 2.0 * t.atan();
        let gap = |a: f64, b: f64| (a - b).sin().atan2((a - b).cos()).abs();
        let (mut compared, mut certified) = (0, 0);
        for (legs, rho) in &cases {
            let Ok(c) = legs.circles(rho) else { continue };
            for h in 0..3 {
                let mut diag = Elimination::default();
                let Ok((p, _)) = hidden_polynomial(&Eliminator::new(&c, h), &mut diag) else {
                    continue;
                };
                let mut comp = [[0.0f64; 16]; 16];
                for j in 0..16 {
                    comp[0][j] = -p[15 - j] / p[16];
                }
                for i in 1..16 {
                    comp[i][i - 1] = 1.0;
                }
                balance(&mut comp);
                let eig = hqr(&mut comp).unwrap();
                certified += super::super::laguerre::certified_roots(&p).is_some() as usize;
                // The dispatch (certified Laguerre roots, else Rolle) and Rolle alone.
                let near = |x, y| imaginary_angle(x, y) <= NEAR_REAL;
                let mut both = [[0.0; 16]; 2];
                let k = [
                    isolated_roots(&p, &mut both[0]).unwrap(),
                    super::super::roots::rolle_roots(&p, near, &mut both[1]).unwrap(),
                ];
                for (buf, k) in both.iter().zip(k) {
                    let iso = &buf[..k];
                    for &(x, y) in &eig {
                        let im = imaginary_angle(x, y);
                        if im > NEAR_REAL {
                            continue;
                        }
                        let d = iso.iter().map(|&t| gap(psi(t), psi(x))).fold(9.0, f64::min);
                        let tol = if im <= 1e-9 { 1e-7 } else { 1e-7 + 2.0 * im };
                        assert!(
                            d <= tol,
                            "eigenvalue {x} + {y}i (Im ψ {im:e}): {d:e} from {iso:?}"
                        );
                    }
                    for &t in iso {
                        let d = eig
                            .iter()
                            .map(|&(x, y)| gap(psi(t), psi(x)) - 2.0 * imaginary_angle(x, y))
                            .fold(9.0, f64::min);
                        assert!(d <= 1e-7, "isolated {t}: {d:e} from {eig:?}");
                    }
                }
                compared += 1;
            }
        }
        assert!(compared > 500, "{compared}");
        // The fast path is the one taken: the certificate holds on nearly every polynomial.
        assert!(
            certified * 20 >= compared * 19,
            "{certified} of {compared} certified"
        );
    }

    #[test]
    fn label_and_pose_from_points() {
        let (legs, rho) = example();
        let (modes, _) = solve(&legs, &rho).unwrap();
        for m in &modes {
            let (o, r) = pose_from_points(&legs.platform, &m.joints).unwrap();
            assert!((o - m.pose.position).amax() < 1e-14);
            assert!((r - m.rotation).amax() < 1e-14);
            assert!(residual(&legs, &rho, &o, &r) <= ACCEPT_TOL);
            let text = m.label.to_string();
            let above = m.pose.position.z > 0.0;
            assert!(
                text.starts_with(if above { "above/" } else { "below/" }),
                "{text}"
            );
        }
        // A triangle without area has no pose.
        let flat = [Vector3::zeros(), Vector3::x(), 2.0 * Vector3::x()];
        assert!(pose_from_points(&flat, &flat).is_none());
    }
}
