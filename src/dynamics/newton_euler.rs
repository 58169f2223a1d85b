//! Newton–Euler joint reactions (paper §4, docs/model.md §6): 7 bodies × 6 equations = 42 equations
//! in the 42 reaction unknowns, solved by a rank-revealing SVD.
//!
//! `(robot, kinematics, friction loads) => reactions`:  A(X)·y = b(X, Ẋ, Ẍ, load, friction).
//!
//! Unknowns of leg n (14, offset 14n), fixed-frame components, each the action of the body
//! nearer the ground on the next one:
//!
//! | index | unknown | unit |
//! |---|---|---|
//! | 0..3 | F_R: ground → base at R_n | N |
//! | 3, 4 | M_R: moment ⟂ the axis a_n (components along e1 = a_n × ẑ/|…|, e2 = e1 × a_n: x, z for a_n = ŷ) | N·m |
//! | 5, 6 | prismatic lateral force base → rod along a_n = ŷ × u_n and along ŷ | N |
//! | 7 | τ_n: drive force on the rod along u_n | N |
//! | 8..11 | M_P: prismatic moment base → rod, about the rod's COM | N·m |
//! | 11..14 | F_S: rod → platform at S_n (the paper's F'_S is the opposite) | N |
//!
//! Equations: body 0 is the platform, body 1 + 2n the base of leg n, 2 + 2n its rod; rows
//! 6b..6b+3 are the force balance, 6b+3..6b+6 the moment balance about the body's COM.
//! Friction forces and torques are known applied pairs on the right-hand side.
//!
//! Units are mixed (N and N·m); for the rank decision the system is non-dimensionalised with
//! L_c = `Geometry::characteristic_length`: moment rows are divided by L_c and moment
//! unknowns multiplied by L_c, so every singular value is in N per N.

use crate::friction::FrictionLoads;
use crate::kinematics::{leg_plane_basis, BodyMotion, Kinematics};
use crate::model::Robot;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Number of unknowns (= equations).
pub const N_UNKNOWNS: usize = 42;

/// Relative singular-value threshold of the rank decision: σ_i counts when σ_i > RANK_TOL·σ_max
/// (non-dimensionalised system).
pub const RANK_TOL: f64 = 1e-9;

/// Largest accepted relative residual |Ã ỹ − b̃|/|b̃| of the SVD solution of a regular reaction
/// system before [`DenseSystem::solve`] re-solves it by LU (dimensionless).
pub const SOLVE_RESIDUAL_TOL: f64 = 1e-10;

/// Iteration cap of the reaction system's SVD (nalgebra's implicit QR steps; a finite 42 × 42
/// system needs a few hundred).
pub const SVD_MAX_ITER: usize = 100_000;

/// Reactions in one leg (fixed-frame components, action of the lower body on the upper one).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegReactions {
    /// Revolute force F_R, ground → base, at R_n, N.
    pub revolute_force: Vector3<f64>,
    /// Revolute moment ⟂ the axis a_n (no component along a_n), ground → base, N·m.
    pub revolute_moment: Vector3<f64>,
    /// Prismatic force ⟂ u_n, base → rod (excludes the drive and the friction along u_n), N.
    pub prismatic_force: Vector3<f64>,
    /// Drive force τ_n on the rod along u_n (positive pushes the rod out), N.
    pub drive: f64,
    /// Prismatic moment base → rod, about the rod's COM, N·m.
    pub prismatic_moment: Vector3<f64>,
    /// Ball force F_S, rod → platform, at S_n, N.
    pub ball_force: Vector3<f64>,
    /// The revolute axis a_n of this leg (unit, fixed frame), for the normal force
    /// N_R = |F_R ⟂ a_n|. Zero in a `Default` placeholder.
    pub revolute_axis: Vector3<f64>,
}

