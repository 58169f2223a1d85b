//! The structured real-time solve (docs/model.md §6, §7): `(X, Ẋ, Ẍ) => τ_ideal, τ, normals, reactions`.
//!
//! [`Solver::solve`] first tries the planar fast path ([`super::planar`], same equations
//! specialised to rotations about ŷ); this file is the general path it hands hard, singular and
//! non-planar samples to, and the public types.
//!
//! # Elimination (docs/model.md §6, unknown layout of [`crate::dynamics::newton_euler`])
//!
//! Per leg n the shared elimination of [`super::structured::Legs`] with every axis ŷ leaves the
//! ball force F_S,n = α_n u_n + β_n b_n + γ_n ŷ (b_n = ŷ × u_n) with β_n = −c_n/(w_n·b_n) fixed by
//! the leg's moment balance about its axis. The platform's six equations Σ F_S = F_p,
//! Σ r_n × F_S = M_p (r_n = S_n − c_p) are then block lower-triangular: the in-plane rows
//! (F_x, F_z, M_y) contain only α (3 × 3 P), the out-of-plane rows (F_y, M_x, M_z) contain γ
//! (3 × 3 Q) with the α and β terms on the right. Nothing here assumes zero COM offsets,
//! diagonal inertia or exactly planar legs; only that every revolute axis is ŷ
//! (docs/model.md §1).
//!
//! # Friction (docs/model.md §7)
//!
//! Friction loads change only the right-hand side: a revolute torque T_R changes c_n by −T_R; a
//! spherical torque T_S changes c_n by ŷ·T_S and M_p by −T_S; a prismatic force f_P changes f_r by
//! −f_P u and f_b by +f_P u (so c_n by f_P ŷ·((c_b − c_r) × u) = 0 exactly, since the model puts
//! both leg COMs on the leg axis (docs/model.md §5), and τ_n by −f_P). The prismatic columns of Y are
//! therefore exactly zero: the N_P do not feed back, and Newton runs on the six normals of the
//! revolute and spherical joints (N_P follows from the converged z). The 24 normal components z (per leg F_R,x, F_R,z, lateral prismatic force, F_S)
//! are affine in the nine normals, z = z0 + Y·N; the structured path builds only the active
//! block (columns R, S) from six unit responses, in the ball-force coordinates (α, β, γ) of each
//! leg rather than in the 15 Cartesian rows F_R,x, F_R,z, F_S ([`super::structured`]).
//! The fixed point x = g(z0 + Y x) on the six active normals is solved by the chord
//! (simplified Newton) iteration — one 6 × 6 LU of I − ∂g/∂N at the frictionless normals per
//! sample — falling back to full Newton with the reference's backtracking, all to the reference
//! tolerance ([`FP_TOL`](crate::friction::coupled::FP_TOL)). The result is accepted when a
//! cheap induced-norm bound on the loop gain (min of ‖M‖∞ and ‖D⁻¹MD‖∞, D = diag(N)) is below 1,
//! else by the exact spectral radius, else the reference [`LinearResponse::solve`] (continuation
//! with fold detection) decides on the full z0, Y (built densely by `Frame::response`): the same
//! fixed point, or the same failure.

use super::common::inverse3;
pub use super::common::{
    Options, Output, RtError, Status, BLOCK_COND_MAX, CHORD_MAX_ITER, MIN_AXIS_LEVER,
    MIN_LEG_LENGTH_REL,
};
use super::general::General;
use super::kin::{lean_kinematics, lean_kinematics_into, Lean};
use super::planar::Planar;
use super::structured::{finish, Coords, Legs, Structured};
use crate::friction::coupled::LinearResponse;
use crate::friction::model::FrictionLaw;
use crate::kinematics::{check_leg, State};
use crate::model::{Load, Robot};
use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// The real-time solver: robot constants precomputed once, then [`Solver::solve`] per sample.
/// `Sync`: one solver can serve many threads.
#[derive(Debug, Clone)]
pub struct Solver {
    robot: Robot,
    options: Options,
    /// L_c, m.
    lc: f64,
    /// Leg-length floor, m.
    min_rho: f64,
    /// The planar fast path's constants (`None`: the legs are planar only to the config
    /// tolerance, the general path serves every sample).
    pub(super) planar: Option<Planar>,
    /// Every robot outside the paper's family ([`Robot::is_paper_family`]: revolute axes other
    /// than ŷ or task coordinates other than x, z, θ) is served by the general path
    /// ([`super::general`]) alone; the planar and ŷ-axis paths serve the paper's family only.
    general: Option<General>,
}

