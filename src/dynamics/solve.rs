//! One sample of inverse dynamics with friction, the reference (dense) path:
//! `(robot, X, Ẋ, Ẍ) => kinematics, ideal reactions, coupled friction, reactions with friction`.
//!
//! 1. kinematics (paper eq. 7 and its derivatives); type-I check (ρ_n > 0, stroke);
//! 2. the 42 × 42 Newton–Euler system (paper §4), factored once by SVD; refused when rank < 42
//!    (docs/model.md §4: no forces from a singular solve);
//! 3. ideal reactions (no friction); the friction law at the joint velocities;
//! 4. the normals: one-pass (frictionless reactions, the paper's procedure) or coupled (fixed
//!    point, [`crate::friction::coupled`]); friction changes only the right-hand side;
//! 5. reactions and drive forces with friction (paper eq. 28 in Newton–Euler form).

use super::newton_euler::{DenseSystem, Normals, Reactions, SystemDiagnostics};
use crate::friction::coupled::{Failure, FixedPoint, LinearResponse, NormalComponents, Response};
use crate::friction::model::FrictionLaw;
use crate::friction::FrictionLoads;
use crate::kinematics::parasitic::{Parasitic, ParasiticError};
use crate::kinematics::{
    check_leg, inverse_kinematics, inverse_kinematics_general, Kinematics, ReachError, State,
    TaskCoordinates,
};
use crate::model::{Coupling, Robot};
use std::fmt;

pub use crate::kinematics::MIN_LEG_LENGTH_REL;

/// Why a sample has no drive forces at all.
#[derive(Debug, Clone, PartialEq)]
pub enum SampleError {
    /// Unreachable: a leg at zero length or outside its stroke (type I).
    Reach(ReachError),
    /// The reaction system is rank deficient (parallel and/or constraint singularity).
    Singular(SystemDiagnostics),
    /// General geometry: the task coordinates do not fix the pose (singular parametrisation),
    /// or the parasitic solve failed (docs/model.md §10).
    Parametrisation(ParasiticError),
}

impl fmt::Display for SampleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SampleError::Reach(e) => write!(f, "{e}"),
            SampleError::Parametrisation(e) => write!(f, "{e}"),
            SampleError::Singular(d) => write!(
                f,
                "singular reaction system: rank {} of 42 (σ_min/σ_max = {:.2e}), {} self-stress, \
                 unbalanced wrench {:.3} N (non-dimensional rows, L_c moments): no forces from a singular solve",
                d.rank, d.sigma_min_rel, d.self_stress, d.unbalanced
            ),
        }
    }
}

/// The friction part of a solved sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionSolution {
    /// Reactions (and drive forces) with friction.
    pub reactions: Reactions,
    /// The normals used by the friction law, N.
    pub normals: Normals,
    /// The friction loads applied.
    pub loads: FrictionLoads,
    /// The fixed point (iterations, loop gain, method).
    pub fixed_point: FixedPoint,
}

/// One solved sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleSolution {
    /// Kinematics at the sample.
    pub kin: Kinematics,
    /// Frictionless reactions (τ_ideal = `ideal.drive()`).
    pub ideal: Reactions,
    /// The friction law at this sample's joint velocities.
    pub law: FrictionLaw,
    /// With friction, or why the friction problem has no solution.
    pub friction: Result<FrictionSolution, Failure>,
}

/// `reactions => z`: the components that enter the normals (per leg F_R ⟂ a_n in the basis of
/// [`crate::kinematics::leg_plane_basis`] — F_R,x, F_R,z for a_n = ŷ —, the lateral
/// prismatic force, F_S).
pub fn normal_components(r: &Reactions) -> NormalComponents {
    let mut z = NormalComponents::zeros();
    for (n, l) in r.legs.iter().enumerate() {
        let o = 8 * n;
        // F_R in the plane ⟂ a_n (x, z for a_n = ŷ).
        let (e1, e2) = crate::kinematics::leg_plane_basis(&l.revolute_axis);
        z[o] = l.revolute_force.dot(&e1);
        z[o + 1] = l.revolute_force.dot(&e2);
        z.fixed_rows_mut::<3>(o + 2).copy_from(&l.prismatic_force);
        z.fixed_rows_mut::<3>(o + 5).copy_from(&l.ball_force);
    }
    z
}

/// Type-I checks: every ρ_n above `MIN_LEG_LENGTH_REL·L_c` and every q_n inside the stroke.
pub fn check_reach(robot: &Robot, kin: &Kinematics) -> Result<(), ReachError> {
    let min_rho = MIN_LEG_LENGTH_REL * robot.geometry.characteristic_length();
    for (n, l) in kin.legs.iter().enumerate() {
        check_leg(n, l.rho, l.q, min_rho, robot.geometry.stroke)?;
    }
    Ok(())
}