impl LegReactions {
    /// One leg's reactions from its forces, closing its two moment balances (docs/model.md §6,
    /// the structured eliminations of forward dynamics and the real-time path):
    /// `(a_n, [R_n, base COM, rod COM, S_n] (m), [F_S, F_P with drive and friction along u_n,
    /// F_P ⟂ u_n, F_R] (N), τ_n (N), [rod moment terms + T_S, base moment terms − T_R a_n] (N·m))
    /// => reactions`, with M_P = M_rod + (S_n − c_rod) × F_S and
    /// M_R = M_base − (R_n − c_base) × F_R + M_P + (c_rod − c_base) × F_P taken ⟂ a_n.
    #[inline]
    pub fn from_forces(
        a: Vector3<f64>,
        [rn, base, rod, s]: [Vector3<f64>; 4],
        [fs, fp, lateral, fr]: [Vector3<f64>; 4],
        tau: f64,
        [m_rod, m_base]: [Vector3<f64>; 2],
    ) -> LegReactions {
        let mpm = m_rod + (s - rod).cross(&fs);
        let mut mrv = m_base - (rn - base).cross(&fr) + mpm + (rod - base).cross(&fp);
        mrv -= mrv.dot(&a) * a;
        LegReactions {
            revolute_axis: a,
            revolute_force: fr,
            revolute_moment: mrv,
            prismatic_force: lateral,
            drive: tau,
            prismatic_moment: mpm,
            ball_force: fs,
        }
    }
}

/// All joint reactions at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reactions {
    /// Per leg.
    pub legs: [LegReactions; 3],
}

/// Normal forces of the nine joints (docs/model.md §7), N.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Normals {
    /// N_R,n = |F_R ⟂ axis| (radial).
    pub revolute: [f64; 3],
    /// N_P,n = |prismatic force ⟂ u_n|.
    pub prismatic: [f64; 3],
    /// N_S,n = |F_S|.
    pub spherical: [f64; 3],
}

impl Normals {
    /// As a 9-vector ordered (R1, R2, R3, P1, P2, P3, S1, S2, S3).
    pub fn to_array(&self) -> [f64; 9] {
        let mut a = [0.0; 9];
        a[..3].copy_from_slice(&self.revolute);
        a[3..6].copy_from_slice(&self.prismatic);
        a[6..].copy_from_slice(&self.spherical);
        a
    }
    /// From a 9-vector ordered (R1, R2, R3, P1, P2, P3, S1, S2, S3).
    pub fn from_array(a: &[f64; 9]) -> Self {
        Normals {
            revolute: [a[0], a[1], a[2]],
            prismatic: [a[3], a[4], a[5]],
            spherical: [a[6], a[7], a[8]],
        }
    }
}

/// The name of joint j in the (R1..R3, P1..P3, S1..S3) order.
pub fn joint_name(j: usize) -> String {
    let kind = ["R", "P", "S"][j / 3];
    format!("{kind}{}", j % 3 + 1)
}

impl Reactions {
    /// Drive forces τ (N).
    pub fn drive(&self) -> Vector3<f64> {
        Vector3::from_fn(|n, _| self.legs[n].drive)
    }

    /// All reaction components as one array, per leg: F_R (3), M_R (3, y = 0), the lateral
    /// prismatic force (3), M_P (3), F_S (3), τ (1); fixed-frame components, SI. For comparing
    /// two solutions component by component.
    pub fn components(&self) -> [f64; 48] {
        let mut v = [0.0; 48];
        for (n, l) in self.legs.iter().enumerate() {
            let o = 16 * n;
            for (k, x) in [
                l.revolute_force,
                l.revolute_moment,
                l.prismatic_force,
                l.prismatic_moment,
                l.ball_force,
            ]
            .iter()
            .enumerate()
            {
                v[o + 3 * k..o + 3 * k + 3].copy_from_slice(x.as_slice());
            }
            v[o + 15] = l.drive;
        }
        v
    }

    /// Reactions => normal forces (docs/model.md §7).
    pub fn normals(&self) -> Normals {
        let perp = |l: &LegReactions| {
            let (f, a) = (l.revolute_force, l.revolute_axis);
            (f - a * a.dot(&f)).norm()
        };
        Normals {
            revolute: std::array::from_fn(|n| perp(&self.legs[n])),
            prismatic: std::array::from_fn(|n| self.legs[n].prismatic_force.norm()),
            spherical: std::array::from_fn(|n| self.legs[n].ball_force.norm()),
        }
    }

    /// The reactions from the 42-vector of unknowns (in physical units).
    pub fn from_unknowns(kin: &Kinematics, y: &[f64]) -> Self {
        Reactions {
            legs: std::array::from_fn(|n| {
                let o = 14 * n;
                let u = kin.legs[n].u;
                let ay = kin.axes[n];
                let a = ay.cross(&u);
                let (e1, e2) = leg_plane_basis(&ay);
                LegReactions {
                    revolute_axis: ay,
                    revolute_force: Vector3::new(y[o], y[o + 1], y[o + 2]),
                    revolute_moment: e1 * y[o + 3] + e2 * y[o + 4],
                    prismatic_force: a * y[o + 5] + ay * y[o + 6],
                    drive: y[o + 7],
                    prismatic_moment: Vector3::new(y[o + 8], y[o + 9], y[o + 10]),
                    ball_force: Vector3::new(y[o + 11], y[o + 12], y[o + 13]),
                }
            }),
        }
    }
}

