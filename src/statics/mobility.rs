//! Mobility by screw theory (paper §1, eqs 1–3; docs/model.md §4b).
//!
//! At a pose, for each leg n: the five joint twists (R: rotation about ŷ through R_n; P:
//! translation along u_n; S: rotations about x̂, ŷ, ẑ through S_n), the leg's constraint
//! wrench(es) as their reciprocal null space (computed, not typed in), the union over the legs
//! and its rank, and the platform's twist space as the reciprocal of that union, with each
//! freedom classified. With the actuators locked (P dropped) each leg leaves two constraint
//! wrenches; the twist reciprocal to all six, if any, is the uncontrolled twist ξ* (docs/model.md §4b).
//!
//! Every screw is referred to O2 and non-dimensionalised with L_c
//! (`geometry.characteristic_length()`), see [`super::screw`]. Rank threshold:
//! [`super::screw::RANK_RTOL`] on singular values relative to the largest.

use super::screw::{reciprocal_twists, reciprocal_wrenches, Screw6, Twist, Wrench};
use crate::kinematics::{check_length, inverse_kinematics, Kinematics, Pose, State};
use crate::model::Robot;
use nalgebra::Vector3;

/// A leg shorter than `MIN_LEG_LENGTH_REL`·L_c has no defined direction u_n: mobility is not
/// computed there (a type-I singularity, see [`super::singularity`]).
pub use crate::kinematics::MIN_LEG_LENGTH_REL;

/// Tolerance for "this canonical twist lies in the twist space": the non-dimensional distance
/// of the unit canonical twist from the space must be below this.
pub const MEMBERSHIP_TOL: f64 = 1e-8;

/// The screw system of one leg at a pose, referred to O2.
#[derive(Debug, Clone, PartialEq)]
pub struct LegScrews {
    /// Joint twists at unit rate, in the order R (about a_n through R_n), P (along u_n),
    /// S_x, S_y, S_z (about x̂, ŷ, ẑ through S_n), paper eq. (1).
    pub joint_twists: [Twist; 5],
    /// Constraint wrenches with the actuator free: the reciprocal null space of the five joint
    /// twists (paper eq. 3: one force through S_n along a_n, ŷ for the paper), unit
    /// non-dimensional norm.
    pub constraint_wrenches: Vec<Wrench>,
    /// Constraint wrenches with the actuator locked: reciprocal of R and S only (two: the
    /// ŷ-force and the force along u_n, both through S_n), unit non-dimensional norm.
    pub locked_wrenches: Vec<Wrench>,
}

/// One freedom of the platform (a basis twist of its twist space, referred to O2).
#[derive(Debug, Clone, PartialEq)]
pub enum Freedom {
    /// Translation along the fixed x axis.
    TranslationX,
    /// Translation along the fixed z axis.
    TranslationZ,
    /// Rotation about an axis parallel to ŷ through O2.
    RotationY,
    /// Any other screw, described by its axis and pitch (after removing the three above).
    Screw {
        /// The twist, unit non-dimensional norm, referred to O2.
        twist: Twist,
        /// Unit direction of the screw axis (of ω), or of v for a pure translation.
        direction: Vector3<f64>,
        /// The point of the axis nearest O2, fixed frame, m (O2 itself for a translation).
        point: Vector3<f64>,
        /// Pitch h = ω·v/|ω|², m/rad (infinite for a pure translation).
        pitch: f64,
    },
}

impl std::fmt::Display for Freedom {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Freedom::TranslationX => write!(f, "translation along x"),
            Freedom::TranslationZ => write!(f, "translation along z"),
            Freedom::RotationY => write!(f, "rotation about y (through O2)"),
            Freedom::Screw {
                direction,
                point,
                pitch,
                ..
            } => {
                if pitch.is_infinite() {
                    write!(
                        f,
                        "translation along ({:.6}, {:.6}, {:.6})",
                        direction.x, direction.y, direction.z
                    )
                } else {
                    write!(
                        f,
                        "screw: axis along ({:.6}, {:.6}, {:.6}) through ({:.6}, {:.6}, {:.6}) m, pitch {:.3e} m/rad",
                        direction.x, direction.y, direction.z, point.x, point.y, point.z, pitch
                    )
                }
            }
        }
    }
}

