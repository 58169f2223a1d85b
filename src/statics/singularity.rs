//! Singularity diagnostics at a state (docs/model.md §4; paper §1–2): type I (a leg of zero length or
//! outside its stroke), type II (J_q singular: det and condition number of the
//! non-dimensionalised J̃_q, the leg lines' concurrency point, and the moment of the total
//! generalised force about it), constraint singularity (rank of the legs' constraint wrenches),
//! the uncontrolled twist ξ* with the actuators locked and the power of the total wrench on it,
//! the y-force self-stress, and the rank of the 42 × 42 Newton–Euler reaction system.
//!
//! Non-dimensionalisation (docs/model.md §4): L_c = `geometry.characteristic_length()` (platform
//! circumradius). J̃_q = J_q·diag(1, 1, 1/L_c) (the θ column, m/rad, divided by L_c), so
//! every entry is a dimensionless direction cosine. Screws: (ω; v/L_c) and (f; m/L_c), moments
//! about O2 ([`super::screw`]). Every threshold below is stated in those terms.

use super::mobility::{mobility_at, Mobility};
use super::screw::{Twist, Wrench, RANK_RTOL};
use crate::dynamics::lagrange::{euler_lagrange, load_generalized_force, JQ_COND_MAX};
use crate::dynamics::lagrange_general::{euler_lagrange_general, generalized_forces_general};
use crate::dynamics::newton_euler::{diagnose, inertial_wrench, SystemDiagnostics};
use crate::friction::FrictionLoads;
use crate::kinematics::parasitic::{Parasitic, ParasiticError};
use crate::kinematics::{
    check_length, check_stroke, inverse_kinematics, inverse_kinematics_general, Coordinate,
    Kinematics, State, TaskCoordinates,
};
use crate::model::Robot;
use nalgebra::{Matrix2, Matrix3, SMatrix, Vector2, Vector3};
use std::fmt::Write as _;

/// Type I: a leg with ρ_n ≤ `RHO_MIN_REL`·L_c has no direction (the pose is unreachable).
pub use crate::kinematics::MIN_LEG_LENGTH_REL as RHO_MIN_REL;
/// Type II when cond(J̃_q) = σ_max/σ_min exceeds this (same as
/// [`crate::dynamics::lagrange::JQ_COND_MAX`], which refuses drive forces there).
pub const TYPE_II_COND_MAX: f64 = JQ_COND_MAX;
/// Type II when |det J̃_q| (dimensionless) is below this.
pub const TYPE_II_DET_MIN: f64 = 1e-9;
/// Constraint singularity when σ_min/σ_max of the three legs' non-dimensional constraint
/// wrenches (rows (f; m/L_c), one unit wrench per leg) is below this (rank < 3).
pub const CONSTRAINT_RATIO_MIN: f64 = 1e-9;
/// The three leg lines (xz projection) are concurrent when each lies within
/// `CONCURRENCY_TOL`·L_c of their least-squares common point.
pub const CONCURRENCY_TOL: f64 = 1e-9;

/// Per-leg type-I status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegStatus {
    /// Leg length ρ_n, m.
    pub rho: f64,
    /// Drive input q_n = ρ_n − L_n, m.
    pub q: f64,
    /// ρ_n ≤ [`RHO_MIN_REL`]·L_c or not finite, or the state not finite
    /// ([`crate::kinematics::check_length`]).
    pub degenerate: bool,
    /// q_n outside `geometry.stroke` (false when no stroke is configured).
    pub out_of_stroke: bool,
    /// The stroke checked, [q_min, q_max] in m (`None`: none configured).
    pub stroke: Option<[f64; 2]>,
}

/// The three leg lines' common point in the xz plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Concurrency {
    /// The point (x, z), m (its y is irrelevant: the legs lie in planes y = const).
    pub point: Vector2<f64>,
    /// Largest distance of a leg line from the point, m.
    pub max_distance: f64,
}

/// Type-II (parallel) diagnostics (docs/model.md §4a).
#[derive(Debug, Clone, PartialEq)]
pub struct TypeII {
    /// J̃_q = J_q·diag(1, 1, 1/L_c), dimensionless.
    pub jq_nd: Matrix3<f64>,
    /// det J̃_q, dimensionless.
    pub det_nd: f64,
    /// Singular values of J̃_q, descending.
    pub singular_values: [f64; 3],
    /// cond J̃_q = σ_max/σ_min (∞ when σ_min = 0).
    pub cond: f64,
    /// The leg lines' concurrency point, if they meet in one point (within
    /// [`CONCURRENCY_TOL`]·L_c); `None` for three lines in general position or parallel lines.
    pub concurrency: Option<Concurrency>,
    /// The platform motion Ẋ that J_q cannot see (right singular vector of σ_min, mapped back
    /// to X units): normalised to θ̇ = −1 rad/s (ω = +ŷ) when it rotates, else |(ẋ, ż)| = 1 m/s.
    pub null_motion: Vector3<f64>,
    /// Instantaneous centre (x, z) of `null_motion` when it rotates, m.
    pub null_centre: Option<Vector2<f64>>,
    /// G = EL − Q_W (inertia + gravity − load), the generalised force the drives must supply
    /// through J_qᵀ τ = G, in the task coordinates: N for x, y, z, N·m for roll, pitch, yaw
    /// ([`task_units`]; N, N, N·m for the paper's x, z, θ).
    pub generalized_force: Vector3<f64>,
    /// G·null_motion: drive forces exist on a type-II pose only if this is 0. With the
    /// rotating normalisation it is the moment of the required wrench about the concurrency
    /// point, N·m (N for a translation); for general geometry (null motion of unit
    /// non-dimensional norm, 1 m/s) a power, W. Meaningful when `singular`.
    pub unbalanced: f64,
    /// cond > [`TYPE_II_COND_MAX`] or |det_nd| < [`TYPE_II_DET_MIN`].
    pub singular: bool,
}

/// Constraint-singularity diagnostics (docs/model.md §4b).
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintCheck {
    /// Rank of the three legs' constraint wrenches (threshold [`RANK_RTOL`]).
    pub rank: usize,
    /// Their non-dimensional singular values, N (unit wrenches), descending.
    pub singular_values: Vec<f64>,
    /// σ_min/σ_max.
    pub ratio: f64,
    /// ratio < [`CONSTRAINT_RATIO_MIN`] (or fewer than three wrenches).
    pub singular: bool,
}

