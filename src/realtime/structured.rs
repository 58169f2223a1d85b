//! What both structured solves share (docs/model.md §6, §7): the reduced affine normal map on
//! the six revolute and spherical normals, its chord / Newton fixed point, and the per-sample
//! driver `(frame) => τ_ideal, τ, normals, loads, reactions` over a [`Structured`] frame — the
//! ŷ-axis frame of [`super::solver`] and the any-axis frame of [`super::general`] — and the
//! per-leg elimination both frames start from ([`Legs`], the ŷ frame passing ŷ as every axis),
//! so the two paths differ only in how a frame solves its platform block system.
//!
//! Data flow: `(frame, friction parameters, options) => Output`, or the [`RtError`].

use super::common::MIN_AXIS_LEVER;
use super::common::{
    amax6, gain_bound, norm6, Lu, Options, Output, RtError, Status, CHORD_MAX_ITER, M6,
};
use super::kin::{Body, Lean};
use crate::dynamics::newton_euler::{LegReactions, Normals, Reactions};
use crate::friction::coupled::{
    norms, spectral_radius, LinearResponse, NormalComponents, NormalVector, Response, FP_TOL,
    NEWTON_MAX_ITER,
};
use crate::friction::model::{FrictionLaw, JointVelocities};
use crate::friction::FrictionLoads;
use crate::model::{Coupling, Friction, Load, Robot};
use nalgebra::{Matrix3, SMatrix, Vector3};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// A sample's structured block system, built once per pose: the shared per-leg terms
/// ([`Legs`]) and the frame's own platform block solve; everything else the driver [`finish`]
/// needs (the full solve, the affine normal map, the reactions) is built from those two here.
/// `F_S` is the ball force rod → platform of each leg (N).
pub(super) trait Structured {
    /// The per-leg terms of the sample.
    fn legs(&self) -> &Legs<'_>;

    /// `(c, F_p, M_p) => F_S,1..3`: the platform block solve, linear in the axis moments c
    /// (N·m), the platform force F_p (N) and moment M_p (N·m): β_n = −c_n/(w_n·b_n), then the
    /// six platform equations in (α, γ) of F_S,n = α_n u_n + β_n b_n + γ_n a_n.
    fn ball_forces(&self, c: &[f64; 3], fp: &V3, mp: &V3) -> [V3; 3];

    /// `friction loads => (τ, z, F_S)`: one full solve (τ in N; z the 24 normal components in
    /// the layout of [`crate::dynamics::solve::normal_components`]).
    #[inline]
    fn solve_loads(&self, fl: &FrictionLoads) -> (V3, NormalComponents, [V3; 3]) {
        let lg = self.legs();
        let (c, mp) = lg.rhs_with(fl);
        let fs = self.ball_forces(&c, &lg.fp, &mp);
        let mut z = NormalComponents::zeros();
        let mut tau = V3::zeros();
        for n in 0..3 {
            let (t, lat, fr) = lg.leg_out(n, &fs[n], fl.prismatic[n]);
            tau[n] = t;
            let (e1, e2) = &lg.basis[n];
            let o = 8 * n;
            z[o] = fr.dot(e1);
            z[o + 1] = fr.dot(e2);
            z[o + 2] = lat.x;
            z[o + 3] = lat.y;
            z[o + 4] = lat.z;
            z[o + 5] = fs[n].x;
            z[o + 6] = fs[n].y;
            z[o + 7] = fs[n].z;
        }
        (tau, z, fs)
    }

    /// The homogeneous response of the ball forces to joint j's unit Coulomb load (R or S;
    /// `None` for the prismatic joints, whose columns vanish: the leg COMs are on the leg axis,
    /// docs/model.md §5, and for a zero friction coefficient).
    #[inline]
    fn unit_response(&self, law: &FrictionLaw, j: usize) -> Option<[V3; 3]> {
        let lg = self.legs();
        let leg = j % 3;
        let pn = &law.per_normal;
        let mut c = [0.0; 3];
        let mut mp = V3::zeros();
        match j / 3 {
            0 => c[leg] = -pn.revolute[leg],
            1 => return None,
            _ => {
                let ts = pn.spherical[leg];
                c[leg] = ts.dot(&lg.axis[leg]);
                mp = -ts;
            }
        }
        if c == [0.0; 3] && mp == V3::zeros() {
            return None;
        }
        Some(self.ball_forces(&c, &V3::zeros(), &mp))
    }