/// Per-sample structured data: the shared per-leg terms ([`Legs`] with every axis ŷ) and the
/// inverses of the two platform blocks.
struct Frame<'k> {
    legs: Legs<'k>,
    /// Per leg: r_n × u_n, m.
    ru: [V3; 3],
    /// Inverses of the scaled blocks P̃ = diag(1, 1, 1/L_c)·P, Q̃ = diag(1, 1/L_c, 1/L_c)·Q.
    pinv: M3,
    qinv: M3,
    inv_lc: f64,
}

/// The ŷ axes of the paper's family and their leg-plane basis (x̂, ẑ).
const Y_AXES: [V3; 3] = [V3::new(0.0, 1.0, 0.0); 3];
const Y_BASIS: [(V3, V3); 3] = [(V3::new(1.0, 0.0, 0.0), V3::new(0.0, 0.0, 1.0)); 3];

impl<'k> Frame<'k> {
    /// `(solver, kinematics) => frame`: ideal right-hand sides, per-leg vectors, block inverses.
    /// Errors: leg along its axis, singular blocks (thresholds [`MIN_AXIS_LEVER`], [`BLOCK_COND_MAX`]).
    fn new(sv: &'k Solver, kin: &'k Lean) -> Result<Frame<'k>, RtError> {
        Self::with_load(sv, kin, &sv.robot.load)
    }

    /// [`Frame::new`] with the load wrench at O2 given for this sample instead of the robot's.
    fn with_load(sv: &'k Solver, kin: &'k Lean, load: &Load) -> Result<Frame<'k>, RtError> {
        let legs = Legs::build(&sv.robot, kin, load, &Y_AXES, &Y_BASIS);
        legs.check()?;
        let inv_lc = 1.0 / sv.lc;
        let mut p = M3::zeros();
        let mut q = M3::zeros();
        let ru: [V3; 3] = std::array::from_fn(|n| legs.r[n].cross(&legs.u[n]));
        for n in 0..3 {
            let (u, r) = (legs.u[n], legs.r[n]);
            // In-plane block (rows F_x, F_z, M_y/L_c; column n multiplies α_n).
            p[(0, n)] = u.x;
            p[(1, n)] = u.z;
            p[(2, n)] = ru[n].y * inv_lc;
            // Out-of-plane block (rows F_y, M_x/L_c, M_z/L_c; column n multiplies γ_n): r × ŷ = (−r_z, 0, r_x).
            q[(0, n)] = 1.0;
            q[(1, n)] = -r.z * inv_lc;
            q[(2, n)] = r.x * inv_lc;
        }
        let pinv = match inverse3(&p) {
            Some((inv, cond)) if cond <= BLOCK_COND_MAX => inv,
            Some((_, cond)) => return Err(RtError::TypeII { cond }),
            None => {
                return Err(RtError::TypeII {
                    cond: f64::INFINITY,
                })
            }
        };
        let qinv = match inverse3(&q) {
            Some((inv, cond)) if cond <= BLOCK_COND_MAX => inv,
            Some((_, cond)) => return Err(RtError::Constraint { cond }),
            None => {
                return Err(RtError::Constraint {
                    cond: f64::INFINITY,
                })
            }
        };
        Ok(Frame {
            legs,
            ru,
            pinv,
            qinv,
            inv_lc,
        })
    }
}

impl Structured for Frame<'_> {
    /// The planar fast path's iteration, step for step ([`Structured::SUBSTITUTION_FIRST`]).
    const SUBSTITUTION_FIRST: bool = false;

    fn legs(&self) -> &Legs<'_> {
        &self.legs
    }

    /// `(c, F_p, M_p) => (α, β, γ)`: the block solve. β_n = −c_n/(w_n·b_n);
    /// P̃ α = [F_x, F_z, M_y/L_c] − Σ β (b, r×b); Q̃ γ = [F_y, M_x/L_c, M_z/L_c] − Σ β(…) − Σ α(…)
    /// (F_S,n = α_n u_n + β_n b_n + γ_n ŷ). Linear in (c, F_p, M_p).
    #[inline]
    fn coords(&self, c: &[f64; 3], fp: &V3, mp: &V3) -> Coords {
        let lg = &self.legs;
        let il = self.inv_lc;
        let beta = lg.beta(c);
        let mut rin = V3::new(fp.x, fp.z, mp.y * il);
        let mut rout = V3::new(fp.y, mp.x * il, mp.z * il);
        for n in 0..3 {
            let (b, rb) = (&lg.b[n], &lg.rb[n]);
            rin -= beta[n] * V3::new(b.x, b.z, rb.y * il);
            rout -= beta[n] * V3::new(b.y, rb.x * il, rb.z * il);
        }
        let alpha = self.pinv * rin;
        for n in 0..3 {
            let (u, ru) = (&lg.u[n], &self.ru[n]);
            rout -= alpha[n] * V3::new(u.y, ru.x * il, ru.z * il);
        }
        let gamma = self.qinv * rout;
        Coords {
            al: alpha.into(),
            be: beta,
            ga: gamma.into(),
        }
    }
}

