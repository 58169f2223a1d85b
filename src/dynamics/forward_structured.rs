//! The structured build of the affine forward-dynamics data (docs/model.md §6, §11): the
//! coefficients of `τ = τ_b + A Ẍ + T f`, `z = z_b + Z_a Ẍ + Z_f f` and the joint-velocity
//! Jacobian W at one (X, Ẋ), from the structure of the Newton–Euler reactions instead of the
//! 42 × 42 system:
//! `(robot, kinematics at (X, Ẋ, Ẍ = 0), platform acceleration Jacobians) => coefficients`.
//!
//! The elimination is the real-time solver's (docs/model.md §6, `crate::realtime`): per leg n,
//! with the body right-hand sides (inertial minus gravity) f_b, m_b (base), f_r, m_r (rod) and
//! the ball force F_S,n = α_n u_n + β_n b_n + γ_n a_n (b_n = a_n × u_n),
//!
//! - the leg's moment balance about its revolute axis fixes β_n = −c_n/(w_n·b_n), w_n = a_n × d_n,
//!   c_n = a_n·[m_b + m_r + (c_b − R_n) × f_b + (c_r − R_n) × f_r];
//! - the platform's six equations Σ F_S = F_p, Σ r_n × F_S = M_p (r_n = S_n − c_p) give (α, γ)
//!   through one 6 × 6 matrix K (columns [u_n; r_n × u_n/L_c], [a_n; r_n × a_n/L_c]);
//! - τ_n = t_n·F_P with F_P = F_S + f_r − f_P u_n and the dual t_n = (u_n − (u_n·a_n) a_n)/
//!   (1 − (u_n·a_n)²); the lateral prismatic force F_P − τ_n u_n; F_R = F_S + f_r + f_b.
//!
//! Everything is linear in the nine "platform inputs" g = (c_1..3, F_p, M_p) and the per-leg
//! f_r, f_b, f_P, so F_S = B g with one 9 × 9 matrix B per pose (K⁻¹ and the β columns). The
//! columns of the coefficients follow from the inputs of each cause:
//!
//! - Ẍ = 0 and f = 0: the body wrenches at the kinematics given (velocity products, gravity,
//!   the load at O2) => τ_b, z_b;
//! - Ẍ = e_i: the wrenches of the accelerations' linear part (m a_lin, I_w α_lin; the body
//!   accelerations are affine in Ẍ, their Ẍ-part the accelerations at Ẋ = 0) => column i of
//!   A, Z_a, and of W (the joint accelerations at Ẋ = 0: a_joint = W Ẍ + w_b);
//! - a unit revolute torque T_R,n: c_n −1; a unit ball torque T_S,n along e_k: c_n + a_n\[k\],
//!   M_p − e_k; a unit prismatic force f_P,n: f_r −u_n, f_b +u_n (c_n unchanged: both leg COMs
//!   are on the leg axis, docs/model.md §5) => the columns of T and Z_f.
//!
//! Not served (the caller falls back to the dense [`crate::dynamics::newton_euler::DenseSystem`],
//! which diagnoses): a leg near its revolute axis (|w_n·b_n|/ρ_n below [`MIN_LEVER`]), a platform
//! matrix K with κ₁ above [`K_COND_MAX`], a singular A or anything non-finite.

use super::load_vector::{LoadVector, NF};
use crate::dynamics::newton_euler::{LegReactions, Reactions};
use crate::friction::coupled::{mul_add9, NormalComponents};
use crate::friction::FrictionLoads;
use crate::kinematics::{leg_plane_basis, BodyMotion, Kinematics};
use crate::model::Robot;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// Largest 1-norm condition number κ₁(K̃) = ‖K̃‖₁‖K̃⁻¹‖₁ of the non-dimensionalised platform
/// matrix (moment rows / L_c) the structured build serves. Far below the dense path's rank
/// threshold (relative singular value 1e-9, κ₂ ≈ 1e9 of the whole system): near a singularity
/// the dense build decides, and its diagnosis is the error.
pub const K_COND_MAX: f64 = 1e6;

/// Smallest |w_n·b_n|/ρ_n (the leg's axis lever, m; 1 for a leg ⟂ its axis) the structured
/// build serves; below it the dense build decides.
pub const MIN_LEVER: f64 = 1e-6;

