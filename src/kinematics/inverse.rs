//! Inverse kinematics and body motion: (X, Ẋ, Ẍ) => legs, Jacobian, every body's motion.
//!
//! Paper eqs (4)–(7) (closed form), generalised to geometry given as data:
//! S_n = O2 + R_p s_n, d_n = S_n − R_n, ρ_n = |d_n|, u_n = d_n/ρ_n, q_n = ρ_n − L_n.
//! J_q row n = u_nᵀ ∂S_n/∂X; q̈ = J_q Ẍ + J̇_q Ẋ.

use super::parasitic::{Parasitic, ParasiticError};
use super::pose::{euler_rate_matrix, FullPose, TaskCoordinates};
use super::{axis, platform_rotation, rot_y, BodyMotion, Pose, State};
use crate::model::{Geometry, Robot};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Kinematics of one leg at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegKinematics {
    /// Ball centre S_n in the fixed frame, m.
    pub s: Vector3<f64>,
    /// S_n relative to O2 in fixed-frame components, r_n = R_p s_n, m.
    pub r: Vector3<f64>,
    /// ∂S_n/∂X (columns x, z, θ), m/m, m/m, m/rad.
    pub js: Matrix3<f64>,
    /// Ball-centre velocity Ṡ_n, m/s.
    pub s_vel: Vector3<f64>,
    /// Ball-centre acceleration S̈_n, m/s².
    pub s_acc: Vector3<f64>,
    /// Leg vector d_n = S_n − R_n, m.
    pub d: Vector3<f64>,
    /// Leg length ρ_n, m.
    pub rho: f64,
    /// Unit leg direction u_n = (cos φ_n, 0, sin φ_n).
    pub u: Vector3<f64>,
    /// Leg angle φ_n from the fixed x axis, rad.
    pub phi: f64,
    /// Drive input q_n = ρ_n − L_n and its rates, m, m/s, m/s².
    pub q: f64,
    /// q̇_n = ρ̇_n, m/s.
    pub qd: f64,
    /// q̈_n = ρ̈_n, m/s².
    pub qdd: f64,
    /// φ̇_n, rad/s (ω_leg = −φ̇_n ŷ).
    pub phid: f64,
    /// φ̈_n, rad/s².
    pub phidd: f64,
    /// Base cylinder motion (COM at R_n + p u_n).
    pub base: BodyMotion,
    /// Rod motion (COM at S_n − m u_n).
    pub rod: BodyMotion,
}

/// Kinematics of the whole robot at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// The state this was computed at.
    pub state: State,
    /// O2 in the fixed frame, m.
    pub o2: Vector3<f64>,
    /// Platform motion (COM, rotation R_y(π/2 − θ), ω = −θ̇ ŷ).
    pub platform: BodyMotion,
    /// Per-leg kinematics.
    pub legs: [LegKinematics; 3],
    /// J_q = ∂q/∂X (rows legs, columns x, z, θ).
    pub jq: Matrix3<f64>,
    /// J̇_q Ẋ, m/s².
    pub jqd_xd: Vector3<f64>,
    /// The revolute axes a_n (unit, fixed frame; the robot's `geometry.revolute_axes`): the
    /// leg frames' y axes and the axes of the revolute friction torques and reactions.
    pub axes: [Vector3<f64>; 3],
}

impl Kinematics {
    /// The platform's full state in the fixed frame (docs/model.md §10): (pose with the ZYX
    /// angles of the platform rotation, v_O2, ω, a_O2, α), m, rad, m/s, rad/s, m/s², rad/s²,
    /// with v_O2 = v_C − ω × (C − O2), a_O2 = a_C − α × (C − O2) − ω × (ω × (C − O2)).
    pub fn platform_state(
        &self,
    ) -> (
        FullPose,
        Vector3<f64>,
        Vector3<f64>,
        Vector3<f64>,
        Vector3<f64>,
    ) {
        let p = &self.platform;
        let rc = p.pos - self.o2;
        let w_rc = p.omega.cross(&rc);
        let v = p.vel - w_rc;
        let a = p.acc - p.alpha.cross(&rc) - p.omega.cross(&w_rc);
        (
            FullPose::from_rotation(self.o2, &p.rot),
            v,
            p.omega,
            a,
            p.alpha,
        )
    }
}

