//! The general structured real-time path (docs/model.md §6, §7, §10): any revolute axes, any
//! three task coordinates. `(X, Ẋ, Ẍ, guess) => τ_ideal, τ, normals, loads, reactions` with no
//! heap allocation, equal to the dense reference path ([`crate::dynamics::solve::solve_sample_general`])
//! to round-off.
//!
//! 1. **Parasitic solve** (docs/model.md §10): for task coordinates (z, roll, pitch) with axes
//!    that fix x and y (the tangent layout among them) x, y, yaw in closed form
//!    ([`crate::kinematics::parasitic::XyYaw`], the root nearer the guess), accepted when its
//!    leg-plane residual max |c_n| ≤ 1e-15·max(L_c, 1) m (Newton's own stop), else polished by
//!    Newton; otherwise Newton on
//!    c_n = (O2 + R s_n − R_n)·a_n = 0 over
//!    the three parasitic coordinates from the given guess, with the 3 × 3 block inverted by
//!    cofactors (the closed form's block \[h_x h_y ∂c/∂ψ\] by its cross products,
//!    [`XyYaw::block_inverse`]); its non-dimensional (angle columns / L_c) 1-norm condition
//!    above [`PARAMETRISATION_COND_MAX`] is a singular parametrisation. Rates ṗ = (∂p/∂X) Ẋ
//!    and accelerations from C p̈ + b = 0 as in [`crate::kinematics::parasitic::solve`]. The
//!    angles' sines and cosines by [`crate::kinematics::parasitic::small_sin_cos`].
//! 2. **Legs in one pass** ([`Legs::from_axis_legs`]): per leg its kinematics turning about
//!    its axis ([`super::kin::axis_leg`]: no leg rotation matrix, no intermediate
//!    [`super::kin::Lean`]), its body wrenches and the elimination of step 3; then the type-I
//!    checks (reach, stroke) and the leg-along-axis check.
//! 3. **Elimination per leg** as in the ŷ path of `solver.rs` with ŷ replaced by a_n: writing
//!    F_S,n = α_n u_n + β_n b_n + γ_n a_n with b_n = a_n × u_n, the leg's moment balance about
//!    its axis gives β_n = −c_n/(w_n·b_n), w_n = a_n × d_n,
//!    c_n = a_n·[m_b + m_r + (c_b − R_n) × f_b + (c_r − R_n) × f_r]; τ_n = t_n·F_P with
//!    t_n = (u_n − (u_n·a_n) a_n)/(1 − (u_n·a_n)²) the dual of u_n in the basis (b_n, a_n, u_n).
//! 4. **Platform**: the six equations Σ F_S = F_p, Σ r_n × F_S = M_p in (α_1..3, γ_1..3) are one
//!    6 × 6 system K (columns [u_n; r_n × u_n/L_c] and [a_n; r_n × a_n/L_c]: the actuation and
//!    constraint wrenches of the legs). No block triangularity survives general axes; K⁻¹ is
//!    kept once per sample as the Schur factors of the actuation block A = (u_1 u_2 u_3)
//!    (`BlockInverse`: A⁻¹, X = A⁻¹B, Y = CA⁻¹, T = S⁻¹, applied as γ = T(m̃ − Yf),
//!    α = A⁻¹f − Xγ), or explicitly by LU when κ₁(A) > [`SCHUR_COND_MAX`], and applied to every
//!    right-hand side. κ₁(K) above [`BLOCK_COND_MAX`] is a singularity (an upper bound of κ₁
//!    from the factors is tried first; the exact κ₁ only when the bound is above the threshold):
//!    a constraint singularity when the three constraint wrenches alone are rank deficient,
//!    else type II.
//! 5. **Friction**: the shared driver ([`super::structured::finish`]): the same chord / Newton
//!    fixed point on the six revolute and spherical normals, the same fallbacks.

use super::common::{
    inverse3, inverse3_raw, mul3, mul3v, norm1, Lu, Output, RtError, BLOCK_COND_MAX, M6,
};
use super::kin::PlatformMotion;
use super::structured::{finish, Coords, Legs, Structured};
use crate::friction::coupled::LinearResponse;
use crate::friction::model::FrictionLaw;
use crate::kinematics::parasitic::{
    acceleration_rhs_from, angle_trig, constraints_from, leg_plane, newton, platform_joints,
    task_state_unchecked, ParasiticError, XyYaw,
};
use crate::kinematics::pose::{angular_rate_terms, AngleTrig};
use crate::kinematics::{check_leg, leg_plane_basis, State};
use crate::model::{Load, Robot};
use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// Largest admissible 1-norm condition number of the non-dimensionalised parasitic block
/// ∂c/∂(parasitic) (angle columns / L_c); the dense path refuses at the 2-norm condition
/// [`crate::dynamics::lagrange::JQ_COND_MAX`] (κ₂/3 ≤ κ₁ ≤ 3κ₂).
pub const PARASITIC_COND_MAX: f64 = crate::dynamics::lagrange::JQ_COND_MAX;

/// Alias kept for the module doc's name of the threshold.
pub const PARAMETRISATION_COND_MAX: f64 = PARASITIC_COND_MAX;

/// The general path's constants (built once per solver).
#[derive(Debug, Clone)]
pub(super) struct General {
    /// Indices into p of the task and parasitic coordinates.
    task_idx: [usize; 3],
    par: [usize; 3],
    /// Per task coordinate: (index k, sign s, offset o) with p_k = o + s·X_i.
    map: [(usize, f64, f64); 3],
    /// Divisor of each parasitic column for the non-dimensional block: L_c for angles, 1 m.
    par_scale: [f64; 3],
    /// L_c (m), its inverse, ρ_min (m).
    lc: f64,
    inv_lc: f64,
    min_rho: f64,
    /// In-plane basis (e1, e2) of each leg plane (normal a_n), for the revolute normal.
    basis: [(V3, V3); 3],
    /// ‖B‖₁ of the constant constraint-force block B = (a_1 a_2 a_3) of K̃ (module doc step 4).
    norm_b: f64,
    /// The closed form of the parasitic (x, y, yaw) when the task coordinates are (z, roll,
    /// pitch) and the axes fix x and y (docs/model.md §10); `None`: Newton from the guess.
    closed: Option<XyYaw>,
}

impl General {
    /// `(robot, L_c, ρ_min) => constants`.
    pub(super) fn new(robot: &Robot, lc: f64, min_rho: f64) -> Self {
        let task = robot.task_coordinates();
        let par = task.parasitic_indices();
        General {
            task_idx: task.task_indices(),
            par,
            map: task.0.map(|c| c.map()),
            par_scale: par.map(|k| if k >= 3 { lc } else { 1.0 }),
            lc,
            inv_lc: 1.0 / lc,
            min_rho,
            basis: robot.geometry.revolute_axes.map(|a| leg_plane_basis(&a)),
            norm_b: norm1(&M3::from_columns(&robot.geometry.revolute_axes)),
            closed: XyYaw::new(&robot.geometry, &par),
        }
    }

