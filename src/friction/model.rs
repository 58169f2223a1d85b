//! The friction law of every joint (paper §5, docs/model.md §7):
//! `(kinematics, normals) => friction loads`,  f = −(f_v v + μ_c N sgn v) at the sliding surface.
//!
//! Each joint class (prismatic, revolute, spherical) has its own μ_c and f_v
//! ([`crate::model::ClassFriction`]); the paper's model has one pair for all nine joints.
//!
//! - P_n: v = q̇_n; force on the rod −(f_v q̇ + μ_c N_P sgn q̇)·u_n, opposite on the base.
//! - R_n: ω = ω_leg·ŷ = −φ̇_n; torque on the base −r_R (f_v r_R ω + μ_c N_R sgn ω) about ŷ.
//!   The paper writes f_v r_R φ̇ + μ_c N sgn(r_R φ̇), a force at the pin surface; we multiply
//!   by r_R to get a torque (docs/model.md §7).
//! - S_n: ω_rel = ω_platform − ω_leg; torque on the platform
//!   −r_S (f_v r_S ω_rel + μ_c N_S ω_rel/|ω_rel|), opposite on the rod.
//!
//! The Coulomb term is linear in the joint's own normal force, so a law is stored as a
//! viscous part plus a Coulomb load per newton of normal force in each joint.

use super::FrictionLoads;
use crate::dynamics::newton_euler::Normals;
use crate::kinematics::Kinematics;
use crate::model::Friction;
use nalgebra::Vector3;

/// Relative velocities of the nine joints at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointVelocities {
    /// Revolute n: base angular velocity about +a_n (the revolute axis), rad/s (= −φ̇_n).
    pub revolute: [f64; 3],
    /// Prismatic n: q̇_n, m/s.
    pub prismatic: [f64; 3],
    /// Spherical n: ω_platform − ω_leg,n, rad/s, fixed frame.
    pub spherical: [Vector3<f64>; 3],
}

impl JointVelocities {
    /// `kinematics => joint velocities`.
    pub fn from_kinematics(kin: &Kinematics) -> Self {
        JointVelocities {
            revolute: std::array::from_fn(|n| kin.legs[n].base.omega.dot(&kin.axes[n])),
            prismatic: std::array::from_fn(|n| kin.legs[n].qd),
            spherical: std::array::from_fn(|n| kin.platform.omega - kin.legs[n].base.omega),
        }
    }

    /// Power of friction loads on these velocities, W (≤ 0 for a dissipative law):
    /// Σ f_P q̇ + T_R ω_R + T_S·ω_rel.
    pub fn power(&self, f: &FrictionLoads) -> f64 {
        (0..3)
            .map(|n| {
                f.prismatic[n] * self.prismatic[n]
                    + f.revolute[n] * self.revolute[n]
                    + f.spherical[n].dot(&self.spherical[n])
            })
            .sum()
    }

    /// Per-joint friction power, W, ordered (R1..R3, P1..P3, S1..S3).
    pub fn joint_powers(&self, f: &FrictionLoads) -> [f64; 9] {
        let mut p = [0.0; 9];
        for n in 0..3 {
            p[n] = f.revolute[n] * self.revolute[n];
            p[3 + n] = f.prismatic[n] * self.prismatic[n];
            p[6 + n] = f.spherical[n].dot(&self.spherical[n]);
        }
        p
    }
}

/// A joint friction law at one sample: loads = viscous + per_normal ∘ N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionLaw {
    /// The viscous part (independent of the normal forces).
    pub viscous: FrictionLoads,
    /// The Coulomb load per newton of normal force, joint by joint (N/N, N·m/N).
    pub per_normal: FrictionLoads,
    /// Joint velocities the law was built from.
    pub velocities: JointVelocities,
}

impl FrictionLaw {
    /// `(friction parameters, kinematics) => law` at one sample.
    pub fn new(p: &Friction, kin: &Kinematics) -> Self {
        Self::from_velocities(p, JointVelocities::from_kinematics(kin))
    }

    /// `(friction parameters, joint velocities) => law`.
    pub fn from_velocities(p: &Friction, v: JointVelocities) -> Self {
        let (rr, rs) = (p.revolute_radius, p.spherical_radius);
        let (fp, fr, fs) = (&p.prismatic, &p.revolute, &p.spherical);
        let viscous = FrictionLoads {
            revolute: std::array::from_fn(|n| -rr * fr.viscous * rr * v.revolute[n]),
            prismatic: std::array::from_fn(|n| -fp.viscous * v.prismatic[n]),
            spherical: std::array::from_fn(|n| -rs * fs.viscous * rs * v.spherical[n]),
        };
        let per_normal = FrictionLoads {
            revolute: std::array::from_fn(|n| -rr * fr.coulomb * p.sign.sign(rr * v.revolute[n])),
            prismatic: std::array::from_fn(|n| -fp.coulomb * p.sign.sign(v.prismatic[n])),
            // |ω_rel| once per joint: the speed r_S |ω| and the direction ω/|ω|.
            spherical: std::array::from_fn(|n| {
                let w = v.spherical[n];
                let wn = w.norm();
                let s = p.sign.sign(rs * wn);
                if s == 0.0 {
                    Vector3::zeros()
                } else {
                    w * (-rs * fs.coulomb * s / wn)
                }
            }),
        };
        FrictionLaw {
            viscous,
            per_normal,
            velocities: v,
        }
    }

    /// `normals => friction loads`: viscous + per_normal ∘ N.
    pub fn loads(&self, n: &Normals) -> FrictionLoads {
        let (v, c) = (&self.viscous, &self.per_normal);
        FrictionLoads {
            revolute: std::array::from_fn(|i| v.revolute[i] + c.revolute[i] * n.revolute[i]),
            prismatic: std::array::from_fn(|i| v.prismatic[i] + c.prismatic[i] * n.prismatic[i]),
            spherical: std::array::from_fn(|i| v.spherical[i] + c.spherical[i] * n.spherical[i]),
        }
    }