/// The platform's acceleration Jacobians at (X, Ẋ): a_O2 = J_O2 Ẍ + …, α = J_α Ẍ + …
/// (fixed frame; m/s² and rad/s² per unit task acceleration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformJacobian {
    /// ∂a_O2/∂Ẍ.
    pub o2: M3,
    /// ∂α/∂Ẍ.
    pub alpha: M3,
}

impl PlatformJacobian {
    /// The paper's family with task coordinates (x, z, θ): a_O2 = (ẍ, 0, z̈), α = −θ̈ ŷ.
    pub fn paper() -> Self {
        let mut o2 = M3::zeros();
        o2[(0, 0)] = 1.0;
        o2[(2, 1)] = 1.0;
        let mut alpha = M3::zeros();
        alpha[(1, 2)] = -1.0;
        PlatformJacobian { o2, alpha }
    }

    /// Any axes (docs/model.md §10): `(∂p/∂X (6 × 3), pitch, yaw) =>` J_O2 = the position rows
    /// of ∂p/∂X, J_α = E(pitch, yaw)·(its angle rows), ω = E·(roll̇, pitcḣ, yaẇ).
    pub fn general(dp_dx: &SMatrix<f64, 6, 3>, pitch: f64, yaw: f64) -> Self {
        let e = crate::kinematics::pose::euler_rate_matrix(pitch, yaw);
        let o2 = dp_dx.fixed_rows::<3>(0).into_owned();
        let alpha = e * dp_dx.fixed_rows::<3>(3);
        PlatformJacobian { o2, alpha }
    }
}

/// `(robot, body, motion) => I_w = R I Rᵀ` of one body (fixed-frame inertia about its COM).
#[inline]
fn world_inertia(inertia: &M3, b: &BodyMotion) -> M3 {
    b.rot * inertia * b.rot.transpose()
}

/// Per-leg constants of the elimination.
struct Leg {
    /// u_n, a_n, t_n (dual of u_n), the in-plane basis (e1, e2) of a_n.
    u: V3,
    axis: V3,
    t: V3,
    e1: V3,
    e2: V3,
    /// c_b − R_n, c_r − R_n, m.
    lb: V3,
    lr: V3,
    /// Fixed-frame inertias of base and rod, kg·m².
    ib: M3,
    ir: M3,
}

/// Where [`coefficients_into`] writes: the coefficient fields of an
/// [`super::forward_affine::Affine`] ([`super::forward_affine::Affine::coefficients_mut`];
/// every entry is overwritten when the build serves the pose). Units as the Affine's.
pub struct CoefficientsMut<'a> {
    /// τ at Ẍ = 0, f = 0, N.
    pub tau_b: &'a mut V3,
    /// ∂τ/∂Ẍ.
    pub a: &'a mut M3,
    /// ∂τ/∂f (3 × 15).
    pub t: &'a mut SMatrix<f64, 3, NF>,
    /// z at Ẍ = 0, f = 0, N.
    pub z_b: &'a mut NormalComponents,
    /// ∂z/∂Ẍ (24 × 3).
    pub z_a: &'a mut SMatrix<f64, 24, 3>,
    /// ∂z/∂f (24 × 15).
    pub z_f: &'a mut SMatrix<f64, 24, NF>,
    /// Joint velocities v = W Ẋ (15 × 3).
    pub w: &'a mut SMatrix<f64, NF, 3>,
}

/// `(robot, kinematics, platform Jacobians) => coefficients written into out` (module doc):
/// true when the structured build serves the pose, false when the dense build decides (then
/// `out` holds partial data). Writing in place spares the ≈ 4.4 KB record's zeroing and copy.
pub fn coefficients_into(
    robot: &Robot,
    kin: &Kinematics,
    jac: &PlatformJacobian,
    out: CoefficientsMut<'_>,
) -> bool {
    coefficients_opt(robot, kin, jac, out).is_some()
}

/// The per-pose elimination (module doc): the legs' constants, B (9 × 9: F_S per platform
/// input g = (c_1..3, F_p, M_p)) and the platform's fixed-frame inertia. Built from the
/// kinematics' poses alone (velocities and accelerations enter only the right-hand sides).
struct Elimination {
    legs: [Leg; 3],
    bm: SMatrix<f64, 9, 9>,
    ip: M3,
}

