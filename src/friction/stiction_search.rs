//! The consistent stick/slip mode search of exact stiction (docs/model.md §11.2):
//! `(affine data at X, Ẋ; τ; friction; current joint states; joints to decide) => consistent
//! joint states and the solve under them | jamming`.
//!
//! The *decidable* joints Z are every joint with a Coulomb term that is stuck now or at zero
//! speed (the `undecided` ones). A candidate mode is a stuck set S ⊆ Z; the joints of Z \ S
//! slip from zero speed with their friction opposing their relative acceleration; the joints
//! outside Z keep their sliding directions. A candidate is *consistent* when
//! 1. the coupled solve under it succeeds (a normal-force fixed point exists and the stuck
//!    joints' acceleration constraints can all hold);
//! 2. every stuck joint's friction lies inside its static cone: |λ_j| ≤ k_j μ_s r_j N_j (for the
//!    ball joint the torque vector's magnitude), with k_j = 1 − [`STICK_MARGIN`] for a joint
//!    arriving from sliding, 1 for a stuck joint whose cone margin just crossed zero, and
//!    1 + [`CONE_TOL`] for the others. The stuck friction is first the minimum-norm
//!    distribution of the solve ([`crate::dynamics::forward::solve`]: redundant constraints,
//!    e.g. a ball joint's out-of-plane components, carry none), or for a locked structure (all
//!    three prismatic joints stuck) the prismatic joints alone with zero passive friction. If
//!    a cone is exceeded and the stuck joints' constraints overlap (the friction is statically
//!    indeterminate), the feasibility correction: every stuck joint carries friction, chosen
//!    by the weighted minimum norm min Σ (λ_j/d_j)² with d_j = s_j μ_s r_j N_j, the scales
//!    re-weighted by Lawson's rule s_j ← s_j/√u_j (u_j the cone utilisation) for at most
//!    [`DIST_ITER`] rounds, accepted as soon as every cone holds (a heuristic for the
//!    distribution of least maximal utilisation: it may miss a feasible one). The weights are
//!    kept while the mode lasts, so the switching functions watch the same distribution;
//! 3. every slipping joint of Z accelerates along its direction d_j (a_j·d_j > 0), d_j being
//!    the direction of its own relative acceleration under the mode: a fixed point found by
//!    iteration from the accelerations a_j,0 with those joints frictionless ([`DIR_ITER`]
//!    rounds, ball directions to [`DIR_TOL`]); when that start cycles (e.g. two joints whose
//!    directions flip together each round), the iteration restarts from every pattern of the
//!    start's signs flipped, fewer flips first (up to [`SIGN_STARTS_MAX`] joints). A joint
//!    whose acceleration is round-off, |a_j| ≤ [`SLIP_ZERO_ACC`]·|a_j,0| (a breakaway exactly
//!    on the cone with μ_s = μ_c: the kinetic friction equals the friction that was needed),
//!    starts to slip along its current direction.
//!
//! Order of the search: (A) the current stuck set with every joint of Z stuck; while cones are
//! exceeded, release exactly those joints (they slip) and re-check — at most |Z| rounds, the
//! stuck set only shrinks. (B) If (A) ends in an inconsistent candidate, enumerate all subsets
//! of Z (at most 2⁹ = 512) in the order: larger stuck set first (the maximal stuck set), then
//! fewer currently stuck joints released, then the lower bit mask (R1 = bit 0 … S3 = bit 8); the
//! first consistent one is taken. A candidate whose stuck joints lock every task freedom
//! (rank W_S = 3) while some joint of Z slips is rejected without a solve (a locked mechanism
//! cannot accelerate a slipping joint). No consistent candidate is jamming.

use crate::dynamics::forward::{solve_weighted_into, Forward, ForwardError, Modes};
use crate::dynamics::forward_affine::{components, Affine, LoadVector, NF};
use crate::dynamics::newton_euler::joint_name;
use crate::friction::coupled::NormalVector;
use crate::friction::stiction::{cone_coefficients, part, solver_modes, JointState};
use crate::model::Friction;
use nalgebra::{SMatrix, Vector3};

