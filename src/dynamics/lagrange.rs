//! Lagrange's equations by automatic differentiation (paper §3, eq. 21; docs/model.md §5, §7).
//!
//! The kinetic energy T(X, Ẋ) and potential energy V(X) are written **once**, generic over a
//! scalar type `D` ([`num_dual::DualNum`] with `Primitive = f64`, `Copy`), directly from the
//! geometry as data: `robot.geometry.base_joints` R_n, `robot.geometry.platform_joints` s_n,
//! the platform COM, the leg body frames (z = u_n, y = ŷ, x = ŷ × u_n) and the leg COMs
//! R_n + p u_n (base) and S_n − m u_n (rod). This code does **not** call
//! [`crate::kinematics::inverse_kinematics`]; it is the independent check of it (and of
//! [`crate::dynamics::energy`]).
//!
//! One [`num_dual::hessian`] of L = T − V over z = [X; Ẋ] (6 hyper-dual directions) gives
//! M = ∂²L/∂Ẋ², the mixed block ∂²L/∂Ẋ∂X (rows Ẋ, columns X) and ∂L/∂X, so
//! EL = d/dt ∂L/∂Ẋ − ∂L/∂X = M·Ẍ + (∂²L/∂Ẋ∂X)·Ẋ − ∂L/∂X.
//!
//! Generalised forces by virtual power (docs/model.md §5, §7): the load wrench at O2 gives
//! Q_W = (F_x, F_z, −M_y); the friction loads give Q_f = Σ_j (∂v_j/∂Ẋ)ᵀ f_j.
//! Drive forces: J_qᵀ τ = EL − Q_W − Q_f (paper eqs 21 and 28; the paper prints (21) without
//! the load term).

use crate::error::{Error, Result};
use crate::friction::FrictionLoads;
use crate::kinematics::{inverse_kinematics, Kinematics, State};
use crate::model::Robot;
use nalgebra::{Matrix3, SVector, Vector3};
use num_dual::{gradient, hessian, DualNum};

/// Largest accepted condition number of the non-dimensionalised J̃_q = J_q·diag(1, 1, 1/L_c)
/// (L_c = [`crate::model::Geometry::characteristic_length`]). Above it [`drive_forces`]
/// reports a type-II (parallel) singularity (docs/model.md §4a) instead of forces. Dimensionless.
pub const JQ_COND_MAX: f64 = 1e8;

/// A scalar the generic energies accept: `f64` or a (hyper-)dual number over `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// f64 vector → generic vector.
pub(crate) fn lift<D: Scalar>(v: &Vector3<f64>) -> Vector3<D> {
    Vector3::new(D::from(v.x), D::from(v.y), D::from(v.z))
}

/// Generic vector times an f64 scalar.
pub(crate) fn scale<D: Scalar>(v: &Vector3<D>, a: f64) -> Vector3<D> {
    Vector3::new(v.x * a, v.y * a, v.z * a)
}

/// Generic vector times a generic scalar.
pub(crate) fn scale_d<D: Scalar>(v: &Vector3<D>, a: D) -> Vector3<D> {
    Vector3::new(v.x * a, v.y * a, v.z * a)
}

/// ½ wᵀ I w for a body-frame angular velocity w (rad/s) and body-frame inertia I (kg·m²), J.
/// Only the symmetric part of I contributes: ½ (Σ_i I_ii w_i² + Σ_{i<j} (I_ij + I_ji) w_i w_j).
pub(crate) fn rot_energy<D: Scalar>(inertia: &Matrix3<f64>, w: &Vector3<D>) -> D {
    let i = inertia;
    let (a, b, c) = (w[0], w[1], w[2]);
    (a * a * i[(0, 0)]
        + b * b * i[(1, 1)]
        + c * c * i[(2, 2)]
        + a * b * (i[(0, 1)] + i[(1, 0)])
        + a * c * (i[(0, 2)] + i[(2, 0)])
        + b * c * (i[(1, 2)] + i[(2, 1)]))
        * 0.5
}

