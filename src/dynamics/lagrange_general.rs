//! Lagrange's equations in the task coordinates for any revolute axes (docs/model.md §5, §10),
//! by hyper-dual automatic differentiation: the independent check of the general Newton–Euler
//! path.
//!
//! T(X, Ẋ) and V(X) are written once over a dual scalar `D` from the geometry as data. The
//! parasitic coordinates are eliminated inside the dual arithmetic: starting from the f64
//! solution of c(p) = 0 ([`crate::kinematics::parasitic::solve`]), three Newton steps on
//! c(p) = (O2 + R s_n − R_n)·a_n = 0 carried out in `D` give the parasitic coordinates with
//! their first and second derivatives in X (Newton doubles the number of correct orders per
//! step; the real part is already exact). Their rates follow from C ṗ = 0 in `D`. The leg
//! frames are z = u_n, y = a_n, x = a_n × u_n.
//!
//! One [`num_dual::hessian`] of L = T − V over z = [X; Ẋ] gives EL = M·Ẍ + (∂²L/∂Ẋ∂X)·Ẋ − ∂L/∂X.
//! Generalised forces by virtual power: the load gives Q_W = (∂v_O2/∂Ẋ)ᵀ F + (∂ω/∂Ẋ)ᵀ M, the
//! friction Q_f = Σ_j (∂v_j/∂Ẋ)ᵀ f_j; drive forces J_qᵀ τ = EL − Q_W − Q_f.

use super::lagrange::{
    body_energies, dot_f, leg_omega_jacobian, mul_f, split, stack, sub_f, Scalar, JQ_COND_MAX,
};
use crate::error::{Error, Result};
use crate::friction::FrictionLoads;
use crate::kinematics::parasitic::Parasitic;
use crate::kinematics::pose::euler_rate_matrix;
use crate::kinematics::pose::{euler_rate_from_sin_cos, rotation_from_sin_cos};
use crate::kinematics::{
    inverse_kinematics_general, jq_condition, Kinematics, State, TaskCoordinates,
};
use crate::model::Robot;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use num_dual::hessian;

/// Newton steps in the dual type (three: exact to second order from an exact real part).
const DUAL_NEWTON_STEPS: usize = 3;

/// R = R_z(yaw)·R_y(pitch)·R_x(roll) over `D`.
fn rotation_d<D: Scalar>(roll: D, pitch: D, yaw: D) -> Matrix3<D> {
    let (s, c) = sin_cos_d([roll, pitch, yaw]);
    rotation_from_sin_cos(s, c)
}

/// E (ω = E·(roll̇, pitcḣ, yaẇ)) over `D`.
fn euler_rate_d<D: Scalar>(pitch: D, yaw: D) -> Matrix3<D> {
    let (s, c) = sin_cos_d([D::zero(), pitch, yaw]);
    euler_rate_from_sin_cos(s, c, D::zero(), D::one())
}

/// The sines and cosines of three angles over `D`.
fn sin_cos_d<D: Scalar>(a: [D; 3]) -> ([D; 3], [D; 3]) {
    (a.map(|x| x.sin()), a.map(|x| x.cos()))
}

/// Solve the 3×3 system m x = b over `D` by Cramer's rule (m regular: checked in f64 by the
/// caller's parasitic solve).
fn solve3<D: Scalar>(m: &Matrix3<D>, b: &Vector3<D>) -> Vector3<D> {
    let det = |a: &Matrix3<D>| {
        a[(0, 0)] * (a[(1, 1)] * a[(2, 2)] - a[(1, 2)] * a[(2, 1)])
            - a[(0, 1)] * (a[(1, 0)] * a[(2, 2)] - a[(1, 2)] * a[(2, 0)])
            + a[(0, 2)] * (a[(1, 0)] * a[(2, 1)] - a[(1, 1)] * a[(2, 0)])
    };
    let inv = det(m).recip();
    Vector3::from_fn(|j, _| {
        let mut a = *m;
        for i in 0..3 {
            a[(i, j)] = b[i];
        }
        det(&a) * inv
    })
}

