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
use super::structured::{finish, inertial_wrench, Reduced, Structured, ACTIVE, ACTIVE_ROWS};
use crate::dynamics::newton_euler::{LegReactions, Reactions};
use crate::friction::coupled::{LinearResponse, NormalComponents, Response};
use crate::friction::model::{FrictionLaw, JointVelocities};
use crate::friction::FrictionLoads;
use crate::kinematics::parasitic::{
    constraints, ParasiticError, CONSTRAINT_TOL, PARASITIC_MAX_ITER,
};
use crate::kinematics::pose::{angular_motion, rotation, FullState};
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
        let mut p = [0.0; 6];
        let mut v = [0.0; 6];
        let mut a = [0.0; 6];
        for (i, &(k, s, o)) in self.map.iter().enumerate() {
            p[k] = o + s * state.pos[i];
            v[k] = s * state.vel[i];
            a[k] = s * state.acc[i];
        }
        for j in 0..3 {
            p[par[j]] = guess[j];
        }
        if !p.iter().chain(&v).chain(&a).all(|x| x.is_finite()) {
            return Err(RtError::NonFinite);
        }
        let singular = |cond: f64| RtError::Parametrisation(ParasiticError::Singular { cond });
        let mut iterations = 0;
        let (mut c, mut jac) = constraints(g, &p);
        loop {
            let res = c.amax();
            if !res.is_finite() {
                return Err(RtError::NonFinite);
            }
            if res <= 1e-15 * lc.max(1.0) {
                break;
            }
            if iterations >= PARASITIC_MAX_ITER {
                if res <= CONSTRAINT_TOL {
                    break;
                }
                return Err(RtError::Parametrisation(ParasiticError::NotConverged {
                    residual: res,
                }));
            }
            let inv = self.block_inverse(&jac).map_err(singular)?;
            let dx = inv * c;
            for j in 0..3 {
                p[par[j]] -= dx[j];
            }
            iterations += 1;
            let prev = res;
            (c, jac) = constraints(g, &p);
            // At round-off Newton no longer halves the residual: stop there (below the
            // tolerance) instead of stepping on noise.
            if c.amax() > 0.5 * prev && c.amax() <= CONSTRAINT_TOL {
                break;
            }
        }
        let inv = self.block_inverse(&jac).map_err(singular)?;
        // ṗ_par = −C_p⁻¹ C_t ṗ_t.
        let mut ct_v = V3::zeros();
        let mut ct_a = V3::zeros();
        for n in 0..3 {
            for &k in &self.task_idx {
                ct_v[n] += jac[(n, k)] * v[k];
                ct_a[n] += jac[(n, k)] * a[k];
            }
        }
        let vp = -(inv * ct_v);
        for j in 0..3 {
            v[par[j]] = vp[j];
        }
        // C p̈ = −b with b_n = a_n·((Ė ȧ) × r_n + ω × (ω × r_n)).
        let rates = V3::new(v[3], v[4], v[5]);
        let (omega, edot) = angular_motion(p[4], p[5], &rates, &V3::zeros());
        let rot = rotation(p[3], p[4], p[5]);
        let mut rhs = V3::zeros();
        for n in 0..3 {
            let an = g.revolute_axes[n];
            let r = rot * g.platform_joints[n];
            let b = an.dot(&(edot.cross(&r) + omega.cross(&omega.cross(&r))));
            rhs[n] = -(b + ct_a[n]);
        }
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