/// Generic matrix times f64 vector: (A, v) => A v.
pub(crate) fn mul_f<D: Scalar>(a: &Matrix3<D>, v: &Vector3<f64>) -> Vector3<D> {
    Vector3::from_fn(|i, _| a[(i, 0)] * v[0] + a[(i, 1)] * v[1] + a[(i, 2)] * v[2])
}

/// Generic vector dotted with an f64 vector: (a, b) => a·b.
pub(crate) fn dot_f<D: Scalar>(a: &Vector3<D>, b: &Vector3<f64>) -> D {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Generic vector minus an f64 vector: (a, b) => a − b.
pub(crate) fn sub_f<D: Scalar>(a: &Vector3<D>, b: &Vector3<f64>) -> Vector3<D> {
    Vector3::new(a[0] - b[0], a[1] - b[1], a[2] - b[2])
}

/// Energies of the whole robot, generic: (X, Ẋ) => (T, V), J.
///
/// T = Σ_bodies ½ m |v_G|² + ½ ω_bᵀ I ω_b (ω_b = Rᵀ ω in the body frame, I about the COM in
/// the body frame), V = Σ −m g·c_G (docs/model.md §5), from the geometry as data: platform
/// O2 = (x, O2_y, z), R_p = R_y(π/2 − θ), ω_p = −θ̇ ŷ, COM O2 + R_p c (velocity
/// v_O2 + ω_p × R_p c); the legs as in [`body_energies`] with every axis ŷ.
pub fn energies_generic<D: Scalar>(robot: &Robot, pos: &Vector3<D>, vel: &Vector3<D>) -> (D, D) {
    let geo = &robot.geometry;
    let (x, z, th) = (pos[0], pos[1], pos[2]);
    let (xd, zd, thd) = (vel[0], vel[1], vel[2]);
    let zero = D::zero();
    let one = D::one();
    let (s, c) = (th.sin(), th.cos());
    // R_p = R_y(π/2 − θ) = [[sin θ, 0, cos θ], [0, 1, 0], [−cos θ, 0, sin θ]]
    let rp = Matrix3::new(s, zero, c, zero, one, zero, -c, zero, s);
    let o2 = Vector3::new(x, D::from(geo.platform_y()), z);
    let v_o2 = Vector3::new(xd, zero, zd);
    let w_p = Vector3::new(zero, -thd, zero);

    body_energies(robot, &o2, &v_o2, &rp, &w_p, &[Vector3::y(); 3])
}

/// Energies of the platform and the legs from the platform's motion, generic:
/// `(O2, v_O2, R_p, ω_p, revolute axes a_n) => (T, V)`, J (the sums of [`energies_generic`],
/// shared by the parallel family, a_n = ŷ, and [`super::lagrange_general`]).
///
/// Per leg n: S_n = O2 + R_p s_n, Ṡ_n = v_O2 + ω_p × R_p s_n, d = S_n − R_n, ρ = |d|, u = d/ρ,
/// u̇ = (ḋ − u (u·ḋ))/ρ, ω_leg = u × ḋ/ρ in the leg frame z = u, y = a_n, x = a_n × u; base COM
/// R_n + p u (velocity p u̇), rod COM S_n − m u (velocity Ṡ_n − m u̇); base and rod rotate
/// together, so one rotational term with the summed inertia.
pub(crate) fn body_energies<D: Scalar>(
    robot: &Robot,
    o2: &Vector3<D>,
    v_o2: &Vector3<D>,
    rp: &Matrix3<D>,
    w_p: &Vector3<D>,
    axes: &[Vector3<f64>; 3],
) -> (D, D) {
    let geo = &robot.geometry;
    let g = &robot.gravity;
    let pl = &robot.platform;
    let rc = mul_f(rp, &pl.com);
    let v_c = v_o2 + w_p.cross(&rc);
    let w_pb = rp.transpose() * w_p;
    let mut t = v_c.dot(&v_c) * (0.5 * pl.mass) + rot_energy(&pl.inertia, &w_pb);
    let mut v = -dot_f(&(o2 + rc), g) * pl.mass;
    let (base, rod) = (&robot.base, &robot.rod);
    let leg_inertia = base.inertia + rod.inertia;
    for (n, a) in axes.iter().enumerate() {
        let r = mul_f(rp, &geo.platform_joints[n]);
        let sn = o2 + r;
        let sd = v_o2 + w_p.cross(&r);
        let d = sub_f(&sn, &geo.base_joints[n]);
        let rho = d.dot(&d).sqrt();
        let inv = rho.recip();
        let u = scale_d(&d, inv);
        let ud = scale_d(&(sd - scale_d(&u, u.dot(&sd))), inv);
        let w_l = scale_d(&u.cross(&sd), inv);
        let ex = Vector3::new(
            u[2] * a[1] - u[1] * a[2],
            u[0] * a[2] - u[2] * a[0],
            u[1] * a[0] - u[0] * a[1],
        );
        let w_lb = Vector3::new(ex.dot(&w_l), dot_f(&w_l, a), u.dot(&w_l));
        t += rot_energy(&leg_inertia, &w_lb);
        let vb = scale(&ud, base.com_offset);
        t += vb.dot(&vb) * (0.5 * base.mass);
        v -= (dot_f(&u, g) * base.com_offset + geo.base_joints[n].dot(g)) * base.mass;
        let vr = sd - scale(&ud, rod.com_offset);
        t += vr.dot(&vr) * (0.5 * rod.mass);
        let cr = sn - scale(&u, rod.com_offset);
        v -= dot_f(&cr, g) * rod.mass;
    }
    (t, v)
}

/// Generic kinetic energy: (X, Ẋ) => T, J. See [`energies_generic`].
pub fn kinetic_energy_generic<D: Scalar>(robot: &Robot, pos: &Vector3<D>, vel: &Vector3<D>) -> D {
    energies_generic(robot, pos, vel).0
}

/// Generic potential energy: X => V = Σ −m g·c_G, J. See [`energies_generic`].
pub fn potential_energy_generic<D: Scalar>(robot: &Robot, pos: &Vector3<D>) -> D {
    let zero = Vector3::new(D::zero(), D::zero(), D::zero());
    energies_generic(robot, pos, &zero).1
}

/// Split of the 6-vector z = [X; Ẋ] into generic X and Ẋ.
pub(crate) fn split<D: Scalar>(z: &SVector<D, 6>) -> (Vector3<D>, Vector3<D>) {
    (
        Vector3::new(z[0], z[1], z[2]),
        Vector3::new(z[3], z[4], z[5]),
    )
}

/// z = [X; Ẋ] as an f64 6-vector.
pub(crate) fn stack(pos: &Vector3<f64>, vel: &Vector3<f64>) -> SVector<f64, 6> {
    SVector::<f64, 6>::from([pos[0], pos[1], pos[2], vel[0], vel[1], vel[2]])
}

/// Lagrange's equations, ideal (no load, no friction): (X, Ẋ, Ẍ) => EL, N, N, N·m.
///
/// EL = d/dt ∂L/∂Ẋ − ∂L/∂X = M·Ẍ + (∂²L/∂Ẋ∂X)·Ẋ − ∂L/∂X with L = T − V, all from one
/// hyper-dual Hessian of L over z = [X; Ẋ] (docs/model.md §5; paper eq. 21 before the J mapping).
/// Components: generalised forces along x (N), z (N) and θ (N·m).
pub fn euler_lagrange(robot: &Robot, state: &State) -> Vector3<f64> {
    let z = stack(&state.pos, &state.vel);
    let (_, grad, h) = hessian(
        |z| {
            let (p, v) = split(&z);
            let (t, u) = energies_generic(robot, &p, &v);
            t - u
        },
        &z,
    );
    let m = h.fixed_view::<3, 3>(3, 3);
    let mixed = h.fixed_view::<3, 3>(3, 0); // rows Ẋ, columns X
    let dl_dx = grad.fixed_rows::<3>(0);
    m * state.acc + mixed * state.vel - dl_dx
}

/// Mass matrix M(X) = ∂²T/∂Ẋ² (kg, kg·m, kg·m²): X => M, from a hyper-dual Hessian of T over
/// Ẋ alone (T is quadratic in Ẋ, so the point Ẋ = 0 is exact).
pub fn mass_matrix(robot: &Robot, pos: &Vector3<f64>) -> Matrix3<f64> {
    let (_, _, h) = hessian(
        |v: SVector<_, 3>| {
            let p = lift(pos);
            kinetic_energy_generic(robot, &p, &v)
        },
        &Vector3::zeros(),
    );
    h
}

/// The terms of Lagrange's equations at (X, Ẋ): EL = M Ẍ + velocity + gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LagrangeTerms {
    /// M = ∂²T/∂Ẋ², kg, kg·m, kg·m² (symmetric positive definite).
    pub mass: Matrix3<f64>,
    /// Velocity-product (Coriolis and centrifugal) vector (∂²T/∂Ẋ∂X)·Ẋ − ∂T/∂X, N, N, N·m.
    pub velocity: Vector3<f64>,
    /// Gravity vector ∂V/∂X, N, N, N·m.
    pub gravity: Vector3<f64>,
}