    /// `(robot, options, X, Ẋ, Ẍ, guess of the parasitic coordinates, load) => out`
    /// (module doc, steps 1–5). Also sets [`Output::pose`].
    pub(super) fn solve(
        &self,
        robot: &Robot,
        options: &super::common::Options,
        state: &State,
        guess: [f64; 3],
        load: &Load,
        out: &mut Output,
    ) -> Result<(), RtError> {
        let (pm, pose) = self.parasitic(robot, state, guess)?;
        let ideal = !options.friction && !options.reactions;
        match ideal.then(|| self.ideal(robot, &pm, load)) {
            Some(Some(tau)) => out.set_frictionless(tau?),
            _ => {
                // Built in place (no `Result` around the large struct), then checked.
                let legs = Legs::from_axis_legs(robot, &pm, load, &self.basis);
                self.check_reach(robot, &legs)?;
                let fr = GeneralFrame::new(self, &legs)?;
                finish(&fr, &robot.friction, options, out)?;
            }
        }
        out.pose = pose;
        Ok(())
    }

    /// `(robot, platform motion, load) => τ_ideal` (N) when only τ_ideal is asked for (module
    /// doc steps 2–4; options friction and reactions off): the legs in one pass, their checks,
    /// then K̃ (α, γ) = (f, m̃) for the ideal right-hand side by [`IdealSchur`] and
    /// τ_n = α_n + t_n·f_r,n. The legs stay local here, so the terms only the friction law and
    /// the reactions read are never stored. `None` when [`IdealSchur::new`] does not accept K̃
    /// (κ₁(A) or the bound of κ₁(K̃) too large): the full route decides then (LU, the exact κ₁,
    /// the singularity's kind), so both routes give the same result or error.
    #[inline(always)]
    fn ideal(
        &self,
        robot: &Robot,
        pm: &PlatformMotion,
        load: &Load,
    ) -> Option<Result<V3, RtError>> {
        let legs = Legs::from_axis_legs(robot, pm, load, &self.basis);
        if let Err(e) = self.check_reach(robot, &legs) {
            return Some(Err(e));
        }
        let k = platform_blocks(&legs, self.inv_lc);
        let l1 = |v: &V3| v.x.abs() + v.y.abs() + v.z.abs();
        let r = &legs.r;
        let r_max = l1(&r[0]).max(l1(&r[1])).max(l1(&r[2])) * self.inv_lc;
        let fac = IdealSchur::new(&k, self.norm_b, r_max)?;
        let (_, f, m) = platform_rhs(&legs, &legs.c0, &legs.fp, &legs.mp, self.inv_lc);
        let alpha = fac.alpha(&k[1], &f, &m);
        let tau = V3::new(
            legs.drive(0, alpha.x, 0.0),
            legs.drive(1, alpha.y, 0.0),
            legs.drive(2, alpha.z, 0.0),
        );
        Some(if tau.iter().all(|t| t.is_finite()) {
            Ok(tau)
        } else {
            Err(RtError::NonFinite)
        })
    }

    /// `legs => Ok` or the first failing check, in order: a leg (in order) at zero length or
    /// outside its stroke ([`RtError::Reach`], type I), then a leg along its axis
    /// ([`Legs::check`]) (module doc step 2). The three legs' checks are first taken together
    /// (ρ_n finite and above ρ_min, q_n = ρ_n − L_n within the stroke, m); only when one fails
    /// does [`General::reach_error`] find which, with its error.
    #[inline(always)]
    fn check_reach(&self, robot: &Robot, legs: &Legs<'_>) -> Result<(), RtError> {
        let g = &robot.geometry;
        let [lo, hi] = g.stroke.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
        let ok = |n: usize| {
            let (rho, q) = (legs.rho[n], legs.rho[n] - g.zero_lengths[n]);
            rho > self.min_rho && rho < f64::INFINITY && q >= lo && q <= hi
        };
        if !(ok(0) & ok(1) & ok(2)) {
            return Err(self.reach_error(robot, legs.rho));
        }
        legs.check()
    }

    /// `ρ_1..3 (m) => the first leg's reach error` ([`check_leg`] in leg order; the cold side
    /// of [`General::check_reach`], given the lengths only so that the legs stay local;
    /// `RtError::NonFinite` should none fail, i.e. a q_n that is NaN without a stroke).
    #[cold]
    #[inline(never)]
    fn reach_error(&self, robot: &Robot, rho: [f64; 3]) -> RtError {
        let g = &robot.geometry;
        for (n, &rho) in rho.iter().enumerate() {
            let q = rho - g.zero_lengths[n];
            if let Err(e) = check_leg(n, rho, q, self.min_rho, g.stroke) {
                return RtError::Reach(e);
            }
        }
        RtError::NonFinite
    }

    /// `(X, Ẋ, Ẍ, guess) => (the platform's motion, p)` (module doc, step 1: R, R s_n, v, a, ω,
    /// α at p, m, m/s, m/s², rad/s, rad/s²); errors are [`RtError::Parametrisation`] (or
    /// [`RtError::NonFinite`]).
    /// The sines and cosines of the angles are computed once and again only for the parasitic
    /// angles Newton moves; R s_n of the last evaluation serves the accelerations and the leg
    /// kinematics. Where the closed form applies ([`General::closed_form`]) its result is
    /// certified by the residual alone, and everything after it runs with the closed form's
    /// constant layout ([`platform_motion`]); otherwise Newton polishes it.
    #[inline]
    pub(super) fn parasitic(
        &self,
        robot: &Robot,
        state: &State,
        guess: [f64; 3],
    ) -> Result<(PlatformMotion, [f64; 6]), RtError> {
        let g = &robot.geometry;
        // Not tested here: p, ṗ, p̈ are tested after the solve (a non-finite guess fails the
        // residual test and then Newton's).
        let (mut p, v, a) = task_state_unchecked(&self.map, &self.par, state, guess);
        let singular = |cond: f64| RtError::Parametrisation(ParasiticError::Singular { cond });
        let mut trig = angle_trig(&p);
        if let Some(cf) = &self.closed {
            if let Some((r, ra, inv)) = self.closed_form(g, cf, &mut p, &mut trig) {
                // The closed form's layout, known here: parasitic (x, y, yaw), task (z, roll,
                // pitch), so that every index below is a constant.
                let inv = inv.map_err(singular)?;
                let state = (p, v, a);
                return platform_motion(g, [[0, 1, 5], [2, 3, 4]], state, &trig, &r, &ra, &inv);
            }
        }
        let (r, jac) = self.newton(g, &mut p, &mut trig)?;
        let inv = self.block_inverse(&jac).map_err(singular)?;
        let ra = std::array::from_fn(|n| r[n].cross(&g.revolute_axes[n]));
        let layout = [self.par, self.task_idx];
        platform_motion(g, layout, (p, v, a), &trig, &r, &ra, &inv)
    }