/// `(robot, kinematics, factored system, law) => z(N) = z0 + Y·N`: the normal-force
/// components under the viscous part plus the response to each joint's Coulomb load per newton
/// (10 solves with one factorisation).
pub fn friction_response(
    robot: &Robot,
    kin: &Kinematics,
    sys: &DenseSystem,
    law: &FrictionLaw,
) -> LinearResponse {
    let viscous = sys.reactions(robot, kin, &law.viscous);
    let z0 = normal_components(&viscous);
    let mut y = Response::zeros();
    for j in 0..9 {
        if law.is_active(j) {
            let mut f = law.viscous;
            let u = law.unit_load(j);
            f.revolute[j % 3] += u.revolute[j % 3];
            f.prismatic[j % 3] += u.prismatic[j % 3];
            f.spherical[j % 3] += u.spherical[j % 3];
            let col = normal_components(&sys.reactions(robot, kin, &f)) - z0;
            y.set_column(j, &col);
        }
    }
    LinearResponse { z0, y }
}

/// `(robot, state) => sample` on the dense reference path (SVD, rank-revealing), for the
/// paper's family (axes ŷ, task coordinates (x, z, θ)).
pub fn solve_sample(robot: &Robot, state: &State) -> Result<SampleSolution, SampleError> {
    solve_kinematics(robot, inverse_kinematics(robot, state))
}

/// `(robot, task coordinates, state, guess of the parasitic coordinates) => (sample, full pose)`
/// on the dense reference path, for any revolute axes (docs/model.md §10): the parasitic solve
/// ([`inverse_kinematics_general`]) then [`solve_kinematics`].
pub fn solve_sample_general(
    robot: &Robot,
    task: TaskCoordinates,
    state: &State,
    guess: [f64; 3],
) -> Result<(SampleSolution, Parasitic), SampleError> {
    let (kin, par) = inverse_kinematics_general(robot, task, state, guess)
        .map_err(SampleError::Parametrisation)?;
    Ok((solve_kinematics(robot, kin)?, par))
}