impl Solver {
    /// `robot => solver` with [`Options::default`] (friction on, reactions off). Clones the robot
    /// once; nothing is allocated per sample afterwards.
    pub fn new(robot: &Robot) -> Self {
        Self::with_options(robot, Options::default())
    }

    /// `(robot, options) => solver`.
    pub fn with_options(robot: &Robot, options: Options) -> Self {
        let lc = robot.geometry.characteristic_length();
        let lc = if lc > 0.0 && lc.is_finite() { lc } else { 1.0 };
        let min_rho = MIN_LEG_LENGTH_REL * lc;
        Solver {
            robot: robot.clone(),
            options,
            lc,
            min_rho,
            planar: Planar::new(robot, lc, min_rho).filter(|_| robot.is_paper_family()),
            general: (!robot.is_paper_family()).then(|| General::new(robot, lc, min_rho)),
        }
    }

    /// The options in use.
    pub fn options(&self) -> Options {
        self.options
    }

    /// Change what [`Solver::solve`] computes.
    pub fn set_options(&mut self, options: Options) {
        self.options = options;
    }

    /// True when the planar fast path (`planar.rs`) serves this robot's samples (legs planar
    /// to [`super::planar::PLANAR_TOL`]·L_c); false when the general path serves them all.
    pub fn has_fast_path(&self) -> bool {
        self.planar.is_some()
    }

    /// The robot the solver was built from.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// `(X, Ẋ, Ẍ) => out`: τ_ideal, τ with friction (configured coupling), normals, loads,
    /// iterations, status and optionally all reactions; docs/model.md §6 structured solve and §7 fixed
    /// point. Writes `out` only on success (fields are overwritten in place; the reactions only
    /// when requested). No heap allocation on the fast path (the reference
    /// fallback for hard friction samples is fixed-size too).
    ///
    /// The state is in the robot's task coordinates ([`Robot::task_coordinates`]); a general
    /// robot's parasitic solve starts from its configured guess ([`Robot::parasitic_guess`];
    /// continue along a trajectory with [`Solver::solve_from`]).
    pub fn solve(&self, state: &State, out: &mut Output) -> Result<(), RtError> {
        self.dispatch(state, None, None, out)
    }

    /// As [`Solver::solve`], with the start of the parasitic solve of a general robot given
    /// (m, rad, order of [`crate::kinematics::TaskCoordinates::parasitic_indices`]; ignored for
    /// the paper's family).
    pub fn solve_from(
        &self,
        state: &State,
        guess: [f64; 3],
        out: &mut Output,
    ) -> Result<(), RtError> {
        self.dispatch(state, Some(guess), None, out)
    }

    /// `(X, Ẋ, Ẍ, W) => out`: as [`Solver::solve`], with the external wrench W = (F, M) on the
    /// platform at O2 (fixed-frame components, N and N·m; it enters as Q_W in paper eq. 28,
    /// docs/model.md §5) given for this sample instead of the robot's fixed `load`. For a
    /// controller whose payload or contact force changes from one period to the next; the same
    /// allocation-free path. A non-finite wrench is [`RtError::NonFinite`].
    ///
    /// ```
    /// use rps3::model::{presets::preset, Load};
    /// use rps3::nalgebra::Vector3;
    /// use rps3::{Output, Pose, Solver, State};
    ///
    /// let robot = preset("zhang2018-regular").unwrap();
    /// let solver = Solver::new(&robot);
    /// let state = State::at_rest(Pose::new(0.0, 0.515, 65f64.to_radians()));
    /// let mut out = Output::default();
    /// // 50 N more downward force on the platform than the preset's load:
    /// let load = Load {
    ///     force: robot.load.force + Vector3::new(0.0, 0.0, -50.0),
    ///     moment: robot.load.moment,
    /// };
    /// solver.solve_with_load(&state, &load, &mut out).unwrap();
    /// assert!(out.tau.iter().all(|t| t.is_finite()));
    /// ```
    pub fn solve_with_load(
        &self,
        state: &State,
        load: &Load,
        out: &mut Output,
    ) -> Result<(), RtError> {
        self.dispatch(state, None, Some(load), out)
    }