/// The uncontrolled twist ξ* (actuators locked) and the power of the total wrench on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncontrolled {
    /// ξ* at O2, normalised as [`Mobility::uncontrolled`]: |ω| = 1 rad/s if it rotates.
    pub twist: Twist,
    /// Axis (direction, point in the fixed frame (m), pitch (m/rad)) when it rotates.
    pub axis: Option<(Vector3<f64>, Vector3<f64>, f64)>,
    /// Σ over the 7 bodies of (applied + inertial wrench)·(body twist), with the legs moving as
    /// ξ* forces them (actuators locked): gravity, the load and −(m a, I α + ω × I ω). In W for
    /// the normalised ξ*, i.e. N·m per rad/s of platform rotation (N per m/s for a
    /// translation). The legs can carry the total wrench only if this is 0.
    pub residual: f64,
}

/// A self-stress of the legs' constraint forces with the drive forces zero (docs/model.md §4b).
#[derive(Debug, Clone, PartialEq)]
pub struct SelfStress {
    /// Coefficients c_n of each leg's τ = 0 constraint force (a force through S_n with no
    /// component along u_n) with Σ c_n W_n = 0; normalised so the largest |c_n| is +1.
    pub coefficients: [f64; 3],
    /// The forces at S1, S2, S3 for that normalisation, N (the paper's robot: (F, −F/2, −F/2)
    /// along ŷ with F = 1).
    pub forces: [Vector3<f64>; 3],
    /// σ_min/σ_max of the 6 × 3 matrix of the three τ = 0 wrenches (≤ [`RANK_RTOL`]).
    pub ratio: f64,
}

/// Everything known about the singularities of a state.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularityReport {
    /// The state analysed, in the task coordinates `task`.
    pub state: State,
    /// The task coordinates of `state` (Part I: x, z, θ).
    pub task: TaskCoordinates,
    /// General geometry (docs/model.md §10): the solved full pose p = (x, y, z, roll, pitch,
    /// yaw), m and rad; `None` on the paper family's closed-form path or when the parasitic
    /// solve failed.
    pub full: Option<[f64; 6]>,
    /// The parasitic solve failed: the task coordinates do not fix the pose here (a singular
    /// parametrisation) or Newton did not converge. Then nothing else is analysed.
    pub parametrisation: Option<ParasiticError>,
    /// L_c, m.
    pub characteristic_length: f64,
    /// Per-leg type-I status.
    pub legs: [LegStatus; 3],
    /// Any leg degenerate or out of stroke.
    pub type_i: bool,
    /// Type-II diagnostics; `None` when a leg is degenerate (J_q undefined).
    pub type_ii: Option<TypeII>,
    /// Screw-theory mobility; `None` when a leg is degenerate.
    pub mobility: Option<Mobility>,
    /// Constraint rank check; `None` when a leg is degenerate.
    pub constraint: Option<ConstraintCheck>,
    /// ξ* and its residual, if the actuators-locked constraint rank is below 6.
    pub uncontrolled: Option<Uncontrolled>,
    /// The τ = 0 self-stress, if one exists.
    pub self_stress: Option<SelfStress>,
    /// Rank and conditioning of the 42 × 42 Newton–Euler reaction system
    /// ([`crate::dynamics::newton_euler::diagnose`]); `None` when a leg is degenerate.
    pub reaction_system: Option<SystemDiagnostics>,
}

/// `task coordinates => (units of G, units of Ẋ)` per coordinate: N and m/s for x, y, z;
/// N·m and rad/s for roll, pitch, yaw (θ).
pub fn task_units(task: TaskCoordinates) -> ([&'static str; 3], [&'static str; 3]) {
    let angle = task.0.map(|c| c.is_angle());
    (
        angle.map(|a| if a { "N·m" } else { "N" }),
        angle.map(|a| if a { "rad/s" } else { "m/s" }),
    )
}

/// `(leg lines R_n + t u_n in xz) => common point`: least squares over the lines' normals
/// n_n: (Σ n nᵀ) P = Σ n nᵀ R_n, then the largest distance |n_n·(P − R_n)|. `None` when the
/// normal matrix is singular (parallel lines) relative to its scale.
pub fn concurrency_point(robot: &Robot, kin: &Kinematics) -> Option<Concurrency> {
    let mut a = Matrix2::zeros();
    let mut b = Vector2::zeros();
    let mut normals = [Vector2::zeros(); 3];
    let mut pts = [Vector2::zeros(); 3];
    for n in 0..3 {
        let u = kin.legs[n].u;
        let nn = Vector2::new(-u.z, u.x);
        let r = robot.geometry.base_joints[n];
        let p = Vector2::new(r.x, r.z);
        a += nn * nn.transpose();
        b += nn * nn.dot(&p);
        normals[n] = nn;
        pts[n] = p;
    }
    // a has trace 3 for unit normals; parallel lines make it rank 1.
    let det = a.determinant();
    if det.is_nan() || det.abs() <= 1e-12 {
        return None;
    }
    let p = a.lu().solve(&b)?;
    let max_distance = (0..3)
        .map(|n| normals[n].dot(&(p - pts[n])).abs())
        .fold(0.0, f64::max);
    Some(Concurrency {
        point: p,
        max_distance,
    })
}

/// `(robot, kinematics, platform twist at O2) => [(v_G, ω); 7]`: the velocity of each body's
/// COM and its angular velocity when the platform moves with twist ξ (the legs follow through
/// their R and P joints): platform v_G = v_O2 + ω × (G − O2); leg n: v_S = v_O2 + ω × r_n,
/// q̇ = u·v_S, ω_leg = u × v_S/ρ; base v = ω_leg × p u; rod v = q̇ u + ω_leg × (ρ − m) u.
/// Order: platform, bases 1–3, rods 1–3. With ξ reciprocal to the locked-leg wrenches, q̇ = 0.
pub fn body_twists(
    robot: &Robot,
    kin: &Kinematics,
    xi: &Twist,
) -> [(Vector3<f64>, Vector3<f64>); 7] {
    let mut out = [(Vector3::zeros(), Vector3::zeros()); 7];
    out[0] = (xi.v + xi.w.cross(&(kin.platform.pos - kin.o2)), xi.w);
    for n in 0..3 {
        let leg = &kin.legs[n];
        let vs = xi.v + xi.w.cross(&leg.r);
        let qd = leg.u.dot(&vs);
        let wl = leg.u.cross(&vs) / leg.rho;
        out[1 + n] = (wl.cross(&(robot.base.com_offset * leg.u)), wl);
        out[4 + n] = (
            qd * leg.u + wl.cross(&((leg.rho - robot.rod.com_offset) * leg.u)),
            wl,
        );
    }
    out
}

