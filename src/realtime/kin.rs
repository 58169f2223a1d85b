//! Lean inverse kinematics for the real-time path: `(robot, X, Ẋ, Ẍ) => what the structured
//! solve needs` — the same formulas as [`crate::kinematics::inverse`] (paper eqs 4–7, docs/model.md §3),
//! without the Jacobian, the COM velocities and the leg angles' atan2: the leg rotation
//! R_y(π/2 − φ_n) is built from d_n directly (cos φ = d_x/h, sin φ = d_z/h, h = |d_xz|), so a
//! sample costs one sin_cos and three square roots.

use crate::kinematics::pose::{angular_motion_with, euler_rate_matrix, rotation};
use crate::kinematics::{axis, platform_rotation, FullState, State};
use crate::model::Robot;
use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;

/// Motion of one body: COM position and acceleration (m, m/s²), rotation body → fixed,
/// angular velocity and acceleration (rad/s, rad/s²), fixed frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Body {
    /// COM position, m.
    pub pos: V3,
    /// COM acceleration, m/s².
    pub acc: V3,
    /// Rotation body → fixed.
    pub rot: Matrix3<f64>,
    /// Angular velocity, rad/s.
    pub omega: V3,
    /// Angular acceleration, rad/s².
    pub alpha: V3,
}

/// One leg.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Leg {
    /// Ball centre S_n, m.
    pub s: V3,
    /// d_n = S_n − R_n, m.
    pub d: V3,
    /// ρ_n = |d_n|, m.
    pub rho: f64,
    /// u_n = d_n/ρ_n.
    pub u: V3,
    /// q_n = ρ_n − L_n, m.
    pub q: f64,
    /// q̇_n, m/s.
    pub qd: f64,
    /// (ω_n, α_n) = the leg's angular velocity (rad/s) and acceleration (rad/s²) about its
    /// revolute axis a_n when the leg is known to rotate about a_n only (the general path,
    /// docs/model.md §10: ω_leg = ω_n a_n); `None` when ω_leg = u × Ṡ/ρ is kept as a vector.
    pub axis_rate: Option<[f64; 2]>,
    /// Base cylinder (COM R_n + p u_n).
    pub base: Body,
    /// Rod (COM S_n − m u_n).
    pub rod: Body,
}

/// The robot at one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Lean {
    /// O2, m.
    pub o2: V3,
    /// Platform (COM O2 + R_p c).
    pub platform: Body,
    /// Legs.
    pub legs: [Leg; 3],
}

/// Point on a rotating body: r => (ω × r, α × r + ω × (ω × r)) velocity and acceleration parts.
#[inline]
fn rigid(omega: &V3, alpha: &V3, r: &V3) -> (V3, V3) {
    let wr = omega.cross(r);
    (wr, alpha.cross(r) + omega.cross(&wr))
}

/// `(robot, X, Ẋ, Ẍ) => lean kinematics`. S = O2 + R_p s, Ṡ = v_O2 + ω_p × r, S̈ likewise;
/// q̇ = u·Ṡ, q̈ = u·S̈ + (|Ṡ|² − q̇²)/ρ; ω_leg = u × Ṡ/ρ, α_leg = (u × S̈ − 2 q̇ ω_leg)/ρ;
/// base COM acceleration α × p u + ω × (ω × p u); rod COM (ρ − m) u: rigid part + q̈ u + 2 q̇ ω × u.
pub fn lean_kinematics(robot: &Robot, state: &State) -> Lean {
    let mut k = Lean::default();
    lean_kinematics_into(robot, state, &mut k);
    k
}

/// As [`lean_kinematics`], written in place into `k` (no large moves on the hot path).
pub fn lean_kinematics_into(robot: &Robot, state: &State, k: &mut Lean) {
    let g = &robot.geometry;
    let (x, xd, xdd) = (state.pos, state.vel, state.acc);
    let y = axis();
    let rot = platform_rotation(x[2]);
    let platform = PlatformMotion {
        o2: V3::new(x[0], g.platform_y(), x[1]),
        rot,
        joints: g.platform_joints.map(|s| rot * s),
        vel: V3::new(xd[0], 0.0, xd[1]),
        acc: V3::new(xdd[0], 0.0, xdd[1]),
        omega: -xd[2] * y,
        alpha: -xdd[2] * y,
    };
    // The leg rotation R_y(π/2 − φ_n) from d_n: cos φ = d_x/h, sin φ = d_z/h, h = |d_xz|.
    fill(
        robot,
        &platform,
        k,
        LegFrame::Vector(|d: &V3| {
            let h = (d.x * d.x + d.z * d.z).sqrt();
            let (c, sn) = (d.x / h, d.z / h);
            Matrix3::new(sn, 0.0, c, 0.0, 1.0, 0.0, -c, 0.0, sn)
        }),
    );
}

