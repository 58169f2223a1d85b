//! The general structured real-time path (docs/model.md §6, §7, §10): any revolute axes, any
//! three task coordinates. `(X, Ẋ, Ẍ, guess) => τ_ideal, τ, normals, loads, reactions` with no
//! heap allocation, equal to the dense reference path ([`crate::dynamics::solve::solve_sample_general`])
//! to round-off.
//!
//! 1. **Parasitic solve** (docs/model.md §10): for task coordinates (z, roll, pitch) with axes
//!    that fix x and y (the tangent layout among them) x, y, yaw in closed form
//!    ([`crate::kinematics::parasitic::XyYaw`], the root nearer the guess), which Newton then
//!    only confirms (0 steps at a round-off residual) or polishes; otherwise Newton on
//!    c_n = (O2 + R s_n − R_n)·a_n = 0 over
//!    the three parasitic coordinates from the given guess, with the 3 × 3 block inverted by
//!    cofactors; its non-dimensional (angle columns / L_c) 1-norm condition above
//!    [`PARAMETRISATION_COND_MAX`] is a singular parametrisation. Rates ṗ = (∂p/∂X) Ẋ and
//!    accelerations from C p̈ + b = 0 as in [`crate::kinematics::parasitic::solve`].
//! 2. **Lean kinematics** of the full state ([`super::kin::lean_general_motion`], each leg
//!    turning about its axis); type-I checks.
//! 3. **Elimination per leg** as in the ŷ path of `solver.rs` with ŷ replaced by a_n: writing
//!    F_S,n = α_n u_n + β_n b_n + γ_n a_n with b_n = a_n × u_n, the leg's moment balance about
//!    its axis gives β_n = −c_n/(w_n·b_n), w_n = a_n × d_n,
//!    c_n = a_n·[m_b + m_r + (c_b − R_n) × f_b + (c_r − R_n) × f_r]; τ_n = t_n·F_P with
//!    t_n = (u_n − (u_n·a_n) a_n)/(1 − (u_n·a_n)²) the dual of u_n in the basis (b_n, a_n, u_n).
//! 4. **Platform**: the six equations Σ F_S = F_p, Σ r_n × F_S = M_p in (α_1..3, γ_1..3) are one
//!    6 × 6 system K (columns [u_n; r_n × u_n/L_c] and [a_n; r_n × a_n/L_c]: the actuation and
//!    constraint wrenches of the legs). No block triangularity survives general axes; K⁻¹ is
//!    formed once per sample (LU with partial pivoting) and applied to every right-hand side.
//!    κ₁(K) above [`BLOCK_COND_MAX`] is a singularity: a constraint singularity when the three
//!    constraint wrenches alone are rank deficient, else type II.
//! 5. **Friction**: the shared driver ([`super::structured::finish`]): the same chord / Newton
//!    fixed point on the six revolute and spherical normals, the same fallbacks.