impl LagrangeTerms {
    /// Ẍ => EL = M Ẍ + velocity + gravity, N, N, N·m.
    pub fn euler_lagrange(&self, acc: &Vector3<f64>) -> Vector3<f64> {
        self.mass * acc + self.velocity + self.gravity
    }
}

/// (X, Ẋ) => M, velocity-product vector, gravity vector, from a hyper-dual Hessian of T over
/// z = [X; Ẋ] and a dual gradient of V over X.
pub fn lagrange_terms(robot: &Robot, pos: &Vector3<f64>, vel: &Vector3<f64>) -> LagrangeTerms {
    let z = stack(pos, vel);
    let (_, grad, h) = hessian(
        |z| {
            let (p, v) = split(&z);
            kinetic_energy_generic(robot, &p, &v)
        },
        &z,
    );
    let (_, gv) = gradient(|p| potential_energy_generic(robot, &p), pos);
    LagrangeTerms {
        mass: h.fixed_view::<3, 3>(3, 3).into_owned(),
        velocity: h.fixed_view::<3, 3>(3, 0) * vel - grad.fixed_rows::<3>(0),
        gravity: gv,
    }
}

/// Jacobians of the platform twist at O2 with respect to Ẋ: (∂v_O2/∂Ẋ, ∂ω_p/∂Ẋ).
/// v_O2 = (ẋ, 0, ż), ω_p = −θ̇ ŷ (docs/model.md §1). Pose-independent.
pub fn platform_twist_jacobians() -> (Matrix3<f64>, Matrix3<f64>) {
    let jv = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let jw = Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0);
    (jv, jw)
}

