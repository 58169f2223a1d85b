//! The planar fast path of [`super::Solver`]: `(X, Ẋ, Ẍ) => τ_ideal, τ, normals, loads` for the
//! robots of docs/model.md §1, where every leg lies in a plane y = const.
//!
//! # What planarity buys (docs/model.md §1, §6, §7)
//!
//! Every revolute axis is ŷ and the legs are planar, so every body rotates about ŷ only:
//! ω_platform = −θ̇ ŷ, ω_leg = −φ̇ ŷ, and the spherical joints' relative ω is along ŷ too. Then:
//!
//! - the Euler moment of a body with rotation R about ŷ is I_w α + ω × I_w ω =
//!   α_y·R(I e_y) + ω_y²·ŷ × R(I e_y): one body-frame column I e_y, no R I Rᵀ; its ŷ component
//!   is α_y I_yy (R keeps ŷ);
//! - the leg's moment about its own axis (docs/model.md §6, `solver.rs`) is, with a_n = ŷ × u_n,
//!   c_n = α_leg (I_b,yy + I_r,yy) + p a·f_b + (ρ − m) a·f_r, and w_n·a_n = ρ_n, so
//!   β_n = −c_n/ρ_n;
//! - each body's force is best written in the orthonormal leg basis (u_n, a_n, ŷ): base
//!   acceleration p(α a − ω² u), rod acceleration ((ρ − m)α + 2 q̇ ω) a + (q̈ − (ρ − m) ω²) u;
//! - F_S,n = α_n u_n + β_n a_n + γ_n ŷ, so N_S = √(α² + β² + γ²), N_R = |(α + h_u, β + h_a)|
//!   with h = f_r + f_b in-plane, the lateral prismatic force is (β + f_r,a) a + (γ + f_r,y) ŷ and
//!   τ_n = α_n + f_r,u − f_P,n (paper eq. 28);
//! - every friction load is about ŷ (revolute, spherical) or along u_n (prismatic). The
//!   revolute and spherical ones change only w = (Δc_1, Δc_2, Δc_3, ΔM_p,y): Δc_n = −T_R,n + T_S,n,
//!   ΔM_p,y = −Σ T_S,n. The nine unknowns s = (α, β, γ) are affine in w, s = s_v + B w (B 9 × 4:
//!   four homogeneous block solves; the β rows are diagonal, −1/ρ_n), and w = E N with E 4 × 6
//!   sparse (per-normal Coulomb coefficients). The loop ∂g/∂N = G B E has rank ≤ 4.
//!
//! The fixed point N = g(s_v + B E N) on the six revolute and spherical normals is solved by the
//! same chord iteration as the general path (same start, same stopping test [`FP_TOL`], same
//! stall rule), with the chord matrix I − G₀BE inverted through the 4 × 4 matrix
//! I − E G₀ B (Woodbury). The result is accepted by the same induced-norm bound on the loop gain.
//!
//! Anything else — a sample that is not finite, a short leg or a stroke violation, a nearly
//! singular block, a chord that stalls, a loop-gain bound ≥ 1, a request for the 42 reactions,
//! or a robot whose legs are planar only to within the config tolerance (not to
//! [`PLANAR_TOL`]) — is handed to the general structured path in `solver.rs`, which gives the
//! result or the error exactly as before.

use super::common::{
    amax6, gain_bound, inverse3, norm6, Lu, Options, Output, Status, BLOCK_COND_MAX, CHORD_MAX_ITER,
};
use crate::dynamics::newton_euler::{LegReactions, Normals, Reactions};
use crate::friction::coupled::FP_TOL;
use crate::friction::FrictionLoads;
use crate::kinematics::{check_leg, State};
use crate::model::{Coupling, Robot, SignModel};
use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// Largest |d_n,y| / L_c (the constant out-of-plane offset of leg n) for which the planar path
/// is used. Neglecting it changes the forces by about that relative amount, far below the
/// 1e-10 agreement with the dense path.
pub const PLANAR_TOL: f64 = 1e-12;

/// The robot's constants in the form the planar path uses (built once per solver).
#[derive(Debug, Clone)]
pub(super) struct Planar {
    /// R_n, (x, z) components, m.
    base: [[f64; 2]; 3],
    /// s_n in the platform frame, m.
    joints: [V3; 3],
    /// L_n, m.
    zero_len: [f64; 3],
    /// Out-of-plane lever r_n,y = s_n,y − c_y of each ball about the platform COM, m (constant).
    r_y: [f64; 3],
    /// Platform COM c in the platform frame, m.
    com: V3,
    /// Platform mass, kg, and I_p e_y (body frame, about the COM), kg·m².
    m_p: f64,
    ip_y: V3,
    /// Base and rod masses, kg; their COM offsets p (from R_n) and m (from S_n), m.
    m_b: f64,
    m_r: f64,
    p: f64,
    m: f64,
    /// I_b,yy + I_r,yy, kg·m².
    i_leg: f64,
    /// I_b e_y and I_r e_y in the leg frame, kg·m² (for the reactions' full moments).
    ib_y: V3,
    ir_y: V3,
    /// Gravity, m/s².
    g: V3,
    /// Load force and moment on the platform at O2, N and N·m.
    load_f: V3,
    load_m: V3,
    /// μ_c and f_v of the prismatic, revolute and spherical joints; r_R, r_S.
    mu_p: f64,
    fv_p: f64,
    mu_r: f64,
    fv_r: f64,
    mu_s: f64,
    fv_s: f64,
    rr: f64,
    rs: f64,
    sign: SignModel,
    coupling: Coupling,
    stroke: Option<[f64; 2]>,
    /// Leg-length floor, m, and 1/L_c.
    min_rho: f64,
    inv_lc: f64,
}