/// `(robot, full state p, ṗ, p̈) => lean kinematics` for any revolute axes (docs/model.md §10):
/// O2 = (x, y, z), R = R_z(yaw) R_y(pitch) R_x(roll), (ω, α) from the ZYX rates; then per leg the
/// formulas of [`lean_kinematics`] with the leg frame x = b_n = a_n × u_n, y = a_n, z = u_n and
/// the leg's rotation about a_n only (u_n ⟂ a_n by the leg-plane constraint): ω_leg = ω_n a_n with
/// ω_n = b_n·Ṡ/ρ, α_leg = α_n a_n with α_n = (b_n·S̈ − 2 q̇ ω_n)/ρ, so a point r u_n on the leg
/// accelerates by r (α_n b_n − ω_n² u_n). Written in place into `k`; no heap.
pub fn lean_general_into(robot: &Robot, full: &FullState, k: &mut Lean) {
    let p = &full.pos;
    lean_general_with(
        robot,
        full,
        &rotation(p[3], p[4], p[5]),
        &euler_rate_matrix(p[4], p[5]),
        k,
    );
}

/// [`lean_general_into`] with the platform rotation R and the ZYX rate matrix E at the pose
/// already formed (the general real-time path has them from its parasitic solve).
#[inline]
pub fn lean_general_with(
    robot: &Robot,
    full: &FullState,
    rot: &Matrix3<f64>,
    e: &Matrix3<f64>,
    k: &mut Lean,
) {
    let (vel, acc) = full.linear();
    let (v, a) = (&full.vel, &full.acc);
    let (omega, alpha) =
        angular_motion_with(e, &V3::new(v[3], v[4], v[5]), &V3::new(a[3], a[4], a[5]));
    let platform = PlatformMotion {
        o2: V3::new(full.pos[0], full.pos[1], full.pos[2]),
        rot: *rot,
        joints: robot.geometry.platform_joints.map(|s| rot * s),
        vel,
        acc,
        omega,
        alpha,
    };
    lean_general_motion(robot, &platform, k);
}

/// [`lean_general_with`] from the platform's motion already formed (the general real-time
/// path has R, R s_n, ω and α from its parasitic solve).
#[inline]
pub(super) fn lean_general_motion(robot: &Robot, platform: &PlatformMotion, k: &mut Lean) {
    fill(
        robot,
        platform,
        k,
        LegFrame::<fn(&V3) -> Matrix3<f64>>::Axes,
    );
}

/// How [`fill`] forms a leg's rotation and angular motion.
enum LegFrame<F: Fn(&V3) -> Matrix3<f64>> {
    /// ω_leg = u × Ṡ/ρ and α_leg = (u × S̈ − 2 q̇ ω)/ρ as vectors, the rotation from d_n.
    Vector(F),
    /// Rotation about the revolute axes a_n only (docs/model.md §10, [`lean_general_with`]).
    Axes,
}

/// The platform's motion: O2 (m), rotation platform → fixed, the joints r_n = R s_n relative to
/// O2 (m), v_O2 (m/s), a_O2 (m/s²), ω (rad/s), α (rad/s²), fixed frame.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PlatformMotion {
    pub(super) o2: V3,
    pub(super) rot: Matrix3<f64>,
    pub(super) joints: [V3; 3],
    pub(super) vel: V3,
    pub(super) acc: V3,
    pub(super) omega: V3,
    pub(super) alpha: V3,
}

/// `(robot, platform motion) => the platform body`: COM O2 + R c (m), its acceleration
/// a_O2 + α × R c + ω × (ω × R c) (m/s²), R, ω, α.
#[inline(always)]
pub(super) fn platform_body(robot: &Robot, pm: &PlatformMotion) -> Body {
    let rc = pm.rot * robot.platform.com;
    let (_, pa) = rigid(&pm.omega, &pm.alpha, &rc);
    Body {
        pos: pm.o2 + rc,
        acc: pm.acc + pa,
        rot: pm.rot,
        omega: pm.omega,
        alpha: pm.alpha,
    }
}

