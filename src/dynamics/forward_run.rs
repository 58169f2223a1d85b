//! Forward-dynamics simulation (docs/model.md §11): the integrator state and its advance,
//! `(robot, task coordinates, settings, X₀, Ẋ₀, drive) => states at requested times, stick/slip
//! events, statistics`.
//!
//! State y = (X, Ẋ, W): the task coordinates, their rates and the work W = ∫(τ·q̇ + F·v_O2 +
//! M·ω + P_friction) dt done on the robot (the energy audit's integral). The parasitic
//! coordinates and every body's motion come from (X, Ẋ) through the kinematics at each
//! evaluation, so the loop closure cannot drift. Each evaluation is one affine build
//! ([`super::forward_affine`]) and one coupled solve ([`super::forward::solve`]).
//!
//! Integration: Verner's 9(8) pair with error control ([`crate::integrate::vern9`], 16
//! evaluations per step; landings on a target much closer than its proposal by cheaper pairs,
//! [`Method`]: DOP853, 12 evaluations, [`MID_SPAN`]; Dormand–Prince 5(4), 6, [`SHORT_SPAN`]);
//! each step is
//! clipped to land exactly on the next requested time and the next break of the drive, or
//! stretched to it when it lies at most [`LAND_STRETCH`] times the proposed step away (no sliver
//! step after it).
//! `exact` stiction: between events the joint modes are fixed (sliding with a fixed direction,
//! or stuck), so the right-hand side is smooth; after each accepted step the switching
//! functions ([`crate::friction::stiction::switching`]) are checked and a sign change is
//! located by re-stepping ([`crate::integrate::event::locate`], to [`EVENT_TOL`]); there the
//! modes are decided again ([`crate::friction::stiction_search::decide`]), the rates of newly stuck
//! joints are projected to exactly zero sliding speed, and integration restarts. `regularized`:
//! the smooth law ([`crate::friction::stiction_regularized`]), no events.
//!
//! A step whose evaluation fails (a leg leaves its stroke or reaches zero length, a singular
//! reaction system, a singular parametrisation) is retried shorter; below [`MIN_STEP`] the run
//! stops with the time and the cause.

use super::forward::{solve_weighted_into, Forward, ForwardError};
use super::forward_affine::{load_vector, Affine, LoadVector, NF};
use super::forward_drive::Drive;
use crate::friction::coupled::NormalVector;
use crate::friction::model::FrictionLaw;
use crate::friction::stiction::{initial_states, solver_modes, switching, JointState};
use crate::friction::stiction_regularized;
use crate::friction::stiction_search::decide;
use crate::integrate::{event, Dop853, Dopri5, Tolerances, Vern9};
use crate::kinematics::TaskCoordinates;
use crate::model::Robot;
use nalgebra::{SMatrix, SVector, Vector3};

/// Length of the integrator state (X, Ẋ, W).
pub const STATE: usize = 7;
/// The integrator state.
pub type Y = SVector<f64, STATE>;

/// Width of the final bracket of an event time, s (relative to max(1, t) plus this absolute).
pub const EVENT_TOL: f64 = 1e-13;
/// Events this close before a break of the drive (s, relative to max(1, t)) are decided at
/// the break, under the drive's next piece.
pub const BREAK_SNAP: f64 = 1e-7;
/// Sliding joints this slow at an event (m/s at the sliding surface) are decided with it.
pub const GROUP_SPEED: f64 = 1e-9;
/// A step that lands on an output time or a break this much shorter than the Verner 9(8) step
/// proposed (span ≤ SHORT_SPAN·h) is taken by Dormand–Prince 5(4): 6 evaluations instead of 16
/// where the targets, not the accuracy, limit the step (dense output rows, a controller period).
/// When its error estimate rejects it, the landing is taken by Verner 9(8) (whose proposal
/// stands: the span is far below it).
pub const SHORT_SPAN: f64 = 0.1;
/// A landing on an output time or a break at most this fraction of the Verner 9(8) proposal
/// away (and beyond Dormand–Prince 5(4)'s reach) is taken by DOP853: 12 evaluations instead of
/// 16 (docs/model.md §11.1). On the regular preset at rtol 1e-9, DOP853's error estimate at the
/// Verner proposal h is ≈ 20–160 (in the units of the tolerance, order 8): at 0.6·h it is
/// ≈ 20–160 × 0.6⁸ ≈ 0.3–2.7, and the landings of 1 s of motion (spans 0.13–0.55 of h) came out
/// at 7e-6–0.33 (2026-12-24). When its estimate rejects the landing, Verner 9(8) takes it.
pub const MID_SPAN: f64 = 0.6;
/// A long landing whose error estimate is at most this (a step the targets, not the accuracy,
/// limited: output rows closer than the Verner proposal can grow) lets Dormand–Prince 5(4) try
/// the next landing as short when it is no longer ...
pub const SHORT_TRY_ERR: f64 = 1e-3;
/// ... and whose span is at most this fraction of the Verner proposal (longer landings, at the
/// drive's breaks of the bench run, are beyond Dormand–Prince 5(4)'s reach: tried, they were
/// rejected and retaken).
pub const SHORT_TRY_SPAN: f64 = 0.3;
/// A target (an output time, a break of the drive) at most this factor beyond the proposed
/// step is reached by stretching that step instead of taking a sliver after it. The
/// step-size rule's safety factor 0.9 (error ≈ 0.9⁹ ≈ 0.39 of the tolerance at the proposed
/// step, error estimate of order 8) leaves room: 1.05⁹ ≈ 1.55 brings the expected error to
/// ≈ 0.60.
pub const LAND_STRETCH: f64 = 1.05;
/// Shortest step before a failing evaluation stops the run, s (relative to max(1, t)).
pub const MIN_STEP: f64 = 1e-12;

pub use crate::model::forward::Stiction;

/// The pair that takes a step (cheapest first; module doc): every step that does not land on
/// a target, and every landing the cheaper pairs cannot reach, is Verner 9(8)'s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Method {
    /// Dormand–Prince 5(4), 6 evaluations ([`SHORT_SPAN`]).
    Short,
    /// DOP853, 12 evaluations ([`MID_SPAN`]).
    Mid,
    /// Verner 9(8), 16 evaluations.
    Long,
}

impl Method {
    /// The next dearer pair (a rejected landing is retaken by it); Verner 9(8) for itself.
    fn dearer(self) -> Self {
        match self {
            Method::Short => Method::Mid,
            Method::Mid | Method::Long => Method::Long,
        }
    }

    /// `(h, error norm, rejected just before) => next step length` by this pair's rule.
    fn next_h(self, h: f64, err: f64, after_reject: bool) -> f64 {
        match self {
            Method::Short => Dopri5::next_h(h, err, after_reject),
            Method::Mid => Dop853::next_h(h, err, after_reject),
            Method::Long => Vern9::next_h(h, err, after_reject),
        }
    }
}

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Stiction model.
    pub stiction: Stiction,
    /// Error tolerances (state units: m, rad, m/s, rad/s, J).
    pub tol: Tolerances,
    /// Largest step, s.
    pub max_step: f64,
}

