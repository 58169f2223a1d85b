//! Exact (set-valued) Coulomb friction for forward dynamics (docs/model.md §11): the stick/slip
//! state of each joint, its solver mode and the switching functions the integrator watches,
//! `(friction, joint states, joint velocities, solve) => modes, switching functions`. The
//! decision of a consistent stick/slip mode is [`super::stiction_search`].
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
//!   the passive ones get zero (docs/model.md §11.2); they are flagged stuck
//!   ([`JointState::StickPassive`]).
//! - Joints with no Coulomb term (μ_s r = μ_c r = 0) never switch ([`JointState::Free`]).

use crate::dynamics::forward::{Forward, Mode, Modes};
use crate::dynamics::forward_affine::{components, LoadVector};
use crate::model::{Friction, JointClass};
use nalgebra::Vector3;

/// Below this ball-joint sliding speed (m/s at the surface) the direction of ω_rel is taken as
/// noise and a sliding ball joint keeps its mode's direction.
pub const BALL_DIRECTION_SPEED: f64 = 1e-9;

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
                // ω̂_rel oriented along dir, unless the speed is at round-off (at a reversal,
                // where ω_rel's direction is noise): then dir itself.
                let w = part(v, j);
                let nw = w.norm();
                if p.spherical_radius * nw > BALL_DIRECTION_SPEED && w.dot(&dir) != 0.0 {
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
/// second array, to be decided by [`super::stiction_search::decide`].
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
