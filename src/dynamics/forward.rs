//! Forward dynamics with load-dependent friction (docs/model.md §11): one coupled solve per
//! evaluation, `(affine data at X, Ẋ; applied τ; joint modes) => (Ẍ, normals, friction loads)`.
//!
//! With the affine data of [`super::forward_affine`] (τ = τ_b + A Ẍ + T f, z = z_b + Z_a Ẍ + Z_f f)
//! and a mode per joint:
//! - *sliding* joint j: f_j = f_v,j + c_j N_j, with c_j the Coulomb load per newton of normal
//!   force (its direction fixed by the mode: the sign of the sliding speed for the exact model,
//!   a smooth function of it for the regularized one) and f_v,j the viscous part;
//! - *stuck* joint j: its sliding speed is held at zero, its acceleration is a constraint
//!   S(W Ẍ + w_b) = 0 and its friction λ_j an unknown.
//!
//! The applied τ fixes Ẍ = A⁻¹(τ − τ_b − T f) = Ẍ₀ − A⁻¹T f. The constraints give
//! G λ = r₀ − H C N with G = S W A⁻¹ T Sᵀ (the Delassus operator, −S W M⁻¹ Wᵀ Sᵀ), H = S W A⁻¹ T,
//! r₀ = S W (Ẍ₀ − A⁻¹ T f_v) + S w_b, solved by the minimum-norm pseudo-inverse (redundant
//! constraints, e.g. the out-of-plane components of a ball joint of the paper's family, carry
//! no friction). Then z is affine in the nine normals,
//!
//!   z = z_b + Z_a Ẍ₀ + K (f_v + λ₀) + K (C + L) N,   K = Z_f − Z_a A⁻¹ T,
//!
//! the same coupled problem as the inverse model (docs/model.md §7, "the roles of τ and Ẍ
//! swapped"), solved by [`LinearResponse`]: Newton warm-started from the previous normals,
//! else Newton from the frictionless normals with the loop-gain test, else the continuation in
//! μ that tells a fold (jamming) from "not found". With μ = 0 it is the rigid plant
//! Ẍ = A⁻¹(τ − τ_b).

use super::forward_affine::{components, friction_loads, Affine, LoadVector, NF};
use crate::friction::coupled::{
    Failure, FixedPoint, LinearResponse, Method, NormalComponents, NormalVector, Response,
};
use crate::friction::FrictionLoads;
use nalgebra::{SMatrix, Vector3};

/// Relative singular-value threshold of the stuck-constraint pseudo-inverse.
pub const STUCK_RANK_TOL: f64 = 1e-10;

/// The friction mode of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Sliding (or, for a smooth law, any speed): the Coulomb load per newton of normal force,
    /// in the layout of the joint's components (revolute N·m/N about a_n and prismatic N/N
    /// along u_n in `.x`; ball N·m/N fixed-frame vector).
    Slide {
        /// Coulomb load per newton of normal force.
        per_normal: Vector3<f64>,
    },
    /// Held at zero sliding speed by friction: the friction is an unknown of the solve.
    Stick,
}

impl Mode {
    /// No Coulomb term (a frictionless or exactly-zero-speed joint with sgn(0) = 0).
    pub const FREE: Mode = Mode::Slide {
        per_normal: Vector3::new(0.0, 0.0, 0.0),
    };

    /// True for [`Mode::Stick`].
    pub fn is_stuck(&self) -> bool {
        matches!(self, Mode::Stick)
    }
}

/// The nine joint modes, ordered R1..R3, P1..P3, S1..S3 (as the normals).
pub type Modes = [Mode; 9];

/// `(Coulomb load per normal of a law) => modes`: every joint sliding with the law's Coulomb
/// term (the inverse model's exact sign, sgn(0) = 0).
pub fn modes_from_per_normal(per_normal: &FrictionLoads) -> Modes {
    std::array::from_fn(|j| {
        let n = j % 3;
        let per_normal = match j / 3 {
            0 => Vector3::new(per_normal.revolute[n], 0.0, 0.0),
            1 => Vector3::new(per_normal.prismatic[n], 0.0, 0.0),
            _ => per_normal.spherical[n],
        };
        Mode::Slide { per_normal }
    })
}