/// Generalised force of the load wrench (F, M) at O2 (fixed-frame components), by virtual
/// power: robot.load => Q_W = (∂v_O2/∂Ẋ)ᵀ F + (∂ω_p/∂Ẋ)ᵀ M = (F_x, F_z, −M_y), N, N, N·m.
pub fn load_generalized_force(robot: &Robot) -> Vector3<f64> {
    let (jv, jw) = platform_twist_jacobians();
    jv.transpose() * robot.load.force + jw.transpose() * robot.load.moment
}

/// ∂ω_leg,n/∂Ẋ = \[u_n\]× J_S,n / ρ_n (rad/s per unit Ẋ), from ω_leg = u × ḋ/ρ, ḋ = J_S Ẋ.
pub(crate) fn leg_omega_jacobian(kin: &Kinematics, n: usize) -> Matrix3<f64> {
    let leg = &kin.legs[n];
    leg.u.cross_matrix() * leg.js / leg.rho
}

/// Generalised friction force by virtual power (docs/model.md §7): (kinematics, friction loads) =>
/// Q_f = Σ_j (∂v_j/∂Ẋ)ᵀ f_j, N, N, N·m, with
/// prismatic n: ∂q̇_n/∂Ẋ = J_q,n (force on the rod along +u_n, reaction on the base);
/// revolute n: ∂(ŷ·ω_leg,n)/∂Ẋ = ŷᵀ \[u_n\]× J_S,n/ρ_n (torque on the base about +y);
/// spherical n: ∂(ω_p − ω_leg,n)/∂Ẋ (torque on the platform, reaction on the rod).
pub fn friction_generalized_force(kin: &Kinematics, f: &FrictionLoads) -> Vector3<f64> {
    let (_, jw_p) = platform_twist_jacobians();
    let y = Vector3::y();
    let mut q = Vector3::zeros();
    for n in 0..3 {
        let jw_l = leg_omega_jacobian(kin, n);
        q += kin.jq.row(n).transpose() * f.prismatic[n];
        q += jw_l.transpose() * y * f.revolute[n];
        q += (jw_p - jw_l).transpose() * f.spherical[n];
    }
    q
}