use super::common::{inverse3, Lu, Output, RtError, BLOCK_COND_MAX, M6};
use super::kin::{lean_general_motion, Lean, PlatformMotion};
use super::structured::{finish, Coords, Legs, Structured};
use crate::friction::coupled::LinearResponse;
use crate::friction::model::FrictionLaw;
use crate::kinematics::parasitic::{
    acceleration_rhs_from, constraints_from, newton, platform_joints, task_state_with,
    ParasiticError, XyYaw,
};
use crate::kinematics::pose::{angular_motion_with, AngleTrig};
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
        let mut pm = PlatformMotion::default();
        let pose = self.parasitic(robot, state, guess, &mut pm)?;
        let mut kin = Lean::default();
        lean_general_motion(robot, &pm, &mut kin);
        for (n, l) in kin.legs.iter().enumerate() {
            check_leg(n, l.rho, l.q, self.min_rho, robot.geometry.stroke)
                .map_err(RtError::Reach)?;
        }
        // Built in place (no `Result` around the large struct), then checked.
        let legs = Legs::build(
            robot,
            &kin,
            load,
            &robot.geometry.revolute_axes,
            &self.basis,
        );
        legs.check()?;
        let fr = GeneralFrame::new(self, &legs)?;
        finish(&fr, &robot.friction, options, out)?;
        out.pose = pose;
        Ok(())
    }

    /// `(X, Ẋ, Ẍ, guess) => p, and the platform's motion into pm` (module doc, step 1: R, R s_n,
    /// v, a, ω, α at p); errors are [`RtError::Parametrisation`] (or [`RtError::NonFinite`]),
    /// pm then unspecified.
    /// The sines and cosines of the angles are computed once and again only for the parasitic
    /// angles Newton moves; R s_n of the last Newton evaluation serves the accelerations and
    /// the leg kinematics.
    #[inline]
    pub(super) fn parasitic(
        &self,
        robot: &Robot,
        state: &State,
        guess: [f64; 3],
        pm: &mut PlatformMotion,
    ) -> Result<[f64; 6], RtError> {
        let g = &robot.geometry;
        let (par, lc) = (&self.par, self.lc);
        let (mut p, mut v, mut a) =
            task_state_with(&self.map, par, state, guess).map_err(|_| RtError::NonFinite)?;
        let singular = |cond: f64| RtError::Parametrisation(ParasiticError::Singular { cond });
        let mut trig = AngleTrig::new(&p);
        // The closed form where it applies (a failure leaves the guess to Newton); Newton then
        // only confirms its residual (0 steps) or polishes it.
        if let Some(cf) = &self.closed {
            cf.solve(g, &mut p, &mut trig);
        }
        let (mut rot, mut e, mut r) = (M3::zeros(), M3::zeros(), [V3::zeros(); 3]);
        let (_, jac, _) = newton(
            &mut p,
            par,
            lc,
            |p| {
                trig.update(p);
                (rot, e) = (trig.rotation(), trig.rate_matrix());
                r = platform_joints(g, &rot);
                constraints_from(g, p, &r, &e)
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
        let inv = self.block_inverse(&jac).map_err(singular)?;
        // ṗ_par = −C_p⁻¹ C_t ṗ_t.
        let mut ct_v = V3::zeros();
        for n in 0..3 {
            for &k in &self.task_idx {
                ct_v[n] += jac[(n, k)] * v[k];
            }
        }
        let vp = -(inv * ct_v);
        for j in 0..3 {
            v[par[j]] = vp[j];
        }
        // C p̈ = −b with b_n = a_n·((Ė ȧ) × r_n + ω × (ω × r_n)).
        let (omega, edot) = angular_motion_with(&e, &V3::new(v[3], v[4], v[5]), &V3::zeros());
        let rhs = acceleration_rhs_from(g, &self.task_idx, &r, &omega, &edot, &a, &jac);
        let ap = inv * rhs;
        for j in 0..3 {
            a[par[j]] = ap[j];
        }
        if !p.iter().chain(&v).chain(&a).all(|x| x.is_finite()) {
            return Err(RtError::NonFinite);
        }
        // α = E ä + Ė ȧ.
        *pm = PlatformMotion {
            o2: V3::new(p[0], p[1], p[2]),
            rot,
            joints: r,
            vel: V3::new(v[0], v[1], v[2]),
            acc: V3::new(a[0], a[1], a[2]),
            omega,
            alpha: e * V3::new(a[3], a[4], a[5]) + edot,
        };
        Ok(p)
    }

    /// `C => C_p⁻¹` (the parasitic columns), or the non-dimensional κ₁ when above
    /// [`PARASITIC_COND_MAX`] (∞ if exactly singular).
    #[inline]
    fn block_inverse(&self, jac: &nalgebra::SMatrix<f64, 3, 6>) -> Result<M3, f64> {
        let nd = M3::from_fn(|i, j| jac[(i, self.par[j])] / self.par_scale[j]);
        match inverse3(&nd) {
            // C_p = C̃_p·D with D = diag(scale): C_p⁻¹ = D⁻¹ C̃_p⁻¹.
            Some((inv, cond)) if cond <= PARASITIC_COND_MAX => {
                Ok(M3::from_fn(|i, j| inv[(i, j)] / self.par_scale[i]))
            }
            Some((_, cond)) => Err(cond),
            None => Err(f64::INFINITY),
        }
    }

    /// `(robot, X, Ẋ, Ẍ, guess) => z(N) = z0 + Y·N` at the sample (diagnostics and tests; the
    /// map [`crate::dynamics::solve::friction_response`] builds densely).
    pub(super) fn response(
        &self,
        robot: &Robot,
        state: &State,
        guess: [f64; 3],
    ) -> Result<LinearResponse, RtError> {
        let mut pm = PlatformMotion::default();
        self.parasitic(robot, state, guess, &mut pm)?;
        let mut kin = Lean::default();
        lean_general_motion(robot, &pm, &mut kin);
        let legs = Legs::build(
            robot,
            &kin,
            &robot.load,
            &robot.geometry.revolute_axes,
            &self.basis,
        );
        legs.check()?;
        let fr = GeneralFrame::new(self, &legs)?;
        let law = FrictionLaw::from_velocities(&robot.friction, fr.joint_velocities());
        Ok(fr.response(&law))
    }
}

/// One sample's block system for any axes (module doc, steps 3–4): the shared per-leg terms
/// and K̃⁻¹ in 3 × 3 blocks.
struct GeneralFrame<'k> {
    legs: &'k Legs<'k>,
    /// K̃⁻¹ = [[P, Q], [R, T]]: α = P f + Q m̃, γ = R f + T m̃ (f the force rows, m̃ the moment
    /// rows / L_c).
    kinv: [M3; 4],
    inv_lc: f64,
}

