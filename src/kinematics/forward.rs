//! Forward kinematics q => X (docs/model.md §3): Newton from a guess, and every real assembly mode.
//!
//! The drive inputs q_n fix the leg lengths ρ_n = q_n + L_n (paper eq. 7 read backwards).
//! Because every leg lies in a plane y = const (docs/model.md §1), the problem is the in-plane forward
//! kinematics of a planar 3-RPR in the xz projection: at most 6 real assembly modes
//! (Gosselin–Merlet), at most 4 when base and platform joints are both collinear.
//!
//! Method for all modes: with p = (x, z) and w_n(θ) = a_n(θ) − b_n (a_n: the xz projection of
//! R_p(θ) s_n, b_n: the xz projection of R_n), leg n's circle is
//! E_n: |p|² + 2 w_n·p + e_n = 0, e_n = |w_n|² − r_n², r_n² = ρ_n² − (O2_y + s_n,y − R_n,y)².
//! E_2 − E_1 and E_3 − E_1 are linear in p: A(θ) p = c(θ), A = 2 [w_2 − w_1; w_3 − w_1].
//! * Regular case: F(θ) = |adj(A) c + det(A) w_1|² − det(A)² r_1² = 0 (leg 1's circle after
//!   p = adj(A) c / det A, multiplied by det² so that F has no poles).
//! * Degenerate case det A(θ) ≡ 0 (collinear joints with R_1, S_1 dividing the base and platform
//!   in the same ratio, e.g. `zhang2018`): the rows are parallel for every θ, the combination
//!   λ₂(E_2 − E_1) + λ₃(E_3 − E_1) with λ = (v·v, −u·v), u = w_2 − w_1, v = w_3 − w_1,
//!   eliminates p and leaves g(θ) = λ₂(e_2 − e_1) + λ₃(e_3 − e_1) = 0.
//!
//! The scalar function is sampled on [`GRID_CELLS`] cells of (−π, π]; sign changes are bisected,
//! local minima of its magnitude (double roots, i.e. type-II singular poses, or close root
//! pairs) are refined by golden-section search. For each root θ, p comes from adj(A) c / det A,
//! or, where det A is small or zero, from intersecting the line of the longer row of A with leg 1's
//! circle. Every candidate is polished by [`forward_newton`]'s iteration, verified by inverse
//! kinematics (max |ρ_n(X) − ρ_n| ≤ [`VERIFY_TOL`]), deduplicated and sorted by θ.

pub mod general;
pub mod laguerre;
pub mod roots;
#[cfg(test)]
mod test_polys;
pub mod track;

use super::{check_stroke, inverse_kinematics, leg_lengths, platform_rotation, Pose, State};
use crate::error::{Error, Result};
use crate::model::Robot;
use nalgebra::{Matrix3, Vector2, Vector3};
use std::f64::consts::PI;

/// Newton convergence tolerance on max_n |ρ_n(X) − ρ_n,target|, m.
pub const RESIDUAL_TOL: f64 = 1e-12;
/// Newton iteration cap.
pub const MAX_ITER: usize = 60;
/// Backtracking line search: at most this many step halvings per iteration.
pub const MAX_BACKTRACK: usize = 40;
/// J_q counts as singular (the Newton step is refused) when its non-dimensional condition
/// number (θ column multiplied by 1/L_c, L_c the platform circumradius) exceeds this.
pub const SINGULAR_COND: f64 = 1e12;
/// A Newton step is scaled down so that |Δθ| ≤ this, rad.
pub const MAX_STEP_ANGLE: f64 = 0.5;
/// A Newton step is scaled down so that |Δx|, |Δz| ≤ this × L_c.
pub const MAX_STEP_LENGTH: f64 = 0.5;
/// An assembly mode must reproduce the leg lengths to this, m (max over legs).
pub const VERIFY_TOL: f64 = 1e-10;
/// Two modes are the same when max(|Δx|, |Δz|, L_c |Δθ|) ≤ this × L_c.
pub const DEDUP_TOL: f64 = 1e-7;
/// Number of grid cells on θ ∈ (−π, π] used to bracket the roots of the scalar function.
pub const GRID_CELLS: usize = 1440;
/// det A(θ) counts as identically zero when max_θ |det A| / (4 |u| |v|) is below this.
pub const DEGENERATE_SINE: f64 = 1e-9;

