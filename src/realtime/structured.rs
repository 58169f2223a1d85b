//! What both structured solves share (docs/model.md §6, §7): the reduced affine normal map on
//! the six revolute and spherical normals, its chord / Newton fixed point, and the per-sample
//! driver `(frame) => τ_ideal, τ, normals, loads, reactions` over a [`Structured`] frame — the
//! ŷ-axis frame of [`super::solver`] and the any-axis frame of [`super::general`] — so the two
//! paths differ only in how a frame solves its block system.
//!
//! Data flow: `(frame, friction parameters, options) => Output`, or the [`RtError`].

use super::common::{
    amax6, gain_bound, norm6, Lu, Options, Output, RtError, Status, CHORD_MAX_ITER, M6,
};
use super::kin::Body;
use crate::dynamics::newton_euler::{Normals, Reactions};
use crate::friction::coupled::{
    group, norms, spectral_radius, LinearResponse, NormalComponents, NormalVector, FP_TOL,
    NEWTON_MAX_ITER,
};
use crate::friction::model::{FrictionLaw, JointVelocities};
use crate::friction::FrictionLoads;
use crate::model::{Coupling, Friction};
use nalgebra::{Matrix3, SMatrix, Vector3};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// A sample's structured block system, built once per pose: the ideal and friction solves the
/// driver [`finish`] needs. `F_S` is the ball force rod → platform of each leg (N).
pub(super) trait Structured {
    /// `friction loads => (τ, z, F_S)`: one full solve (τ in N; z the 24 normal components in
    /// the layout of [`crate::dynamics::solve::normal_components`]).
    fn solve_loads(&self, fl: &FrictionLoads) -> (V3, NormalComponents, [V3; 3]);
    /// `law => the active block of z(N) = z0 + Y·N` (rows F_R in the leg plane and F_S per leg,
    /// columns R1..R3, S1..S3).
    fn reduced(&self, law: &FrictionLaw) -> Reduced;
    /// `law => the full z(N) = z0 + Y·N` (for the reference continuation).
    fn response(&self, law: &FrictionLaw) -> LinearResponse;
    /// `(F_S, friction loads) => all 42 reactions`.
    fn reactions(&self, fs: &[V3; 3], fl: &FrictionLoads) -> Reactions;
    /// The joint velocities of the sample (friction law input).
    fn joint_velocities(&self) -> JointVelocities;
}

/// `(frame, friction parameters, options) => out`: τ_ideal, then (options) the friction
/// problem under the configured coupling — one-pass from the ideal normals, or the coupled
/// fixed point ([`fixed_point`]) — the loads, τ with friction and the reactions. The prismatic
/// normals follow from the converged solve when the fast fixed point left them out (prismatic
/// friction changes neither F_S nor z: N_P = |lateral force|, τ_n changes by −c_P,n·N_P,n).
/// Writes `out` only on success.
pub(super) fn finish<F: Structured>(
    fr: &F,
    friction: &Friction,
    options: &Options,
    out: &mut Output,
) -> Result<(), RtError> {
    let fin = |v: &V3| v.iter().all(|a| a.is_finite());
    let zero = FrictionLoads::zero();
    let (tau_ideal, z_ideal, fs_ideal) = fr.solve_loads(&zero);
    if !fin(&tau_ideal) {
        return Err(RtError::NonFinite);
    }
    if !options.friction {
        out.tau_ideal = tau_ideal;
        out.tau = tau_ideal;
        out.normals = Normals::default();
        out.loads = zero;
        out.iterations = 0;
        out.status = Status::Frictionless;
        out.loop_gain_bound = 0.0;
        if options.reactions {
            out.reactions_ideal = fr.reactions(&fs_ideal, &zero);
            out.reactions = out.reactions_ideal;
        }
        return Ok(());
    }
    let law = FrictionLaw::from_velocities(friction, fr.joint_velocities());
    let (normals, iterations, status, bound, prismatic_after) = match friction.coupling {
        Coupling::OnePass => {
            let n = norms(&z_ideal);
            let red = fr.reduced(&law);
            let x = ACTIVE.map(|j| n[j]);
            let (mut g, mut m) = ([0.0; 6], [[0.0; 6]; 6]);
            red.eval(&x, &mut g, &mut m);
            (n, 0, Status::OnePass, gain_bound(&m, &x), false)
        }
        Coupling::Coupled => fixed_point(fr, &law)?,
    };
    let mut nrm = Normals::from_array(&normals.into());
    let mut loads = law.loads(&nrm);
    let (mut tau, z, fs) = fr.solve_loads(&loads);
    if prismatic_after {
        for n in 0..3 {
            let (o, len) = group(3 + n);
            let np = z.rows(o, len).norm();
            nrm.prismatic[n] = np;
            let df = law.per_normal.prismatic[n] * np;
            loads.prismatic[n] += df;
            tau[n] -= df;
        }
    }
    if !fin(&tau) {
        return Err(RtError::NonFinite);
    }
    out.tau_ideal = tau_ideal;
    out.tau = tau;
    out.normals = nrm;
    out.loads = loads;
    out.iterations = iterations;
    out.status = status;
    out.loop_gain_bound = bound;
    if options.reactions {
        out.reactions_ideal = fr.reactions(&fs_ideal, &zero);
        out.reactions = fr.reactions(&fs, &loads);
    }
    Ok(())
}