    /// `(geometry, closed form, p with the guess, its trig) => (R s_n, R s_n × a_n, C_p⁻¹ or
    /// κ₁)` with p and trig at the closed form's (x, y, yaw) when its leg-plane residual
    /// certifies it (max |c_n| ≤ 1e-15·max(L_c, 1) m, Newton's own stop, so Newton would take 0
    /// steps; R s_n = R_z(ψ) (M s_n) from the closed form's M s_n); `None`: Newton decides
    /// (p, trig then as the closed form left them, or untouched). C_p = [h_x h_y ∂c/∂ψ] with
    /// ∂c_n/∂ψ = ẑ·(r_n × a_n) by [`XyYaw::block_inverse`].
    #[allow(clippy::type_complexity)]
    #[inline(always)]
    fn closed_form(
        &self,
        g: &crate::model::Geometry,
        cf: &XyYaw,
        p: &mut [f64; 6],
        trig: &mut AngleTrig,
    ) -> Option<([V3; 3], [V3; 3], Result<M3, f64>)> {
        let w = cf.solve_joints(g, p, trig)?;
        let (sy, cy) = (trig.sin[2], trig.cos[2]);
        let r = w.map(|w| V3::new(cy * w.x - sy * w.y, sy * w.x + cy * w.y, w.z));
        let o2 = V3::new(p[0], p[1], p[2]);
        let (c0, ra0) = leg_plane(g, &o2, &r[0], 0);
        let (c1, ra1) = leg_plane(g, &o2, &r[1], 1);
        let (c2, ra2) = leg_plane(g, &o2, &r[2], 2);
        let tol = 1e-15 * self.lc.max(1.0);
        if !(c0.abs() <= tol && c1.abs() <= tol && c2.abs() <= tol) {
            return None;
        }
        let inv = accept_block(cf.block_inverse(&V3::new(ra0.z, ra1.z, ra2.z), self.lc));
        Some((r, [ra0, ra1, ra2], inv))
    }
    /// `(geometry, p holding the start, its trig) => (R s_n, C)` at the solution, p and trig
    /// updated (R and E follow from trig): Newton on c(p) = 0 over the parasitic coordinates
    /// ([`crate::kinematics::parasitic::newton`]) with the 3 × 3 block inverted by cofactors.
    fn newton(
        &self,
        g: &crate::model::Geometry,
        p: &mut [f64; 6],
        trig: &mut AngleTrig,
    ) -> Result<([V3; 3], nalgebra::SMatrix<f64, 3, 6>), RtError> {
        let mut r = [V3::zeros(); 3];
        let (_, jac, _) = newton(
            p,
            &self.par,
            self.lc,
            |p| {
                trig.update(p);
                r = platform_joints(g, &trig.rotation());
                constraints_from(g, p, &r, &trig.rate_matrix())
            },
            |jac, c| {
                let inv = self
                    .block_inverse(jac)
                    .map_err(|cond| ParasiticError::Singular { cond })?;
                Ok(inv * c)
            },
        )
        .map_err(|e| match e {
            ParasiticError::NonFinite => RtError::NonFinite,
            e => RtError::Parametrisation(e),
        })?;
        Ok((r, jac))
    }

    /// `C => C_p⁻¹` (the parasitic columns), or the non-dimensional κ₁ when above
    /// [`PARASITIC_COND_MAX`] (∞ if exactly singular).
    #[inline]
    fn block_inverse(&self, jac: &nalgebra::SMatrix<f64, 3, 6>) -> Result<M3, f64> {
        let nd = M3::from_fn(|i, j| jac[(i, self.par[j])] / self.par_scale[j]);
        // C_p = C̃_p·D with D = diag(scale): C_p⁻¹ = D⁻¹ C̃_p⁻¹.
        let inv = accept_block(inverse3(&nd))?;
        Ok(M3::from_fn(|i, j| inv[(i, j)] / self.par_scale[i]))
    }

    /// `(robot, X, Ẋ, Ẍ, guess) => z(N) = z0 + Y·N` at the sample (diagnostics and tests; the
    /// map [`crate::dynamics::solve::friction_response`] builds densely).
    pub(super) fn response(
        &self,
        robot: &Robot,
        state: &State,
        guess: [f64; 3],
    ) -> Result<LinearResponse, RtError> {
        let (pm, _) = self.parasitic(robot, state, guess)?;
        let legs = Legs::from_axis_legs(robot, &pm, &robot.load, &self.basis);
        self.check_reach(robot, &legs)?;
        let fr = GeneralFrame::new(self, &legs)?;
        let law = FrictionLaw::from_velocities(&robot.friction, fr.joint_velocities());
        Ok(fr.response(&law))
    }
}

/// `(geometry, [parasitic indices, task indices], (p, ṗ, p̈) with p solved and the task rates
/// and accelerations set, trig of p, r_n = R s_n, r_n × a_n, C_p⁻¹) => p`, the platform's
/// platform's motion (module doc step 1; docs/model.md §10): row n of C is
/// [a_nᵀ, (Eᵀ (r_n × a_n))ᵀ], ṗ_par = −C_p⁻¹ C_t ṗ_t, C_p p̈_par = −(C_t p̈_t + b)
/// ([`acceleration_rhs_from`]), α = E ä + Ė ȧ; [`RtError::NonFinite`] if p, ṗ or p̈ is not
/// finite. Inlined into each caller, so a constant layout (the closed
/// form's) makes every index a constant.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn platform_motion(
    g: &crate::model::Geometry,
    [par, task]: [[usize; 3]; 2],
    (p, mut v, mut a): ([f64; 6], [f64; 6], [f64; 6]),
    trig: &AngleTrig,
    r: &[V3; 3],
    ra: &[V3; 3],
    inv: &M3,
) -> Result<(PlatformMotion, [f64; 6]), RtError> {
    let (rot, e) = (trig.rotation(), trig.rate_matrix());
    let ax = &g.revolute_axes;
    let eta: [V3; 3] = std::array::from_fn(|n| e.tr_mul(&ra[n]));
    // C_t x_t = Σ over the task columns k of C_(n, k) x_k.
    let row = |n: usize, x: &[f64; 6]| {
        let col = |k: usize| if k < 3 { ax[n][k] } else { eta[n][k - 3] };
        col(task[0]) * x[task[0]] + col(task[1]) * x[task[1]] + col(task[2]) * x[task[2]]
    };
    let ct = |x: &[f64; 6]| V3::new(row(0, x), row(1, x), row(2, x));
    let vp = -mul3v(inv, &ct(&v));
    for j in 0..3 {
        v[par[j]] = vp[j];
    }
    let (omega, edot) = angular_rate_terms(&e, &V3::new(v[3], v[4], v[5]));
    let ap = mul3v(
        inv,
        &acceleration_rhs_from(g, r, ra, &omega, &edot, &ct(&a)),
    );
    for j in 0..3 {
        a[par[j]] = ap[j];
    }
    // x·0 is 0 for a finite x, NaN otherwise: one sum tests all 18 entries.
    let z: f64 = p.iter().chain(&v).chain(&a).map(|x| x * 0.0).sum();
    if z != 0.0 {
        return Err(RtError::NonFinite);
    }
    let pm = PlatformMotion {
        o2: V3::new(p[0], p[1], p[2]),
        rot,
        joints: *r,
        vel: V3::new(v[0], v[1], v[2]),
        acc: V3::new(a[0], a[1], a[2]),
        omega,
        alpha: mul3v(&e, &V3::new(a[3], a[4], a[5])) + edot,
    };
    Ok((pm, p))
}

/// `(inverse, κ₁) or None => the inverse` when κ₁ ≤ [`PARASITIC_COND_MAX`], else `Err(κ₁)`
/// (∞ when there was no inverse): the parasitic block's acceptance test.
#[inline(always)]
fn accept_block(inv: Option<(M3, f64)>) -> Result<M3, f64> {
    match inv {
        Some((inv, cond)) if cond <= PARASITIC_COND_MAX => Ok(inv),
        Some((_, cond)) => Err(cond),
        None => Err(f64::INFINITY),
    }
}