/// θ => θ − 2πk in (−π, π], rad.
pub fn wrap_angle(theta: f64) -> f64 {
    let t = theta.rem_euclid(2.0 * PI);
    if t > PI {
        t - 2.0 * PI
    } else {
        t
    }
}

/// Characteristic length L_c (m) used to non-dimensionalise; 1 m if the platform is a point.
fn char_length(robot: &Robot) -> f64 {
    let l = robot.geometry.characteristic_length();
    if l.is_finite() && l > 0.0 {
        l
    } else {
        1.0
    }
}

/// (robot, q) => ρ_target: ρ_n = q_n + L_n (m), after checking that q is finite, inside the
/// stroke `robot.geometry.stroke` (if any) and that ρ_n > |O2_y + s_n,y − R_n,y| (the leg reaches
/// its own plane). Errors name the leg.
pub fn target_lengths(robot: &Robot, q: &Vector3<f64>) -> Result<Vector3<f64>> {
    let g = &robot.geometry;
    let y0 = g.platform_y();
    let mut rho = Vector3::zeros();
    for n in 0..3 {
        let qn = q[n];
        if !qn.is_finite() {
            return Err(Error::Infeasible(format!(
                "forward kinematics: leg {}: drive input q = {qn} is not a finite number",
                n + 1
            )));
        }
        check_stroke(n, qn, g.stroke)
            .map_err(|e| Error::Infeasible(format!("forward kinematics: {e}")))?;
        let r = qn + g.zero_lengths[n];
        let dy = (y0 + g.platform_joints[n].y - g.base_joints[n].y).abs();
        if r.is_nan() || r <= 0.0 || r < dy {
            return Err(Error::Infeasible(format!(
                "forward kinematics: leg {}: leg length ρ = q + L = {r:.6} m is not positive \
                 (or shorter than the leg's out-of-plane offset {dy:.3e} m): unreachable",
                n + 1
            )));
        }
        rho[n] = r;
    }
    Ok(rho)
}

/// (X, ρ_target) => ρ(X) − ρ_target, m (paper eq. 7).
fn residual(robot: &Robot, target: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    let rho = leg_lengths(robot, Pose::from_vector(x));
    Vector3::new(rho[0], rho[1], rho[2]) - target
}

/// (X, q) => ρ(X) − (q + L): the drive-input residual of a pose, m, per leg.
pub fn drive_residual(robot: &Robot, q: &Vector3<f64>, pose: Pose) -> Vector3<f64> {
    let l = &robot.geometry.zero_lengths;
    residual(
        robot,
        &(q + Vector3::new(l[0], l[1], l[2])),
        &pose.to_vector(),
    )
}

/// J_q => cond(J_q diag(1, 1, 1/L_c)): [`crate::kinematics::jq_condition`]'s condition number.
pub fn jacobian_condition(jq: &Matrix3<f64>, lc: f64) -> f64 {
    crate::kinematics::jq_condition(jq, lc).1
}

/// Result of the damped Newton iteration.
struct NewtonOutcome {
    /// Last iterate X.
    x: Vector3<f64>,
    /// max_n |ρ_n(X) − ρ_n,target| at `x`, m.
    residual: f64,
    /// Non-dimensional cond(J_q) at `x`.
    cond: f64,
    /// Iterations taken.
    iterations: usize,
    /// Why it stopped early, if it did.
    reason: Option<String>,
}

impl NewtonOutcome {
    fn converged(&self) -> bool {
        self.residual <= RESIDUAL_TOL
    }
}