impl Default for Settings {
    /// Exact stiction, rtol 1e-9, atol 1e-12, no step limit.
    fn default() -> Self {
        Settings {
            stiction: Stiction::Exact,
            tol: Tolerances {
                rtol: 1e-9,
                atol: 1e-12,
            },
            max_step: f64::INFINITY,
        }
    }
}

/// One evaluation of the right-hand side.
#[derive(Debug, Clone)]
pub struct Eval {
    /// The affine data at (X, Ẋ).
    pub af: Affine,
    /// The coupled solve.
    pub fw: Forward,
    /// Applied drive forces, N.
    pub tau: Vector3<f64>,
    /// Switching functions (exact stiction; +1 where none).
    pub g: [f64; 9],
    /// dy/dt.
    pub dy: Y,
    /// Drive, load and friction power, W.
    pub power: [f64; 3],
}

/// One trial step: the step, the switching functions and the normals at its end.
type Trial = (
    crate::integrate::Step<STATE>,
    [f64; 9],
    Option<NormalVector>,
);

/// Everything a trial step depends on besides the drive: (t, y, h, the pair taking it, drive
/// segment, joint states, stuck-friction weights, warm normals, parasitic guess).
type TrialKey = (
    f64,
    Y,
    f64,
    Method,
    usize,
    [JointState; 9],
    Option<LoadVector>,
    Option<NormalVector>,
    [f64; 3],
);

/// A change of a joint's stick/slip state.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchEvent {
    /// Time, s.
    pub t: f64,
    /// Joint index (R1..R3, P1..P3, S1..S3).
    pub joint: usize,
    /// `stick`, `slip` (from rest or after breakaway) or `reverse` (sliding on the other way).
    pub kind: &'static str,
}

/// Why the run stopped early (exit 4).
#[derive(Debug, Clone, PartialEq)]
pub struct SimError {
    /// Time, s.
    pub t: f64,
    /// The cause (naming the leg or joint and the measure).
    pub cause: String,
    /// True for friction jamming (no consistent stick/slip mode).
    pub jamming: bool,
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "forward dynamics stopped at t = {:.9} s: {}",
            self.t, self.cause
        )
    }
}

impl From<SimError> for crate::Error {
    /// An infeasible run (exit 4).
    fn from(e: SimError) -> Self {
        crate::Error::Infeasible(e.to_string())
    }
}

