//! `[identify]` (docs/interface.md; docs/model.md §13): reading, validation and writing back.
//!
//! Keys (all optional): `guess` = a table of the robot's three task coordinates, each required
//! (m, rad), e.g. `guess = { x = 0.0, z = 0.515, theta = 1.1345 }`: the pose whose nearest
//! assembly mode the forward kinematics takes at the first measured sample (default: the
//! `[trajectory]` pose at t = 0). Its magnitudes are bounded with the trajectory's (bounds.rs).
//! Errors name `identify.guess.<coordinate>`.

use super::value::fmt_f64;
use super::value::Num;
use super::Ctx;
use crate::error::Result;
use crate::kinematics::TaskCoordinates;
use crate::model::identify::IdentifySpec;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// `[identify]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawIdentify {
    guess: Option<BTreeMap<String, Num>>,
}

impl RawIdentify {
    /// `[identify]` => IdentifySpec in the order of `task` (module doc: keys and checks).
    pub(super) fn build(&self, ctx: &Ctx, task: TaskCoordinates) -> Result<IdentifySpec> {
        let Some(m) = &self.guess else {
            return Ok(IdentifySpec { guess: None });
        };
        let names = task.0.map(|c| c.name());
        let mut g = [f64::NAN; 3];
        for (k, Num(v)) in m {
            let Some(i) = names.iter().position(|n| n == k) else {
                return Err(ctx.err(
                    &format!("identify.guess.{k}"),
                    format!(
                        "unknown key (expected the task coordinates {})",
                        task.names()
                    ),
                ));
            };
            g[i] = *v;
        }
        if let Some(i) = g.iter().position(|x| x.is_nan()) {
            return Err(ctx.err(
                &format!("identify.guess.{}", names[i]),
                format!(
                    "missing: the guess table needs every task coordinate ({})",
                    task.names()
                ),
            ));
        }
        Ok(IdentifySpec { guess: Some(g) })
    }
}

/// `[identify]` => config text that reads back to the same spec.
pub(super) fn write_identify(w: &mut String, s: &IdentifySpec, task: TaskCoordinates) {
    let _ = writeln!(w, "\n[identify]   # rps3 identify");
    if let Some(g) = &s.guess {
        let names = task.0.map(|c| c.name());
        let p: Vec<String> = (0..3)
            .map(|i| format!("{} = {}", names[i], fmt_f64(g[i])))
            .collect();
        let _ = writeln!(
            w,
            "guess = {{ {} }}   # m, rad: the assembly mode at the first sample is the one nearest this pose",
            p.join(", ")
        );
    }
}