/// Relative tolerance of the cone test of a stuck joint kept stuck:
/// |λ| ≤ (1 + CONE_TOL)·μ_s r N.
pub const CONE_TOL: f64 = 1e-9;

/// A joint that arrives at zero speed from sliding sticks only while |λ| ≤ (1 − STICK_MARGIN)·
/// μ_s r N: on the cone's boundary (e.g. two joints whose speeds are tied reversing together)
/// it slides on rather than sticking for an instant.
pub const STICK_MARGIN: f64 = 1e-6;

/// Largest number of rounds of the slip-direction fixed point of one candidate.
pub const DIR_ITER: usize = 12;

/// Convergence of a ball joint's slip direction (change of the unit vector between rounds).
pub const DIR_TOL: f64 = 1e-9;

/// Up to this many joints slipping from zero speed, a slip-direction fixed point that does
/// not settle from the frictionless directions is restarted from every pattern of their signs
/// flipped (2^k starts); above it only the frictionless start is tried.
pub const SIGN_STARTS_MAX: usize = 6;

/// A joint slipping from zero speed whose acceleration is at most this fraction of its
/// frictionless one (|a_j| ≤ SLIP_ZERO_ACC·|a_j,0|) starts to slip with zero acceleration
/// along its direction: a breakaway exactly on the cone with μ_s = μ_c, where the kinetic
/// friction equals the friction that was needed (a_j is round-off there, ~1e-14 relative, and
/// its direction noise).
pub const SLIP_ZERO_ACC: f64 = 1e-9;

/// Rounds of the feasibility correction (Lawson re-weighting) of one stuck set.
pub const DIST_ITER: usize = 40;

/// Relative threshold (on the eigenvalues of W_Sᵀ W_S against the largest of Wᵀ W) for a stuck
/// set to lock a task freedom: the stuck-constraint threshold of the solve
/// ([`crate::dynamics::forward::STUCK_RANK_TOL`]).
pub const LOCK_RANK_TOL: f64 = crate::dynamics::forward::STUCK_RANK_TOL;

/// Why no consistent stick/slip mode was found.
#[derive(Debug, Clone, PartialEq)]
pub enum DecideError {
    /// No consistent mode among the candidates of the decidable joints.
    Jamming {
        /// The decidable joints (R1..R3 = 0..2, P1..P3 = 3..5, S1..S3 = 6..8).
        joints: Vec<usize>,
        /// Candidate modes examined.
        candidates: usize,
        /// Why the first candidate (all decidable joints stuck) failed.
        first: String,
    },
}

impl std::fmt::Display for DecideError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DecideError::Jamming { joints, first, .. } if joints.is_empty() => write!(
                f,
                "friction jamming: no consistent stick/slip mode with every joint sliding \
                 (no joint at zero speed; the sliding mode: {first})"
            ),
            DecideError::Jamming {
                joints,
                candidates,
                first,
            } => write!(
                f,
                "friction jamming: no consistent stick/slip mode for joints {} ({candidates} \
                 candidate modes examined; with all of them stuck: {first})",
                joints
                    .iter()
                    .map(|&j| joint_name(j))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// A consistent mode: the joint states, the solve under them and the weights of the stuck
/// friction distribution ([`crate::dynamics::forward::solve_weighted_into`]; None: the plain
/// minimum norm), to be kept while the mode lasts.
pub type Decision = ([JointState; 9], Forward, Option<LoadVector>);

/// The outcome of one candidate.
enum Outcome {
    /// Consistent: the states, the solve under them and the weights of the stuck friction
    /// distribution (None: the plain minimum norm).
    Consistent(Box<Decision>),
    /// Stuck joints whose cone is exceeded.
    Exceeded(Vec<usize>),
    /// Inconsistent for another reason (message).
    Inconsistent(String),
}

/// The search's fixed inputs.
struct Search<'a> {
    af: &'a Affine,
    tau: &'a Vector3<f64>,
    p: &'a Friction,
    states: &'a [JointState; 9],
    undecided: &'a [bool; 9],
    viscous: &'a LoadVector,
    warm: Option<&'a NormalVector>,
    zset: [bool; 9],
    /// The largest eigenvalue of Wᵀ W (the scale of [`LOCK_RANK_TOL`]), once per search.
    w_scale: f64,
}