    /// The responses of the ball forces to a unit axis moment on each leg (c = e_j, N·m) and to
    /// a unit platform moment along each axis (M_p = e_k, N·m), `(U_j, V_k)` in N per N·m: the
    /// basis every friction load's effect is a combination of (docs/model.md §7: friction
    /// changes only c and M_p). By default six homogeneous block solves; a frame may form
    /// them from its block inverse directly.
    #[inline]
    fn unit_moments(&self) -> ([[V3; 3]; 3], [[V3; 3]; 3]) {
        let z = V3::zeros();
        let u = std::array::from_fn(|j| {
            let mut c = [0.0; 3];
            c[j] = 1.0;
            self.ball_forces(&c, &z, &z)
        });
        let v = std::array::from_fn(|k| self.ball_forces(&[0.0; 3], &z, &V3::ith(k, 1.0)));
        (u, v)
    }

    /// `(law, z at zero friction) => the active block of z(N) = z0 + Y·N` (rows F_R in the leg
    /// plane and F_S per leg, columns R1..R3, S1..S3; ΔF_R = ΔF_S), by linearity in the changes
    /// (Δc, ΔM_p) of the right-hand sides ([`Legs::moment_changes`]) over the basis
    /// [`Structured::unit_moments`] projected on the active rows: column R_j = −t_R,j U_j,
    /// column S_j = (t_S,j·a_j) U_j − Σ_k t_S,j,k V_k (t the loads per unit normal), and
    /// z0 = z_ideal + Σ Δc_j U_j + Σ ΔM_p,k V_k for the viscous loads.
    fn reduced(&self, law: &FrictionLaw, z_ideal: &NormalComponents) -> Reduced {
        let lg = self.legs();
        let (u, v) = self.unit_moments();
        // The basis on the active rows: b[0..3] = U_j, b[3..6] = V_k.
        let mut bz = [[0.0; 15]; 6];
        for l in 0..3 {
            let (e1, e2) = &lg.basis[l];
            let o = 5 * l;
            for (i, row) in bz.iter_mut().enumerate() {
                let d = if i < 3 { &u[i][l] } else { &v[i - 3][l] };
                row[o] = d.dot(e1);
                row[o + 1] = d.dot(e2);
                row[o + 2] = d.x;
                row[o + 3] = d.y;
                row[o + 4] = d.z;
            }
        }
        let mut z0a = [0.0; 15];
        for (k, &row) in ACTIVE_ROWS.iter().enumerate() {
            z0a[k] = z_ideal[row];
        }
        let (dc, dm) = lg.moment_changes(&law.viscous);
        let w0 = [dc[0], dc[1], dc[2], dm.x, dm.y, dm.z];
        let pn = &law.per_normal;
        let mut yc = [[0.0; 15]; 6];
        for j in 0..3 {
            let ts = pn.spherical[j];
            let (wr, ws) = (-pn.revolute[j], ts.dot(&lg.axis[j]));
            for r in 0..15 {
                let uj = bz[j][r];
                z0a[r] += w0[j] * uj + w0[3 + j] * bz[3 + j][r];
                yc[j][r] = wr * uj;
                yc[3 + j][r] = ws * uj - (ts.x * bz[3][r] + ts.y * bz[4][r] + ts.z * bz[5][r]);
            }
        }
        Reduced { z0a, yc }
    }

