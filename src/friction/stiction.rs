//! Exact (set-valued) Coulomb friction for forward dynamics (docs/model.md §11): the stick/slip
//! state of each joint, the switching functions the integrator watches, and the decision of a
//! consistent stick/slip mode when joints reach zero sliding speed or a stuck joint's cone is
//! exceeded: `(affine data, τ, joint states, joints to decide) => new joint states | jamming`.
//!
//! - A *sliding* joint j has a direction d_j (±1 for the revolute and prismatic joints, a unit
//!   vector for a ball joint) and the Coulomb load −μ_c r_j N_j d_j (r_j: the contact radius,
//!   1 for the prismatic joints); its switching function is the sliding speed along d_j,
//!   g_j = v_j·d_j, which reaches zero at a stop or reversal.
//! - A *stuck* joint has its sliding speed held at zero (a constraint of the solve) and its
//!   friction λ_j an unknown; g_j = μ_s r_j N_j − |λ_j| (for the ball joint the torque vector's
//!   magnitude) reaches zero at breakaway.
//! - When the three prismatic joints stick the mechanism is locked and the friction of the
//!   stuck passive joints is statically indeterminate: the prismatic joints carry it alone,
//!   the passive ones get zero (a distribution inside every cone if the prismatic cones hold,
//!   docs/model.md §11); they are flagged stuck.
//!
//! Decision ([`decide`]): the joints to decide are set stuck; then repeatedly: solve; release
//! every stuck joint whose needed friction exceeds its cone (beyond [`CONE_TOL`]), sliding
//! opposite to the friction it needed; accept when no cone is exceeded and every released
//! joint accelerates along its sliding direction. No consistent mode within
//! [`DECIDE_MAX_ITER`] rounds is jamming. Joints with no Coulomb term (μ_s r = 0) never switch.

use crate::dynamics::forward::{solve, Forward, ForwardError, Mode, Modes};
use crate::dynamics::forward_affine::{components, Affine, LoadVector};
use crate::friction::coupled::NormalVector;
use crate::model::{Friction, JointClass};
use nalgebra::Vector3;

/// Relative tolerance of the cone test: stuck while |λ| ≤ (1 + CONE_TOL)·μ_s r N.
pub const CONE_TOL: f64 = 1e-9;

/// A joint that arrives at zero speed from sliding sticks only while |λ| ≤ (1 − STICK_MARGIN)·
/// μ_s r N: on the cone's boundary (e.g. two joints whose speeds are tied reversing together)
/// it slides on rather than sticking for an instant.
pub const STICK_MARGIN: f64 = 1e-6;

/// Largest number of solve rounds of one decision.
pub const DECIDE_MAX_ITER: usize = 20;

/// A sliding speed at or below this (m/s at the sliding surface) counts as zero when a mode is
/// chosen at the start of a run.
pub const ZERO_SPEED: f64 = 1e-12;

/// The friction state of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointState {
    /// Sliding along `dir` (scalar joints: `dir.x` = ±1; ball joints: unit vector).
    Slip {
        /// Sliding direction.
        dir: Vector3<f64>,
    },
    /// Held at zero sliding speed; friction an unknown of the solve.
    Stick,
    /// Stuck passive joint of a locked structure (the prismatic joints carry the friction).
    StickPassive,
    /// No Coulomb term (μ_s r = 0): never switches (viscous friction only).
    Free,
}

impl JointState {
    /// True while the joint's sliding speed is held at zero by friction.
    pub fn is_stuck(&self) -> bool {
        matches!(self, JointState::Stick | JointState::StickPassive)
    }
}

/// Per-joint Coulomb data: (μ_c r, μ_s r) with r the contact radius (1 for prismatic).
pub fn cone_coefficients(p: &Friction, j: usize) -> (f64, f64) {
    let (class, r) = match j / 3 {
        0 => (JointClass::Revolute, p.revolute_radius),
        1 => (JointClass::Prismatic, 1.0),
        _ => (JointClass::Spherical, p.spherical_radius),
    };
    let c = p.class(class);
    (c.coulomb * r, c.stiction * r)
}

/// The joint's part of a [`LoadVector`] as a 3-vector (scalars in `.x`).
pub fn part(v: &LoadVector, j: usize) -> Vector3<f64> {
    let (o, len) = components(j);
    if len == 1 {
        Vector3::new(v[o], 0.0, 0.0)
    } else {
        v.fixed_rows::<3>(o).into_owned()
    }
}