/// `(W, stuck set) => rank of the stuck rows W_S` (eigenvalues of W_Sᵀ W_S above
/// [`LOCK_RANK_TOL`] times the largest of Wᵀ W).
pub fn stuck_rank(w: &SMatrix<f64, NF, 3>, stuck: &[bool; 9]) -> usize {
    stuck_rank_scaled(w, stuck, rank_scale(w))
}

/// `W => the largest eigenvalue of Wᵀ W`, the scale of [`stuck_rank`]'s threshold.
fn rank_scale(w: &SMatrix<f64, NF, 3>) -> f64 {
    (w.transpose() * w).symmetric_eigenvalues().amax()
}

/// [`stuck_rank`] with the scale ([`rank_scale`]) given: `(W, stuck set, largest eigenvalue
/// of Wᵀ W) => rank of W_S`.
fn stuck_rank_scaled(w: &SMatrix<f64, NF, 3>, stuck: &[bool; 9], full: f64) -> usize {
    let mut ws = SMatrix::<f64, NF, 3>::zeros();
    for j in (0..9).filter(|&j| stuck[j]) {
        let (o, len) = components(j);
        for i in o..o + len {
            ws.set_row(i, &w.row(i));
        }
    }
    if !(full > 0.0) {
        return 0;
    }
    let e = (ws.transpose() * ws).symmetric_eigenvalues();
    e.iter().filter(|&&x| x > LOCK_RANK_TOL * full).count()
}