fn joint_list(js: &[usize]) -> String {
    js.iter()
        .map(|&j| crate::dynamics::newton_euler::joint_name(j))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The integrator's state and statistics (module doc).
pub struct Simulator {
    robot: Robot,
    task: TaskCoordinates,
    settings: Settings,
    rk: Vern9,
    t: f64,
    y: Y,
    states: [JointState; 9],
    /// Weights of the stuck friction distribution chosen at the last decision (None: the
    /// plain minimum norm), kept while the mode lasts.
    weights: Option<LoadVector>,
    guess: [f64; 3],
    warm: Option<NormalVector>,
    seg: usize,
    /// The evaluation at the current (t, y). The records are boxed and reused: a step moves
    /// pointers, never a ≈ 10 KB record, and allocates nothing.
    current: Box<Eval>,
    /// The record the next evaluation is written into (swapped in on success).
    scratch: Option<Box<Eval>>,
    /// The last trial's evaluation at its step's end, for [`Simulator::refresh`], and the
    /// (t, y) it is at (None: no such evaluation).
    last: Option<Box<Eval>>,
    last_at: Option<(f64, Y)>,
    /// The last successful trial with its inputs: event location asks for the step it ended on
    /// again (to read the switching functions at the located end, then to take it), and gets
    /// it without re-stepping. Always the most recent trial (cleared when one fails), so
    /// `last` is still its end-of-step evaluation.
    last_trial: Option<(TrialKey, Trial)>,
    /// The pair taking the step ([`Method`]).
    method: Method,
    /// Dormand–Prince 5(4)'s own step proposal (s): from the first-step estimate at order 5,
    /// then from its last landing. A landing this short is taken by it too (where the targets
    /// keep the Verner proposal from growing to 1/[`SHORT_SPAN`] of their spacing).
    h_short: f64,
    /// DOP853's own step proposal (s): from the first-step estimate at order 8, then from its
    /// last landing. A landing this short, beyond Dormand–Prince 5(4)'s reach, is taken by it.
    h_mid: f64,
    h: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (error too large or a failed evaluation).
    pub rejected: usize,
    /// Stick/slip events so far.
    pub events: Vec<SwitchEvent>,
}

impl Simulator {
    /// `(robot, task, settings, t₀, X₀, Ẋ₀, drive, guess of the parasitic coordinates) =>
    /// simulator` with the joint modes decided at the start (zero-speed joints stick if they
    /// can) and the work W = 0.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        robot: &Robot,
        task: TaskCoordinates,
        settings: Settings,
        t0: f64,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        drive: &Drive,
        guess: [f64; 3],
    ) -> Result<Self, SimError> {
        let mut y = Y::zeros();
        y.fixed_rows_mut::<3>(0).copy_from(pos);
        y.fixed_rows_mut::<3>(3).copy_from(vel);
        let seg = drive.segment_of(t0);
        let current = Box::new(placeholder_eval(robot, task, pos, vel, guess)?);
        let mut sim = Simulator {
            robot: robot.clone(),
            task,
            settings,
            rk: Vern9::new(settings.tol),
            t: t0,
            y,
            states: [JointState::Free; 9],
            weights: None,
            guess,
            warm: None,
            seg,
            scratch: Some(current.clone()),
            last: Some(current.clone()),
            current,
            last_at: None,
            last_trial: None,
            method: Method::Long,
            h_short: 0.0,
            h_mid: 0.0,
            h: 0.0,
            steps: 0,
            rejected: 0,
            events: Vec::new(),
        };
        if sim.settings.stiction == Stiction::Exact {
            let (states, zero) = initial_states(&robot.friction, &sim.current.af.v);
            sim.states = states;
            let tau = sim.tau_at(drive, t0)?;
            sim.redecide(tau, &zero, false, false)?;
        }
        let tau = sim.tau_at(drive, t0)?;
        sim.set_current(tau)?;
        let h0 = crate::integrate::dopri5::initial_step(
            &sim.rk.tol,
            &sim.y,
            &sim.current.dy,
            settings.max_step,
        );
        [sim.h, sim.h_mid, sim.h_short] = sim.refined_initial_h(drive, h0);
        Ok(sim)
    }

    /// Current time, s.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current (X, Ẋ, W).
    pub fn y(&self) -> &Y {
        &self.y
    }

    /// The evaluation at the current state (Ẍ, normals, friction, switching functions).
    pub fn current(&self) -> &Eval {
        &self.current
    }

    /// The joints' stick/slip states.
    pub fn states(&self) -> &[JointState; 9] {
        &self.states
    }

    /// Stuck flags, R1..R3, P1..P3, S1..S3.
    pub fn stuck(&self) -> [bool; 9] {
        self.states.map(|s| s.is_stuck())
    }

    /// Right-hand-side evaluations so far.
    pub fn evaluations(&self) -> usize {
        self.rk.evaluations
    }

    /// The robot simulated.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// `(drive, h₀ from the first derivatives) => the first step of Verner 9(8), DOP853 and
    /// Dormand–Prince 5(4)` by Hairer's estimate with one evaluation at (t + h₀, y + h₀ ẏ)
    /// ([`crate::integrate::dopri5::refined_initial_step`] at orders 9, 8 and 5), s; h₀ when that
    /// evaluation fails. The evaluation is counted in [`Simulator::evaluations`].
    fn refined_initial_h(&mut self, drive: &Drive, h0: f64) -> [f64; 3] {
        let t1 = self.t + h0;
        let y1 = self.y + self.current.dy * h0;
        let Ok(tau) = self.tau_at(drive, t1) else {
            return [h0; 3];
        };
        let mut e = Self::take_spare(&mut self.scratch, &self.current);
        let (y, dy0, h_max) = (self.y, self.current.dy, self.settings.max_step);
        let tol = self.rk.tol;
        let h = match self.eval_into(&mut e, t1, &y1, tau) {
            Ok(()) => [9, 8, 5].map(|order| {
                crate::integrate::dopri5::refined_initial_step(
                    &tol, &y, &dy0, h0, &e.dy, order, h_max,
                )
            }),
            Err(_) => [h0; 3],
        };
        self.rk.evaluations += 1;
        self.scratch = Some(e);
        h
    }

    fn tau_at(&self, drive: &Drive, t: f64) -> Result<Vector3<f64>, SimError> {
        drive.tau(t, self.seg).map_err(|cause| SimError {
            t,
            cause,
            jamming: false,
        })
    }

    /// The coupled solve's inputs under the current joint states.
    fn ctx(&self) -> SolveCtx<'_> {
        let (w, n) = (self.weights.as_ref(), self.warm.as_ref());
        SolveCtx::new(&self.robot, &self.settings, &self.states, w, n)
    }

    /// `(t, y, τ) => evaluation written into out` under the current joint states
    /// ([`evaluate_into`] with the simulator's robot, settings, states, weights and guesses).
    fn eval_into(&self, out: &mut Eval, t: f64, y: &Y, tau: Vector3<f64>) -> Result<(), SimError> {
        evaluate_into(
            out,
            &self.robot,
            self.task,
            &self.settings,
            &self.states,
            self.weights.as_ref(),
            self.guess,
            self.warm.as_ref(),
            t,
            y,
            tau,
        )
    }

    /// The spare record (allocated only if a previous error lost it).
    fn take_spare(slot: &mut Option<Box<Eval>>, like: &Eval) -> Box<Eval> {
        slot.take().unwrap_or_else(|| Box::new(like.clone()))
    }

    /// `τ => the evaluation at the current (t, y) as the current one` (a failed evaluation
    /// leaves the current one as it was).
    fn set_current(&mut self, tau: Vector3<f64>) -> Result<(), SimError> {
        let mut e = Self::take_spare(&mut self.scratch, &self.current);
        let r = self.eval_into(&mut e, self.t, &self.y, tau);
        if r.is_ok() {
            std::mem::swap(&mut self.current, &mut e);
        }
        self.scratch = Some(e);
        r
    }

    /// Decide the modes of the `undecided` joints at the current state under τ, record the
    /// changes as events, project newly stuck joints' speeds to zero. `at_current`: the current
    /// evaluation is at this (t, y) (its affine data are used, not built again: they depend
    /// on (X, Ẋ) alone, docs/model.md §11.1). `=> true` when the projection changed Ẋ.
    fn redecide(
        &mut self,
        tau: Vector3<f64>,
        undecided: &[bool; 9],
        record: bool,
        at_current: bool,
    ) -> Result<bool, SimError> {
        let built;
        let af: &Affine = if at_current {
            &self.current.af
        } else {
            built = Affine::new(
                &self.robot,
                self.task,
                &self.y.fixed_rows::<3>(0).into_owned(),
                &self.y.fixed_rows::<3>(3).into_owned(),
                self.guess,
            )
            .map_err(|e| SimError {
                t: self.t,
                cause: e.to_string(),
                jamming: false,
            })?;
            &built
        };
        let law = FrictionLaw::new(&self.robot.friction, &af.kin);
        let viscous = load_vector(&law.viscous);
        // Sliding joints at zero speed together with the event's are decided with it (e.g. a
        // revolute and a ball joint whose speeds the platform's rotation ties).
        let slow = self.slow_sliding(&af.v);
        let undecided: [bool; 9] = std::array::from_fn(|j| undecided[j] || slow[j]);
        let (new, _, weights) = decide(
            af,
            &tau,
            &self.robot.friction,
            &self.states,
            &undecided,
            &viscous,
            self.warm.as_ref(),
        )
        .map_err(|e| {
            let at = (0..9).filter(|&j| undecided[j]).collect::<Vec<_>>();
            SimError {
                t: self.t,
                cause: if at.is_empty() {
                    e.to_string()
                } else {
                    format!("{e} (at zero speed or past the cone: {})", joint_list(&at))
                },
                jamming: true,
            }
        })?;
        for j in 0..9 {
            let (a, b) = (self.states[j], new[j]);
            let kind = match (a.is_stuck(), b) {
                (false, JointState::Stick | JointState::StickPassive) => Some("stick"),
                (true, JointState::Slip { .. }) => Some("slip"),
                (false, JointState::Slip { dir: d1 }) => match a {
                    JointState::Slip { dir: d0 } if d0.dot(&d1) < 0.0 => Some("reverse"),
                    _ => None,
                },
                _ => None,
            };
            if let (Some(kind), true) = (kind, record) {
                self.events.push(SwitchEvent {
                    t: self.t,
                    joint: j,
                    kind,
                });
            }
        }
        self.states = new;
        self.weights = weights;
        let before = self.y;
        project_stuck(&mut self.y, &self.states, af);
        Ok(self.y != before)
    }

    /// `joint velocities => the sliding joints slower than` [`GROUP_SPEED`] (m/s at the
    /// sliding surface).
    fn slow_sliding(&self, v: &LoadVector) -> [bool; 9] {
        let p = &self.robot.friction;
        std::array::from_fn(|j| {
            let r = match j / 3 {
                0 => p.revolute_radius,
                1 => 1.0,
                _ => p.spherical_radius,
            };
            matches!(self.states[j], JointState::Slip { .. })
                && r * crate::friction::stiction::part(v, j).norm() <= GROUP_SPEED
        })
    }

    /// One trial step of length h from the current point: `h => (step, switching functions at
    /// its end, normals at its end)`, the last trial's result when nothing it depends on has
    /// changed ([`TrialKey`]); the evaluation at the step's end (the last stage, at
    /// (t + h, y_new): first-same-as-last) is left in `self.last` (its (t, y) in
    /// `self.last_at`). Each stage is written into a reused record; a stage at t + h swaps
    /// places with `last` (pointers, no copy).
    fn trial(&mut self, drive: &Drive, h: f64) -> Result<Trial, SimError> {
        let key: TrialKey = (
            self.t,
            self.y,
            h,
            self.method,
            self.seg,
            self.states,
            self.weights,
            self.warm,
            self.guess,
        );
        if let Some((k, tr)) = &self.last_trial {
            if k.0.to_bits() == key.0.to_bits() && k.2.to_bits() == key.2.to_bits() && *k == key {
                return Ok(*tr);
            }
        }
        self.last_trial = None;
        let tr = self.step_from_current(drive, h)?;
        self.last_trial = Some((key, tr));
        Ok(tr)
    }

    /// [`Simulator::trial`] without the reuse: one integrator step of length h from the
    /// current point, its evaluations written into the reused records.
    fn step_from_current(&mut self, drive: &Drive, h: f64) -> Result<Trial, SimError> {
        self.last_at = None;
        let mut work = Self::take_spare(&mut self.scratch, &self.current);
        let mut end = Self::take_spare(&mut self.last, &self.current);
        let mut end_at = None;
        let mut last_g = [1.0; 9];
        let mut last_n = None;
        let (t0, y0, k1) = (self.t, self.y, self.current.dy);
        let t_end = t0 + h;
        let mut rk = self.rk;
        let this = &*self;
        let mut f = |t: f64, y: &Y| -> Result<Y, SimError> {
            let tau = this.tau_at(drive, t)?;
            this.eval_into(&mut work, t, y, tau)?;
            last_g = work.g;
            last_n = Some(work.fw.normals);
            let dy = work.dy;
            // Only the stages at t + h are kept (the last one is the step's end).
            if t.to_bits() == t_end.to_bits() {
                std::mem::swap(&mut work, &mut end);
                end_at = Some((t, *y));
            }
            Ok(dy)
        };
        let r = match this.method {
            Method::Short => {
                let mut rk5 = Dopri5 {
                    tol: rk.tol,
                    evaluations: rk.evaluations,
                };
                let r = rk5.step(&mut f, t0, &y0, &k1, h);
                rk.evaluations = rk5.evaluations;
                r
            }
            Method::Mid => {
                let mut rk8 = Dop853 {
                    tol: rk.tol,
                    evaluations: rk.evaluations,
                };
                let r = rk8.step(&mut f, t0, &y0, &k1, h);
                rk.evaluations = rk8.evaluations;
                r
            }
            Method::Long => rk.step(&mut f, t0, &y0, &k1, h),
        };
        self.rk = rk;
        self.scratch = Some(work);
        self.last = Some(end);
        self.last_at = end_at;
        let s = r?;
        Ok((s, last_g, last_n))
    }

    /// `τ => the evaluation at the current (t, y) as the current one`: the last trial's
    /// end-of-step evaluation when it was at exactly this (t, y, τ) (the integrator's
    /// first-same-as-last stage, under the joint states still in force), else a new one.
    fn refresh(&mut self, tau: Vector3<f64>) -> Result<(), SimError> {
        let at = self.last_at.take();
        match (at, self.last.as_mut()) {
            (Some((t, y)), Some(e))
                if t.to_bits() == self.t.to_bits() && y == self.y && e.tau == tau =>
            {
                std::mem::swap(&mut self.current, e);
                Ok(())
            }
            _ => self.set_current(tau),
        }
    }

    /// Integrate to `t_end` (s) under `drive`, stepping exactly to every break of the drive and
    /// handling stick/slip events on the way. Errors stop at the last good state.
    pub fn advance_to(&mut self, t_end: f64, drive: &Drive) -> Result<(), SimError> {
        // The drive may be another one than the last call's: no trial carries over.
        self.last_trial = None;
        let mut after_reject = false;
        // A landing that a cheaper pair failed is taken by the next dearer one (Verner 9(8)'s
        // proposal, much longer than the span, stands): the cheapest pair allowed.
        let mut cheapest = Method::Short;
        while self.t < t_end {
            let next_break = drive
                .breaks()
                .get(self.seg)
                .copied()
                .filter(|&b| b > self.t && b < t_end);
            let stop = next_break.unwrap_or(t_end);
            let span = stop - self.t;
            let mut h = self.h.min(self.settings.max_step);
            let reach = (h * LAND_STRETCH).min(self.settings.max_step);
            let landing = reach >= span * (1.0 - 1e-12);
            self.method = if !landing {
                Method::Long
            } else if cheapest == Method::Short && (span <= SHORT_SPAN * h || span <= self.h_short)
            {
                Method::Short
            } else if cheapest <= Method::Mid && (span <= MID_SPAN * h || span <= self.h_mid) {
                Method::Mid
            } else {
                Method::Long
            };
            if landing {
                h = span;
            }
            let h_min = MIN_STEP * self.t.abs().max(1.0);
            let (step, g1, n1) = match self.trial(drive, h) {
                Ok(x) => x,
                Err(e) => {
                    self.rejected += 1;
                    if h < h_min {
                        return Err(e);
                    }
                    self.h = h * 0.25;
                    after_reject = true;
                    continue;
                }
            };
            if !(step.err <= 1.0) {
                self.rejected += 1;
                match self.method {
                    Method::Short => self.h_short = Dopri5::next_h(h, step.err, true),
                    Method::Mid => self.h_mid = Dop853::next_h(h, step.err, true),
                    Method::Long => {}
                }
                if self.method != Method::Long {
                    cheapest = self.method.dearer();
                    continue;
                }
                self.h = self.next_h(h, step.err, true);
                after_reject = true;
                if self.h < h_min {
                    return Err(SimError {
                        t: self.t,
                        cause: format!(
                            "step size {:.3e} s below the minimum (error estimate {:.3e})",
                            self.h, step.err
                        ),
                        jamming: false,
                    });
                }
                continue;
            }
            let g0 = self.current.g;
            let crossing: Vec<usize> = (0..9).filter(|&j| g0[j] > 0.0 && g1[j] <= 0.0).collect();
            let h_next = self.next_h(h, step.err, after_reject);
            match self.method {
                Method::Short => self.h_short = h_next,
                Method::Mid => self.h_mid = h_next,
                Method::Long => {}
            }
            if self.method != Method::Short
                && landing
                && step.err <= SHORT_TRY_ERR
                && h <= SHORT_TRY_SPAN * self.h
            {
                // A landing (by DOP853 or Verner 9(8)) that the targets, not the accuracy,
                // limited: Dormand–Prince 5(4) is tried on the next one as short (rows every
                // 1 ms after a rejected Dormand–Prince landing at a break would otherwise stay
                // DOP853's: 12 evaluations per row instead of 6).
                self.h_short = self.h_short.max(h);
            }
            after_reject = false;
            cheapest = Method::Short;
            // An event within BREAK_SNAP before a break of the drive is decided at the break,
            // under the drive's next piece (a reversal that the drive's own break causes).
            let at_break = landing
                && next_break.is_some()
                && crossing.iter().all(|&j| g1[j] <= 0.0)
                && self.snap_to_break(drive, h, &crossing, &g0)?;
            if !crossing.is_empty() && !at_break && self.settings.stiction == Stiction::Exact {
                // Locate the earliest crossing by re-stepping.
                let tol = EVENT_TOL * self.t.abs().max(1.0);
                let mut h_star = h;
                let mut g_hi = g1;
                for &j in &crossing {
                    if !(g_hi[j] <= 0.0) {
                        continue; // crosses later than an earlier joint's event
                    }
                    let hj = event::locate(
                        |hh| self.trial(drive, hh).map(|(_, g, _)| g[j]),
                        h_star,
                        g0[j],
                        g_hi[j],
                        tol,
                    )?;
                    if hj < h_star {
                        h_star = hj;
                        g_hi = self.trial(drive, h_star)?.1;
                    }
                }
                // An event just before a break of the drive is decided at the break, under the
                // drive's next piece.
                let snap = BREAK_SNAP * self.t.abs().max(1.0);
                let upcoming = drive.breaks().get(self.seg).copied();
                let snapped = match upcoming {
                    Some(b) if b > self.t && b - (self.t + h_star) <= snap && b <= t_end => {
                        h_star = b - self.t;
                        true
                    }
                    _ => false,
                };
                let (s, g_star, n_star) = self.trial(drive, h_star)?;
                self.t = if snapped {
                    upcoming.unwrap_or(self.t + h_star)
                } else {
                    self.t + h_star
                };
                self.y = s.y;
                self.steps += 1;
                self.warm = n_star.or(self.warm);
                if snapped {
                    self.seg += 1;
                }
                let undecided: [bool; 9] =
                    std::array::from_fn(|j| g_star[j] <= 0.0 || crossing.contains(&j) && snapped);
                let tau = self.tau_at(drive, self.t)?;
                self.redecide(tau, &undecided, true, false)?;
                self.set_current(tau)?;
                self.h = h_next.max(h_star);
                continue;
            }
            self.t = if landing { stop } else { self.t + h };
            self.y = step.y;
            self.steps += 1;
            self.warm = n1.or(self.warm);
            self.h = if landing { self.h.max(h_next) } else { h_next };
            // Refresh the current evaluation (also the parasitic guess for the next step): the
            // step's last stage when it was at this point.
            let tau = self.tau_at(drive, self.t)?;
            self.refresh(tau)?;
            self.guess = self.current.af.parasitic;
            self.follow_ball_directions();
            if landing && next_break.is_some() {
                // A break of the drive: the next segment's one-sided values; stuck joints whose
                // cone the new τ exceeds are decided again.
                self.seg += 1;
                let tau = self.tau_at(drive, self.t)?;
                self.resolve_current(tau)?;
                if self.settings.stiction == Stiction::Exact {
                    // Stuck joints past their cone, the crossings snapped to the break, and
                    // sliding joints at zero speed there (a reversal the break causes: decided
                    // at the break instead of located a round-off later by re-stepping).
                    let slow = self.slow_sliding(&self.current.af.v);
                    let undecided: [bool; 9] = std::array::from_fn(|j| {
                        self.current.g[j] < 0.0 || (at_break && crossing.contains(&j)) || slow[j]
                    });
                    if undecided.iter().any(|&u| u) {
                        self.after_redecide(tau, &undecided)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// `(h, error norm, rejected just before) => next step length` by the rule of the pair
    /// that took the step ([`Method`]).
    fn next_h(&self, h: f64, err: f64, after_reject: bool) -> f64 {
        self.method.next_h(h, err, after_reject)
    }

    /// Sliding ball joints: the reference direction follows ω̂_rel (oriented along the previous
    /// one), so that the switching function v·d measures a reversal, not a slow rotation.
    fn follow_ball_directions(&mut self) {
        for j in 6..9 {
            if let JointState::Slip { dir } = self.states[j] {
                let w = crate::friction::stiction::part(&self.current.af.v, j);
                let nw = w.norm();
                let rs = self.robot.friction.spherical_radius;
                if rs * nw > crate::friction::stiction::BALL_DIRECTION_SPEED && w.dot(&dir) > 0.0 {
                    let d = w / nw;
                    self.states[j] = JointState::Slip { dir: d };
                    self.current.g[j] = nw;
                }
            }
        }
    }

    /// True when every crossing of the step of length `h` (which lands on a break) lies within
    /// [`BREAK_SNAP`] of its end: the switching functions at t + h − snap from the step's end
    /// ([`Simulator::sliding_g_before_end`]) when every crossing joint slides, else from the
    /// step of length h − snap re-taken.
    fn snap_to_break(
        &mut self,
        drive: &Drive,
        h: f64,
        crossing: &[usize],
        g0: &[f64; 9],
    ) -> Result<bool, SimError> {
        let snap = BREAK_SNAP * self.t.abs().max(1.0);
        if h <= snap {
            return Ok(true);
        }
        let g = match self.sliding_g_before_end(h, crossing, snap) {
            Some(g) => g,
            None => self.trial(drive, h - snap)?.1,
        };
        Ok(crossing.iter().all(|&j| g0[j] > 0.0 && g[j] > 0.0))
    }

    /// `(step length h (s), crossing joints, snap (s)) =>` the switching functions at
    /// t + h − snap of the crossing joints (the others as at t + h) by a first-order Taylor step
    /// back from the step's end evaluation (docs/model.md §11.1, exact stiction):
    /// g(t + h − snap) = g(t + h) − snap·ġ(t + h) with g = v·d and ġ = a·d, a = W Ẍ + w_b the
    /// joint accelerations (rad/s² or m/s²; d is fixed over a step). The remainder ½ snap² g̈
    /// (≈ 5e-15 s²·g̈) is far below the re-taken step's own error (rtol·|v|), at no
    /// evaluation instead of a step's fifteen. `None` when a crossing joint is stuck (its
    /// switching function, the cone margin, has no such derivative) or the end evaluation of
    /// this step is not at hand.
    fn sliding_g_before_end(&self, h: f64, crossing: &[usize], snap: f64) -> Option<[f64; 9]> {
        let (t, _) = self.last_at?;
        if t.to_bits() != (self.t + h).to_bits() {
            return None;
        }
        let e = self.last.as_ref()?;
        let acc = e.af.joint_accelerations(&e.fw.acc);
        let mut g = e.g;
        for &j in crossing {
            let JointState::Slip { dir } = self.states[j] else {
                return None;
            };
            g[j] -= snap * crate::friction::stiction::part(&acc, j).dot(&dir);
        }
        Some(g)
    }

    /// Replace the drive's value from now on (a zero-order hold switching to a new τ): the
    /// current evaluation is refreshed and stuck joints whose cone the new τ exceeds are
    /// decided again. The refresh is the coupled solve alone on the current affine data
    /// (which do not depend on τ: docs/model.md §11), not a new affine build; a failed solve
    /// leaves the current evaluation as it was.
    pub fn hold(&mut self, drive: &Drive) -> Result<(), SimError> {
        self.seg = drive.segment_of(self.t);
        let tau = self.tau_at(drive, self.t)?;
        self.last_at = None;
        self.last_trial = None;
        self.resolve_current(tau)?;
        if self.settings.stiction == Stiction::Exact {
            let undecided: [bool; 9] = std::array::from_fn(|j| self.current.g[j] < 0.0);
            if undecided.iter().any(|&u| u) {
                self.after_redecide(tau, &undecided)?;
            }
        }
        Ok(())
    }

    /// `τ =>` the current evaluation with τ applied at the same (t, y): the coupled solve alone
    /// on the current affine data (which do not depend on τ or the joint modes: docs/model.md
    /// §11.1), not a new affine build. A failed solve leaves the current evaluation as it was.
    fn resolve_current(&mut self, tau: Vector3<f64>) -> Result<(), SimError> {
        let mut spare = Self::take_spare(&mut self.scratch, &self.current);
        let solved = self
            .ctx()
            .solve_at(&mut spare.fw, &self.current.af, self.t, &self.y, &tau);
        if let Ok((g, dy, power)) = solved {
            let cur = &mut *self.current;
            std::mem::swap(&mut cur.fw, &mut spare.fw);
            (cur.tau, cur.g, cur.dy, cur.power) = (tau, g, dy, power);
        }
        self.scratch = Some(spare);
        solved.map(|_| ())
    }

    /// The `undecided` joints decided at the current (t, y) under τ on the current affine data
    /// ([`Simulator::redecide`]), then the current evaluation under the new modes: the solve
    /// alone when no stuck joint's speed was projected (Ẋ unchanged), else a new evaluation.
    fn after_redecide(&mut self, tau: Vector3<f64>, undecided: &[bool; 9]) -> Result<(), SimError> {
        if self.redecide(tau, undecided, true, true)? {
            self.set_current(tau)
        } else {
            self.resolve_current(tau)
        }
    }
}

/// `(y, joint states, affine data at y) =>` Ẋ ← Ẋ − W_S⁺ W_S Ẋ for the stuck joints' rows W_S
/// of W (their sliding speeds become exactly zero; the smallest change of Ẋ).
fn project_stuck(y: &mut Y, states: &[JointState; 9], af: &Affine) {
    let stuck = states.map(|s| s.is_stuck());
    if !stuck.iter().any(|&s| s) {
        return;
    }
    let mut mask = [false; NF];
    for j in 0..9 {
        if stuck[j] {
            let (o, len) = crate::dynamics::forward_affine::components(j);
            mask[o..o + len].iter_mut().for_each(|m| *m = true);
        }
    }
    let ws = SMatrix::<f64, NF, 3>::from_fn(|i, k| if mask[i] { af.w[(i, k)] } else { 0.0 });
    let vel = y.fixed_rows::<3>(3).into_owned();
    // Projector onto the row space of W_S: the eigenvectors of W_Sᵀ W_S with eigenvalues
    // above STUCK_RANK_TOL·max, the threshold of the stuck constraints in the solve (rows
    // that are zero by the geometry, e.g. the out-of-plane rotations of a ball joint of the
    // paper's family, come out of the affine build at round-off, ~1e-8 relative, and must
    // not count as constraints here either).
    let eig = nalgebra::SymmetricEigen::new(ws.transpose() * ws);
    let emax = eig.eigenvalues.amax();
    let mut dv = Vector3::zeros();
    for i in 0..3 {
        if eig.eigenvalues[i] > super::forward::STUCK_RANK_TOL * emax && emax > 0.0 {
            let v = eig.eigenvectors.column(i);
            dv += v * v.dot(&vel);
        }
    }
    y.fixed_rows_mut::<3>(3).copy_from(&(vel - dv));
}

/// A frictionless evaluation at the start (before the modes are known), for the joint
/// velocities.
fn placeholder_eval(
    robot: &Robot,
    task: TaskCoordinates,
    pos: &Vector3<f64>,
    vel: &Vector3<f64>,
    guess: [f64; 3],
) -> Result<Eval, SimError> {
    let mut y = Y::zeros();
    y.fixed_rows_mut::<3>(0).copy_from(pos);
    y.fixed_rows_mut::<3>(3).copy_from(vel);
    let settings = Settings {
        stiction: Stiction::Regularized {
            transition_velocity: 1.0,
        },
        ..Settings::default()
    };
    let mut r = robot.clone();
    r.friction = r.friction.scaled(0.0);
    evaluate(
        &r,
        task,
        &settings,
        &[JointState::Free; 9],
        guess,
        None,
        0.0,
        &y,
        Vector3::zeros(),
    )
}

/// `(robot, task, settings, joint states, parasitic guess, warm normals, t, y, τ) => evaluation`
/// (module doc): affine build, modes, coupled solve, switching functions and powers; the stuck
/// friction by the plain minimum norm. A new record per call; the integrator writes in place
/// ([`evaluate_into`]).
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    robot: &Robot,
    task: TaskCoordinates,
    settings: &Settings,
    states: &[JointState; 9],
    guess: [f64; 3],
    warm: Option<&NormalVector>,
    t: f64,
    y: &Y,
    tau: Vector3<f64>,
) -> Result<Eval, SimError> {
    let (pos, vel) = pos_vel(y);
    let af = Affine::new(robot, task, &pos, &vel, guess).map_err(|e| sample_error(t, e))?;
    let mut e = Eval {
        af,
        fw: Forward::zeroed(),
        tau,
        g: [1.0; 9],
        dy: Y::zeros(),
        power: [0.0; 3],
    };
    SolveCtx::new(robot, settings, states, None, warm).solve_eval(&mut e, t, y, tau)?;
    Ok(e)
}

/// `(record, robot, task, settings, joint states, weights of the stuck friction distribution
/// (None: the plain minimum norm), parasitic guess, warm normals, t, y, τ) => evaluation
/// written into the record` (module doc; the affine build in place, [`Affine::update`], and the
/// solve in place: no record is zeroed or copied). On an error the record holds partial data.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub fn evaluate_into(
    out: &mut Eval,
    robot: &Robot,
    task: TaskCoordinates,
    settings: &Settings,
    states: &[JointState; 9],
    weights: Option<&LoadVector>,
    guess: [f64; 3],
    warm: Option<&NormalVector>,
    t: f64,
    y: &Y,
    tau: Vector3<f64>,
) -> Result<(), SimError> {
    let (pos, vel) = pos_vel(y);
    out.af
        .update(robot, task, &pos, &vel, guess)
        .map_err(|e| sample_error(t, e))?;
    SolveCtx::new(robot, settings, states, weights, warm).solve_eval(out, t, y, tau)
}

/// `y => (X, Ẋ)`.
fn pos_vel(y: &Y) -> (Vector3<f64>, Vector3<f64>) {
    (
        y.fixed_rows::<3>(0).into_owned(),
        y.fixed_rows::<3>(3).into_owned(),
    )
}

/// An affine build's error at t as the run's.
fn sample_error(t: f64, e: crate::dynamics::solve::SampleError) -> SimError {
    SimError {
        t,
        cause: e.to_string(),
        jamming: false,
    }
}

/// What the coupled solve of one evaluation needs besides the affine data: the robot, the
/// settings (stiction model), the joint states, the weights of the stuck friction distribution
/// and the warm-start normals.
struct SolveCtx<'a> {
    robot: &'a Robot,
    settings: &'a Settings,
    states: &'a [JointState; 9],
    weights: Option<&'a LoadVector>,
    warm: Option<&'a NormalVector>,
}

impl<'a> SolveCtx<'a> {
    /// `(robot, settings, joint states, weights, warm normals) => context`.
    fn new(
        robot: &'a Robot,
        settings: &'a Settings,
        states: &'a [JointState; 9],
        weights: Option<&'a LoadVector>,
        warm: Option<&'a NormalVector>,
    ) -> Self {
        SolveCtx {
            robot,
            settings,
            states,
            weights,
            warm,
        }
    }

    /// `(record with the affine data at y, t, y, τ) => the record's solve, τ, switching
    /// functions, dy/dt and powers` ([`SolveCtx::solve_at`]).
    fn solve_eval(&self, e: &mut Eval, t: f64, y: &Y, tau: Vector3<f64>) -> Result<(), SimError> {
        let (g, dy, power) = self.solve_at(&mut e.fw, &e.af, t, y, &tau)?;
        (e.tau, e.g, e.dy, e.power) = (tau, g, dy, power);
        Ok(())
    }

    /// `(affine data at (X, Ẋ) of y, t, y, τ) => the coupled solve written into fw, and
    /// (switching functions, dy/dt, powers)` (module doc): the modes from the joint velocities,
    /// [`solve_weighted_into`], the switching functions of exact stiction,
    /// dy = (Ẋ, Ẍ, P_drive + P_load + P_friction).
    fn solve_at(
        &self,
        fw: &mut Forward,
        af: &Affine,
        t: f64,
        y: &Y,
        tau: &Vector3<f64>,
    ) -> Result<([f64; 9], Y, [f64; 3]), SimError> {
        let (robot, settings, states) = (self.robot, self.settings, self.states);
        let law = FrictionLaw::new(&robot.friction, &af.kin);
        let viscous: LoadVector = load_vector(&law.viscous);
        let modes = match settings.stiction {
            Stiction::Exact => solver_modes(&robot.friction, states, &af.v),
            Stiction::Regularized {
                transition_velocity,
            } => stiction_regularized::modes(&robot.friction, transition_velocity, &af.v),
        };
        solve_weighted_into(fw, af, tau, &modes, &viscous, self.warm, self.weights).map_err(
            |e| SimError {
                t,
                cause: e.to_string(),
                jamming: matches!(e, ForwardError::Friction(_)),
            },
        )?;
        let g = match settings.stiction {
            Stiction::Exact => switching(&robot.friction, states, &af.v, fw),
            Stiction::Regularized { .. } => [1.0; 9],
        };
        let kin = &af.kin;
        let qd = Vector3::from_fn(|n, _| kin.legs[n].qd);
        let p = &kin.platform;
        let v_o2 = p.vel - p.omega.cross(&(p.pos - kin.o2));
        let p_drive = tau.dot(&qd);
        let p_load = robot.load.force.dot(&v_o2) + robot.load.moment.dot(&p.omega);
        let p_fric = fw.loads.dot(&af.v);
        let mut dy = Y::zeros();
        dy.fixed_rows_mut::<3>(0).copy_from(&y.fixed_rows::<3>(3));
        dy.fixed_rows_mut::<3>(3).copy_from(&fw.acc);
        dy[6] = p_drive + p_load + p_fric;
        if !dy.iter().all(|v| v.is_finite()) {
            return Err(SimError {
                t,
                cause: "non-finite acceleration".into(),
                jamming: false,
            });
        }
        Ok((g, dy, [p_drive, p_load, p_fric]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::vern9;
    use crate::model::presets::preset;

    /// The regular preset from its trajectory's state at t = 0.1 s (every joint sliding) under
    /// the constant τ the real-time solver gives there: `=> (simulator, drive)`.
    fn sliding_sim() -> (Simulator, Drive) {
        let robot = preset("zhang2018-regular").unwrap();
        let task = robot.task_coordinates();
        let st = crate::trajectory::state_at(&robot, 0.1).unwrap();
        let sol = crate::realtime::Solver::new(&robot);
        let mut out = crate::realtime::Output::default();
        sol.solve(&st, &mut out).unwrap();
        let drive = Drive::Constant(out.tau);
        let settings = Settings::default();
        let sim = Simulator::new(
            &robot, task, settings, 0.0, &st.pos, &st.vel, &drive, [0.0; 3],
        )
        .unwrap();
        (sim, drive)
    }

    /// A repeated trial returns what a new one computes, bit for bit, and a trial after any
    /// change of its inputs (the state after a step, the segment) is computed anew.
    #[test]
    fn a_repeated_trial_equals_a_new_one() {
        let (mut sim, drive) = sliding_sim();
        let a = sim.trial(&drive, 1e-3).unwrap();
        let n = sim.evaluations();
        let b = sim.trial(&drive, 1e-3).unwrap();
        assert_eq!(sim.evaluations(), n, "reused");
        sim.last_trial = None;
        let c = sim.trial(&drive, 1e-3).unwrap();
        assert_eq!(sim.evaluations(), n + vern9::EVALUATIONS);
        assert_eq!((a.0, a.1, a.2), (b.0, b.1, b.2));
        assert_eq!((a.0, a.1, a.2), (c.0, c.1, c.2));
        // After a step the same h is a new trial from the new state.
        sim.advance_to(2e-3, &drive).unwrap();
        sim.method = Method::Long;
        let m = sim.evaluations();
        let d = sim.trial(&drive, 1e-3).unwrap();
        assert_eq!(sim.evaluations(), m + vern9::EVALUATIONS);
        sim.last_trial = None;
        let e = sim.trial(&drive, 1e-3).unwrap();
        assert_eq!((d.0, d.1, d.2), (e.0, e.1, e.2));
        assert_ne!(d.0.y, a.0.y);
    }

    /// A target at most [`LAND_STRETCH`] proposed steps away is reached by one stretched step,
    /// one further away by two; both end on the target exactly and agree with a run of short
    /// steps to the tolerance.
    #[test]
    fn a_near_target_is_reached_by_one_stretched_step() {
        let (sim, _) = sliding_sim();
        let h = sim.h;
        for (f, steps) in [(1.03, 1), (1.2, 2)] {
            let (mut sim, drive) = sliding_sim();
            sim.advance_to(f * h, &drive).unwrap();
            assert_eq!((sim.steps, sim.rejected), (steps, 0), "target {f}·h");
            assert_eq!(sim.t(), f * h);
            let (mut fine, drive) = sliding_sim();
            fine.settings.max_step = 0.25 * h;
            fine.advance_to(f * h, &drive).unwrap();
            let d = (sim.y().fixed_rows::<6>(0) - fine.y().fixed_rows::<6>(0)).amax();
            assert!(d <= 1e-10, "target {f}·h: {d:e}");
        }
    }

    /// A landing beyond Dormand–Prince 5(4)'s reach and within [`MID_SPAN`] of the Verner
    /// proposal is one DOP853 step (12 evaluations, not 16): it ends on the target exactly and
    /// agrees with a run of short steps to the tolerance.
    #[test]
    fn a_mid_landing_is_one_dop853_step() {
        let (mut sim, drive) = sliding_sim();
        sim.advance_to(0.05, &drive).unwrap();
        let (t0, h, n, steps) = (sim.t(), sim.h, sim.evaluations(), sim.steps);
        sim.h_short = 0.0;
        let target = t0 + 0.4 * h;
        sim.advance_to(target, &drive).unwrap();
        assert_eq!(sim.method, Method::Mid);
        assert_eq!((sim.steps - steps, sim.rejected), (1, 0));
        assert_eq!(sim.evaluations() - n, 12);
        assert_eq!(sim.t(), target);
        let (mut fine, drive) = sliding_sim();
        fine.settings.max_step = 0.1 * h;
        fine.advance_to(target, &drive).unwrap();
        let d = (sim.y().fixed_rows::<6>(0) - fine.y().fixed_rows::<6>(0)).amax();
        assert!(d <= 1e-10, "{d:e}");
    }

    /// The regular preset under the inverse drive along its trajectory over 0.5 s (the bench
    /// run's inputs: its breaks at the reference's reversals) from the trajectory's start:
    /// `=> (simulator, drive)`.
    fn inverse_sim() -> (Simulator, Drive) {
        let robot = preset("zhang2018-regular").unwrap();
        let task = robot.task_coordinates();
        let r = robot.clone();
        let reference = move |t: f64| crate::trajectory::state_at(&r, t).unwrap();
        let drive = Drive::Inverse(Box::new(
            super::super::forward_drive::InverseDrive::new(
                &robot,
                task,
                Box::new(reference),
                0.5,
                robot.parasitic_guess(),
            )
            .unwrap(),
        ));
        let st = crate::trajectory::state_at(&robot, 0.0).unwrap();
        let guess = robot.parasitic_guess();
        let settings = Settings::default();
        let sim =
            Simulator::new(&robot, task, settings, 0.0, &st.pos, &st.vel, &drive, guess).unwrap();
        (sim, drive)
    }

    /// A landing that DOP853's error estimate rejects (here: at 0.9 of an error-limited Verner
    /// proposal, inside a segment of the drive, where DOP853's estimate is ≈ 20–160 at the
    /// proposal) is retaken by Verner 9(8) with the same length: one rejection, 12 + 16
    /// evaluations, and the state of the Verner step taken directly.
    #[test]
    fn a_rejected_mid_landing_is_retaken_by_verner() {
        let (mut sim, drive) = inverse_sim();
        sim.advance_to(0.25, &drive).unwrap();
        let mut direct = Simulator {
            robot: sim.robot.clone(),
            current: sim.current.clone(),
            scratch: sim.scratch.clone(),
            last: sim.last.clone(),
            last_trial: None,
            events: Vec::new(),
            ..sim
        };
        let (t0, h, n, steps) = (sim.t(), sim.h, sim.evaluations(), sim.steps);
        let rejected = sim.rejected;
        let target = t0 + 0.9 * h;
        // Inside the drive's segment (no break, no event on the way).
        assert_eq!(drive.segment_of(t0), drive.segment_of(target));
        sim.h_short = 0.0;
        sim.h_mid = f64::INFINITY;
        sim.advance_to(target, &drive).unwrap();
        assert_eq!((sim.steps - steps, sim.rejected - rejected), (1, 1));
        assert_eq!(sim.evaluations() - n, 12 + vern9::EVALUATIONS);
        assert_eq!(sim.method, Method::Long);
        direct.h_short = 0.0;
        direct.h_mid = 0.0;
        direct.advance_to(target, &drive).unwrap();
        assert_eq!(direct.method, Method::Long);
        assert_eq!(direct.steps - steps, 1);
        let d = (sim.y() - direct.y()).amax();
        assert!(d <= 1e-15 * sim.y().amax(), "{d:e}");
    }

    /// The switching functions just before a step's end by the Taylor step back
    /// (`sliding_g_before_end`, what `snap_to_break` decides with) equal those of the step
    /// re-taken to its length minus the snap, to a small part of their change over the snap.
    #[test]
    fn taylor_switching_before_the_end_equals_the_retaken_step() {
        let (mut sim, drive) = sliding_sim();
        let sliding: Vec<usize> = (0..9)
            .filter(|&j| matches!(sim.states[j], JointState::Slip { .. }))
            .collect();
        assert_eq!(sliding.len(), 9);
        for (h, snap) in [(1e-3, 1e-7), (2e-3, 1e-7), (1e-4, 1e-6)] {
            sim.last_trial = None;
            let (_, g_end, _) = sim.trial(&drive, h).unwrap();
            let taylor = sim.sliding_g_before_end(h, &sliding, snap).unwrap();
            let (_, g_back, _) = sim.trial(&drive, h - snap).unwrap();
            for &j in &sliding {
                let change = (g_end[j] - g_back[j]).abs();
                let d = (taylor[j] - g_back[j]).abs();
                assert!(
                    d <= 1e-3 * change + 1e-15,
                    "h {h}, snap {snap}, joint {j}: Taylor {} vs re-taken {} (change {change:e})",
                    taylor[j],
                    g_back[j]
                );
            }
            // Not at hand after another trial.
            assert!(sim.sliding_g_before_end(h, &sliding, snap).is_none());
        }
        // A stuck crossing joint: the trial decides.
        sim.last_trial = None;
        sim.trial(&drive, 1e-3).unwrap();
        sim.states[3] = JointState::Stick;
        assert!(sim.sliding_g_before_end(1e-3, &[3], 1e-7).is_none());
    }

    /// The solve-only refresh at the same (t, y) (`resolve_current`: a drive break, a hold, the
    /// modes decided again) equals a new evaluation there (`set_current`: affine build and
    /// solve) to round-off of the parasitic solve, for a new τ and for new joint modes; the
    /// solve-only path leaves the affine data as they were.
    #[test]
    fn solve_only_refresh_equals_a_new_evaluation() {
        let (mut sim, drive) = sliding_sim();
        sim.advance_to(3e-3, &drive).unwrap();
        let tau = sim.current.tau * 1.01 + Vector3::new(0.5, -0.3, 0.2);
        let close = |a: &Eval, b: &Eval| {
            let d = (a.dy - b.dy).amax() / b.dy.amax();
            assert!(d <= 1e-12, "dy {d:e}");
            assert!((a.fw.normals - b.fw.normals).amax() <= 1e-12 * b.fw.normals.amax());
            assert_eq!(a.tau, b.tau);
            for j in 0..9 {
                assert!(
                    (a.g[j] - b.g[j]).abs() <= 1e-12 * b.g[j].abs().max(1e-9),
                    "g{j}"
                );
            }
        };
        let af = sim.current.af.clone();
        sim.resolve_current(tau).unwrap();
        assert_eq!(sim.current.af.v, af.v);
        let solve_only = sim.current.clone();
        sim.set_current(tau).unwrap();
        close(&solve_only, &sim.current);
        // New modes on the same affine data: a prismatic joint stuck.
        sim.states[3] = JointState::Stick;
        sim.resolve_current(tau).unwrap();
        let solve_only = sim.current.clone();
        sim.set_current(tau).unwrap();
        close(&solve_only, &sim.current);
    }
}
