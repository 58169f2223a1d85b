//! Running a trajectory: `(robot, trajectory) => per-sample records + summary`.
//!
//! Per sample: the dense reference solve ([`crate::dynamics::solve`]), the Lagrange cross-check
//! of the drive forces with the same friction loads (paper eq. 28 by virtual power, docs/model.md §7),
//! and the energy audit Σ τ_n q̇_n + P_load + P_friction − d(T + V)/dt with dT/dt from the body
//! kinematics (docs/model.md §7). Samples are independent and run in parallel (rayon).

use crate::dynamics::energy::{kinetic_energy_rate, potential_energy_rate};
use crate::dynamics::lagrange;
use crate::dynamics::lagrange_general::drive_forces_general;
use crate::dynamics::newton_euler::joint_name;
use crate::dynamics::solve::{solve_sample, solve_sample_general, SampleError, SampleSolution};
use crate::friction::coupled::Failure;
use crate::kinematics::{FullState, ReachError, State, TaskCoordinates};
use crate::model::Robot;
use crate::realtime::{Options, Output, Solver};
use crate::trajectory;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Status of one sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Solved, with friction.
    Ok,
    /// Ideal forces solved; the coupled friction problem failed.
    Friction(Failure),
    /// No forces at all (type I, stroke, or singular reaction system).
    Infeasible(SampleError),
}

impl Status {
    /// Short tag for the CSV `status` column: `ok`, `no_fixed_point`, `not_found`,
    /// `leg_length`, `stroke`, `singular`.
    pub fn tag(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Friction(Failure::NoFixedPoint { .. }) => "no_fixed_point",
            Status::Friction(Failure::NotFound { .. }) => "not_found",
            Status::Infeasible(SampleError::Reach(ReachError::LegLength { .. })) => "leg_length",
            Status::Infeasible(SampleError::Reach(ReachError::Stroke { .. })) => "stroke",
            Status::Infeasible(SampleError::Singular(_)) => "singular",
            Status::Infeasible(SampleError::Parametrisation(_)) => "parametrisation",
        }
    }
}

/// Energy audit of one sample, W (docs/model.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Audit {
    /// Σ τ_n q̇_n, drive power.
    pub drive: f64,
    /// F·v_O2 + M·ω_platform, load power.
    pub load: f64,
    /// Friction power (≤ 0), all nine joints.
    pub friction: f64,
    /// Viscous part of the friction power.
    pub viscous: f64,
    /// d(T + V)/dt from the body kinematics.
    pub energy_rate: f64,
    /// drive + load + friction − energy_rate.
    pub residual: f64,
    /// |residual| / the largest |term|.
    pub relative: f64,
}

impl Audit {
    fn new(drive: f64, load: f64, friction: f64, viscous: f64, energy_rate: f64) -> Self {
        let residual = drive + load + friction - energy_rate;
        let scale = [drive, load, friction, energy_rate]
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        Audit {
            drive,
            load,
            friction,
            viscous,
            energy_rate,
            residual,
            relative: if scale > 0.0 {
                residual.abs() / scale
            } else {
                0.0
            },
        }
    }
}

/// One sample of a run.
#[derive(Debug, Clone)]
pub struct Record {
    /// Time, s.
    pub t: f64,
    /// X, Ẋ, Ẍ in the robot's task coordinates ([`Record::task`]).
    pub state: State,
    /// The task coordinates of `state` (Part I: x, z, θ).
    pub task: TaskCoordinates,
    /// General geometry (docs/model.md §10): the solved full pose p = (x, y, z, roll, pitch,
    /// yaw) with ṗ, p̈; `None` on the paper family's closed-form path and where the parasitic
    /// solve failed.
    pub full: Option<FullState>,
    /// Status.
    pub status: Status,
    /// The solution (absent for infeasible samples).
    pub solution: Option<SampleSolution>,
    /// Energy audit with friction (or ideal when friction failed); absent when infeasible.
    pub audit: Option<Audit>,
    /// max_n |τ_NE − τ_Lagrange| / max|τ_NE| with the same friction loads.
    pub ne_vs_lagrange: Option<f64>,
    /// On a cross-checked sample of a streamed run ([`stream`]): max_n |τ_rt − τ_dense| /
    /// max|τ_dense| between the real-time path and the dense reference (τ with friction).
    pub realtime_vs_dense: Option<f64>,
}