/// `(frame, law) => (N, iterations, status, loop-gain bound, N_P still to fill)`: the chord
/// iteration (then full Newton) on the six active normals, accepted by the induced-norm
/// bound, else by the spectral radius; else the reference [`LinearResponse::solve`] decides
/// on the full z0, Y (continuation, fold detection).
pub(super) fn fixed_point<F: Structured>(
    fr: &F,
    law: &FrictionLaw,
) -> Result<(NormalVector, usize, Status, f64, bool), RtError> {
    let red = fr.reduced(law);
    let active = |x: &[f64; 6]| {
        let mut n = NormalVector::zeros();
        for (c, &jc) in ACTIVE.iter().enumerate() {
            n[jc] = x[c];
        }
        n
    };
    if let Some((x, k, m)) = chord(&red).or_else(|| newton(&red)) {
        let b = gain_bound(&m, &x);
        if b < 1.0 {
            return Ok((active(&x), k, Status::Newton, b, true));
        }
        // The full 9 × 9 ∂g/∂N has the reduced block and zero prismatic columns: the same
        // non-zero spectrum.
        let mut m9 = SMatrix::<f64, 9, 9>::zeros();
        for (i, &ji) in ACTIVE.iter().enumerate() {
            for (c, &jc) in ACTIVE.iter().enumerate() {
                m9[(ji, jc)] = m[i][c];
            }
        }
        let rho = spectral_radius(&m9);
        if rho < 1.0 {
            return Ok((active(&x), k, Status::NewtonSpectral, rho, true));
        }
    }
    match fr.response(law).solve() {
        Ok(fp) => Ok((
            fp.normals,
            fp.iterations,
            Status::Reference(fp.method),
            fp.loop_gain,
            false,
        )),
        Err(e) => Err(RtError::Friction(e)),
    }
}

/// Inertial minus gravity force and Euler moment of a body, `(m, I, motion, g) =>
/// (m (a − g), I_w α + ω × I_w ω)` with I_w v = R (I (Rᵀ v)) (no 3 × 3 products; the same
/// quantities as [`crate::dynamics::newton_euler::inertial_wrench`]).
#[inline]
pub(super) fn inertial_wrench(m: f64, inertia: &M3, b: &Body, g: &V3) -> (V3, V3) {
    let rt = b.rot.transpose();
    let iw = b.rot * (inertia * (rt * b.omega));
    let ia = b.rot * (inertia * (rt * b.alpha));
    (m * (b.acc - g), ia + b.omega.cross(&iw))
}

