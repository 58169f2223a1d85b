//! One `rps3 forward` run (docs/interface.md `[forward]`, docs/model.md §11):
//! `(robot with [forward]) => output rows at t_i = i·duration/(samples − 1), stick/slip events,
//! statistics, and the failure that stopped it early (if any)`.
//!
//! Per row: the state (X, Ẋ) from the integrator, Ẍ and the friction from the evaluation at
//! that state, then the reaction solve at (X, Ẋ, Ẍ) with those friction loads ([`row_reactions`]:
//! the structured elimination, the dense 42 × 42 solve near singularities; reactions,
//! τ_NE = the applied τ to round-off), the frictionless forces that would produce the computed
//! motion (`tau_ideal`), and the energy audit: the power balance at the row (docs/model.md §7) and
//! the energy balance E = T + V − W − (T₀ + V₀) with W the integrated work of drive, load and
//! friction (a state of the integrator). Its relative drift is max|E| / max(|T + V − (T₀ + V₀)|,
//! |W|, 1 J) over the rows.

use super::energy::{kinetic_energy, potential_energy};
use super::forward::Forward;
use super::forward_affine::{friction_loads, kinematics_at};
use super::forward_drive::{Drive, InverseDrive};
use super::forward_run::{Settings, SimError, Simulator, SwitchEvent};
use super::newton_euler::{DenseSystem, Reactions};
use super::solve::{FrictionSolution, SampleSolution};
use crate::friction::coupled::FixedPoint;
use crate::friction::model::FrictionLaw;
use crate::friction::FrictionLoads;
use crate::integrate::Tolerances;
use crate::kinematics::{Kinematics, State};
use crate::model::forward::{DriveSpec, ForwardSpec, StartSpec};
use crate::model::Robot;
use crate::simulate::{audit_sample, Record, Status};
use crate::{Error, Result};
use nalgebra::Vector3;

/// One output row.
#[derive(Debug, Clone)]
pub struct Row {
    /// The row as a `simulate` record (kinematics, reactions, normals, friction, power audit).
    pub record: Record,
    /// Applied drive forces, N.
    pub tau: Vector3<f64>,
    /// Stuck flags, R1..R3, P1..P3, S1..S3.
    pub stuck: [bool; 9],
    /// T + V, J.
    pub energy: f64,
    /// Work of drive, load and friction since t = 0, J.
    pub work: f64,
    /// T + V − W − (T₀ + V₀), J.
    pub balance: f64,
    /// max_n |τ_NE − τ_applied| of the row's reaction solve, N (the record's drive forces are
    /// set to the applied ones).
    pub tau_residual: f64,
}

/// A whole run.
#[derive(Debug, Clone)]
pub struct Run {
    /// The rows computed (all of them, or up to the failure).
    pub rows: Vec<Row>,
    /// Stick/slip events.
    pub events: Vec<SwitchEvent>,
    /// Why the run stopped early, with the index of the first row not computed.
    pub failure: Option<(usize, SimError)>,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
    /// Requested rows.
    pub samples: usize,
    /// Wall time, s.
    pub wall_s: f64,
    /// Relative energy drift (module doc).
    pub energy_drift: f64,
}