/// `(robot, kinematics, platform twist ξ) => P`: the power (W) of the applied and inertial
/// wrenches on the body twists of [`body_twists`]: P = Σ_b (m g − m a)·v_G + (−(Iα + ω × Iω))·ω
/// plus the load (F at O2, M) on the platform: F·v_O2 + M·ω. For ξ the twist of Ẋ = e_i (legs
/// free) this is −(EL − Q_W)_i (virtual power, docs/model.md §5).
pub fn wrench_power(robot: &Robot, kin: &Kinematics, xi: &Twist) -> f64 {
    let tw = body_twists(robot, kin, xi);
    let g = robot.gravity;
    let mut p = 0.0;
    let (f, m) = inertial_wrench(
        robot.platform.mass,
        &robot.platform.inertia,
        &kin.platform,
        &g,
    );
    p -= f.dot(&tw[0].0) + m.dot(&tw[0].1);
    for n in 0..3 {
        let leg = &kin.legs[n];
        let (f, m) = inertial_wrench(robot.base.mass, &robot.base.inertia, &leg.base, &g);
        p -= f.dot(&tw[1 + n].0) + m.dot(&tw[1 + n].1);
        let (f, m) = inertial_wrench(robot.rod.mass, &robot.rod.inertia, &leg.rod, &g);
        p -= f.dot(&tw[4 + n].0) + m.dot(&tw[4 + n].1);
    }
    p += robot.load.force.dot(&xi.v) + robot.load.moment.dot(&xi.w);
    p
}

/// `(robot, kinematics) => TypeII`: J̃_q = J_q·diag(1, 1, 1/L_c); det, SVD, cond; the null
/// motion Ẋ = diag(1, 1, 1/L_c)·v_min; the concurrency point; G = EL − Q_W
/// (`euler_lagrange` − `load_generalized_force`) and G·Ẋ_null.
pub fn type_ii(robot: &Robot, kin: &Kinematics) -> TypeII {
    let lc = robot.geometry.characteristic_length();
    let mut jn = kin.jq;
    let c = jn.column(2) / lc;
    jn.set_column(2, &c);
    let det_nd = jn.determinant();
    let svd = nalgebra::linalg::SVD::try_new(jn, false, true, f64::EPSILON, 1000);
    let (sv, vmin) = match svd {
        Some(s) => {
            let vt = s.v_t.unwrap_or_else(Matrix3::identity);
            (
                [
                    s.singular_values[0],
                    s.singular_values[1],
                    s.singular_values[2],
                ],
                vt.row(2).transpose(),
            )
        }
        None => ([f64::NAN; 3], Vector3::new(f64::NAN, f64::NAN, f64::NAN)),
    };
    let cond = if sv[2] > 0.0 {
        sv[0] / sv[2]
    } else {
        f64::INFINITY
    };
    let mut xd = Vector3::new(vmin[0], vmin[1], vmin[2] / lc);
    let planar = Vector2::new(xd[0], xd[1]).norm();
    let null_centre = if xd[2].abs() * lc > RANK_RTOL * planar && xd[2] != 0.0 {
        xd /= -xd[2];
        // ω = ŷ: v_O2 = ŷ × (O2 − P) = (−Δz, 0, Δx) with Δ = P − O2 ⇒ Δx = ż, Δz = −ẋ.
        Some(Vector2::new(kin.o2.x + xd[1], kin.o2.z - xd[0]))
    } else {
        if planar > 0.0 {
            xd /= planar;
        }
        None
    };
    let g = euler_lagrange(robot, &kin.state) - load_generalized_force(robot);
    // NaN counts as singular.
    let singular = cond.is_nan()
        || cond > TYPE_II_COND_MAX
        || det_nd.is_nan()
        || det_nd.abs() < TYPE_II_DET_MIN;
    TypeII {
        jq_nd: jn,
        det_nd,
        singular_values: sv,
        cond,
        concurrency: concurrency_point(robot, kin)
            .filter(|c| c.max_distance <= CONCURRENCY_TOL * lc),
        null_motion: xd,
        null_centre,
        generalized_force: g,
        unbalanced: g.dot(&xd),
        singular,
    }
}

/// `(robot, kinematics, task coordinates, parasitic solution) => TypeII` for any revolute axes
/// (docs/model.md §10): J̃_q = J_q with the angle columns divided by L_c; det, SVD, cond; the
/// null motion Ẋ (right singular vector of σ_min mapped back to task units, normalised to a unit
/// non-dimensional norm); G = EL − Q_W from the general Lagrange equations and G·Ẋ_null. No
/// concurrency point or instantaneous centre (the legs are not coplanar in general).
pub fn type_ii_general(
    robot: &Robot,
    kin: &Kinematics,
    task: TaskCoordinates,
    par: &Parasitic,
) -> TypeII {
    let lc = robot.geometry.characteristic_length();
    let scale = Vector3::from_fn(|i, _| if task.0[i].is_angle() { 1.0 / lc } else { 1.0 });
    let mut jn = kin.jq;
    for i in 0..3 {
        let c = jn.column(i) * scale[i];
        jn.set_column(i, &c);
    }
    let det_nd = jn.determinant();
    let (sv, vmin) = match nalgebra::linalg::SVD::try_new(jn, false, true, f64::EPSILON, 1000) {
        Some(s) => (
            [
                s.singular_values[0],
                s.singular_values[1],
                s.singular_values[2],
            ],
            s.v_t.unwrap_or_else(Matrix3::identity).row(2).transpose(),
        ),
        None => ([f64::NAN; 3], Vector3::new(f64::NAN, f64::NAN, f64::NAN)),
    };
    let cond = if sv[2] > 0.0 {
        sv[0] / sv[2]
    } else {
        f64::INFINITY
    };
    let xd = vmin.component_mul(&scale);
    let el = euler_lagrange_general(robot, task, &kin.state, &par.full.pos);
    let (qw, _) = generalized_forces_general(robot, kin, par, &FrictionLoads::zero());
    let g = el - qw;
    let singular = cond.is_nan()
        || cond > TYPE_II_COND_MAX
        || det_nd.is_nan()
        || det_nd.abs() < TYPE_II_DET_MIN;
    TypeII {
        jq_nd: jn,
        det_nd,
        singular_values: sv,
        cond,
        concurrency: None,
        null_motion: xd,
        null_centre: None,
        generalized_force: g,
        unbalanced: g.dot(&xd),
        singular,
    }
}