/// (ρ_target, X₀) => X: damped Newton on r(X) = ρ(X) − ρ_target, ΔX = −J_q⁻¹ r, with the step
/// capped by [`MAX_STEP_ANGLE`] / [`MAX_STEP_LENGTH`] and a backtracking (Armijo) line search on
/// |r|₂. Stops at the floating-point floor of |r|, or when no step decreases |r|, or at
/// [`MAX_ITER`], or when cond(J_q) > [`SINGULAR_COND`]. Never fails; the caller judges.
fn newton(robot: &Robot, target: &Vector3<f64>, x0: Vector3<f64>) -> NewtonOutcome {
    let lc = char_length(robot);
    let floor = 4.0 * f64::EPSILON * target.amax();
    let mut x = x0;
    let mut r = residual(robot, target, &x);
    let mut reason = None;
    let mut iterations = 0;
    for it in 0..MAX_ITER {
        iterations = it;
        if !r.iter().all(|v| v.is_finite()) {
            reason = Some("the residual is not finite".to_string());
            break;
        }
        if r.amax() <= floor {
            break;
        }
        let k = inverse_kinematics(robot, &State::at_rest(Pose::from_vector(&x)));
        let cond = jacobian_condition(&k.jq, lc);
        if cond > SINGULAR_COND {
            reason = Some(format!(
                "J_q is singular at the iterate (cond {cond:.3e} > {SINGULAR_COND:.0e})"
            ));
            break;
        }
        let Some(mut dx) = k.jq.lu().solve(&(-r)) else {
            reason = Some("J_q is singular at the iterate (LU failed)".to_string());
            break;
        };
        let s = (dx[0].abs().max(dx[1].abs()) / (MAX_STEP_LENGTH * lc))
            .max(dx[2].abs() / MAX_STEP_ANGLE);
        if s > 1.0 {
            dx /= s;
        }
        let rn = r.norm();
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_BACKTRACK {
            let xn = x + alpha * dx;
            let r_new = residual(robot, target, &xn);
            if r_new.norm() < (1.0 - 1e-4 * alpha) * rn {
                accepted = Some((xn, r_new));
                break;
            }
            alpha *= 0.5;
        }
        match accepted {
            Some((xn, r_new)) => {
                x = xn;
                r = r_new;
                iterations = it + 1;
            }
            None => {
                if r.amax() > RESIDUAL_TOL {
                    reason = Some(
                        "the line search found no step that decreases the residual \
                         (a local minimum of |ρ(X) − ρ_target|: q is probably unreachable)"
                            .to_string(),
                    );
                }
                break;
            }
        }
    }
    if reason.is_none() && r.amax() > RESIDUAL_TOL && iterations + 1 >= MAX_ITER {
        reason = Some(format!("iteration cap {MAX_ITER} reached"));
    }
    let k = inverse_kinematics(robot, &State::at_rest(Pose::from_vector(&x)));
    let res = if r.iter().all(|v| v.is_finite()) {
        r.amax()
    } else {
        f64::INFINITY
    };
    NewtonOutcome {
        x,
        residual: res,
        cond: jacobian_condition(&k.jq, lc),
        iterations,
        reason,
    }
}

/// (q, guess X₀) => X with ρ(X) = q + L: damped Newton (see the module notes) to
/// max_n |ρ_n(X) − ρ_n| ≤ [`RESIDUAL_TOL`] within [`MAX_ITER`] iterations.
///
/// Errors ([`Error::Infeasible`]): q not finite, outside the stroke or unreachable (names the
/// leg); guess not finite; no convergence or J_q singular on the way (names the residual, the
/// non-dimensional condition number of J_q and the reason). A converged pose on a type-II
/// singularity is returned (its J_q condition is for [`crate::statics`] to report). θ is not
/// wrapped: it stays on the guess's branch.
pub fn forward_newton(robot: &Robot, q: &Vector3<f64>, guess: Pose) -> Result<Pose> {
    let target = target_lengths(robot, q)?;
    let x0 = guess.to_vector();
    if !x0.iter().all(|v| v.is_finite()) {
        return Err(Error::Infeasible(format!(
            "forward kinematics: the guess ({}, {}, {}) is not finite",
            guess.x, guess.z, guess.theta
        )));
    }
    let out = newton(robot, &target, x0);
    if out.converged() {
        Ok(Pose::from_vector(&out.x))
    } else {
        Err(Error::Infeasible(format!(
            "forward kinematics did not converge for q = ({:.6}, {:.6}, {:.6}) m from the guess \
             (x, z, θ) = ({:.6} m, {:.6} m, {:.4}°): max |ρ(X) − ρ_target| = {:.3e} m (tolerance {:.0e} m) \
             after {} iterations, cond(J_q) = {:.3e} (non-dimensional, L_c = {:.4} m); {}",
            q[0],
            q[1],
            q[2],
            guess.x,
            guess.z,
            guess.theta.to_degrees(),
            out.residual,
            RESIDUAL_TOL,
            out.iterations,
            out.cond,
            char_length(robot),
            out.reason.as_deref().unwrap_or("no reason recorded")
        )))
    }
}