/// The result of one forward evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forward {
    /// Ẍ, m/s² and rad/s² per task coordinate.
    pub acc: Vector3<f64>,
    /// The nine normals N (R1..R3, P1..P3, S1..S3), N.
    pub normals: NormalVector,
    /// Every joint's friction load (sliding: law; stuck: the constraint load), layout
    /// [`LoadVector`].
    pub loads: LoadVector,
    /// How the normals were found (loop gain NaN unless computed: [`Forward::loop_gain`]).
    pub fixed_point: FixedPoint,
    /// The affine normal map z(N) of this evaluation (for the loop gain and diagnostics).
    pub response: LinearResponse,
}

impl Forward {
    /// A record of zeros (no solve), to be written by [`solve_weighted_into`].
    pub fn zeroed() -> Self {
        Forward {
            acc: Vector3::zeros(),
            normals: NormalVector::zeros(),
            loads: LoadVector::zeros(),
            fixed_point: FixedPoint {
                normals: NormalVector::zeros(),
                iterations: 0,
                loop_gain: f64::NAN,
                method: Method::Newton,
            },
            response: LinearResponse {
                z0: NormalComponents::zeros(),
                y: Response::zeros(),
            },
        }
    }

    /// The friction loads as [`FrictionLoads`].
    pub fn friction_loads(&self) -> FrictionLoads {
        friction_loads(&self.loads)
    }

    /// Spectral radius of the fixed-point map's Jacobian at the returned normals.
    pub fn loop_gain(&self) -> f64 {
        self.response.loop_gain(&self.normals, 1.0)
    }
}

/// Why an evaluation failed (beyond the affine data's own errors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForwardError {
    /// The coupled friction problem has no solution (jamming) or none was found.
    Friction(Failure),
    /// The stuck joints' constraints cannot all hold (the constraint system is inconsistent):
    /// relative residual.
    StuckInconsistent {
        /// |G λ − r| / max(|r|, 1).
        residual: f64,
    },
}

impl std::fmt::Display for ForwardError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::dynamics::newton_euler::joint_name;
        match self {
            ForwardError::Friction(Failure::NoFixedPoint {
                s_star,
                joint,
                loop_gain,
            }) => write!(
                f,
                "friction jamming: no normal-force fixed point, the branch from μ = 0 folds at \
                 μ/μ_c = {s_star:.4} (joint {}, loop gain {loop_gain:.3})",
                joint_name(*joint)
            ),
            ForwardError::Friction(Failure::NotFound {
                iterations,
                residual,
                joint,
                loop_gain,
            }) => write!(
                f,
                "friction fixed point not found after {iterations} iterations (residual \
                 {residual:.2e}, joint {}, loop gain {loop_gain:.3})",
                joint_name(*joint)
            ),
            ForwardError::StuckInconsistent { residual } => write!(
                f,
                "the stuck joints' velocity constraints are inconsistent (relative residual \
                 {residual:.2e})"
            ),
        }
    }
}

/// `G => G⁺`: the pseudo-inverse of a symmetric (to round-off) matrix from the eigen-decomposition
/// of (G + Gᵀ)/2, eigenvalues below [`STUCK_RANK_TOL`]·max|λ| dropped. (An SVD with nalgebra's
/// default tolerance came back 4e-5 inaccurate on these mostly-zero matrices.)
pub fn symmetric_pinv(g: &SMatrix<f64, NF, NF>) -> SMatrix<f64, NF, NF> {
    let sym = (g + g.transpose()) * 0.5;
    if !sym.iter().all(|v| v.is_finite()) {
        return SMatrix::zeros();
    }
    let eig = nalgebra::SymmetricEigen::new(sym);
    let emax = eig.eigenvalues.amax();
    let mut out = SMatrix::<f64, NF, NF>::zeros();
    for i in 0..NF {
        let e = eig.eigenvalues[i];
        if e.abs() > STUCK_RANK_TOL * emax && emax > 0.0 {
            let v = eig.eigenvectors.column(i);
            out += v * v.transpose() / e;
        }
    }
    out
}