/// Skew matrix \[r\]× with \[r\]× v = r × v.
pub fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// Inertial minus gravity force and Euler moment of a body: (m a − m g, I_w α + ω × I_w ω),
/// with I_w = R I Rᵀ.
pub fn inertial_wrench(
    m: f64,
    inertia: &Matrix3<f64>,
    b: &BodyMotion,
    g: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let iw = b.rot * inertia * b.rot.transpose();
    (
        m * (b.acc - g),
        iw * b.alpha + b.omega.cross(&(iw * b.omega)),
    )
}

/// `(robot, kinematics) => A` (42 × 42, physical units): the coefficient matrix of the
/// reaction unknowns. Depends on the pose only.
pub fn coefficient_matrix(robot: &Robot, kin: &Kinematics) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(N_UNKNOWNS, N_UNKNOWNS);
    let cp = kin.platform.pos;
    let put = |a: &mut DMatrix<f64>, r: usize, c: usize, m: &Matrix3<f64>| {
        a.fixed_view_mut::<3, 3>(r, c).copy_from(m);
    };
    let id = Matrix3::identity();
    for n in 0..3 {
        let lk = &kin.legs[n];
        let o = 14 * n;
        let (rb, rr) = (6 * (1 + 2 * n), 6 * (2 + 2 * n));
        let u = lk.u;
        let ay = kin.axes[n];
        let an = ay.cross(&u);
        let (e1, e2) = leg_plane_basis(&ay);
        let rn = robot.geometry.base_joints[n];
        let (cb, cr) = (lk.base.pos, lk.rod.pos);
        // Columns of F_P = a F_a + ŷ F_y + u τ.
        let fp_cols = [(o + 5, an), (o + 6, ay), (o + 7, u)];
        // Base: F_R − F_P = …;  M_R + (R − c_b) × F_R − M_P − (c_r − c_b) × F_P = …
        put(&mut a, rb, o, &id);
        put(&mut a, rb + 3, o, &skew(&(rn - cb)));
        // M_R = e1 M_1 + e2 M_2 (⟂ a_n; e1 = x̂, e2 = ẑ for a_n = ŷ).
        for i in 0..3 {
            a[(rb + 3 + i, o + 3)] = e1[i];
            a[(rb + 3 + i, o + 4)] = e2[i];
        }
        put(&mut a, rb + 3, o + 8, &(-id));
        for &(c, dir) in &fp_cols {
            for i in 0..3 {
                a[(rb + i, c)] = -dir[i];
            }
            let m = -(cr - cb).cross(&dir);
            for i in 0..3 {
                a[(rb + 3 + i, c)] = m[i];
            }
            // Rod: F_P − F_S = …
            for i in 0..3 {
                a[(rr + i, c)] = dir[i];
            }
        }
        // Rod: F_P − F_S = …;  M_P − (S − c_r) × F_S = …
        put(&mut a, rr, o + 11, &(-id));
        put(&mut a, rr + 3, o + 8, &id);
        put(&mut a, rr + 3, o + 11, &(-skew(&(lk.s - cr))));
        // Platform: Σ F_S = …;  Σ (S_n − c_p) × F_S = …
        put(&mut a, 0, o + 11, &id);
        put(&mut a, 3, o + 11, &skew(&(lk.s - cp)));
    }
    a
}

/// `(robot, kinematics, friction) => b` (42, physical units): inertia, gravity, load and the
/// friction pairs moved to the right-hand side.
pub fn right_hand_side(robot: &Robot, kin: &Kinematics, fr: &FrictionLoads) -> DVector<f64> {
    let mut b = DVector::zeros(N_UNKNOWNS);
    let g = robot.gravity;
    let set = |b: &mut DVector<f64>, r: usize, f: Vector3<f64>, m: Vector3<f64>| {
        b.fixed_rows_mut::<3>(r).copy_from(&f);
        b.fixed_rows_mut::<3>(r + 3).copy_from(&m);
    };
    // Platform
    let (f, mut m) = inertial_wrench(
        robot.platform.mass,
        &robot.platform.inertia,
        &kin.platform,
        &g,
    );
    let load = &robot.load;
    m -= load.moment + (kin.o2 - kin.platform.pos).cross(&load.force);
    for ts in &fr.spherical {
        m -= ts;
    }
    set(&mut b, 0, f - load.force, m);
    for n in 0..3 {
        let lk = &kin.legs[n];
        let fp = fr.prismatic[n] * lk.u;
        let (f, m) = inertial_wrench(robot.base.mass, &robot.base.inertia, &lk.base, &g);
        set(
            &mut b,
            6 * (1 + 2 * n),
            f + fp,
            m - fr.revolute[n] * kin.axes[n],
        );
        let (f, m) = inertial_wrench(robot.rod.mass, &robot.rod.inertia, &lk.rod, &g);
        set(&mut b, 6 * (2 + 2 * n), f - fp, m + fr.spherical[n]);
    }
    b
}