/// `(robot, kinematics) => elimination`, or None where the structured solve does not serve the
/// pose (a leg near its revolute axis, K̃ with κ₁ above [`K_COND_MAX`], a bad L_c).
#[inline(always)]
fn elimination(robot: &Robot, kin: &Kinematics) -> Option<Elimination> {
    let lc = robot.geometry.characteristic_length();
    if !(lc > 0.0 && lc.is_finite()) {
        return None;
    }
    let il = 1.0 / lc;
    let cp = kin.platform.pos;
    // Per-leg constants and the platform matrix K̃ (rows force, moment/L_c; columns α, γ).
    let mut k = SMatrix::<f64, 6, 6>::zeros();
    let mut bvec = [V3::zeros(); 3];
    let mut inv_wb = [0.0; 3];
    let mut legs: [Option<Leg>; 3] = [None, None, None];
    let mut rb = [V3::zeros(); 3];
    for n in 0..3 {
        let lk = &kin.legs[n];
        let a = kin.axes[n];
        let u = lk.u;
        let b = a.cross(&u);
        let w = a.cross(&lk.d);
        let wb = w.dot(&b);
        if !(wb.abs() > MIN_LEVER * lk.rho) {
            return None;
        }
        let ua = u.dot(&a);
        let t = (u - ua * a) / (1.0 - ua * ua);
        let r = lk.s - cp;
        let (ru, ra) = (r.cross(&u), r.cross(&a));
        for i in 0..3 {
            k[(i, n)] = u[i];
            k[(3 + i, n)] = ru[i] * il;
            k[(i, 3 + n)] = a[i];
            k[(3 + i, 3 + n)] = ra[i] * il;
        }
        bvec[n] = b;
        inv_wb[n] = 1.0 / wb;
        rb[n] = r.cross(&b);
        let rn = robot.geometry.base_joints[n];
        let (e1, e2) = leg_plane_basis(&a);
        legs[n] = Some(Leg {
            u,
            axis: a,
            t,
            e1,
            e2,
            lb: lk.base.pos - rn,
            lr: lk.rod.pos - rn,
            ib: world_inertia(&robot.base.inertia, &lk.base),
            ir: world_inertia(&robot.rod.inertia, &lk.rod),
        });
    }
    let legs: [Leg; 3] = legs.map(|l| l.expect("every leg set above"));
    let kinv = inverse6(&k)?;
    let norm1 = |m: &SMatrix<f64, 6, 6>| {
        let mut mx = 0.0_f64;
        for j in 0..6 {
            let mut s = 0.0;
            for i in 0..6 {
                s += m[(i, j)].abs();
            }
            mx = mx.max(s);
        }
        mx
    };
    let cond = norm1(&k) * norm1(&kinv);
    if !(cond <= K_COND_MAX) {
        return None;
    }
    // B (9 × 9): F_S (rows leg n components 3n..3n+3) per platform input g = (c_1..3, F_p,
    // M_p). (α, γ) = K̃⁻¹ [F_p − Σ β b; (M_p − Σ β r × b)/L_c], F_S,n = α_n u_n + β_n b_n + γ_n a_n.
    let mut bm = SMatrix::<f64, 9, 9>::zeros();
    let put_fs = |bm: &mut SMatrix<f64, 9, 9>, col: usize, x: &SVector<f64, 6>| {
        for n in 0..3 {
            let v = x[n] * legs[n].u + x[3 + n] * legs[n].axis;
            for i in 0..3 {
                bm[(3 * n + i, col)] += v[i];
            }
        }
    };
    for j in 0..3 {
        put_fs(&mut bm, 3 + j, &kinv.column(j).into_owned());
        put_fs(&mut bm, 6 + j, &(kinv.column(3 + j) * il));
    }
    for m in 0..3 {
        // Unit c_m: β_m = −1/(w_m·b_m); the platform sees F_p − β_m b_m and M_p − β_m r_m × b_m.
        let beta = -inv_wb[m];
        let rhs = SVector::<f64, 6>::from_fn(|i, _| {
            if i < 3 {
                -beta * bvec[m][i]
            } else {
                -beta * rb[m][i - 3] * il
            }
        });
        let x = kinv * rhs;
        put_fs(&mut bm, m, &x);
        for i in 0..3 {
            bm[(3 * m + i, m)] += beta * bvec[m][i];
        }
    }
    Some(Elimination {
        legs,
        bm,
        ip: world_inertia(&robot.platform.inertia, &kin.platform),
    })
}