    /// `law => the full z(N) = z0 + Y·N` (for the reference continuation; the same affine map
    /// the reference builds with 10 dense solves): z0 from the viscous loads, column j of Y
    /// from joint j's unit Coulomb load, mapped to z by ΔF_R = ΔF_S,
    /// Δlateral = ΔF_S − (t·ΔF_S) u.
    fn response(&self, law: &FrictionLaw) -> LinearResponse {
        let lg = self.legs();
        let (_, z0, _) = self.solve_loads(&law.viscous);
        let mut y = Response::zeros();
        for j in 0..9 {
            let Some(dfs) = self.unit_response(law, j) else {
                continue;
            };
            for n in 0..3 {
                let d = dfs[n];
                let lat = d - lg.t[n].dot(&d) * lg.u[n];
                let (e1, e2) = &lg.basis[n];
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

    /// `(F_S, friction loads) => all 42 reactions` (docs/model.md §6 layout, physical units).
    fn reactions(&self, fs: &[V3; 3], fl: &FrictionLoads) -> Reactions {
        self.legs().reactions(fs, fl)
    }

    /// The joint velocities of the sample (friction law input).
    fn joint_velocities(&self) -> JointVelocities {
        self.legs().joint_velocities()
    }
}

/// The per-leg terms of one sample both structured frames share (docs/model.md §6, §10), for
/// revolute axes a_n (ŷ for the paper's family). Per leg n, with the body right-hand sides
/// (inertial minus gravity, friction moved to the right) f_b, m_b (base) and f_r, m_r (rod) and
/// the ball force F_S the only unknown left:
///
/// - rod force balance: F_P = F_S + f_r, so τ_n = t_n·F_P with the dual vector
///   t_n = (u_n − (u_n·a_n) a_n)/(1 − (u_n·a_n)²) of the basis (b_n = a_n × u_n, a_n, u_n), and
///   the lateral prismatic force F_P − τ_n u_n;
/// - rod moment balance about the rod COM c_r: M_P = m_r + (S − c_r) × F_S;
/// - base force balance: F_R = F_P + f_b;
/// - base moment balance about c_b: M_R = m_b − (R − c_b) × F_R + M_P + (c_r − c_b) × F_P, whose
///   a_n component must vanish (M_R ⟂ a_n): w_n·F_S = −c_n with w_n = a_n × d_n and
///   c_n = a_n·[m_b + m_r + (c_b − R_n) × f_b + (c_r − R_n) × f_r], so β_n = −c_n/(w_n·b_n).
///
/// Friction loads change only the right-hand sides ([`Legs::rhs_with`]): a revolute torque T_R
/// changes c_n by −T_R; a spherical torque T_S changes c_n by a_n·T_S and M_p by −T_S; a
/// prismatic force f_P changes τ_n by −f_P and nothing else (both leg COMs on the leg axis).
pub(super) struct Legs<'k> {
    /// The sample's lean kinematics.
    pub(super) kin: &'k Lean,
    /// R_n, m; revolute axes a_n; in-plane basis (e1, e2) of each leg plane.
    pub(super) rn: &'k [V3; 3],
    pub(super) axis: &'k [V3; 3],
    pub(super) basis: &'k [(V3, V3); 3],
    /// Per leg: u_n, b_n = a_n × u_n, dual t_n, r_n = S_n − c_p (m), r_n × b_n (m).
    pub(super) u: [V3; 3],
    pub(super) b: [V3; 3],
    pub(super) t: [V3; 3],
    pub(super) r: [V3; 3],
    pub(super) rb: [V3; 3],
    /// 1/(w_n·b_n), 1/m.
    pub(super) inv_wb: [f64; 3],
    /// Ideal right-hand sides per leg (inertial minus gravity force N, Euler moment N·m).
    pub(super) fb: [V3; 3],
    pub(super) mb: [V3; 3],
    pub(super) fr: [V3; 3],
    pub(super) mr: [V3; 3],
    /// Ideal axis moments c_n, N·m.
    pub(super) c0: [f64; 3],
    /// The first leg along its axis (|w·b|/ρ below [`MIN_AXIS_LEVER`]), if any: its β and the
    /// frame are meaningless ([`Legs::check`]).
    pub(super) along_axis: Option<usize>,
    /// Platform force and moment right-hand sides (with the load), N, N·m.
    pub(super) fp: V3,
    pub(super) mp: V3,
}

impl<'k> Legs<'k> {
    /// `Err(RtError::LegAlongAxis)` for a leg along its axis ([`Legs::along_axis`]).
    #[inline]
    pub(super) fn check(&self) -> Result<(), RtError> {
        match self.along_axis {
            Some(leg) => Err(RtError::LegAlongAxis { leg }),
            None => Ok(()),
        }
    }

    /// `(masses, inertias, gravity, load, R_n, axes, bases, kinematics) => legs`: the ideal
    /// right-hand sides and per-leg vectors, returned by value whatever the legs' levers (in
    /// place, no `Result` around the large struct); [`Legs::check`] reports a leg along its
    /// axis (|w·b|/ρ below [`MIN_AXIS_LEVER`]) before they are used.
    #[inline(always)]
    pub(super) fn build(
        robot: &'k Robot,
        kin: &'k Lean,
        load: &Load,
        axis: &'k [V3; 3],
        basis: &'k [(V3, V3); 3],
    ) -> Legs<'k> {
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
        let mut f = Legs {
            kin,
            rn: &robot.geometry.base_joints,
            axis,
            basis,
            u: z3,
            b: z3,
            t: z3,
            r: z3,
            rb: z3,
            inv_wb: [0.0; 3],
            fb: z3,
            mb: z3,
            fr: z3,
            mr: z3,
            c0: [0.0; 3],
            along_axis: None,
            fp: pf - load.force,
            mp: pm,
        };
        for n in 0..3 {
            let lk = &kin.legs[n];
            let a = axis[n];
            let u = lk.u;
            let b = a.cross(&u);
            let w = a.cross(&lk.d);
            let wb = w.dot(&b);
            if !(wb.abs() > MIN_AXIS_LEVER * lk.rho) && f.along_axis.is_none() {
                f.along_axis = Some(n);
            }
            let ua = u.dot(&a);
            let rn = f.rn[n];
            let (cb, cr) = (lk.base.pos, lk.rod.pos);
            let ((fb, mb), (fr, mr)) = leg_wrenches(robot, lk, &g);
            let r = lk.s - cp;
            f.c0[n] = (mb + mr + (cb - rn).cross(&fb) + (cr - rn).cross(&fr)).dot(&a);
            f.u[n] = u;
            f.b[n] = b;
            f.t[n] = (u - ua * a) / (1.0 - ua * ua);
            f.r[n] = r;
            f.rb[n] = r.cross(&b);
            f.inv_wb[n] = 1.0 / wb;
            f.fb[n] = fb;
            f.mb[n] = mb;
            f.fr[n] = fr;
            f.mr[n] = mr;
        }
        f
    }

    /// `c => β_n = −c_n/(w_n·b_n)`, N.
    #[inline]
    pub(super) fn beta(&self, c: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|n| -c[n] * self.inv_wb[n])
    }

