//! The affine structure of the dynamics at one (X, Ẋ) (docs/model.md §11), the data of one
//! forward-dynamics evaluation:
//! `(robot, task coordinates, X, Ẋ) => τ = τ_b + A Ẍ + T f,  z = z_b + Z_a Ẍ + Z_f f,
//!  v_joint = W Ẋ,  a_joint = W Ẍ + w_b`.
//!
//! With the pose and the rates fixed, the Newton–Euler right-hand side (paper §4) is affine in
//! the body accelerations, hence in Ẍ, and linear in the friction loads f (15 components:
//! the revolute torques about a_n, the prismatic forces along u_n, the ball torques on the
//! platform, [`load_vector`]). So are the reactions: the drive forces τ and the normal-force
//! components z (per leg F_R ⟂ a_n, the lateral prismatic force, F_S; 24 in all). One
//! factorisation of the 42 × 42 system ([`DenseSystem`], rank-revealing) and 19 solves
//! (Ẍ = 0; Ẍ = e_i; one unit load per component) give every coefficient. By virtual power
//! (docs/model.md §7, Q_f = Σ_j (∂v_j/∂Ẋ)ᵀ f_j and J_qᵀ τ = EL − Q_W − Q_f) the joint-velocity
//! Jacobian is W = −(J_qᵀ T)ᵀ; the joint accelerations at Ẍ = 0 (w_b) come from the body
//! kinematics. Works for every geometry the inverse model takes: the paper's family through the
//! Part I kinematics, any revolute axes through the parasitic solve (docs/model.md §10), so
//! the parasitic coordinates and all body motions follow from (X, Ẋ) and cannot drift.

use super::forward_structured::{coefficients_into, CoefficientsMut, PlatformJacobian};
pub use super::load_vector::{components, friction_loads, load_vector, LoadVector, NF};
use super::newton_euler::{right_hand_side, DenseSystem, Reactions, N_UNKNOWNS};
use super::solve::{check_reach, normal_components, SampleError};
use crate::friction::coupled::NormalComponents;
use crate::friction::FrictionLoads;
use crate::kinematics::{
    inverse_kinematics, inverse_kinematics_general, Kinematics, State, TaskCoordinates,
};
use crate::model::Robot;
use nalgebra::{DVector, Matrix3, SMatrix, Vector3};

/// `(robot, task) =>` true for the paper's family (every revolute axis ŷ) with task (x, z, θ):
/// the Part I kinematics serve, with no parasitic coordinates to solve.
fn paper_family(robot: &Robot, task: TaskCoordinates) -> bool {
    robot.geometry.axes_are_y() && task.is_paper()
}

/// `(robot, task, X, Ẋ, Ẍ, guess of the parasitic coordinates) => (kinematics, solved
/// parasitic coordinates)`: the Part I kinematics for the paper's family with task (x, z, θ),
/// else the general kinematics with the parasitic solve from `guess` (docs/model.md §10).
pub fn kinematics_at(
    robot: &Robot,
    task: TaskCoordinates,
    state: &State,
    guess: [f64; 3],
) -> Result<(Kinematics, [f64; 3]), SampleError> {
    if paper_family(robot, task) {
        return Ok((inverse_kinematics(robot, state), guess));
    }
    let (kin, par) = inverse_kinematics_general(robot, task, state, guess)
        .map_err(SampleError::Parametrisation)?;
    let idx = task.parasitic_indices();
    Ok((kin, idx.map(|k| par.full.pos[k])))
}

/// `(robot, task, X, Ẋ, Ẍ, guess) => (kinematics, solved parasitic coordinates, platform
/// acceleration Jacobians)`: as [`kinematics_at`], with ∂a_O2/∂Ẍ and ∂α/∂Ẍ for the structured
/// build ([`PlatformJacobian`]).
pub fn kinematics_with_jacobian(
    robot: &Robot,
    task: TaskCoordinates,
    state: &State,
    guess: [f64; 3],
) -> Result<(Kinematics, [f64; 3], PlatformJacobian), SampleError> {
    if paper_family(robot, task) {
        return Ok((
            inverse_kinematics(robot, state),
            guess,
            PlatformJacobian::paper(),
        ));
    }
    let (kin, par) = inverse_kinematics_general(robot, task, state, guess)
        .map_err(SampleError::Parametrisation)?;
    let idx = task.parasitic_indices();
    let jac = PlatformJacobian::general(&par.dp_dx, par.full.pos[4], par.full.pos[5]);
    Ok((kin, idx.map(|k| par.full.pos[k]), jac))
}