/// The joints that feed back (revolute and spherical, R1..R3, S1..S3 in the reference order);
/// the prismatic columns of Y are exactly zero (see the module comment).
pub(super) const ACTIVE: [usize; 6] = [0, 1, 2, 6, 7, 8];

/// The affine normal map restricted to the active joints: z = z0 + Ya·x with x = N_active.
pub(super) struct Reduced {
    /// The 15 active rows of z0 (per leg: F_R in the leg plane (x, z for a_n = ŷ), F_S,x,
    /// F_S,y, F_S,z), contiguous.
    pub(super) z0a: [f64; 15],
    /// The 15 active rows × 6 active columns of Y, contiguous.
    pub(super) ya: [[f64; 6]; 15],
}

/// The z rows of the active groups: per leg the revolute pair then the ball force.
pub(super) const ACTIVE_ROWS: [usize; 15] = [0, 1, 5, 6, 7, 8, 9, 13, 14, 15, 16, 17, 21, 22, 23];

impl Reduced {
    /// `(z0, Y) => the active block`, copied into contiguous arrays (tests).
    #[cfg(test)]
    pub(super) fn from_response(r: &LinearResponse) -> Self {
        let mut z0a = [0.0; 15];
        let mut ya = [[0.0; 6]; 15];
        for (k, &row) in ACTIVE_ROWS.iter().enumerate() {
            z0a[k] = r.z0[row];
            for (c, &jc) in ACTIVE.iter().enumerate() {
                ya[k][c] = r.y[(row, jc)];
            }
        }
        Reduced { z0a, ya }
    }

    /// The frictionless start g(z0) on the active joints.
    fn start(&self) -> [f64; 6] {
        let mut g = [0.0; 6];
        self.norms(&[0.0; 6], &mut g);
        g
    }

    /// `x => z = z0a + Ya·x`: the 15 active normal components.
    #[inline]
    fn z(&self, x: &[f64; 6]) -> [f64; 15] {
        let mut z = [0.0; 15];
        for r in 0..15 {
            let row = &self.ya[r];
            let mut v = self.z0a[r];
            for c in 0..6 {
                v += row[c] * x[c];
            }
            z[r] = v;
        }
        z
    }

    /// `x => g(z(x))` on the active joints (norms only).
    #[inline]
    fn norms(&self, x: &[f64; 6], g: &mut [f64; 6]) {
        let z = self.z(x);
        for l in 0..3 {
            let b = 5 * l;
            g[l] = (z[b] * z[b] + z[b + 1] * z[b + 1]).sqrt();
            g[3 + l] = (z[b + 2] * z[b + 2] + z[b + 3] * z[b + 3] + z[b + 4] * z[b + 4]).sqrt();
        }
    }

    /// `x => (g(z(x)), ∂g/∂x)` on the active joints: the norms of their groups and G·Ya
    /// (G sparse: ≤ 3 non-zeros per row; the derivative of a zero norm is 0, as in the reference).
    /// Active order (R1, R2, R3, S1, S2, S3); leg l's rows are 5l, 5l+1 (R) and 5l+2..5l+5 (S).
    #[inline]
    pub(super) fn eval(&self, x: &[f64; 6], g: &mut [f64; 6], m: &mut M6) {
        let z = self.z(x);
        for l in 0..3 {
            for (i, lo, len) in [(l, 5 * l, 2), (3 + l, 5 * l + 2, 3)] {
                let mut s = 0.0;
                for k in 0..len {
                    s += z[lo + k] * z[lo + k];
                }
                let nrm = s.sqrt();
                g[i] = nrm;
                let mi = &mut m[i];
                *mi = [0.0; 6];
                if nrm > 0.0 {
                    let inv = 1.0 / nrm;
                    for k in 0..len {
                        let w = z[lo + k] * inv;
                        let row = &self.ya[lo + k];
                        for c in 0..6 {
                            mi[c] += w * row[c];
                        }
                    }
                }
            }
        }
    }
}