/// The in-plane (xz) data of the forward problem for one q.
struct Planar {
    /// Base joints projected on xz, m.
    b: [Vector2<f64>; 3],
    /// Platform joints in the platform frame, m.
    s: [Vector3<f64>; 3],
    /// In-plane leg radii squared r_n² = ρ_n² − dy_n², m².
    r2: [f64; 3],
}

/// Per-θ quantities of the elimination.
struct AtTheta {
    /// w_1, m.
    w1: Vector2<f64>,
    /// u = w_2 − w_1, v = w_3 − w_1, m.
    u: Vector2<f64>,
    v: Vector2<f64>,
    /// c = (e_1 − e_2, e_1 − e_3), m².
    c: Vector2<f64>,
    /// det A, A = 2 [u; v], m².
    det: f64,
}

impl Planar {
    /// (robot, ρ_target) => in-plane data.
    fn new(robot: &Robot, target: &Vector3<f64>) -> Self {
        let g = &robot.geometry;
        let y0 = g.platform_y();
        Planar {
            b: std::array::from_fn(|n| Vector2::new(g.base_joints[n].x, g.base_joints[n].z)),
            s: g.platform_joints,
            r2: std::array::from_fn(|n| {
                let dy = y0 + g.platform_joints[n].y - g.base_joints[n].y;
                target[n] * target[n] - dy * dy
            }),
        }
    }

    /// θ => w_n, u, v, c, det A (module notes).
    fn at(&self, theta: f64) -> AtTheta {
        let rp = platform_rotation(theta);
        let w: [Vector2<f64>; 3] = std::array::from_fn(|n| {
            let a = rp * self.s[n];
            Vector2::new(a.x, a.z) - self.b[n]
        });
        let e: [f64; 3] = std::array::from_fn(|n| w[n].norm_squared() - self.r2[n]);
        let u = w[1] - w[0];
        let v = w[2] - w[0];
        AtTheta {
            w1: w[0],
            u,
            v,
            c: Vector2::new(e[0] - e[1], e[0] - e[2]),
            det: 4.0 * (u.x * v.y - u.y * v.x),
        }
    }

    /// θ => F(θ) = |adj(A) c + det(A) w_1|² − det(A)² r_1² (regular case), m⁶.
    fn f_regular(&self, theta: f64) -> f64 {
        let t = self.at(theta);
        let adj_c = adj_times(&t);
        (adj_c + t.det * t.w1).norm_squared() - t.det * t.det * self.r2[0]
    }

    /// θ => g(θ) = λ₂(e_2 − e_1) + λ₃(e_3 − e_1) with λ = (v·v, −u·v) (or (u·v, −u·u) when
    /// `use_u`), the degenerate case's consistency condition, m⁴.
    fn f_degenerate(&self, theta: f64, use_u: bool) -> f64 {
        let t = self.at(theta);
        let (l2, l3) = if use_u {
            (t.u.dot(&t.v), -t.u.norm_squared())
        } else {
            (t.v.norm_squared(), -t.u.dot(&t.v))
        };
        -(l2 * t.c.x + l3 * t.c.y)
    }

