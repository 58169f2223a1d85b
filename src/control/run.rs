//! One closed-loop run (docs/model.md §12): the controller at rate f_c on a [`Plant`], from the
//! reference state at t = 0, rows at t_k = k/f_c for k = 0…round(duration·f_c).
//!
//! Per period k: the plant's state X_k (m, rad) ⇒ true q_k, q̇_k (inverse kinematics) ⇒ encoder
//! reading and velocity estimate ([`super::measure`]) ⇒ command τ_k ([`super::law`]) ⇒ the plant
//! holds τ_k over [t_k, t_{k+1}] (zero-order hold). Row k records the state at t_k, the
//! reference, the measurement, e_k = q_ref,k − q_k (the true q: the tracking error, not the
//! noisy reading), the command and the plant's friction and stuck flags at t_k (under τ_{k−1},
//! the left limit; at k = 0 under τ_0).
//!
//! A run stops early, keeping its rows, when the plant fails (stroke, singularity, jamming) or
//! the loop diverges: |e_n| > [`DIVERGE_REL`]·L_c, or a non-finite value (the cause names the
//! time and leg). The controller's cost per period (reference kinematics + feedforward + PD) is
//! timed with `Instant` around [`Controller::command`].

use super::gains::Gains;
use super::law::Controller;
use super::measure::Encoder;
use super::metrics::{metrics, Metrics};
use super::model_eval::ModelEval;
use super::plant::{Plant, PlantSample};
use super::row::PlatformState;
pub use super::row::Row;
use crate::kinematics::{inverse_kinematics, Kinematics, Pose, State};
use crate::model::{Feedforward, Robot};
use crate::{Error, Result};
use nalgebra::Vector3;
use std::time::Instant;

/// A run diverges when a leg's tracking error exceeds this times L_c.
pub const DIVERGE_REL: f64 = 0.1;

/// What a run needs besides the law and the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Controller rate f_c, Hz.
    pub rate: f64,
    /// Duration, s (rows up to round(duration·f_c)/f_c).
    pub duration: f64,
    /// The PD gains.
    pub gains: Gains,
    /// Encoder noise σ, m.
    pub noise: f64,
    /// Seed of the encoder noise.
    pub seed: u64,
}

/// A finished (or stopped) run of one law.
#[derive(Debug, Clone)]
pub struct LawRun {
    /// The law.
    pub law: Feedforward,
    /// The rows written (all of them, or up to the failure).
    pub rows: Vec<Row>,
    /// The metrics over the rows.
    pub metrics: Metrics,
    /// Mean controller cost per period (reference kinematics + feedforward + PD), ns.
    pub period_ns_mean: f64,
    /// Largest controller cost of one period, ns.
    pub period_ns_max: f64,
    /// Wall time of the whole run (plant included), s.
    pub wall_s: f64,
    /// Why the run stopped early (exit 4), if it did.
    pub failure: Option<String>,
}

/// `(X ref, X) => (|ΔO2|, rotation angle of R_refᵀR)` by the inverse kinematics of both poses.
pub fn platform_errors(robot: &Robot, reference: &Vector3<f64>, pos: &Vector3<f64>) -> (f64, f64) {
    let a = inverse_kinematics(robot, &State::at_rest(Pose::from_vector(reference)));
    let b = inverse_kinematics(robot, &State::at_rest(Pose::from_vector(pos)));
    kin_errors(&a, &b)
}

/// `(kinematics at the reference, at the plant) => (|ΔO2| in m, rotation angle of R_refᵀR in
/// rad)`; the angle as atan2(|axial vector|, (tr − 1)/2), accurate for small and large angles.
fn kin_errors(a: &Kinematics, b: &Kinematics) -> (f64, f64) {
    let r = a.platform.rot.transpose() * b.platform.rot;
    let s = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        )
        .norm();
    let c = 0.5 * (r.trace() - 1.0);
    ((b.o2 - a.o2).norm(), s.atan2(c))
}

/// `kinematics => the platform's full state` (fixed frame).
fn platform_state(k: &Kinematics) -> PlatformState {
    let (pose, v, omega, a, alpha) = k.platform_state();
    PlatformState {
        pose,
        v,
        omega,
        a,
        alpha,
    }
}

