//! The types and small numerical kernels both structured real-time paths share
//! ([`super::planar`], [`super::solver`], [`super::general`]): options, output, status and
//! errors of a sample, an explicit 3 × 3 inverse with its condition number, an N × N LU with
//! partial pivoting, and the 6-vector norms and loop-gain bound of the friction fixed point.
//! Data flow: nothing here holds a robot; `(matrix or vector) => factors, norms, bounds`.

use crate::dynamics::newton_euler::{Normals, Reactions};
use crate::friction::coupled::{Failure, Method};
use crate::friction::FrictionLoads;
use crate::kinematics::parasitic::ParasiticError;
use crate::kinematics::ReachError;
use nalgebra::{Matrix3, Vector3};
use std::fmt;

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// 6 × 6 matrices of the reduced fixed point (row-major arrays).
pub(super) type M6 = [[f64; 6]; 6];

/// Largest admissible 1-norm condition number κ₁ = ‖B‖₁‖B⁻¹‖₁ of each non-dimensionalised
/// platform block (moment rows divided by L_c). Above it the in-plane block is reported as a
/// type-II (parallel) singularity and the out-of-plane block as a constraint singularity
/// (docs/model.md §4). The dense path's rank threshold 1e-9 corresponds to κ₂ ≈ 1e9 of the whole
/// 42 × 42 system; 1e8 on the 3 × 3 blocks (κ₁ ≤ 3 κ₂) refuses at least as early.
pub const BLOCK_COND_MAX: f64 = 1e8;

/// Smallest admissible |w_n·a_n| / ρ_n (the leg's axis lever, dimensionless: 1 for a leg ⟂ ŷ).
/// Below it the leg is along its revolute axis and the axis balance cannot fix F_S.
pub const MIN_AXIS_LEVER: f64 = 1e-9;

/// Smallest admissible leg length as a fraction of L_c (type-I singularity below it), the same
/// as the dense path's [`crate::dynamics::solve::MIN_LEG_LENGTH_REL`].
pub const MIN_LEG_LENGTH_REL: f64 = crate::dynamics::solve::MIN_LEG_LENGTH_REL;

/// What the per-sample call computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Solve the friction problem (the robot's configured coupling). When false only τ_ideal
    /// (and the ideal reactions) are computed; `tau` is set equal to `tau_ideal`.
    pub friction: bool,
    /// Fill [`Output::reactions_ideal`] and [`Output::reactions`] (all 42 unknowns).
    pub reactions: bool,
}

impl Default for Options {
    /// Friction on, reactions off.
    fn default() -> Self {
        Options {
            friction: true,
            reactions: false,
        }
    }
}

/// How the friction result of a sample was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Status {
    /// Friction not requested ([`Options::friction`] false): `tau` = `tau_ideal`.
    #[default]
    Frictionless,
    /// The paper's one-pass procedure (normals from the frictionless reactions).
    OnePass,
    /// Fast path (on the general path substitution steps while they contract fast, then the
    /// chord iteration; full Newton if the chord stalls), accepted by the induced-norm bound on
    /// the loop gain.
    Newton,
    /// Fast path as [`Status::Newton`], accepted by the exact spectral radius (bound ≥ 1,
    /// radius < 1).
    NewtonSpectral,
    /// The reference [`LinearResponse::solve`](crate::friction::coupled::LinearResponse::solve) decided (continuation from μ = 0).
    Reference(Method),
}