    /// θ => candidate p = (x, z) (m): adj(A) c / det A where det A is not small, and the
    /// intersections of leg 1's circle with the line of A's longer row where it is.
    fn positions(&self, theta: f64, out: &mut Vec<Vector2<f64>>) {
        let t = self.at(theta);
        let scale = 4.0 * t.u.norm() * t.v.norm();
        if t.det != 0.0 && t.det.is_finite() {
            out.push(adj_times(&t) / t.det);
        }
        if t.det.is_nan() || t.det.abs() <= 1e-3 * scale {
            // Line 2 n·p = γ from the longer row, intersected with |p + w_1|² = r_1².
            let (n, gamma) = if t.u.norm_squared() >= t.v.norm_squared() {
                (2.0 * t.u, t.c.x)
            } else {
                (2.0 * t.v, t.c.y)
            };
            let nn = n.norm();
            if nn.is_nan() || nn <= 0.0 {
                return;
            }
            let nh = n / nn;
            let th = Vector2::new(-nh.y, nh.x);
            let p0 = gamma / nn * nh;
            let m = p0 + t.w1;
            let along = nh.dot(&m);
            let mut disc = self.r2[0] - along * along;
            if disc < 0.0 && disc > -1e-6 * self.r2[0].abs() {
                disc = 0.0;
            }
            if disc >= 0.0 {
                let tm = th.dot(&m);
                let sq = disc.sqrt();
                out.push(p0 + (-tm + sq) * th);
                if sq > 0.0 {
                    out.push(p0 + (-tm - sq) * th);
                }
            }
        }
    }
}

/// adj(A) c with A = 2 [u; v].
fn adj_times(t: &AtTheta) -> Vector2<f64> {
    // A = [[2u_x, 2u_z], [2v_x, 2v_z]], adj = [[2v_z, −2u_z], [−2v_x, 2u_x]].
    Vector2::new(
        2.0 * (t.v.y * t.c.x - t.u.y * t.c.y),
        2.0 * (-t.v.x * t.c.x + t.u.x * t.c.y),
    )
}