impl Planar {
    /// `(robot, L_c, ρ_min) => constants`, or `None` if some leg's constant offset
    /// d_n,y = O2_y + s_n,y − R_n,y exceeds [`PLANAR_TOL`]·L_c (then the general path serves).
    pub(super) fn new(robot: &Robot, lc: f64, min_rho: f64) -> Option<Self> {
        let g = &robot.geometry;
        let y0 = g.platform_y();
        for n in 0..3 {
            let dy = (y0 + g.platform_joints[n].y) - g.base_joints[n].y;
            if !(dy.abs() <= PLANAR_TOL * lc) {
                return None;
            }
        }
        let col_y = |i: &M3| V3::new(i[(0, 1)], i[(1, 1)], i[(2, 1)]);
        let com = robot.platform.com;
        let fr = &robot.friction;
        Some(Planar {
            base: std::array::from_fn(|n| [g.base_joints[n].x, g.base_joints[n].z]),
            joints: g.platform_joints,
            zero_len: g.zero_lengths,
            r_y: std::array::from_fn(|n| g.platform_joints[n].y - com.y),
            com,
            m_p: robot.platform.mass,
            ip_y: col_y(&robot.platform.inertia),
            m_b: robot.base.mass,
            m_r: robot.rod.mass,
            p: robot.base.com_offset,
            m: robot.rod.com_offset,
            i_leg: robot.base.inertia[(1, 1)] + robot.rod.inertia[(1, 1)],
            ib_y: col_y(&robot.base.inertia),
            ir_y: col_y(&robot.rod.inertia),
            g: robot.gravity,
            load_f: robot.load.force,
            load_m: robot.load.moment,
            mu_p: fr.prismatic.coulomb,
            fv_p: fr.prismatic.viscous,
            mu_r: fr.revolute.coulomb,
            fv_r: fr.revolute.viscous,
            mu_s: fr.spherical.coulomb,
            fv_s: fr.spherical.viscous,
            rr: fr.revolute_radius,
            rs: fr.spherical_radius,
            sign: fr.sign,
            coupling: fr.coupling,
            stroke: g.stroke,
            min_rho,
            inv_lc: 1.0 / lc,
        })
    }
}

/// One sample's planar data: leg geometry and rates, the right-hand-side offsets in the leg
/// bases, the two inverted platform blocks and the frictionless solution.
#[derive(Debug, Clone, Copy, Default)]
struct Sample {
    /// u_n, (x, z); a_n = ŷ × u_n = (u_z, −u_x).
    u: [[f64; 2]; 3],
    /// ρ_n, m.
    rho: [f64; 3],
    /// q̇_n, m/s.
    qd: [f64; 3],
    /// ω_leg,n and ω_platform about ŷ, rad/s; α_leg,n about ŷ, rad/s².
    w_leg: [f64; 3],
    al_leg: [f64; 3],
    w_p: f64,
    /// Rod force f_r,n = m_r (a − g) in (u, a, ŷ), N.
    fr_u: [f64; 3],
    fr_a: [f64; 3],
    fr_y: [f64; 3],
    /// Base force f_b,n = m_b (a − g) in (u, a, ŷ), N (reactions only).
    fb: [[f64; 3]; 3],
    /// h_n = f_r + f_b in (u, a), N (F_R = F_S + h).
    h_u: [f64; 3],
    h_a: [f64; 3],
    /// β column of the in-plane block: (a_x, a_z, r·u/L_c).
    col_b: [V3; 3],
    /// Inverses of the scaled blocks P̃ (α) and Q̃ (γ).
    pinv: M3,
    qinv: M3,
    /// Frictionless (α, β, γ).
    ideal: Abc,
}

/// The sliding speeds of one planar sample about ŷ and along the legs, as the friction law
/// sees them (docs/model.md §1: every rotation is about ŷ): the revolute joints' ω_leg,n·ŷ
/// (rad/s), the prismatic joints' q̇_n (m/s) and the ball joints' relative rotation
/// (ω_platform − ω_leg,n)·ŷ (rad/s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SlidingSpeeds {
    /// ω_leg,n·ŷ, rad/s.
    pub revolute: [f64; 3],
    /// q̇_n, m/s.
    pub prismatic: [f64; 3],
    /// (ω_platform − ω_leg,n)·ŷ, rad/s.
    pub spherical: [f64; 3],
}

/// The nine ball-force coordinates F_S,n = α_n u_n + β_n a_n + γ_n ŷ, N.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Abc {
    al: [f64; 3],
    be: [f64; 3],
    ga: [f64; 3],
}

/// Platform rotation R_y(β) applied to a body-frame vector v: (c v_x + s v_z, v_y, −s v_x + c v_z).
#[inline(always)]
fn rot(c: f64, s: f64, v: &V3) -> V3 {
    V3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
}

/// Euler moment of a body rotating about ŷ, `(α_y, ω_y, v = R(I e_y)) =>
/// α_y v + ω_y² ŷ × v` (ŷ × v = (v_z, 0, −v_x)).
#[inline(always)]
fn euler_y(al: f64, w: f64, v: &V3) -> V3 {
    let w2 = w * w;
    V3::new(al * v.x + w2 * v.z, al * v.y, al * v.z - w2 * v.x)
}

impl Planar {
    /// `(X, Ẋ, Ẍ) => sample`, or `None` when the general path must decide (short leg, stroke,
    /// singular block). Kinematics as `kin.rs` in the plane (paper eqs 4–7, docs/model.md §3):
    /// S = O2 + R_p s, Ṡ = v + ω_p ŷ × r, S̈ = a + α_p ŷ × r − ω_p² r; q̇ = u·Ṡ,
    /// ω_leg = a·Ṡ/ρ, α_leg = (a·S̈ − 2 q̇ ω_leg)/ρ, q̈ = u·S̈ + ρ ω_leg²; then the body forces,
    /// c_n, the blocks and the frictionless solve (module comment).
    #[cfg(test)]
    fn sample(&self, st: &State, smp: &mut Sample) -> Option<()> {
        self.sample_with_load(st, &self.load_f, &self.load_m, smp)
    }