/// X => ρ_n (m) for the three legs, paper eq. (7) before subtracting L_n.
pub fn leg_lengths(robot: &Robot, pose: Pose) -> [f64; 3] {
    let g = &robot.geometry;
    let o2 = Vector3::new(pose.x, g.platform_y(), pose.z);
    let rp = platform_rotation(pose.theta);
    std::array::from_fn(|n| (o2 + rp * g.platform_joints[n] - g.base_joints[n]).norm())
}

/// Rigid-body motion of a point fixed on a body: v = v_o + ω × r, a = a_o + α × r + ω × (ω × r).
fn point_motion(
    v_o: &Vector3<f64>,
    a_o: &Vector3<f64>,
    omega: &Vector3<f64>,
    alpha: &Vector3<f64>,
    r: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let w_r = omega.cross(r);
    (v_o + w_r, a_o + alpha.cross(r) + omega.cross(&w_r))
}

/// (O2, R_p, [v_O2, a_O2, ω, α]) => the platform's COM motion: c = O2 + R_p c_b,
/// v = v_O2 + ω × r, a = a_O2 + α × r + ω × (ω × r) with r = R_p c_b (m, m/s, m/s², rad/s, rad/s²).
fn platform_motion(
    robot: &Robot,
    o2: &Vector3<f64>,
    rp: &Matrix3<f64>,
    [v_o2, a_o2, w_p, al_p]: [Vector3<f64>; 4],
) -> BodyMotion {
    let rc = rp * robot.platform.com;
    let (vel, acc) = point_motion(&v_o2, &a_o2, &w_p, &al_p, &rc);
    BodyMotion {
        pos: o2 + rc,
        vel,
        acc,
        rot: *rp,
        omega: w_p,
        alpha: al_p,
    }
}

/// (X, Ẋ, Ẍ) => every leg's ρ, u, φ and rates, J_q, J̇_qẊ and every body's motion.
///
/// Does not check reachability: the shared type-I check (ρ_n, stroke) is
/// [`super::check_leg`] and its halves.
pub fn inverse_kinematics(robot: &Robot, state: &State) -> Kinematics {
    let g = &robot.geometry;
    let (x, xd, xdd) = (state.pos, state.vel, state.acc);
    let y = axis();
    let o2 = Vector3::new(x[0], g.platform_y(), x[1]);
    let rp = platform_rotation(x[2]);
    let v_o2 = Vector3::new(xd[0], 0.0, xd[1]);
    let a_o2 = Vector3::new(xdd[0], 0.0, xdd[1]);
    let w_p = -xd[2] * y;
    let al_p = -xdd[2] * y;
    let platform = platform_motion(robot, &o2, &rp, [v_o2, a_o2, w_p, al_p]);
    let mut jq = Matrix3::zeros();
    let mut jqd_xd = Vector3::zeros();
    // Three direct calls rather than `array::from_fn`: each leg is written into the array
    // without the ≈ 650-byte moves through from_fn's wrappers.
    let mut leg_at = |n: usize| {
        let r = rp * g.platform_joints[n];
        let s = o2 + r;
        let mut js = Matrix3::zeros();
        js[(0, 0)] = 1.0;
        js[(2, 1)] = 1.0;
        js.set_column(2, &(-y.cross(&r)));
        let (s_vel, s_acc) = point_motion(&v_o2, &a_o2, &w_p, &al_p, &r);
        let (leg, transverse) = leg_kinematics(robot, n, &y, [r, s, s_vel, s_acc], js, |d, _| {
            let phi = d.z.atan2(d.x);
            (phi, rot_y(std::f64::consts::FRAC_PI_2 - phi))
        });
        jq.set_row(n, &(leg.u.transpose() * js));
        // J̇_q Ẋ = q̈ − J_q Ẍ: the velocity-product part of u·S̈ plus the transverse term.
        jqd_xd[n] = leg.u.dot(&w_p.cross(&w_p.cross(&r))) + transverse;
        leg
    };
    let legs = [leg_at(0), leg_at(1), leg_at(2)];
    Kinematics {
        state: *state,
        o2,
        platform,
        legs,
        jq,
        jqd_xd,
        axes: g.revolute_axes,
    }
}