/// Largest κ₁ of the actuation block A = [u_1 u_2 u_3] for which K̃⁻¹ is formed by its Schur
/// complement (module doc, step 4); above it (legs nearly coplanar in direction) by LU.
pub const SCHUR_COND_MAX: f64 = 1e4;

/// ‖·‖₁ of a 3 × 3 matrix (largest column sum) as the three column sums.
#[inline]
fn col_sums(m: &M3) -> [f64; 3] {
    std::array::from_fn(|j| m[(0, j)].abs() + m[(1, j)].abs() + m[(2, j)].abs())
}

/// κ₁ of K̃ = [[A, B], [C, D]] given K̃⁻¹ = [[P, Q], [R, T]].
#[inline]
fn cond1_blocks(k: &[M3; 4], inv: &[M3; 4]) -> f64 {
    let norm = |b: &[M3; 4]| {
        let (l0, l1) = (col_sums(&b[0]), col_sums(&b[2]));
        let (r0, r1) = (col_sums(&b[1]), col_sums(&b[3]));
        (0..3)
            .map(|j| (l0[j] + l1[j]).max(r0[j] + r1[j]))
            .fold(0.0, f64::max)
    };
    norm(k) * norm(inv)
}

/// `[[A, B], [C, D]] => [[P, Q], [R, T]]` = K̃⁻¹ by the Schur complement S = D − C A⁻¹ B:
/// P = A⁻¹ + A⁻¹B S⁻¹ C A⁻¹, Q = −A⁻¹B S⁻¹, R = −S⁻¹ C A⁻¹, T = S⁻¹ (3 × 3 cofactor inverses
/// only). `None` when κ₁(A) > [`SCHUR_COND_MAX`] or S is exactly singular.
#[inline]
fn schur_inverse(k: &[M3; 4]) -> Option<[M3; 4]> {
    let [a, b, c, d] = k;
    let (ai, ca) = inverse3(a)?;
    if !(ca <= SCHUR_COND_MAX) {
        return None;
    }
    let x = ai * b;
    let y = c * ai;
    let (si, _) = inverse3(&(d - c * x))?;
    let xs = x * si;
    Some([ai + xs * y, -xs, -(si * y), si])
}

/// `[[A, B], [C, D]] => K̃⁻¹` by LU with partial pivoting of the 6 × 6 (the fallback of
/// [`schur_inverse`]); `None` for a zero pivot.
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

impl<'k> GeneralFrame<'k> {
    /// `(constants, per-leg terms) => frame`: K̃⁻¹ over the legs' right-hand sides and vectors.
    #[inline(always)]
    fn new(gen: &General, legs: &'k Legs<'k>) -> Result<GeneralFrame<'k>, RtError> {
        let il = gen.inv_lc;
        let mut k = [M3::zeros(); 4];
        for n in 0..3 {
            let (u, a, r) = (legs.u[n], legs.axis[n], legs.r[n]);
            k[0].set_column(n, &u);
            k[1].set_column(n, &a);
            k[2].set_column(n, &(r.cross(&u) * il));
            k[3].set_column(n, &(r.cross(&a) * il));
        }
        let kinv = schur_inverse(&k).or_else(|| lu_inverse(&k));
        let cond = kinv
            .as_ref()
            .map_or(f64::INFINITY, |inv| cond1_blocks(&k, inv));
        if !(cond <= BLOCK_COND_MAX) {
            // Which singularity: the constraint wrenches alone (Gram matrix of the γ columns
            // [a_n; r_n × a_n/L_c]), else the actuation (type II).
            let gram = k[1].tr_mul(&k[1]) + k[3].tr_mul(&k[3]);
            let cc = inverse3(&gram).map_or(f64::INFINITY, |(_, c)| c.sqrt());
            return Err(if !(cc <= BLOCK_COND_MAX) {
                RtError::Constraint { cond: cc }
            } else {
                RtError::TypeII { cond }
            });
        }
        Ok(GeneralFrame {
            legs,
            kinv: kinv.unwrap_or([M3::zeros(); 4]),
            inv_lc: il,
        })
    }
}