/// The mobility of the platform at a pose (paper §1; docs/model.md §4b).
#[derive(Debug, Clone, PartialEq)]
pub struct Mobility {
    /// The reference point of every screw: O2, fixed frame, m.
    pub reference: Vector3<f64>,
    /// L_c used to non-dimensionalise, m.
    pub characteristic_length: f64,
    /// Per-leg screw systems.
    pub legs: [LegScrews; 3],
    /// Rank of the union of the legs' constraint wrenches (actuators free). Paper: 3; the
    /// paper's robot has 2 (docs/model.md §4b).
    pub constraint_rank: usize,
    /// Singular values of the non-dimensional union matrix (rows (f; m/L_c)), N, descending.
    pub constraint_singular_values: Vec<f64>,
    /// A basis of the platform's twist space (reciprocal of the union), unit nd norm, at O2.
    pub twist_space: Vec<Twist>,
    /// The freedoms: TranslationX / TranslationZ / RotationY where they lie in the twist
    /// space, then the remaining screws of the space.
    pub freedoms: Vec<Freedom>,
    /// Rank of the union of the locked-leg constraint wrenches (six wrenches). 6 = no
    /// uncontrolled motion.
    pub locked_rank: usize,
    /// Singular values of the non-dimensional locked union matrix, N, descending.
    pub locked_singular_values: Vec<f64>,
    /// The uncontrolled twist ξ* with the actuators locked (docs/model.md §4b), at O2, if the locked
    /// rank is below 6 (the first one if several). Normalised to |ω| = 1 rad/s when it
    /// rotates (then |v_O2| in m/s per rad/s), else to |v| = 1 m/s; sign: the largest
    /// component of ω (or v) positive.
    pub uncontrolled: Option<Twist>,
    /// All uncontrolled twists (a basis, same normalisation), usually zero or one.
    pub uncontrolled_all: Vec<Twist>,
}

/// `(ξ) => ξ normalised` as documented on [`Mobility::uncontrolled`].
pub fn normalise_twist(t: &Twist, lc: f64) -> Twist {
    let (scale_vec, s) = if t.axis(lc).is_some() {
        (t.w, t.w.norm())
    } else {
        (t.v, t.v.norm())
    };
    if s == 0.0 {
        return *t;
    }
    let imax = scale_vec.iamax();
    let sign = if scale_vec[imax] < 0.0 { -1.0 } else { 1.0 };
    Twist {
        w: t.w * (sign / s),
        v: t.v * (sign / s),
    }
}

/// `(robot, kinematics) => [five joint twists; 3]` at O2 (paper eq. 1): R (about the leg's
/// revolute axis a_n through R_n; ŷ for the paper), P, S_x, S_y, S_z.
pub fn joint_twists(robot: &Robot, kin: &Kinematics) -> [[Twist; 5]; 3] {
    let o = kin.o2;
    std::array::from_fn(|n| {
        let leg = &kin.legs[n];
        let rn = robot.geometry.base_joints[n];
        [
            Twist::rotation(kin.axes[n], rn, o),
            Twist::translation(leg.u),
            Twist::rotation(Vector3::x(), leg.s, o),
            Twist::rotation(Vector3::y(), leg.s, o),
            Twist::rotation(Vector3::z(), leg.s, o),
        ]
    })
}

/// `(X) => Mobility` at a pose (rest state): see [`mobility_at`].
pub fn mobility(robot: &Robot, pose: Pose) -> Option<Mobility> {
    let kin = inverse_kinematics(robot, &State::at_rest(pose));
    mobility_at(robot, &kin)
}

/// Remove from `x` its components along the orthonormal set `basis` (nd six-vectors).
fn project_out(x: &Screw6, basis: &[Screw6]) -> Screw6 {
    let mut r = *x;
    for b in basis {
        r -= b * b.dot(&r);
    }
    r
}