/// The affine data of one (X, Ẋ) (module doc). Units: τ in N, Ẍ in m/s² or rad/s² per task
/// coordinate, f in N or N·m, z in N.
#[derive(Debug, Clone)]
pub struct Affine {
    /// Kinematics at (X, Ẋ, Ẍ = 0).
    pub kin: Kinematics,
    /// The solved parasitic coordinates (the guess for the next evaluation), m and rad.
    pub parasitic: [f64; 3],
    /// τ at Ẍ = 0 without friction, N.
    pub tau_b: Vector3<f64>,
    /// ∂τ/∂Ẍ = J_q⁻ᵀ M (the ideal mass map).
    pub a: Matrix3<f64>,
    /// A⁻¹.
    pub a_inv: Matrix3<f64>,
    /// ∂τ/∂f (3 × 15).
    pub t: SMatrix<f64, 3, NF>,
    /// z at Ẍ = 0 without friction, N.
    pub z_b: NormalComponents,
    /// ∂z/∂Ẍ (24 × 3).
    pub z_a: SMatrix<f64, 24, 3>,
    /// ∂z/∂f (24 × 15).
    pub z_f: SMatrix<f64, 24, NF>,
    /// Joint velocities v = W Ẋ: W = −(J_qᵀ T)ᵀ (15 × 3).
    pub w: SMatrix<f64, NF, 3>,
    /// Joint velocities from the body kinematics (layout of [`LoadVector`]).
    pub v: LoadVector,
    /// Joint accelerations at Ẍ = 0 (velocity-product terms): a_joint = W Ẍ + w_b.
    pub w_b: LoadVector,
    /// True when the structured build wrote the coefficients ([`super::forward_structured`]):
    /// then the prismatic columns 3..6 of `z_f` are exactly zero (a prismatic friction force
    /// changes τ_n alone: both leg COMs are on the leg axis, docs/model.md §5, §11.1), and the
    /// sliding solve skips them. False for the dense build (round-off there).
    pub structured: bool,
}

/// `kinematics => joint velocities` in the [`LoadVector`] layout: ω_base·a_n, q̇_n,
/// ω_platform − ω_base,n.
pub fn joint_velocity_vector(kin: &Kinematics) -> LoadVector {
    let mut v = LoadVector::zeros();
    for n in 0..3 {
        let l = &kin.legs[n];
        v[n] = l.base.omega.dot(&kin.axes[n]);
        v[3 + n] = l.qd;
        v.fixed_rows_mut::<3>(6 + 3 * n)
            .copy_from(&(kin.platform.omega - l.base.omega));
    }
    v
}

/// `kinematics => joint accelerations` in the [`LoadVector`] layout: α_base·a_n (a_n fixed),
/// q̈_n, α_platform − α_base,n.
pub fn joint_acceleration_vector(kin: &Kinematics) -> LoadVector {
    let mut v = LoadVector::zeros();
    for n in 0..3 {
        let l = &kin.legs[n];
        v[n] = l.base.alpha.dot(&kin.axes[n]);
        v[3 + n] = l.qdd;
        v.fixed_rows_mut::<3>(6 + 3 * n)
            .copy_from(&(kin.platform.alpha - l.base.alpha));
    }
    v
}

/// `(X, Ẋ) => the state (X, Ẋ, Ẍ = 0)` at which the affine data are built.
fn rest_state(pos: &Vector3<f64>, vel: &Vector3<f64>) -> State {
    State {
        pos: *pos,
        vel: *vel,
        acc: Vector3::zeros(),
    }
}

/// `(system, kinematics, friction loads) => (τ, z)` of one reaction solve.
fn solve_rhs(
    robot: &Robot,
    sys: &DenseSystem,
    kin: &Kinematics,
    f: &FrictionLoads,
) -> (Vector3<f64>, NormalComponents) {
    let b: DVector<f64> = right_hand_side(robot, kin, f);
    let y = sys.solve(&b);
    let r = Reactions::from_unknowns(kin, y.as_slice());
    (r.drive(), normal_components(&r))
}

impl Affine {
    /// `(robot, task, X, Ẋ, guess) => affine data` (module doc): the structured build
    /// ([`super::forward_structured`]) where it serves the pose, else the dense build
    /// ([`Affine::new_dense`]), which also gives the diagnosis of a singular pose. Errors: the
    /// parasitic solve, type I (leg length, stroke), a rank-deficient reaction system
    /// (singular), a singular mass map.
    pub fn new(
        robot: &Robot,
        task: TaskCoordinates,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        guess: [f64; 3],
    ) -> Result<Affine, SampleError> {
        let (kin, parasitic, jac) =
            kinematics_with_jacobian(robot, task, &rest_state(pos, vel), guess)?;
        let mut af = Affine {
            kin,
            parasitic,
            tau_b: Vector3::zeros(),
            a: Matrix3::zeros(),
            a_inv: Matrix3::zeros(),
            t: SMatrix::zeros(),
            z_b: NormalComponents::zeros(),
            z_a: SMatrix::zeros(),
            z_f: SMatrix::zeros(),
            w: SMatrix::zeros(),
            v: LoadVector::zeros(),
            w_b: LoadVector::zeros(),
            structured: false,
        };
        af.build(robot, task, pos, vel, &jac)?;
        Ok(af)
    }