    /// `Planar::sample` with the load wrench (F, M) at O2 given per sample (N, N·m, fixed
    /// frame) instead of the robot's.
    #[inline]
    fn sample_with_load(
        &self,
        st: &State,
        load_f: &V3,
        load_m: &V3,
        smp: &mut Sample,
    ) -> Option<()> {
        let (x, xd, xdd) = (&st.pos, &st.vel, &st.acc);
        let (sb, cb) = (std::f64::consts::FRAC_PI_2 - x[2]).sin_cos();
        let (wp, alp) = (-xd[2], -xdd[2]);
        let wp2 = wp * wp;
        let il = self.inv_lc;
        // Platform: COM offset rc = R_p c, COM acceleration a + α ŷ × rc − ω² rc (in-plane).
        let rc = rot(cb, sb, &self.com);
        let acc_c = [
            xdd[0] + alp * rc.z - wp2 * rc.x,
            xdd[1] - alp * rc.x - wp2 * rc.z,
        ];
        let g = &self.g;
        let fp = V3::new(
            self.m_p * (acc_c[0] - g.x) - load_f.x,
            -self.m_p * g.y - load_f.y,
            self.m_p * (acc_c[1] - g.z) - load_f.z,
        );
        // M_p = Euler − M_load − (O2 − c) × F_load, with O2 − c = −rc.
        let mp = euler_y(alp, wp, &rot(cb, sb, &self.ip_y)) - load_m + rc.cross(load_f);
        let mut p = M3::zeros();
        let mut q = M3::zeros();
        let mut c0 = [0.0; 3];
        for n in 0..3 {
            let r = rot(cb, sb, &self.joints[n]);
            let sv = [xd[0] + wp * r.z, xd[1] - wp * r.x];
            let sa = [
                xdd[0] + alp * r.z - wp2 * r.x,
                xdd[1] - alp * r.x - wp2 * r.z,
            ];
            let d = [x[0] + r.x - self.base[n][0], x[1] + r.z - self.base[n][1]];
            let rho = (d[0] * d[0] + d[1] * d[1]).sqrt();
            check_leg(n, rho, rho - self.zero_len[n], self.min_rho, self.stroke).ok()?;
            let irho = 1.0 / rho;
            let u = [d[0] * irho, d[1] * irho];
            // a = (u_z, −u_x): a·v = u_z v_x − u_x v_z.
            let qd = u[0] * sv[0] + u[1] * sv[1];
            let wl = (u[1] * sv[0] - u[0] * sv[1]) * irho;
            let alpha_l = ((u[1] * sa[0] - u[0] * sa[1]) - 2.0 * qd * wl) * irho;
            let qdd = u[0] * sa[0] + u[1] * sa[1] + rho * wl * wl;
            let (gu, ga) = (g.x * u[0] + g.z * u[1], g.x * u[1] - g.z * u[0]);
            let lr = rho - self.m;
            let fb_u = self.m_b * (-self.p * wl * wl - gu);
            let fb_a = self.m_b * (self.p * alpha_l - ga);
            let fr_u = self.m_r * (qdd - lr * wl * wl - gu);
            let fr_a = self.m_r * (lr * alpha_l + 2.0 * qd * wl - ga);
            c0[n] = alpha_l * self.i_leg + self.p * fb_a + lr * fr_a;
            smp.u[n] = u;
            smp.rho[n] = rho;
            smp.qd[n] = qd;
            smp.w_leg[n] = wl;
            smp.fr_u[n] = fr_u;
            smp.fr_a[n] = fr_a;
            smp.fr_y[n] = -self.m_r * g.y;
            smp.al_leg[n] = alpha_l;
            smp.fb[n] = [fb_u, fb_a, -self.m_b * g.y];
            smp.h_u[n] = fr_u + fb_u;
            smp.h_a[n] = fr_a + fb_a;
            // Lever of the ball about the platform COM, in-plane: r − rc.
            let (rx, rz) = (r.x - rc.x, r.z - rc.z);
            smp.col_b[n] = V3::new(u[1], -u[0], (rx * u[0] + rz * u[1]) * il);
            // In-plane block column (u_x, u_z, (r × u)_y/L_c); out-of-plane (1, −r_z/L_c, r_x/L_c).
            p[(0, n)] = u[0];
            p[(1, n)] = u[1];
            p[(2, n)] = (rz * u[0] - rx * u[1]) * il;
            q[(0, n)] = 1.0;
            q[(1, n)] = -rz * il;
            q[(2, n)] = rx * il;
        }
        smp.w_p = wp;
        match inverse3(&p) {
            Some((inv, cond)) if cond <= BLOCK_COND_MAX => smp.pinv = inv,
            _ => return None,
        }
        match inverse3(&q) {
            Some((inv, cond)) if cond <= BLOCK_COND_MAX => smp.qinv = inv,
            _ => return None,
        }
        let be = [
            -c0[0] / smp.rho[0],
            -c0[1] / smp.rho[1],
            -c0[2] / smp.rho[2],
        ];
        let rin = V3::new(fp.x, fp.z, mp.y * il);
        let rout = V3::new(fp.y, mp.x * il, mp.z * il);
        smp.ideal = self.block_solve(smp, be, rin, rout);
        Some(())
    }

    /// `(β, in-plane rhs, out-of-plane rhs) => (α, β, γ)`, the block solve of docs/model.md §6:
    /// P̃ α = rin − Σ β_n (a_x, a_z, r·u/L_c); F_in,n = α_n u_n + β_n a_n;
    /// Q̃ γ = rout − (0, Σ r_y F_in,z, −Σ r_y F_in,x)/L_c. Linear in (β, rin, rout).
    #[inline(always)]
    fn block_solve(&self, smp: &Sample, be: [f64; 3], mut rin: V3, mut rout: V3) -> Abc {
        for n in 0..3 {
            rin -= be[n] * smp.col_b[n];
        }
        let al = smp.pinv * rin;
        for n in 0..3 {
            let u = &smp.u[n];
            let fx = al[n] * u[0] + be[n] * u[1];
            let fz = al[n] * u[1] - be[n] * u[0];
            let k = self.r_y[n] * self.inv_lc;
            rout.y -= k * fz;
            rout.z += k * fx;
        }
        let ga = smp.qinv * rout;
        Abc {
            al: al.into(),
            be,
            ga: ga.into(),
        }
    }
}

/// The planar friction law at one sample (docs/model.md §7, as [`crate::friction::model::FrictionLaw`]
/// with every torque about ŷ): per joint a viscous part v and a Coulomb part k per newton of
/// normal force, load = v + k N. Revolute: ω_R = ω_leg, T_R = −r_R(f_v r_R ω_R + μ N sgn(r_R ω_R));
/// prismatic: f_P = −(f_v q̇ + μ N sgn q̇); spherical: ω_S = ω_p − ω_leg,
/// T_S,y = −r_S(f_v r_S ω_S + μ N sgn(r_S|ω_S|)·ω_S/|ω_S|).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Law {
    v_r: [f64; 3],
    k_r: [f64; 3],
    v_p: [f64; 3],
    k_p: [f64; 3],
    v_s: [f64; 3],
    k_s: [f64; 3],
}