/// `(robot, spec) => (drive, X₀, Ẋ₀)`. Errors: an inverse drive or a start from a trajectory
/// whose poses come from a file ([`crate::trajectory::state_at`] has no exact state there) is
/// taken from the sampled trajectory's interpolation? No: refused with a message (exit 3).
fn setup(robot: &Robot, spec: &ForwardSpec) -> Result<(Drive, Vector3<f64>, Vector3<f64>)> {
    let task = robot.task_coordinates();
    let needs_ref = matches!(spec.drive, DriveSpec::Inverse) || spec.start == StartSpec::Trajectory;
    let reference = if needs_ref {
        if crate::trajectory::state_at(robot, 0.0).is_none() {
            return Err(Error::config(
                robot.name.clone(),
                "forward.drive",
                "drive = \"inverse\" and start = \"trajectory\" need a harmonic [trajectory] \
                 (exact derivatives at any t)",
            ));
        }
        let r = robot.clone();
        Some(move |t: f64| {
            crate::trajectory::state_at(&r, t)
                .unwrap_or(State::at_rest(crate::Pose::new(0.0, 0.0, 0.0)))
        })
    } else {
        None
    };
    let (pos, vel) = match &spec.start {
        StartSpec::Trajectory => {
            let s = reference.as_ref().map(|f| f(0.0)).ok_or_else(|| {
                Error::config(robot.name.clone(), "forward.start", "needs a [trajectory]")
            })?;
            (s.pos, s.vel)
        }
        StartSpec::State { pos, vel } => (Vector3::from(*pos), Vector3::from(*vel)),
    };
    let drive = match &spec.drive {
        DriveSpec::Constant(t) => Drive::Constant(Vector3::from(*t)),
        DriveSpec::File { t, tau, .. } => Drive::Table {
            t: t.clone(),
            tau: tau.iter().map(|v| Vector3::from(*v)).collect(),
        },
        DriveSpec::Inverse => {
            let f = reference.ok_or_else(|| {
                Error::config(robot.name.clone(), "forward.drive", "needs a [trajectory]")
            })?;
            Drive::Inverse(Box::new(
                InverseDrive::new(
                    robot,
                    task,
                    Box::new(f),
                    spec.duration,
                    robot.parasitic_guess(),
                )
                .map_err(Error::Infeasible)?,
            ))
        }
    };
    Ok((drive, pos, vel))
}

/// `(robot, kinematics at (X, Ẋ, Ẍ), friction loads) => (frictionless reactions, reactions
/// with the loads)` of one row: the structured elimination
/// ([`super::forward_structured::reactions`]), else (near a singularity) [`dense_reactions`].
pub fn row_reactions(
    robot: &Robot,
    kin: &Kinematics,
    loads: &FrictionLoads,
) -> (Reactions, Reactions) {
    let structured = |fl: &FrictionLoads| super::forward_structured::reactions(robot, kin, fl);
    match (structured(&FrictionLoads::zero()), structured(loads)) {
        (Some(ideal), Some(with)) => (ideal, with),
        _ => dense_reactions(robot, kin, loads),
    }
}

/// [`row_reactions`] by the dense 42 × 42 solve ([`DenseSystem`]; the reference).
pub fn dense_reactions(
    robot: &Robot,
    kin: &Kinematics,
    loads: &FrictionLoads,
) -> (Reactions, Reactions) {
    let sys = DenseSystem::new(robot, kin);
    (
        sys.reactions(robot, kin, &FrictionLoads::zero()),
        sys.reactions(robot, kin, loads),
    )
}

/// `(robot, simulator, evaluation) => row` (module doc).
fn row(robot: &Robot, sim: &Simulator, e0: f64) -> std::result::Result<Row, SimError> {
    let task = robot.task_coordinates();
    let y = sim.y();
    let cur = sim.current();
    let fw: &Forward = &cur.fw;
    let t = sim.t();
    let state = State {
        pos: y.fixed_rows::<3>(0).into_owned(),
        vel: y.fixed_rows::<3>(3).into_owned(),
        acc: fw.acc,
    };
    let fail = |cause: String| SimError {
        t,
        cause,
        jamming: false,
    };
    let (kin, full) = if robot.is_paper_family() {
        (crate::kinematics::inverse_kinematics(robot, &state), None)
    } else {
        let (k, p) =
            crate::kinematics::inverse_kinematics_general(robot, task, &state, cur.af.parasitic)
                .map_err(|e| fail(e.to_string()))?;
        (k, Some(p.full))
    };
    let loads = friction_loads(&fw.loads);
    let (ideal, mut reactions) = row_reactions(robot, &kin, &loads);
    let tau_residual = (reactions.drive() - cur.tau).amax();
    for n in 0..3 {
        reactions.legs[n].drive = cur.tau[n];
    }
    let law = FrictionLaw::new(&robot.friction, &kin);
    let normals = crate::dynamics::newton_euler::Normals::from_array(&fw.normals.into());
    let sol = SampleSolution {
        kin,
        ideal,
        law,
        friction: Ok(FrictionSolution {
            reactions,
            normals,
            loads,
            fixed_point: FixedPoint {
                loop_gain: fw.loop_gain(),
                ..fw.fixed_point
            },
        }),
    };
    let audit = audit_sample(robot, &sol);
    let energy = kinetic_energy(robot, &sol.kin) + potential_energy(robot, &sol.kin);
    let work = y[6];
    Ok(Row {
        record: Record {
            t,
            state,
            task,
            full,
            status: Status::Ok,
            solution: Some(sol),
            audit: Some(audit),
            ne_vs_lagrange: None,
            realtime_vs_dense: None,
        },
        tau: cur.tau,
        stuck: sim.stuck(),
        energy,
        work,
        balance: energy - work - e0,
        tau_residual,
    })
}