    /// [`Affine::new`] in place: `(robot, task, X, Ẋ, guess) => self` (the same data, the
    /// record reused: no zeroing or copy of its ≈ 7.5 KB; the integrator's path). On an error
    /// `self` holds partial data.
    pub fn update(
        &mut self,
        robot: &Robot,
        task: TaskCoordinates,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        guess: [f64; 3],
    ) -> Result<(), SampleError> {
        let st = rest_state(pos, vel);
        let jac = if paper_family(robot, task) {
            // The paper's family: written straight into the record (no copy of the ≈ 2.4 KB
            // kinematics through a returned tuple).
            self.kin = inverse_kinematics(robot, &st);
            self.parasitic = guess;
            PlatformJacobian::paper()
        } else {
            let jac;
            (self.kin, self.parasitic, jac) = kinematics_with_jacobian(robot, task, &st, guess)?;
            jac
        };
        self.build(robot, task, pos, vel, &jac)
    }

    /// `(self.kin at (X, Ẋ, Ẍ = 0), platform Jacobians) => the coefficients in self`: the
    /// structured build, else (not served, singular A) the dense one; reach checked first.
    fn build(
        &mut self,
        robot: &Robot,
        task: TaskCoordinates,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        jac: &PlatformJacobian,
    ) -> Result<(), SampleError> {
        check_reach(robot, &self.kin).map_err(SampleError::Reach)?;
        let (kin, out) = self.coefficients_mut();
        let a_inv = coefficients_into(robot, kin, jac, out)
            .then(|| self.a.try_inverse())
            .flatten()
            .filter(|m| m.iter().all(|v| v.is_finite()));
        let Some(a_inv) = a_inv else {
            *self = Self::dense_from(robot, task, pos, vel, self.kin, self.parasitic)?;
            return Ok(());
        };
        self.a_inv = a_inv;
        self.structured = true;
        self.v = joint_velocity_vector(&self.kin);
        self.w_b = joint_acceleration_vector(&self.kin);
        Ok(())
    }

    /// `(robot, task, X, Ẋ, guess) => affine data` by the dense build (module doc): one SVD of
    /// the 42 × 42 system and 19 solves. The reference of the structured build, and its
    /// fallback near singularities. Errors as [`Affine::new`].
    pub fn new_dense(
        robot: &Robot,
        task: TaskCoordinates,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        guess: [f64; 3],
    ) -> Result<Affine, SampleError> {
        let (kin, parasitic) = kinematics_at(robot, task, &rest_state(pos, vel), guess)?;
        check_reach(robot, &kin).map_err(SampleError::Reach)?;
        Self::dense_from(robot, task, pos, vel, kin, parasitic)
    }

    /// The dense build from the kinematics at (X, Ẋ, Ẍ = 0) (reach already checked).
    fn dense_from(
        robot: &Robot,
        task: TaskCoordinates,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        kin: Kinematics,
        parasitic: [f64; 3],
    ) -> Result<Affine, SampleError> {
        let st = |acc: Vector3<f64>| State {
            pos: *pos,
            vel: *vel,
            acc,
        };
        let sys = DenseSystem::new(robot, &kin);
        if sys.rank() < N_UNKNOWNS {
            let b = right_hand_side(robot, &kin, &FrictionLoads::zero());
            return Err(SampleError::Singular(sys.diagnose(&b)));
        }
        let zero = FrictionLoads::zero();
        let (tau_b, z_b) = solve_rhs(robot, &sys, &kin, &zero);
        let mut a = Matrix3::zeros();
        let mut z_a = SMatrix::<f64, 24, 3>::zeros();
        for i in 0..3 {
            let (ki, _) = kinematics_at(robot, task, &st(Vector3::ith(i, 1.0)), parasitic)?;
            let (ti, zi) = solve_rhs(robot, &sys, &ki, &zero);
            a.set_column(i, &(ti - tau_b));
            z_a.set_column(i, &(zi - z_b));
        }
        let mut t = SMatrix::<f64, 3, NF>::zeros();
        let mut z_f = SMatrix::<f64, 24, NF>::zeros();
        for k in 0..NF {
            let f = friction_loads(&LoadVector::ith(k, 1.0));
            let (tk, zk) = solve_rhs(robot, &sys, &kin, &f);
            t.set_column(k, &(tk - tau_b));
            z_f.set_column(k, &(zk - z_b));
        }
        let a_inv = a.try_inverse().filter(|m| m.iter().all(|v| v.is_finite()));
        let Some(a_inv) = a_inv else {
            let b = right_hand_side(robot, &kin, &zero);
            return Err(SampleError::Singular(sys.diagnose(&b)));
        };
        let w = -(kin.jq.transpose() * t).transpose();
        let v = joint_velocity_vector(&kin);
        let w_b = joint_acceleration_vector(&kin);
        Ok(Affine {
            kin,
            parasitic,
            tau_b,
            a,
            a_inv,
            t,
            z_b,
            z_a,
            z_f,
            w,
            v,
            w_b,
            structured: false,
        })
    }

