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
    gain_bound, inverse3, norm6, Lu, Options, Output, RtError, Status, CHORD_MAX_ITER, M6,
};
use super::kin::{axis_leg, platform_body, Body, Lean, PlatformMotion};
use crate::dynamics::newton_euler::{LegReactions, Normals, Reactions};
use crate::friction::coupled::{
    converged, norms, spectral_radius, LinearResponse, NormalComponents, NormalVector, Response,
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
    /// Whether the coupled fixed point starts with substitution steps ([`substitution`], then
    /// the chord from where they stop): true by default (the any-axis frame of
    /// [`super::general`]); the ŷ frame of [`super::solver`] keeps the planar fast path's
    /// iteration (the chord from the frictionless normals) step for step, since it serves the
    /// samples that path hands over and is tested against it.
    const SUBSTITUTION_FIRST: bool = true;

    /// The per-leg terms of the sample.
    fn legs(&self) -> &Legs<'_>;

    /// `(c, F_p, M_p) => (α, β, γ)`: the platform block solve, linear in the axis moments c
    /// (N·m), the platform force F_p (N) and moment M_p (N·m): β_n = −c_n/(w_n·b_n), then the
    /// six platform equations in (α, γ) of F_S,n = α_n u_n + β_n b_n + γ_n a_n.
    fn coords(&self, c: &[f64; 3], fp: &V3, mp: &V3) -> Coords;

    /// `(c, F_p, M_p) => F_S,1..3` (N): [`Structured::coords`] assembled in the leg bases.
    #[inline]
    fn ball_forces(&self, c: &[f64; 3], fp: &V3, mp: &V3) -> [V3; 3] {
        self.legs().assemble(&self.coords(c, fp, mp))
    }

    /// `friction loads => (τ, z, F_S)`: one full solve (τ in N; z the 24 normal components in
    /// the layout of [`crate::dynamics::solve::normal_components`]).
    #[inline]
    fn solve_loads(&self, fl: &FrictionLoads) -> (V3, NormalComponents, [V3; 3]) {
        let lg = self.legs();
        let (c, mp) = lg.rhs_with(fl);
        let fs = self.ball_forces(&c, &lg.fp, &mp);
        let (tau, z) = lg.outputs(&fs, fl);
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

    /// The coordinates (α, γ) of the ball forces' responses U_j to a unit axis moment on each
    /// leg (c = e_j, N·m; then β_j = −1/(w_j·b_j), the other β zero), in N per N·m,
    /// `[(α_1..3, γ_1..3); 3]` for c_1..3: with [`Structured::moment_coords`] what every friction
    /// load's effect is made of (docs/model.md §7: friction changes only c and M_p). By default
    /// three homogeneous block solves; a frame may form them from its block inverse directly.
    #[inline]
    fn axis_coords(&self) -> [([f64; 3], [f64; 3]); 3] {
        let z = V3::zeros();
        std::array::from_fn(|j| {
            let mut c = [0.0; 3];
            c[j] = 1.0;
            let s = self.coords(&c, &z, &z);
            (s.al, s.ga)
        })
    }

    /// `M_p => (α, γ)` (N per N·m · N·m = N): the coordinates of the ball forces' response to a
    /// platform moment M_p alone (c = 0, F_p = 0, so β = 0). By default one homogeneous block
    /// solve; a frame may apply its block inverse to the moment rows directly.
    #[inline]
    fn moment_coords(&self, mp: &V3) -> ([f64; 3], [f64; 3]) {
        let s = self.coords(&[0.0; 3], &V3::zeros(), mp);
        (s.al, s.ga)
    }

    /// `(law, ideal (α, β, γ)) => the reduced map s(x) = s0 + Y·x` of the ball-force coordinates on
    /// the six active normals x (columns R1..R3, S1..S3), by linearity in the changes (Δc, ΔM_p)
    /// of the right-hand sides ([`Legs::moment_changes`]): column R_j = −t_R,j U_j, column
    /// S_j = (t_S,j·a_j) U_j − V(t_S,j) (t the loads per unit normal; U_j the unit axis-moment
    /// responses [`Structured::axis_coords`], V(m) the response to a platform moment m,
    /// [`Structured::moment_coords`]), and s0 = s_ideal + Σ Δc_j U_j + V(ΔM_p) for the viscous
    /// loads. β_n depends on c_n only, so its row has two entries (columns R_n, S_n).
    fn reduced(&self, law: &FrictionLaw, s_ideal: &Coords) -> Reduced {
        let lg = self.legs();
        let uc = self.axis_coords();
        let pn = &law.per_normal;
        let db: [f64; 3] = std::array::from_fn(|n| -lg.inv_wb[n]);
        let kr: [f64; 3] = std::array::from_fn(|j| -pn.revolute[j]);
        let ws: [f64; 3] = std::array::from_fn(|j| pn.spherical[j].dot(&lg.axis[j]));
        let (dc, dm) = lg.moment_changes(&law.viscous);
        let mut s0 = *s_ideal;
        // As 6-vectors (α_1..3, γ_1..3): u[j] = U_j, and V(ΔM_p) added to s_ideal.
        let six = |(a, g): ([f64; 3], [f64; 3])| [a[0], a[1], a[2], g[0], g[1], g[2]];
        let u: [[f64; 6]; 3] = uc.map(six);
        let vm = six(self.moment_coords(&dm));
        let mut yc = [[0.0; 6]; 6];
        let mut v0 = [s0.al[0], s0.al[1], s0.al[2], s0.ga[0], s0.ga[1], s0.ga[2]];
        for i in 0..6 {
            v0[i] += vm[i];
        }
        for j in 0..3 {
            let vs = six(self.moment_coords(&pn.spherical[j]));
            for i in 0..6 {
                v0[i] += dc[j] * u[j][i];
                yc[j][i] = kr[j] * u[j][i];
                yc[3 + j][i] = ws[j] * u[j][i] - vs[i];
            }
        }
        s0.al = [v0[0], v0[1], v0[2]];
        s0.ga = [v0[3], v0[4], v0[5]];
        let mut yb = [[0.0; 2]; 3];
        for n in 0..3 {
            s0.be[n] += dc[n] * db[n];
            yb[n] = [kr[n] * db[n], ws[n] * db[n]];
        }
        let mut red = Reduced {
            s0,
            yc,
            yb,
            hu: [0.0; 3],
            hb: [0.0; 3],
            bb: [0.0; 3],
            c: [0.0; 3],
        };
        for n in 0..3 {
            let (c, bb) = lg.metric(n);
            let h = lg.leg_coords(n, &(lg.fr[n] + lg.fb[n]));
            red.hu[n] = h[0];
            red.hb[n] = h[1];
            red.bb[n] = bb;
            red.c[n] = c;
        }
        red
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
    /// The kinematics the reactions and the friction law read: per leg the ball centre S_n,
    /// the base and rod COMs (m), the leg's angular velocity ω_leg (rad/s) and q̇_n (m/s); the
    /// platform's ω (rad/s).
    pub(super) s: [V3; 3],
    pub(super) cb: [V3; 3],
    pub(super) cr: [V3; 3],
    pub(super) wl: [V3; 3],
    pub(super) qd: [f64; 3],
    pub(super) wp: V3,
    /// ρ_n, m (the type-I checks of the general path).
    pub(super) rho: [f64; 3],
}

/// Where [`Legs::assemble_legs`] takes each leg's [`LegTerms`] from (a trait rather than a
/// closure so that each leg's terms are formed inline).
pub(super) trait LegSource {
    /// `(robot, leg n) => its terms`.
    fn terms(&self, robot: &Robot, n: usize) -> LegTerms;
}

/// The lean kinematics of [`super::kin`] (rotation matrices and angular vectors per leg) and
/// the legs' axes: the body wrenches by [`leg_wrenches`].
struct LeanLegs<'a> {
    kin: &'a Lean,
    axis: &'a [V3; 3],
}

impl LegSource for LeanLegs<'_> {
    #[inline(always)]
    fn terms(&self, robot: &Robot, n: usize) -> LegTerms {
        let lk = &self.kin.legs[n];
        let (base, rod) = leg_wrenches(robot, lk, &robot.gravity);
        LegTerms {
            s: lk.s,
            rho: lk.rho,
            u: lk.u,
            b: self.axis[n].cross(&lk.u),
            qd: lk.qd,
            wl: lk.base.omega,
            cb: lk.base.pos,
            cr: lk.rod.pos,
            base,
            rod,
        }
    }
}