/// `K => K⁻¹` of the 6 × 6 platform matrix, or None when singular. Where the in-plane rows
/// (F_x, F_z, M_y: 0, 2, 4) have exact zeros in the γ columns 3..6 — every revolute axis ŷ,
/// the paper's family: a_n has no x, z force and r_n × ŷ no y moment — K is block triangular,
/// [K₁₁ 0; K₂₁ K₂₂] after the row permutation, and K⁻¹ = [K₁₁⁻¹ 0; −K₂₂⁻¹K₂₁K₁₁⁻¹ K₂₂⁻¹] from
/// two closed-form 3 × 3 inverses (≈ 10× fewer instructions than the generic LU inverse, which
/// serves every other K). The condition test of [`elimination`] follows either way.
fn inverse6(k: &SMatrix<f64, 6, 6>) -> Option<SMatrix<f64, 6, 6>> {
    const IN: [usize; 3] = [0, 2, 4];
    const OUT: [usize; 3] = [1, 3, 5];
    if !IN.iter().all(|&i| (3..6).all(|j| k[(i, j)] == 0.0)) {
        return k.try_inverse();
    }
    let k11 = M3::from_fn(|i, j| k[(IN[i], j)]);
    let k21 = M3::from_fn(|i, j| k[(OUT[i], j)]);
    let k22 = M3::from_fn(|i, j| k[(OUT[i], 3 + j)]);
    let i11 = k11.try_inverse()?;
    let i22 = k22.try_inverse()?;
    let i21 = -(i22 * (k21 * i11));
    let mut out = SMatrix::<f64, 6, 6>::zeros();
    for j in 0..3 {
        for i in 0..3 {
            out[(i, IN[j])] = i11[(i, j)];
            out[(3 + i, IN[j])] = i21[(i, j)];
            out[(3 + i, OUT[j])] = i22[(i, j)];
        }
    }
    Some(out)
}

/// [`coefficients_into`] with `?` for the early exits.
fn coefficients_opt(
    robot: &Robot,
    kin: &Kinematics,
    jac: &PlatformJacobian,
    out: CoefficientsMut<'_>,
) -> Option<()> {
    let g = robot.gravity;
    let Elimination { legs, bm, ip } = elimination(robot, kin)?;
    let body = Bodies {
        robot,
        kin,
        legs: &legs,
        ip,
    };
    // Each cause writes its column of τ and z in place (contiguous column-major slices).
    // Ẍ = 0, f = 0: the full body wrenches.
    let w = body.full(&g);
    outputs(
        &legs,
        &b_times(&bm, &w.gin),
        Some((&w.fr, &w.fb)),
        out.tau_b.as_mut_slice(),
        out.z_b.as_mut_slice(),
    );
    // Ẍ = e_i: the wrenches of the accelerations' linear part; W from the same accelerations.
    for i in 0..3 {
        let (gin, fr, fb, wcol) = body.linear(jac, i);
        let (t0, t1) = (3 * i, 3 * i + 3);
        let (z0, z1) = (24 * i, 24 * i + 24);
        outputs(
            &legs,
            &b_times(&bm, &gin),
            Some((&fr, &fb)),
            &mut out.a.as_mut_slice()[t0..t1],
            &mut out.z_a.as_mut_slice()[z0..z1],
        );
        out.w.set_column(i, &wcol);
    }
    // Friction loads: unit revolute torque, prismatic force, ball torque components. With no
    // body wrench and no prismatic force the outputs are linear in F_S = B g alone, and every g
    // is a combination of B's columns: O(·) of the six columns c_n (n = 0..3) and M_p,k are
    // computed once, and (module doc) a revolute torque gives −O(B e_{c_n}), a ball torque
    // along e_k a_n[k] O(B e_{c_n}) − O(B e_{M_p,k}). A unit prismatic force changes τ_n by
    // −t_n·u_n = −1 and nothing else (the lateral force F_P − τ_n u_n and F_R keep their values).
    let column_outputs = |col: usize| {
        let mut tz = [0.0; 27];
        let (tau, z) = tz.split_at_mut(3);
        outputs(&legs, &bm.column(col).into_owned(), None, tau, z);
        tz
    };
    let oc = [column_outputs(0), column_outputs(1), column_outputs(2)];
    let om = [column_outputs(6), column_outputs(7), column_outputs(8)];
    let ts = out.t.as_mut_slice();
    let zs = out.z_f.as_mut_slice();
    // Column c of (T; Z_f) from its 27 entries (τ then z, the layout of `column_outputs`).
    let mut put = |c: usize, tz: &[f64; 27]| {
        ts[3 * c..3 * c + 3].copy_from_slice(&tz[..3]);
        zs[24 * c..24 * c + 24].copy_from_slice(&tz[3..]);
    };
    for n in 0..3 {
        put(n, &oc[n].map(|v| -v));
        let mut pris = [0.0; 27];
        pris[n] = -1.0;
        put(3 + n, &pris);
        for kk in 0..3 {
            let ak = legs[n].axis[kk];
            put(
                6 + 3 * n + kk,
                &std::array::from_fn(|i| ak * oc[n][i] - om[kk][i]),
            );
        }
    }
    // Finite iff the sum of every entry is (a NaN or ±∞ anywhere propagates; finite entries
    // large enough to overflow the sum are refused too, and the dense build decides). T and
    // Z_f through the six column outputs they are formed from (−O, a_n[k] O − O' and
    // constants, |a_n[k]| ≤ 1: finite with them).
    // (Contiguous slices: nalgebra's strided matrix iterator costs ≈ 7 000 instructions here.)
    let total = slice_sum(out.tau_b.as_slice())
        + slice_sum(out.a.as_slice())
        + slice_sum(oc.as_flattened())
        + slice_sum(om.as_flattened())
        + slice_sum(out.z_b.as_slice())
        + slice_sum(out.z_a.as_slice())
        + slice_sum(out.w.as_slice());
    total.is_finite().then_some(())
}