impl Search<'_> {
    /// [`stuck_rank`] on the search's W with its scale computed once.
    fn rank(&self, stuck: &[bool; 9]) -> usize {
        stuck_rank_scaled(&self.af.w, stuck, self.w_scale)
    }

    fn solve(&self, states: &[JointState; 9]) -> Result<Forward, ForwardError> {
        self.solve_w(states, None)
    }

    fn solve_w(
        &self,
        states: &[JointState; 9],
        weights: Option<&LoadVector>,
    ) -> Result<Forward, ForwardError> {
        let modes: Modes = solver_modes(self.p, states, &self.af.v);
        let mut fw = Forward::zeroed();
        solve_weighted_into(
            &mut fw,
            self.af,
            self.tau,
            &modes,
            self.viscous,
            self.warm,
            weights,
        )?;
        Ok(fw)
    }

    /// The stuck joints (solver mode stuck) whose friction exceeds k_j μ_s r N.
    fn exceeded(&self, cand: &[JointState; 9], fw: &Forward) -> Vec<usize> {
        (0..9)
            .filter(|&j| cand[j] == JointState::Stick)
            .filter(|&j| {
                let (_, mu_s) = cone_coefficients(self.p, j);
                part(&fw.loads, j).norm() > self.cone_factor(j) * mu_s * fw.normals[j] + 1e-300
            })
            .collect()
    }

    /// The feasibility correction of a statically indeterminate stuck set (module doc): every
    /// stuck joint carries friction (a locked structure's passive joints too), distributed by
    /// the weighted minimum norm with weights d_j = s_j μ_s r_j N_j, the scales s_j updated
    /// by Lawson's rule s_j ← s_j / √u_j (u_j = |λ_j| / μ_s r_j N_j, the cone utilisation) for
    /// [`DIST_ITER`] rounds: `(candidate, released joints, their frictionless accelerations'
    /// magnitudes) => consistent decision | None`.
    fn redistribute(
        &self,
        cand: &[JointState; 9],
        released: &[usize],
        acc0: &[f64],
    ) -> Option<Decision> {
        let mut cs = *cand;
        for st in cs.iter_mut() {
            if *st == JointState::StickPassive {
                *st = JointState::Stick;
            }
        }
        let stuck: [bool; 9] = std::array::from_fn(|j| cs[j] == JointState::Stick);
        // Only a set whose joints' constraints overlap is indeterminate.
        let own: usize = (0..9)
            .filter(|&j| stuck[j])
            .map(|j| {
                let mut one = [false; 9];
                one[j] = true;
                self.rank(&one)
            })
            .sum();
        if own <= self.rank(&stuck) {
            return None;
        }
        let mut fw = self.solve(&cs).ok()?;
        let mut scale = [1.0f64; 9];
        for _ in 0..DIST_ITER {
            let mut d = LoadVector::zeros();
            for j in (0..9).filter(|&j| stuck[j]) {
                let (_, mu_s) = cone_coefficients(self.p, j);
                let c = (scale[j] * mu_s * fw.normals[j]).max(1e-12);
                let (o, len) = components(j);
                for i in o..o + len {
                    d[i] = c;
                }
            }
            fw = self.solve_w(&cs, Some(&d)).ok()?;
            if self.exceeded(&cs, &fw).is_empty() {
                let acc = self.joint_acc(&fw);
                let ok = released.iter().zip(acc0).all(|(&j, &sc)| match cs[j] {
                    JointState::Slip { dir } => {
                        let a = part(&acc, j);
                        a.dot(&dir) > 0.0 || a.norm() <= SLIP_ZERO_ACC * sc
                    }
                    _ => true,
                });
                return ok.then_some((cs, fw, Some(d)));
            }
            for j in (0..9).filter(|&j| stuck[j]) {
                let (_, mu_s) = cone_coefficients(self.p, j);
                let u = part(&fw.loads, j).norm() / (mu_s * fw.normals[j]).max(1e-300);
                scale[j] /= u.max(1e-3).sqrt();
            }
            let smax = scale.iter().cloned().fold(0.0, f64::max);
            scale.iter_mut().for_each(|s| *s /= smax);
        }
        None
    }

    fn joint_acc(&self, fw: &Forward) -> LoadVector {
        self.af.w * fw.acc + self.af.w_b
    }

    /// The cone factor k_j of a stuck joint (module doc).
    fn cone_factor(&self, j: usize) -> f64 {
        if self.undecided[j] && matches!(self.states[j], JointState::Slip { .. }) {
            1.0 - STICK_MARGIN
        } else if self.undecided[j] {
            1.0
        } else {
            1.0 + CONE_TOL
        }
    }

    /// The slip directions of the released joints (module doc, condition 3): the fixed point
    /// d_j = â_j iterated ([`Self::settle`]) from the frictionless directions `base`, and, when
    /// that does not settle, from every pattern of their signs flipped (at most
    /// 2^[`SIGN_STARTS_MAX`] starts, fewer flips first): `(candidate, released joints, base
    /// directions, |a_j,0| of each) => (states with the directions, the solve under them) | why
    /// not`.
    fn slip_directions(
        &self,
        cand: &[JointState; 9],
        released: &[usize],
        base: &[Vector3<f64>],
        scale: &[f64],
    ) -> Result<([JointState; 9], Forward), String> {
        let k = released.len();
        let mut patterns: Vec<usize> = if k <= SIGN_STARTS_MAX {
            (0..1usize << k).collect()
        } else {
            vec![0]
        };
        patterns.sort_by_key(|&m| (m.count_ones(), m));
        let mut first = None;
        for m in patterns {
            let start: Vec<Vector3<f64>> = base
                .iter()
                .enumerate()
                .map(|(i, d)| if m & (1 << i) != 0 { -d } else { *d })
                .collect();
            match self.settle(cand, released, &start, scale) {
                Ok(r) => return Ok(r),
                Err(why) => {
                    first.get_or_insert(why);
                }
            }
        }
        Err(first.unwrap_or_default())
    }

    /// The fixed point d_j = â_j of the released joints' slip directions from `start`
    /// ([`DIR_ITER`] rounds, ball directions to [`DIR_TOL`]): `(candidate, released joints,
    /// start directions, |a_j,0| of each) => (states with directions d, the solve under d, every
    /// a_j·d_j > 0 or |a_j| ≤ [`SLIP_ZERO_ACC`]·|a_j,0|) | why not`.
    fn settle(
        &self,
        cand: &[JointState; 9],
        released: &[usize],
        start: &[Vector3<f64>],
        scale: &[f64],
    ) -> Result<([JointState; 9], Forward), String> {
        let mut cand = *cand;
        for (&j, d) in released.iter().zip(start) {
            cand[j] = JointState::Slip { dir: *d };
        }
        for _ in 0..=DIR_ITER {
            let fw = self.solve(&cand).map_err(|e| e.to_string())?;
            let acc = self.joint_acc(&fw);
            let mut next = cand;
            let mut done = true;
            for (i, &j) in released.iter().enumerate() {
                let a = part(&acc, j);
                let na = a.norm();
                if na <= SLIP_ZERO_ACC * scale[i] {
                    // Zero acceleration to round-off: it starts to slip along its direction.
                    continue;
                }
                if !(na > 0.0) {
                    return Err(format!(
                        "joint {} would slip without accelerating",
                        joint_name(j)
                    ));
                }
                let d_new = a / na;
                if let JointState::Slip { dir } = cand[j] {
                    if !(a.dot(&dir) > 0.0) || (d_new - dir).norm() > DIR_TOL {
                        done = false;
                    }
                }
                next[j] = JointState::Slip { dir: d_new };
            }
            if done {
                // The solve was made under `cand`'s directions, which every a_j follows.
                return Ok((cand, fw));
            }
            cand = next;
        }
        Err(format!(
            "the slip directions of joints {} do not settle",
            released
                .iter()
                .map(|&j| joint_name(j))
                .collect::<Vec<_>>()
                .join(", ")
        ))
    }

    /// `stuck set => outcome` (module doc, conditions 1–3).
    fn evaluate(&self, stuck: &[bool; 9]) -> Outcome {
        let released: Vec<usize> = (0..9).filter(|&j| self.zset[j] && !stuck[j]).collect();
        if !released.is_empty() && self.rank(stuck) >= 3 {
            return Outcome::Inconsistent(
                "the stuck joints lock the mechanism while others slip".into(),
            );
        }
        let locked = (3..6).all(|j| stuck[j]);
        let mut cand = *self.states;
        for j in (0..9).filter(|&j| self.zset[j]) {
            cand[j] = if !stuck[j] {
                JointState::Free
            } else if locked && j / 3 != 1 {
                JointState::StickPassive
            } else {
                JointState::Stick
            };
        }
        // Slip directions: the fixed point d_j = â_j, started from the accelerations with the
        // released joints frictionless, then from those starts with signs flipped.
        let fw0 = match self.solve(&cand) {
            Ok(fw) => fw,
            Err(e) => return Outcome::Inconsistent(e.to_string()),
        };
        let mut scale = Vec::with_capacity(released.len());
        let fw = if released.is_empty() {
            fw0
        } else {
            let acc0 = self.joint_acc(&fw0);
            let mut base = Vec::with_capacity(released.len());
            for &j in &released {
                let a = part(&acc0, j);
                let na = a.norm();
                scale.push(na);
                if !(na > 0.0) {
                    return Outcome::Inconsistent(format!(
                        "joint {} would slip without accelerating",
                        joint_name(j)
                    ));
                }
                base.push(a / na);
            }
            match self.slip_directions(&cand, &released, &base, &scale) {
                Ok((c, fw)) => {
                    cand = c;
                    fw
                }
                Err(why) => return Outcome::Inconsistent(why),
            }
        };
        // Static cones of the joints that carry friction as a constraint; if exceeded, the
        // feasibility correction of an indeterminate stuck set.
        let exceeded = self.exceeded(&cand, &fw);
        if exceeded.is_empty() {
            return Outcome::Consistent(Box::new((cand, fw, None)));
        }
        match self.redistribute(&cand, &released, &scale) {
            Some(d) => Outcome::Consistent(Box::new(d)),
            None => Outcome::Exceeded(exceeded),
        }
    }
}