impl Record {
    /// The required columns x (m), z (m), θ = π/2 − pitch (rad) of `timeseries.csv`: the task
    /// state on the paper family, else from the full pose (`None` where it is unknown and the
    /// coordinate is not a task coordinate).
    pub fn x_z_theta(&self) -> [Option<f64>; 3] {
        use crate::kinematics::Coordinate;
        if self.task.is_paper() {
            return [0, 1, 2].map(|i| Some(self.state.pos[i]));
        }
        if let Some(f) = &self.full {
            return [f.pos[0], f.pos[2], std::f64::consts::FRAC_PI_2 - f.pos[4]].map(Some);
        }
        [Coordinate::X, Coordinate::Z, Coordinate::Theta].map(|c| {
            self.task
                .0
                .iter()
                .position(|t| *t == c)
                .map(|i| self.state.pos[i])
        })
    }

    /// Frictionless drive forces, N.
    pub fn tau_ideal(&self) -> Option<Vector3<f64>> {
        self.solution.as_ref().map(|s| s.ideal.drive())
    }
    /// Drive forces with friction, N.
    pub fn tau(&self) -> Option<Vector3<f64>> {
        self.solution
            .as_ref()
            .and_then(|s| s.friction.as_ref().ok())
            .map(|f| f.reactions.drive())
    }
    /// A one-line description of a failed sample (time, joint or leg, measure); `mu_c` is the
    /// configured Coulomb coefficient (to state μ*).
    pub fn failure_message(&self, mu_c: f64) -> Option<String> {
        let t = self.t;
        match &self.status {
            Status::Ok => None,
            Status::Friction(Failure::NoFixedPoint { s_star, joint, loop_gain }) => {
                Some(format!(
                    "t = {t:.4} s: no friction fixed point (jamming): the branch continued from μ = 0 \
                     folds at μ* = {:.4} < μ_c = {mu_c}; critical joint {}, loop gain {loop_gain:.3}",
                    s_star * mu_c,
                    joint_name(*joint)
                ))
            }
            Status::Friction(Failure::NotFound { iterations, residual, joint, loop_gain }) => Some(format!(
                "t = {t:.4} s: friction fixed point not found after {iterations} iterations \
                 (relative residual {residual:.2e}, worst joint {}, loop gain {loop_gain:.3})",
                joint_name(*joint)
            )),
            Status::Infeasible(e) => Some(format!("t = {t:.4} s: {e}")),
        }
    }
}

/// `(robot, solved sample) => energy audit` (docs/model.md §7): drive power Σ τ_n q̇_n (τ with
/// friction, or τ_ideal when the friction problem failed), load power F·v_O2 + M·ω, friction
/// power of the applied loads, against d(T + V)/dt from the body kinematics. Any geometry.
pub fn audit_sample(robot: &Robot, sol: &SampleSolution) -> Audit {
    let kin = &sol.kin;
    let (tau, loads) = match &sol.friction {
        Ok(f) => (f.reactions.drive(), f.loads),
        Err(_) => (sol.ideal.drive(), Default::default()),
    };
    let v = &sol.law.velocities;
    let drive: f64 = (0..3).map(|n| tau[n] * kin.legs[n].qd).sum();
    // v_O2 = v_COM − ω × (COM − O2).
    let p = &kin.platform;
    let v_o2 = p.vel - p.omega.cross(&(p.pos - kin.o2));
    let load = robot.load.force.dot(&v_o2) + robot.load.moment.dot(&p.omega);
    let friction = v.power(&loads);
    let viscous = match &sol.friction {
        Ok(_) => v.power(&sol.law.viscous),
        Err(_) => 0.0,
    };
    let erate = kinetic_energy_rate(robot, kin) + potential_energy_rate(robot, kin);
    Audit::new(drive, load, friction, viscous, erate)
}