/// `(robot, task, X, Ẋ, f64 full pose solving c = 0 at X) => (T, V)` over `D`, any axes.
pub fn energies_general<D: Scalar>(
    robot: &Robot,
    task: TaskCoordinates,
    pos: &Vector3<D>,
    vel: &Vector3<D>,
    p_real: &[f64; 6],
) -> (D, D) {
    let geo = &robot.geometry;
    let par = task.parasitic_indices();
    // Full pose and rates: task parts from X, Ẋ; parasitic from the f64 root.
    let mut p: [D; 6] = p_real.map(D::from);
    let mut pd: [D; 6] = [D::zero(); 6];
    for (i, c) in task.0.iter().enumerate() {
        let (k, s, o) = c.map();
        p[k] = pos[i] * s + o;
        pd[k] = vel[i] * s;
    }
    // c(p) and C = ∂c/∂p over D.
    let constraints = |p: &[D; 6]| {
        let rot = rotation_d(p[3], p[4], p[5]);
        let e = euler_rate_d(p[4], p[5]);
        let o2 = Vector3::new(p[0], p[1], p[2]);
        let mut c = Vector3::from_element(D::zero());
        let mut jac = SMatrix::<D, 3, 6>::from_element(D::zero());
        for n in 0..3 {
            let a = geo.revolute_axes[n];
            let r = mul_f(&rot, &geo.platform_joints[n]);
            c[n] = dot_f(&sub_f(&(o2 + r), &geo.base_joints[n]), &a);
            let ra = Vector3::new(
                r[1] * a[2] - r[2] * a[1],
                r[2] * a[0] - r[0] * a[2],
                r[0] * a[1] - r[1] * a[0],
            );
            for k in 0..3 {
                jac[(n, k)] = D::from(a[k]);
                jac[(n, 3 + k)] = ra.dot(&e.column(k));
            }
        }
        (c, jac)
    };
    for _ in 0..DUAL_NEWTON_STEPS {
        let (c, jac) = constraints(&p);
        let cp = Matrix3::from_fn(|i, j| jac[(i, par[j])]);
        let dx = solve3(&cp, &c);
        for j in 0..3 {
            p[par[j]] -= dx[j];
        }
    }
    let (_, jac) = constraints(&p);
    let cp = Matrix3::from_fn(|i, j| jac[(i, par[j])]);
    let mut rhs = Vector3::from_element(D::zero());
    for n in 0..3 {
        for &k in &task.task_indices() {
            rhs[n] -= jac[(n, k)] * pd[k];
        }
    }
    let vpar = solve3(&cp, &rhs);
    for j in 0..3 {
        pd[par[j]] = vpar[j];
    }
    let rp = rotation_d(p[3], p[4], p[5]);
    let e = euler_rate_d(p[4], p[5]);
    let o2 = Vector3::new(p[0], p[1], p[2]);
    let v_o2 = Vector3::new(pd[0], pd[1], pd[2]);
    let w_p = e * Vector3::new(pd[3], pd[4], pd[5]);

    body_energies(robot, &o2, &v_o2, &rp, &w_p, &geo.revolute_axes)
}

/// `(robot, task, X, Ẋ, Ẍ, f64 full pose at X) => EL = d/dt ∂L/∂Ẋ − ∂L/∂X` (N, N·m per task
/// coordinate), one hessian of L over [X; Ẋ].
pub fn euler_lagrange_general(
    robot: &Robot,
    task: TaskCoordinates,
    state: &State,
    p_real: &[f64; 6],
) -> Vector3<f64> {
    let z = stack(&state.pos, &state.vel);
    let (_, grad, h) = hessian(
        |z: SVector<_, 6>| {
            let (p, v) = split(&z);
            let (t, u) = energies_general(robot, task, &p, &v, p_real);
            t - u
        },
        &z,
    );
    let m = h.fixed_view::<3, 3>(3, 3);
    let mixed = h.fixed_view::<3, 3>(3, 0);
    let dl_dx = grad.fixed_rows::<3>(0);
    m * state.acc + mixed * state.vel - dl_dx
}