    /// `=> (the kinematics, the coefficient fields as the destinations of the structured build`
    /// [`coefficients_into`]`)`.
    pub fn coefficients_mut(&mut self) -> (&Kinematics, CoefficientsMut<'_>) {
        let out = CoefficientsMut {
            tau_b: &mut self.tau_b,
            a: &mut self.a,
            t: &mut self.t,
            z_b: &mut self.z_b,
            z_a: &mut self.z_a,
            z_f: &mut self.z_f,
            w: &mut self.w,
        };
        (&self.kin, out)
    }

    /// `(Ẍ, f) => τ = τ_b + A Ẍ + T f`, N.
    pub fn tau(&self, acc: &Vector3<f64>, f: &LoadVector) -> Vector3<f64> {
        self.tau_b + self.a * acc + self.t * f
    }

    /// `(Ẍ, f) => z = z_b + Z_a Ẍ + Z_f f`, N.
    pub fn z(&self, acc: &Vector3<f64>, f: &LoadVector) -> NormalComponents {
        self.z_b + self.z_a * acc + self.z_f * f
    }

    /// `Ẍ => joint accelerations W Ẍ + w_b`.
    pub fn joint_accelerations(&self, acc: &Vector3<f64>) -> LoadVector {
        self.w * acc + self.w_b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::solve::solve_kinematics;
    use crate::model::presets::preset;

    #[test]
    fn the_structured_build_has_exactly_zero_prismatic_columns_of_z_f() {
        // What the sliding solve relies on when it skips them (`Affine::structured`).
        for name in ["zhang2018-regular", "tsai-3rps"] {
            let robot = preset(name).unwrap();
            let task = robot.task_coordinates();
            let st = crate::trajectory::state_at(&robot, 0.37).unwrap();
            let g = robot.parasitic_guess();
            let af = Affine::new(&robot, task, &st.pos, &st.vel, g).unwrap();
            assert!(af.structured, "{name}");
            for c in 3..6 {
                assert!(af.z_f.column(c).iter().all(|&v| v == 0.0), "{name} {c}");
            }
            let dense = Affine::new_dense(&robot, task, &st.pos, &st.vel, g).unwrap();
            assert!(!dense.structured);
            assert!((dense.z_f - af.z_f).amax() <= 1e-9 * af.z_f.amax());
        }
    }

    #[test]
    fn affine_maps_match_direct_solves() {
        let robot = preset("zhang2018-regular").unwrap();
        let st = crate::trajectory::state_at(&robot, 0.37).unwrap();
        let af = Affine::new(&robot, TaskCoordinates::PAPER, &st.pos, &st.vel, [0.0; 3]).unwrap();
        // Ideal τ at the trajectory's Ẍ: affine map vs the dense sample.
        let s = solve_kinematics(&robot, inverse_kinematics(&robot, &st)).unwrap();
        let tau = af.tau(&st.acc, &LoadVector::zeros());
        assert!((tau - s.ideal.drive()).amax() < 1e-9 * tau.amax());
        // W Ẋ = joint velocities from the kinematics; W Ẍ + w_b = joint accelerations.
        assert!((af.w * st.vel - af.v).amax() < 1e-12);
        let acc = joint_acceleration_vector(&inverse_kinematics(&robot, &st));
        assert!((af.joint_accelerations(&st.acc) - acc).amax() < 1e-10);
        // With the coupled friction of the dense sample: the same τ and z.
        let fr = s.friction.unwrap();
        let f = load_vector(&fr.loads);
        let tau = af.tau(&st.acc, &f);
        assert!((tau - fr.reactions.drive()).amax() < 1e-9 * tau.amax());
        let z = af.z(&st.acc, &f);
        assert!((z - normal_components(&fr.reactions)).amax() < 1e-9 * z.amax());
    }
}