/// `(robot, kinematics) => SelfStress`: each leg's τ = 0 constraint force (the combination of
/// its two locked wrenches with no force along u_n), then the null space of the 6 × 3 matrix of
/// those three wrenches (non-dimensional) by SVD; `None` when σ_min/σ_max > [`RANK_RTOL`].
fn self_stress(m: &Mobility, kin: &Kinematics) -> Option<SelfStress> {
    let lc = m.characteristic_length;
    let mut a = SMatrix::<f64, 6, 3>::zeros();
    let mut ws = [Wrench::couple(Vector3::zeros()); 3];
    for (n, wn) in ws.iter_mut().enumerate() {
        let lw = &m.legs[n].locked_wrenches;
        if lw.len() != 2 {
            return None;
        }
        let u = kin.legs[n].u;
        let (fa, fb) = (lw[0].f.dot(&u), lw[1].f.dot(&u));
        let w = lw[0].scale(fb).add(&lw[1].scale(-fa));
        let nrm = w.nd_norm(lc);
        if nrm.is_nan() || nrm <= 0.0 {
            return None;
        }
        // Sign: the force's largest component positive, so that the coefficients carry the
        // signs of the forces (paper's robot: (F, −F/2, −F/2) along +ŷ).
        let imax = w.f.iamax();
        let sign = if w.f[imax] < 0.0 { -1.0 } else { 1.0 };
        *wn = w.scale(sign / nrm);
        a.set_column(n, &wn.to_nd(lc));
    }
    let svd = nalgebra::linalg::SVD::try_new(a, false, true, f64::EPSILON, 1000)?;
    let ratio = svd.singular_values[2] / svd.singular_values[0];
    if ratio.is_nan() || ratio > RANK_RTOL {
        return None;
    }
    let c = svd.v_t?.row(2).transpose();
    let imax = c.iamax();
    let c = c / c[imax];
    // Forces at S_n: the wrenches are pure forces through S_n, so f is the force there.
    Some(SelfStress {
        coefficients: [c[0], c[1], c[2]],
        forces: std::array::from_fn(|n| ws[n].f * c[n]),
        ratio,
    })
}

/// `(robot, X, Ẋ, Ẍ) => SingularityReport`: inverse kinematics, then type I, type II,
/// mobility (constraint rank, ξ*), ξ* residual, self-stress and the reaction-system rank.
/// Never panics; a non-finite state is reported as type I (degenerate legs).
/// The state is in the robot's task coordinates; a general robot's parasitic solve starts from
/// its configured guess ([`analyse_from`]).
pub fn analyse(robot: &Robot, state: &State) -> SingularityReport {
    analyse_from(robot, state, robot.parasitic_guess())
}

/// As [`analyse`], with the start of the parasitic solve given (continuation along a
/// trajectory; ignored for the paper's family). A general robot (docs/model.md §10): the
/// general inverse kinematics, then the same checks with J̃_q's angle columns divided by L_c and
/// G from the general Lagrange equations; a failed parasitic solve is reported as a singular
/// parametrisation.
pub fn analyse_from(robot: &Robot, state: &State, guess: [f64; 3]) -> SingularityReport {
    if robot.is_paper_family() {
        let kin = inverse_kinematics(robot, state);
        return analyse_kinematics(robot, &kin);
    }
    let task = robot.task_coordinates();
    match inverse_kinematics_general(robot, task, state, guess) {
        Ok((kin, par)) => analyse_parts(robot, &kin, task, Some(&par)),
        Err(e) => {
            let leg = LegStatus {
                rho: f64::NAN,
                q: f64::NAN,
                degenerate: false,
                out_of_stroke: false,
                stroke: robot.geometry.stroke,
            };
            SingularityReport {
                state: *state,
                task,
                full: None,
                parametrisation: Some(e),
                characteristic_length: robot.geometry.characteristic_length(),
                legs: [leg; 3],
                type_i: false,
                type_ii: None,
                mobility: None,
                constraint: None,
                uncontrolled: None,
                self_stress: None,
                reaction_system: None,
            }
        }
    }
}

/// As [`analyse`], from the paper family's kinematics already computed (task x, z, θ).
pub fn analyse_kinematics(robot: &Robot, kin: &Kinematics) -> SingularityReport {
    analyse_parts(robot, kin, TaskCoordinates::PAPER, None)
}

/// `(robot, kinematics, task coordinates, parasitic solution of a general robot) => report`.
fn analyse_parts(
    robot: &Robot,
    kin: &Kinematics,
    task: TaskCoordinates,
    par: Option<&Parasitic>,
) -> SingularityReport {
    let lc = robot.geometry.characteristic_length();
    let finite = kin
        .state
        .pos
        .iter()
        .chain(kin.state.vel.iter())
        .chain(kin.state.acc.iter())
        .all(|v| v.is_finite());
    let legs: [LegStatus; 3] = std::array::from_fn(|n| {
        let l = &kin.legs[n];
        let degenerate = !finite || check_length(n, l.rho, RHO_MIN_REL * lc).is_err();
        let out_of_stroke = check_stroke(n, l.q, robot.geometry.stroke).is_err();
        LegStatus {
            rho: l.rho,
            q: l.q,
            degenerate,
            out_of_stroke,
            stroke: robot.geometry.stroke,
        }
    });
    let type_i = legs.iter().any(|l| l.degenerate || l.out_of_stroke);
    let mut report = SingularityReport {
        state: kin.state,
        task,
        full: par.map(|p| p.full.pos),
        parametrisation: None,
        characteristic_length: lc,
        legs,
        type_i,
        type_ii: None,
        mobility: None,
        constraint: None,
        uncontrolled: None,
        self_stress: None,
        reaction_system: None,
    };
    if legs.iter().any(|l| l.degenerate) {
        return report;
    }
    report.type_ii = Some(match par {
        None => type_ii(robot, kin),
        Some(p) => type_ii_general(robot, kin, task, p),
    });
    let Some(m) = mobility_at(robot, kin) else {
        return report;
    };
    let rows: Vec<_> = m
        .legs
        .iter()
        .flat_map(|l| l.constraint_wrenches.iter().map(|w| w.to_nd(lc)))
        .collect();
    if let Some(ns) = super::screw::null_space(&rows) {
        let ratio = ns.ratio();
        report.constraint = Some(ConstraintCheck {
            rank: m.constraint_rank,
            singular_values: ns.values().to_vec(),
            ratio,
            singular: rows.len() < 3 || ratio.is_nan() || ratio < CONSTRAINT_RATIO_MIN,
        });
    }
    report.uncontrolled = m.uncontrolled.map(|t| Uncontrolled {
        twist: t,
        axis: t.axis(lc).map(|(d, p, h)| (d, kin.o2 + p, h)),
        residual: wrench_power(robot, kin, &t),
    });
    report.self_stress = self_stress(&m, kin);
    report.mobility = Some(m);
    report.reaction_system = Some(diagnose(robot, kin));
    report
}