impl Law {
    /// `(constants, sample) => law`.
    #[inline]
    fn new(c: &Planar, smp: &Sample) -> Self {
        let (rr, rs) = (c.rr, c.rs);
        let mut l = Law::default();
        for n in 0..3 {
            let wr = smp.w_leg[n];
            l.v_r[n] = -rr * c.fv_r * rr * wr;
            l.k_r[n] = -rr * c.mu_r * c.sign.sign(rr * wr);
            let qd = smp.qd[n];
            l.v_p[n] = -c.fv_p * qd;
            l.k_p[n] = -c.mu_p * c.sign.sign(qd);
            let ws = smp.w_p - wr;
            l.v_s[n] = -rs * c.fv_s * rs * ws;
            let s = c.sign.sign(rs * ws.abs());
            l.k_s[n] = if s == 0.0 {
                0.0
            } else {
                -rs * c.mu_s * s * ws.signum()
            };
        }
        l
    }
}

/// The affine map N ↦ s = s_v + B E N of the fixed point on the six active normals
/// x = (N_R1, N_R2, N_R3, N_S1, N_S2, N_S3), with the in-plane offsets of N_R.
struct Loop {
    /// s at N = 0 (viscous loads only).
    s_v: Abc,
    /// ∂α/∂w (3 × 4), ∂β_n/∂w_n = −1/ρ_n, ∂γ/∂w (3 × 4).
    da: [[f64; 4]; 3],
    db: [f64; 3],
    dg: [[f64; 4]; 3],
    /// E: w_n = −k_R,n N_R,n + k_S,n N_S,n, w_4 = −Σ k_S,n N_S,n.
    k_r: [f64; 3],
    k_s: [f64; 3],
    h_u: [f64; 3],
    h_a: [f64; 3],
}

/// 6-vectors and 6 × 4 matrices of the fixed point.
type V6 = [f64; 6];
type M64 = [[f64; 4]; 6];

/// `(a, b) => a − b`.
#[inline(always)]
fn sub6(a: &V6, b: &V6) -> V6 {
    let mut d = *a;
    for (di, bi) in d.iter_mut().zip(b) {
        *di -= bi;
    }
    d
}

impl Loop {
    /// `(sample, law) => loop`: B from four homogeneous block solves (unit Δc_n, unit ΔM_p,y),
    /// s_v = s_ideal + B w_v with w_v the viscous part of w.
    #[inline]
    fn new(c: &Planar, smp: &Sample, law: &Law) -> Self {
        let zero = V3::zeros();
        let mut da = [[0.0; 4]; 3];
        let mut dg = [[0.0; 4]; 3];
        let db = [-1.0 / smp.rho[0], -1.0 / smp.rho[1], -1.0 / smp.rho[2]];
        for k in 0..4 {
            let mut be = [0.0; 3];
            let mut rin = zero;
            if k < 3 {
                be[k] = db[k];
            } else {
                rin.z = c.inv_lc;
            }
            let col = c.block_solve(smp, be, rin, zero);
            for n in 0..3 {
                da[n][k] = col.al[n];
                dg[n][k] = col.ga[n];
            }
        }
        let wv = [
            -law.v_r[0] + law.v_s[0],
            -law.v_r[1] + law.v_s[1],
            -law.v_r[2] + law.v_s[2],
            -(law.v_s[0] + law.v_s[1] + law.v_s[2]),
        ];
        let mut lp = Loop {
            s_v: smp.ideal,
            da,
            db,
            dg,
            k_r: law.k_r,
            k_s: law.k_s,
            h_u: smp.h_u,
            h_a: smp.h_a,
        };
        lp.s_v = lp.s_of_w(&smp.ideal, &wv);
        lp
    }

    /// `(s₀, w) => s₀ + B w`.
    #[inline(always)]
    fn s_of_w(&self, s0: &Abc, w: &[f64; 4]) -> Abc {
        let mut s = *s0;
        for n in 0..3 {
            let (a, g) = (&self.da[n], &self.dg[n]);
            s.al[n] += a[0] * w[0] + a[1] * w[1] + a[2] * w[2] + a[3] * w[3];
            s.be[n] += self.db[n] * w[n];
            s.ga[n] += g[0] * w[0] + g[1] * w[1] + g[2] * w[2] + g[3] * w[3];
        }
        s
    }

    /// `x => w = E x` (also E f for a residual f).
    #[inline(always)]
    fn w_of_x(&self, x: &V6) -> [f64; 4] {
        let ts = [self.k_s[0] * x[3], self.k_s[1] * x[4], self.k_s[2] * x[5]];
        [
            ts[0] - self.k_r[0] * x[0],
            ts[1] - self.k_r[1] * x[1],
            ts[2] - self.k_r[2] * x[2],
            -(ts[0] + ts[1] + ts[2]),
        ]
    }

    /// `x => s(x) = s_v + B E x`.
    #[inline(always)]
    fn s_of_x(&self, x: &V6) -> Abc {
        self.s_of_w(&self.s_v, &self.w_of_x(x))
    }

    /// `s => g(s)`: N_R,n = |(α + h_u, β + h_a)|, N_S,n = |(α, β, γ)|.
    #[inline(always)]
    fn norms(&self, s: &Abc) -> V6 {
        let mut g = [0.0; 6];
        for n in 0..3 {
            let (ru, ra) = (s.al[n] + self.h_u[n], s.be[n] + self.h_a[n]);
            g[n] = (ru * ru + ra * ra).sqrt();
            g[3 + n] = (s.al[n] * s.al[n] + s.be[n] * s.be[n] + s.ga[n] * s.ga[n]).sqrt();
        }
        g
    }