/// Full pose => ρ_n (m) for the three legs: ρ_n = |O2 + R s_n − R_n| with
/// R = R_z(yaw)·R_y(pitch)·R_x(roll), for any revolute axes (docs/model.md §10). The pose need
/// not satisfy the leg-plane constraints; [`super::parasitic::constraints`] measures them.
pub fn leg_lengths_of_pose(g: &Geometry, pose: &FullPose) -> [f64; 3] {
    let rot = pose.rotation();
    std::array::from_fn(|n| (pose.position + rot * g.platform_joints[n] - g.base_joints[n]).norm())
}

/// Full pose => drive inputs q_n = ρ_n − L_n (m): the inverse kinematics of a full pose.
pub fn drive_inputs_of_pose(g: &Geometry, pose: &FullPose) -> [f64; 3] {
    let rho = leg_lengths_of_pose(g, pose);
    std::array::from_fn(|n| rho[n] - g.zero_lengths[n])
}

/// In-plane reference directions (e1, e2) of leg n's plane (normal a): e1 = a × ẑ normalised
/// (a × x̂ if a ∥ ẑ), e2 = e1 × a. For a = ŷ: e1 = x̂, e2 = ẑ, so φ = atan2(u·e2, u·e1) is the
/// paper's leg angle, increasing for a rotation about −a.
pub fn leg_plane_basis(a: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let mut e1 = a.cross(&Vector3::z());
    if e1.norm() < 1e-6 {
        e1 = a.cross(&Vector3::x());
    }
    let e1 = e1.normalize();
    (e1, e1.cross(a))
}

/// (task X, Ẋ, Ẍ; guess of the parasitic coordinates) => every leg's ρ, u, φ and rates, J_q,
/// J̇_qẊ and every body's motion, for any revolute axes (docs/model.md §10), and the solved full
/// pose ([`super::parasitic::solve`]).
///
/// Equations: S_n = O2 + R s_n, Ṡ = v + ω × r, S̈ = a + α × r + ω × (ω × r) with (ω, α) from
/// the ZYX rates; q̇ = u·Ṡ, q̈ = u·S̈ + (|Ṡ|² − q̇²)/ρ; J_q = [u_nᵀ ∂S_n/∂p]·∂p/∂X and
/// J̇_qẊ = q̈ − J_q Ẍ; leg ω = u × Ṡ/ρ (along a_n), α = (u × S̈ − 2 q̇ ω)/ρ; leg frame
/// x = a_n × u_n, y = a_n, z = u_n; φ̇_n = −ω·a_n.
pub fn inverse_kinematics_general(
    robot: &Robot,
    task: TaskCoordinates,
    state: &State,
    guess: [f64; 3],
) -> Result<(Kinematics, Parasitic), ParasiticError> {
    let g = &robot.geometry;
    let sol = super::parasitic::solve(g, task, state, guess)?;
    let full = sol.full;
    let pose = full.pose();
    let rp = pose.rotation();
    let o2 = pose.position;
    let (v_o2, a_o2) = full.linear();
    let (w_p, al_p) = full.angular();
    let e = euler_rate_matrix(pose.pitch, pose.yaw);
    let platform = platform_motion(robot, &o2, &rp, [v_o2, a_o2, w_p, al_p]);
    let mut jq = Matrix3::zeros();
    let mut jqd_xd = Vector3::zeros();
    let legs = std::array::from_fn(|n| {
        let an = g.revolute_axes[n];
        let r = rp * g.platform_joints[n];
        let s = o2 + r;
        // ∂S/∂p (3 × 6) = [I, e_k × r], then ∂S/∂X = ∂S/∂p · ∂p/∂X.
        let mut ds_dp = SMatrix::<f64, 3, 6>::zeros();
        for k in 0..3 {
            ds_dp[(k, k)] = 1.0;
            ds_dp.set_column(3 + k, &e.column(k).cross(&r));
        }
        let js: Matrix3<f64> = ds_dp * sol.dp_dx;
        let (s_vel, s_acc) = point_motion(&v_o2, &a_o2, &w_p, &al_p, &r);
        let (leg, _) = leg_kinematics(robot, n, &an, [r, s, s_vel, s_acc], js, |_, u| {
            let (e1, e2) = leg_plane_basis(&an);
            let phi = u.dot(&e2).atan2(u.dot(&e1));
            (phi, Matrix3::from_columns(&[an.cross(u), an, *u]))
        });
        let row = leg.u.transpose() * js;
        jq.set_row(n, &row);
        jqd_xd[n] = leg.qdd - row.dot(&state.acc.transpose());
        leg
    });
    Ok((
        Kinematics {
            state: *state,
            o2,
            platform,
            legs,
            jq,
            jqd_xd,
            axes: g.revolute_axes,
        },
        sol,
    ))
}