/// `(robot, sample) => record`, with the robot's configured start of the parasitic solve
/// ([`run_sample_from`]).
pub fn run_sample(robot: &Robot, t: f64, state: &State) -> Record {
    run_sample_from(robot, t, state, robot.parasitic_guess())
}

/// `(robot, sample, guess of the parasitic coordinates) => record`: the paper's family by the
/// closed-form path ([`solve_sample`], Lagrange by [`lagrange::drive_forces`]); any other robot
/// by the general path ([`solve_sample_general`] from `guess`, Lagrange by
/// [`drive_forces_general`]), docs/model.md §10.
pub fn run_sample_from(robot: &Robot, t: f64, state: &State, guess: [f64; 3]) -> Record {
    let task = robot.task_coordinates();
    let paper = robot.is_paper_family();
    let solved = if paper {
        solve_sample(robot, state).map(|s| (s, None))
    } else {
        solve_sample_general(robot, task, state, guess).map(|(s, p)| (s, Some(p.full)))
    };
    match solved {
        Err(e) => Record {
            t,
            state: *state,
            task,
            full: None,
            status: Status::Infeasible(e),
            solution: None,
            audit: None,
            ne_vs_lagrange: None,
            realtime_vs_dense: None,
        },
        Ok((sol, full)) => {
            let (tau, loads, status) = match &sol.friction {
                Ok(f) => (f.reactions.drive(), f.loads, Status::Ok),
                Err(fail) => (
                    sol.ideal.drive(),
                    Default::default(),
                    Status::Friction(*fail),
                ),
            };
            let audit = audit_sample(robot, &sol);
            let lagrange = if paper {
                lagrange::drive_forces(robot, state, &loads)
            } else {
                drive_forces_general(robot, task, state, guess, &loads)
            };
            let ne_vs_lagrange = lagrange
                .ok()
                .map(|tl| (tl - tau).amax() / tau.amax().max(f64::MIN_POSITIVE));
            Record {
                t,
                state: *state,
                task,
                full,
                status,
                solution: Some(sol),
                audit: Some(audit),
                ne_vs_lagrange,
                realtime_vs_dense: None,
            }
        }
    }
}

/// `(robot) => records` over the robot's trajectory; `progress` is called once per finished
/// sample (from worker threads).
pub fn run(robot: &Robot, progress: &(dyn Fn() + Sync)) -> crate::Result<Vec<Record>> {
    let spec = robot.trajectory.as_ref().ok_or_else(|| {
        crate::Error::config(
            robot.name.clone(),
            "trajectory",
            "missing: `simulate` needs a [trajectory] table",
        )
    })?;
    let samples = trajectory::samples(spec);
    let (guess, _) = trajectory::parasitic_starts(robot, &samples, robot.parasitic_guess());
    Ok(samples
        .par_iter()
        .zip(guess.par_iter())
        .map(|(s, g)| {
            let r = run_sample_from(robot, s.t, &s.state, *g);
            progress();
            r
        })
        .collect())
}

/// What a streamed run ([`stream`]) cross-checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CheckPolicy {
    /// Run the dense reference path and the Lagrange cross-check on every sample (slow:
    /// ≈ 0.25 ms per sample); otherwise on [`CHECKED_SAMPLES`] evenly spaced samples (the first
    /// and the last included) and on every sample the real-time path refuses.
    pub every_sample: bool,
}

/// How many evenly spaced samples a streamed run cross-checks by default.
pub const CHECKED_SAMPLES: usize = 1001;