/// Rank and conditioning of the reaction system (docs/model.md §4: reported, never hidden).
#[derive(Debug, Clone, PartialEq)]
pub struct SystemDiagnostics {
    /// Numerical rank of the non-dimensionalised A (σ_i > RANK_TOL·σ_max).
    pub rank: usize,
    /// Singular values of the non-dimensionalised A, descending.
    pub singular_values: Vec<f64>,
    /// σ_min / σ_max.
    pub sigma_min_rel: f64,
    /// Dimension of the self-stress space (42 − rank): reactions in equilibrium with no load.
    pub self_stress: usize,
    /// Norm of the part of the right-hand side outside the range of A (non-dimensionalised,
    /// N): the unbalanced wrench that no set of reactions can carry. 0 when regular.
    pub unbalanced: f64,
    /// `unbalanced` relative to |b|.
    pub unbalanced_rel: f64,
}

impl SystemDiagnostics {
    /// True when A has full rank 42.
    pub fn is_regular(&self) -> bool {
        self.rank == N_UNKNOWNS
    }
}

/// The 42 × 42 system at one pose, factored once by SVD; friction changes only the
/// right-hand side (`solve` is cheap after `new`).
pub struct DenseSystem {
    svd: nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>,
    /// The non-dimensionalised A (for the residual check of [`DenseSystem::solve`]).
    scaled: DMatrix<f64>,
    /// Row scale (1 for force rows, 1/L_c for moment rows).
    row_scale: DVector<f64>,
    /// Column scale (1 for forces, L_c for moments): y = col_scale ∘ ỹ.
    col_scale: DVector<f64>,
    rank: usize,
    singular_values: Vec<f64>,
}

impl DenseSystem {
    /// `(robot, kinematics) => SVD of the scaled A`.
    pub fn new(robot: &Robot, kin: &Kinematics) -> Self {
        let lc = robot.geometry.characteristic_length();
        let mut row_scale = DVector::from_element(N_UNKNOWNS, 1.0);
        for b in 0..7 {
            for i in 3..6 {
                row_scale[6 * b + i] = 1.0 / lc;
            }
        }
        let mut col_scale = DVector::from_element(N_UNKNOWNS, 1.0);
        for n in 0..3 {
            for c in [3, 4, 8, 9, 10] {
                col_scale[14 * n + c] = lc;
            }
        }
        let a = coefficient_matrix(robot, kin);
        let scaled = DMatrix::from_fn(N_UNKNOWNS, N_UNKNOWNS, |i, j| {
            a[(i, j)] * row_scale[i] * col_scale[j]
        });
        // Finiteness first and a bounded iteration count: nalgebra's SVD does not return on a
        // matrix holding inf/NaN. A non-finite or non-converging system has no usable rank:
        // it is reported as rank 0 (singular values NaN), never solved. The convergence
        // tolerance is nalgebra's own default, 5ε: with ε alone the factorisation came back
        // inaccurate on some regular systems (out-of-plane rod moments off by ~1e-5 N·m, the
        // body balances violated by that much; found by the real-time-vs-dense property test).
        let usable = scaled.iter().all(|v| v.is_finite());
        let svd = usable
            .then(|| {
                scaled
                    .clone()
                    .try_svd(true, true, 5.0 * f64::EPSILON, SVD_MAX_ITER)
            })
            .flatten();
        let Some(svd) = svd else {
            let zero = DMatrix::zeros(N_UNKNOWNS, N_UNKNOWNS);
            return DenseSystem {
                svd: zero.svd(true, true),
                scaled,
                row_scale,
                col_scale,
                rank: 0,
                singular_values: vec![f64::NAN; N_UNKNOWNS],
            };
        };
        let mut sv: Vec<f64> = svd.singular_values.iter().cloned().collect();
        sv.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
        let smax = sv[0];
        let rank = sv.iter().filter(|&&s| s > RANK_TOL * smax).count();
        DenseSystem {
            svd,
            scaled,
            row_scale,
            col_scale,
            rank,
            singular_values: sv,
        }
    }

