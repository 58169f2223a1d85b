//! The general structured real-time path (docs/model.md §6, §7, §10): any revolute axes, any
//! three task coordinates. `(X, Ẋ, Ẍ, guess) => τ_ideal, τ, normals, loads, reactions` with no
//! heap allocation, equal to the dense reference path ([`crate::dynamics::solve::solve_sample_general`])
//! to round-off.
//!
//! 1. **Parasitic solve** (docs/model.md §10): Newton on c_n = (O2 + R s_n − R_n)·a_n = 0 over
//!    the three parasitic coordinates from the given guess, with the 3 × 3 block inverted by
//!    cofactors; its non-dimensional (angle columns / L_c) 1-norm condition above
//!    [`PARAMETRISATION_COND_MAX`] is a singular parametrisation. Rates ṗ = (∂p/∂X) Ẋ and
//!    accelerations from C p̈ + b = 0 as in [`crate::kinematics::parasitic::solve`].
//! 2. **Lean kinematics** of the full state ([`super::kin::lean_general_into`]); type-I checks.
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
use super::kin::{lean_general_into, Lean};
use super::structured::{finish, Legs, Structured};
use crate::friction::coupled::LinearResponse;
use crate::friction::model::FrictionLaw;
use crate::kinematics::parasitic::{
    acceleration_rhs, constraints, newton, task_state, ParasiticError,
};
use crate::kinematics::pose::{FullState, TaskCoordinates};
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
    /// The task coordinates.
    task: TaskCoordinates,
    /// Divisor of each parasitic column for the non-dimensional block: L_c for angles, 1 m.
    par_scale: [f64; 3],
    /// L_c (m), its inverse, ρ_min (m).
    lc: f64,
    inv_lc: f64,
    min_rho: f64,
    /// In-plane basis (e1, e2) of each leg plane (normal a_n), for the revolute normal.
    basis: [(V3, V3); 3],
}

impl General {
    /// `(robot, L_c, ρ_min) => constants`.
    pub(super) fn new(robot: &Robot, lc: f64, min_rho: f64) -> Self {
        let task = robot.task_coordinates();
        let par = task.parasitic_indices();
        General {
            task_idx: task.task_indices(),
            par,
            task,
            par_scale: par.map(|k| if k >= 3 { lc } else { 1.0 }),
            lc,
            inv_lc: 1.0 / lc,
            min_rho,
            basis: robot.geometry.revolute_axes.map(|a| leg_plane_basis(&a)),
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
        let full = self.parasitic(robot, state, guess)?;
        let mut kin = Lean::default();
        lean_general_into(robot, &full, &mut kin);
        for (n, l) in kin.legs.iter().enumerate() {
            check_leg(n, l.rho, l.q, self.min_rho, robot.geometry.stroke)
                .map_err(RtError::Reach)?;
        }
        let fr = GeneralFrame::new(self, robot, &kin, load)?;
        finish(&fr, &robot.friction, options, out)?;
        out.pose = full.pos;
        Ok(())
    }

    /// `(X, Ẋ, Ẍ, guess) => p, ṗ, p̈` (module doc, step 1); errors are
    /// [`RtError::Parametrisation`] (or [`RtError::NonFinite`]).
    pub(super) fn parasitic(
        &self,
        robot: &Robot,
        state: &State,
        guess: [f64; 3],
    ) -> Result<FullState, RtError> {
        let g = &robot.geometry;
        let (par, lc) = (&self.par, self.lc);
        let (mut p, mut v, mut a) =
            task_state(self.task, state, guess).map_err(|_| RtError::NonFinite)?;
        let singular = |cond: f64| RtError::Parametrisation(ParasiticError::Singular { cond });
        let (_, jac, _) = newton(
            &mut p,
            par,
            lc,
            |p| constraints(g, p),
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
        let rhs = acceleration_rhs(g, &self.task_idx, &p, &v, &a, &jac);
        let ap = inv * rhs;
        for j in 0..3 {
            a[par[j]] = ap[j];
        }
        if !p.iter().chain(&v).chain(&a).all(|x| x.is_finite()) {
            return Err(RtError::NonFinite);
        }
        Ok(FullState {
            pos: p,
            vel: v,
            acc: a,
        })
    }

    /// `C => C_p⁻¹` (the parasitic columns), or the non-dimensional κ₁ when above
    /// [`PARASITIC_COND_MAX`] (∞ if exactly singular).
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
        let full = self.parasitic(robot, state, guess)?;
        let mut kin = Lean::default();
        lean_general_into(robot, &full, &mut kin);
        let fr = GeneralFrame::new(self, robot, &kin, &robot.load)?;
        let law = FrictionLaw::from_velocities(&robot.friction, fr.joint_velocities());
        Ok(fr.response(&law))
    }
}

/// One sample's block system for any axes (module doc, steps 3–4): the shared per-leg terms
/// and K̃⁻¹.
struct GeneralFrame<'k> {
    legs: Legs<'k>,
    /// K̃⁻¹ (rows α_1..3, γ_1..3; columns force rows, moment rows / L_c).
    kinv: M6,
    inv_lc: f64,
}

