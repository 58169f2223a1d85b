//! Running a trajectory: `(robot, trajectory) => per-sample records + summary`.
//!
//! Per sample: the dense reference solve ([`crate::dynamics::solve`]), the Lagrange cross-check
//! of the drive forces with the same friction loads (paper eq. 28 by virtual power, docs/model.md §7),
//! and the energy audit Σ τ_n q̇_n + P_load + P_friction − d(T + V)/dt with dT/dt from the body
//! kinematics (docs/model.md §7). Samples are independent and run in parallel (rayon).

use crate::dynamics::energy::{kinetic_energy_rate, potential_energy_rate};
use crate::dynamics::lagrange;
use crate::dynamics::newton_euler::joint_name;
use crate::dynamics::solve::{solve_sample, SampleError, SampleSolution};
use crate::friction::coupled::Failure;
use crate::kinematics::{ReachError, State};
use crate::model::Robot;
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
    /// X, Ẋ, Ẍ.
    pub state: State,
    /// Status.
    pub status: Status,
    /// The solution (absent for infeasible samples).
    pub solution: Option<SampleSolution>,
    /// Energy audit with friction (or ideal when friction failed); absent when infeasible.
    pub audit: Option<Audit>,
    /// max_n |τ_NE − τ_Lagrange| / max|τ_NE| with the same friction loads.
    pub ne_vs_lagrange: Option<f64>,
}

impl Record {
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

/// `(robot, sample) => record`.
pub fn run_sample(robot: &Robot, t: f64, state: &State) -> Record {
    match solve_sample(robot, state) {
        Err(e) => Record {
            t,
            state: *state,
            status: Status::Infeasible(e),
            solution: None,
            audit: None,
            ne_vs_lagrange: None,
        },
        Ok(sol) => {
            let (tau, loads, status) = match &sol.friction {
                Ok(f) => (f.reactions.drive(), f.loads, Status::Ok),
                Err(fail) => (
                    sol.ideal.drive(),
                    Default::default(),
                    Status::Friction(*fail),
                ),
            };
            let audit = audit_sample(robot, &sol);
            let ne_vs_lagrange = lagrange::drive_forces(robot, state, &loads)
                .ok()
                .map(|tl| (tl - tau).amax() / tau.amax().max(f64::MIN_POSITIVE));
            Record {
                t,
                state: *state,
                status,
                solution: Some(sol),
                audit: Some(audit),
                ne_vs_lagrange,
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
    Ok(samples
        .par_iter()
        .map(|s| {
            let r = run_sample(robot, s.t, &s.state);
            progress();
            r
        })
        .collect())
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
}