/// Samples computed (in parallel) per chunk of a streamed run: the memory bound.
pub const CHUNK: usize = 4096;

/// `(i, n, policy) => whether sample i of n is cross-checked`.
pub fn is_checked(i: usize, n: usize, policy: CheckPolicy) -> bool {
    if policy.every_sample || n <= CHECKED_SAMPLES {
        return true;
    }
    // Exactly CHECKED_SAMPLES samples: i = 0, and each i where ⌊i·(C − 1)/(n − 1)⌋ steps up.
    let k = |i: usize| (i as u128 * (CHECKED_SAMPLES as u128 - 1)) / (n as u128 - 1);
    i == 0 || k(i) != k(i - 1)
}

/// The real-time path's result as a record (`(robot, solver output, state) => record`): the
/// body kinematics from [`crate::kinematics::inverse_kinematics`], the forces, normals, loads
/// and reactions from the real-time solve, the energy audit from the body kinematics. Its
/// `loop_gain` is the real-time path's upper bound on the loop gain (the dense path reports
/// the spectral radius itself).
fn realtime_record(
    robot: &Robot,
    t: f64,
    state: &State,
    guess: [f64; 3],
    out: &Output,
) -> Option<Record> {
    use crate::dynamics::solve::FrictionSolution;
    use crate::friction::coupled::{FixedPoint, Method, NormalVector};
    use crate::realtime::Status as Rt;
    let task = robot.task_coordinates();
    let (kin, full) = if robot.is_paper_family() {
        (crate::kinematics::inverse_kinematics(robot, state), None)
    } else {
        let (k, p) =
            crate::kinematics::inverse_kinematics_general(robot, task, state, guess).ok()?;
        (k, Some(p.full))
    };
    let law = crate::friction::model::FrictionLaw::new(&robot.friction, &kin);
    let method = match out.status {
        Rt::Frictionless | Rt::OnePass => Method::OnePass,
        Rt::Newton | Rt::NewtonSpectral => Method::Newton,
        Rt::Reference(m) => m,
    };
    let sol = SampleSolution {
        kin,
        ideal: out.reactions_ideal,
        law,
        friction: Ok(FrictionSolution {
            reactions: out.reactions,
            normals: out.normals,
            loads: out.loads,
            fixed_point: FixedPoint {
                normals: NormalVector::from(out.normals.to_array()),
                iterations: out.iterations,
                loop_gain: out.loop_gain_bound,
                method,
            },
        }),
    };
    let audit = audit_sample(robot, &sol);
    Some(Record {
        t,
        state: *state,
        task,
        full,
        status: Status::Ok,
        solution: Some(sol),
        audit: Some(audit),
        ne_vs_lagrange: None,
        realtime_vs_dense: None,
    })
}

/// One sample of a streamed run: the real-time path (reactions on); the dense reference
/// ([`run_sample`], with the Lagrange cross-check) where the real-time path refuses the sample
/// (its diagnostics name the cause) or the sample is cross-checked (then the record is the
/// dense one, with `realtime_vs_dense` set). `guess` starts the parasitic solve of a general robot (both paths).
pub fn stream_sample(
    robot: &Robot,
    solver: &Solver,
    t: f64,
    state: &State,
    guess: [f64; 3],
    check: bool,
) -> Record {
    let mut out = Output::default();
    let fast = solver.solve_from(state, guess, &mut out).ok();
    if !check {
        if let Some(r) = fast.and_then(|_| realtime_record(robot, t, state, guess, &out)) {
            return r;
        }
    }
    let mut r = run_sample_from(robot, t, state, guess);
    if fast.is_some() {
        if let Some(tau) = r.tau() {
            r.realtime_vs_dense = Some((out.tau - tau).amax() / tau.amax().max(f64::MIN_POSITIVE));
        }
    }
    r
}

/// One computed sample of a streamed run: the record and its line (or why it has none).
type Computed = (Record, crate::Result<String>);

