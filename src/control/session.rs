//! A whole `rps3 control` job (docs/model.md §12): gains chosen and checked once, then the
//! configured law, or every law with `compare`, each from the reference state on a fresh
//! start of the same plant.

use super::gains::{choose, Gains};
use super::plant::Plant;
use super::run::{run_law, LawRun, Settings};
use crate::model::{ControlSpec, Feedforward, Robot};
use crate::{Error, Result};

/// The runs of one job.
#[derive(Debug, Clone)]
pub struct Session {
    /// Settings shared by every run.
    pub settings: Settings,
    /// The configured feedforward.
    pub law: Feedforward,
    /// The runs: the configured law only, or every law in [`Feedforward::ALL`] order.
    pub runs: Vec<LawRun>,
    /// The plant's description.
    pub plant: String,
    /// True when `[plant]` makes the plant differ from the model.
    pub mismatch: bool,
}

impl Session {
    /// The run of the configured law.
    pub fn main(&self) -> &LawRun {
        self.run(self.law)
            .expect("the configured law is always run")
    }

    /// The run of `law`, if it was run.
    pub fn run(&self, law: Feedforward) -> Option<&LawRun> {
        self.runs.iter().find(|r| r.law == law)
    }

    /// The first failure among the runs (exit 4), naming the law.
    pub fn failure(&self) -> Option<String> {
        self.runs.iter().find_map(|r| {
            r.failure
                .as_ref()
                .map(|f| format!("{}: {f}", r.law.as_str()))
        })
    }
}

/// `(model robot, [control], file named in messages, compare, plant) => session`. Errors: no
/// harmonic trajectory or unstable gains are config errors (exit 3) at the key (`trajectory`,
/// `control.kp`, `control.kd`, `control.bandwidth`) of `file`; a reference pose without a
/// joint-space model (unreachable, singular) is infeasible (exit 4).
pub fn run_session<P: Plant + ?Sized>(
    model: &Robot,
    spec: &ControlSpec,
    file: &str,
    compare: bool,
    plant: &mut P,
) -> Result<Session> {
    let Some(tr) = model.trajectory.as_ref() else {
        return Err(Error::config(
            file,
            "trajectory",
            "rps3 control needs a [trajectory] as its reference",
        ));
    };
    if crate::trajectory::state_at(model, 0.0).is_none() {
        return Err(Error::config(
            file,
            "trajectory",
            "rps3 control needs a harmonic trajectory (its exact state at every controller period), not a file of poses",
        ));
    }
    // The harmonic trajectory was checked above: a `trajectory` error of the gains is a
    // reference pose without a joint-space model (unreachable, singular): infeasible.
    let gains: Gains = choose(model, spec).map_err(|(key, reason)| {
        if key == "trajectory" {
            Error::Infeasible(format!("the control reference: {reason}"))
        } else {
            Error::config(file, key, reason)
        }
    })?;
    let settings = Settings {
        rate: spec.rate,
        duration: tr.duration,
        gains,
        noise: spec.noise,
        seed: spec.seed,
    };
    let laws: Vec<Feedforward> = if compare {
        Feedforward::ALL.to_vec()
    } else {
        vec![spec.feedforward]
    };
    let mut runs = Vec::with_capacity(laws.len());
    for law in laws {
        runs.push(run_law(model, &settings, law, plant)?);
    }
    Ok(Session {
        settings,
        law: spec.feedforward,
        runs,
        plant: plant.describe(),
        mismatch: model
            .plant
            .as_ref()
            .is_some_and(|p| p.apply(model) != *model),
    })
}