    /// `s => G B` (6 × 4): the gradient of each norm (0 for a zero norm, as the reference)
    /// times the rows of B.
    #[inline]
    fn grad_b(&self, s: &Abc, g: &V6) -> M64 {
        let mut gb = [[0.0; 4]; 6];
        for n in 0..3 {
            if g[n] > 0.0 {
                let inv = 1.0 / g[n];
                let (cu, ca) = ((s.al[n] + self.h_u[n]) * inv, (s.be[n] + self.h_a[n]) * inv);
                for k in 0..4 {
                    gb[n][k] = cu * self.da[n][k];
                }
                gb[n][n] += ca * self.db[n];
            }
            if g[3 + n] > 0.0 {
                let inv = 1.0 / g[3 + n];
                let (ca, cb, cg) = (s.al[n] * inv, s.be[n] * inv, s.ga[n] * inv);
                for k in 0..4 {
                    gb[3 + n][k] = ca * self.da[n][k] + cg * self.dg[n][k];
                }
                gb[3 + n][n] += cb * self.db[n];
            }
        }
        gb
    }

    /// `G B => ∂g/∂x = G B E` (6 × 6): column R_n = −k_R,n (GB)_n, column S_n =
    /// k_S,n ((GB)_n − (GB)_4).
    #[inline]
    fn map_jacobian(&self, gb: &M64) -> [[f64; 6]; 6] {
        let mut m = [[0.0; 6]; 6];
        for (mi, r) in m.iter_mut().zip(gb) {
            for n in 0..3 {
                mi[n] = -self.k_r[n] * r[n];
                mi[3 + n] = self.k_s[n] * (r[n] - r[3]);
            }
        }
        m
    }

    /// Chord iteration on F(x) = x − g(s(x)) from x₀ = g(s_v), as the general path's `chord`:
    /// J₀ = I − G₀BE at x₀, applied as J₀⁻¹f = f + G₀B K₀⁻¹ E f with K₀ = I₄ − E G₀ B (Woodbury);
    /// stop at ‖F‖∞ ≤ FP_TOL·max(1, ‖x‖∞), give up when ‖F‖₂ fails to halve or after
    /// [`CHORD_MAX_ITER`] steps. `loop => Some((x, steps, s(x), G B at x))`.
    fn chord(&self) -> Option<(V6, usize, Abc, M64)> {
        let mut x = self.norms(&self.s_v);
        let mut s = self.s_of_x(&x);
        let mut g = self.norms(&s);
        let mut gb = self.grad_b(&s, &g);
        let gb0 = gb;
        // K₀ = I − E G₀B: column k of G₀B is a 6-vector; E maps it to a 4-vector.
        let mut k0 = [[0.0; 4]; 4];
        for k in 0..4 {
            let col = [
                gb0[0][k], gb0[1][k], gb0[2][k], gb0[3][k], gb0[4][k], gb0[5][k],
            ];
            let e = self.w_of_x(&col);
            for i in 0..4 {
                k0[i][k] = -e[i];
            }
            k0[k][k] += 1.0;
        }
        // K₀⁻¹ explicitly (four LU solves, once): each step is then two short products with no
        // division on the iteration's critical path.
        let lu = Lu::new(k0)?;
        let mut kinv = [[0.0; 4]; 4];
        for c in 0..4 {
            let mut e = [0.0; 4];
            e[c] = 1.0;
            let col = lu.solve(&e);
            for i in 0..4 {
                kinv[i][c] = col[i];
            }
        }
        let mut f = sub6(&x, &g);
        let mut fn_prev = f64::INFINITY;
        for k in 0..=CHORD_MAX_ITER {
            if amax6(&f) <= FP_TOL * amax6(&x).max(1.0) {
                if k > 0 {
                    gb = self.grad_b(&s, &g);
                }
                return Some((x, k, s, gb));
            }
            let fnorm = norm6(&f);
            if !(fnorm < 0.5 * fn_prev) || k == CHORD_MAX_ITER {
                return None;
            }
            fn_prev = fnorm;
            let ef = self.w_of_x(&f);
            let mut y = [0.0; 4];
            for (yi, r) in y.iter_mut().zip(&kinv) {
                *yi = r[0] * ef[0] + r[1] * ef[1] + r[2] * ef[2] + r[3] * ef[3];
            }
            for (i, xi) in x.iter_mut().enumerate() {
                let r = &gb0[i];
                *xi -= f[i] + r[0] * y[0] + r[1] * y[1] + r[2] * y[2] + r[3] * y[3];
            }
            s = self.s_of_x(&x);
            g = self.norms(&s);
            f = sub6(&x, &g);
        }
        None
    }
}

/// `(u, v) => u × v` for an in-plane u = (u_x, 0, u_z).
#[inline(always)]
fn ucross(u: &[f64; 2], v: &V3) -> V3 {
    V3::new(-u[1] * v.y, u[1] * v.x - u[0] * v.z, u[0] * v.y)
}

impl Planar {
    /// `(sample, s = (α, β, γ), friction loads) => all 42 reactions` (docs/model.md §6 layout, as
    /// `Frame::reactions` of the general path), per leg with u3 = (u_x, 0, u_z), a3 = ŷ × u3:
    /// F_S = α u3 + β a3 + γ ŷ; F_P = F_S + f_r − f_P u3, τ = α + f_r,u − f_P,
    /// lateral = F_P − τ u3; F_R = F_S + f_r + f_b; M_P = m_r + T_S + m u3 × F_S;
    /// M_R = m_b − T_R ŷ + p u3 × F_R + M_P + (ρ − m − p) u3 × F_P with its ŷ part dropped, where
    /// m_b, m_r are the Euler moments α_leg R(I e_y) + ω_leg² ŷ × R(I e_y) (R = R_y(π/2 − φ)).
    fn reactions(&self, smp: &Sample, s: &Abc, fl: &FrictionLoads) -> Reactions {
        let mut r = Reactions::default();
        for (n, leg) in r.legs.iter_mut().enumerate() {
            let u = &smp.u[n];
            let u3 = V3::new(u[0], 0.0, u[1]);
            let a3 = V3::new(u[1], 0.0, -u[0]);
            let basis = |c: &[f64; 3]| c[0] * u3 + c[1] * a3 + V3::new(0.0, c[2], 0.0);
            let fs = basis(&[s.al[n], s.be[n], s.ga[n]]);
            let fr = basis(&[smp.fr_u[n], smp.fr_a[n], smp.fr_y[n]]);
            let fpv = fs + fr - fl.prismatic[n] * u3;
            let tau = s.al[n] + smp.fr_u[n] - fl.prismatic[n];
            let frv = fs + fr + basis(&smp.fb[n]);
            // Leg rotation R_y(π/2 − φ) with cos φ = u_x, sin φ = u_z.
            let rl = |v: &V3| V3::new(u[1] * v.x + u[0] * v.z, v.y, -u[0] * v.x + u[1] * v.z);
            let (al, w) = (smp.al_leg[n], smp.w_leg[n]);
            let mr = euler_y(al, w, &rl(&self.ir_y)) + fl.spherical[n];
            let mut mb = euler_y(al, w, &rl(&self.ib_y));
            mb.y -= fl.revolute[n];
            let mpm = mr + self.m * ucross(u, &fs);
            let lever = smp.rho[n] - self.m - self.p;
            let mut mrv = mb + self.p * ucross(u, &frv) + mpm + lever * ucross(u, &fpv);
            mrv.y = 0.0;
            *leg = LegReactions {
                revolute_axis: V3::y(),
                revolute_force: frv,
                revolute_moment: mrv,
                prismatic_force: fpv - tau * u3,
                drive: tau,
                prismatic_moment: mpm,
                ball_force: fs,
            };
        }
        r
    }