    /// The Coulomb load of joint j (R1..R3, P1..P3, S1..S3) for a unit normal force, alone.
    pub fn unit_load(&self, j: usize) -> FrictionLoads {
        let mut f = FrictionLoads::zero();
        let c = &self.per_normal;
        match j / 3 {
            0 => f.revolute[j % 3] = c.revolute[j % 3],
            1 => f.prismatic[j % 3] = c.prismatic[j % 3],
            _ => f.spherical[j % 3] = c.spherical[j % 3],
        }
        f
    }

    /// True when joint j has an active Coulomb term (it slides).
    pub fn is_active(&self, j: usize) -> bool {
        let c = &self.per_normal;
        match j / 3 {
            0 => c.revolute[j % 3] != 0.0,
            1 => c.prismatic[j % 3] != 0.0,
            _ => c.spherical[j % 3] != Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Coupling, SignModel, ZERO_VELOCITY};

    fn params(sign: SignModel) -> Friction {
        Friction {
            coupling: Coupling::Coupled,
            sign,
            ..Friction::uniform(0.12, 0.02, 0.0125, 0.025)
        }
    }

    #[test]
    fn friction_is_dissipative_in_every_joint() {
        let v = JointVelocities {
            revolute: [0.3, -0.2, 1e-20],
            prismatic: [-0.01, 0.02, 0.0],
            spherical: [
                Vector3::new(0.1, -0.3, 0.2),
                Vector3::zeros(),
                Vector3::new(0.0, 1e-3, 0.0),
            ],
        };
        for sign in [
            SignModel::Exact {
                zero_velocity: ZERO_VELOCITY,
            },
            SignModel::Tanh {
                transition_velocity: 1e-4,
            },
        ] {
            let law = FrictionLaw::from_velocities(&params(sign), v);
            let n = Normals {
                revolute: [10.0, 20.0, 30.0],
                prismatic: [5.0, 0.0, 7.0],
                spherical: [1.0, 2.0, 3.0],
            };
            for p in v.joint_powers(&law.loads(&n)) {
                assert!(p <= 0.0, "{p}");
            }
        }
    }

    #[test]
    fn exact_sign_of_zero_velocity_has_no_coulomb_term() {
        let v = JointVelocities {
            revolute: [1e-17, 0.0, -1e-16],
            prismatic: [1e-17, 0.0, -1e-13],
            spherical: [Vector3::new(1e-17, 0.0, 0.0); 3],
        };
        let law = FrictionLaw::from_velocities(
            &params(SignModel::Exact {
                zero_velocity: ZERO_VELOCITY,
            }),
            v,
        );
        assert_eq!(law.per_normal, FrictionLoads::zero());
        for j in 0..9 {
            assert!(!law.is_active(j));
        }
    }

    #[test]
    fn law_matches_paper_form() {
        // f_P = −(f_v q̇ + μ N sgn q̇); T_R = −r_R (f_v r_R ω + μ N sgn ω)
        let v = JointVelocities {
            revolute: [0.5, 0.0, 0.0],
            prismatic: [-0.02, 0.0, 0.0],
            spherical: [
                Vector3::new(0.0, 0.4, 0.0),
                Vector3::zeros(),
                Vector3::zeros(),
            ],
        };
        let p = params(SignModel::Exact {
            zero_velocity: ZERO_VELOCITY,
        });
        let law = FrictionLaw::from_velocities(&p, v);
        let n = Normals {
            revolute: [100.0, 0.0, 0.0],
            prismatic: [50.0, 0.0, 0.0],
            spherical: [80.0, 0.0, 0.0],
        };
        let f = law.loads(&n);
        assert!((f.prismatic[0] - (-(0.02 * -0.02) + 0.12 * 50.0)).abs() < 1e-14);
        assert!((f.revolute[0] + 0.0125 * (0.02 * 0.0125 * 0.5 + 0.12 * 100.0)).abs() < 1e-14);
        let ts = f.spherical[0];
        assert!((ts.y + 0.025 * (0.02 * 0.025 * 0.4 + 0.12 * 80.0)).abs() < 1e-14);
    }

    #[test]
    fn each_class_uses_its_own_coefficients() {
        let v = JointVelocities {
            revolute: [0.5, 0.0, 0.0],
            prismatic: [-0.02, 0.0, 0.0],
            spherical: [
                Vector3::new(0.0, 0.4, 0.0),
                Vector3::zeros(),
                Vector3::zeros(),
            ],
        };
        let mut p = params(SignModel::Exact {
            zero_velocity: ZERO_VELOCITY,
        });
        p.prismatic = crate::model::ClassFriction::new(0.1, 40.0);
        p.revolute = crate::model::ClassFriction::new(0.2, 0.5);
        p.spherical = crate::model::ClassFriction::new(0.05, 0.01);
        let n = Normals {
            revolute: [100.0, 0.0, 0.0],
            prismatic: [50.0, 0.0, 0.0],
            spherical: [80.0, 0.0, 0.0],
        };
        let f = FrictionLaw::from_velocities(&p, v).loads(&n);
        assert!((f.prismatic[0] - (-(40.0 * -0.02) + 0.1 * 50.0)).abs() < 1e-13);
        assert!((f.revolute[0] + 0.0125 * (0.5 * 0.0125 * 0.5 + 0.2 * 100.0)).abs() < 1e-14);
        assert!((f.spherical[0].y + 0.025 * (0.01 * 0.025 * 0.4 + 0.05 * 80.0)).abs() < 1e-14);
    }
}