/// `(affine data, applied τ (N), modes, viscous loads, previous normals) => forward result`
/// (module doc). `viscous` is the viscous part of every sliding joint's friction (layout
/// [`LoadVector`]; entries of stuck joints are ignored). `warm` starts Newton from the previous
/// evaluation's normals.
pub fn solve(
    af: &Affine,
    tau: &Vector3<f64>,
    modes: &Modes,
    viscous: &LoadVector,
    warm: Option<&NormalVector>,
) -> Result<Forward, ForwardError> {
    let mut out = Forward::zeroed();
    solve_weighted_into(&mut out, af, tau, modes, viscous, warm, None)?;
    Ok(out)
}

/// [`solve`] with the stuck friction distributed by a weighted minimum norm: among the
/// friction loads λ that hold the stuck constraints, the one minimising Σ_i (λ_i/d_i)² over the
/// stuck components i (N or N·m; d_i > 0, e.g. the joint's static capacity μ_s r N:
/// docs/model.md §11.2). With D = diag(d): λ = D (D G D)⁺ D r, still affine in the normals.
/// `None` (or all d_i equal) is the plain minimum norm of [`solve`]. Written into `out` (the
/// integrator's path: the ≈ 2.2 KB record, most of it the normal map z(N), is not copied); on
/// an error `out` holds partial data.
pub fn solve_weighted_into(
    out: &mut Forward,
    af: &Affine,
    tau: &Vector3<f64>,
    modes: &Modes,
    viscous: &LoadVector,
    warm: Option<&NormalVector>,
    weights: Option<&LoadVector>,
) -> Result<(), ForwardError> {
    let acc0 = af.a_inv * (tau - af.tau_b);
    let response = &mut out.response;
    // λ = λ0 + L N on the stuck components, the friction f = f0 + F N with F = C + L (C, 15 × 9:
    // the Coulomb load per normal of each sliding joint); without stuck joints λ = 0, F = C,
    // and the response is built from the sliding joints' own entries alone (`fnorm` None).
    let (f0, fnorm) = if modes.iter().any(Mode::is_stuck) {
        let mut c = SMatrix::<f64, NF, 9>::zeros();
        let mut mask = [false; NF];
        let mut fv = *viscous;
        for (j, m) in modes.iter().enumerate() {
            let (o, len) = components(j);
            match m {
                Mode::Slide { per_normal } => {
                    for i in 0..len {
                        c[(o + i, j)] = per_normal[i];
                    }
                }
                Mode::Stick => {
                    for i in 0..len {
                        mask[o + i] = true;
                        fv[o + i] = 0.0;
                    }
                }
            }
        }
        let (lambda0, l) = stuck_response_into(af, &acc0, &c, &fv, &mask, weights, response)?;
        (fv + lambda0, Some(c + l))
    } else {
        sliding_response_into(af, &acc0, modes, viscous, response);
        (*viscous, None)
    };
    // No Coulomb term anywhere (μ = 0, or every joint free): z does not depend on N, so
    // N = |z0| per joint is the exact fixed point (Newton's start already satisfies it; loop
    // gain 0) and no iteration is needed.
    let uncoupled = match &fnorm {
        Some(f) => f.as_slice().iter().all(|&v| v == 0.0),
        None => modes.iter().all(|m| *m == Mode::FREE),
    };
    let fixed_point = if uncoupled {
        response.y.as_mut_slice().fill(0.0);
        FixedPoint {
            normals: response.start(),
            iterations: 0,
            loop_gain: 0.0,
            method: Method::Newton,
        }
    } else {
        // The chord from the warm start (one factorisation), else Newton from it, else the
        // cold solve (docs/model.md §11.1; loop gain NaN: [`Forward::loop_gain`] computes it).
        match warm.and_then(|n0| response.chord(n0).or_else(|| response.newton(n0, 1.0))) {
            Some((n, it)) => FixedPoint {
                normals: n,
                iterations: it,
                loop_gain: f64::NAN,
                method: Method::Newton,
            },
            // Newton from the frictionless normals accepted under an induced-norm bound of the
            // loop gain (no eigenvalues), else the full solve with its continuation.
            None => super::forward_inverse::coupled_fixed_point(response)
                .map_err(ForwardError::Friction)?,
        }
    };
    let n = fixed_point.normals;
    out.loads = match &fnorm {
        Some(f) => f0 + f * n,
        None => sliding_loads(modes, &f0, &n),
    };
    out.acc = acc0 - af.a_inv * (af.t * out.loads);
    out.normals = n;
    out.fixed_point = fixed_point;
    Ok(())
}