/// `(robot, kinematics) => Mobility`: joint twists → per-leg reciprocal wrenches (free and
/// locked) → union rank → platform twist space (reciprocal of the union) → freedoms; locked
/// union → ξ*. `None` when a leg is not longer than [`MIN_LEG_LENGTH_REL`]·L_c or its length
/// is not finite ([`check_length`]: u_n undefined).
pub fn mobility_at(robot: &Robot, kin: &Kinematics) -> Option<Mobility> {
    let lc = robot.geometry.characteristic_length();
    // Written so that NaN counts as degenerate.
    if lc.is_nan()
        || lc <= 0.0
        || (0..3).any(|n| check_length(n, kin.legs[n].rho, MIN_LEG_LENGTH_REL * lc).is_err())
    {
        return None;
    }
    let o = kin.o2;
    let jt = joint_twists(robot, kin);
    let mut union: Vec<Wrench> = Vec::with_capacity(3);
    let mut locked_union: Vec<Wrench> = Vec::with_capacity(6);
    let mut legs_vec = Vec::with_capacity(3);
    for twists in jt.iter() {
        let (free, _) = reciprocal_wrenches(twists, lc)?;
        let locked_twists = [twists[0], twists[2], twists[3], twists[4]];
        let (locked, _) = reciprocal_wrenches(&locked_twists, lc)?;
        union.extend_from_slice(&free);
        locked_union.extend_from_slice(&locked);
        legs_vec.push(LegScrews {
            joint_twists: *twists,
            constraint_wrenches: free,
            locked_wrenches: locked,
        });
    }
    let legs: [LegScrews; 3] = legs_vec.try_into().ok()?;
    let (space, ns) = reciprocal_twists(&union, lc)?;
    let (locked_free, lns) = reciprocal_twists(&locked_union, lc)?;

    // Classify: canonical twists that lie in the space, then the rest of the space.
    let basis_nd: Vec<Screw6> = space.iter().map(|t| t.to_nd(lc)).collect();
    let canon = [
        (Freedom::TranslationX, Twist::translation(Vector3::x())),
        (Freedom::TranslationZ, Twist::translation(Vector3::z())),
        (Freedom::RotationY, Twist::rotation(Vector3::y(), o, o)),
    ];
    let mut freedoms = Vec::new();
    let mut found: Vec<Screw6> = Vec::new();
    for (kind, t) in canon.iter() {
        let x = t.to_nd(lc).normalize();
        let outside = project_out(&x, &basis_nd);
        if outside.norm() < MEMBERSHIP_TOL {
            freedoms.push(kind.clone());
            // Orthonormalise against the ones already found.
            let r = project_out(&x, &found);
            if r.norm() > MEMBERSHIP_TOL {
                found.push(r.normalize());
            }
        }
    }
    // The rest: the space's basis with the found canonical twists removed (Gram–Schmidt).
    let mut rest: Vec<Screw6> = Vec::new();
    for b in &basis_nd {
        let mut r = project_out(b, &found);
        r = project_out(&r, &rest);
        if r.norm() > 1e-6 {
            rest.push(r.normalize());
        }
    }
    for r in &rest {
        let twist = Twist::from_nd(r, lc);
        let f = match twist.axis(lc) {
            Some((direction, point, pitch)) => Freedom::Screw {
                twist,
                direction,
                point: o + point,
                pitch,
            },
            None => Freedom::Screw {
                twist,
                direction: twist.v.normalize(),
                point: o,
                pitch: f64::INFINITY,
            },
        };
        freedoms.push(f);
    }

    let uncontrolled_all: Vec<Twist> = locked_free.iter().map(|t| normalise_twist(t, lc)).collect();
    Some(Mobility {
        reference: o,
        characteristic_length: lc,
        legs,
        constraint_rank: ns.rank,
        constraint_singular_values: ns.values().to_vec(),
        twist_space: space,
        freedoms,
        locked_rank: lns.rank,
        locked_singular_values: lns.values().to_vec(),
        uncontrolled: uncontrolled_all.first().copied(),
        uncontrolled_all,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;
    use crate::statics::screw::reciprocal;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn leg_wrenches_are_reciprocal_to_their_twists() {
        let robot = preset("zhang2018-regular").unwrap();
        for &(x, z, th) in &[
            (0.0, 0.505, 65f64.to_radians()),
            (0.02, 0.48, 1.4),
            (-0.03, 0.55, 2.0),
        ] {
            let m = mobility(&robot, Pose::new(x, z, th)).unwrap();
            for leg in &m.legs {
                assert_eq!(leg.constraint_wrenches.len(), 1);
                assert_eq!(leg.locked_wrenches.len(), 2);
                for w in &leg.constraint_wrenches {
                    for t in &leg.joint_twists {
                        assert!(reciprocal(w, t).abs() < 1e-12);
                    }
                }
                for w in &leg.locked_wrenches {
                    for (i, t) in leg.joint_twists.iter().enumerate() {
                        if i != 1 {
                            assert!(reciprocal(w, t).abs() < 1e-12);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn constraint_wrench_is_y_force_through_ball() {
        // Paper eq. (3): a pure force along ŷ on a line through S_n.
        let robot = preset("zhang2018").unwrap();
        let pose = Pose::new(0.01, 0.5, 1.3);
        let kin = inverse_kinematics(&robot, &State::at_rest(pose));
        let m = mobility_at(&robot, &kin).unwrap();
        for (n, leg) in m.legs.iter().enumerate() {
            let w = leg.constraint_wrenches[0];
            let w_at_s = w.transport(m.reference, kin.legs[n].s);
            assert!(w_at_s.m.norm() < 1e-12 * w.f.norm().max(1.0));
            assert!((w.f.normalize().y.abs() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn paper_robot_rank_two_with_roll_freedom() {
        let robot = preset("zhang2018").unwrap();
        for &(x, z, th) in &[
            (0.0, 0.505, FRAC_PI_2),
            (0.004, 0.51, 1.2),
            (-0.01, 0.49, 1.9),
        ] {
            let m = mobility(&robot, Pose::new(x, z, th)).unwrap();
            assert_eq!(m.constraint_rank, 2);
            assert_eq!(m.freedoms.len(), 4);
            assert_eq!(
                &m.freedoms[..3],
                &[
                    Freedom::TranslationX,
                    Freedom::TranslationZ,
                    Freedom::RotationY
                ]
            );
            match &m.freedoms[3] {
                Freedom::Screw {
                    direction,
                    point,
                    pitch,
                    ..
                } => {
                    let e = Vector3::new(th.sin(), 0.0, -th.cos());
                    assert!((direction.dot(&e).abs() - 1.0).abs() < 1e-10);
                    // Through O2 (up to a shift along ŷ, which the projection removes too).
                    let off = point - m.reference;
                    assert!(Vector3::new(off.x, 0.0, off.z).norm() < 1e-10);
                    assert!(pitch.abs() < 1e-10);
                }
                other => panic!("expected a screw, got {other:?}"),
            }
            assert_eq!(m.locked_rank, 5);
            assert!(m.uncontrolled.is_some());
        }
    }

    #[test]
    fn regular_variant_has_three_freedoms() {
        let robot = preset("zhang2018-regular").unwrap();
        let m = mobility(&robot, Pose::new(0.003, 0.51, 65f64.to_radians())).unwrap();
        assert_eq!(m.constraint_rank, 3);
        assert_eq!(
            m.freedoms,
            vec![
                Freedom::TranslationX,
                Freedom::TranslationZ,
                Freedom::RotationY
            ]
        );
        assert_eq!(m.locked_rank, 6);
        assert!(m.uncontrolled.is_none());
    }

    #[test]
    fn uncontrolled_twist_at_90_deg_is_rotation_about_concurrency_point() {
        let robot = preset("zhang2018").unwrap();
        let (l, k) = (0.45, 0.15);
        let (x, z) = (0.004, 0.51);
        let m = mobility(&robot, Pose::new(x, z, FRAC_PI_2)).unwrap();
        let xi = m.uncontrolled.unwrap();
        assert!((xi.w - Vector3::y()).norm() < 1e-10);
        let (dir, p, pitch) = xi.axis(m.characteristic_length).unwrap();
        assert!((dir - Vector3::y()).norm() < 1e-10);
        assert!(pitch.abs() < 1e-10);
        let c = m.reference + p;
        let s = l / (l - k);
        assert!((c.x - s * x).abs() < 1e-10 && (c.z - s * z).abs() < 1e-10);
        // And ξ* does no work on any locked-leg constraint wrench.
        for leg in &m.legs {
            for w in &leg.locked_wrenches {
                assert!(reciprocal(w, &xi).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bad_pose_gives_none() {
        let robot = preset("zhang2018").unwrap();
        assert!(mobility(&robot, Pose::new(f64::NAN, 0.5, 1.0)).is_none());
        // Leg 1 of zero length: O2 at R1's (x, z).
        assert!(mobility(&robot, Pose::new(0.0, 0.0, FRAC_PI_2)).is_none());
    }
}