    /// Numerical rank.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// `b => y`: the minimum-norm least-squares solution of A y = b in physical units
    /// (y = col_scale ∘ Ã⁺ (row_scale ∘ b), singular values below RANK_TOL·σ_max dropped).
    ///
    /// On a regular system the solution is checked: if the scaled residual |Ã ỹ − b̃| exceeds
    /// [`SOLVE_RESIDUAL_TOL`]·|b̃| (nalgebra's SVD occasionally returns inaccurate singular
    /// vectors on a regular 42 × 42 system: found on the `tsai-3rps` trajectory at t = 0.872 s,
    /// residual 6.4 N of |b̃| = 185 N), the system is solved again by LU with full pivoting.
    /// Where the SVD solution passes the check it is returned unchanged.
    pub fn solve(&self, b: &DVector<f64>) -> DVector<f64> {
        let bs = b.component_mul(&self.row_scale);
        let smax = self.singular_values[0];
        let mut ys = self
            .svd
            .solve(&bs, RANK_TOL * smax)
            .unwrap_or_else(|_| DVector::zeros(N_UNKNOWNS));
        if self.rank == N_UNKNOWNS {
            let resid = (&self.scaled * &ys - &bs).norm();
            if !(resid <= SOLVE_RESIDUAL_TOL * bs.norm()) {
                if let Some(y) = self.scaled.clone().full_piv_lu().solve(&bs) {
                    ys = y;
                }
            }
        }
        ys.component_mul(&self.col_scale)
    }

    /// `b => |b̃ − U_r U_rᵀ b̃|`: the norm of the part of the non-dimensionalised b̃ = row_scale ∘ b
    /// outside the range of A (U_r: left singular vectors with σ > RANK_TOL·σ_max), N.
    pub fn residual(&self, b: &DVector<f64>) -> f64 {
        let bs = b.component_mul(&self.row_scale);
        let smax = self.singular_values[0];
        let u = self.svd.u.as_ref().expect("u computed");
        let mut proj = DVector::zeros(N_UNKNOWNS);
        for (i, s) in self.svd.singular_values.iter().enumerate() {
            if *s > RANK_TOL * smax {
                let col = u.column(i);
                proj += col * col.dot(&bs);
            }
        }
        (&bs - proj).norm()
    }

    /// `b => diagnostics`: rank, singular values and the unbalanced part of b.
    pub fn diagnose(&self, b: &DVector<f64>) -> SystemDiagnostics {
        let resid = self.residual(b);
        let bn = b.component_mul(&self.row_scale).norm();
        let sv = &self.singular_values;
        SystemDiagnostics {
            rank: self.rank,
            singular_values: sv.clone(),
            sigma_min_rel: sv[N_UNKNOWNS - 1] / sv[0],
            self_stress: N_UNKNOWNS - self.rank,
            unbalanced: resid,
            unbalanced_rel: if bn > 0.0 { resid / bn } else { 0.0 },
        }
    }

    /// `(robot, kinematics, friction) => reactions` (physical units). Only meaningful when
    /// the system is regular; singular systems give the minimum-norm least-squares answer,
    /// which callers must not present as valid (see [`DenseSystem::rank`]).
    pub fn reactions(&self, robot: &Robot, kin: &Kinematics, fr: &FrictionLoads) -> Reactions {
        let y = self.solve(&right_hand_side(robot, kin, fr));
        Reactions::from_unknowns(kin, y.as_slice())
    }
}