/// `(friction, states, joint velocities) => solver modes`. A sliding ball joint's Coulomb
/// direction follows its relative angular velocity ω̂_rel, oriented along `dir` (continuous
/// through a reversal; exactly ±`dir` for the paper's family). Passive joints of a locked
/// structure carry no friction (module doc).
pub fn solver_modes(p: &Friction, states: &[JointState; 9], v: &LoadVector) -> Modes {
    let locked = (3..6).all(|j| states[j].is_stuck());
    std::array::from_fn(|j| match states[j] {
        JointState::Free => Mode::FREE,
        JointState::Stick => Mode::Stick,
        JointState::StickPassive if !locked => Mode::Stick,
        JointState::StickPassive => Mode::FREE,
        JointState::Slip { dir } => {
            let (mu_c, _) = cone_coefficients(p, j);
            let d = if j / 3 == 2 {
                let w = part(v, j);
                let nw = w.norm();
                if nw > 0.0 && w.dot(&dir) != 0.0 {
                    w * (w.dot(&dir).signum() / nw)
                } else {
                    dir
                }
            } else {
                dir
            };
            Mode::Slide {
                per_normal: -mu_c * d,
            }
        }
    })
}

/// `(friction, states, joint velocities, result) => switching functions g_j` (module doc):
/// sliding v·d (m/s or rad/s), stuck μ_s r N − |λ| (N or N·m); +1 for joints that never switch.
pub fn switching(p: &Friction, states: &[JointState; 9], v: &LoadVector, fw: &Forward) -> [f64; 9] {
    std::array::from_fn(|j| match states[j] {
        JointState::Free | JointState::StickPassive => 1.0,
        JointState::Slip { dir } => part(v, j).dot(&dir),
        JointState::Stick => {
            let (_, mu_s) = cone_coefficients(p, j);
            mu_s * fw.normals[j] - part(&fw.loads, j).norm()
        }
    })
}

/// `(friction, joint velocities) => initial states`: sliding along the sign (direction) of each
/// joint's speed; joints at zero speed ([`ZERO_SPEED`] at the surface) are returned in the
/// second array, to be decided by [`decide`].
pub fn initial_states(p: &Friction, v: &LoadVector) -> ([JointState; 9], [bool; 9]) {
    let mut zero = [false; 9];
    let states = std::array::from_fn(|j| {
        let (_, mu_s) = cone_coefficients(p, j);
        let (mu_c, _) = cone_coefficients(p, j);
        if mu_s <= 0.0 && mu_c <= 0.0 {
            return JointState::Free;
        }
        let w = part(v, j);
        let r = match j / 3 {
            0 => p.revolute_radius,
            1 => 1.0,
            _ => p.spherical_radius,
        };
        if r * w.norm() <= ZERO_SPEED {
            zero[j] = true;
            JointState::Stick
        } else {
            JointState::Slip { dir: w / w.norm() }
        }
    });
    (states, zero)
}

/// Why no consistent stick/slip mode was found.
#[derive(Debug, Clone, PartialEq)]
pub enum DecideError {
    /// A solve failed.
    Solve(ForwardError),
    /// No consistent mode: the joints still undecided.
    Jamming {
        /// Joint indices (R1..R3, P1..P3, S1..S3).
        joints: Vec<usize>,
    },
}