/// `(model robot with a harmonic trajectory, settings, law, plant) => run` (module doc). Errors
/// only for what prevents any row (no harmonic trajectory); everything later stops the run
/// with its rows and [`LawRun::failure`].
pub fn run_law<P: Plant + ?Sized>(
    model: &Robot,
    settings: &Settings,
    law: Feedforward,
    plant: &mut P,
) -> Result<LawRun> {
    let wall = Instant::now();
    let reference = |t: f64| {
        crate::trajectory::state_at(model, t).ok_or_else(|| {
            Error::Infeasible("rps3 control needs a harmonic [trajectory] as its reference".into())
        })
    };
    let rate = settings.rate;
    let periods = (settings.duration * rate).round() as usize;
    let lc = model.geometry.characteristic_length();
    let mut ctl = Controller::new(model, law, &settings.gains);
    let mut enc = Encoder::new(settings.noise, settings.seed, rate);
    // The plant's and the reference's kinematics in the model (separate parasitic continuations).
    let mut plant_kin = ModelEval::new(model, false);
    let mut ref_kin = ModelEval::new(model, false);
    let mut rows: Vec<Row> = Vec::with_capacity(periods + 1);
    let (mut ns_sum, mut ns_max) = (0.0f64, 0.0f64);
    let ref0 = reference(0.0)?;
    ctl.reset(&ref0.pos);
    let mut failure = None;
    let mut sample = PlantSample {
        t: 0.0,
        pos: ref0.pos,
        vel: ref0.vel,
        ..PlantSample::default()
    };
    for k in 0..=periods {
        let t = k as f64 / rate;
        let rf = reference(t)?;
        let plant_state = State {
            pos: sample.pos,
            vel: sample.vel,
            acc: sample.acc,
        };
        let (q, qd) = match plant_kin.legs(&plant_state) {
            Ok(v) => v,
            Err(e) => {
                failure = Some(format!("plant state at t = {t:.6} s: {e}"));
                break;
            }
        };
        let (q_meas, qd_est) = if k == 0 {
            let (_, qd_ref0) = ctl.reference_legs(&rf)?;
            enc.first(&q, &qd_ref0)
        } else {
            enc.next(&q)
        };
        let clock = Instant::now();
        let cmd = ctl.command(t, &rf, &q_meas, &qd_est);
        let ns = clock.elapsed().as_nanos() as f64;
        let cmd = match cmd {
            Ok(c) => c,
            Err(e) => {
                failure = Some(e.to_string());
                break;
            }
        };
        ns_sum += ns;
        ns_max = ns_max.max(ns);
        if k == 0 {
            match plant.start(0.0, &ref0.pos, &ref0.vel, &cmd.tau) {
                Ok(s) => sample = s,
                Err(e) => {
                    failure = Some(e.to_string());
                    break;
                }
            }
        }
        let e = cmd.q_ref - q;
        let kins = plant_kin
            .kinematics(&State {
                pos: sample.pos,
                vel: sample.vel,
                acc: sample.acc,
            })
            .and_then(|k| ref_kin.kinematics(&rf).map(|r| (k, r)));
        let (kin, kin_ref) = match kins {
            Ok(v) => v,
            Err(e) => {
                failure = Some(format!("kinematics at t = {t:.6} s: {e}"));
                break;
            }
        };
        let (pe, oe) = kin_errors(&kin_ref, &kin);
        rows.push(Row {
            t,
            pos: sample.pos,
            vel: sample.vel,
            acc: sample.acc,
            platform: platform_state(&kin),
            q,
            qd,
            q_ref: cmd.q_ref,
            qd_ref: cmd.qd_ref,
            q_meas,
            qd_est,
            e,
            tau_ff: cmd.tau_ff,
            tau: cmd.tau,
            loads: sample.loads,
            stuck: sample.stuck,
            position_error: pe,
            orientation_error: oe,
        });
        if let Some(n) = (0..3).find(|&n| !(e[n].abs() <= DIVERGE_REL * lc)) {
            failure = Some(format!(
                "diverging run at t = {t:.6} s: leg {} tracking error {:.4e} m exceeds {DIVERGE_REL}·L_c = {:.4e} m (law {})",
                n + 1,
                e[n],
                DIVERGE_REL * lc,
                law.as_str()
            ));
            break;
        }
        if k == periods {
            break;
        }
        match plant.step(&cmd.tau, (k + 1) as f64 / rate) {
            Ok(s) => sample = s,
            Err(e) => {
                failure = Some(e.to_string());
                break;
            }
        }
    }
    let count = rows.len().max(1) as f64;
    Ok(LawRun {
        law,
        metrics: metrics(&rows),
        rows,
        period_ns_mean: ns_sum / count,
        period_ns_max: ns_max,
        wall_s: wall.elapsed().as_secs_f64(),
        failure,
    })
}