/// `(B, g) => F_S = B g` (9 × 9 by 9: [`mul_add9`] over B's columns).
#[inline(always)]
fn b_times(bm: &SMatrix<f64, 9, 9>, g: &SVector<f64, 9>) -> SVector<f64, 9> {
    SVector::from(mul_add9(bm, &g.data.0[0], [0.0; 9]))
}

/// `entries => their sum` in four interleaved partial sums (a NaN or ±∞ anywhere propagates).
#[inline]
fn slice_sum(v: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            acc[k] += c[k];
        }
    }
    let rest: f64 = chunks.remainder().iter().sum();
    acc[0] + acc[1] + acc[2] + acc[3] + rest
}

/// The body right-hand sides of one cause (inertial minus gravity, N and N·m) and the platform
/// inputs g = (c_1..3, F_p, M_p) they give: rod and base forces f_r, f_b, their Euler moments
/// m_r, m_b.
struct Wrenches {
    gin: SVector<f64, 9>,
    fr: [V3; 3],
    fb: [V3; 3],
    mr: [V3; 3],
    mb: [V3; 3],
}

/// `(robot, kinematics at (X, Ẋ, Ẍ), friction loads) => all 42 reactions` by the structured
/// elimination (module doc; docs/model.md §6 layout, physical units), or None where the dense
/// [`crate::dynamics::newton_euler::DenseSystem`] must decide (the poses the coefficient build
/// refuses, or a non-finite result). Friction changes only the right-hand sides: a revolute
/// torque T_R,n changes c_n by −T_R and the base moment by −T_R a_n; a ball torque T_S,n
/// changes c_n by a_n·T_S, M_p by −T_S and the rod moment by +T_S; a prismatic force f_P,n
/// changes τ_n by −f_P. Per leg: F_P = F_S + f_r − f_P u_n (τ_n = t_n·F_P, the lateral force
/// F_P − τ_n u_n), F_R = F_S + f_r + f_b (drive and prismatic friction are internal to the leg), M_P = m_r + (S_n − c_r) × F_S, M_R = m_b − (R_n − c_b) × F_R
/// + M_P + (c_r − c_b) × F_P without its a_n component (the balance that fixed β_n).
pub fn reactions(robot: &Robot, kin: &Kinematics, fl: &FrictionLoads) -> Option<Reactions> {
    let el = elimination(robot, kin)?;
    let body = Bodies {
        robot,
        kin,
        legs: &el.legs,
        ip: el.ip,
    };
    let w = body.full(&robot.gravity);
    let mut gin = w.gin;
    for n in 0..3 {
        gin[n] += fl.spherical[n].dot(&el.legs[n].axis) - fl.revolute[n];
        for k in 0..3 {
            gin[6 + k] -= fl.spherical[n][k];
        }
    }
    let fs = b_times(&el.bm, &gin);
    let r = Reactions {
        legs: std::array::from_fn(|n| {
            let (l, lk) = (&el.legs[n], &kin.legs[n]);
            let a = l.axis;
            let f_s = V3::new(fs[3 * n], fs[3 * n + 1], fs[3 * n + 2]);
            let fpv = f_s + w.fr[n] - fl.prismatic[n] * l.u;
            let tau = l.t.dot(&fpv);
            let f_r = f_s + w.fr[n] + w.fb[n];
            LegReactions::from_forces(
                a,
                [robot.geometry.base_joints[n], lk.base.pos, lk.rod.pos, lk.s],
                [f_s, fpv, fpv - tau * l.u, f_r],
                tau,
                [w.mr[n] + fl.spherical[n], w.mb[n] - fl.revolute[n] * a],
            )
        }),
    };
    r.components().iter().all(|v| v.is_finite()).then_some(r)
}