/// `(leg n, its revolute axis a_n, [r_n, S_n, Ṡ_n, S̈_n], ∂S_n/∂X; the leg angle and body
/// rotation from (d_n, u_n)) => (the leg's kinematics, the transverse term (|Ṡ|² − q̇²)/ρ in
/// m/s²)`, shared by the parallel-axis and the general inverse kinematics (docs/model.md §5, §10).
///
/// d = S − R_n, ρ = |d|, u = d/ρ, q̇ = u·Ṡ, q̈ = u·S̈ + (|Ṡ|² − q̇²)/ρ; the leg's ω = u × Ṡ/ρ and
/// α = (u × S̈ − 2 q̇ ω)/ρ (both along a_n), φ̇ = −ω·a_n. Base COM: R + p u (R fixed). Rod COM:
/// S − m u, sliding along u while rotating with the base: c = R + (ρ − m) u =>
/// v = ρ̇ u + ω × (ρ − m) u, a = ρ̈ u + 2 ρ̇ ω × u + α × (ρ−m)u + ω × (ω × (ρ−m)u).
fn leg_kinematics(
    robot: &Robot,
    n: usize,
    an: &Vector3<f64>,
    [r, s, s_vel, s_acc]: [Vector3<f64>; 4],
    js: Matrix3<f64>,
    frame: impl FnOnce(&Vector3<f64>, &Vector3<f64>) -> (f64, Matrix3<f64>),
) -> (LegKinematics, f64) {
    let g = &robot.geometry;
    let rn = g.base_joints[n];
    let d = s - rn;
    let rho = d.norm();
    let u = d / rho;
    let (phi, rot) = frame(&d, &u);
    let qd = u.dot(&s_vel);
    let transverse = (s_vel.norm_squared() - qd * qd) / rho;
    let qdd = u.dot(&s_acc) + transverse;
    let w = u.cross(&s_vel) / rho;
    let al = (u.cross(&s_acc) - 2.0 * qd * w) / rho;
    let zero = Vector3::zeros();
    let p = robot.base.com_offset;
    let (bv, ba) = point_motion(&zero, &zero, &w, &al, &(p * u));
    let base = BodyMotion {
        pos: rn + p * u,
        vel: bv,
        acc: ba,
        rot,
        omega: w,
        alpha: al,
    };
    let m = robot.rod.com_offset;
    let (rv0, ra0) = point_motion(&zero, &zero, &w, &al, &((rho - m) * u));
    let rod = BodyMotion {
        pos: s - m * u,
        vel: rv0 + qd * u,
        acc: ra0 + qdd * u + 2.0 * qd * w.cross(&u),
        rot,
        omega: w,
        alpha: al,
    };
    let leg = LegKinematics {
        s,
        r,
        js,
        s_vel,
        s_acc,
        d,
        rho,
        u,
        phi,
        q: rho - g.zero_lengths[n],
        qd,
        qdd,
        phid: -w.dot(an),
        phidd: -al.dot(an),
        base,
        rod,
    };
    (leg, transverse)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    use crate::kinematics::smooth_test_state as state;

    /// Central difference of f over t with step h.
    fn fd<F: Fn(f64) -> Vector3<f64>>(f: F, t: f64, h: f64) -> Vector3<f64> {
        (f(t + h) - f(t - h)) / (2.0 * h)
    }

    #[test]
    fn rates_match_finite_differences() {
        let robot = preset("zhang2018-regular").unwrap();
        let h = 1e-5;
        for &t in &[0.0, 0.3, 1.1, 2.5] {
            let k = inverse_kinematics(&robot, &state(t));
            let at = |t: f64| inverse_kinematics(&robot, &state(t));
            // Drive rates
            let q = |t: f64| Vector3::from_fn(|n, _| at(t).legs[n].q);
            let qd = |t: f64| Vector3::from_fn(|n, _| at(t).legs[n].qd);
            let phi = |t: f64| Vector3::from_fn(|n, _| at(t).legs[n].phi);
            let phid = |t: f64| Vector3::from_fn(|n, _| at(t).legs[n].phid);
            let kqd = Vector3::from_fn(|n, _| k.legs[n].qd);
            let kqdd = Vector3::from_fn(|n, _| k.legs[n].qdd);
            let kphid = Vector3::from_fn(|n, _| k.legs[n].phid);
            let kphidd = Vector3::from_fn(|n, _| k.legs[n].phidd);
            assert!((fd(q, t, h) - kqd).norm() < 1e-8, "qd");
            assert!((fd(qd, t, h) - kqdd).norm() < 1e-7, "qdd");
            assert!((fd(phi, t, h) - kphid).norm() < 1e-8, "phid");
            assert!((fd(phid, t, h) - kphidd).norm() < 1e-7, "phidd");
            // q̇ = J_q Ẋ, q̈ = J_q Ẍ + J̇_q Ẋ
            assert!((k.jq * k.state.vel - kqd).norm() < 1e-12);
            assert!((k.jq * k.state.acc + k.jqd_xd - kqdd).norm() < 1e-12);
            // Every body's COM velocity/acceleration and angular velocity/acceleration.
            type Pick = fn(&Kinematics) -> BodyMotion;
            let picks: [Pick; 7] = [
                |k| k.platform,
                |k| k.legs[0].base,
                |k| k.legs[1].base,
                |k| k.legs[2].base,
                |k| k.legs[0].rod,
                |k| k.legs[1].rod,
                |k| k.legs[2].rod,
            ];
            for pick in picks {
                let b = pick(&k);
                assert!((fd(|t| pick(&at(t)).pos, t, h) - b.vel).norm() < 1e-8);
                assert!((fd(|t| pick(&at(t)).vel, t, h) - b.acc).norm() < 1e-7);
                assert!((fd(|t| pick(&at(t)).omega, t, h) - b.alpha).norm() < 1e-7);
                // ω from the rotation: skew(ω) = Ṙ Rᵀ
                let rd = (pick(&at(t + h)).rot - pick(&at(t - h)).rot) / (2.0 * h);
                let w = rd * b.rot.transpose();
                let w = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
                assert!((w - b.omega).norm() < 1e-8);
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let robot = preset("zhang2018-regular").unwrap();
        let x0 = Vector3::new(0.003, 0.51, 1.1);
        let k = inverse_kinematics(
            &robot,
            &State {
                pos: x0,
                vel: Vector3::zeros(),
                acc: Vector3::zeros(),
            },
        );
        let h = 1e-6;
        for c in 0..3 {
            let mut e = Vector3::zeros();
            e[c] = h;
            let qp = leg_lengths(&robot, Pose::from_vector(&(x0 + e)));
            let qm = leg_lengths(&robot, Pose::from_vector(&(x0 - e)));
            for n in 0..3 {
                let fdv = (qp[n] - qm[n]) / (2.0 * h);
                assert!((fdv - k.jq[(n, c)]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn paper_closed_form_eq7() {
        // On the paper's robot, ρ_n equals paper eq. (7) (with L_n added back).
        let robot = preset("zhang2018").unwrap();
        let (l, kk) = (0.45, 0.15);
        let (x, z, th) = (0.004, 0.5, 1.3f64);
        let rho = leg_lengths(&robot, Pose::new(x, z, th));
        let e1 = (x * x + z * z).sqrt();
        let e2 = ((x + kk * th.sin() - l).powi(2) + (z - kk * th.cos()).powi(2)).sqrt();
        let e3 = ((x - kk * th.sin() + l).powi(2) + (z + kk * th.cos()).powi(2)).sqrt();
        assert!((rho[0] - e1).abs() < 1e-14);
        assert!((rho[1] - e2).abs() < 1e-14);
        assert!((rho[2] - e3).abs() < 1e-14);
    }
}