/// `(robot, kinematics) => diagnostics` of the frictionless reaction system.
pub fn diagnose(robot: &Robot, kin: &Kinematics) -> SystemDiagnostics {
    let sys = DenseSystem::new(robot, kin);
    sys.diagnose(&right_hand_side(robot, kin, &FrictionLoads::zero()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{inverse_kinematics, State};
    use crate::model::presets::preset;

    /// The robot's harmonic trajectory (the paper's eq. 29 for the presets) at time t.
    fn paper_state(robot: &Robot, t: f64) -> State {
        crate::trajectory::state_at(robot, t).expect("harmonic trajectory")
    }

    #[test]
    fn canonical_variant_cross_check_values() {
        // docs/model.md §4: τ_ideal at t = 0 and t = 0.3 s on zhang2018-regular.
        let robot = preset("zhang2018-regular").unwrap();
        for (t, want) in [
            (0.0, [-488.67, 474.70, 118.62]),
            (0.3, [-499.05, 487.12, 129.69]),
        ] {
            let kin = inverse_kinematics(&robot, &paper_state(&robot, t));
            let sys = DenseSystem::new(&robot, &kin);
            assert_eq!(sys.rank(), 42);
            let tau = sys.reactions(&robot, &kin, &FrictionLoads::zero()).drive();
            for n in 0..3 {
                assert!(
                    (tau[n] - want[n]).abs() < 0.006,
                    "t={t} leg {n}: {} vs {}",
                    tau[n],
                    want[n]
                );
            }
        }
    }

    #[test]
    fn paper_robot_rank_deficient() {
        // docs/model.md §4: rank 41 at every pose (one uncontrolled twist ξ*, one self-stress);
        // on the paper's case the total wrench does work on ξ*: an unbalanced residual.
        let robot = preset("zhang2018").unwrap();
        let kin = inverse_kinematics(&robot, &State::at_rest(crate::Pose::new(0.01, 0.5, 1.2)));
        let d = diagnose(&robot, &kin);
        assert_eq!(d.rank, 41);
        assert_eq!(d.self_stress, 1);
        let kin = inverse_kinematics(&robot, &paper_state(&robot, 0.2));
        let d = diagnose(&robot, &kin);
        assert_eq!(d.rank, 41);
        assert!(d.unbalanced > 1.0, "unbalanced {}", d.unbalanced);
        // The regular variant: full rank, nothing unbalanced.
        let robot = preset("zhang2018-regular").unwrap();
        let kin = inverse_kinematics(&robot, &paper_state(&robot, 0.2));
        let d = diagnose(&robot, &kin);
        assert_eq!(d.rank, 42);
        assert!(d.unbalanced_rel < 1e-12, "unbalanced {}", d.unbalanced_rel);
    }

    #[test]
    fn reactions_satisfy_every_body_balance() {
        // Each body's equations re-evaluated from the reactions struct, independently of A.
        let robot = preset("zhang2018-regular").unwrap();
        let kin = inverse_kinematics(&robot, &paper_state(&robot, 0.37));
        let fr = FrictionLoads {
            revolute: [0.3, -0.2, 0.1],
            prismatic: [5.0, -4.0, 3.0],
            spherical: [
                Vector3::new(0.1, 0.2, 0.3),
                Vector3::new(-0.1, 0.05, 0.0),
                Vector3::new(0.0, 0.0, 0.4),
            ],
        };
        let r = DenseSystem::new(&robot, &kin).reactions(&robot, &kin, &fr);
        let g = robot.gravity;
        let ay = crate::kinematics::axis();
        let mut fsum = robot.load.force;
        let mut msum = robot.load.moment;
        for n in 0..3 {
            let (lk, lr) = (&kin.legs[n], &r.legs[n]);
            let fp = lr.prismatic_force + (lr.drive + fr.prismatic[n]) * lk.u;
            // base
            let (fi, mi) = inertial_wrench(robot.base.mass, &robot.base.inertia, &lk.base, &g);
            let f = lr.revolute_force - fp;
            let m = lr.revolute_moment
                + (robot.geometry.base_joints[n] - lk.base.pos).cross(&lr.revolute_force)
                - lr.prismatic_moment
                - (lk.rod.pos - lk.base.pos).cross(&fp)
                + fr.revolute[n] * ay;
            assert!((f - fi).norm() < 1e-9 && (m - mi).norm() < 1e-9);
            assert!(lr.revolute_moment.y == 0.0 && lr.prismatic_force.dot(&lk.u).abs() < 1e-12);
            // rod
            let (fi, mi) = inertial_wrench(robot.rod.mass, &robot.rod.inertia, &lk.rod, &g);
            let f = fp - lr.ball_force;
            let m =
                lr.prismatic_moment - (lk.s - lk.rod.pos).cross(&lr.ball_force) - fr.spherical[n];
            assert!((f - fi).norm() < 1e-9 && (m - mi).norm() < 1e-9);
            fsum += lr.ball_force;
            msum += (lk.s - kin.platform.pos).cross(&lr.ball_force) + fr.spherical[n];
        }
        let (fi, mi) = inertial_wrench(
            robot.platform.mass,
            &robot.platform.inertia,
            &kin.platform,
            &g,
        );
        assert!((fsum - fi).norm() < 1e-9 && (msum - mi).norm() < 1e-9);
    }
}