/// One sample's block system for any axes (module doc, steps 3–4): the shared per-leg terms
/// and K̃⁻¹ in the form its solves apply ([`BlockInverse`]).
struct GeneralFrame<'k> {
    legs: &'k Legs<'k>,
    kinv: BlockInverse,
    inv_lc: f64,
}

/// K̃⁻¹ for K̃ = \[\[A, B\], \[C, D\]\] (A = \[u_n\], B = \[a_n\], C = [r_n × u_n]/L_c,
/// D = [r_n × a_n]/L_c), applied as (α, γ) = K̃⁻¹ (f, m̃) (f the force rows, m̃ the moment rows
/// / L_c).
#[derive(Debug, Clone, Copy)]
enum BlockInverse {
    /// The Schur factors A⁻¹, X = A⁻¹B, Y = C A⁻¹ and T = S⁻¹ of the complement S = D − C X:
    /// γ = T (m̃ − Y f), α = A⁻¹ f − X γ (no explicit K̃⁻¹: [`BlockInverse::blocks`]).
    Schur { ai: M3, x: M3, y: M3, t: M3 },
    /// K̃⁻¹ = [[P, Q], [R, T]] explicitly (the LU fallback): α = P f + Q m̃, γ = R f + T m̃.
    Full([M3; 4]),
}

impl BlockInverse {
    /// `(f, m̃) => (α, γ) = K̃⁻¹ (f, m̃)`.
    #[inline(always)]
    fn solve(&self, f: &V3, m: &V3) -> (V3, V3) {
        match self {
            BlockInverse::Schur { ai, x, y, t } => {
                let gamma = mul3v(t, &(m - mul3v(y, f)));
                (mul3v(ai, f) - mul3v(x, &gamma), gamma)
            }
            BlockInverse::Full([p, q, r, t]) => (p * f + q * m, r * f + t * m),
        }
    }

    /// `m̃ => (α, γ) = K̃⁻¹ (0, m̃)` (the response to the moment rows alone, [Q; T] m̃):
    /// γ = T m̃, α = −X γ.
    #[inline(always)]
    fn moment_solve(&self, m: &V3) -> (V3, V3) {
        match self {
            BlockInverse::Schur { x, t, .. } => {
                let gamma = mul3v(t, m);
                (-mul3v(x, &gamma), gamma)
            }
            BlockInverse::Full([_, q, _, t]) => (q * m, t * m),
        }
    }

    /// The explicit K̃⁻¹ = [[P, Q], [R, T]]: from the Schur factors Q = −X T, R = −T Y,
    /// P = A⁻¹ − Q Y.
    fn blocks(&self) -> [M3; 4] {
        match self {
            BlockInverse::Schur { ai, x, y, t } => {
                let q = -(x * t);
                [ai - q * y, q, -(t * y), *t]
            }
            BlockInverse::Full(b) => *b,
        }
    }

    /// An upper bound on ‖K̃⁻¹‖₁ (NaN if anything is NaN): for the Schur factors the sum of
    /// the bounds of its block columns, ‖[P; R]‖₁ ≤ ‖A⁻¹‖ + ‖X‖‖T‖‖Y‖ + ‖T‖‖Y‖ and
    /// ‖[Q; T]‖₁ ≤ ‖X‖‖T‖ + ‖T‖ (‖·‖₁ submultiplicative), i.e. ‖A⁻¹‖ + (‖X‖ + 1)‖T‖(‖Y‖ + 1);
    /// exact for the explicit inverse.
    #[inline(always)]
    fn norm1_bound(&self) -> f64 {
        match self {
            BlockInverse::Schur { ai, x, y, t } => {
                let (na, nx, ny, nt) = (norm1(ai), norm1(x), norm1(y), norm1(t));
                na + (nx + 1.0) * nt * (ny + 1.0)
            }
            BlockInverse::Full(b) => norm1_blocks(b),
        }
    }
}

/// Largest κ₁ of the actuation block A = [u_1 u_2 u_3] for which K̃⁻¹ is formed by its Schur
/// complement (module doc, step 4); above it (legs nearly coplanar in direction) by LU.
pub const SCHUR_COND_MAX: f64 = 1e4;

/// ‖·‖₁ of a 3 × 3 matrix (largest column sum) as the three column sums.
#[inline(always)]
fn col_sums(m: &M3) -> [f64; 3] {
    std::array::from_fn(|j| m[(0, j)].abs() + m[(1, j)].abs() + m[(2, j)].abs())
}

/// ‖K̃‖₁ of K̃ = [[A, B], [C, D]] (largest column sum of the 6 × 6; NaN if an entry is NaN).
#[inline(always)]
fn norm1_blocks(k: &[M3; 4]) -> f64 {
    let (l0, l1) = (col_sums(&k[0]), col_sums(&k[2]));
    let (r0, r1) = (col_sums(&k[1]), col_sums(&k[3]));
    let c: [f64; 6] = std::array::from_fn(|j| {
        if j < 3 {
            l0[j] + l1[j]
        } else {
            r0[j - 3] + r1[j - 3]
        }
    });
    // + 0·Σ: a NaN column sum survives the max.
    c[0].max(c[1]).max(c[2]).max(c[3]).max(c[4]).max(c[5])
        + 0.0 * (c[0] + c[1] + c[2] + c[3] + c[4] + c[5])
}

/// κ₁ of K̃ = [[A, B], [C, D]] given K̃⁻¹ = [[P, Q], [R, T]].
#[inline]
fn cond1_blocks(k: &[M3; 4], inv: &[M3; 4]) -> f64 {
    norm1_blocks(k) * norm1_blocks(inv)
}

/// `[[A, B], [C, D]] =>` the Schur factors of K̃⁻¹ ([`BlockInverse::Schur`]) from the
/// complement S = D − C A⁻¹ B (3 × 3 cofactor inverses only). `None` when κ₁(A) >
/// [`SCHUR_COND_MAX`] or S is exactly singular.
#[inline(always)]
fn schur_factors(k: &[M3; 4]) -> Option<BlockInverse> {
    let [a, b, c, d] = k;
    let (ai, ca) = inverse3(a)?;
    if !(ca <= SCHUR_COND_MAX) {
        return None;
    }
    let x = mul3(&ai, b);
    let y = mul3(c, &ai);
    let t = inverse3_raw(&(d - mul3(c, &x)))?;
    Some(BlockInverse::Schur { ai, x, y, t })
}

/// `[[A, B], [C, D]] => [[P, Q], [R, T]]` = K̃⁻¹ by the Schur complement (the explicit blocks of
/// [`schur_factors`]; tests).
#[cfg(test)]
fn schur_inverse(k: &[M3; 4]) -> Option<[M3; 4]> {
    schur_factors(k).map(|f| f.blocks())
}