/// A point S = O2 + r on the platform and its leg from R_n (docs/model.md §3):
/// `(platform motion, r = R s_n, R_n) => (S, Ṡ, S̈, d = S − R_n, ρ = |d|, u = d/ρ, q̇ = u·Ṡ,
/// q̈ = u·S̈ + (|Ṡ|² − q̇²)/ρ)` (m, m/s, m/s²), fixed frame; both leg frames start from it.
#[inline(always)]
fn leg_point(pm: &PlatformMotion, r: &V3, rn: &V3) -> (V3, V3, V3, V3, f64, V3, f64, f64) {
    let s = pm.o2 + r;
    let (rv, ra) = rigid(&pm.omega, &pm.alpha, r);
    let s_vel = pm.vel + rv;
    let s_acc = pm.acc + ra;
    let d = s - rn;
    let rho = d.norm();
    let u = d / rho;
    let qd = u.dot(&s_vel);
    let qdd = u.dot(&s_acc) + (s_vel.norm_squared() - qd * qd) / rho;
    (s, s_vel, s_acc, d, rho, u, qd, qdd)
}

/// One leg turning about its revolute axis a_n only (docs/model.md §10; u_n ⟂ a_n by the
/// leg-plane constraint), in the leg frame b_n = a_n × u_n, a_n, u_n: what the elimination
/// needs, without the leg's rotation matrix or angular vectors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct AxisLeg {
    /// Ball centre S_n, m.
    pub(super) s: V3,
    /// d_n = S_n − R_n, m; ρ_n = |d_n|, m; u_n = d_n/ρ_n; b_n = a_n × u_n.
    pub(super) d: V3,
    pub(super) rho: f64,
    pub(super) u: V3,
    pub(super) b: V3,
    /// q̇_n, m/s.
    pub(super) qd: f64,
    /// ω_n = b_n·Ṡ/ρ (rad/s) and α_n = (b_n·S̈ − 2 q̇ ω_n)/ρ (rad/s²): ω_leg = ω_n a_n,
    /// α_leg = α_n a_n.
    pub(super) w: f64,
    pub(super) al: f64,
    /// COM accelerations of the base (COM R_n + p u_n) and the rod (COM S_n − m u_n), m/s².
    pub(super) base_acc: V3,
    pub(super) rod_acc: V3,
}

/// `(robot, platform motion, leg n) => AxisLeg` ([`lean_general_with`]'s per-leg formulas): a
/// point r u_n on the leg accelerates by r (α_n b_n − ω_n² u_n); the rod COM at (ρ − m) u_n
/// adds q̈ u_n and the Coriolis term 2 q̇ ω_leg × u_n = 2 q̇ ω_n b_n.
#[inline(always)]
pub(super) fn axis_leg(robot: &Robot, pm: &PlatformMotion, n: usize) -> AxisLeg {
    let g = &robot.geometry;
    let (p, m) = (robot.base.com_offset, robot.rod.com_offset);
    let a = g.revolute_axes[n];
    let (s, s_vel, s_acc, d, rho, u, qd, qdd) = leg_point(pm, &pm.joints[n], &g.base_joints[n]);
    let b = a.cross(&u);
    let w = b.dot(&s_vel) / rho;
    let al = (b.dot(&s_acc) - 2.0 * qd * w) / rho;
    let unit = al * b - (w * w) * u;
    AxisLeg {
        s,
        d,
        rho,
        u,
        b,
        qd,
        w,
        al,
        base_acc: p * unit,
        rod_acc: (rho - m) * unit + (2.0 * qd * w) * b + qdd * u,
    }
}