/// One sample's block system for any axes (module doc, steps 3–4).
struct GeneralFrame<'k> {
    kin: &'k Lean,
    /// R_n, m; a_n; in-plane basis of a_n.
    rn: [V3; 3],
    axis: [V3; 3],
    basis: [(V3, V3); 3],
    /// Per leg: u_n, b_n = a_n × u_n, dual t_n, r_n × b_n (r_n = S_n − c_p).
    u: [V3; 3],
    b: [V3; 3],
    t: [V3; 3],
    rb: [V3; 3],
    /// 1/(w_n·b_n), 1/m.
    inv_wb: [f64; 3],
    /// Ideal right-hand sides per leg (inertial minus gravity force and Euler moment).
    fb: [V3; 3],
    mb: [V3; 3],
    fr: [V3; 3],
    mr: [V3; 3],
    /// Ideal axis moments c_n, N·m.
    c0: [f64; 3],
    /// Platform force and moment right-hand sides (with the load), N, N·m.
    fp: V3,
    mp: V3,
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
        let g = robot.gravity;
        let cp = kin.platform.pos;
        let (pf, mut pm) = inertial_wrench(
            robot.platform.mass,
            &robot.platform.inertia,
            &kin.platform,
            &g,
        );
        pm -= load.moment + (kin.o2 - cp).cross(&load.force);
        let z3 = [V3::zeros(); 3];
        let il = gen.inv_lc;
        let mut f = GeneralFrame {
            kin,
            rn: robot.geometry.base_joints,
            axis: robot.geometry.revolute_axes,
            basis: gen.basis,
            u: z3,
            b: z3,
            t: z3,
            rb: z3,
            inv_wb: [0.0; 3],
            fb: z3,
            mb: z3,
            fr: z3,
            mr: z3,
            c0: [0.0; 3],
            fp: pf - load.force,
            mp: pm,
            kinv: [[0.0; 6]; 6],
            inv_lc: il,
        };
        let mut k: M6 = [[0.0; 6]; 6];
        let mut gram = M3::zeros();
        let mut cw = [[0.0; 6]; 3];
        for n in 0..3 {
            let lk = &kin.legs[n];
            let a = f.axis[n];
            let u = lk.u;
            let b = a.cross(&u);
            let w = a.cross(&lk.d);
            let wb = w.dot(&b);
            if !(wb.abs() > super::common::MIN_AXIS_LEVER * lk.rho) {
                return Err(RtError::LegAlongAxis { leg: n });
            }
            let ua = u.dot(&a);
            let t = (u - ua * a) / (1.0 - ua * ua);
            let r = lk.s - cp;
            let (cb, cr) = (lk.base.pos, lk.rod.pos);
            let (fb, mb) = inertial_wrench(robot.base.mass, &robot.base.inertia, &lk.base, &g);
            let (fr, mr) = inertial_wrench(robot.rod.mass, &robot.rod.inertia, &lk.rod, &g);
            let rn = f.rn[n];
            f.c0[n] = (mb + mr + (cb - rn).cross(&fb) + (cr - rn).cross(&fr)).dot(&a);
            f.u[n] = u;
            f.b[n] = b;
            f.t[n] = t;
            f.rb[n] = r.cross(&b);
            f.inv_wb[n] = 1.0 / wb;
            f.fb[n] = fb;
            f.mb[n] = mb;
            f.fr[n] = fr;
            f.mr[n] = mr;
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
        f.kinv = kinv.unwrap_or([[0.0; 6]; 6]);
        Ok(f)
    }

    /// `(c, F_p, M_p) => F_S,1..3`: β_n = −c_n/(w_n·b_n), then (α, γ) = K̃⁻¹ [F_p − Σ β b;
    /// (M_p − Σ β r × b)/L_c]; F_S,n = α_n u_n + β_n b_n + γ_n a_n. Linear in (c, F_p, M_p).
    #[inline]
    fn ball_forces(&self, c: &[f64; 3], fp: &V3, mp: &V3) -> [V3; 3] {
        let beta = [
            -c[0] * self.inv_wb[0],
            -c[1] * self.inv_wb[1],
            -c[2] * self.inv_wb[2],
        ];
        let mut f = *fp;
        let mut m = *mp;
        for n in 0..3 {
            f -= beta[n] * self.b[n];
            m -= beta[n] * self.rb[n];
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
        std::array::from_fn(|n| x[n] * self.u[n] + beta[n] * self.b[n] + x[3 + n] * self.axis[n])
    }

    /// `friction loads => (c, M_p)`: the axis moments and platform moment with friction.
    #[inline]
    fn rhs_with(&self, fl: &FrictionLoads) -> ([f64; 3], V3) {
        let mut mp = self.mp;
        let c = std::array::from_fn(|n| {
            mp -= fl.spherical[n];
            self.c0[n] - fl.revolute[n] + fl.spherical[n].dot(&self.axis[n])
        });
        (c, mp)
    }

    /// `(leg n, F_S, f_P) => (τ_n, lateral prismatic force, F_R)`:
    /// F_P = F_S + f_r − f_P u, τ = t·F_P, lateral = F_P − τ u, F_R = F_S + f_r + f_b.
    #[inline]
    fn leg_out(&self, n: usize, fs: &V3, fpris: f64) -> (f64, V3, V3) {
        let fpv = fs + self.fr[n] - fpris * self.u[n];
        let tau = self.t[n].dot(&fpv);
        let lat = fpv - tau * self.u[n];
        let fr = fs + self.fr[n] + self.fb[n];
        (tau, lat, fr)
    }

    /// The 8 normal components of leg n: F_R on (e1, e2), the lateral force, F_S.
    #[inline]
    fn put_z(&self, z: &mut NormalComponents, n: usize, fr: &V3, lat: &V3, fs: &V3) {
        let (e1, e2) = &self.basis[n];
        let o = 8 * n;
        z[o] = fr.dot(e1);
        z[o + 1] = fr.dot(e2);
        z[o + 2] = lat.x;
        z[o + 3] = lat.y;
        z[o + 4] = lat.z;
        z[o + 5] = fs.x;
        z[o + 6] = fs.y;
        z[o + 7] = fs.z;
    }

    /// The homogeneous response of the ball forces to joint j's unit Coulomb load (R or S;
    /// the prismatic columns vanish: the leg COMs are on the leg axis, docs/model.md §5).
    fn unit_response(&self, law: &FrictionLaw, j: usize) -> Option<[V3; 3]> {
        let leg = j % 3;
        let pn = &law.per_normal;
        let mut c = [0.0; 3];
        let mut mp = V3::zeros();
        match j / 3 {
            0 => c[leg] = -pn.revolute[leg],
            1 => return None,
            _ => {
                let ts = pn.spherical[leg];
                c[leg] = ts.dot(&self.axis[leg]);
                mp = -ts;
            }
        }
        if c == [0.0; 3] && mp == V3::zeros() {
            return None;
        }
        Some(self.ball_forces(&c, &V3::zeros(), &mp))
    }
}