impl Structured for GeneralFrame<'_> {
    fn legs(&self) -> &Legs<'_> {
        self.legs
    }

    /// `(c, F_p, M_p) => (α, β, γ)`: β_n = −c_n/(w_n·b_n), then (α, γ) = K̃⁻¹ [F_p − Σ β b;
    /// (M_p − Σ β r × b)/L_c] (F_S,n = α_n u_n + β_n b_n + γ_n a_n). Linear in (c, F_p, M_p).
    #[inline]
    fn coords(&self, c: &[f64; 3], fp: &V3, mp: &V3) -> Coords {
        let lg = self.legs;
        let beta = lg.beta(c);
        let mut f = *fp;
        let mut m = *mp;
        for n in 0..3 {
            f -= beta[n] * lg.b[n];
            m -= beta[n] * lg.rb[n];
        }
        let m = m * self.inv_lc;
        let [p, q, r, t] = &self.kinv;
        Coords {
            al: (p * f + q * m).into(),
            be: beta,
            ga: (r * f + t * m).into(),
        }
    }

    /// The basis of [`Structured::unit_coords`] from K̃⁻¹ directly: V_k (unit M_p,k) has β = 0
    /// and (α, γ) = column k of [Q; T] divided by L_c (no product); U_j (unit c_j) has
    /// β_j = −1/(w_j·b_j) and (α, γ) = K̃⁻¹ [−β_j b_j; −β_j (r_j × b_j)/L_c] (one product).
    #[inline]
    fn unit_coords(&self) -> [([f64; 3], [f64; 3]); 6] {
        let lg = self.legs;
        let il = self.inv_lc;
        let [p, q, r, t] = &self.kinv;
        std::array::from_fn(|i| {
            let (al, ga) = if i < 3 {
                let f = lg.inv_wb[i] * lg.b[i];
                let m = (lg.inv_wb[i] * il) * lg.rb[i];
                (p * f + q * m, r * f + t * m)
            } else {
                (q.column(i - 3) * il, t.column(i - 3) * il)
            };
            (al.into(), ga.into())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;
    use crate::realtime::structured::Active;

    #[test]
    fn reduced_block_from_the_unit_moments_equals_the_full_response() {
        // The reduced map built by linearity over U_j, V_k (taken from K̃⁻¹ directly) equals the
        // active block of the full map built by one block solve per joint, on the tangent
        // preset and on a variant with tilted axes and a full platform inertia.
        let mut tilted = preset("tsai-3rps").unwrap();
        for (n, a) in tilted.geometry.revolute_axes.iter_mut().enumerate() {
            *a = (*a + V3::new(0.03, -0.02, 0.04 + 0.02 * n as f64)).normalize();
        }
        tilted.platform.inertia[(0, 1)] = 0.004;
        tilted.platform.inertia[(1, 0)] = 0.004;
        tilted.platform.com = V3::new(0.01, -0.02, 0.015);
        for robot in [preset("tsai-3rps").unwrap(), tilted] {
            let lc = robot.geometry.characteristic_length();
            let gen = General::new(&robot, lc, 1e-3 * lc);
            for i in 0..8 {
                let t = 0.23 * i as f64;
                let st = State {
                    pos: V3::new(0.45 + 0.02 * t.sin(), 0.08 * t.cos(), 0.1 * (2.0 * t).sin()),
                    vel: V3::new(0.1 * t.cos(), -0.3 * t.sin(), 0.5),
                    acc: V3::new(-0.4, 0.7 * t.cos(), -1.1),
                };
                let mut pm = PlatformMotion::default();
                gen.parasitic(&robot, &st, robot.parasitic_guess(), &mut pm)
                    .unwrap();
                let mut kin = Lean::default();
                lean_general_motion(&robot, &pm, &mut kin);
                let axes = robot.geometry.revolute_axes;
                let legs = Legs::build(&robot, &kin, &robot.load, &axes, &gen.basis);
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
        // A singular actuation block: no Schur route, LU still inverts K̃.
        let mut k2 = k;
        k2[0].set_column(2, &k2[0].column(0).into_owned());
        assert!(schur_inverse(&k2).is_none());
        let l2 = lu_inverse(&k2).unwrap();
        let i2 = k2[0] * l2[0] + k2[1] * l2[2];
        assert!((i2 - M3::identity()).amax() < 1e-12);
    }
}