/// `∂g/∂x => I − ∂g/∂x`, the Jacobian of F(x) = x − g(z0 + Ya x).
#[inline]
fn identity_minus(m: &M6) -> M6 {
    let mut j = [[0.0; 6]; 6];
    for (i, row) in j.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = -m[i][c];
        }
        row[i] += 1.0;
    }
    j
}

/// Chord (simplified Newton) iteration on F(x) = x − g(z0 + Ya x): the Jacobian I − ∂g/∂x is
/// factored once at the frictionless normals and reused, x ← x − J0⁻¹ F(x). It converges
/// linearly with the rate ‖J0⁻¹(∂g/∂x(x) − ∂g/∂x(x0))‖, tiny when the normals move little.
/// Stops at ‖F‖∞ ≤ FP_TOL·max(1, ‖x‖∞) (the reference's test); gives up (None) when ‖F‖ fails
/// to halve in a step or after [`CHORD_MAX_ITER`] steps. `response => Some((x, steps, ∂g/∂x at x))`.
fn chord(red: &Reduced) -> Option<([f64; 6], usize, M6)> {
    let mut x = red.start();
    let mut g = [0.0; 6];
    let mut m = [[0.0; 6]; 6];
    red.eval(&x, &mut g, &mut m);
    let mut f: [f64; 6] = std::array::from_fn(|i| x[i] - g[i]);
    let lu = Lu::new(identity_minus(&m))?;
    let mut fn_prev = f64::INFINITY;
    for k in 0..=CHORD_MAX_ITER {
        if amax6(&f) <= FP_TOL * amax6(&x).max(1.0) {
            if k > 0 {
                red.eval(&x, &mut g, &mut m);
            }
            return Some((x, k, m));
        }
        let fnorm = norm6(&f);
        if !(fnorm < 0.5 * fn_prev) || k == CHORD_MAX_ITER {
            return None;
        }
        fn_prev = fnorm;
        let step = lu.solve(&f);
        for i in 0..6 {
            x[i] -= step[i];
        }
        red.norms(&x, &mut g);
        f = std::array::from_fn(|i| x[i] - g[i]);
    }
    None
}

/// Newton on F(x) = x − g(z0 + Ya x) over the six active normals from the frictionless
/// normals g(z0), with the reference's backtracking (sufficient decrease 1e-4, halving to
/// 1e-6) and convergence test ‖F‖∞ ≤ FP_TOL·max(1, ‖x‖∞), at most NEWTON_MAX_ITER steps.
/// `response => Some((x, steps, ∂g/∂x at x))`, `None` when not converged.
fn newton(red: &Reduced) -> Option<([f64; 6], usize, M6)> {
    let mut x = red.start();
    let mut g = [0.0; 6];
    let mut m = [[0.0; 6]; 6];
    red.eval(&x, &mut g, &mut m);
    let mut f: [f64; 6] = std::array::from_fn(|i| x[i] - g[i]);
    let mut mc = [[0.0; 6]; 6];
    for k in 0..NEWTON_MAX_ITER {
        if amax6(&f) <= FP_TOL * amax6(&x).max(1.0) {
            return Some((x, k, m));
        }
        let step = Lu::new(identity_minus(&m))?.solve(&f);
        if !step.iter().all(|v| v.is_finite()) {
            return None;
        }
        let mut lambda = 1.0;
        let f0 = norm6(&f);
        loop {
            let cand: [f64; 6] = std::array::from_fn(|i| x[i] - step[i] * lambda);
            red.eval(&cand, &mut g, &mut mc);
            let fc: [f64; 6] = std::array::from_fn(|i| cand[i] - g[i]);
            if norm6(&fc) < (1.0 - 1e-4 * lambda) * f0
                || amax6(&fc) <= FP_TOL * amax6(&cand).max(1.0)
            {
                x = cand;
                f = fc;
                std::mem::swap(&mut m, &mut mc);
                break;
            }
            lambda *= 0.5;
            if lambda < 1e-6 {
                return None;
            }
        }
    }
    (amax6(&f) <= FP_TOL * amax6(&x).max(1.0)).then_some((x, NEWTON_MAX_ITER, m))
}