    /// `(X, Ẋ, Ẍ, options) => out`, or `None` when the general path must decide (module
    /// comment). Writes τ_ideal, τ, normals, loads, iterations, status, the loop-gain bound and,
    /// when asked, the reactions.
    pub(super) fn solve(&self, st: &State, opt: &Options, out: &mut Output) -> Option<()> {
        self.solve_with_load(st, &self.load_f, &self.load_m, opt, out)
    }

    /// [`Planar::solve`] with the load wrench (F, M) at O2 given for this sample (N, N·m,
    /// fixed frame) instead of the robot's.
    pub(super) fn solve_with_load(
        &self,
        st: &State,
        load_f: &V3,
        load_m: &V3,
        opt: &Options,
        out: &mut Output,
    ) -> Option<()> {
        let mut smp = Sample::default();
        self.sample_with_load(st, load_f, load_m, &mut smp)?;
        self.finish(&smp, opt, out)
    }

    /// [`Planar::solve`] gated on the sample's sliding speeds: `(X, Ẋ, Ẍ, options, accept) =>
    /// Some(true)` with `out` written when `accept` takes the speeds ([`SlidingSpeeds`], from
    /// the sample's own kinematics: no second kinematics pass), `Some(false)` with `out`
    /// untouched when it does not, `None` when the planar path does not serve the sample (as
    /// [`Planar::solve`]).
    pub(super) fn solve_if(
        &self,
        st: &State,
        opt: &Options,
        out: &mut Output,
        accept: impl FnOnce(&SlidingSpeeds) -> bool,
    ) -> Option<bool> {
        let mut smp = Sample::default();
        self.sample_with_load(st, &self.load_f, &self.load_m, &mut smp)?;
        let speeds = SlidingSpeeds {
            revolute: smp.w_leg,
            prismatic: smp.qd,
            spherical: std::array::from_fn(|n| smp.w_p - smp.w_leg[n]),
        };
        if !accept(&speeds) {
            return Some(false);
        }
        self.finish(&smp, opt, out).map(|()| true)
    }