/// What the body right-hand sides need: the robot, the kinematics, the legs' constants and the
/// platform's fixed-frame inertia.
struct Bodies<'a> {
    robot: &'a Robot,
    kin: &'a Kinematics,
    legs: &'a [Leg; 3],
    ip: M3,
}

impl Bodies<'_> {
    /// `gravity => the body right-hand sides` at the kinematics given: inertial minus gravity
    /// wrenches (m (a − g), I_w α + ω × I_w ω), the load at O2 moved to the platform's
    /// right-hand side (as [`crate::dynamics::newton_euler::right_hand_side`]), and the
    /// platform inputs g = (c, F_p, M_p) they give.
    fn full(&self, g: &V3) -> Wrenches {
        let (robot, kin) = (self.robot, self.kin);
        let p = &kin.platform;
        let fp = robot.platform.mass * (p.acc - g) - robot.load.force;
        let mp = self.ip * p.alpha + p.omega.cross(&(self.ip * p.omega))
            - robot.load.moment
            - (kin.o2 - p.pos).cross(&robot.load.force);
        let mut w = Wrenches {
            gin: SVector::<f64, 9>::zeros(),
            fr: [V3::zeros(); 3],
            fb: [V3::zeros(); 3],
            mr: [V3::zeros(); 3],
            mb: [V3::zeros(); 3],
        };
        for n in 0..3 {
            let (l, lk) = (&self.legs[n], &kin.legs[n]);
            let (b, r) = (&lk.base, &lk.rod);
            w.fb[n] = robot.base.mass * (b.acc - g);
            w.fr[n] = robot.rod.mass * (r.acc - g);
            w.mb[n] = l.ib * b.alpha + b.omega.cross(&(l.ib * b.omega));
            w.mr[n] = l.ir * r.alpha + r.omega.cross(&(l.ir * r.omega));
            w.gin[n] = l
                .axis
                .dot(&(w.mb[n] + w.mr[n] + l.lb.cross(&w.fb[n]) + l.lr.cross(&w.fr[n])));
        }
        w.gin.fixed_rows_mut::<3>(3).copy_from(&fp);
        w.gin.fixed_rows_mut::<3>(6).copy_from(&mp);
        w
    }

    /// `(platform Jacobians, i) => (g, f_r, f_b, column i of W)` for Ẍ = e_i at Ẋ = 0 (the
    /// accelerations' linear part): platform a_c = J_O2 e_i + α × (c_p − O2), α = J_α e_i; leg
    /// S̈ = (∂S/∂X) e_i, q̈ = u·S̈, α_leg = u × S̈/ρ, base COM α_leg × p u, rod COM
    /// α_leg × (ρ − m) u + q̈ u; W: (α_leg·a_n, q̈, α − α_leg).
    fn linear(
        &self,
        jac: &PlatformJacobian,
        i: usize,
    ) -> (SVector<f64, 9>, [V3; 3], [V3; 3], LoadVector) {
        let (robot, kin) = (self.robot, self.kin);
        let p = &kin.platform;
        let alpha = jac.alpha.column(i).into_owned();
        let a_c = jac.o2.column(i) + alpha.cross(&(p.pos - kin.o2));
        let mut gin = SVector::<f64, 9>::zeros();
        gin.fixed_rows_mut::<3>(3)
            .copy_from(&(robot.platform.mass * a_c));
        gin.fixed_rows_mut::<3>(6).copy_from(&(self.ip * alpha));
        let mut fr = [V3::zeros(); 3];
        let mut fb = [V3::zeros(); 3];
        let mut w = LoadVector::zeros();
        let (pc, mc) = (robot.base.com_offset, robot.rod.com_offset);
        for n in 0..3 {
            let (l, lk) = (&self.legs[n], &kin.legs[n]);
            let s_acc = lk.js.column(i).into_owned();
            let qdd = l.u.dot(&s_acc);
            let al = l.u.cross(&s_acc) / lk.rho;
            let ab = al.cross(&(pc * l.u));
            let ar = al.cross(&((lk.rho - mc) * l.u)) + qdd * l.u;
            fb[n] = robot.base.mass * ab;
            fr[n] = robot.rod.mass * ar;
            let mb = l.ib * al;
            let mr = l.ir * al;
            gin[n] = l
                .axis
                .dot(&(mb + mr + l.lb.cross(&fb[n]) + l.lr.cross(&fr[n])));
            w[n] = al.dot(&l.axis);
            w[3 + n] = qdd;
            w.fixed_rows_mut::<3>(6 + 3 * n).copy_from(&(alpha - al));
        }
        (gin, fr, fb, w)
    }
}