/// `(robot, kinematics) => sample`: steps 1–5 of the module doc from given kinematics.
pub fn solve_kinematics(robot: &Robot, kin: Kinematics) -> Result<SampleSolution, SampleError> {
    check_reach(robot, &kin).map_err(SampleError::Reach)?;
    let sys = DenseSystem::new(robot, &kin);
    if sys.rank() < super::newton_euler::N_UNKNOWNS {
        let b = super::newton_euler::right_hand_side(robot, &kin, &FrictionLoads::zero());
        return Err(SampleError::Singular(sys.diagnose(&b)));
    }
    let ideal = sys.reactions(robot, &kin, &FrictionLoads::zero());
    let law = FrictionLaw::new(&robot.friction, &kin);
    let resp = friction_response(robot, &kin, &sys, &law);
    let fixed = match robot.friction.coupling {
        Coupling::OnePass => Ok(resp.one_pass(&normal_components(&ideal))),
        Coupling::Coupled => resp.solve(),
    };
    let friction = fixed.map(|fp| {
        let normals = Normals::from_array(&fp.normals.into());
        let loads = law.loads(&normals);
        FrictionSolution {
            reactions: sys.reactions(robot, &kin, &loads),
            normals,
            loads,
            fixed_point: fp,
        }
    });
    Ok(SampleSolution {
        kin,
        ideal,
        law,
        friction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::coupled::{Method, NormalVector, FP_TOL, SUBSTITUTION_MAX_ITER};
    use crate::model::presets::preset;

    /// The robot's harmonic trajectory (the paper's eq. 29 for the presets) at time t.
    fn paper_state(robot: &Robot, t: f64) -> State {
        crate::trajectory::state_at(robot, t).expect("harmonic trajectory")
    }

    fn response_at(robot: &Robot, t: f64) -> LinearResponse {
        let kin = inverse_kinematics(robot, &paper_state(robot, t));
        let sys = DenseSystem::new(robot, &kin);
        friction_response(robot, &kin, &sys, &FrictionLaw::new(&robot.friction, &kin))
    }

    #[test]
    fn canonical_variant_coupled_cross_check() {
        // docs/model.md §4: t = 0.3 s, coupled τ = (−476.08, 429.37, 92.70) N; loop gain ≤ 0.2.
        let robot = preset("zhang2018-regular").unwrap();
        let s = solve_sample(&robot, &paper_state(&robot, 0.3)).unwrap();
        let fr = s.friction.unwrap();
        let tau = fr.reactions.drive();
        for (n, want) in [-476.08, 429.37, 92.70].iter().enumerate() {
            assert!(
                (tau[n] - want).abs() < 0.006,
                "leg {n}: {} vs {want}",
                tau[n]
            );
        }
        assert!(fr.fixed_point.loop_gain <= 0.2);
        // The returned normals are the normals of the returned reactions (its own equations).
        let n2 = fr.reactions.normals().to_array();
        let n1 = fr.normals.to_array();
        for j in 0..9 {
            assert!(
                (n1[j] - n2[j]).abs() <= 1e-10 * n1[j].abs().max(1.0),
                "joint {j}"
            );
        }
    }

    #[test]
    fn regularised_sign_tends_to_the_exact_sign() {
        // tanh(v/v_s) → sgn v as v_s → 0 away from zero velocity; the coupled solve still
        // satisfies its own equations.
        let exact = preset("zhang2018-regular").unwrap();
        let st = paper_state(&exact, 0.3);
        let te = solve_sample(&exact, &st)
            .unwrap()
            .friction
            .unwrap()
            .reactions
            .drive();
        let mut prev = f64::INFINITY;
        for vs in [1e-3, 1e-5, 1e-7] {
            let mut r = exact.clone();
            r.friction.sign = crate::model::SignModel::Tanh {
                transition_velocity: vs,
            };
            let f = solve_sample(&r, &st).unwrap().friction.unwrap();
            let d = (f.reactions.drive() - te).amax();
            assert!(d <= prev, "v_s = {vs}: {d} > {prev}");
            prev = d;
            let (n1, n2) = (f.normals.to_array(), f.reactions.normals().to_array());
            for j in 0..9 {
                assert!((n1[j] - n2[j]).abs() <= 1e-9 * n1[j].max(1.0));
            }
        }
        assert!(prev < 1e-6 * te.amax(), "{prev}");
    }

    #[test]
    fn zero_friction_gives_ideal_forces() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.friction = robot.friction.scaled(0.0);
        let s = solve_sample(&robot, &paper_state(&robot, 0.42)).unwrap();
        let (a, b) = (s.ideal.drive(), s.friction.unwrap().reactions.drive());
        assert!((a - b).norm() <= 1e-12 * a.norm());
    }

    #[test]
    fn near_singular_variant_cases() {
        // docs/model.md §7 checks on S1 dropped 0.05 m, θ = 65°, paper's load.
        let robot = preset("zhang2018-near-singular").unwrap();
        // t = 0.3 s: gain ≈ 0.89, substitution converges slowly; coupled solve agrees.
        let s = solve_sample(&robot, &paper_state(&robot, 0.3)).unwrap();
        let fr = s.friction.expect("fixed point at t = 0.3 s");
        assert!(
            (fr.fixed_point.loop_gain - 0.89).abs() < 0.03,
            "gain {}",
            fr.fixed_point.loop_gain
        );
        let resp = response_at(&robot, 0.3);
        let sub = resp
            .substitution(SUBSTITUTION_MAX_ITER)
            .expect("substitution converges at 0.3 s");
        assert!(sub.iterations > 100 && sub.iterations > 10 * fr.fixed_point.iterations.max(1));
        assert!(
            (sub.normals - NormalVector::from(fr.normals.to_array())).amax()
                < 1e-8 * sub.normals.amax()
        );
        // t = 0.5 s: gain ≈ 1.7, substitution diverges, the coupled solve finds the point.
        let s = solve_sample(&robot, &paper_state(&robot, 0.5)).unwrap();
        let fr = s.friction.expect("fixed point at t = 0.5 s");
        assert!(
            (fr.fixed_point.loop_gain - 1.7).abs() < 0.15,
            "gain {}",
            fr.fixed_point.loop_gain
        );
        assert_ne!(fr.fixed_point.method, Method::Substitution);
        assert!(response_at(&robot, 0.5)
            .substitution(SUBSTITUTION_MAX_ITER)
            .is_err());
        let n1 = fr.normals.to_array();
        let n2 = fr.reactions.normals().to_array();
        for j in 0..9 {
            assert!(
                (n1[j] - n2[j]).abs() <= 1e3 * FP_TOL * n1[j].abs().max(1.0),
                "joint {j}"
            );
        }
        // t = 0: no fixed point on the branch from μ = 0; fold at μ* ≈ 0.062.
        let s = solve_sample(&robot, &paper_state(&robot, 0.0)).unwrap();
        match s.friction {
            Err(Failure::NoFixedPoint { s_star, .. }) => {
                let mu_star = s_star * robot.friction.reference_coulomb();
                assert!((mu_star - 0.062).abs() < 0.004, "μ* = {mu_star}");
            }
            other => panic!("expected no fixed point at t = 0, got {other:?}"),
        }
    }
}