    /// `(sample, options) => out` (τ_ideal, τ, normals, loads, iterations, status, the
    /// loop-gain bound, the reactions when asked), or `None` when the general path must decide.
    fn finish(&self, smp: &Sample, opt: &Options, out: &mut Output) -> Option<()> {
        let ideal = &smp.ideal;
        let tau_ideal = V3::from_fn(|n, _| ideal.al[n] + smp.fr_u[n]);
        if !tau_ideal.iter().all(|v| v.is_finite()) {
            return None;
        }
        let zero = FrictionLoads::zero();
        if !opt.friction {
            out.set_frictionless(tau_ideal);
            if opt.reactions {
                out.reactions_ideal = self.reactions(smp, ideal, &zero);
                out.reactions = out.reactions_ideal;
            }
            return Some(());
        }
        let law = Law::new(self, smp);
        let lp = Loop::new(self, smp, &law);
        // (active normals x, N_P source s, iterations, status, bound, final s).
        let (x, np_from, iterations, status, bound, s) = match self.coupling {
            Coupling::Coupled => {
                let (x, k, s, gb) = lp.chord()?;
                let b = gain_bound(&lp.map_jacobian(&gb), &x);
                if !(b < 1.0) {
                    return None;
                }
                (x, s, k, Status::Newton, b, s)
            }
            Coupling::OnePass => {
                // Normals from the frictionless solve (no viscous loads), as the paper.
                let x = lp.norms(ideal);
                let s = lp.s_of_x(&x);
                let g = lp.norms(&s);
                let b = gain_bound(&lp.map_jacobian(&lp.grad_b(&s, &g)), &x);
                (x, *ideal, 0, Status::OnePass, b, s)
            }
        };
        // N_P = |lateral prismatic force| = |(β + f_r,a, γ + f_r,y)|; prismatic friction changes
        // only τ (module comment of solver.rs), τ_n = α_n + f_r,u − f_P,n.
        let mut nrm = Normals::default();
        let mut loads = FrictionLoads::zero();
        let mut tau = V3::zeros();
        for n in 0..3 {
            let (la, ly) = (np_from.be[n] + smp.fr_a[n], np_from.ga[n] + smp.fr_y[n]);
            let np = (la * la + ly * ly).sqrt();
            nrm.revolute[n] = x[n];
            nrm.prismatic[n] = np;
            nrm.spherical[n] = x[3 + n];
            loads.revolute[n] = law.v_r[n] + law.k_r[n] * x[n];
            loads.prismatic[n] = law.v_p[n] + law.k_p[n] * np;
            loads.spherical[n] = V3::new(0.0, law.v_s[n] + law.k_s[n] * x[3 + n], 0.0);
            tau[n] = s.al[n] + smp.fr_u[n] - loads.prismatic[n];
        }
        if !tau.iter().all(|v| v.is_finite()) {
            return None;
        }
        out.tau_ideal = tau_ideal;
        out.tau = tau;
        out.normals = nrm;
        out.loads = loads;
        out.iterations = iterations;
        out.status = status;
        out.loop_gain_bound = bound;
        if opt.reactions {
            out.reactions_ideal = self.reactions(smp, ideal, &zero);
            out.reactions = self.reactions(smp, &s, &loads);
        }
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::Solver;
    use super::*;
    use crate::friction::model::{FrictionLaw, JointVelocities};
    use crate::model::presets::preset;

    /// A deterministic spread of states over the regular workspace (x ±4 cm, z 0.45–0.58 m,
    /// θ 50°–80°, speeds to 0.2 m/s and 1 rad/s, accelerations to 3 m/s² and 10 rad/s²).
    fn states(k: usize) -> Vec<State> {
        (0..k)
            .map(|i| {
                let t = i as f64 * 0.618_034;
                let f = |a: f64, b: f64| (a * t + b).sin();
                State {
                    pos: V3::new(
                        0.04 * f(1.3, 0.1),
                        0.515 + 0.065 * f(0.7, 0.2),
                        (65.0 + 15.0 * f(2.1, 0.3)).to_radians(),
                    ),
                    vel: V3::new(0.2 * f(3.1, 0.4), 0.2 * f(1.9, 0.5), f(2.7, 0.6)),
                    acc: V3::new(3.0 * f(4.3, 0.7), 3.0 * f(3.7, 0.8), 10.0 * f(5.1, 0.9)),
                }
            })
            .collect()
    }

    fn rel(a: &[f64], b: &[f64]) -> f64 {
        let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale
    }

    /// The planar path against the general path of the same solver (reactions on): τ_ideal, τ,
    /// normals, loads and both sets of 42 reactions to 1e-12 relative; same status, iterations
    /// and bound. Returns how many samples the fast path served itself.
    fn compare(robot: &Robot, coupling: Coupling) -> usize {
        let mut robot = robot.clone();
        robot.friction.coupling = coupling;
        let sv = Solver::with_options(
            &robot,
            Options {
                friction: true,
                reactions: true,
            },
        );
        assert!(sv.planar.is_some());
        let (mut a, mut b) = (Output::default(), Output::default());
        let mut fast_hits = 0;
        for st in states(300) {
            let ra = sv.solve(&st, &mut a);
            let rb = sv.solve_general(&st, &mut b);
            assert_eq!(ra.is_ok(), rb.is_ok(), "{ra:?} {rb:?}");
            if ra.is_err() {
                continue;
            }
            let tol = 1e-12;
            assert!(rel(a.tau_ideal.as_slice(), b.tau_ideal.as_slice()) < tol);
            assert!(rel(a.tau.as_slice(), b.tau.as_slice()) < tol);
            assert!(rel(&a.normals.to_array(), &b.normals.to_array()) < tol);
            let fl = |l: &FrictionLoads| {
                let mut v = vec![];
                for n in 0..3 {
                    v.extend([l.revolute[n], l.prismatic[n]]);
                    v.extend(l.spherical[n].iter());
                }
                v
            };
            assert!(rel(&fl(&a.loads), &fl(&b.loads)) < tol);
            assert!(rel(&a.reactions.components(), &b.reactions.components()) < tol);
            assert!(
                rel(
                    &a.reactions_ideal.components(),
                    &b.reactions_ideal.components()
                ) < tol
            );
            assert_eq!(a.status, b.status);
            assert_eq!(a.iterations, b.iterations);
            assert!((a.loop_gain_bound - b.loop_gain_bound).abs() < 1e-9);
            // Whether the fast path served the sample: recompute it alone.
            let mut c = Output::default();
            let pl = sv.planar.as_ref().unwrap();
            if pl.solve(&st, &sv.options(), &mut c).is_some() {
                fast_hits += 1;
                // The dispatcher adds the pose column; everything else is the fast path's.
                c.pose = a.pose;
                assert_eq!(c, a);
            }
        }
        fast_hits
    }

    #[test]
    fn fast_path_equals_the_general_path() {
        let robot = preset("zhang2018-regular").unwrap();
        assert!(compare(&robot, Coupling::Coupled) > 290);
        assert!(compare(&robot, Coupling::OnePass) > 290);
        // Platform COM off the centre (also out of plane), full inertia tensors, other masses.
        let mut r = robot.clone();
        r.platform.com = V3::new(0.02, -0.03, 0.01);
        r.platform.inertia = M3::new(
            0.02, 0.003, -0.002, 0.003, 0.015, 0.004, -0.002, 0.004, 0.03,
        );
        r.base.inertia = M3::new(0.05, 0.01, 0.0, 0.01, 0.06, -0.01, 0.0, -0.01, 0.02);
        r.rod.inertia[(1, 1)] = 0.03;
        r.base.com_offset = 0.1;
        r.rod.com_offset = 0.2;
        r.gravity = V3::new(0.5, 0.3, -9.7);
        assert!(compare(&r, Coupling::Coupled) > 250);
    }

    #[test]
    fn stroke_limits_are_the_general_paths() {
        // A stroke that cuts the spread of states: the fast path refuses exactly the samples the
        // general path reports as stroke violations, and serves the others.
        let mut robot = preset("zhang2018-regular").unwrap();
        // Upper limit: the median over the samples of the longest leg's q.
        let mut qmax: Vec<f64> = states(300)
            .iter()
            .map(|st| {
                let k = super::super::kin::lean_kinematics(&robot, st);
                k.legs.iter().map(|l| l.q).fold(f64::MIN, f64::max)
            })
            .collect();
        qmax.sort_by(f64::total_cmp);
        robot.geometry.stroke = Some([-1.0, qmax[150]]);
        let sv = Solver::new(&robot);
        let pl = sv.planar.as_ref().unwrap();
        let (mut a, mut b) = (Output::default(), Output::default());
        let (mut refused, mut served) = (0, 0);
        for st in states(300) {
            let general = sv.solve_general(&st, &mut b);
            let fast = pl.solve(&st, &sv.options(), &mut a).is_some();
            if matches!(general, Err(super::super::RtError::Reach(_))) {
                assert!(!fast);
                refused += 1;
            } else if fast {
                served += 1;
            }
        }
        assert!(refused > 50 && served > 50, "{refused} {served}");
    }

    #[test]
    fn fast_path_hands_hard_samples_over() {
        // Near-singular robot: t = 0 jams, t = 0.5 s has loop gain ≈ 1.7; the general path
        // decides both (the comparison above checks what the fast path accepts).
        let robot = preset("zhang2018-near-singular").unwrap();
        let pl = Solver::new(&robot).planar.unwrap();
        let st = |t: f64| {
            let spec = robot.trajectory.as_ref().unwrap();
            let mut sp = spec.clone();
            sp.samples = 11;
            crate::trajectory::samples(&sp)[(t * 10.0) as usize].state
        };
        let mut out = Output::default();
        assert!(pl.solve(&st(0.0), &Options::default(), &mut out).is_none());
        assert!(pl.solve(&st(0.5), &Options::default(), &mut out).is_none());
        assert_eq!(out, Output::default());
        // Legs planar only to the config tolerance: no fast path.
        let mut r = preset("zhang2018-regular").unwrap();
        r.geometry.platform_joints[2].y += 1e-9;
        assert!(Solver::new(&r).planar.is_none());
        // The paper's robot is singular at every sample: handed over.
        let sing = preset("zhang2018").unwrap();
        let ps = Solver::new(&sing).planar.unwrap();
        let rest = State::at_rest(crate::Pose::new(0.0, 0.505, 1.0));
        assert!(ps.solve(&rest, &Options::default(), &mut out).is_none());
    }

    #[test]
    fn fast_path_serves_the_whole_bench_trajectory() {
        // `rps3 bench` times this trajectory: every sample must be a fast-path sample.
        let served = |name: &str| {
            let robot = preset(name).unwrap();
            let sv = Solver::new(&robot);
            let pl = sv.planar.as_ref().unwrap();
            let samples = crate::trajectory::samples(robot.trajectory.as_ref().unwrap());
            let mut out = Output::default();
            let hits = samples
                .iter()
                .filter(|s| pl.solve(&s.state, &sv.options(), &mut out).is_some())
                .count();
            eprintln!(
                "{name}: fast path served {hits} of {} samples",
                samples.len()
            );
            (hits, samples.len())
        };
        let (hits, n) = served("zhang2018-regular");
        assert_eq!(hits, n);
        // The near-singular robot's samples need the exact spectral radius (bound ≥ 1) or the
        // continuation: all handed over.
        let (hits, n) = served("zhang2018-near-singular");
        assert!(hits < n);
    }

    #[test]
    fn planar_law_equals_the_general_law() {
        let robot = preset("zhang2018-regular").unwrap();
        let pl = Solver::new(&robot).planar.unwrap();
        for st in states(50) {
            let mut smp = Sample::default();
            pl.sample(&st, &mut smp).unwrap();
            let law = Law::new(&pl, &smp);
            let v = JointVelocities {
                revolute: smp.w_leg,
                prismatic: smp.qd,
                spherical: std::array::from_fn(|n| V3::new(0.0, smp.w_p - smp.w_leg[n], 0.0)),
            };
            let g = FrictionLaw::from_velocities(&robot.friction, v);
            let close = |a: f64, b: f64| assert!((a - b).abs() <= 1e-15 * b.abs(), "{a} {b}");
            for n in 0..3 {
                close(law.v_r[n], g.viscous.revolute[n]);
                close(law.k_r[n], g.per_normal.revolute[n]);
                close(law.v_p[n], g.viscous.prismatic[n]);
                close(law.k_p[n], g.per_normal.prismatic[n]);
                let (vs, ks) = (g.viscous.spherical[n], g.per_normal.spherical[n]);
                assert!(vs.x == 0.0 && vs.z == 0.0 && ks.x == 0.0 && ks.z == 0.0);
                close(law.v_s[n], vs.y);
                close(law.k_s[n], ks.y);
            }
        }
    }

    /// The gated solve (`Solver::solve_planar_if`, the inverse drive's path): its speeds are
    /// the lean kinematics' (revolute ω_base·ŷ, prismatic q̇, ball (ω_p − ω_base)·ŷ) to 1e-12;
    /// accepted, its τ and normals are `Solver::solve`'s bit for bit; refused, `out` is
    /// untouched; a non-finite state or a sample the planar path refuses is None.
    #[test]
    fn gated_solve_reads_the_lean_kinematics_speeds() {
        let robot = preset("zhang2018-regular").unwrap();
        let sv = Solver::new(&robot);
        let y = crate::kinematics::axis();
        let (mut a, mut b) = (Output::default(), Output::default());
        for st in states(50) {
            let kin = crate::realtime::kin::lean_kinematics(&robot, &st);
            let mut seen = None;
            let served = sv.solve_planar_if(&st, &mut a, |sp| {
                seen = Some(*sp);
                true
            });
            if served.is_none() {
                continue;
            }
            assert_eq!(served, Some(true));
            let sp = seen.unwrap();
            for n in 0..3 {
                let l = &kin.legs[n];
                let close = |x: f64, w: f64| assert!((x - w).abs() <= 1e-12 * w.abs().max(1.0));
                close(sp.revolute[n], l.base.omega.dot(&y));
                close(sp.prismatic[n], l.qd);
                let rel = kin.platform.omega - l.base.omega;
                close(sp.spherical[n], rel.dot(&y));
                assert!((rel - y * rel.dot(&y)).norm() <= 1e-12);
            }
            sv.solve(&st, &mut b).unwrap();
            assert_eq!(a.tau, b.tau);
            assert_eq!(a.normals, b.normals);
            let mut c = Output::default();
            assert_eq!(sv.solve_planar_if(&st, &mut c, |_| false), Some(false));
            assert_eq!(c.tau, Output::default().tau);
        }
        let mut bad = states(1)[0];
        bad.vel.x = f64::NAN;
        assert_eq!(sv.solve_planar_if(&bad, &mut a, |_| true), None);
        let general = Solver::new(&preset("tsai-3rps").unwrap());
        assert_eq!(
            general.solve_planar_if(&states(1)[0], &mut a, |_| true),
            None
        );
    }
}