/// One sample's result (all SI; fixed size, no heap).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Output {
    /// Frictionless drive forces τ_ideal, N (paper eq. 21).
    pub tau_ideal: V3,
    /// Drive forces with friction under the configured coupling, N (paper eq. 28).
    pub tau: V3,
    /// The normals used by the friction law, N (zero when friction is off).
    pub normals: Normals,
    /// The friction loads applied (zero when friction is off).
    pub loads: FrictionLoads,
    /// Fixed-point steps (substitution and chord steps; Newton steps if the chord stalled; the
    /// reference's iterations when it decided); 0 for one-pass.
    pub iterations: usize,
    /// How the friction result was obtained.
    pub status: Status,
    /// An upper bound on the loop gain at the returned normals (an induced norm of ∂g/∂N, or the
    /// spectral radius itself when the bound was not below 1); 0 when friction is off.
    pub loop_gain_bound: f64,
    /// Frictionless reactions (only with [`Options::reactions`]).
    pub reactions_ideal: Reactions,
    /// Reactions with friction (only with [`Options::reactions`] and [`Options::friction`]).
    pub reactions: Reactions,
    /// The full platform pose p = (x, y, z, roll, pitch, yaw) of the sample, m and rad
    /// (docs/model.md §10): the solved parasitic coordinates of a general robot, or the paper
    /// family's (x, O2_y, z, 0, π/2 − θ, 0). Continue a general robot's next sample from its
    /// parasitic entries ([`crate::realtime::Solver::solve_from`]).
    pub pose: [f64; 6],
}

impl Output {
    /// `τ_ideal => self` without friction: τ = τ_ideal, zero normals and loads, status
    /// [`Status::Frictionless`]; the reactions are left to the caller (they need its sample).
    pub(super) fn set_frictionless(&mut self, tau_ideal: V3) {
        self.tau_ideal = tau_ideal;
        self.tau = tau_ideal;
        self.normals = Normals::default();
        self.loads = FrictionLoads::zero();
        self.iterations = 0;
        self.status = Status::Frictionless;
        self.loop_gain_bound = 0.0;
    }
}

/// Why a sample has no drive forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RtError {
    /// A component of X, Ẋ or Ẍ is not finite, or the result was not finite.
    NonFinite,
    /// Unreachable: a leg at zero length or outside its stroke (type I).
    Reach(ReachError),
    /// A leg along its revolute axis (|w·a|/ρ below [`MIN_AXIS_LEVER`]).
    LegAlongAxis {
        /// Leg index 0..3.
        leg: usize,
    },
    /// The in-plane block (F_x, F_z, M_y in α) is singular: parallel (type-II) singularity.
    TypeII {
        /// κ₁ of the non-dimensionalised block (∞ if exactly singular).
        cond: f64,
    },
    /// The out-of-plane block (F_y, M_x, M_z in γ) is singular: constraint singularity.
    Constraint {
        /// κ₁ of the non-dimensionalised block (∞ if exactly singular).
        cond: f64,
    },
    /// The coupled friction problem has no solution (jamming) or none was found; the same
    /// failure the reference reports for this z0, Y.
    Friction(Failure),
    /// General geometry: the task coordinates do not fix the pose (singular parametrisation)
    /// or the parasitic solve failed (docs/model.md §10).
    Parametrisation(ParasiticError),
}

impl fmt::Display for RtError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RtError::NonFinite => write!(f, "non-finite state or result"),
            RtError::Reach(e) => write!(f, "{e}"),
            RtError::LegAlongAxis { leg } => {
                write!(f, "leg {}: along its revolute axis", leg + 1)
            }
            RtError::TypeII { cond } => write!(
                f,
                "type-II (parallel) singularity: in-plane block condition κ₁ = {cond:.3e} > {BLOCK_COND_MAX:.0e} (docs/model.md §4a)"
            ),
            RtError::Constraint { cond } => write!(
                f,
                "constraint singularity: out-of-plane block condition κ₁ = {cond:.3e} > {BLOCK_COND_MAX:.0e} (docs/model.md §4b)"
            ),
            RtError::Friction(Failure::NoFixedPoint {
                s_star,
                joint,
                loop_gain,
            }) => write!(
                f,
                "friction jamming: no fixed point, the branch from μ = 0 folds at μ/μ_c = {s_star:.4} \
                 (joint {}, loop gain {loop_gain:.3})",
                crate::dynamics::newton_euler::joint_name(*joint)
            ),
            RtError::Parametrisation(e) => write!(f, "{e}"),
            RtError::Friction(Failure::NotFound {
                iterations,
                residual,
                joint,
                loop_gain,
            }) => write!(
                f,
                "friction fixed point not found after {iterations} iterations (residual {residual:.2e}, \
                 joint {}, loop gain {loop_gain:.3})",
                crate::dynamics::newton_euler::joint_name(*joint)
            ),
        }
    }
}