/// `(legs, F_S (9), body forces (f_r, f_b) or None for zero ones) => (τ, z)` written into `tau`
/// (3) and `z` (24): F_P = F_S + f_r, τ = t·F_P, lateral F_P − τ u, F_R = F_S + f_r + f_b (no
/// prismatic force: it changes τ alone, [`coefficients_into`]); z per leg (F_R·e1, F_R·e2,
/// lateral, F_S) in the layout of [`crate::dynamics::solve::normal_components`]. `None` (the
/// friction columns, F_S alone) spares the additions of zeros.
#[inline]
fn outputs(
    legs: &[Leg; 3],
    fs: &SVector<f64, 9>,
    body: Option<(&[V3; 3], &[V3; 3])>,
    tau: &mut [f64],
    z: &mut [f64],
) {
    for n in 0..3 {
        let l = &legs[n];
        let f_s = V3::new(fs[3 * n], fs[3 * n + 1], fs[3 * n + 2]);
        let (fpv, f_r) = match body {
            Some((fr, fb)) => (f_s + fr[n], f_s + fr[n] + fb[n]),
            None => (f_s, f_s),
        };
        let t = l.t.dot(&fpv);
        let lat = fpv - t * l.u;
        tau[n] = t;
        let o = 8 * n;
        z[o] = f_r.dot(&l.e1);
        z[o + 1] = f_r.dot(&l.e2);
        z[o + 2] = lat.x;
        z[o + 3] = lat.y;
        z[o + 4] = lat.z;
        z[o + 5] = f_s.x;
        z[o + 6] = f_s.y;
        z[o + 7] = f_s.z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse6_matches_the_lu_inverse_and_refuses_singular_matrices() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for trial in 0..200 {
            let mut k = SMatrix::<f64, 6, 6>::from_fn(|_, _| rnd());
            if trial % 2 == 0 {
                // The paper family's block pattern: rows 0, 2, 4 free of columns 3..6.
                for i in [0, 2, 4] {
                    for j in 3..6 {
                        k[(i, j)] = 0.0;
                    }
                }
            }
            let ours = inverse6(&k).unwrap();
            let lu = k.try_inverse().unwrap();
            let err = (ours - lu).amax() / lu.amax();
            assert!(err < 1e-10, "trial {trial}: {err:.1e}");
            assert!((k * ours - SMatrix::<f64, 6, 6>::identity()).amax() < 1e-10);
        }
        let mut sing = SMatrix::<f64, 6, 6>::from_fn(|i, j| (i + 6 * j) as f64);
        assert!(
            inverse6(&sing).is_none() || {
                // Round-off may leave a tiny pivot: then the inverse is huge, and the condition
                // test of `elimination` refuses it.
                let inv = inverse6(&sing).unwrap();
                inv.amax() > 1e12
            }
        );
        sing.set_column(3, &SMatrix::<f64, 6, 1>::zeros());
        assert!(inverse6(&sing).is_none());
        // Non-finite input: refused, or non-finite output (the condition test refuses it).
        for block in [false, true] {
            let mut k = SMatrix::<f64, 6, 6>::identity();
            if !block {
                k[(0, 5)] = 1.0;
            }
            k[(0, 0)] = f64::NAN;
            assert!(inverse6(&k).is_none_or(|m| m.iter().any(|v| !v.is_finite())));
        }
    }
}