    /// `friction loads => (Δc, ΔM_p)`: the changes of the axis moments and the platform moment
    /// they cause (N·m): Δc_n = −T_R,n + a_n·T_S,n, ΔM_p = −Σ T_S,n (prismatic forces change
    /// neither).
    #[inline]
    pub(super) fn moment_changes(&self, fl: &FrictionLoads) -> ([f64; 3], V3) {
        let mut dm = V3::zeros();
        let dc = std::array::from_fn(|n| {
            dm -= fl.spherical[n];
            fl.spherical[n].dot(&self.axis[n]) - fl.revolute[n]
        });
        (dc, dm)
    }

    /// `friction loads => (c, M_p)`: the axis moments and platform moment with friction (the
    /// platform force does not change).
    #[inline]
    pub(super) fn rhs_with(&self, fl: &FrictionLoads) -> ([f64; 3], V3) {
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
    pub(super) fn leg_out(&self, n: usize, fs: &V3, fpris: f64) -> (f64, V3, V3) {
        let fpv = fs + self.fr[n] - fpris * self.u[n];
        let tau = self.t[n].dot(&fpv);
        let lat = fpv - tau * self.u[n];
        let fr = fs + self.fr[n] + self.fb[n];
        (tau, lat, fr)
    }

    /// `(F_S, friction loads) => all 42 reactions` (docs/model.md §6 layout, physical units);
    /// M_R ⟂ a_n (its axis component is the balance that fixed β_n).
    pub(super) fn reactions(&self, fs: &[V3; 3], fl: &FrictionLoads) -> Reactions {
        Reactions {
            legs: std::array::from_fn(|n| {
                let lk = &self.kin.legs[n];
                let a = self.axis[n];
                let (tau, lat, fr) = self.leg_out(n, &fs[n], fl.prismatic[n]);
                let fpv = lat + tau * self.u[n];
                LegReactions::from_forces(
                    a,
                    [self.rn[n], lk.base.pos, lk.rod.pos, lk.s],
                    [fs[n], fpv, lat, fr],
                    tau,
                    [
                        self.mr[n] + fl.spherical[n],
                        self.mb[n] - fl.revolute[n] * a,
                    ],
                )
            }),
        }
    }

    /// `lean kinematics => joint velocities` (as [`JointVelocities::from_kinematics`]): the
    /// revolute rates about a_n, q̇_n, and the platform's angular velocity relative to each leg.
    #[inline]
    pub(super) fn joint_velocities(&self) -> JointVelocities {
        let k = self.kin;
        JointVelocities {
            revolute: std::array::from_fn(|n| k.legs[n].base.omega.dot(&self.axis[n])),
            prismatic: std::array::from_fn(|n| k.legs[n].qd),
            spherical: std::array::from_fn(|n| k.platform.omega - k.legs[n].base.omega),
        }
    }
}

/// `(frame, friction parameters, options) => out`: τ_ideal, then (options) the friction
/// problem under the configured coupling — one-pass from the ideal normals, or the coupled
/// fixed point ([`fixed_point`]) — the loads, τ with friction and the reactions. The prismatic
/// normals follow from F_S at the fast fixed point (its z(x)) when it left them out (prismatic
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
    if !options.friction {
        // τ_ideal and F_S only: the normal components are not needed.
        let lg = fr.legs();
        let fs = fr.ball_forces(&lg.c0, &lg.fp, &lg.mp);
        let tau_ideal = V3::from_fn(|n, _| lg.leg_out(n, &fs[n], 0.0).0);
        if !fin(&tau_ideal) {
            return Err(RtError::NonFinite);
        }
        out.set_frictionless(tau_ideal);
        if options.reactions {
            out.reactions_ideal = fr.reactions(&fs, &zero);
            out.reactions = out.reactions_ideal;
        }
        return Ok(());
    }
    let (tau_ideal, z_ideal, fs_ideal) = fr.solve_loads(&zero);
    if !fin(&tau_ideal) {
        return Err(RtError::NonFinite);
    }
    let law = FrictionLaw::from_velocities(friction, fr.joint_velocities());
    let (normals, iterations, status, bound, z_active) = match friction.coupling {
        Coupling::OnePass => {
            let n = norms(&z_ideal);
            let red = fr.reduced(&law, &z_ideal);
            let x = ACTIVE.map(|j| n[j]);
            let (mut g, mut m) = ([0.0; 6], [[0.0; 6]; 6]);
            red.eval(&x, &mut g, &mut m);
            (n, 0, Status::OnePass, gain_bound(&m, &x), None)
        }
        Coupling::Coupled => fixed_point(fr, &law, &z_ideal)?,
    };
    let mut nrm = Normals::from_array(&normals.into());
    let mut loads = law.loads(&nrm);
    let (tau, fs) = match z_active {
        // The fast fixed point's z(x) = z0a + Ya·x holds F_S at the returned normals (rows
        // 5l+2..5l+5): τ and the lateral prismatic force follow per leg without a block solve.
        Some(za) => {
            let fs: [V3; 3] =
                std::array::from_fn(|l| V3::new(za[5 * l + 2], za[5 * l + 3], za[5 * l + 4]));
            let mut tau = V3::zeros();
            let lg = fr.legs();
            for n in 0..3 {
                let (t, lat, _) = lg.leg_out(n, &fs[n], loads.prismatic[n]);
                let np = lat.norm();
                nrm.prismatic[n] = np;
                let df = law.per_normal.prismatic[n] * np;
                loads.prismatic[n] += df;
                tau[n] = t - df;
            }
            (tau, fs)
        }
        None => {
            let (tau, _, fs) = fr.solve_loads(&loads);
            (tau, fs)
        }
    };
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

/// `(frame, law) => (N, iterations, status, loop-gain bound, z(x) on the 15 active rows when
/// N_P is still to fill)`: the chord iteration (then full Newton) on the six active normals,
/// accepted by the induced-norm bound, else by the spectral radius; else the reference
/// [`LinearResponse::solve`] decides on the full z0, Y (continuation, fold detection; its
/// normals are complete, `None`).
#[allow(clippy::type_complexity)]
pub(super) fn fixed_point<F: Structured>(
    fr: &F,
    law: &FrictionLaw,
    z_ideal: &NormalComponents,
) -> Result<(NormalVector, usize, Status, f64, Option<[f64; 15]>), RtError> {
    let red = fr.reduced(law, z_ideal);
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
            return Ok((active(&x), k, Status::Newton, b, Some(red.z(&x))));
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
            return Ok((active(&x), k, Status::NewtonSpectral, rho, Some(red.z(&x))));
        }
    }
    match fr.response(law).solve() {
        Ok(fp) => Ok((
            fp.normals,
            fp.iterations,
            Status::Reference(fp.method),
            fp.loop_gain,
            None,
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

/// `(robot, leg, g) => ((f_b, m_b), (f_r, m_r))`: [`inertial_wrench`] of the base and the rod,
/// which share the leg's rotation and angular motion (Rᵀω and Rᵀα formed once). A leg rotating
/// about its axis only ([`super::kin::Leg::axis_rate`]: ω = ω_n a, α = α_n a, R = [b, a, u])
/// has Rᵀω = ω_n ŷ, so with v = R (I ŷ) = I_xy b + I_yy a + I_zy u the Euler moment is
/// α_n v + ω_n² a × v = α_n v + ω_n² (I_zy b − I_xy u) (a × b = −u, a × u = b).
#[inline]
fn leg_wrenches(robot: &Robot, lk: &super::kin::Leg, g: &V3) -> ((V3, V3), (V3, V3)) {
    let rot = &lk.base.rot;
    let (w, al) = match lk.axis_rate {
        Some([w, al]) => (V3::new(0.0, w, 0.0), V3::new(0.0, al, 0.0)),
        None => (rot.tr_mul(&lk.base.omega), rot.tr_mul(&lk.base.alpha)),
    };
    let euler = |inertia: &M3| match lk.axis_rate {
        Some([w, al]) => {
            let (ixy, iyy, izy) = (inertia[(0, 1)], inertia[(1, 1)], inertia[(2, 1)]);
            let ww = w * w;
            (al * ixy + ww * izy) * rot.column(0)
                + (al * iyy) * rot.column(1)
                + (al * izy - ww * ixy) * rot.column(2)
        }
        None => {
            let iw = rot * (inertia * w);
            rot * (inertia * al) + lk.base.omega.cross(&iw)
        }
    };
    (
        (
            robot.base.mass * (lk.base.acc - g),
            euler(&robot.base.inertia),
        ),
        (robot.rod.mass * (lk.rod.acc - g), euler(&robot.rod.inertia)),
    )
}

/// The joints that feed back (revolute and spherical, R1..R3, S1..S3 in the reference order);
/// the prismatic columns of Y are exactly zero (see the module comment).
pub(super) const ACTIVE: [usize; 6] = [0, 1, 2, 6, 7, 8];

/// The affine normal map restricted to the active joints: z = z0 + Ya·x with x = N_active.
pub(super) struct Reduced {
    /// The 15 active rows of z0 (per leg: F_R in the leg plane (x, z for a_n = ŷ), F_S,x,
    /// F_S,y, F_S,z), contiguous.
    pub(super) z0a: [f64; 15],
    /// The 6 active columns × 15 active rows of Y, column-major (each column contiguous, so
    /// that z0a + Ya·x is six 15-long axpys).
    pub(super) yc: [[f64; 15]; 6],
}

/// The z rows of the active groups: per leg the revolute pair then the ball force.
pub(super) const ACTIVE_ROWS: [usize; 15] = [0, 1, 5, 6, 7, 8, 9, 13, 14, 15, 16, 17, 21, 22, 23];

impl Reduced {
    /// `(z0, Y) => the active block`, copied into contiguous arrays (tests).
    #[cfg(test)]
    pub(super) fn from_response(r: &LinearResponse) -> Self {
        let mut z0a = [0.0; 15];
        let mut yc = [[0.0; 15]; 6];
        for (k, &row) in ACTIVE_ROWS.iter().enumerate() {
            z0a[k] = r.z0[row];
            for (c, &jc) in ACTIVE.iter().enumerate() {
                yc[c][k] = r.y[(row, jc)];
            }
        }
        Reduced { z0a, yc }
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
        let mut z = self.z0a;
        for (col, &xc) in self.yc.iter().zip(x) {
            for (zr, yr) in z.iter_mut().zip(col) {
                *zr += yr * xc;
            }
        }
        z
    }

    /// `x => g(z(x))` on the active joints (norms only).
    #[inline]
    fn norms(&self, x: &[f64; 6], g: &mut [f64; 6]) {
        group_norms(&self.z(x), g);
    }

    /// `x => (g(z(x)), ∂g/∂x)` on the active joints: the norms of their groups and G·Ya
    /// (G sparse: ≤ 3 non-zeros per row; the derivative of a zero norm is 0, as in the reference).
    /// Active order (R1, R2, R3, S1, S2, S3); leg l's rows are 5l, 5l+1 (R) and 5l+2..5l+5 (S).
    #[inline]
    pub(super) fn eval(&self, x: &[f64; 6], g: &mut [f64; 6], m: &mut M6) {
        let z = self.z(x);
        group_norms(&z, g);
        for l in 0..3 {
            let b = 5 * l;
            let (nr, ns) = (g[l], g[3 + l]);
            let ir = if nr > 0.0 { 1.0 / nr } else { 0.0 };
            let is = if ns > 0.0 { 1.0 / ns } else { 0.0 };
            let (zr, zs) = (
                [z[b] * ir, z[b + 1] * ir],
                [z[b + 2] * is, z[b + 3] * is, z[b + 4] * is],
            );
            for (c, col) in self.yc.iter().enumerate() {
                m[l][c] = zr[0] * col[b] + zr[1] * col[b + 1];
                m[3 + l][c] = zs[0] * col[b + 2] + zs[1] * col[b + 3] + zs[2] * col[b + 4];
            }
        }
    }
}

/// `z on the 15 active rows => g`: per leg the norm of the revolute pair (rows 5l, 5l+1) and of
/// the ball force (rows 5l+2..5l+5), active order (R1, R2, R3, S1, S2, S3), N.
#[inline(always)]
fn group_norms(z: &[f64; 15], g: &mut [f64; 6]) {
    for l in 0..3 {
        let b = 5 * l;
        g[l] = (z[b] * z[b] + z[b + 1] * z[b + 1]).sqrt();
        g[3 + l] = (z[b + 2] * z[b + 2] + z[b + 3] * z[b + 3] + z[b + 4] * z[b + 4]).sqrt();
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