/// ‖A‖₁ of a 6 × 6 row-major array.
fn norm1_6(a: &M6) -> f64 {
    (0..6)
        .map(|j| (0..6).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

impl<'k> GeneralFrame<'k> {
    /// `(constants, robot, kinematics, load) => frame`: right-hand sides, per-leg vectors, K̃⁻¹.
    fn new(
        gen: &General,
        robot: &Robot,
        kin: &'k Lean,
        load: &Load,
    ) -> Result<GeneralFrame<'k>, RtError> {
        let legs = Legs::new(robot, kin, load, &robot.geometry.revolute_axes, &gen.basis)?;
        let il = gen.inv_lc;
        let mut k: M6 = [[0.0; 6]; 6];
        let mut gram = M3::zeros();
        let mut cw = [[0.0; 6]; 3];
        for n in 0..3 {
            let (u, a, r) = (legs.u[n], legs.axis[n], legs.r[n]);
            let (ru, ra) = (r.cross(&u), r.cross(&a));
            for i in 0..3 {
                k[i][n] = u[i];
                k[3 + i][n] = ru[i] * il;
                k[i][3 + n] = a[i];
                k[3 + i][3 + n] = ra[i] * il;
                cw[n][i] = a[i];
                cw[n][3 + i] = ra[i] * il;
            }
        }
        let lu = Lu::new(k);
        let kinv = lu.map(|lu| {
            let mut inv: M6 = [[0.0; 6]; 6];
            for j in 0..6 {
                let mut e = [0.0; 6];
                e[j] = 1.0;
                let col = lu.solve(&e);
                for i in 0..6 {
                    inv[i][j] = col[i];
                }
            }
            inv
        });
        let cond = kinv
            .as_ref()
            .map_or(f64::INFINITY, |inv| norm1_6(&k) * norm1_6(inv));
        if !(cond <= BLOCK_COND_MAX) {
            // Which singularity: the constraint wrenches alone (Gram matrix of the γ columns),
            // else the actuation (type II).
            for i in 0..3 {
                for j in 0..3 {
                    gram[(i, j)] = (0..6).map(|r| cw[i][r] * cw[j][r]).sum();
                }
            }
            let cc = inverse3(&gram).map_or(f64::INFINITY, |(_, c)| c.sqrt());
            return Err(if !(cc <= BLOCK_COND_MAX) {
                RtError::Constraint { cond: cc }
            } else {
                RtError::TypeII { cond }
            });
        }
        Ok(GeneralFrame {
            legs,
            kinv: kinv.unwrap_or([[0.0; 6]; 6]),
            inv_lc: il,
        })
    }
}

impl Structured for GeneralFrame<'_> {
    fn legs(&self) -> &Legs<'_> {
        &self.legs
    }

    /// `(c, F_p, M_p) => F_S,1..3`: β_n = −c_n/(w_n·b_n), then (α, γ) = K̃⁻¹ [F_p − Σ β b;
    /// (M_p − Σ β r × b)/L_c]; F_S,n = α_n u_n + β_n b_n + γ_n a_n. Linear in (c, F_p, M_p).
    #[inline]
    fn ball_forces(&self, c: &[f64; 3], fp: &V3, mp: &V3) -> [V3; 3] {
        let lg = &self.legs;
        let beta = lg.beta(c);
        let mut f = *fp;
        let mut m = *mp;
        for n in 0..3 {
            f -= beta[n] * lg.b[n];
            m -= beta[n] * lg.rb[n];
        }
        let rhs = [
            f.x,
            f.y,
            f.z,
            m.x * self.inv_lc,
            m.y * self.inv_lc,
            m.z * self.inv_lc,
        ];
        let mut x = [0.0; 6];
        for (i, row) in self.kinv.iter().enumerate() {
            let mut s = 0.0;
            for j in 0..6 {
                s += row[j] * rhs[j];
            }
            x[i] = s;
        }
        std::array::from_fn(|n| x[n] * lg.u[n] + beta[n] * lg.b[n] + x[3 + n] * lg.axis[n])
    }
}