/// `(modes (all sliding), viscous loads f_v, normals N) => f = f_v + C N` (N, N·m; layout
/// [`LoadVector`]): each joint's Coulomb load per normal times its own normal.
fn sliding_loads(modes: &Modes, fv: &LoadVector, n: &NormalVector) -> LoadVector {
    let mut f = *fv;
    for (j, m) in modes.iter().enumerate() {
        if let Mode::Slide { per_normal } = m {
            let (o, len) = components(j);
            for i in 0..len {
                f[o + i] += per_normal[i] * n[j];
            }
        }
    }
    f
}

/// Sliding joints only (no stuck joint; module doc): `(affine data, Ẍ₀ = A⁻¹(τ − τ_b) (m/s²,
/// rad/s²), modes (their Coulomb loads per newton of normal force c_j), viscous loads f_v (N,
/// N·m)) => z(N) = z0 + Y N written into resp` with
/// z0 = z_b + Z_a (Ẍ₀ − A⁻¹ T f_v) + Z_f f_v and column j of Y = Z_f c_j − Z_a A⁻¹ (T c_j)
/// from joint j's ≤ 3 components alone: the nine columns' own entries of T and Z_f, never
/// K = Z_f − Z_a A⁻¹ T (15 columns) of [`stuck_response_into`] (equal to round-off:
/// `sliding_response_equals_the_stuck_path_without_stuck_joints`). Over contiguous column
/// slices: each column of Y written once from Z_a, then the ≤ 3 columns of Z_f added.
fn sliding_response_into(
    af: &Affine,
    acc0: &Vector3<f64>,
    modes: &Modes,
    fv: &LoadVector,
    resp: &mut LinearResponse,
) {
    // The columns as arrays (nalgebra's column-major storage): Z_f, Z_a 24 long, T 3 long.
    let zf = &af.z_f.data.0;
    let za = &af.z_a.data.0;
    let ts = &af.t.data.0;
    // T f_v and the Z_f f_v part of z0 over the non-zero viscous components (two passes: the
    // 24-long column sums stay plain vector loops).
    let mut tfv = Vector3::zeros();
    for (i, &v) in fv.iter().enumerate() {
        if v != 0.0 {
            tfv += Vector3::from(ts[i]) * v;
        }
    }
    let z0 = &mut resp.z0.data.0[0];
    *z0 = af.z_b.data.0[0];
    for (i, &v) in fv.iter().enumerate() {
        if v != 0.0 {
            axpy(z0, &zf[i], v);
        }
    }
    let acc_v = acc0 - af.a_inv * tfv;
    for (k, zk) in za.iter().enumerate() {
        axpy(z0, zk, acc_v[k]);
    }
    for (j, (m, col)) in modes.iter().zip(resp.y.data.0.iter_mut()).enumerate() {
        // (A stuck joint, never passed here, would count as free.)
        let p = match m {
            Mode::Slide { per_normal } => *per_normal,
            Mode::Stick => Vector3::zeros(),
        };
        let (o, len) = components(j);
        let mut tc = Vector3::zeros();
        for i in 0..len {
            tc += Vector3::from(ts[o + i]) * p[i];
        }
        let u = -(af.a_inv * tc);
        for (r, y) in col.iter_mut().enumerate() {
            *y = za[0][r] * u.x + za[1][r] * u.y + za[2][r] * u.z;
        }
        for i in 0..len {
            if p[i] != 0.0 {
                axpy(col, &zf[o + i], p[i]);
            }
        }
    }
}

/// `(y, x, a) => y += a x` (24 long: a column of z's maps).
#[inline(always)]
fn axpy(y: &mut [f64; 24], x: &[f64; 24], a: f64) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += xi * a;
    }
}