/// `(robot) => run` over the robot's `[forward]` (module doc); `progress` is called once per
/// row. Errors (exit 3): no `[forward]`, or a drive/start that needs what the config lacks. A
/// run that stops early is returned with its failure (exit 4 for the caller).
pub fn run(robot: &Robot, progress: &dyn Fn()) -> Result<Run> {
    let spec = robot.forward.as_ref().ok_or_else(|| {
        Error::config(
            robot.name.clone(),
            "forward",
            "missing: `forward` needs a [forward] table",
        )
    })?;
    let started = std::time::Instant::now();
    let (drive, pos, vel) = setup(robot, spec)?;
    let settings = Settings {
        stiction: spec.stiction,
        tol: Tolerances {
            rtol: spec.rtol,
            atol: spec.atol,
        },
        max_step: f64::INFINITY,
    };
    let n = spec.samples;
    let mut out = Run {
        rows: Vec::with_capacity(n),
        events: Vec::new(),
        failure: None,
        steps: 0,
        rejected: 0,
        evaluations: 0,
        samples: n,
        wall_s: 0.0,
        energy_drift: 0.0,
    };
    let task = robot.task_coordinates();
    let mut sim = match Simulator::new(
        robot,
        task,
        settings,
        0.0,
        &pos,
        &vel,
        &drive,
        robot.parasitic_guess(),
    ) {
        Ok(s) => s,
        Err(e) => {
            out.failure = Some((0, e));
            out.wall_s = started.elapsed().as_secs_f64();
            return Ok(out);
        }
    };
    let e0 = {
        let (kin, _) = kinematics_at(
            robot,
            task,
            &State {
                pos,
                vel: sim.y().fixed_rows::<3>(3).into_owned(),
                acc: Vector3::zeros(),
            },
            robot.parasitic_guess(),
        )
        .map_err(|e| Error::Infeasible(format!("start state: {e}")))?;
        kinetic_energy(robot, &kin) + potential_energy(robot, &kin)
    };
    for i in 0..n {
        let t = spec.duration * i as f64 / (n - 1) as f64;
        let step = sim.advance_to(t, &drive).and_then(|_| row(robot, &sim, e0));
        match step {
            Ok(r) => out.rows.push(r),
            Err(e) => {
                out.failure = Some((i, e));
                break;
            }
        }
        progress();
    }
    out.events = sim.events.clone();
    out.steps = sim.steps;
    out.rejected = sim.rejected;
    out.evaluations = sim.evaluations();
    out.wall_s = started.elapsed().as_secs_f64();
    let scale = out
        .rows
        .iter()
        .map(|r| (r.energy - e0).abs().max(r.work.abs()))
        .fold(1.0, f64::max);
    out.energy_drift = out.rows.iter().map(|r| r.balance.abs()).fold(0.0, f64::max) / scale;
    Ok(out)
}