/// `[[A, B], [C, D]] => K̃⁻¹` by LU with partial pivoting of the 6 × 6 (the fallback of
/// [`schur_factors`]); `None` for a zero pivot.
fn lu_inverse(k: &[M3; 4]) -> Option<[M3; 4]> {
    let mut m: M6 = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = k[0][(i, j)];
            m[i][3 + j] = k[1][(i, j)];
            m[3 + i][j] = k[2][(i, j)];
            m[3 + i][3 + j] = k[3][(i, j)];
        }
    }
    let lu = Lu::new(m)?;
    let mut inv = [M3::zeros(); 4];
    for j in 0..6 {
        let mut e = [0.0; 6];
        e[j] = 1.0;
        let col = lu.solve(&e);
        for i in 0..6 {
            inv[2 * (i / 3) + j / 3][(i % 3, j % 3)] = col[i];
        }
    }
    Some(inv)
}

/// `(legs, 1/L_c) => K̃ = [[A, B], [C, D]]` (module doc step 4): A = (u_1 u_2 u_3),
/// B = (a_1 a_2 a_3), C = (r_n × u_n)/L_c, D = (r_n × a_n)/L_c (r_n = S_n − c_p, m; C and D dimensionless).
#[inline(always)]
fn platform_blocks(legs: &Legs<'_>, il: f64) -> [M3; 4] {
    let (u, a, r) = (&legs.u, &legs.axis, &legs.r);
    let ru: [V3; 3] = std::array::from_fn(|n| r[n].cross(&u[n]) * il);
    let ra: [V3; 3] = std::array::from_fn(|n| r[n].cross(&a[n]) * il);
    [
        M3::from_columns(u),
        M3::from_columns(*a),
        M3::from_columns(&ru),
        M3::from_columns(&ra),
    ]
}

/// `(legs, c, F_p, M_p, 1/L_c) => (β, f, m̃)`: β_n = −c_n/(w_n·b_n) (N) and the platform rows
/// of K̃ (α, γ) = (f, m̃) with f = F_p − Σ β_n b_n (N), m̃ = (M_p − Σ β_n r_n × b_n)/L_c (N)
/// (module doc steps 3–4).
#[inline(always)]
fn platform_rhs(lg: &Legs<'_>, c: &[f64; 3], fp: &V3, mp: &V3, il: f64) -> ([f64; 3], V3, V3) {
    let beta = lg.beta(c);
    let mut f = *fp;
    let mut m = *mp;
    for n in 0..3 {
        f -= beta[n] * lg.b[n];
        m -= beta[n] * lg.rb[n];
    }
    (beta, f, m * il)
}

/// K̃⁻¹ for the one right-hand side of the ideal route ([`General::ideal`]): the Schur
/// factors A⁻¹, Y = C A⁻¹ and T = S⁻¹ with S = D − Y B (= D − C X), without X = A⁻¹ B, which
/// only pays when many right-hand sides are solved ([`BlockInverse::Schur`]):
/// γ = T (m̃ − Y f), α = A⁻¹ (f − B γ).
struct IdealSchur {
    ai: M3,
    y: M3,
    t: M3,
    /// The accepted bound of κ₁(K̃) (read by the tests).
    #[cfg_attr(not(test), allow(dead_code))]
    bound: f64,
}

impl IdealSchur {
    /// `([[A, B], [C, D]], ‖B‖₁, max_n ‖r_n‖₁/L_c) => factors`, `None` (the full route
    /// decides) unless the bound √3·‖A⁻¹‖₁ of κ₁(A) is at most [`SCHUR_COND_MAX`], S is
    /// invertible and the bound (√3 + c)(a + (a b + 1) t (c a + 1)) of κ₁(K̃) is at most
    /// [`BLOCK_COND_MAX`], with a = ‖A⁻¹‖₁, b = ‖B‖₁, t = ‖T‖₁ and c = √3·max_n ‖r_n‖₁/L_c
    /// (NaN fails). The bound is [`BlockInverse::norm1_bound`]'s with ‖X‖ ≤ ‖A⁻¹‖‖B‖,
    /// ‖Y‖ ≤ ‖C‖‖A⁻¹‖ and the column norms of K̃ bounded from the unit u_n, a_n
    /// (‖v‖₁ ≤ √3 for |v| = 1, ‖r × v‖₁ ≤ √3 |r| ≤ √3 ‖r‖₁): ‖A‖₁ ≤ √3, ‖C‖₁, ‖D‖₁ ≤ c,
    /// ‖K̃‖₁ ≤ √3 + c. So where it accepts, κ₁(K̃) ≤ [`BLOCK_COND_MAX`] and the full route
    /// accepts too.
    #[inline(always)]
    fn new(k: &[M3; 4], norm_b: f64, r_max: f64) -> Option<Self> {
        const SQRT3: f64 = 1.732_050_807_568_877_2;
        let [a, b, c, d] = k;
        let ai = inverse3_raw(a)?;
        let na = norm1(&ai);
        if !(SQRT3 * na <= SCHUR_COND_MAX) {
            return None;
        }
        let y = mul3(c, &ai);
        let t = inverse3_raw(&(d - mul3(&y, b)))?;
        let nc = SQRT3 * r_max;
        let bound = (SQRT3 + nc) * (na + (na * norm_b + 1.0) * norm1(&t) * (nc * na + 1.0));
        (bound <= BLOCK_COND_MAX).then_some(IdealSchur { ai, y, t, bound })
    }

    /// `(B, f, m̃) => α` of (α, γ) = K̃⁻¹ (f, m̃).
    #[inline(always)]
    fn alpha(&self, b: &M3, f: &V3, m: &V3) -> V3 {
        let gamma = mul3v(&self.t, &(m - mul3v(&self.y, f)));
        mul3v(&self.ai, &(f - mul3v(b, &gamma)))
    }
}

impl<'k> GeneralFrame<'k> {
    /// `(constants, per-leg terms) => frame`: K̃⁻¹ over the legs' right-hand sides and vectors.
    /// The singularity test κ₁(K̃) ≤ [`BLOCK_COND_MAX`] first takes the upper bound
    /// ‖K̃‖₁·[`BlockInverse::norm1_bound`]; only when that is above the threshold is the exact
    /// κ₁ formed from the explicit inverse (the same decision, and the exact κ₁ in the error).
    #[inline(always)]
    fn new(gen: &General, legs: &'k Legs<'k>) -> Result<GeneralFrame<'k>, RtError> {
        let il = gen.inv_lc;
        let k = platform_blocks(legs, il);
        let kinv = match schur_factors(&k) {
            Some(f) => f,
            None => match lu_inverse(&k) {
                Some(inv) => BlockInverse::Full(inv),
                None => return Err(singularity(&k, f64::INFINITY)),
            },
        };
        let bound = norm1_blocks(&k) * kinv.norm1_bound();
        if !(bound <= BLOCK_COND_MAX) {
            let cond = cond1_blocks(&k, &kinv.blocks());
            if !(cond <= BLOCK_COND_MAX) {
                return Err(singularity(&k, cond));
            }
        }
        Ok(GeneralFrame {
            legs,
            kinv,
            inv_lc: il,
        })
    }
}