impl SingularityReport {
    /// True when any singularity is flagged: type I, type II, constraint singularity, or an
    /// uncontrolled twist with the actuators locked.
    pub fn is_singular(&self) -> bool {
        self.parametrisation.is_some()
            || self.type_i
            || self.type_ii.as_ref().is_none_or(|t| t.singular)
            || self.constraint.as_ref().is_none_or(|c| c.singular)
            || self.uncontrolled.is_some()
    }

    /// Distance from singularity, dimensionless, smaller is worse: −1 for type I, else the
    /// smallest of σ_min/σ_max of J̃_q, of the constraint wrenches and of the locked wrenches.
    pub fn margin(&self) -> f64 {
        if self.type_i {
            return -1.0;
        }
        if self.parametrisation.is_some() {
            return 0.0;
        }
        let mut m = f64::INFINITY;
        if let Some(t) = &self.type_ii {
            m = m.min(t.singular_values[2] / t.singular_values[0]);
        }
        if let Some(c) = &self.constraint {
            m = m.min(c.ratio);
        }
        if let Some(mb) = &self.mobility {
            if let (Some(a), Some(b)) = (
                mb.locked_singular_values.first(),
                mb.locked_singular_values.last(),
            ) {
                m = m.min(b / a);
            }
        }
        if m.is_nan() {
            -1.0
        } else {
            m
        }
    }

    /// One line: pose, margin and the flags.
    pub fn summary(&self) -> String {
        let mut flags = Vec::new();
        if let Some(e) = &self.parametrisation {
            flags.push(e.to_string());
        }
        if self.type_i {
            flags.push("type I".to_string());
        }
        if let Some(t) = &self.type_ii {
            if t.singular {
                flags.push(format!(
                    "type II (cond {:.2e}, G·ξ {:.3})",
                    t.cond, t.unbalanced
                ));
            }
        }
        if let Some(c) = &self.constraint {
            if c.singular {
                flags.push(format!(
                    "constraint (rank {}, σmin/σmax {:.2e})",
                    c.rank, c.ratio
                ));
            }
        }
        if let Some(u) = &self.uncontrolled {
            flags.push(format!("ξ* residual {:.3}", u.residual));
        }
        format!(
            "{}: margin {:.3e}; {}",
            self.pose_text(),
            self.margin(),
            if flags.is_empty() {
                "regular".to_string()
            } else {
                flags.join(", ")
            }
        )
    }