/// `(robot, platform motion, leg frame) => k`: the platform body (COM O2 + R c) and per leg
/// S = O2 + R s, Ṡ, S̈, ρ, u, q̇, q̈, ω_leg, α_leg and the base and rod COM motions (the formulas
/// of [`lean_kinematics`]; about the axes as in [`lean_general_with`], by [`axis_leg`]), both
/// lean paths' common part.
#[inline(always)]
fn fill<F: Fn(&V3) -> Matrix3<f64>>(
    robot: &Robot,
    pm: &PlatformMotion,
    k: &mut Lean,
    frame: LegFrame<F>,
) {
    let g = &robot.geometry;
    k.o2 = pm.o2;
    k.platform = platform_body(robot, pm);
    let (p, m) = (robot.base.com_offset, robot.rod.com_offset);
    for (n, leg) in k.legs.iter_mut().enumerate() {
        // (S, d, ρ, u, q̇, rotation, ω_leg, α_leg, base COM acceleration, rod COM
        // acceleration, axis rates).
        let (s, d, rho, u, qd, rot, w_l, al_l, ba, rod_acc, axis_rate) = match &frame {
            LegFrame::Vector(leg_rot) => {
                let (s, s_vel, s_acc, d, rho, u, qd, qdd) =
                    leg_point(pm, &pm.joints[n], &g.base_joints[n]);
                let w_l = u.cross(&s_vel) / rho;
                let al_l = (u.cross(&s_acc) - 2.0 * qd * w_l) / rho;
                let (_, ba) = rigid(&w_l, &al_l, &(p * u));
                let (_, ra0) = rigid(&w_l, &al_l, &((rho - m) * u));
                let rod_acc = ra0 + 2.0 * qd * w_l.cross(&u) + qdd * u;
                (s, d, rho, u, qd, leg_rot(&d), w_l, al_l, ba, rod_acc, None)
            }
            LegFrame::Axes => {
                let a = g.revolute_axes[n];
                let l = axis_leg(robot, pm, n);
                let rot = Matrix3::from_columns(&[l.b, a, l.u]);
                let (w, al) = (l.w, l.al);
                let (s, d, rho, u, qd) = (l.s, l.d, l.rho, l.u, l.qd);
                (
                    s,
                    d,
                    rho,
                    u,
                    qd,
                    rot,
                    w * a,
                    al * a,
                    l.base_acc,
                    l.rod_acc,
                    Some([w, al]),
                )
            }
        };
        leg.s = s;
        leg.d = d;
        leg.rho = rho;
        leg.u = u;
        leg.q = rho - g.zero_lengths[n];
        leg.qd = qd;
        leg.axis_rate = axis_rate;
        leg.base.pos = g.base_joints[n] + p * u;
        leg.base.acc = ba;
        leg.base.rot = rot;
        leg.base.omega = w_l;
        leg.base.alpha = al_l;
        leg.rod.pos = s - m * u;
        leg.rod.acc = rod_acc;
        leg.rod.rot = rot;
        leg.rod.omega = w_l;
        leg.rod.alpha = al_l;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{inverse_kinematics, BodyMotion};
    use crate::model::presets::preset;

    fn close(a: &Body, b: &BodyMotion) {
        let e = (a.pos - b.pos).amax()
            + (a.acc - b.acc).amax()
            + (a.rot - b.rot).amax()
            + (a.omega - b.omega).amax()
            + (a.alpha - b.alpha).amax();
        assert!(e < 1e-13, "{e:e}");
    }

    #[test]
    fn matches_the_reference_kinematics() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.platform.com = V3::new(0.01, -0.02, 0.03);
        for i in 0..20 {
            let t = i as f64 * 0.37;
            let st = State {
                pos: V3::new(
                    0.02 * t.sin(),
                    0.5 + 0.03 * t.cos(),
                    1.1 + 0.2 * (2.0 * t).sin(),
                ),
                vel: V3::new(0.1 * t.cos(), -0.2 * t.sin(), 0.5 * (2.0 * t).cos()),
                acc: V3::new(-t.sin(), -2.0 * t.cos(), -4.0 * (2.0 * t).sin()),
            };
            let a = lean_kinematics(&robot, &st);
            let b = inverse_kinematics(&robot, &st);
            assert!((a.o2 - b.o2).amax() < 1e-15);
            close(&a.platform, &b.platform);
            for n in 0..3 {
                let (la, lb) = (&a.legs[n], &b.legs[n]);
                assert!((la.s - lb.s).amax() < 1e-15 && (la.u - lb.u).amax() < 1e-15);
                assert!((la.rho - lb.rho).abs() < 1e-15 && (la.q - lb.q).abs() < 1e-15);
                assert!((la.qd - lb.qd).abs() < 1e-14);
                close(&la.base, &lb.base);
                close(&la.rod, &lb.rod);
            }
        }
    }
}