/// The platform's motion, each leg turning about its revolute axis ([`axis_leg`]): the Euler
/// moments by [`axis_euler`].
struct AxisLegs<'a>(&'a PlatformMotion);

impl LegSource for AxisLegs<'_> {
    #[inline(always)]
    fn terms(&self, robot: &Robot, n: usize) -> LegTerms {
        let (g, a) = (&robot.gravity, &robot.geometry.revolute_axes[n]);
        let (p, m) = (robot.base.com_offset, robot.rod.com_offset);
        let l = axis_leg(robot, self.0, n);
        let body = |b: &crate::model::LegBody, acc: &V3| {
            let e = axis_euler(&b.inertia, l.w, l.al, &l.b, a, &l.u);
            (b.mass * (acc - g), e)
        };
        LegTerms {
            s: l.s,
            rho: l.rho,
            u: l.u,
            b: l.b,
            qd: l.qd,
            wl: l.w * a,
            cb: robot.geometry.base_joints[n] + p * l.u,
            cr: l.s - m * l.u,
            base: body(&robot.base, &l.base_acc),
            rod: body(&robot.rod, &l.rod_acc),
        }
    }
}

/// One leg's result of [`Legs::leg`]: its terms, the dual t_n, r_n = S_n − c_p and r_n × b_n
/// (m), 1/(w_n·b_n) (1/m), the ideal axis moment c_n (N·m) and whether |w·b|/ρ is below
/// [`MIN_AXIS_LEVER`].
struct LegOut {
    t: LegTerms,
    dual: V3,
    r: V3,
    rb: V3,
    inv_wb: f64,
    c0: f64,
    along: bool,
}