    /// A readable multi-line report with every number and threshold.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let lc = self.characteristic_length;
        let _ = writeln!(
            s,
            "pose {} (L_c = {:.6} m, moments about O2)",
            self.pose_text(),
            lc
        );
        if let Some(f) = &self.full {
            let _ = writeln!(
                s,
                "  full pose (parasitic coordinates solved): x = {:.6} m, y = {:.6} m, z = {:.6} m, roll = {:.4}°, pitch = {:.4}°, yaw = {:.4}°",
                f[0],
                f[1],
                f[2],
                f[3].to_degrees(),
                f[4].to_degrees(),
                f[5].to_degrees()
            );
        }
        if let Some(e) = &self.parametrisation {
            let _ = writeln!(s, "  parametrisation: SINGULAR: {e}");
            return s;
        }
        let _ = writeln!(
            s,
            "  legs: ρ = ({:.6}, {:.6}, {:.6}) m, q = ({:.6}, {:.6}, {:.6}) m",
            self.legs[0].rho,
            self.legs[1].rho,
            self.legs[2].rho,
            self.legs[0].q,
            self.legs[1].q,
            self.legs[2].q
        );
        let _ = writeln!(
            s,
            "  type I: {} (degenerate when ρ ≤ {:.0e}·L_c; stroke checked when configured)",
            if self.type_i {
                let bad: Vec<String> = self
                    .legs
                    .iter()
                    .enumerate()
                    .filter(|(_, l)| l.degenerate || l.out_of_stroke)
                    .map(|(n, l)| match (l.degenerate, l.stroke) {
                        (true, _) => format!("leg {} of zero length / undefined", n + 1),
                        (false, Some([lo, hi])) => format!(
                            "leg {} outside its stroke (q = {:.6} m, stroke [{lo}, {hi}] m)",
                            n + 1,
                            l.q
                        ),
                        (false, None) => format!("leg {} outside its stroke", n + 1),
                    })
                    .collect();
                format!("SINGULAR: {}", bad.join(", "))
            } else {
                "no".to_string()
            },
            RHO_MIN_REL
        );
        if let Some(t) = &self.type_ii {
            let _ = writeln!(
                s,
                "  type II: det J̃_q = {:.3e}, cond J̃_q = {:.3e}, σ(J̃_q) = ({:.4e}, {:.4e}, {:.4e}) (J̃_q = {}): {} (thresholds cond > {:.0e} or |det| < {:.0e})",
                t.det_nd,
                t.cond,
                t.singular_values[0],
                t.singular_values[1],
                t.singular_values[2],
                if self.task.is_paper() {
                    "J_q·diag(1,1,1/L_c)".to_string()
                } else {
                    format!("J_q in {} with the angle columns / L_c", self.task.names())
                },
                if t.singular { "SINGULAR" } else { "regular" },
                TYPE_II_COND_MAX,
                TYPE_II_DET_MIN
            );
            if let Some(c) = &t.concurrency {
                let _ = writeln!(
                    s,
                    "    leg lines concurrent at (x, z) = ({:.6}, {:.6}) m (largest line distance {:.2e} m)",
                    c.point.x, c.point.y, c.max_distance
                );
            }
            if t.singular {
                let (fu, vu) = task_units(self.task);
                let _ = writeln!(
                    s,
                    "    G = EL − Q_W = ({:.4} {}, {:.4} {}, {:.4} {}); uncontrolled Ẋ = ({:.6} {}, {:.6} {}, {:.6} {}) (task coordinates {})",
                    t.generalized_force[0],
                    fu[0],
                    t.generalized_force[1],
                    fu[1],
                    t.generalized_force[2],
                    fu[2],
                    t.null_motion[0],
                    vu[0],
                    t.null_motion[1],
                    vu[1],
                    t.null_motion[2],
                    vu[2],
                    self.task.names()
                );
                match t.null_centre {
                    None if !self.task.is_paper() => {
                        let _ = writeln!(
                            s,
                            "    power of G on the uncontrolled motion (non-dimensional |Ẋ| = 1 m/s): {:.4} W — drive forces exist only if it is 0",
                            t.unbalanced
                        );
                    }
                    Some(c) => {
                        let _ = writeln!(
                            s,
                            "    moment of G about the instantaneous centre ({:.6}, {:.6}) m: {:.4} N·m — drive forces exist only if it is 0",
                            c.x, c.y, t.unbalanced
                        );
                    }
                    None => {
                        let _ = writeln!(
                            s,
                            "    force of G along the uncontrolled translation: {:.4} N — drive forces exist only if it is 0",
                            t.unbalanced
                        );
                    }
                }
            }
        }
        if let Some(c) = &self.constraint {
            let sv: Vec<String> = c
                .singular_values
                .iter()
                .map(|v| format!("{v:.4e}"))
                .collect();
            let _ = writeln!(
                s,
                "  constraint: rank {} of 3, σ = ({}) (unit wrenches (f; m/L_c)), σ_min/σ_max = {:.3e}: {} (threshold {:.0e})",
                c.rank,
                sv.join(", "),
                c.ratio,
                if c.singular { "SINGULAR" } else { "regular" },
                CONSTRAINT_RATIO_MIN
            );
        }
        if let Some(m) = &self.mobility {
            let fr: Vec<String> = m.freedoms.iter().map(|f| f.to_string()).collect();
            let _ = writeln!(
                s,
                "  platform freedoms ({}): {}",
                m.freedoms.len(),
                fr.join("; ")
            );
            let sv: Vec<String> = m
                .locked_singular_values
                .iter()
                .map(|v| format!("{v:.3e}"))
                .collect();
            let _ = writeln!(
                s,
                "  actuators locked: constraint rank {} of 6, σ = ({}) (rank threshold {:.0e}·σ_max)",
                m.locked_rank,
                sv.join(", "),
                RANK_RTOL
            );
        }
        match &self.uncontrolled {
            Some(u) => {
                let _ = writeln!(
                    s,
                    "    uncontrolled twist ξ* at O2: ω = ({:.6}, {:.6}, {:.6}) rad/s, v_O2 = ({:.6}, {:.6}, {:.6}) m/s",
                    u.twist.w.x, u.twist.w.y, u.twist.w.z, u.twist.v.x, u.twist.v.y, u.twist.v.z
                );
                if let Some((d, pt, h)) = u.axis {
                    let _ = writeln!(
                        s,
                        "    ξ* axis along ({:.6}, {:.6}, {:.6}) through ({:.6}, {:.6}, {:.6}) m, pitch {:.3e} m/rad",
                        d.x, d.y, d.z, pt.x, pt.y, pt.z, h
                    );
                }
                let _ = writeln!(
                    s,
                    "    power of gravity + load + inertia on ξ* (|ω| = 1 rad/s): {:.4} W (N·m per rad/s) — the legs carry the total wrench only if it is 0",
                    u.residual
                );
            }
            None => {
                if self.mobility.is_some() {
                    let _ = writeln!(s, "    no uncontrolled twist");
                }
            }
        }
        if let Some(ss) = &self.self_stress {
            let _ = writeln!(
                s,
                "  self-stress with τ = 0: forces at S1, S2, S3 = ({:.4}, {:.4}, {:.4}), ({:.4}, {:.4}, {:.4}), ({:.4}, {:.4}, {:.4}) × F (σ_min/σ_max {:.2e}); the reactions (and the friction normals) are indeterminate by it",
                ss.forces[0].x,
                ss.forces[0].y,
                ss.forces[0].z,
                ss.forces[1].x,
                ss.forces[1].y,
                ss.forces[1].z,
                ss.forces[2].x,
                ss.forces[2].y,
                ss.forces[2].z,
                ss.ratio
            );
        }
        if let Some(r) = &self.reaction_system {
            let _ = writeln!(
                s,
                "  reaction system (42 × 42 Newton–Euler): rank {}, σ_min/σ_max = {:.3e}, self-stress dimension {}, unbalanced {:.4e} N ({:.3e} of |b|)",
                r.rank, r.sigma_min_rel, r.self_stress, r.unbalanced, r.unbalanced_rel
            );
        }
        s
    }
}

impl SingularityReport {
    /// The analysed task coordinates as text: `x = … m, z = … m, θ = …°` for the paper's, else
    /// each task coordinate by name (lengths in m, angles in degrees).
    pub fn pose_text(&self) -> String {
        let p = self.state.pos;
        if self.task.is_paper() {
            return format!(
                "x = {:.6} m, z = {:.6} m, θ = {:.4}°",
                p[0],
                p[1],
                p[2].to_degrees()
            );
        }
        let parts: Vec<String> = self
            .task
            .0
            .iter()
            .enumerate()
            .map(|(i, c)| match c {
                Coordinate::Theta => format!("θ = {:.4}°", p[i].to_degrees()),
                c if c.is_angle() => format!("{} = {:.4}°", c.name(), p[i].to_degrees()),
                c => format!("{} = {:.6} m", c.name(), p[i]),
            })
            .collect();
        parts.join(", ")
    }
}