/// `(affine data, τ, friction, current states, joints to decide, viscous loads, warm normals)
/// => (consistent states, the solve under them)` (module doc).
pub fn decide(
    af: &Affine,
    tau: &Vector3<f64>,
    p: &Friction,
    states: &[JointState; 9],
    undecided: &[bool; 9],
    viscous: &LoadVector,
    warm: Option<&NormalVector>,
) -> Result<([JointState; 9], Forward), DecideError> {
    let mut cand = *states;
    for j in 0..9 {
        if undecided[j] && cand[j] != JointState::Free {
            cand[j] = JointState::Stick;
        }
    }
    let mut released = [false; 9];
    let mut tried_back = [false; 9];
    let mut tried_reversal = false;
    for _ in 0..DECIDE_MAX_ITER {
        // The locked structure: passive stuck joints carry no friction.
        let locked = (3..6).all(|j| cand[j].is_stuck());
        for j in 0..9 {
            if j / 3 != 1 {
                cand[j] = match cand[j] {
                    JointState::Stick | JointState::StickPassive if locked => {
                        JointState::StickPassive
                    }
                    JointState::StickPassive => JointState::Stick,
                    s => s,
                };
            }
        }
        let modes = solver_modes(p, &cand, &af.v);
        let fw = match solve(af, tau, &modes, viscous, warm) {
            Ok(fw) => fw,
            Err(e) => {
                // No normal-force solution with these joints stuck: the undecided stuck ones
                // cannot all stick. Release them: a joint that was sliding reverses, one that
                // was at rest slides the way it accelerates without its Coulomb term.
                let stuck_now: Vec<usize> = (0..9)
                    .filter(|&j| undecided[j] && cand[j].is_stuck() && !released[j])
                    .collect();
                if stuck_now.is_empty() {
                    return Err(DecideError::Solve(e));
                }
                let mut free = cand;
                for &j in &stuck_now {
                    free[j] = JointState::Free;
                }
                let acc = solve(af, tau, &solver_modes(p, &free, &af.v), viscous, warm)
                    .map(|f| af.joint_accelerations(&f.acc))
                    .map_err(DecideError::Solve)?;
                for &j in &stuck_now {
                    let dir = match states[j] {
                        JointState::Slip { dir } => -dir,
                        _ => {
                            let a = part(&acc, j);
                            if a.norm() > 0.0 {
                                a / a.norm()
                            } else {
                                return Err(DecideError::Solve(e));
                            }
                        }
                    };
                    cand[j] = JointState::Slip { dir };
                    released[j] = true;
                }
                continue;
            }
        };
        // Cones of the joints that carry friction as a constraint.
        let mut violated = false;
        for j in 0..9 {
            if modes[j].is_stuck() {
                let (_, mu_s) = cone_coefficients(p, j);
                let lam = part(&fw.loads, j);
                // A joint arriving from sliding sticks only strictly inside its cone.
                let arriving = undecided[j] && matches!(states[j], JointState::Slip { .. });
                let k = if arriving {
                    1.0 - STICK_MARGIN
                } else {
                    1.0 + CONE_TOL
                };
                if lam.norm() > k * mu_s * fw.normals[j] + 1e-300 {
                    violated = true;
                    cand[j] = JointState::Slip {
                        dir: -lam / lam.norm(),
                    };
                    released[j] = true;
                }
            }
        }
        if violated && !tried_reversal {
            // Joints arriving from sliding whose stop the cones cannot hold all together: try
            // all of them sliding on the other way (a reversal) first.
            tried_reversal = true;
            let mut alt = *states;
            let mut any = false;
            for j in 0..9 {
                if undecided[j] {
                    alt[j] = match states[j] {
                        JointState::Slip { dir } => {
                            any = true;
                            JointState::Slip { dir: -dir }
                        }
                        JointState::Free => JointState::Free,
                        _ => JointState::Stick,
                    };
                }
            }
            if any {
                if let Ok(fa) = solve(af, tau, &solver_modes(p, &alt, &af.v), viscous, warm) {
                    let acc = af.joint_accelerations(&fa.acc);
                    let ok = (0..9).all(|j| match (undecided[j], alt[j]) {
                        (true, JointState::Slip { dir }) => part(&acc, j).dot(&dir) >= 0.0,
                        (_, JointState::Stick) => {
                            let (_, mu_s) = cone_coefficients(p, j);
                            part(&fa.loads, j).norm()
                                <= (1.0 + CONE_TOL) * mu_s * fa.normals[j] + 1e-300
                        }
                        _ => true,
                    });
                    if ok {
                        return Ok((alt, fa));
                    }
                }
            }
        }
        if violated {
            // A locked structure that loses a prismatic joint frees its passive joints to be
            // decided with the others.
            for j in 0..9 {
                if cand[j] == JointState::StickPassive {
                    cand[j] = JointState::Stick;
                }
            }
            continue;
        }
        // Released joints must accelerate along their sliding direction.
        let acc = af.joint_accelerations(&fw.acc);
        let mut bad = None;
        for j in 0..9 {
            if let (true, JointState::Slip { dir }) = (released[j], cand[j]) {
                if part(&acc, j).dot(&dir) < 0.0 {
                    if tried_back[j] {
                        return Err(DecideError::Jamming {
                            joints: (0..9).filter(|&k| undecided[k] || released[k]).collect(),
                        });
                    }
                    bad = Some(j);
                    break;
                }
            }
        }
        match bad {
            Some(j) => {
                tried_back[j] = true;
                released[j] = false;
                cand[j] = JointState::Stick;
            }
            None => return Ok((cand, fw)),
        }
    }
    Err(DecideError::Jamming {
        joints: (0..9).filter(|&j| undecided[j] || released[j]).collect(),
    })
}