/// One leg's kinematics and body right-hand sides, the input of the per-leg elimination
/// ([`Legs::assemble_legs`]): S_n, ρ_n (m), u_n, b_n = a_n × u_n, q̇_n (m/s), ω_leg (rad/s),
/// the base and rod COMs (m, on the leg axis: R_n + p u_n and S_n − m u_n, docs/model.md §5)
/// and their wrenches ((f_b, m_b), (f_r, m_r)) of [`inertial_wrench`], N and N·m.
#[derive(Clone, Copy)]
pub(super) struct LegTerms {
    pub(super) s: V3,
    pub(super) rho: f64,
    pub(super) u: V3,
    pub(super) b: V3,
    pub(super) qd: f64,
    pub(super) wl: V3,
    pub(super) cb: V3,
    pub(super) cr: V3,
    pub(super) base: (V3, V3),
    pub(super) rod: (V3, V3),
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
        kin: &Lean,
        load: &Load,
        axis: &'k [V3; 3],
        basis: &'k [(V3, V3); 3],
    ) -> Legs<'k> {
        let src = LeanLegs { kin, axis };
        Legs::assemble_legs(robot, &kin.platform, &kin.o2, load, axis, basis, &src)
    }

    /// [`Legs::build`] for legs turning about their revolute axes only (the general path,
    /// docs/model.md §10), from the platform's motion in one pass: per leg its kinematics
    /// ([`axis_leg`]), body wrenches (the Euler moments by [`axis_euler`], no leg rotation
    /// matrices) and elimination. The legs' reach is not checked here ([`Legs::rho`]).
    #[inline(always)]
    pub(super) fn from_axis_legs(
        robot: &'k Robot,
        pm: &PlatformMotion,
        load: &Load,
        basis: &'k [(V3, V3); 3],
    ) -> Legs<'k> {
        let axis = &robot.geometry.revolute_axes;
        let platform = platform_body(robot, pm);
        Legs::assemble_legs(robot, &platform, &pm.o2, load, axis, basis, &AxisLegs(pm))
    }

    /// `(robot, platform body, O2, load, axes, bases, leg n => its terms) => legs`: the
    /// platform's right-hand sides F_p = m (a − g) − F_load, M_p = Euler moment − M_load −
    /// (O2 − c_p) × F_load, and per leg (its terms from `src`) the elimination of [`Legs::leg`].
    /// Written as one struct
    /// literal from the three legs' values (no zero-initialised fields to overwrite).
    #[inline(always)]
    fn assemble_legs(
        robot: &'k Robot,
        platform: &Body,
        o2: &V3,
        load: &Load,
        axis: &'k [V3; 3],
        basis: &'k [(V3, V3); 3],
        src: &impl LegSource,
    ) -> Legs<'k> {
        let cp = platform.pos;
        let (pf, mut pm) = inertial_wrench(
            robot.platform.mass,
            &robot.platform.inertia,
            platform,
            &robot.gravity,
        );
        pm -= load.moment + (o2 - cp).cross(&load.force);
        let (l0, l1, l2) = (
            Legs::leg(robot, &axis[0], &cp, &src.terms(robot, 0)),
            Legs::leg(robot, &axis[1], &cp, &src.terms(robot, 1)),
            Legs::leg(robot, &axis[2], &cp, &src.terms(robot, 2)),
        );
        let along_axis = [l0.along, l1.along, l2.along].iter().position(|&x| x);
        Legs {
            rn: &robot.geometry.base_joints,
            axis,
            basis,
            u: [l0.t.u, l1.t.u, l2.t.u],
            b: [l0.t.b, l1.t.b, l2.t.b],
            t: [l0.dual, l1.dual, l2.dual],
            r: [l0.r, l1.r, l2.r],
            rb: [l0.rb, l1.rb, l2.rb],
            inv_wb: [l0.inv_wb, l1.inv_wb, l2.inv_wb],
            fb: [l0.t.base.0, l1.t.base.0, l2.t.base.0],
            mb: [l0.t.base.1, l1.t.base.1, l2.t.base.1],
            fr: [l0.t.rod.0, l1.t.rod.0, l2.t.rod.0],
            mr: [l0.t.rod.1, l1.t.rod.1, l2.t.rod.1],
            c0: [l0.c0, l1.c0, l2.c0],
            along_axis,
            fp: pf - load.force,
            mp: pm,
            s: [l0.t.s, l1.t.s, l2.t.s],
            cb: [l0.t.cb, l1.t.cb, l2.t.cb],
            cr: [l0.t.cr, l1.t.cr, l2.t.cr],
            wl: [l0.t.wl, l1.t.wl, l2.t.wl],
            qd: [l0.t.qd, l1.t.qd, l2.t.qd],
            rho: [l0.t.rho, l1.t.rho, l2.t.rho],
            wp: platform.omega,
        }
    }

    /// `(robot, a_n, platform COM c_p, leg terms) => the leg's elimination` (struct doc): with
    /// the COMs on the leg axis (c_b − R_n = p u_n, c_r − R_n = (ρ_n − m) u_n) the axis moment
    /// is c_n = a_n·(m_b + m_r) + b_n·(p f_b + (ρ_n − m) f_r) (triple products), and
    /// w_n·b_n = (a_n × ρ_n u_n)·b_n = ρ_n (1 − (u_n·a_n)²) (|a_n| = 1); t_n, r_n = S_n − c_p,
    /// r_n × b_n, 1/(w_n·b_n) and whether the leg is along its axis.
    #[inline(always)]
    fn leg(robot: &Robot, a: &V3, cp: &V3, lt: &LegTerms) -> LegOut {
        let (p, m) = (robot.base.com_offset, robot.rod.com_offset);
        let (u, b) = (lt.u, lt.b);
        let ua = u.dot(a);
        let den = 1.0 - ua * ua;
        let wb = lt.rho * den;
        let ((fb, mb), (fr, mr)) = (lt.base, lt.rod);
        let r = lt.s - cp;
        LegOut {
            t: *lt,
            dual: (u - ua * a) / den,
            r,
            rb: r.cross(&b),
            inv_wb: 1.0 / wb,
            c0: (mb + mr).dot(a) + b.dot(&(p * fb + (lt.rho - m) * fr)),
            along: !(wb.abs() > MIN_AXIS_LEVER * lt.rho),
        }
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

    /// `(F_S, friction loads) => (τ, z)`: the drive forces (N) and the 24 normal components in
    /// the layout of [`crate::dynamics::solve::normal_components`] (per leg F_R in the leg
    /// plane, the lateral prismatic force, F_S).
    #[inline]
    pub(super) fn outputs(&self, fs: &[V3; 3], fl: &FrictionLoads) -> (V3, NormalComponents) {
        let mut z = NormalComponents::zeros();
        let mut tau = V3::zeros();
        for n in 0..3 {
            let (t, lat, fr) = self.leg_out(n, &fs[n], fl.prismatic[n]);
            tau[n] = t;
            let (e1, e2) = &self.basis[n];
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
        (tau, z)
    }

    /// `leg n => (c, 1 − c²)` with c = u_n·a_n: the metric of the leg basis (u_n, b_n, a_n)
    /// (b_n ⟂ u_n, a_n and |b_n|² = 1 − c²; c vanishes for a leg in its plane ⟂ a_n).
    #[inline(always)]
    pub(super) fn metric(&self, n: usize) -> (f64, f64) {
        let c = self.u[n].dot(&self.axis[n]);
        (c, 1.0 - c * c)
    }

    /// `(leg n, v) => (v_u, v_b, v_a)` with v = v_u u_n + v_b b_n + v_a a_n, by the dual basis:
    /// v_u = t_n·v, v_b = b_n·v/(1 − c²), v_a = (a_n − c u_n)·v/(1 − c²) ([`Legs::metric`]).
    #[inline]
    pub(super) fn leg_coords(&self, n: usize, v: &V3) -> [f64; 3] {
        let (c, bb) = self.metric(n);
        let va = v.dot(&self.axis[n]);
        [
            self.t[n].dot(v),
            self.b[n].dot(v) / bb,
            (va - c * self.u[n].dot(v)) / bb,
        ]
    }

    /// `(leg n, α_n, f_P) => τ_n = t_n·F_P = α_n + t_n·f_r − f_P` (N; F_P = F_S + f_r − f_P u,
    /// t_n·u_n = 1, t_n·b_n = t_n·a_n = 0), as [`Legs::leg_out`] without assembling F_S.
    #[inline]
    pub(super) fn drive(&self, n: usize, alpha: f64, fpris: f64) -> f64 {
        alpha + self.t[n].dot(&self.fr[n]) - fpris
    }

    /// `(α, β, γ) => F_S,n = α_n u_n + β_n b_n + γ_n a_n`, N.
    #[inline]
    pub(super) fn assemble(&self, s: &Coords) -> [V3; 3] {
        std::array::from_fn(|n| s.al[n] * self.u[n] + s.be[n] * self.b[n] + s.ga[n] * self.axis[n])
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
                let a = self.axis[n];
                let (tau, lat, fr) = self.leg_out(n, &fs[n], fl.prismatic[n]);
                let fpv = lat + tau * self.u[n];
                LegReactions::from_forces(
                    a,
                    [self.rn[n], self.cb[n], self.cr[n], self.s[n]],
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

    /// `kinematics => joint velocities` (as [`JointVelocities::from_kinematics`]): the
    /// revolute rates about a_n, q̇_n, and the platform's angular velocity relative to each leg.
    #[inline]
    pub(super) fn joint_velocities(&self) -> JointVelocities {
        JointVelocities {
            revolute: std::array::from_fn(|n| self.wl[n].dot(&self.axis[n])),
            prismatic: self.qd,
            spherical: std::array::from_fn(|n| self.wp - self.wl[n]),
        }
    }
}

/// `(frame, friction parameters, options) => out`: τ_ideal, then (options) the friction
/// problem under the configured coupling — one-pass from the ideal normals, or the coupled
/// fixed point ([`fixed_point`]) — the loads, τ with friction and the reactions. The prismatic
/// normals follow from F_S at the fast fixed point (its s(x)) when it left them out (prismatic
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
    let lg = fr.legs();
    // τ_ideal from α (F_S assembled only for the reactions and the one-pass normals).
    let s_ideal = fr.coords(&lg.c0, &lg.fp, &lg.mp);
    let tau_ideal = V3::from_fn(|n, _| lg.drive(n, s_ideal.al[n], 0.0));
    if !fin(&tau_ideal) {
        return Err(RtError::NonFinite);
    }
    if !options.friction {
        out.set_frictionless(tau_ideal);
        if options.reactions {
            out.reactions_ideal = fr.reactions(&lg.assemble(&s_ideal), &zero);
            out.reactions = out.reactions_ideal;
        }
        return Ok(());
    }
    let law = FrictionLaw::from_velocities(friction, fr.joint_velocities());
    let (normals, iterations, status, bound, s_active) = match friction.coupling {
        Coupling::OnePass => {
            let (_, z_ideal) = lg.outputs(&lg.assemble(&s_ideal), &zero);
            let n = norms(&z_ideal);
            let red = fr.reduced(&law, &s_ideal);
            let x = ACTIVE.map(|j| n[j]);
            let s = red.s(&x);
            let m = red.jacobian(&s, &red.norms(&s));
            (n, 0, Status::OnePass, gain_bound(&m, &x), None)
        }
        Coupling::Coupled => fixed_point(fr, &law, &s_ideal)?,
    };
    let mut nrm = Normals::from_array(&normals.into());
    let mut loads = law.loads(&nrm);
    // τ with friction, and F_S either as s(x) (fast fixed point) or assembled (reference).
    let (tau, s_final, fs_reference) = match s_active {
        // The fast fixed point's s(x) = s0 + Y·x holds F_S at the returned normals: per leg
        // F_P = F_S + f_r − f_P u has the lateral part (β + f_r,b) b + (γ + f_r,a) a, so
        // N_P = √((1 − c²)(β + f_r,b)² + (γ + f_r,a)²), and τ = α + t·f_r − f_P.
        Some(s) => {
            let mut tau = V3::zeros();
            for n in 0..3 {
                let (_, bb) = lg.metric(n);
                let f = lg.leg_coords(n, &lg.fr[n]);
                let (lb, la) = (s.be[n] + f[1], s.ga[n] + f[2]);
                let np = (bb * lb * lb + la * la).sqrt();
                nrm.prismatic[n] = np;
                loads.prismatic[n] += law.per_normal.prismatic[n] * np;
                tau[n] = s.al[n] + f[0] - loads.prismatic[n];
            }
            (tau, Some(s), None)
        }
        None => {
            let (tau, _, fs) = fr.solve_loads(&loads);
            (tau, None, Some(fs))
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
        let fs = match (s_final, fs_reference) {
            (Some(s), _) => lg.assemble(&s),
            (None, fs) => fs.unwrap_or_default(),
        };
        out.reactions_ideal = fr.reactions(&lg.assemble(&s_ideal), &zero);
        out.reactions = fr.reactions(&fs, &loads);
    }
    Ok(())
}

/// `(frame, law, ideal (α, β, γ)) => (N, iterations, status, loop-gain bound, s(x) when N_P is
/// still to fill)`: the chord iteration (after substitution steps for a frame with
/// [`Structured::SUBSTITUTION_FIRST`]; then full Newton) on the six active normals,
/// accepted by the induced-norm bound, else by the spectral radius; else the reference
/// [`LinearResponse::solve`] decides on the full z0, Y (continuation, fold detection; its
/// normals are complete, `None`).
#[allow(clippy::type_complexity)]
pub(super) fn fixed_point<F: Structured>(
    fr: &F,
    law: &FrictionLaw,
    s_ideal: &Coords,
) -> Result<(NormalVector, usize, Status, f64, Option<Coords>), RtError> {
    let red = fr.reduced(law, s_ideal);
    let active = |x: &[f64; 6]| {
        let mut n = NormalVector::zeros();
        for (c, &jc) in ACTIVE.iter().enumerate() {
            n[jc] = x[c];
        }
        n
    };
    let fast = chord(&red, F::SUBSTITUTION_FIRST).or_else(|| newton(&red));
    if let Some((x, k, s, g)) = fast {
        let m = red.jacobian(&s, &g);
        let b = gain_bound(&m, &x);
        if b < 1.0 {
            return Ok((active(&x), k, Status::Newton, b, Some(s)));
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
            return Ok((active(&x), k, Status::NewtonSpectral, rho, Some(s)));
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
/// about its axis only ([`super::kin::Leg::axis_rate`]: ω = ω_n a, α = α_n a, R = \[b, a, u\])
/// takes [`axis_euler`].
#[inline]
fn leg_wrenches(robot: &Robot, lk: &super::kin::Leg, g: &V3) -> ((V3, V3), (V3, V3)) {
    let rot = &lk.base.rot;
    let (w, al) = (rot.tr_mul(&lk.base.omega), rot.tr_mul(&lk.base.alpha));
    let euler = |inertia: &M3| match lk.axis_rate {
        Some([w, al]) => {
            let (b, a, u) = (rot.column(0), rot.column(1), rot.column(2));
            axis_euler(inertia, w, al, &b.into(), &a.into(), &u.into())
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

/// `(body inertia I, ω_n, α_n, leg frame b, a, u) => Euler moment` (N·m) of a body turning
/// about a with ω = ω_n a, α = α_n a and rotation R = \[b, a, u\]: Rᵀω = ω_n ŷ, so with
/// v = R (I ŷ) = I_xy b + I_yy a + I_zy u the moment is α_n v + ω_n² a × v =
/// α_n v + ω_n² (I_zy b − I_xy u) (a × b = −u, a × u = b).
#[inline(always)]
pub(super) fn axis_euler(inertia: &M3, w: f64, al: f64, b: &V3, a: &V3, u: &V3) -> V3 {
    let (ixy, iyy, izy) = (inertia[(0, 1)], inertia[(1, 1)], inertia[(2, 1)]);
    let ww = w * w;
    (al * ixy + ww * izy) * b + (al * iyy) * a + (al * izy - ww * ixy) * u
}

/// The joints that feed back (revolute and spherical, R1..R3, S1..S3 in the reference order);
/// the prismatic columns of Y are exactly zero (see the module comment).
pub(super) const ACTIVE: [usize; 6] = [0, 1, 2, 6, 7, 8];

/// Per-leg coordinates (α_n, β_n, γ_n) of the ball forces F_S,n = α_n u_n + β_n b_n + γ_n a_n
/// in the leg basis (u_n, b_n = a_n × u_n, a_n), N.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Coords {
    pub(super) al: [f64; 3],
    pub(super) be: [f64; 3],
    pub(super) ga: [f64; 3],
}

/// The affine normal map restricted to the active joints, in the ball-force coordinates:
/// s(x) = s0 + Y·x with x = N_active (R1..R3, S1..S3), and the norms read from s with the leg
/// metric (c = u·a, 1 − c²): N_S,n = |F_S,n| = √(α² + (1 − c²) β² + γ² + 2c αγ) and
/// N_R,n = |F_R,n ⟂ a_n| = √((1 − c²)((α + h_u)² + (β + h_b)²)), F_R = F_S + h_u u + h_b b + h_a a
/// (h = f_r + f_b, docs/model.md §7: the radial revolute force).
pub(super) struct Reduced {
    /// s at x = 0 (viscous loads only).
    s0: Coords,
    /// Column c of ∂(α_1..3, γ_1..3)/∂x (each column contiguous, so that s(x) is six 6-long
    /// axpys); ∂β_n/∂(x_n, x_{3+n}) (β_n depends on c_n only).
    yc: [[f64; 6]; 6],
    yb: [[f64; 2]; 3],
    /// Per leg: h in the leg basis (h_u, h_b), 1 − c², c.
    hu: [f64; 3],
    hb: [f64; 3],
    bb: [f64; 3],
    c: [f64; 3],
}

impl Reduced {
    /// `x => s(x) = s0 + Y·x`.
    #[inline(always)]
    pub(super) fn s(&self, x: &[f64; 6]) -> Coords {
        self.affine(&self.s0, x)
    }

    /// `(base, v) => base + Y·v`: s(x) from s0, and the change Y·v of s along a direction v
    /// from zero ([`Reduced::jvp`]).
    #[inline(always)]
    fn affine(&self, base: &Coords, x: &[f64; 6]) -> Coords {
        let mut v = [
            base.al[0], base.al[1], base.al[2], base.ga[0], base.ga[1], base.ga[2],
        ];
        for (col, &xc) in self.yc.iter().zip(x) {
            for (vi, yi) in v.iter_mut().zip(col) {
                *vi += yi * xc;
            }
        }
        Coords {
            al: [v[0], v[1], v[2]],
            be: std::array::from_fn(|n| {
                base.be[n] + self.yb[n][0] * x[n] + self.yb[n][1] * x[3 + n]
            }),
            ga: [v[3], v[4], v[5]],
        }
    }

    /// `s => g(s)` on the active joints (N_R,1..3, N_S,1..3), N.
    #[inline(always)]
    pub(super) fn norms(&self, s: &Coords) -> [f64; 6] {
        let mut g = [0.0; 6];
        for n in 0..3 {
            let (a, b, c) = (s.al[n], s.be[n], s.ga[n]);
            let (ru, rb) = (a + self.hu[n], b + self.hb[n]);
            g[n] = (self.bb[n] * (ru * ru + rb * rb)).sqrt();
            g[3 + n] = (a * a + self.bb[n] * b * b + c * c + 2.0 * self.c[n] * a * c).sqrt();
        }
        g
    }

    /// `(s(x), g) =>` the gradient of each norm in the leg's (α, β, γ) (1, N/N): per leg
    /// ∂N_R/∂(α, β) = (1 − c²)(α + h_u, β + h_b)/N_R and
    /// ∂N_S/∂(α, β, γ) = (α + cγ, (1 − c²)β, γ + cα)/N_S, zero for a zero norm (as in the
    /// reference). What [`Reduced::jacobian`] and [`Reduced::jvp`] multiply Y by.
    #[inline(always)]
    fn grad(&self, s: &Coords, g: &[f64; 6]) -> Grad {
        let mut d = Grad::default();
        for n in 0..3 {
            let (a, b, c) = (s.al[n], s.be[n], s.ga[n]);
            if g[n] > 0.0 {
                let k = self.bb[n] / g[n];
                d.r[n] = [k * (a + self.hu[n]), k * (b + self.hb[n])];
            }
            if g[3 + n] > 0.0 {
                let k = 1.0 / g[3 + n];
                let cn = self.c[n];
                d.s[n] = [k * (a + cn * c), k * self.bb[n] * b, k * (c + cn * a)];
            }
        }
        d
    }

    /// `(s(x), g) => ∂g/∂x` (6 × 6): the gradient of each norm in (α, β, γ)
    /// ([`Reduced::grad`]) times the rows of Y. Active order (R1, R2, R3, S1, S2, S3).
    #[inline]
    pub(super) fn jacobian(&self, s: &Coords, g: &[f64; 6]) -> M6 {
        let d = self.grad(s, g);
        let mut m = [[0.0; 6]; 6];
        for n in 0..3 {
            let yb = &self.yb[n];
            let [pa, pb] = d.r[n];
            let row = &mut m[n];
            for col in 0..6 {
                row[col] = pa * self.yc[col][n];
            }
            row[n] += pb * yb[0];
            row[3 + n] += pb * yb[1];
            let [qa, qb, qg] = d.s[n];
            let row = &mut m[3 + n];
            for col in 0..6 {
                row[col] = qa * self.yc[col][n] + qg * self.yc[col][3 + n];
            }
            row[n] += qb * yb[0];
            row[3 + n] += qb * yb[1];
        }
        m
    }

    /// `(gradients at s(x), v) => (∂g/∂x)·v` (N), without forming ∂g/∂x: the change Y·v of the
    /// coordinates ([`Reduced::affine`] from zero) dotted with each norm's gradient.
    #[inline(always)]
    fn jvp(&self, d: &Grad, v: &[f64; 6]) -> [f64; 6] {
        let t = self.affine(&Coords::default(), v);
        let mut out = [0.0; 6];
        for n in 0..3 {
            let (a, b, c) = (t.al[n], t.be[n], t.ga[n]);
            out[n] = d.r[n][0] * a + d.r[n][1] * b;
            out[3 + n] = d.s[n][0] * a + d.s[n][1] * b + d.s[n][2] * c;
        }
        out
    }
}

/// The gradients of the six norms in their leg's ball-force coordinates at one s
/// ([`Reduced::grad`]): per leg ∂N_R/∂(α, β) and ∂N_S/∂(α, β, γ) (N_R does not depend on γ).
#[derive(Debug, Clone, Copy, Default)]
struct Grad {
    r: [[f64; 2]; 3],
    s: [[f64; 3]; 3],
}

/// `(x, g) => x − g`.
#[inline(always)]
fn residual(x: &[f64; 6], g: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| x[i] - g[i])
}

/// `∂g/∂x => I − ∂g/∂x`, the Jacobian of F(x) = x − g(s0 + Y x).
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

/// Largest κ₁ of the revolute block A = I − ∂g_R/∂x_R and of its Schur complement for which the
/// chord factors J0 by 3 × 3 blocks ([`ChordFactor`]); above either, the 6 × 6 LU with partial
/// pivoting.
pub const CHORD_SCHUR_COND_MAX: f64 = 1e4;

/// J0 = I − ∂g/∂x at x0 factored for the chord steps: by 3 × 3 blocks [[A, B], [C, D]]
/// (revolute rows and columns first) with the Schur complement S = D − C A⁻¹ B (cofactor
/// inverses, straight-line code), or by the 6 × 6 LU with partial pivoting when A or S is
/// ill-conditioned (κ₁ above [`CHORD_SCHUR_COND_MAX`]). J0⁻¹ only sets the chord's rate; the
/// residual test decides convergence.
enum ChordFactor {
    Schur { ai: M3, c: M3, x: M3, si: M3 },
    Lu(Lu<6>),
}

impl ChordFactor {
    /// `∂g/∂x => factors of I − ∂g/∂x`; `None` when the LU meets a zero pivot.
    #[inline]
    fn new(m: &M6) -> Option<Self> {
        // The blocks of I − m.
        let blk = |r: usize, c: usize| -M3::from_fn(|i, k| m[r + i][c + k]);
        let (a, b, c, d) = (blk(0, 0), blk(0, 3), blk(3, 0), blk(3, 3));
        let (a, d) = (a + M3::identity(), d + M3::identity());
        if let Some((ai, ca)) = inverse3(&a) {
            if ca <= CHORD_SCHUR_COND_MAX {
                let x = ai * b;
                if let Some((si, cs)) = inverse3(&(d - c * x)) {
                    if cs <= CHORD_SCHUR_COND_MAX {
                        return Some(ChordFactor::Schur { ai, c, x, si });
                    }
                }
            }
        }
        Lu::new(identity_minus(m)).map(ChordFactor::Lu)
    }

    /// `f => J0⁻¹ f`: y₁ = A⁻¹ f₁, x₂ = S⁻¹ (f₂ − C y₁), x₁ = y₁ − A⁻¹B x₂.
    #[inline]
    fn solve(&self, f: &[f64; 6]) -> [f64; 6] {
        match self {
            ChordFactor::Schur { ai, c, x, si } => {
                let y1 = ai * V3::new(f[0], f[1], f[2]);
                let x2 = si * (V3::new(f[3], f[4], f[5]) - c * y1);
                let x1 = y1 - x * x2;
                [x1.x, x1.y, x1.z, x2.x, x2.y, x2.z]
            }
            ChordFactor::Lu(lu) => lu.solve(f),
        }
    }
}

/// Largest ratio ‖F(x_{k+1})‖₂/‖F(x_k)‖₂ of a step of [`substitution`] after which it goes
/// on: a step costs one evaluation of g(s(x)) and a few products (∂g/∂x)·v, less than the
/// chord's Jacobian and factorisation, so the steps pay while each gains at least a decimal.
pub const SUBSTITUTION_RATE_MAX: f64 = 0.1;

/// Most products (∂g/∂x)·v a step of [`substitution`] adds to the plain substitution step
/// (the terms M F, M² F, … of the Neumann series of the Newton step (I − M)⁻¹ F).
pub const NEUMANN_TERMS: usize = 3;

/// Substitution steps on F(x) = x − g(s0 + Y x) with the Newton step's Neumann series, no
/// Jacobian formed or factored: from (x, s(x), g(s(x)), F(x)) at step k, the step
/// x ← x − (F + M F + M² F + …) with M = ∂g/∂x at x applied as products
/// ([`Reduced::jvp`]); with no term it is plain substitution x ← g(s(x)). Up to
/// [`NEUMANN_TERMS`] terms, fewer once a term is below the convergence tolerance
/// FP_TOL·max(1, ‖x‖∞): a term shrinks by about the loop gain ρ of docs/model.md §7 (a few per
/// cent on the tangent preset), so a step divides the error by ≈ ρ^(terms + 1), down to the
/// Newton step's own quadratic error. Each step is taken while it lowers ‖F‖₂ (not a NaN),
/// going on while the ratio is at most [`SUBSTITUTION_RATE_MAX`], until the reference's test
/// ‖F‖∞ ≤ FP_TOL·max(1, ‖x‖∞) holds or [`CHORD_MAX_ITER`] steps.
/// `(map, state, k) => (state, k, converged)` (the state at the last step taken).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn substitution(
    red: &Reduced,
    (mut x, mut s, mut g, mut f): ([f64; 6], Coords, [f64; 6], [f64; 6]),
    mut k: usize,
) -> (([f64; 6], Coords, [f64; 6], [f64; 6]), usize, bool) {
    let mut fnorm = norm6(&f);
    while k < CHORD_MAX_ITER {
        if converged(&f, &x) {
            return ((x, s, g, f), k, true);
        }
        let xn = neumann_step(red, &x, &s, &g, &f);
        let sn = red.s(&xn);
        let gn = red.norms(&sn);
        let fnew = residual(&xn, &gn);
        let nnew = norm6(&fnew);
        if !(nnew < fnorm) {
            break;
        }
        let fast = nnew <= SUBSTITUTION_RATE_MAX * fnorm;
        (x, s, g, f, fnorm) = (xn, sn, gn, fnew, nnew);
        k += 1;
        if !fast {
            break;
        }
    }
    let done = converged(&f, &x);
    ((x, s, g, f), k, done)
}

/// `(map, x, s(x), g, F) => x − Σ_{i ≤ m} M^i F` (the step of [`substitution`], m ≤
/// [`NEUMANN_TERMS`]; the first term is x − F = g; a term below the fixed point's own
/// tolerance, [`converged`] at x, ends the series).
#[inline(always)]
fn neumann_step(red: &Reduced, x: &[f64; 6], s: &Coords, g: &[f64; 6], f: &[f64; 6]) -> [f64; 6] {
    let d = red.grad(s, g);
    let mut xn = *g;
    let mut t = *f;
    for _ in 0..NEUMANN_TERMS {
        t = red.jvp(&d, &t);
        for i in 0..6 {
            xn[i] -= t[i];
        }
        if converged(&t, x) {
            break;
        }
    }
    xn
}

/// Chord (simplified Newton) iteration on F(x) = x − g(s0 + Y x) from the frictionless normals
/// x0 = g(s0), after [`substitution`] steps when `substitute` (counted as steps; the chord
/// starts where they stop, its matrix taken there): the Jacobian I − ∂g/∂x is factored once at
/// the chord's start x_c and reused, x ← x − J0⁻¹ F(x). It converges linearly with the rate
/// ‖J0⁻¹(∂g/∂x(x) − ∂g/∂x(x_c))‖, tiny when the normals move little. Stops at
/// ‖F‖∞ ≤ FP_TOL·max(1, ‖x‖∞) (the reference's test); gives up (None) when ‖F‖ fails to halve in
/// a chord step or after [`CHORD_MAX_ITER`] steps in all.
/// `(map, substitute) => Some((x, steps, s(x), g(s(x))))` (the caller forms ∂g/∂x at x for the
/// acceptance only).
fn chord(red: &Reduced, substitute: bool) -> Option<([f64; 6], usize, Coords, [f64; 6])> {
    let x = red.norms(&red.s0);
    let s = red.s(&x);
    let g = red.norms(&s);
    let f = residual(&x, &g);
    let ((mut x, mut s, mut g, mut f), k0) = if substitute {
        match substitution(red, (x, s, g, f), 0) {
            ((x, s, g, _), k, true) => return Some((x, k, s, g)),
            (state, k, false) => (state, k),
        }
    } else {
        ((x, s, g, f), 0)
    };
    let m0 = red.jacobian(&s, &g);
    let lu = ChordFactor::new(&m0)?;
    let mut fn_prev = f64::INFINITY;
    for k in k0..=CHORD_MAX_ITER {
        if converged(&f, &x) {
            return Some((x, k, s, g));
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
        s = red.s(&x);
        g = red.norms(&s);
        f = residual(&x, &g);
    }
    None
}

/// Newton on F(x) = x − g(s0 + Y x) over the six active normals from the frictionless
/// normals g(s0), with the reference's backtracking (sufficient decrease 1e-4, halving to
/// 1e-6) and convergence test ‖F‖∞ ≤ FP_TOL·max(1, ‖x‖∞), at most NEWTON_MAX_ITER steps.
/// `map => Some((x, steps, s(x), g(s(x))))`, `None` when not converged.
fn newton(red: &Reduced) -> Option<([f64; 6], usize, Coords, [f64; 6])> {
    let mut x = red.norms(&red.s0);
    let mut s = red.s(&x);
    let mut g = red.norms(&s);
    let mut m = red.jacobian(&s, &g);
    let mut f = residual(&x, &g);
    for k in 0..NEWTON_MAX_ITER {
        if converged(&f, &x) {
            return Some((x, k, s, g));
        }
        let step = Lu::new(identity_minus(&m))?.solve(&f);
        if !step.iter().all(|v| v.is_finite()) {
            return None;
        }
        let mut lambda = 1.0;
        let f0 = norm6(&f);
        loop {
            let cand: [f64; 6] = std::array::from_fn(|i| x[i] - step[i] * lambda);
            let sc = red.s(&cand);
            let gc = red.norms(&sc);
            let fc = residual(&cand, &gc);
            if norm6(&fc) < (1.0 - 1e-4 * lambda) * f0 || converged(&fc, &cand) {
                x = cand;
                f = fc;
                s = sc;
                g = gc;
                m = red.jacobian(&s, &g);
                break;
            }
            lambda *= 0.5;
            if lambda < 1e-6 {
                return None;
            }
        }
    }
    converged(&f, &x).then_some((x, NEWTON_MAX_ITER, s, g))
}

/// The z rows of the active groups: per leg the revolute pair then the ball force.
#[cfg(test)]
pub(super) const ACTIVE_ROWS: [usize; 15] = [0, 1, 5, 6, 7, 8, 9, 13, 14, 15, 16, 17, 21, 22, 23];

/// The active block of z(N) = z0 + Y·N in the reference's components (tests): the 15 active
/// rows (per leg F_R in the leg plane, F_S) of z0 and of the six active columns of Y.
#[cfg(test)]
pub(super) struct Active {
    pub(super) z0a: [f64; 15],
    pub(super) yc: [[f64; 15]; 6],
}

#[cfg(test)]
impl Active {
    /// `(z0, Y) => the active block`.
    pub(super) fn from_response(r: &LinearResponse) -> Self {
        let mut z0a = [0.0; 15];
        let mut yc = [[0.0; 15]; 6];
        for (k, &row) in ACTIVE_ROWS.iter().enumerate() {
            z0a[k] = r.z0[row];
            for (c, &jc) in ACTIVE.iter().enumerate() {
                yc[c][k] = r.y[(row, jc)];
            }
        }
        Active { z0a, yc }
    }
}

#[cfg(test)]
impl Reduced {
    /// `legs => the active block` of this map in the reference's components: F_S assembled
    /// from s0 and from each column of Y, F_R = F_S + f_r + f_b (ΔF_R = ΔF_S) in the leg plane.
    pub(super) fn active(&self, lg: &Legs<'_>) -> Active {
        let rows = |s: &Coords, h: bool, out: &mut [f64; 15]| {
            let fs = lg.assemble(s);
            for n in 0..3 {
                let fr = if h {
                    fs[n] + lg.fr[n] + lg.fb[n]
                } else {
                    fs[n]
                };
                let (e1, e2) = &lg.basis[n];
                out[5 * n] = fr.dot(e1);
                out[5 * n + 1] = fr.dot(e2);
                for i in 0..3 {
                    out[5 * n + 2 + i] = fs[n][i];
                }
            }
        };
        let mut a = Active {
            z0a: [0.0; 15],
            yc: [[0.0; 15]; 6],
        };
        rows(&self.s0, true, &mut a.z0a);
        for c in 0..6 {
            let mut s = Coords::default();
            for n in 0..3 {
                s.al[n] = self.yc[c][n];
                s.ga[n] = self.yc[c][3 + n];
                s.be[n] = match c {
                    _ if c == n => self.yb[n][0],
                    _ if c == 3 + n => self.yb[n][1],
                    _ => 0.0,
                };
            }
            rows(&s, false, &mut a.yc[c]);
        }
        a
    }
}

#[cfg(test)]
mod tests {
    use super::super::common::amax6;
    use super::*;
    use crate::friction::coupled::FP_TOL;

    #[test]
    fn convergence_test_is_the_nan_propagating_one() {
        // converged(F, x) decides as ‖F‖∞ ≤ FP_TOL·max(1, ‖x‖∞) with NaN-propagating norms.
        let reference = |f: &[f64; 6], x: &[f64; 6]| amax6(f) <= FP_TOL * amax6(x).max(1.0);
        let x = [300.0, 0.5, 120.0, 800.0, 0.0, 42.0];
        let mut k = 5;
        for scale in [1e-13, 1e-12, 8e-10, 8.1e-10, 1e-9, 1.0] {
            for _ in 0..20 {
                let f: [f64; 6] = std::array::from_fn(|_| scale * 800.0 * rnd(&mut k));
                assert_eq!(converged(&f, &x), reference(&f, &x));
                let small = x.map(|v| v * 1e-3);
                assert_eq!(converged(&f, &small), reference(&f, &small));
            }
        }
        let mut f = [0.0; 6];
        assert!(converged(&f, &x));
        f[2] = f64::NAN;
        assert!(!converged(&f, &x) && !reference(&f, &x));
        let mut xn = x;
        xn[1] = f64::NAN;
        let fx = residual(&xn, &[0.0; 6]);
        assert!(!converged(&fx, &xn) && !reference(&fx, &xn));
    }

    /// A deterministic spread of values in [−1, 1] (the sine of a Weyl sequence).
    fn rnd(k: &mut u64) -> f64 {
        *k += 1;
        (*k as f64 * 7.390_120_3).sin()
    }

    /// A map with a leg basis that is not orthogonal (u·a = c ≠ 0) and random Y, s0, h, with the
    /// Cartesian vectors (u, b, a) and h of each leg.
    fn random_map(k: &mut u64) -> (Reduced, [[V3; 3]; 3], [V3; 3]) {
        let v = |k: &mut u64| V3::new(rnd(k), rnd(k), rnd(k));
        let mut basis = [[V3::zeros(); 3]; 3];
        let mut h = [V3::zeros(); 3];
        let mut red = Reduced {
            s0: Coords::default(),
            yc: [[0.0; 6]; 6],
            yb: [[0.0; 2]; 3],
            hu: [0.0; 3],
            hb: [0.0; 3],
            bb: [0.0; 3],
            c: [0.0; 3],
        };
        for n in 0..3 {
            let a = v(k).normalize();
            let u = (v(k).normalize() + 0.3 * a).normalize();
            let b = a.cross(&u);
            let c = u.dot(&a);
            basis[n] = [u, b, a];
            let (hu, hb, ha) = (100.0 * rnd(k), 100.0 * rnd(k), 100.0 * rnd(k));
            h[n] = hu * u + hb * b + ha * a;
            red.hu[n] = hu;
            red.hb[n] = hb;
            red.bb[n] = 1.0 - c * c;
            red.c[n] = c;
            red.s0.al[n] = 300.0 * rnd(k);
            red.s0.be[n] = 300.0 * rnd(k);
            red.s0.ga[n] = 300.0 * rnd(k);
            for col in 0..6 {
                red.yc[col][n] = 0.1 * rnd(k);
                red.yc[col][3 + n] = 0.1 * rnd(k);
            }
            red.yb[n] = [0.1 * rnd(k), 0.1 * rnd(k)];
        }
        (red, basis, h)
    }

    /// [`random_map`] and a point x of positive normals (N).
    fn random_point(k: &mut u64) -> (Reduced, [[V3; 3]; 3], [V3; 3], [f64; 6]) {
        let (red, basis, h) = random_map(k);
        let x = std::array::from_fn(|_| 500.0 * (1.0 + rnd(k)));
        (red, basis, h, x)
    }

    #[test]
    fn norms_in_the_leg_basis_equal_the_cartesian_norms() {
        // N_S = |α u + β b + γ a| and N_R = |F_R ⟂ a| with F_R = F_S + h, for a leg basis with
        // u·a ≠ 0, against the vectors themselves.
        let mut k = 7;
        for _ in 0..20 {
            let (red, basis, h, x) = random_point(&mut k);
            let s = red.s(&x);
            let g = red.norms(&s);
            for n in 0..3 {
                let [u, b, a] = basis[n];
                let fs = s.al[n] * u + s.be[n] * b + s.ga[n] * a;
                let fr = fs + h[n];
                let radial = fr - fr.dot(&a) * a;
                assert!((g[3 + n] - fs.norm()).abs() <= 1e-12 * fs.norm(), "S{n}");
                assert!((g[n] - radial.norm()).abs() <= 1e-12 * fr.norm(), "R{n}");
            }
        }
    }

    #[test]
    fn jacobian_equals_finite_differences() {
        // ∂g/∂x by central differences of g(s(x)) (the map is smooth away from zero norms).
        let mut k = 11;
        for _ in 0..20 {
            let (red, _, _, x) = random_point(&mut k);
            let s = red.s(&x);
            let m = red.jacobian(&s, &red.norms(&s));
            let d = 1e-3;
            for c in 0..6 {
                let (mut xp, mut xm) = (x, x);
                xp[c] += d;
                xm[c] -= d;
                let (gp, gm) = (red.norms(&red.s(&xp)), red.norms(&red.s(&xm)));
                for i in 0..6 {
                    let fd = (gp[i] - gm[i]) / (2.0 * d);
                    assert!(
                        (m[i][c] - fd).abs() <= 1e-7,
                        "({i}, {c}): {} vs {fd}",
                        m[i][c]
                    );
                }
            }
        }
    }

    #[test]
    fn chord_reaches_the_fixed_point_of_the_map() {
        // The chord's x is a fixed point of g(s(x)) to the reference tolerance, its s is s(x)
        // and its g is g(s(x)).
        let mut k = 3;
        for _ in 0..20 {
            let (red, _, _) = random_map(&mut k);
            let (x, steps, s, g) = chord(&red, false).expect("small gain: the chord converges");
            assert!(steps > 0);
            assert_eq!(s, red.s(&x));
            assert_eq!(g, red.norms(&s));
            let f = residual(&x, &g);
            assert!(amax6(&f) <= FP_TOL * amax6(&x).max(1.0));
            let (xn, _, _, _) = newton(&red).expect("Newton converges too");
            assert!((0..6).all(|i| (x[i] - xn[i]).abs() <= 1e-11 * amax6(&x)));
        }
    }

    #[test]
    fn substitution_then_chord_reaches_newtons_fixed_point() {
        // Y scaled from a loop gain of a few per cent to one above 1: the substitution steps
        // (with their Neumann terms) converge alone at small gain, hand a better start to the
        // chord at medium gain (rarer since the terms: 7 of 120 here), take no step when they
        // do not lower ‖F‖; wherever the chord converges after them, the point is Newton's (and
        // the plain chord's) to 1e-10, with s = s(x), g = g(s(x)).
        let mut k = 5;
        let (mut alone, mut handed, mut none) = (0, 0, 0);
        for scale in [0.03, 0.3, 1.0, 3.0, 30.0, 100.0] {
            for _ in 0..20 {
                let (mut red, _, _) = random_map(&mut k);
                for col in red.yc.iter_mut() {
                    col.iter_mut().for_each(|v| *v *= scale);
                }
                red.yb.iter_mut().flatten().for_each(|v| *v *= scale);
                let x0 = red.norms(&red.s0);
                let s0 = red.s(&x0);
                let g0 = red.norms(&s0);
                let start = (x0, s0, g0, residual(&x0, &g0));
                let ((xs, ss, gs, fs), ks, done) = substitution(&red, start, 0);
                assert_eq!(
                    (ss, gs, fs),
                    (red.s(&xs), red.norms(&ss), residual(&xs, &gs))
                );
                assert!(norm6(&fs) <= norm6(&start.3));
                match (ks, done) {
                    (_, true) => alone += 1,
                    (0, false) => none += 1,
                    _ => handed += 1,
                }
                let Some((x, steps, s, g)) = chord(&red, true) else {
                    continue;
                };
                assert!(steps >= ks);
                assert_eq!(s, red.s(&x));
                assert_eq!(g, red.norms(&s));
                assert!(amax6(&residual(&x, &g)) <= FP_TOL * amax6(&x).max(1.0));
                let (xn, _, _, _) = newton(&red).expect("Newton converges where the chord did");
                let close = |y: &[f64; 6]| (0..6).all(|i| (x[i] - y[i]).abs() <= 1e-10 * amax6(&x));
                assert!(close(&xn), "scale {scale}: {x:?} vs {xn:?}");
                if let Some((xc, _, _, _)) = chord(&red, false) {
                    assert!(close(&xc), "scale {scale}");
                }
            }
        }
        assert!(
            alone >= 10 && handed >= 5 && none >= 10,
            "{alone} {handed} {none}"
        );
    }
    #[test]
    fn jacobian_products_equal_the_jacobian() {
        // (∂g/∂x)·v from the gradients and Y·v (Reduced::jvp) equals the formed ∂g/∂x times v.
        let mut k = 13;
        for _ in 0..20 {
            let (red, _, _, x) = random_point(&mut k);
            let s = red.s(&x);
            let g = red.norms(&s);
            let m = red.jacobian(&s, &g);
            let v: [f64; 6] = std::array::from_fn(|_| 100.0 * rnd(&mut k));
            let p = red.jvp(&red.grad(&s, &g), &v);
            let scale = amax6(&v) * m.iter().flatten().fold(0.0_f64, |a, b| a.max(b.abs()));
            for i in 0..6 {
                let mv: f64 = (0..6).map(|c| m[i][c] * v[c]).sum();
                assert!((p[i] - mv).abs() <= 1e-13 * scale, "{i}: {} vs {mv}", p[i]);
            }
        }
    }

    #[test]
    fn neumann_terms_take_fewer_steps_than_plain_substitution() {
        // At loop gains of a few per cent to ≈ 0.3 the steps with the Neumann terms reach the
        // reference tolerance in at most half the plain substitution steps x ← g(s(x)) (the
        // same test, the same start), at the same fixed point to 1e-11.
        let mut k = 17;
        let (mut fewer, mut tried) = (0, 0);
        for scale in [0.1, 0.3, 1.0] {
            for _ in 0..20 {
                let (mut red, _, _) = random_map(&mut k);
                for col in red.yc.iter_mut() {
                    col.iter_mut().for_each(|v| *v *= scale);
                }
                red.yb.iter_mut().flatten().for_each(|v| *v *= scale);
                let mut x = red.norms(&red.s0);
                let mut plain = 0;
                let mut f = residual(&x, &red.norms(&red.s(&x)));
                while !converged(&f, &x) && plain < 200 {
                    x = red.norms(&red.s(&x));
                    f = residual(&x, &red.norms(&red.s(&x)));
                    plain += 1;
                }
                let x0 = red.norms(&red.s0);
                let s0 = red.s(&x0);
                let g0 = red.norms(&s0);
                let ((xs, _, _, _), ks, done) =
                    substitution(&red, (x0, s0, g0, residual(&x0, &g0)), 0);
                if !converged(&f, &x) || !done {
                    continue;
                }
                tried += 1;
                assert!((0..6).all(|i| (x[i] - xs[i]).abs() <= 1e-11 * amax6(&x)));
                if 2 * ks <= plain {
                    fewer += 1;
                }
            }
        }
        assert!(tried >= 30 && fewer == tried, "{fewer} of {tried}");
    }
}