impl std::fmt::Display for SingularityReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.render())
    }
}

/// `reports => indices`, worst first: ascending [`SingularityReport::margin`], ties broken by
/// the larger |type-II unbalanced|, then by the larger |ξ* residual|, then by index.
pub fn worst_first(reports: &[SingularityReport]) -> Vec<usize> {
    let key = |r: &SingularityReport| {
        (
            r.margin(),
            -r.type_ii
                .as_ref()
                .filter(|t| t.singular)
                .map_or(0.0, |t| t.unbalanced.abs()),
            -r.uncontrolled.as_ref().map_or(0.0, |u| u.residual.abs()),
        )
    };
    let mut idx: Vec<usize> = (0..reports.len()).collect();
    idx.sort_by(|&a, &b| {
        let (ka, kb) = (key(&reports[a]), key(&reports[b]));
        ka.0.total_cmp(&kb.0)
            .then(ka.1.total_cmp(&kb.1))
            .then(ka.2.total_cmp(&kb.2))
            .then(a.cmp(&b))
    });
    idx
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;
    use crate::model::presets::preset;
    use std::f64::consts::FRAC_PI_2;

    /// The robot's harmonic trajectory (the paper's eq. 29 for the presets) at time t.
    fn paper_state(robot: &Robot, t: f64) -> State {
        crate::trajectory::state_at(robot, t).expect("harmonic trajectory")
    }

    #[test]
    fn generalised_force_units_follow_the_task_coordinates() {
        // The textbook 3-RPS has task (z, roll, pitch): G in N, N·m, N·m and Ẋ in m/s, rad/s,
        // rad/s; the paper's (x, z, θ) keeps N, N, N·m.
        let robot = preset("tsai-3rps").unwrap();
        let task = robot.task_coordinates();
        assert_eq!(
            task_units(task),
            (["N", "N·m", "N·m"], ["m/s", "rad/s", "rad/s"])
        );
        let paper = preset("zhang2018-regular").unwrap().task_coordinates();
        assert_eq!(
            task_units(paper),
            (["N", "N", "N·m"], ["m/s", "m/s", "rad/s"])
        );
        let st = crate::trajectory::state_at(&robot, 0.0).unwrap();
        let mut r = analyse(&robot, &st);
        // Render the singular branch of a regular report: the labels are what is tested.
        r.type_ii.as_mut().unwrap().singular = true;
        let text = r.render();
        let line = text.lines().find(|l| l.contains("G = EL − Q_W")).unwrap();
        let g = &line[..line.find(';').unwrap()];
        assert_eq!(g.matches(" N·m").count(), 2, "{line}");
        assert_eq!(g.matches(" N,").count(), 1, "{line}");
        assert!(line.contains("rad/s, ") && line.contains("(task coordinates z,roll,pitch)"));
        assert!(
            text.contains("power of G on the uncontrolled motion"),
            "{text}"
        );
    }

    #[test]
    fn virtual_power_matches_lagrange() {
        // For Ẋ = e_i with the legs free, the power of applied + inertial wrenches is
        // −(EL − Q_W)_i: an independent check of body_twists/wrench_power against Lagrange.
        for name in ["zhang2018-regular", "zhang2018"] {
            let robot = preset(name).unwrap();
            for &t in &[0.0, 0.17, 0.5, 0.83] {
                let st = paper_state(&robot, t);
                let kin = inverse_kinematics(&robot, &st);
                let g = euler_lagrange(&robot, &st) - load_generalized_force(&robot);
                for i in 0..3 {
                    let mut e = Vector3::zeros();
                    e[i] = 1.0;
                    let xi = Twist {
                        w: Vector3::new(0.0, -e[2], 0.0),
                        v: Vector3::new(e[0], 0.0, e[1]),
                    };
                    let p = wrench_power(&robot, &kin, &xi);
                    assert!(
                        (p + g[i]).abs() < 1e-9 * g.norm().max(1.0),
                        "{name} t={t} i={i}: {p} vs {}",
                        -g[i]
                    );
                }
            }
        }
    }

    #[test]
    fn paper_case_singular_with_expected_moment() {
        for name in ["zhang2018", "zhang2018-load-b"] {
            let robot = preset(name).unwrap();
            for k in 0..=20 {
                let t = k as f64 / 20.0;
                let r = analyse(&robot, &paper_state(&robot, t));
                assert!(r.is_singular());
                let t2 = r.type_ii.as_ref().unwrap();
                assert!(t2.singular);
                let m = t2.unbalanced.abs();
                // docs/model.md §4a says "54–56 N·m"; measured 53.69–55.81 (the inertia/gravity part
                // is ±0.95 N·m on top of the load's 54.25–55.25 N·m).
                assert!((53.5..=56.0).contains(&m), "{name} t={t}: moment {m}");
                let c = r.constraint.as_ref().unwrap();
                assert_eq!(c.rank, 2);
                assert!(c.singular);
                // ξ* is the rotation about the concurrency point: its residual is −G·ξ.
                let u = r.uncontrolled.as_ref().unwrap();
                assert!(
                    (u.residual + t2.unbalanced).abs() < 1e-9 * m,
                    "{} vs {}",
                    u.residual,
                    t2.unbalanced
                );
                // Self-stress (F, −F/2, −F/2) along ŷ.
                let ss = r.self_stress.as_ref().unwrap();
                assert!((ss.coefficients[0] - 1.0).abs() < 1e-9);
                for (n, want) in [(0usize, 1.0f64), (1, -0.5), (2, -0.5)] {
                    let f = ss.forces[n];
                    assert!((f.y - want).abs() < 1e-9 && Vector2::new(f.x, f.z).norm() < 1e-9);
                }
                let rs = r.reaction_system.as_ref().unwrap();
                assert_eq!(rs.rank, 41);
            }
        }
    }

    #[test]
    fn load_part_of_moment_is_load_moment_about_concurrency_point() {
        // G·ξ (ω = +ŷ about C) = (EL part) − (moment of the load about C along y), with
        // C = (l/(l−k))·(x, z): a closed form for the load part, and a bound on the rest.
        let robot = preset("zhang2018").unwrap();
        let mut unloaded = robot.clone();
        unloaded.load.force = Vector3::zeros();
        unloaded.load.moment = Vector3::zeros();
        let s = 0.45 / (0.45 - 0.15);
        for k in 0..=12 {
            let st = paper_state(&robot, k as f64 / 12.0);
            let total = type_ii(&robot, &inverse_kinematics(&robot, &st)).unbalanced;
            let rest = type_ii(&unloaded, &inverse_kinematics(&unloaded, &st)).unbalanced;
            let (x, z) = (st.pos[0], st.pos[1]);
            let a = Vector3::new(x - s * x, 0.0, z - s * z); // O2 − C
            let f = robot.load.force;
            let m_c = robot.load.moment.y + (a.z * f.x - a.x * f.z);
            assert!((total - rest + m_c).abs() < 1e-9, "{total} {rest} {m_c}");
            assert!(rest.abs() < 1.0, "inertia + gravity part {rest}");
        }
    }

    #[test]
    fn uncontrolled_twist_is_admissible_with_locked_actuators() {
        // Off θ = 90° ξ* mixes roll and in-plane motion; the legs must follow it through R only:
        // every ball centre moves ⟂ u_n (q̇ = 0) and ⟂ ŷ (the R axis); base and rod turn
        // together about ŷ.
        let robot = preset("zhang2018").unwrap();
        let st = State {
            pos: Vector3::new(0.01, 0.5, 65f64.to_radians()),
            vel: Vector3::new(0.02, -0.01, 0.3),
            acc: Vector3::new(-0.1, 0.2, 0.5),
        };
        let kin = inverse_kinematics(&robot, &st);
        let r = analyse_kinematics(&robot, &kin);
        let u = r.uncontrolled.as_ref().unwrap();
        assert!((u.twist.w.norm() - 1.0).abs() < 1e-12);
        assert!(
            u.twist.w.x.abs() > 1e-3,
            "roll component expected: {:?}",
            u.twist.w
        );
        for leg in &kin.legs {
            let vs = u.twist.v + u.twist.w.cross(&leg.r);
            assert!(leg.u.dot(&vs).abs() < 1e-12 && vs.y.abs() < 1e-12, "{vs:?}");
        }
        let tw = body_twists(&robot, &kin, &u.twist);
        for n in 0..3 {
            // Base and rod rotate together about ŷ; the rod does not slide.
            assert!((tw[1 + n].1 - tw[4 + n].1).norm() < 1e-15);
            assert!(tw[1 + n].1.x.abs() < 1e-15 && tw[1 + n].1.z.abs() < 1e-15);
        }
        assert!(u.residual.is_finite() && u.residual.abs() > 1.0);
        assert!(r.is_singular() && !r.type_ii.as_ref().unwrap().singular);
    }

    #[test]
    fn concurrency_point_formula_and_null_centre() {
        let robot = preset("zhang2018").unwrap();
        let (l, k) = (0.45, 0.15);
        for &(x, z) in &[(0.0, 0.505), (0.01, 0.45), (-0.02, 0.6)] {
            let kin = inverse_kinematics(&robot, &State::at_rest(Pose::new(x, z, FRAC_PI_2)));
            let t = type_ii(&robot, &kin);
            let c = t.concurrency.unwrap();
            let s = l / (l - k);
            assert!((c.point - Vector2::new(s * x, s * z)).norm() < 1e-10);
            let nc = t.null_centre.unwrap();
            assert!((nc - c.point).norm() < 1e-9);
            assert!((kin.jq * t.null_motion).norm() < 1e-12);
        }
        // Off 90° the lines are not concurrent (regular in-plane).
        let kin = inverse_kinematics(&robot, &State::at_rest(Pose::new(0.0, 0.505, 1.2)));
        let t = type_ii(&robot, &kin);
        assert!(t.concurrency.is_none());
        assert!(!t.singular);
    }

    #[test]
    fn regular_variant_is_regular_along_trajectory() {
        let robot = preset("zhang2018-regular").unwrap();
        for k in 0..=10 {
            let r = analyse(&robot, &paper_state(&robot, k as f64 / 10.0));
            assert!(!r.is_singular(), "{}", r.render());
            assert_eq!(r.constraint.as_ref().unwrap().rank, 3);
            assert!(r.self_stress.is_none());
            assert!(r.margin() > 1e-3);
            assert_eq!(r.reaction_system.as_ref().unwrap().rank, 42);
        }
    }

    #[test]
    fn type_i_and_bad_input_do_not_panic() {
        let mut robot = preset("zhang2018-regular").unwrap();
        let r = analyse(&robot, &State::at_rest(Pose::new(f64::NAN, 0.5, 1.0)));
        assert!(r.type_i && r.is_singular() && r.margin() < 0.0);
        let _ = r.render();
        robot.geometry.stroke = Some([-0.01, 0.01]);
        let r = analyse(
            &robot,
            &State::at_rest(Pose::new(0.0, 0.9, 65f64.to_radians())),
        );
        assert!(r.type_i && r.legs.iter().any(|l| l.out_of_stroke));
        assert!(r.render().contains("outside its stroke"));
    }

    #[test]
    fn infinite_leg_length_is_type_i_as_in_the_solver() {
        // A finite state whose leg lengths overflow to ∞: type I here exactly as in the
        // dynamics' check_reach (both through kinematics::check_length), no mobility.
        let robot = preset("zhang2018-regular").unwrap();
        let st = State::at_rest(Pose::new(1e200, 0.5, 1.0));
        let kin = inverse_kinematics(&robot, &st);
        assert!(kin.legs.iter().all(|l| l.rho == f64::INFINITY));
        assert!(crate::dynamics::solve::check_reach(&robot, &kin).is_err());
        let r = analyse_kinematics(&robot, &kin);
        assert!(
            r.type_i && r.legs.iter().all(|l| l.degenerate),
            "{:?}",
            r.legs
        );
        assert!(r.mobility.is_none() && r.is_singular() && r.margin() < 0.0);
        assert!(mobility_at(&robot, &kin).is_none());
    }

    #[test]
    fn worst_first_orders_by_margin() {
        let robot = preset("zhang2018-regular").unwrap();
        let reports: Vec<_> = [1.2, 65f64.to_radians(), 0.9]
            .iter()
            .map(|&th| analyse(&robot, &State::at_rest(Pose::new(0.0, 0.505, th))))
            .collect();
        let order = worst_first(&reports);
        for w in order.windows(2) {
            assert!(reports[w[0]].margin() <= reports[w[1]].margin());
        }
    }
}