/// `(affine data, τ (N), friction, current states, joints to decide, viscous loads, warm
/// normals) => (consistent states, the solve under them)` (module doc). Joints in `undecided`
/// are at zero sliding speed (or their cone margin crossed zero); every stuck joint is
/// decidable too.
pub fn decide(
    af: &Affine,
    tau: &Vector3<f64>,
    p: &Friction,
    states: &[JointState; 9],
    undecided: &[bool; 9],
    viscous: &LoadVector,
    warm: Option<&NormalVector>,
) -> Result<Decision, DecideError> {
    let zset: [bool; 9] = std::array::from_fn(|j| {
        states[j] != JointState::Free && (undecided[j] || states[j].is_stuck())
    });
    let s = Search {
        af,
        tau,
        p,
        states,
        undecided,
        viscous,
        warm,
        zset,
        w_scale: rank_scale(&af.w),
    };
    let mask_of = |st: &[bool; 9]| (0..9).fold(0usize, |m, j| m | ((st[j] as usize) << j));
    let mut tried = std::collections::HashSet::new();
    // (A) all decidable joints stuck, then release the exceeded cones.
    let mut stuck = zset;
    let mut first = None;
    loop {
        tried.insert(mask_of(&stuck));
        let o = s.evaluate(&stuck);
        match o {
            Outcome::Consistent(r) => return Ok(*r),
            Outcome::Exceeded(js) => {
                if first.is_none() {
                    first = Some(format!(
                        "static cone exceeded at {}",
                        js.iter()
                            .map(|&j| joint_name(j))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
                for j in js {
                    stuck[j] = false;
                }
            }
            Outcome::Inconsistent(why) => {
                first.get_or_insert(why);
                break;
            }
        }
    }
    // (B) every subset of Z, maximal stuck set first.
    let zj: Vec<usize> = (0..9).filter(|&j| zset[j]).collect();
    let mut subsets: Vec<[bool; 9]> = (0..1usize << zj.len())
        .map(|bits| {
            let mut st = [false; 9];
            for (k, &j) in zj.iter().enumerate() {
                st[j] = bits & (1 << k) != 0;
            }
            st
        })
        .collect();
    let key = |st: &[bool; 9]| {
        let size = st.iter().filter(|&&b| b).count();
        let released_stuck = (0..9).filter(|&j| states[j].is_stuck() && !st[j]).count();
        (std::cmp::Reverse(size), released_stuck, mask_of(st))
    };
    subsets.sort_by_key(key);
    for st in subsets {
        if !tried.insert(mask_of(&st)) {
            continue;
        }
        let o = s.evaluate(&st);
        if let Outcome::Consistent(r) = o {
            return Ok(*r);
        }
    }
    Err(DecideError::Jamming {
        joints: zj,
        candidates: tried.len(),
        first: first.unwrap_or_default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::TaskCoordinates;
    use crate::model::presets::preset;

    #[test]
    fn three_prismatic_rows_lock_the_regular_preset() {
        let robot = preset("zhang2018-regular").unwrap();
        let x = Vector3::new(0.0, 0.515, 65f64.to_radians());
        let af = Affine::new(
            &robot,
            TaskCoordinates::PAPER,
            &x,
            &Vector3::zeros(),
            [0.0; 3],
        )
        .unwrap();
        let mut st = [false; 9];
        assert_eq!(stuck_rank(&af.w, &st), 0);
        st[3] = true;
        assert_eq!(stuck_rank(&af.w, &st), 1);
        st[4] = true;
        assert_eq!(stuck_rank(&af.w, &st), 2);
        st[5] = true;
        assert_eq!(stuck_rank(&af.w, &st), 3);
        assert_eq!(stuck_rank(&af.w, &[true; 9]), 3);
    }
}