/// `(∂p/∂X, pose) => (∂v_O2/∂Ẋ, ∂ω/∂Ẋ)` (3 × 3 each): v_O2 = ṗ_pos, ω = E ṗ_ang.
pub fn platform_twist_jacobians_general(par: &Parasitic) -> (Matrix3<f64>, Matrix3<f64>) {
    let p = par.full.pos;
    let jv = par.dp_dx.fixed_view::<3, 3>(0, 0).into_owned();
    let jw = euler_rate_matrix(p[4], p[5]) * par.dp_dx.fixed_view::<3, 3>(3, 0);
    (jv, jw)
}

/// `(robot, kinematics, parasitic solution, friction loads) => (Q_W, Q_f)` by virtual power
/// (docs/model.md §5, §7): Q_W = J_vᵀ F + J_ωᵀ M; Q_f = Σ_n J_q,nᵀ f_P + (J_ω,leg,nᵀ a_n) T_R +
/// (J_ω − J_ω,leg,n)ᵀ T_S.
pub fn generalized_forces_general(
    robot: &Robot,
    kin: &Kinematics,
    par: &Parasitic,
    f: &FrictionLoads,
) -> (Vector3<f64>, Vector3<f64>) {
    let (jv, jw) = platform_twist_jacobians_general(par);
    let qw = jv.transpose() * robot.load.force + jw.transpose() * robot.load.moment;
    let mut qf = Vector3::zeros();
    for n in 0..3 {
        let jw_l = leg_omega_jacobian(kin, n);
        qf += kin.jq.row(n).transpose() * f.prismatic[n];
        qf += jw_l.transpose() * kin.axes[n] * f.revolute[n];
        qf += (jw - jw_l).transpose() * f.spherical[n];
    }
    (qw, qf)
}

/// `(robot, task, state, guess, friction loads) => τ` (N) by Lagrange for any axes:
/// J_qᵀ τ = EL − Q_W − Q_f. Errors ([`Error::Infeasible`]): a failed parasitic solve (singular
/// parametrisation), a leg of zero length, cond J̃_q > [`JQ_COND_MAX`] (type II).
pub fn drive_forces_general(
    robot: &Robot,
    task: TaskCoordinates,
    state: &State,
    guess: [f64; 3],
    friction: &FrictionLoads,
) -> Result<Vector3<f64>> {
    let (kin, par) = inverse_kinematics_general(robot, task, state, guess)
        .map_err(|e| Error::Infeasible(e.to_string()))?;
    let lc = robot.geometry.characteristic_length();
    for (n, leg) in kin.legs.iter().enumerate() {
        crate::kinematics::check_length(n, leg.rho, crate::kinematics::MIN_LEG_LENGTH_REL * lc)
            .map_err(|e| Error::Infeasible(e.to_string()))?;
    }
    // Non-dimensionalise the angle columns of J_q by L_c.
    let mut jn = kin.jq;
    for (i, c) in task.0.iter().enumerate() {
        if c.is_angle() {
            let col = jn.column(i) / lc;
            jn.set_column(i, &col);
        }
    }
    let (_, cond) = jq_condition(&jn, 1.0);
    if cond.is_nan() || cond > JQ_COND_MAX {
        return Err(Error::Infeasible(format!(
            "type-II singularity: condition number {cond:.3e} of the non-dimensionalised J_q \
             exceeds {JQ_COND_MAX:.0e} (docs/model.md §4a)"
        )));
    }
    let el = euler_lagrange_general(robot, task, state, &par.full.pos);
    let (qw, qf) = generalized_forces_general(robot, &kin, &par, friction);
    match kin.jq.transpose().lu().solve(&(el - qw - qf)) {
        Some(t) if t.iter().all(|v| v.is_finite()) => Ok(t),
        _ => Err(Error::Infeasible(format!(
            "drive forces not finite (J_q condition {cond:.3e})"
        ))),
    }
}