pub use crate::kinematics::jq_condition;

/// Drive forces: (X, Ẋ, Ẍ, friction loads) => τ = J_q⁻ᵀ (EL − Q_W − Q_f), N
/// (paper eqs 21 and 28, docs/model.md §5).
///
/// Errors ([`Error::Infeasible`]): a non-finite state; a leg of zero length; a condition number
/// of J̃_q = J_q·diag(1, 1, 1/L_c) above [`JQ_COND_MAX`] (type-II singularity, docs/model.md §4a).
pub fn drive_forces(
    robot: &Robot,
    state: &State,
    friction: &FrictionLoads,
) -> Result<Vector3<f64>> {
    let finite = |v: &Vector3<f64>| v.iter().all(|a| a.is_finite());
    if !(finite(&state.pos) && finite(&state.vel) && finite(&state.acc)) {
        return Err(Error::Infeasible(format!(
            "non-finite state X = {:?}, Ẋ = {:?}, Ẍ = {:?}",
            state.pos.as_slice(),
            state.vel.as_slice(),
            state.acc.as_slice()
        )));
    }
    let kin = inverse_kinematics(robot, state);
    let lc = robot.geometry.characteristic_length();
    for (n, leg) in kin.legs.iter().enumerate() {
        crate::kinematics::check_length(n, leg.rho, crate::kinematics::MIN_LEG_LENGTH_REL * lc)
            .map_err(|e| {
                Error::Infeasible(format!(
                    "{e} at X = ({}, {}, {})",
                    state.pos[0], state.pos[1], state.pos[2]
                ))
            })?;
    }
    let (_, cond) = jq_condition(&kin.jq, lc);
    if cond.is_nan() || cond > JQ_COND_MAX {
        return Err(Error::Infeasible(format!(
            "type-II singularity at X = ({:.6} m, {:.6} m, {:.6} rad): condition number {:.3e} of \
             the non-dimensionalised J_q (θ column divided by L_c = {} m) exceeds {:.0e} (docs/model.md §4a)",
            state.pos[0], state.pos[1], state.pos[2], cond, lc, JQ_COND_MAX
        )));
    }
    let rhs = euler_lagrange(robot, state)
        - load_generalized_force(robot)
        - friction_generalized_force(&kin, friction);
    let tau = kin.jq.transpose().lu().solve(&rhs);
    match tau {
        Some(t) if finite(&t) => Ok(t),
        _ => Err(Error::Infeasible(format!(
            "drive forces not finite at X = ({}, {}, {}) (J_q condition {:.3e})",
            state.pos[0], state.pos[1], state.pos[2], cond
        ))),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::friction::model::JointVelocities;
    use crate::model::presets::preset;
    use crate::model::TrajectorySource;

    /// The state of the preset's harmonic trajectory at time t.
    fn traj_state(robot: &Robot, t: f64) -> State {
        let TrajectorySource::Harmonic { coords } = &robot.trajectory.as_ref().unwrap().source
        else {
            panic!("preset trajectory is harmonic")
        };
        let (a, b, c) = (coords[0].eval(t), coords[1].eval(t), coords[2].eval(t));
        State {
            pos: Vector3::new(a.0, b.0, c.0),
            vel: Vector3::new(a.1, b.1, c.1),
            acc: Vector3::new(a.2, b.2, c.2),
        }
    }

    #[test]
    fn ideal_drive_forces_match_model_cross_check() {
        let robot = preset("zhang2018-regular").unwrap();
        let cases = [
            (0.0, Vector3::new(-488.67, 474.70, 118.62)),
            (0.3, Vector3::new(-499.05, 487.12, 129.69)),
        ];
        for (t, want) in cases {
            let tau = drive_forces(&robot, &traj_state(&robot, t), &FrictionLoads::zero()).unwrap();
            println!("t = {t}: τ = {tau:?}");
            assert!((tau - want).amax() < 0.01, "t = {t}: {tau:?} vs {want:?}");
        }
    }

    /// A robot with full inertia tensors and an offset platform COM, so every term of T acts.
    use super::super::full_robot;

    use crate::kinematics::smooth_test_state as state;

    #[test]
    fn generic_energies_at_f64_equal_body_kinematics_energies() {
        use crate::dynamics::energy::{kinetic_energy, potential_energy};
        for robot in [full_robot(), preset("zhang2018").unwrap()] {
            for &t in &[0.0, 0.5, 1.7, 3.0] {
                let s = state(t);
                let k = inverse_kinematics(&robot, &s);
                let (tg, vg) = energies_generic::<f64>(&robot, &s.pos, &s.vel);
                let (tk, vk) = (kinetic_energy(&robot, &k), potential_energy(&robot, &k));
                assert!((tg - tk).abs() <= 1e-12 * tk.abs(), "T {tg} vs {tk}");
                assert!((vg - vk).abs() <= 1e-12 * vk.abs(), "V {vg} vs {vk}");
                assert!((potential_energy_generic(&robot, &s.pos) - vk).abs() <= 1e-12 * vk.abs());
            }
        }
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_and_reproduces_t() {
        let robot = full_robot();
        for &t in &[0.0, 0.9, 2.2] {
            let s = state(t);
            let m = mass_matrix(&robot, &s.pos);
            assert!((m - m.transpose()).amax() <= 1e-14 * m.amax());
            assert!(m.cholesky().is_some(), "M not positive definite: {m}");
            // T = ½ Ẋᵀ M Ẋ (T is homogeneous quadratic in Ẋ: scleronomic constraints).
            let tk = kinetic_energy_generic::<f64>(&robot, &s.pos, &s.vel);
            let tm = 0.5 * s.vel.dot(&(m * s.vel));
            assert!((tk - tm).abs() <= 1e-12 * tk, "{tk} vs {tm}");
            // Same block as the full Hessian over [X; Ẋ].
            let lt = lagrange_terms(&robot, &s.pos, &s.vel);
            assert!((lt.mass - m).amax() <= 1e-12 * m.amax());
        }
    }

    #[test]
    fn split_terms_reproduce_euler_lagrange() {
        let robot = full_robot();
        for &t in &[0.2, 1.4] {
            let s = state(t);
            let el = euler_lagrange(&robot, &s);
            let lt = lagrange_terms(&robot, &s.pos, &s.vel);
            assert!((lt.euler_lagrange(&s.acc) - el).norm() <= 1e-12 * el.norm());
            // At rest, EL is the gravity vector alone.
            let rest = State {
                vel: Vector3::zeros(),
                acc: Vector3::zeros(),
                ..s
            };
            let g = euler_lagrange(&robot, &rest);
            assert!((g - lt.gravity).norm() <= 1e-12 * g.norm());
        }
    }

    /// EL by central differences of the body-kinematics energies (energy.rs) along the
    /// trajectory [`state`]: p(t) = ∂T/∂Ẋ (exact for a quadratic), d/dt p, ∂T/∂X, ∂V/∂X.
    fn fd_lagrange(robot: &Robot, t: f64) -> Vector3<f64> {
        use crate::dynamics::energy::{kinetic_energy, potential_energy};
        let te = |p: Vector3<f64>, v: Vector3<f64>| {
            let s = State {
                pos: p,
                vel: v,
                acc: Vector3::zeros(),
            };
            kinetic_energy(robot, &inverse_kinematics(robot, &s))
        };
        let ve = |p: Vector3<f64>| {
            potential_energy(
                robot,
                &inverse_kinematics(robot, &State::at_rest(crate::Pose::from_vector(&p))),
            )
        };
        let grad = |f: &dyn Fn(Vector3<f64>) -> f64, x: Vector3<f64>, h: f64| {
            Vector3::from_fn(|i, _| {
                let mut e = Vector3::zeros();
                e[i] = h;
                (f(x + e) - f(x - e)) / (2.0 * h)
            })
        };
        let p_of = |t: f64| {
            let s = state(t);
            grad(&|v| te(s.pos, v), s.vel, 1e-2)
        };
        let s = state(t);
        let ht = 1e-4;
        let dpdt = (p_of(t + ht) - p_of(t - ht)) / (2.0 * ht);
        let dtdx = grad(&|x| te(x, s.vel), s.pos, 1e-5);
        let dvdx = grad(&|x| ve(x), s.pos, 1e-5);
        dpdt - dtdx + dvdx
    }

    #[test]
    fn euler_lagrange_matches_finite_difference_lagrange() {
        let robot = full_robot();
        let mut r0 = robot.clone();
        r0.gravity = Vector3::zeros();
        for &t in &[0.1, 1.0, 2.3] {
            let s = state(t);
            let fd = fd_lagrange(&robot, t);
            let el = euler_lagrange(&robot, &s);
            let err = (el - fd).norm() / el.norm();
            assert!(err <= 1e-6, "t = {t}: {el:?} vs {fd:?}");
            // The velocity-product terms alone are small beside gravity: check them on their
            // own, at zero gravity, as EL_fd − M Ẍ against the AD velocity-product vector.
            let lt = lagrange_terms(&r0, &s.pos, &s.vel);
            let c_fd = fd_lagrange(&r0, t) - lt.mass * s.acc;
            let c_err = (c_fd - lt.velocity).norm() / lt.velocity.norm();
            println!("t = {t}: |EL − EL_fd|/|EL| = {err:.2e}; velocity terms {c_err:.2e}");
            assert!(lt.velocity.norm() > 1e-6, "velocity terms vanish");
            assert!(c_err <= 1e-5, "t = {t}: {:?} vs {c_fd:?}", lt.velocity);
        }
    }

    #[test]
    fn load_generalized_force_by_virtual_power() {
        let mut robot = full_robot();
        robot.load.force = Vector3::new(12.0, -7.0, 30.0);
        robot.load.moment = Vector3::new(-4.0, 9.0, 2.5);
        let q = load_generalized_force(&robot);
        assert_eq!(q, Vector3::new(12.0, 30.0, -9.0));
        for &t in &[0.3, 1.9] {
            let k = inverse_kinematics(&robot, &state(t));
            // v_O2 from the kinematics: platform COM velocity minus ω × (COM − O2).
            let v_o2 = k.platform.vel - k.platform.omega.cross(&(k.platform.pos - k.o2));
            let power = robot.load.force.dot(&v_o2) + robot.load.moment.dot(&k.platform.omega);
            assert!((q.dot(&k.state.vel) - power).abs() <= 1e-13 * power.abs().max(1.0));
        }
    }

    #[test]
    fn friction_generalized_force_power_equals_friction_power() {
        let robot = full_robot();
        let f = FrictionLoads {
            revolute: [0.7, -1.3, 2.1],
            prismatic: [-15.0, 22.0, 8.0],
            spherical: [
                Vector3::new(0.3, -1.1, 0.4),
                Vector3::new(-0.2, 0.9, 1.5),
                Vector3::new(1.0, 0.5, -0.6),
            ],
        };
        // Friction power from the joint velocities (f_P q̇ + T_R ω_R + T_S·ω_rel per leg).
        let power_at = |k: &Kinematics| JointVelocities::from_kinematics(k).power(&f);
        for &t in &[0.0, 0.8, 2.6] {
            let k = inverse_kinematics(&robot, &state(t));
            let q = friction_generalized_force(&k, &f);
            let power = power_at(&k);
            assert!(power.abs() > 1e-3);
            assert!(
                (q.dot(&k.state.vel) - power).abs() <= 1e-12 * power.abs(),
                "{q:?} {power}"
            );
            // Linear in Ẋ: the same Q_f must give the power at a second, independent velocity.
            let s2 = State {
                vel: Vector3::new(-0.03, 0.05, 0.4),
                ..k.state
            };
            let p2 = power_at(&inverse_kinematics(&robot, &s2));
            assert!((q.dot(&s2.vel) - p2).abs() <= 1e-12 * p2.abs().max(1e-3));
            assert_eq!(
                friction_generalized_force(&k, &FrictionLoads::zero()),
                Vector3::zeros()
            );
        }
    }

    #[test]
    fn drive_forces_power_and_zero_friction() {
        let robot = full_robot();
        let f = FrictionLoads {
            revolute: [0.7, -1.3, 2.1],
            prismatic: [-15.0, 22.0, 8.0],
            spherical: [Vector3::new(0.3, -1.1, 0.4); 3],
        };
        for &t in &[0.0, 1.2] {
            let s = state(t);
            let k = inverse_kinematics(&robot, &s);
            let tau = drive_forces(&robot, &s, &f).unwrap();
            // J_qᵀ τ = EL − Q_W − Q_f.
            let rhs = euler_lagrange(&robot, &s)
                - load_generalized_force(&robot)
                - friction_generalized_force(&k, &f);
            assert!((k.jq.transpose() * tau - rhs).norm() <= 1e-10 * rhs.norm());
            // Zero friction loads give the ideal forces exactly.
            let ideal = drive_forces(&robot, &s, &FrictionLoads::zero()).unwrap();
            let rhs0 = euler_lagrange(&robot, &s) - load_generalized_force(&robot);
            assert_eq!(ideal, k.jq.transpose().lu().solve(&rhs0).unwrap());
            assert!((ideal - tau).norm() > 1.0);
        }
    }

    #[test]
    fn paper_case_is_reported_singular() {
        let robot = preset("zhang2018").unwrap();
        for &t in &[0.0, 0.25, 0.5] {
            match drive_forces(&robot, &traj_state(&robot, t), &FrictionLoads::zero()) {
                Err(Error::Infeasible(msg)) => {
                    assert!(msg.contains("condition number"), "{msg}");
                    assert!(msg.contains("L_c"), "{msg}");
                }
                other => panic!("expected a type-II singularity, got {other:?}"),
            }
        }
        let (_, cond) = jq_condition(
            &inverse_kinematics(&robot, &traj_state(&robot, 0.1)).jq,
            robot.geometry.characteristic_length(),
        );
        println!("zhang2018 cond(J̃_q) = {cond:.3e}");
        assert!(cond > JQ_COND_MAX);
        let reg = preset("zhang2018-regular").unwrap();
        let (_, cond) = jq_condition(
            &inverse_kinematics(&reg, &traj_state(&reg, 0.1)).jq,
            reg.geometry.characteristic_length(),
        );
        println!("zhang2018-regular cond(J̃_q) = {cond:.3e}");
        assert!(cond < 1e3, "regular variant condition {cond}");
    }

    #[test]
    fn bad_states_are_errors_not_panics() {
        let robot = preset("zhang2018-regular").unwrap();
        let mut s = traj_state(&robot, 0.0);
        s.vel[1] = f64::NAN;
        assert!(matches!(
            drive_forces(&robot, &s, &FrictionLoads::zero()),
            Err(Error::Infeasible(_))
        ));
        let mut s = traj_state(&robot, 0.0);
        s.acc[2] = f64::INFINITY;
        assert!(drive_forces(&robot, &s, &FrictionLoads::zero()).is_err());
        // Platform ball S1 on the revolute axis of leg 1: zero leg length.
        let mut s = traj_state(&robot, 0.0);
        let r1 = robot.geometry.base_joints[0];
        let s1 = robot.geometry.platform_joints[0];
        let rp = crate::kinematics::platform_rotation(s.pos[2]);
        let off = rp * s1;
        s.pos[0] = r1.x - off.x;
        s.pos[1] = r1.z - off.z;
        assert!(drive_forces(&robot, &s, &FrictionLoads::zero()).is_err());
    }
}