/// `(K̃ = [[A, B], [C, D]], κ₁(K̃)) =>` which singularity K̃ is at: a constraint singularity
/// when the constraint wrenches alone are rank deficient (the Gram matrix of the γ columns
/// [a_n; r_n × a_n/L_c], its κ₁'s square root above [`BLOCK_COND_MAX`]), else type II.
#[cold]
#[inline(never)]
fn singularity(k: &[M3; 4], cond: f64) -> RtError {
    let gram = k[1].tr_mul(&k[1]) + k[3].tr_mul(&k[3]);
    let cc = inverse3(&gram).map_or(f64::INFINITY, |(_, c)| c.sqrt());
    if !(cc <= BLOCK_COND_MAX) {
        RtError::Constraint { cond: cc }
    } else {
        RtError::TypeII { cond }
    }
}

impl Structured for GeneralFrame<'_> {
    fn legs(&self) -> &Legs<'_> {
        self.legs
    }

    /// `(c, F_p, M_p) => (α, β, γ)`: β_n = −c_n/(w_n·b_n), then (α, γ) = K̃⁻¹ [F_p − Σ β b;
    /// (M_p − Σ β r × b)/L_c] (F_S,n = α_n u_n + β_n b_n + γ_n a_n). Linear in (c, F_p, M_p).
    #[inline(always)]
    fn coords(&self, c: &[f64; 3], fp: &V3, mp: &V3) -> Coords {
        let (beta, f, m) = platform_rhs(self.legs, c, fp, mp, self.inv_lc);
        let (alpha, gamma) = self.kinv.solve(&f, &m);
        Coords {
            al: alpha.into(),
            be: beta,
            ga: gamma.into(),
        }
    }

    /// [`Structured::axis_coords`] from K̃⁻¹ directly: U_j (unit c_j) has β_j = −1/(w_j·b_j)
    /// and (α, γ) = K̃⁻¹ [−β_j b_j; −β_j (r_j × b_j)/L_c] (one block solve each).
    #[inline]
    fn axis_coords(&self) -> [([f64; 3], [f64; 3]); 3] {
        let lg = self.legs;
        let il = self.inv_lc;
        std::array::from_fn(|j| {
            let f = lg.inv_wb[j] * lg.b[j];
            let m = (lg.inv_wb[j] * il) * lg.rb[j];
            let (al, ga) = self.kinv.solve(&f, &m);
            (al.into(), ga.into())
        })
    }

    /// [`Structured::moment_coords`] from K̃⁻¹ directly: (α, γ) = [Q; T] (M_p/L_c)
    /// ([`BlockInverse::moment_solve`]), β = 0.
    #[inline]
    fn moment_coords(&self, mp: &V3) -> ([f64; 3], [f64; 3]) {
        let (al, ga) = self.kinv.moment_solve(&(mp * self.inv_lc));
        (al.into(), ga.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;
    use crate::realtime::structured::Active;

    /// A task state (z, roll, pitch; rates; accelerations) near the tangent preset's home pose,
    /// moving with the parameter t (the tests' sample path).
    fn task_state(t: f64) -> State {
        State {
            pos: V3::new(0.45 + 0.02 * t.sin(), 0.08 * t.cos(), 0.1 * (2.0 * t).sin()),
            vel: V3::new(0.1 * t.cos(), -0.3 * t.sin(), 0.5),
            acc: V3::new(-0.4, 0.7 * t.cos(), -1.1),
        }
    }

    /// The tangent preset with tilted revolute axes, a full platform inertia and an offset
    /// platform COM (the tests' general robot).
    fn tilted() -> Robot {
        let mut tilted = preset("tsai-3rps").unwrap();
        for (n, a) in tilted.geometry.revolute_axes.iter_mut().enumerate() {
            *a = (*a + V3::new(0.03, -0.02, 0.04 + 0.02 * n as f64)).normalize();
        }
        tilted.platform.inertia[(0, 1)] = 0.004;
        tilted.platform.inertia[(1, 0)] = 0.004;
        tilted.platform.com = V3::new(0.01, -0.02, 0.015);
        tilted
    }

    #[test]
    fn reduced_block_from_the_unit_moments_equals_the_full_response() {
        // The reduced map built by linearity over U_j, V_k (taken from K̃⁻¹ directly) equals the
        // active block of the full map built by one block solve per joint, on the tangent
        // preset and on a variant with tilted axes and a full platform inertia.
        for robot in [preset("tsai-3rps").unwrap(), tilted()] {
            let lc = robot.geometry.characteristic_length();
            let gen = General::new(&robot, lc, 1e-3 * lc);
            for i in 0..8 {
                let t = 0.23 * i as f64;
                let st = task_state(t);
                let (pm, _) = gen.parasitic(&robot, &st, robot.parasitic_guess()).unwrap();
                let legs = Legs::from_axis_legs(&robot, &pm, &robot.load, &gen.basis);
                gen.check_reach(&robot, &legs).unwrap();
                let fr = GeneralFrame::new(&gen, &legs).unwrap();
                let law = FrictionLaw::from_velocities(&robot.friction, fr.joint_velocities());
                let full = Active::from_response(&fr.response(&law));
                let s_ideal = fr.coords(&legs.c0, &legs.fp, &legs.mp);
                let red = fr.reduced(&law, &s_ideal).active(&legs);
                let zs = full.z0a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let ys = full
                    .yc
                    .iter()
                    .flatten()
                    .fold(0.0_f64, |m, v| m.max(v.abs()));
                assert!(ys > 0.0);
                for r in 0..15 {
                    assert!((red.z0a[r] - full.z0a[r]).abs() <= 1e-13 * zs, "z0 row {r}");
                    for c in 0..6 {
                        let d = (red.yc[c][r] - full.yc[c][r]).abs();
                        assert!(d <= 1e-13 * ys, "Y ({r}, {c}): {d:e}");
                    }
                }
            }
        }
    }

    #[test]
    fn one_pass_legs_equal_the_lean_route() {
        // Legs::from_axis_legs (kinematics, wrenches and elimination in one pass) equals
        // Legs::build over the general lean kinematics (leg rotation matrices, vector ω and α),
        // and its axis moments and levers equal the cross-product forms
        // c_n = a·[m_b + m_r + (c_b − R_n) × f_b + (c_r − R_n) × f_r], w_n = a × d_n, on the
        // tilted-axes robot with a full platform inertia and a leg inertia with products.
        let mut robot = tilted();
        robot.rod.inertia[(0, 1)] = 0.001;
        robot.rod.inertia[(1, 0)] = 0.001;
        robot.base.inertia[(2, 1)] = 0.002;
        robot.base.inertia[(1, 2)] = 0.002;
        let lc = robot.geometry.characteristic_length();
        let gen = General::new(&robot, lc, 1e-3 * lc);
        let axes = robot.geometry.revolute_axes;
        for i in 0..8 {
            let st = task_state(0.37 * i as f64);
            let (pm, _) = gen.parasitic(&robot, &st, robot.parasitic_guess()).unwrap();
            let one = Legs::from_axis_legs(&robot, &pm, &robot.load, &gen.basis);
            gen.check_reach(&robot, &one).unwrap();
            let mut kin = crate::realtime::kin::Lean::default();
            crate::realtime::kin::lean_general_motion(&robot, &pm, &mut kin);
            let lean = Legs::build(&robot, &kin, &robot.load, &axes, &gen.basis);
            let d = |a: &[V3; 3], b: &[V3; 3]| (0..3).map(|n| (a[n] - b[n]).amax()).sum::<f64>();
            let ds = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|n| (a[n] - b[n]).abs()).sum::<f64>();
            let e = d(&one.u, &lean.u)
                + d(&one.b, &lean.b)
                + d(&one.t, &lean.t)
                + d(&one.r, &lean.r)
                + d(&one.rb, &lean.rb)
                + d(&one.s, &lean.s)
                + d(&one.cb, &lean.cb)
                + d(&one.cr, &lean.cr)
                + d(&one.wl, &lean.wl)
                + ds(&one.qd, &lean.qd)
                + ds(&one.rho, &lean.rho);
            assert!(e < 1e-13, "{i}: kinematics {e:e}");
            let f = d(&one.fb, &lean.fb)
                + d(&one.mb, &lean.mb)
                + d(&one.fr, &lean.fr)
                + d(&one.mr, &lean.mr)
                + ds(&one.c0, &lean.c0)
                + ds(&one.inv_wb, &lean.inv_wb)
                + (one.fp - lean.fp).amax()
                + (one.mp - lean.mp).amax()
                + (one.wp - lean.wp).amax();
            assert!(f < 1e-11, "{i}: wrenches {f:e}");
            for n in 0..3 {
                let (a, rn) = (axes[n], robot.geometry.base_joints[n]);
                let c = (one.mb[n]
                    + one.mr[n]
                    + (one.cb[n] - rn).cross(&one.fb[n])
                    + (one.cr[n] - rn).cross(&one.fr[n]))
                .dot(&a);
                assert!(
                    (one.c0[n] - c).abs() <= 1e-12 * c.abs().max(1.0),
                    "{i} c0[{n}]"
                );
                let w = a.cross(&(one.s[n] - rn));
                let iwb = 1.0 / w.dot(&one.b[n]);
                assert!(
                    (one.inv_wb[n] - iwb).abs() <= 1e-13 * iwb.abs(),
                    "{i} wb[{n}]"
                );
            }
        }
    }

    #[test]
    fn closed_form_block_inverse_equals_the_general_one() {
        // The closed form's cofactor inverse of C_p = [h_x h_y ∂c/∂ψ] and its κ₁ equal the
        // general block inverse's (the parasitic columns of the whole Jacobian, non-dimensional
        // κ₁ of inverse3) along the sample path, on the tangent preset and tilted axes.
        for robot in [preset("tsai-3rps").unwrap(), tilted()] {
            let g = &robot.geometry;
            let lc = g.characteristic_length();
            let gen = General::new(&robot, lc, 1e-3 * lc);
            let cf = gen.closed.unwrap();
            for i in 0..8 {
                let st = task_state(0.41 * i as f64);
                let (_, p) = gen.parasitic(&robot, &st, robot.parasitic_guess()).unwrap();
                let (_, jac) = crate::kinematics::parasitic::constraints(g, &p);
                let (inv, cond) = cf.block_inverse(&jac.column(5).into_owned(), lc).unwrap();
                let reference = gen.block_inverse(&jac).unwrap();
                let nd = M3::from_fn(|i, j| jac[(i, gen.par[j])] / gen.par_scale[j]);
                let (_, c) = inverse3(&nd).unwrap();
                assert!((inv - reference).amax() <= 1e-13 * reference.amax(), "{i}");
                assert!((cond - c).abs() <= 1e-12 * c, "{i}: {cond} vs {c}");
            }
            assert!(cf.block_inverse(&V3::zeros(), lc).is_none());
        }
    }

    #[test]
    fn closed_form_path_equals_newton_path() {
        // The closed form certified by its residual (R s_n = R_z(ψ) M s_n) gives the pose and
        // platform motion Newton's path gives from a nearby guess.
        let robot = preset("tsai-3rps").unwrap();
        let lc = robot.geometry.characteristic_length();
        let closed = General::new(&robot, lc, 1e-3 * lc);
        assert!(closed.closed.is_some());
        let plain = General {
            closed: None,
            ..closed.clone()
        };
        for i in 0..12 {
            let t = 0.31 * i as f64;
            let st = task_state(t);
            let (a, pa) = closed
                .parasitic(&robot, &st, robot.parasitic_guess())
                .unwrap();
            let (b, pb) = plain
                .parasitic(&robot, &st, robot.parasitic_guess())
                .unwrap();
            for k in 0..6 {
                assert!((pa[k] - pb[k]).abs() < 1e-13, "{i} p[{k}]");
            }
            let d = (a.o2 - b.o2).amax()
                + (a.rot - b.rot).amax()
                + (0..3)
                    .map(|n| (a.joints[n] - b.joints[n]).amax())
                    .sum::<f64>()
                + (a.vel - b.vel).amax()
                + (a.acc - b.acc).amax()
                + (a.omega - b.omega).amax()
                + (a.alpha - b.alpha).amax();
            assert!(d < 1e-12, "{i}: {d:e}");
        }
    }

    #[test]
    fn ideal_route_equals_the_full_route() {
        // General::solve with friction and reactions off (General::ideal: the legs kept local,
        // IdealSchur) gives the full route's τ_ideal (GeneralFrame, finish; reactions on) to
        // round-off and the same error on every refused sample, over a scan of states that
        // reaches out of the workspace, on the tangent preset and on tilted axes; and it
        // refuses a non-finite result as the full route does.
        let ideal = crate::realtime::Options {
            friction: false,
            reactions: false,
        };
        let full = crate::realtime::Options {
            friction: false,
            reactions: true,
        };
        for robot in [preset("tsai-3rps").unwrap(), tilted()] {
            let lc = robot.geometry.characteristic_length();
            let gen = General::new(&robot, lc, 1e-3 * lc);
            let (mut ok, mut refused) = (0, 0);
            for i in 0..400 {
                let t = 0.173 * i as f64;
                let mut st = task_state(t);
                // Every other sample far out (z, roll, pitch up to ±0.3 m, ±0.9 rad more).
                let far = (i % 2) as f64;
                st.pos.x += (0.02 + 0.3 * far) * (0.31 * t).sin();
                st.pos.y += (0.1 + 0.8 * far) * (0.23 * t).sin();
                st.pos.z += (0.1 + 0.8 * far) * (0.19 * t).cos();
                let guess = robot.parasitic_guess();
                let (mut a, mut b) = (Output::default(), Output::default());
                let ra = gen.solve(&robot, &ideal, &st, guess, &robot.load, &mut a);
                let rb = gen.solve(&robot, &full, &st, guess, &robot.load, &mut b);
                assert_eq!(ra, rb, "{i}");
                if ra.is_ok() {
                    // The ideal route's bound of κ₁(K̃) bounds the exact κ₁ (and accepts here).
                    let (pm, _) = gen.parasitic(&robot, &st, guess).unwrap();
                    let legs = Legs::from_axis_legs(&robot, &pm, &robot.load, &gen.basis);
                    let k = platform_blocks(&legs, gen.inv_lc);
                    let l1 = |v: &V3| v.x.abs() + v.y.abs() + v.z.abs();
                    let r_max = legs.r.iter().map(l1).fold(0.0, f64::max) * gen.inv_lc;
                    let fac = IdealSchur::new(&k, gen.norm_b, r_max).unwrap();
                    let exact = cond1_blocks(&k, &schur_inverse(&k).unwrap());
                    assert!(
                        fac.bound >= exact && fac.bound < 1e3 * exact,
                        "{i}: {exact:e}"
                    );
                    let d = (a.tau_ideal - b.tau_ideal).amax();
                    assert!(d <= 1e-12 * b.tau_ideal.amax().max(1.0), "{i}: {d:e}");
                    assert_eq!(a.tau, a.tau_ideal);
                    assert_eq!(a.status, b.status);
                    assert_eq!(a.pose, b.pose);
                    ok += 1;
                } else {
                    refused += 1;
                }
            }
            assert!(ok > 150 && refused > 20, "{ok} solved, {refused} refused");
            let mut heavy = robot.load.clone();
            heavy.force.z = f64::INFINITY;
            let st = task_state(0.3);
            let mut a = Output::default();
            let r = gen.solve(&robot, &ideal, &st, robot.parasitic_guess(), &heavy, &mut a);
            assert_eq!(r, Err(RtError::NonFinite));
        }
    }

    #[test]
    fn combined_reach_test_equals_the_per_leg_checks() {
        // check_reach (the three legs' checks taken together, reach_error on failure) returns
        // what check_leg in leg order, then Legs::check, return: leg lengths at, below and
        // above ρ_min, infinite and NaN, q at and just beyond the stroke's ends, with and
        // without a stroke, in every leg.
        let base = preset("tsai-3rps").unwrap();
        let lc = base.geometry.characteristic_length();
        let gen = General::new(&base, lc, 1e-3 * lc);
        let (pm, _) = gen
            .parasitic(&base, &task_state(0.2), base.parasitic_guess())
            .unwrap();
        let mut legs = Legs::from_axis_legs(&base, &pm, &base.load, &gen.basis);
        let home = legs.rho;
        let l0 = base.geometry.zero_lengths;
        let q: [f64; 3] = std::array::from_fn(|n| home[n] - l0[n]);
        let (lo, hi) = (
            q.iter().fold(1.0, |m: f64, &v| m.min(v)) - 0.05,
            q[0].max(q[1]).max(q[2]) + 0.05,
        );
        for stroke in [Some([lo, hi]), None] {
            let mut robot = base.clone();
            robot.geometry.stroke = stroke;
            let g = &robot.geometry;
            let eps = 1e-12;
            let mut values = vec![gen.min_rho, gen.min_rho * (1.0 + eps), 0.5 * gen.min_rho];
            values.extend([f64::INFINITY, f64::NAN, -1.0, 0.0]);
            for n in 0..3 {
                for q in [lo, hi, lo - eps, hi + eps, 0.5 * (lo + hi)] {
                    values.push(l0[n] + q);
                }
            }
            let mut checked = 0;
            for n in 0..3 {
                for &v in &values {
                    legs.rho = home;
                    legs.rho[n] = v;
                    let mut reference = Ok(());
                    for m in 0..3 {
                        let (rho, q) = (legs.rho[m], legs.rho[m] - l0[m]);
                        if let Err(e) = check_leg(m, rho, q, gen.min_rho, g.stroke) {
                            reference = Err(RtError::Reach(e));
                            break;
                        }
                    }
                    let reference = reference.and_then(|_| legs.check());
                    let got = gen.check_reach(&robot, &legs);
                    // NaN payloads compare unequal: compare the formatted errors.
                    assert_eq!(
                        format!("{got:?}"),
                        format!("{reference:?}"),
                        "leg {n}, ρ {v}"
                    );
                    checked += reference.is_err() as usize;
                }
            }
            assert!(checked >= 15, "{checked}");
        }
    }

    #[test]
    fn schur_and_lu_inverses_agree() {
        // A random-ish well-conditioned K̃: both routes give K̃⁻¹ to round-off.
        let m = |o: f64| M3::from_fn(|i, j| ((i * 3 + j) as f64 * 0.7 + o).sin());
        let k = [
            m(0.1) + M3::identity() * 2.0,
            m(1.3),
            m(2.9),
            m(4.1) + M3::identity(),
        ];
        let s = schur_inverse(&k).unwrap();
        let l = lu_inverse(&k).unwrap();
        let cond = cond1_blocks(&k, &s);
        let size = l.iter().map(|b| b.amax()).fold(0.0, f64::max);
        for b in 0..4 {
            let d = (s[b] - l[b]).amax();
            assert!(d < 1e-14 * cond * size, "block {b}: {d:e} (κ₁ {cond:e})");
        }
        // K̃ K̃⁻¹ = I.
        let i00 = k[0] * s[0] + k[1] * s[2];
        let i01 = k[0] * s[1] + k[1] * s[3];
        let e = (i00 - M3::identity()).amax().max(i01.amax());
        assert!(e < 1e-14 * cond, "{e:e}");
        assert!(cond1_blocks(&k, &s) >= 1.0);
        // The factored solve equals the explicit inverse's, and the cheap bound on ‖K̃⁻¹‖₁
        // (the singularity test's first step) is an upper bound, and not a loose one here.
        let fac = schur_factors(&k).unwrap();
        let full = BlockInverse::Full(s);
        let (f, m) = (V3::new(0.3, -1.2, 0.7), V3::new(-0.4, 0.9, 2.1));
        let ((a1, g1), (a2, g2)) = (fac.solve(&f, &m), full.solve(&f, &m));
        assert!((a1 - a2).amax().max((g1 - g2).amax()) < 1e-14 * cond * size);
        let ((a1, g1), (a2, g2)) = (fac.moment_solve(&m), full.moment_solve(&m));
        assert!((a1 - a2).amax().max((g1 - g2).amax()) < 1e-14 * cond * size);
        let (a3, g3) = full.solve(&V3::zeros(), &m);
        assert!((a1 - a3).amax().max((g1 - g3).amax()) < 1e-14 * cond * size);
        // The ideal route's factors give the same α, and accept a K̃ this well conditioned.
        let r_max = norm1(&k[2]).max(norm1(&k[3]));
        let ideal = IdealSchur::new(&k, norm1(&k[1]), r_max).unwrap();
        let a4 = ideal.alpha(&k[1], &f, &m);
        let (a5, _) = fac.solve(&f, &m);
        assert!((a4 - a5).amax() < 1e-14 * cond * size);
        let exact = norm1_blocks(&s);
        assert_eq!(full.norm1_bound(), exact);
        assert!(fac.norm1_bound() >= exact && fac.norm1_bound() < 20.0 * exact);
        // A NaN entry never passes the test.
        let mut kn = k;
        kn[3][(1, 2)] = f64::NAN;
        assert!(norm1_blocks(&kn).is_nan());
        assert!(schur_factors(&kn).is_none_or(|f| f.norm1_bound().is_nan()));
        // A singular actuation block: no Schur route, LU still inverts K̃.
        let mut k2 = k;
        k2[0].set_column(2, &k2[0].column(0).into_owned());
        assert!(schur_inverse(&k2).is_none());
        assert!(IdealSchur::new(&k2, norm1(&k2[1]), r_max).is_none());
        assert!(IdealSchur::new(&kn, norm1(&kn[1]), r_max).is_none());
        assert!(IdealSchur::new(&k, norm1(&k[1]), f64::NAN).is_none());
        let l2 = lu_inverse(&k2).unwrap();
        let i2 = k2[0] * l2[0] + k2[1] * l2[2];
        assert!((i2 - M3::identity()).amax() < 1e-12);
    }
}