/// `(robot, policy) => records, streamed`: the robot's trajectory in chunks of [`CHUNK`]
/// samples (computed in parallel, handed to `sink` in order with their line, then dropped),
/// so memory stays bounded for any number of samples. Per sample [`stream_sample`]; its line
/// is `line_of(sample index, record)`, formatted on the worker threads too (the CLI and the
/// Python binding pass `timeseries.csv`'s checked line). While `sink` takes one chunk (on the
/// calling thread), the next chunk is computed (on the rayon pool). `progress` is called once
/// per finished sample. A `line_of` error (e.g. a non-finite number) stops the run before
/// `sink` sees that sample; a `sink` error stops the run.
pub fn stream(
    robot: &Robot,
    policy: CheckPolicy,
    progress: &(dyn Fn() + Sync),
    line_of: &(dyn Fn(usize, &Record) -> crate::Result<String> + Sync),
    sink: &mut dyn FnMut(&Record, &str) -> crate::Result<()>,
) -> crate::Result<()> {
    let spec = robot.trajectory.as_ref().ok_or_else(|| {
        crate::Error::config(
            robot.name.clone(),
            "trajectory",
            "missing: `simulate` needs a [trajectory] table",
        )
    })?;
    let samples = trajectory::samples(spec);
    let n = samples.len();
    let solver = Solver::with_options(
        robot,
        Options {
            friction: true,
            reactions: true,
        },
    );
    let compute = |c: usize, chunk: &[trajectory::Sample], guess: &[[f64; 3]]| {
        chunk
            .par_iter()
            .zip(guess.par_iter())
            .enumerate()
            .map(|(j, (s, g))| {
                let i = c * CHUNK + j;
                let r = stream_sample(robot, &solver, s.t, &s.state, *g, is_checked(i, n, policy));
                let line = line_of(i, &r);
                progress();
                (r, line)
            })
            .collect::<Vec<Computed>>()
    };
    let mut deliver = |done: Vec<Computed>| -> crate::Result<()> {
        for (r, line) in done {
            sink(&r, &line?)?;
        }
        Ok(())
    };
    let mut start = robot.parasitic_guess();
    let mut pending: Option<Vec<Computed>> = None;
    std::thread::scope(|scope| {
        for (c, chunk) in samples.chunks(CHUNK).enumerate() {
            let (guess, next) = trajectory::parasitic_starts(robot, chunk, start);
            start = next;
            let worker = scope.spawn(move || compute(c, chunk, &guess));
            let delivered = match pending.take() {
                Some(done) => deliver(done),
                None => Ok(()),
            };
            let done = worker
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p));
            delivered?;
            pending = Some(done);
        }
        match pending.take() {
            Some(done) => deliver(done),
            None => Ok(()),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;
    use crate::model::Coupling;

    #[test]
    fn regular_run_audits_and_cross_checks() {
        for coupling in [Coupling::Coupled, Coupling::OnePass] {
            let mut robot = preset("zhang2018-regular").unwrap();
            robot.friction.coupling = coupling;
            if let Some(t) = robot.trajectory.as_mut() {
                t.samples = 101;
            }
            let recs = run(&robot, &|| {}).unwrap();
            assert_eq!(recs.len(), 101);
            for r in &recs {
                assert_eq!(r.status, Status::Ok, "t = {}", r.t);
                let a = r.audit.unwrap();
                assert!(a.relative <= 1e-9, "audit {} at t = {}", a.relative, r.t);
                assert!(a.friction <= 0.0);
                let sol = r.solution.as_ref().unwrap();
                let f = sol.friction.as_ref().unwrap();
                for p in sol.law.velocities.joint_powers(&f.loads) {
                    assert!(p <= 0.0);
                }
                // Newton–Euler and Lagrange with the same friction loads.
                assert!(
                    r.ne_vs_lagrange.unwrap() <= 1e-9,
                    "NE vs Lagrange {:?}",
                    r.ne_vs_lagrange
                );
            }
        }
    }

    #[test]
    fn ideal_audit_and_agreement() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.friction = robot.friction.scaled(0.0);
        let st = crate::trajectory::samples(robot.trajectory.as_ref().unwrap());
        for s in st.iter().step_by(50) {
            let r = run_sample(&robot, s.t, &s.state);
            assert!(r.audit.unwrap().relative <= 1e-9);
            assert!(r.ne_vs_lagrange.unwrap() <= 1e-9);
        }
    }

    #[test]
    fn paper_robot_is_refused() {
        let mut robot = preset("zhang2018").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 11;
        let recs = run(&robot, &|| {}).unwrap();
        assert!(recs
            .iter()
            .all(|r| r.status.tag() == "singular" && r.tau().is_none()));
    }

    #[test]
    fn rest_has_no_coulomb_term() {
        // Ẋ = 0 with the exact sign: no joint slides, friction is zero, τ = τ_ideal.
        let robot = preset("zhang2018-regular").unwrap();
        let mut st = crate::trajectory::samples(robot.trajectory.as_ref().unwrap())[7].state;
        st.vel = Vector3::zeros();
        let r = run_sample(&robot, 0.0, &st);
        let (a, b) = (r.tau_ideal().unwrap(), r.tau().unwrap());
        assert_eq!(a, b);
    }

    #[test]
    fn streamed_records_agree_with_the_dense_run() {
        // Every sample of a short regular run through stream() (fast path on the unchecked
        // samples) against the dense run: same status, τ and normals to 1e-9 relative.
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 3001;
        let dense = run(&robot, &|| {}).unwrap();
        let mut got = Vec::new();
        let line_of = |i: usize, r: &Record| Ok(format!("{i},{}", r.t));
        stream(
            &robot,
            CheckPolicy::default(),
            &|| {},
            &line_of,
            &mut |r, line| {
                // In order, each with its own line.
                assert_eq!(line, format!("{},{}", got.len(), r.t));
                got.push(r.clone());
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(got.len(), dense.len());
        let (mut checked, mut fast) = (0, 0);
        for (a, b) in got.iter().zip(&dense) {
            assert_eq!(a.t, b.t);
            assert_eq!(a.status, b.status);
            let (ta, tb) = (a.tau().unwrap(), b.tau().unwrap());
            assert!((ta - tb).amax() <= 1e-9 * tb.amax(), "t = {}", a.t);
            assert!((a.tau_ideal().unwrap() - b.tau_ideal().unwrap()).amax() <= 1e-9 * tb.amax());
            let au = a.audit.unwrap();
            assert!(au.relative <= 1e-9, "audit {} at t = {}", au.relative, a.t);
            match a.realtime_vs_dense {
                Some(d) => {
                    checked += 1;
                    assert!(d <= 1e-9, "{d}");
                    assert!(a.ne_vs_lagrange.unwrap() <= 1e-9);
                }
                None => fast += 1,
            }
        }
        assert_eq!(checked, CHECKED_SAMPLES);
        assert!(fast > 1900, "{fast}");
        // Every sample checked on request.
        let mut all = 0;
        stream(
            &robot,
            CheckPolicy { every_sample: true },
            &|| {},
            &line_of,
            &mut |r, _| {
                all += r.realtime_vs_dense.is_some() as usize;
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(all, 3001);
    }

    #[test]
    fn refused_samples_take_the_dense_path_with_its_diagnostics() {
        let robot = preset("zhang2018").unwrap();
        let mut n = 0;
        let line_of = |_: usize, _: &Record| Ok(String::new());
        stream(
            &robot,
            CheckPolicy::default(),
            &|| {},
            &line_of,
            &mut |r, _| {
                assert_eq!(r.status.tag(), "singular");
                n += 1;
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(n, 1001);
    }
}