    /// [`Solver::solve`] by the planar fast path alone, gated on the sample's sliding speeds
    /// (the planar sample's own kinematics, [`super::planar::SlidingSpeeds`]): `Some(true)`
    /// with `out` written when `accept` takes them, `Some(false)` with `out` untouched when it
    /// does not, `None` when the planar path does not serve this robot or sample (then
    /// [`Solver::solve`] decides). `out.pose` is not written. For the inverse drive of forward
    /// dynamics, which takes τ from the solver only where every joint slides as its segment
    /// says.
    pub fn solve_planar_if(
        &self,
        state: &State,
        out: &mut Output,
        accept: impl FnOnce(&super::planar::SlidingSpeeds) -> bool,
    ) -> Option<bool> {
        if !finite_state(state) {
            return None;
        }
        self.planar
            .as_ref()?
            .solve_if(state, &self.options, out, accept)
    }

    /// `(state, start of the parasitic solve, this sample's wrench or the robot's) => out`:
    /// checks the input; a general robot goes to the general path; the paper's family to the
    /// planar fast path, then the ŷ-axis structured path.
    fn dispatch(
        &self,
        state: &State,
        guess: Option<[f64; 3]>,
        load: Option<&Load>,
        out: &mut Output,
    ) -> Result<(), RtError> {
        let fin = |v: &V3| v.iter().all(|a| a.is_finite());
        if !finite_state(state) || load.is_some_and(|l| !(fin(&l.force) && fin(&l.moment))) {
            return Err(RtError::NonFinite);
        }
        if let Some(gen) = &self.general {
            let guess = guess.unwrap_or_else(|| self.robot.parasitic_guess());
            let load = load.unwrap_or(&self.robot.load);
            return gen.solve(&self.robot, &self.options, state, guess, load, out);
        }
        self.dispatch_paper(state, load, out)?;
        out.pose = [
            state.pos[0],
            self.robot.geometry.platform_y(),
            state.pos[1],
            0.0,
            std::f64::consts::FRAC_PI_2 - state.pos[2],
            0.0,
        ];
        Ok(())
    }

    /// The paper's family: the planar fast path, then the ŷ-axis structured path.
    fn dispatch_paper(
        &self,
        state: &State,
        load: Option<&Load>,
        out: &mut Output,
    ) -> Result<(), RtError> {
        // The planar fast path (planar.rs) serves the regular samples of planar robots; it
        // hands everything else (hard or singular samples, non-planar robots) to the general path.
        if let Some(pl) = &self.planar {
            let served = match load {
                None => pl.solve(state, &self.options, out),
                Some(l) => pl.solve_with_load(state, &l.force, &l.moment, &self.options, out),
            };
            if served.is_some() {
                return Ok(());
            }
        }
        match load {
            None => self.solve_general(state, out),
            Some(l) => self.solve_general_with_load(state, l, out),
        }
    }

    /// The ŷ-axis structured path of [`Solver::solve`] (module comment): any robot of the
    /// paper's family (legs planar to the config tolerance), the spectral and reference
    /// fallbacks, and every error.
    pub(super) fn solve_general(&self, state: &State, out: &mut Output) -> Result<(), RtError> {
        self.solve_general_with_load(state, &self.robot.load, out)
    }

    /// [`Solver::solve_general`] with the load wrench given for this sample.
    fn solve_general_with_load(
        &self,
        state: &State,
        load: &Load,
        out: &mut Output,
    ) -> Result<(), RtError> {
        let mut kin = Lean::default();
        lean_kinematics_into(&self.robot, state, &mut kin);
        for (n, l) in kin.legs.iter().enumerate() {
            check_leg(n, l.rho, l.q, self.min_rho, self.robot.geometry.stroke)
                .map_err(RtError::Reach)?;
        }
        let fr = Frame::with_load(self, &kin, load)?;
        finish(&fr, &self.robot.friction, &self.options, out)
    }