/// Bisection of f on [lo, hi] with f(lo) f(hi) < 0, to adjacent floating-point numbers.
fn bisect<F: Fn(f64) -> f64>(f: &F, mut lo: f64, mut hi: f64) -> f64 {
    let mut flo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo.min(hi) || mid >= lo.max(hi) {
            break;
        }
        let fm = f(mid);
        if fm == 0.0 {
            return mid;
        }
        if (fm < 0.0) == (flo < 0.0) {
            lo = mid;
            flo = fm;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Golden-section minimisation of h on [a, b]: returns (argmin, min).
fn golden<F: Fn(f64) -> f64>(h: &F, mut a: f64, mut b: f64) -> (f64, f64) {
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - gr * (b - a);
    let mut d = a + gr * (b - a);
    let (mut fc, mut fd) = (h(c), h(d));
    for _ in 0..100 {
        if (b - a).abs() <= 1e-15 * (1.0 + a.abs()) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - gr * (b - a);
            fc = h(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + gr * (b - a);
            fd = h(d);
        }
    }
    if fc < fd {
        (c, fc)
    } else {
        (d, fd)
    }
}

/// f (2π-periodic) => candidate roots on (−π, π]: bisected sign changes on a grid of
/// [`GRID_CELLS`] cells, plus the refined local minima of |f| (double roots, close pairs).
fn scalar_roots<F: Fn(f64) -> f64>(f: &F) -> Vec<f64> {
    let n = GRID_CELLS;
    let h = 2.0 * PI / n as f64;
    let th = |i: usize| -PI + h * i as f64;
    let vals: Vec<f64> = (0..=n).map(|i| f(th(i))).collect();
    let scale = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut out = Vec::new();
    if !vals.iter().all(|v| v.is_finite()) || scale <= 0.0 {
        return out;
    }
    for i in 0..n {
        let (a, b) = (vals[i], vals[i + 1]);
        if a == 0.0 {
            out.push(th(i));
        } else if a * b < 0.0 {
            out.push(bisect(f, th(i), th(i + 1)));
        }
    }
    for i in 0..n {
        let prev = vals[(i + n - 1) % n];
        let (cur, next) = (vals[i], vals[i + 1]);
        if cur == 0.0 || cur * prev < 0.0 || cur * next < 0.0 {
            continue;
        }
        if cur.abs() <= prev.abs() && cur.abs() < next.abs() {
            let sgn = cur.signum();
            let (lo, hi) = (th(i) - h, th(i) + h);
            let (tm, fm) = golden(&|t: f64| sgn * f(t), lo, hi);
            if fm < 0.0 {
                out.push(bisect(f, lo, tm));
                out.push(bisect(f, tm, hi));
            } else {
                out.push(tm);
            }
        }
    }
    out
}

/// Do two poses describe the same mode: max(|Δx|, |Δz|, L_c |Δθ mod 2π|) ≤ [`DEDUP_TOL`] L_c.
fn same_mode(a: &Pose, b: &Pose, lc: f64) -> bool {
    let d = (a.x - b.x)
        .abs()
        .max((a.z - b.z).abs())
        .max(lc * wrap_angle(a.theta - b.theta).abs());
    d <= DEDUP_TOL * lc
}

/// q => every real assembly mode X (θ wrapped into (−π, π]), sorted by θ (then x, z).
///
/// Each returned pose reproduces ρ = q + L to [`VERIFY_TOL`] (max over legs). Empty when q is
/// not finite, outside the stroke, or unreachable, and when the in-plane problem is degenerate
/// beyond repair (e.g. all equations the same circle: infinitely many modes). Method: module
/// notes. At most 6 for a planar 3-RPR, at most 4 for collinear base and platform joints.
pub fn assembly_modes(robot: &Robot, q: &Vector3<f64>) -> Vec<Pose> {
    let Ok(target) = target_lengths(robot, q) else {
        return Vec::new();
    };
    let lc = char_length(robot);
    let pl = Planar::new(robot, &target);
    // Is det A(θ) identically zero? Sample the sine of the angle between the rows.
    let (mut max_sine, mut su, mut sv) = (0.0f64, 0.0, 0.0);
    for i in 0..GRID_CELLS {
        let t = pl.at(-PI + 2.0 * PI * i as f64 / GRID_CELLS as f64);
        let uv = 4.0 * t.u.norm() * t.v.norm();
        su += t.u.norm_squared();
        sv += t.v.norm_squared();
        if uv > 0.0 {
            max_sine = max_sine.max(t.det.abs() / uv);
        }
    }
    let degenerate = max_sine < DEGENERATE_SINE;
    let thetas = if degenerate {
        let use_u = su > sv;
        scalar_roots(&|t: f64| pl.f_degenerate(t, use_u))
    } else {
        scalar_roots(&|t: f64| pl.f_regular(t))
    };
    let mut ps = Vec::new();
    let mut modes: Vec<Pose> = Vec::new();
    for &theta in &thetas {
        ps.clear();
        pl.positions(theta, &mut ps);
        for p in &ps {
            let raw = Vector3::new(p.x, p.y, theta);
            if !raw.iter().all(|v| v.is_finite()) {
                continue;
            }
            let raw_res = residual(robot, &target, &raw).amax();
            let out = newton(robot, &target, raw);
            let (x, res) = if out.residual <= raw_res {
                (out.x, out.residual)
            } else {
                (raw, raw_res)
            };
            if res.is_nan() || res > VERIFY_TOL {
                continue;
            }
            let pose = Pose::new(x[0], x[1], wrap_angle(x[2]));
            if !modes.iter().any(|m| same_mode(m, &pose, lc)) {
                modes.push(pose);
            }
        }
    }
    modes.sort_by(|a, b| {
        a.theta
            .total_cmp(&b.theta)
            .then(a.x.total_cmp(&b.x))
            .then(a.z.total_cmp(&b.z))
    });
    modes
}

/// (q, guess) => the assembly mode nearest to `guess` in max(|Δx|, |Δz|, L_c |Δθ mod 2π|),
/// with θ moved by a multiple of 2π onto the guess's branch.
///
/// Errors: q invalid / out of stroke / unreachable (names the leg, as [`target_lengths`]), or
/// no real assembly mode.
pub fn mode_near(robot: &Robot, q: &Vector3<f64>, guess: Pose) -> Result<Pose> {
    target_lengths(robot, q)?;
    let lc = char_length(robot);
    let dist = |m: &Pose| {
        (m.x - guess.x)
            .abs()
            .max((m.z - guess.z).abs())
            .max(lc * wrap_angle(m.theta - guess.theta).abs())
    };
    let modes = assembly_modes(robot, q);
    let best = modes
        .iter()
        .min_by(|a, b| dist(a).total_cmp(&dist(b)))
        .ok_or_else(|| {
            Error::Infeasible(format!(
                "forward kinematics: q = ({:.6}, {:.6}, {:.6}) m has no real assembly mode (unreachable)",
                q[0], q[1], q[2]
            ))
        })?;
    let theta = guess.theta + wrap_angle(best.theta - guess.theta);
    Ok(Pose::new(best.x, best.z, theta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    fn q_of(robot: &Robot, pose: Pose) -> Vector3<f64> {
        let rho = leg_lengths(robot, pose);
        let l = robot.geometry.zero_lengths;
        Vector3::new(rho[0] - l[0], rho[1] - l[1], rho[2] - l[2])
    }

    #[test]
    fn wrap_angle_range() {
        for &t in &[-PI, PI, 0.0, 3.5, -3.5, 7.0 * PI, -7.0 * PI, 1e-3] {
            let w = wrap_angle(t);
            assert!(w > -PI && w <= PI, "{t} -> {w}");
            assert!(((t - w) / (2.0 * PI) - ((t - w) / (2.0 * PI)).round()).abs() < 1e-12);
        }
    }

    #[test]
    fn scalar_function_vanishes_at_true_pose() {
        // Regular variant: F(θ_true) = 0 while F is O(1) in its own scale elsewhere.
        let robot = preset("zhang2018-regular").unwrap();
        let pose = Pose::new(0.01, 0.52, 65f64.to_radians());
        let target = target_lengths(&robot, &q_of(&robot, pose)).unwrap();
        let pl = Planar::new(&robot, &target);
        let scale = (0..100)
            .map(|i| pl.f_regular(-PI + 0.0628 * i as f64).abs())
            .fold(0.0, f64::max);
        assert!(pl.f_regular(pose.theta).abs() < 1e-13 * scale);
        assert!(pl.f_regular(pose.theta + 0.05).abs() > 1e-6 * scale);
        // And p = adj(A) c / det A is the true (x, z).
        let mut ps = Vec::new();
        pl.positions(pose.theta, &mut ps);
        assert!(ps
            .iter()
            .any(|p| (p.x - pose.x).abs() < 1e-12 && (p.y - pose.z).abs() < 1e-12));
        // The paper's robot is degenerate (det A ≡ 0); its g vanishes at the true θ.
        let robot = preset("zhang2018").unwrap();
        let pose = Pose::new(0.01, 0.52, 80f64.to_radians());
        let target = target_lengths(&robot, &q_of(&robot, pose)).unwrap();
        let pl = Planar::new(&robot, &target);
        for th in [0.3, 1.0, 2.0] {
            assert!(pl.at(th).det.abs() < 1e-15);
        }
        assert!(pl.f_degenerate(pose.theta, false).abs() < 1e-15);
        assert!(pl.f_degenerate(pose.theta + 0.05, false).abs() > 1e-8);
    }

    #[test]
    fn newton_converges_quadratically_and_reports_failure() {
        let robot = preset("zhang2018-regular").unwrap();
        let truth = Pose::new(-0.02, 0.55, 70f64.to_radians());
        let q = q_of(&robot, truth);
        let got = forward_newton(&robot, &q, Pose::new(0.0, 0.5, 65f64.to_radians())).unwrap();
        assert!((got.to_vector() - truth.to_vector()).amax() < 1e-12);
        // Unreachable: all legs far too short (the preset without its stroke, which refuses
        // q = −0.45 m first).
        let mut robot = robot;
        robot.geometry.stroke = None;
        let err = forward_newton(&robot, &Vector3::new(-0.45, -0.45, -0.45), truth).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, Error::Infeasible(_)));
        assert!(
            msg.contains("cond") && msg.contains("max |ρ(X) − ρ_target|"),
            "{msg}"
        );
        // Negative leg length names the leg.
        let err = forward_newton(&robot, &Vector3::new(0.0, -0.6, 0.0), truth).unwrap_err();
        assert!(err.to_string().contains("leg 2"), "{err}");
    }

    #[test]
    fn condition_number_is_scale_free_and_infinite_when_singular() {
        let j = Matrix3::new(1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.5);
        assert!((jacobian_condition(&j, 0.5) - 2.0).abs() < 1e-12);
        let s = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        assert!(jacobian_condition(&s, 1.0) > 1e15);
        let mut nan = j;
        nan[(1, 1)] = f64::NAN;
        assert_eq!(jacobian_condition(&nan, 1.0), f64::INFINITY);
    }
}