impl std::error::Error for RtError {}

impl RtError {
    /// The short tag of this failure, spelled as the `status` column of `timeseries.csv`
    /// ([`crate::simulate::Status::tag`]): `non_finite` (a non-finite state or result; the CSV
    /// never has it), `leg_length`, `stroke`, `singular` (leg along its axis, type II,
    /// constraint), `no_fixed_point` (jamming), `not_found`, `parametrisation` (general geometry).
    pub fn tag(&self) -> &'static str {
        match self {
            RtError::NonFinite => "non_finite",
            RtError::Reach(ReachError::LegLength { .. }) => "leg_length",
            RtError::Reach(ReachError::Stroke { .. }) => "stroke",
            RtError::LegAlongAxis { .. } | RtError::TypeII { .. } | RtError::Constraint { .. } => {
                "singular"
            }
            RtError::Friction(Failure::NoFixedPoint { .. }) => "no_fixed_point",
            RtError::Friction(Failure::NotFound { .. }) => "not_found",
            RtError::Parametrisation(_) => "parametrisation",
        }
    }
}

impl From<RtError> for crate::Error {
    /// Every real-time failure is an infeasible request (exit 4).
    fn from(e: RtError) -> Self {
        crate::Error::Infeasible(e.to_string())
    }
}

/// Explicit inverse of a 3 × 3 matrix by cofactors, with κ₁ = ‖B‖₁‖B⁻¹‖₁; `None` if det = 0 or
/// anything is non-finite. B => (B⁻¹, κ₁). Inlined (its result is returned in registers only
/// when the caller sees it).
#[inline(always)]
pub(super) fn inverse3(b: &M3) -> Option<(M3, f64)> {
    let inv = inverse3_raw(b)?;
    let cond = norm1(b) * norm1(&inv);
    cond.is_finite().then_some((inv, cond))
}

/// The cofactor inverse of [`inverse3`] without the condition number; `None` if det = 0 or
/// det is not finite. B => B⁻¹.
#[inline(always)]
pub(super) fn inverse3_raw(b: &M3) -> Option<M3> {
    let c00 = b[(1, 1)] * b[(2, 2)] - b[(1, 2)] * b[(2, 1)];
    let c01 = b[(1, 2)] * b[(2, 0)] - b[(1, 0)] * b[(2, 2)];
    let c02 = b[(1, 0)] * b[(2, 1)] - b[(1, 1)] * b[(2, 0)];
    let det = b[(0, 0)] * c00 + b[(0, 1)] * c01 + b[(0, 2)] * c02;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let id = 1.0 / det;
    Some(M3::new(
        c00 * id,
        (b[(0, 2)] * b[(2, 1)] - b[(0, 1)] * b[(2, 2)]) * id,
        (b[(0, 1)] * b[(1, 2)] - b[(0, 2)] * b[(1, 1)]) * id,
        c01 * id,
        (b[(0, 0)] * b[(2, 2)] - b[(0, 2)] * b[(2, 0)]) * id,
        (b[(0, 2)] * b[(1, 0)] - b[(0, 0)] * b[(1, 2)]) * id,
        c02 * id,
        (b[(0, 1)] * b[(2, 0)] - b[(0, 0)] * b[(2, 1)]) * id,
        (b[(0, 0)] * b[(1, 1)] - b[(0, 1)] * b[(1, 0)]) * id,
    ))
}

/// ‖M‖₁ of a 3 × 3 matrix (largest column sum of |m_ij|); a NaN or infinite entry gives NaN
/// or ∞ (the max alone would drop a NaN column).
#[inline(always)]
pub(super) fn norm1(m: &M3) -> f64 {
    let s = |j: usize| m[(0, j)].abs() + m[(1, j)].abs() + m[(2, j)].abs();
    let (s0, s1, s2) = (s(0), s(1), s(2));
    s0.max(s1).max(s2) + 0.0 * (s0 + s1 + s2)
}