    /// `(X, Ẋ, Ẍ) => z(N) = z0 + Y·N`: the structured path's affine normal map at a state
    /// (for diagnostics and tests; the same map [`crate::dynamics::solve::friction_response`]
    /// builds densely).
    pub fn response(&self, state: &State) -> Result<LinearResponse, RtError> {
        if let Some(gen) = &self.general {
            return gen.response(&self.robot, state, self.robot.parasitic_guess());
        }
        let kin = lean_kinematics(&self.robot, state);
        let fr = Frame::new(self, &kin)?;
        Ok(fr.response(&FrictionLaw::from_velocities(
            &self.robot.friction,
            fr.joint_velocities(),
        )))
    }
}

/// `(X, Ẋ, Ẍ) => every entry finite`: the input check every entry point shares.
fn finite_state(state: &State) -> bool {
    let fin = |v: &V3| v.iter().all(|a| a.is_finite());
    fin(&state.pos) && fin(&state.vel) && fin(&state.acc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::solve::{friction_response, solve_sample};
    use crate::kinematics::inverse_kinematics;
    use crate::model::presets::preset;
    use crate::model::Coupling;
    use crate::realtime::structured::Active;

    fn traj_state(robot: &Robot, t: f64) -> State {
        crate::trajectory::state_at(robot, t).expect("harmonic trajectory")
    }

    #[test]
    fn inverse3_round_trip_and_condition() {
        let b = M3::new(2.0, -1.0, 0.5, 0.3, 4.0, -2.0, 1.0, 0.0, 3.0);
        let (inv, cond) = inverse3(&b).unwrap();
        assert!((inv * b - M3::identity()).amax() < 1e-14);
        assert!(cond >= 1.0);
        let s = M3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        assert!(inverse3(&s).map(|x| x.1 > BLOCK_COND_MAX).unwrap_or(true));
    }

    #[test]
    fn cross_check_values_and_dense_agreement() {
        // docs/model.md §4 cross-check: t = 0.3 s, τ_ideal = (−499.05, 487.12, 129.69) N and coupled
        // τ = (−476.08, 429.37, 92.70) N on zhang2018-regular.
        let robot = preset("zhang2018-regular").unwrap();
        let sv = Solver::with_options(
            &robot,
            Options {
                friction: true,
                reactions: true,
            },
        );
        let st = traj_state(&robot, 0.3);
        let mut out = Output::default();
        sv.solve(&st, &mut out).unwrap();
        for (n, w) in [-499.05, 487.12, 129.69].iter().enumerate() {
            assert!((out.tau_ideal[n] - w).abs() < 0.006);
        }
        for (n, w) in [-476.08, 429.37, 92.70].iter().enumerate() {
            assert!((out.tau[n] - w).abs() < 0.006);
        }
        assert_eq!(out.status, Status::Newton);
        let d = solve_sample(&robot, &st).unwrap();
        let df = d.friction.unwrap();
        assert!((out.tau - df.reactions.drive()).norm() < 1e-10 * out.tau.norm());
        // The structured affine map equals the dense one.
        let kin = inverse_kinematics(&robot, &st);
        let sys = crate::dynamics::newton_euler::DenseSystem::new(&robot, &kin);
        let dr = friction_response(&robot, &kin, &sys, &FrictionLaw::new(&robot.friction, &kin));
        let r = sv.response(&st).unwrap();
        assert!((r.z0 - dr.z0).amax() < 1e-10 * dr.z0.amax());
        assert!((r.y - dr.y).amax() < 1e-10 * dr.y.amax().max(1.0));
    }

    #[test]
    fn direct_reduced_block_equals_the_full_response() {
        let robot = preset("zhang2018-regular").unwrap();
        let sv = Solver::new(&robot);
        for t in [0.0, 0.13, 0.5, 0.77] {
            let kin = lean_kinematics(&robot, &traj_state(&robot, t));
            let fr = Frame::new(&sv, &kin).unwrap();
            let law = FrictionLaw::from_velocities(&robot.friction, fr.joint_velocities());
            let full = fr.response(&law);
            let lg = fr.legs();
            let a = fr
                .reduced(&law, &fr.coords(&lg.c0, &lg.fp, &lg.mp))
                .active(lg);
            let b = Active::from_response(&full);
            for r in 0..15 {
                assert!((a.z0a[r] - b.z0a[r]).abs() <= 1e-14 * full.z0.amax());
            }
            for r in 0..15 {
                for c in 0..6 {
                    assert!((a.yc[c][r] - b.yc[c][r]).abs() <= 1e-15 * full.y.amax());
                }
            }
            // The prismatic columns of the full map are exactly zero.
            for j in 3..6 {
                assert!(full.y.column(j).iter().all(|&v| v == 0.0));
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let robot = preset("zhang2018-regular").unwrap();
        let sv = Solver::new(&robot);
        let mut out = Output::default();
        let mut st = traj_state(&robot, 0.1);
        st.vel.x = f64::NAN;
        assert_eq!(sv.solve(&st, &mut out), Err(RtError::NonFinite));
        let mut st = traj_state(&robot, 0.1);
        st.acc.z = f64::INFINITY;
        assert_eq!(sv.solve(&st, &mut out), Err(RtError::NonFinite));
        let st = State::at_rest(crate::Pose::new(1e300, 0.5, 1.0));
        assert!(sv.solve(&st, &mut out).is_err());
    }

    #[test]
    fn failure_tags_match_the_csv_status_column() {
        // The real-time failure of a sample carries the tag the dense path writes in
        // timeseries.csv for the same sample (singular, jamming, ok).
        let mut out = Output::default();
        for (name, t, want) in [
            ("zhang2018", 0.0, "singular"),
            ("zhang2018-near-singular", 0.0, "no_fixed_point"),
            ("zhang2018-regular", 0.3, "ok"),
        ] {
            let robot = preset(name).unwrap();
            let st = traj_state(&robot, t);
            let rt = match Solver::new(&robot).solve(&st, &mut out) {
                Ok(()) => "ok",
                Err(e) => e.tag(),
            };
            let dense = crate::simulate::run_sample(&robot, t, &st).status.tag();
            assert_eq!((rt, dense), (want, want), "{name} t = {t}");
        }
        let robot = preset("zhang2018-regular").unwrap();
        let st = State::at_rest(crate::Pose::new(f64::NAN, 0.5, 1.0));
        let e = Solver::new(&robot).solve(&st, &mut out).unwrap_err();
        assert_eq!(e.tag(), "non_finite");
        let mut far = robot.clone();
        far.geometry.stroke = Some([0.0, 1e-3]);
        let e = Solver::new(&far)
            .solve(&traj_state(&robot, 0.3), &mut out)
            .unwrap_err();
        assert_eq!(e.tag(), "stroke");
    }

    #[test]
    fn per_sample_wrench_equals_the_robot_built_with_it() {
        // solve_with_load(W) must give what a solver built from a robot whose fixed load is W
        // gives, on the fast path and on the general path, coupled and one-pass.
        let robot = preset("zhang2018-regular").unwrap();
        let mut tilted = robot.clone();
        tilted.geometry.platform_joints[2].y += 1e-7;
        let mut one = robot.clone();
        one.friction.coupling = Coupling::OnePass;
        let all = Options {
            friction: true,
            reactions: true,
        };
        let loads = [
            Load {
                force: Vector3::new(0.0, 0.0, 0.0),
                moment: Vector3::new(0.0, 0.0, 0.0),
            },
            Load {
                force: Vector3::new(-40.0, 25.0, -150.0),
                moment: Vector3::new(10.0, -30.0, 60.0),
            },
        ];
        let (mut a, mut b) = (Output::default(), Output::default());
        for base in [&robot, &tilted, &one] {
            let sv = Solver::with_options(base, all);
            for load in &loads {
                let mut fixed = base.clone();
                fixed.load = load.clone();
                let sf = Solver::with_options(&fixed, all);
                for t in [0.0, 0.13, 0.3, 0.77] {
                    let st = traj_state(base, t);
                    sv.solve_with_load(&st, load, &mut a).unwrap();
                    sf.solve(&st, &mut b).unwrap();
                    let scale = b.tau.amax().max(1.0);
                    assert!((a.tau - b.tau).amax() <= 1e-12 * scale, "{t}");
                    assert!((a.tau_ideal - b.tau_ideal).amax() <= 1e-12 * scale, "{t}");
                    let (na, nb) = (a.normals.to_array(), b.normals.to_array());
                    for j in 0..9 {
                        assert!((na[j] - nb[j]).abs() <= 1e-12 * scale, "{t} {j}");
                    }
                    // And the load really matters: a different wrench, a different τ.
                    sv.solve(&st, &mut b).unwrap();
                    assert!((a.tau - b.tau).amax() > 1e-3, "{t}");
                }
            }
        }
        let st = traj_state(&robot, 0.3);
        let bad = Load {
            force: Vector3::new(f64::INFINITY, 0.0, 0.0),
            moment: Vector3::zeros(),
        };
        let sv = Solver::new(&robot);
        assert_eq!(
            sv.solve_with_load(&st, &bad, &mut a),
            Err(RtError::NonFinite)
        );
    }
}