impl Structured for GeneralFrame<'_> {
    fn solve_loads(&self, fl: &FrictionLoads) -> (V3, NormalComponents, [V3; 3]) {
        let (c, mp) = self.rhs_with(fl);
        let fs = self.ball_forces(&c, &self.fp, &mp);
        let mut z = NormalComponents::zeros();
        let mut tau = V3::zeros();
        for n in 0..3 {
            let (t, lat, fr) = self.leg_out(n, &fs[n], fl.prismatic[n]);
            tau[n] = t;
            self.put_z(&mut z, n, &fr, &lat, &fs[n]);
        }
        (tau, z, fs)
    }

    fn reduced(&self, law: &FrictionLaw) -> Reduced {
        let (_, z0, _) = self.solve_loads(&law.viscous);
        let mut z0a = [0.0; 15];
        for (k, &row) in ACTIVE_ROWS.iter().enumerate() {
            z0a[k] = z0[row];
        }
        let mut ya = [[0.0; 6]; 15];
        for (c, &j) in ACTIVE.iter().enumerate() {
            let Some(dfs) = self.unit_response(law, j) else {
                continue;
            };
            for (l, d) in dfs.iter().enumerate() {
                let (e1, e2) = &self.basis[l];
                let b = 5 * l;
                ya[b][c] = d.dot(e1);
                ya[b + 1][c] = d.dot(e2);
                ya[b + 2][c] = d.x;
                ya[b + 3][c] = d.y;
                ya[b + 4][c] = d.z;
            }
        }
        Reduced { z0a, ya }
    }

    fn response(&self, law: &FrictionLaw) -> LinearResponse {
        let (_, z0, _) = self.solve_loads(&law.viscous);
        let mut y = Response::zeros();
        for j in 0..9 {
            let Some(dfs) = self.unit_response(law, j) else {
                continue;
            };
            for n in 0..3 {
                let d = dfs[n];
                let lat = d - self.t[n].dot(&d) * self.u[n];
                let (e1, e2) = &self.basis[n];
                let o = 8 * n;
                y[(o, j)] = d.dot(e1);
                y[(o + 1, j)] = d.dot(e2);
                y[(o + 2, j)] = lat.x;
                y[(o + 3, j)] = lat.y;
                y[(o + 4, j)] = lat.z;
                y[(o + 5, j)] = d.x;
                y[(o + 6, j)] = d.y;
                y[(o + 7, j)] = d.z;
            }
        }
        LinearResponse { z0, y }
    }

    fn reactions(&self, fs: &[V3; 3], fl: &FrictionLoads) -> Reactions {
        Reactions {
            legs: std::array::from_fn(|n| {
                let lk = &self.kin.legs[n];
                let a = self.axis[n];
                let (tau, lat, fr) = self.leg_out(n, &fs[n], fl.prismatic[n]);
                let fpv = lat + tau * self.u[n];
                let mr = self.mr[n] + fl.spherical[n];
                let mb = self.mb[n] - fl.revolute[n] * a;
                let mpm = mr + (lk.s - lk.rod.pos).cross(&fs[n]);
                let mut mrv = mb - (self.rn[n] - lk.base.pos).cross(&fr)
                    + mpm
                    + (lk.rod.pos - lk.base.pos).cross(&fpv);
                // M_R ⟂ a_n (its axis component is the balance that fixed β_n).
                mrv -= mrv.dot(&a) * a;
                LegReactions {
                    revolute_axis: a,
                    revolute_force: fr,
                    revolute_moment: mrv,
                    prismatic_force: lat,
                    drive: tau,
                    prismatic_moment: mpm,
                    ball_force: fs[n],
                }
            }),
        }
    }

    fn joint_velocities(&self) -> JointVelocities {
        let k = self.kin;
        JointVelocities {
            revolute: std::array::from_fn(|n| k.legs[n].base.omega.dot(&self.axis[n])),
            prismatic: std::array::from_fn(|n| k.legs[n].qd),
            spherical: std::array::from_fn(|n| k.platform.omega - k.legs[n].base.omega),
        }
    }
}