/// With stuck joints (module doc): `(affine data, Ẍ₀ (m/s², rad/s²), C, f_v (zero on the stuck
/// components), stuck mask, weights) => (λ0, L)` of the stuck friction λ = λ0 + L N (N, N·m),
/// and z(N) = z0 + Y N written into resp through K = Z_f − Z_a A⁻¹ T. Errors: inconsistent
/// stuck constraints.
fn stuck_response_into(
    af: &Affine,
    acc0: &Vector3<f64>,
    c: &SMatrix<f64, NF, 9>,
    fv: &LoadVector,
    mask: &[bool; NF],
    weights: Option<&LoadVector>,
    resp: &mut LinearResponse,
) -> Result<(LoadVector, SMatrix<f64, NF, 9>), ForwardError> {
    let ait = af.a_inv * af.t; // 3 × 15
    let sel = |v: &LoadVector| LoadVector::from_fn(|i, _| if mask[i] { v[i] } else { 0.0 });
    let wait = af.w * ait; // 15 × 15: joint accelerations per unit load
    let g = SMatrix::<f64, NF, NF>::from_fn(|i, k| {
        if mask[i] && mask[k] {
            wait[(i, k)]
        } else {
            0.0
        }
    });
    let r0 = sel(&(af.w * (acc0 - ait * fv) + af.w_b));
    let hc = SMatrix::<f64, NF, 9>::from_fn(|i, j| {
        if mask[i] {
            (wait.row(i) * c.column(j))[0]
        } else {
            0.0
        }
    });
    // The (weighted) pseudo-inverse D (D G D)⁺ D, D = I without weights.
    let pinv = match weights {
        None => symmetric_pinv(&g),
        Some(w) => {
            let d = LoadVector::from_fn(|i, _| {
                if mask[i] && w[i] > 0.0 && w[i].is_finite() {
                    w[i]
                } else {
                    1.0
                }
            });
            let dm = SMatrix::<f64, NF, NF>::from_diagonal(&d);
            dm * symmetric_pinv(&(dm * g * dm)) * dm
        }
    };
    let mut lambda0 = pinv * r0;
    let mut l = -(pinv * hc);
    if weights.is_some() {
        // One step of iterative refinement (the scaled matrix is worse conditioned).
        lambda0 += pinv * (r0 - g * lambda0);
        l -= pinv * (hc + g * l);
    }
    let resid = (g * lambda0 - r0).amax() / r0.amax().max(1.0);
    if !(resid <= 1e-8) {
        return Err(ForwardError::StuckInconsistent { residual: resid });
    }
    let lambda0 = sel(&lambda0);
    let k = af.z_f - af.z_a * ait; // 24 × 15
    resp.z0 = af.z_b + af.z_a * acc0 + k * (fv + lambda0);
    super::forward_inverse::mul_sparse_into(&k, &(c + l), &mut resp.y);
    Ok((lambda0, l))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::forward_affine::load_vector;
    use crate::dynamics::solve::solve_kinematics;
    use crate::friction::model::FrictionLaw;
    use crate::kinematics::{inverse_kinematics, State, TaskCoordinates};
    use crate::model::presets::preset;

    #[test]
    fn forward_inverts_the_dense_inverse_model() {
        let robot = preset("zhang2018-regular").unwrap();
        for t in [0.1, 0.37, 0.8] {
            let st = crate::trajectory::state_at(&robot, t).unwrap();
            let s = solve_kinematics(&robot, inverse_kinematics(&robot, &st)).unwrap();
            let fr = s.friction.as_ref().unwrap();
            let tau = fr.reactions.drive();
            let af =
                Affine::new(&robot, TaskCoordinates::PAPER, &st.pos, &st.vel, [0.0; 3]).unwrap();
            let law = FrictionLaw::new(&robot.friction, &af.kin);
            let modes = modes_from_per_normal(&law.per_normal);
            let fw = solve(&af, &tau, &modes, &load_vector(&law.viscous), None).unwrap();
            assert!(
                (fw.acc - st.acc).amax() < 1e-9,
                "t = {t}: {} vs {}",
                fw.acc,
                st.acc
            );
            let n = NormalVector::from(fr.normals.to_array());
            assert!((fw.normals - n).amax() < 1e-9 * n.amax());
            // Frictionless: Ẍ = A⁻¹(τ_ideal − τ_b).
            let fw0 = solve(
                &af,
                &s.ideal.drive(),
                &[Mode::FREE; 9],
                &LoadVector::zeros(),
                None,
            )
            .unwrap();
            assert!((fw0.acc - st.acc).amax() < 1e-9);
        }
    }

    #[test]
    fn three_stuck_prismatic_joints_lock_the_robot() {
        let robot = preset("zhang2018-regular").unwrap();
        let st = State::at_rest(crate::Pose::new(0.0, 0.515, 65f64.to_radians()));
        let af = Affine::new(&robot, TaskCoordinates::PAPER, &st.pos, &st.vel, [0.0; 3]).unwrap();
        let mut modes = [Mode::FREE; 9];
        for m in modes.iter_mut().skip(3).take(3) {
            *m = Mode::Stick;
        }
        let tau = af.tau_b + Vector3::new(5.0, -3.0, 2.0);
        let fw = solve(&af, &tau, &modes, &LoadVector::zeros(), None).unwrap();
        assert!(fw.acc.amax() < 1e-12, "{}", fw.acc);
        // The stuck prismatic friction takes up exactly τ − τ_b (the drive and the friction
        // act along u_n together).
        for n in 0..3 {
            assert!((fw.loads[3 + n] + (tau - af.tau_b)[n]).abs() < 1e-9);
        }
    }

    /// Random regular states of the preset: `(i) => (X, Ẋ, τ)` from the trajectory at a
    /// pseudo-random time, Ẋ scaled and τ offset pseudo-randomly (a small LCG: reproducible).
    fn random_states(n: usize) -> Vec<(Affine, Vector3<f64>)> {
        let robot = preset("zhang2018-regular").unwrap();
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut out = Vec::new();
        while out.len() < n {
            let st = crate::trajectory::state_at(&robot, rnd()).unwrap();
            let vel = st.vel * (0.2 + 1.6 * rnd());
            let Ok(af) = Affine::new(&robot, TaskCoordinates::PAPER, &st.pos, &vel, [0.0; 3])
            else {
                continue;
            };
            let tau = af.tau(&st.acc, &LoadVector::zeros())
                + Vector3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 20.0;
            out.push((af, tau));
        }
        out
    }

    fn law_inputs(af: &Affine) -> (Modes, LoadVector, SMatrix<f64, NF, 9>) {
        let robot = preset("zhang2018-regular").unwrap();
        let law = FrictionLaw::new(&robot.friction, &af.kin);
        let modes = modes_from_per_normal(&law.per_normal);
        let c = super::super::forward_inverse::coulomb_matrix(&law);
        (modes, load_vector(&law.viscous), c)
    }

    #[test]
    fn sliding_response_equals_the_stuck_path_without_stuck_joints() {
        for (af, tau) in random_states(40) {
            let (modes, fv, c) = law_inputs(&af);
            let acc0 = af.a_inv * (tau - af.tau_b);
            let mut fast = Forward::zeroed().response;
            sliding_response_into(&af, &acc0, &modes, &fv, &mut fast);
            let mut dense = fast;
            dense.z0.fill(f64::NAN);
            dense.y.fill(f64::NAN);
            let (l0, l) =
                stuck_response_into(&af, &acc0, &c, &fv, &[false; NF], None, &mut dense).unwrap();
            assert!(l0.amax() == 0.0 && l.amax() == 0.0);
            let dz = (fast.z0 - dense.z0).amax() / dense.z0.amax();
            let dy = (fast.y - dense.y).amax() / dense.y.amax();
            assert!(dz <= 1e-12 && dy <= 1e-12, "z0 {dz:.1e}, Y {dy:.1e}");
        }
    }

    #[test]
    fn warm_chord_equals_the_cold_solve() {
        let mut chords = 0;
        for (af, tau) in random_states(40) {
            let (modes, fv, _) = law_inputs(&af);
            let cold = solve(&af, &tau, &modes, &fv, None).unwrap();
            // A warm start 1 % off (the previous stage's normals along a motion).
            let warm = cold.normals.map(|v| v * 1.01 + 0.1);
            let hot = solve(&af, &tau, &modes, &fv, Some(&warm)).unwrap();
            chords += usize::from(hot.response.chord(&warm).is_some());
            let rel = |a: &NormalVector, b: &NormalVector| (a - b).amax() / b.amax().max(1.0);
            assert!(rel(&hot.normals, &cold.normals) <= 1e-10);
            assert!((hot.acc - cold.acc).amax() <= 1e-10 * cold.acc.amax().max(1.0));
            assert!((hot.loads - cold.loads).amax() <= 1e-10 * cold.loads.amax().max(1.0));
        }
        assert!(chords >= 36, "the chord decided only {chords} of 40");
    }
}