/// `(A, B) => A B` for 3 × 3 matrices, written out (the generic product is not always inlined
/// on the hot path).
#[inline(always)]
pub(super) fn mul3(a: &M3, b: &M3) -> M3 {
    let e =
        |i: usize, j: usize| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)];
    M3::new(
        e(0, 0),
        e(0, 1),
        e(0, 2),
        e(1, 0),
        e(1, 1),
        e(1, 2),
        e(2, 0),
        e(2, 1),
        e(2, 2),
    )
}

/// `(A, v) => A v` for a 3 × 3 matrix, written out.
#[inline(always)]
pub(super) fn mul3v(a: &M3, v: &V3) -> V3 {
    let e = |i: usize| a[(i, 0)] * v.x + a[(i, 1)] * v.y + a[(i, 2)] * v.z;
    V3::new(e(0), e(1), e(2))
}

/// ‖v‖∞ that propagates NaN, so that a NaN residual never passes a convergence test.
pub(super) fn amax6(v: &[f64; 6]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| {
        if x.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(x.abs())
        }
    })
}

pub(super) fn norm6(v: &[f64; 6]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// A cheap upper bound on the spectral radius of M: min(‖M‖∞, ‖D⁻¹ M D‖∞) with D = diag(x)
/// (every induced norm bounds ρ(M); the x-weighted one is tight near the Perron vector).
pub(super) fn gain_bound(m: &M6, x: &[f64; 6]) -> f64 {
    let all_pos = x.iter().all(|&v| v > 0.0);
    let mut plain = 0.0_f64;
    let mut weighted = 0.0_f64;
    // Each row's |M_ij| formed once, summed in pairs (both sums straight-line code; the
    // weighted one is discarded unless every x_j > 0).
    for (i, row) in m.iter().enumerate() {
        let a = row.map(f64::abs);
        let s = (a[0] + a[1]) + (a[2] + a[3]) + (a[4] + a[5]);
        plain = plain.max(s);
        let w =
            (a[0] * x[0] + a[1] * x[1]) + (a[2] * x[2] + a[3] * x[3]) + (a[4] * x[4] + a[5] * x[5]);
        weighted = weighted.max(w / x[i]);
    }
    if all_pos {
        plain.min(weighted)
    } else {
        plain
    }
}

/// LU factors of an N × N matrix with partial pivoting (row permutation `perm`).
pub(super) struct Lu<const N: usize> {
    a: [[f64; N]; N],
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// `A => L U` (unit lower L and U packed in `a`); `None` for a zero or non-finite pivot.
    #[inline]
    pub(super) fn new(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut perm: [usize; N] = std::array::from_fn(|i| i);
        for k in 0..N {
            let mut p = k;
            let mut mx = a[k][k].abs();
            for i in k + 1..N {
                let v = a[i][k].abs();
                if v > mx {
                    mx = v;
                    p = i;
                }
            }
            if !(mx > 0.0 && mx.is_finite()) {
                return None;
            }
            if p != k {
                a.swap(k, p);
                perm.swap(k, p);
            }
            let inv = 1.0 / a[k][k];
            for i in k + 1..N {
                let f = a[i][k] * inv;
                a[i][k] = f;
                for j in k + 1..N {
                    a[i][j] -= f * a[k][j];
                }
            }
        }
        Some(Lu { a, perm })
    }

    /// `b => A⁻¹ b` by forward and back substitution.
    #[inline]
    pub(super) fn solve(&self, b: &[f64; N]) -> [f64; N] {
        let mut x = [0.0; N];
        for (xi, &pi) in x.iter_mut().zip(&self.perm) {
            *xi = b[pi];
        }
        for i in 1..N {
            let mut v = x[i];
            for j in 0..i {
                v -= self.a[i][j] * x[j];
            }
            x[i] = v;
        }
        for i in (0..N).rev() {
            let mut v = x[i];
            for j in i + 1..N {
                v -= self.a[i][j] * x[j];
            }
            x[i] = v / self.a[i][i];
        }
        x
    }
}

/// Iteration cap of the chord (simplified Newton) iteration before full Newton takes over.
pub const CHORD_MAX_ITER: usize = 30;
