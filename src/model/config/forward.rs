//! `[forward]` (docs/interface.md; docs/model.md §11): reading, validation and writing back.
//!
//! Keys (all optional): `duration` (s, > 0; default the trajectory's, required without one),
//! `samples` (output rows, integer ≥ 2, ≤ [`MAX_SAMPLES`]; default the trajectory's, else
//! 1001), `drive` (`"inverse"` (needs a harmonic or file `[trajectory]`) | `"constant"` with
//! `forces = [τ1, τ2, τ3]` (N) | `"file"` with `file = "forces.csv"`: header `t,tau_1,tau_2,tau_3`
//! (any order), at least two rows of finite numbers with strictly increasing t (s, N), relative to
//! the config's directory, `#` comments), `start` (`"trajectory"` or a table of the robot's
//! three task coordinates, each required, and `rates = { … }` with the missing rates 0),
//! `stiction` (`"exact"` | `"regularized"` with `transition_velocity` > 0, m/s), `rtol` (> 0,
//! < 1), `atol` (> 0). Every error names `forward.<key>` (file errors: the file, row and column).

use super::value::fmt_f64;
use super::value::{Int, Num, Text, Vec3};
use super::{positive, Ctx, MAX_SAMPLES};
use crate::error::Result;
use crate::kinematics::TaskCoordinates;
use crate::model::forward::{
    DriveSpec, ForwardSpec, StartSpec, Stiction, DEFAULT_ATOL, DEFAULT_RTOL, DEFAULT_SAMPLES,
};
use crate::model::TrajectorySpec;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// A `start` table entry: a coordinate's value, or the `rates` table.
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum StartEntry {
    /// A number.
    Value(Num),
    /// `rates = { … }`.
    Rates(BTreeMap<String, Num>),
}

/// `start` as written.
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum RawStart {
    /// `"trajectory"`.
    Name(Text),
    /// `{ z = …, roll = …, rates = { … } }`.
    Table(BTreeMap<String, StartEntry>),
}

/// `[forward]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawForward {
    duration: Option<Num>,
    samples: Option<Int>,
    drive: Option<Text>,
    forces: Option<Vec3>,
    file: Option<Text>,
    start: Option<RawStart>,
    stiction: Option<Text>,
    transition_velocity: Option<Num>,
    rtol: Option<Num>,
    atol: Option<Num>,
}

/// Read a forces CSV (module doc): path => (t, τ). Errors name the file, the data row and
/// the column.
pub fn read_forces_csv(path: &Path) -> std::result::Result<(Vec<f64>, Vec<[f64; 3]>), String> {
    let shown = path.display();
    let (mut rdr, headers) = super::csv_file::open(path)?;
    let names = ["t", "tau_1", "tau_2", "tau_3"];
    let mut cols = [usize::MAX; 4];
    for (i, h) in headers.iter().enumerate() {
        match names.iter().position(|n| *n == h) {
            Some(k) if cols[k] != usize::MAX => {
                return Err(format!("{shown}: header: column `{h}` appears twice"))
            }
            Some(k) => cols[k] = i,
            None => {
                return Err(format!(
                    "{shown}: header: unknown column `{h}` (expected t, tau_1, tau_2, tau_3)"
                ))
            }
        }
    }
    if let Some(k) = cols.iter().position(|&c| c == usize::MAX) {
        return Err(format!("{shown}: header: missing column `{}`", names[k]));
    }
    let (mut t, mut tau) = (Vec::new(), Vec::new());
    for (r, rec) in rdr.records().enumerate() {
        let row = r + 1;
        let rec = rec.map_err(|e| format!("{shown}: row {row}: {e}"))?;
        let mut v = [0.0; 4];
        for k in 0..4 {
            let cell = rec.get(cols[k]).unwrap_or("");
            v[k] = cell
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{shown}: row {row}, column `{}`: expected a finite number, found {cell:?}",
                        names[k]
                    )
                })?;
        }
        if let Some(&last) = t.last() {
            if !(v[0] > last) {
                return Err(format!(
                    "{shown}: row {row}, column `t`: times must increase strictly ({} after {last})",
                    v[0]
                ));
            }
        }
        t.push(v[0]);
        tau.push([v[1], v[2], v[3]]);
    }
    if t.len() < 2 {
        return Err(format!(
            "{shown}: at least two rows needed, found {}",
            t.len()
        ));
    }
    Ok((t, tau))
}

impl RawForward {
    /// `[forward]` => ForwardSpec (module doc: defaults and checks), with the robot's task
    /// coordinates (for `start`) and trajectory (defaults, `drive = "inverse"`).
    pub(super) fn build(
        &self,
        ctx: &Ctx,
        task: TaskCoordinates,
        trajectory: Option<&TrajectorySpec>,
    ) -> Result<ForwardSpec> {
        let duration = match (self.duration, trajectory) {
            (Some(Num(d)), _) => positive(ctx, d, "forward.duration")?,
            (None, Some(tr)) => tr.duration,
            (None, None) => {
                return Err(ctx.err(
                    "forward.duration",
                    "missing: required without a [trajectory]",
                ))
            }
        };
        let samples = match (self.samples, trajectory) {
            (Some(Int(n)), _) => {
                if n < 2 || n as u64 > MAX_SAMPLES as u64 {
                    return Err(ctx.err(
                        "forward.samples",
                        format!("must be an integer in [2, {MAX_SAMPLES}], found {n}"),
                    ));
                }
                n as usize
            }
            (None, Some(tr)) => tr.samples.max(2),
            (None, None) => DEFAULT_SAMPLES,
        };
        let drive_name = self.drive.as_ref().map_or("inverse", |d| d.0.as_str());
        let drive = match drive_name {
            "inverse" => {
                if trajectory.is_none() {
                    return Err(ctx.err(
                        "forward.drive",
                        "\"inverse\" needs a [trajectory] (the motion whose drive forces are fed back)",
                    ));
                }
                DriveSpec::Inverse
            }
            "constant" => {
                let Some(f) = &self.forces else {
                    return Err(ctx.err(
                        "forward.forces",
                        "missing: drive = \"constant\" needs forces = [τ1, τ2, τ3] (N)",
                    ));
                };
                DriveSpec::Constant([f.0[0].0, f.0[1].0, f.0[2].0])
            }
            "file" => {
                let Some(p) = &self.file else {
                    return Err(ctx.err(
                        "forward.file",
                        "missing: drive = \"file\" needs file = \"forces.csv\"",
                    ));
                };
                let (t, tau) = read_forces_csv(&ctx.base_dir.join(&p.0))
                    .map_err(|e| ctx.err("forward.file", e))?;
                DriveSpec::File {
                    path: p.0.clone(),
                    t,
                    tau,
                }
            }
            other => {
                return Err(ctx.err(
                    "forward.drive",
                    format!("expected \"inverse\", \"constant\" or \"file\", found {other:?}"),
                ))
            }
        };
        if self.forces.is_some() && drive_name != "constant" {
            return Err(ctx.err("forward.forces", "only with drive = \"constant\""));
        }
        if self.file.is_some() && drive_name != "file" {
            return Err(ctx.err("forward.file", "only with drive = \"file\""));
        }
        let start = match &self.start {
            None => StartSpec::Trajectory,
            Some(RawStart::Name(t)) if t.0 == "trajectory" => StartSpec::Trajectory,
            Some(RawStart::Name(t)) => {
                return Err(ctx.err(
                    "forward.start",
                    format!(
                        "expected \"trajectory\" or a table of the task coordinates {}, found {:?}",
                        task.names(),
                        t.0
                    ),
                ))
            }
            Some(RawStart::Table(m)) => build_start(ctx, task, m)?,
        };
        if start == StartSpec::Trajectory && trajectory.is_none() {
            return Err(ctx.err(
                "forward.start",
                format!(
                    "\"trajectory\" needs a [trajectory]; give a table of {} instead",
                    task.names()
                ),
            ));
        }
        let stiction = match self.stiction.as_ref().map_or("exact", |s| s.0.as_str()) {
            "exact" => {
                if self.transition_velocity.is_some() {
                    return Err(ctx.err(
                        "forward.transition_velocity",
                        "only with stiction = \"regularized\"",
                    ));
                }
                Stiction::Exact
            }
            "regularized" => {
                let Some(Num(v)) = self.transition_velocity else {
                    return Err(ctx.err(
                        "forward.transition_velocity",
                        "missing: stiction = \"regularized\" needs transition_velocity (m/s)",
                    ));
                };
                Stiction::Regularized {
                    transition_velocity: positive(ctx, v, "forward.transition_velocity")?,
                }
            }
            other => {
                return Err(ctx.err(
                    "forward.stiction",
                    format!("expected \"exact\" or \"regularized\", found {other:?}"),
                ))
            }
        };
        let rtol = match self.rtol {
            Some(Num(r)) => {
                let r = positive(ctx, r, "forward.rtol")?;
                if !(1e-14..1.0).contains(&r) {
                    return Err(ctx.err(
                        "forward.rtol",
                        format!("must be in [1e-14, 1), found {r:?}"),
                    ));
                }
                r
            }
            None => DEFAULT_RTOL,
        };
        let atol = match self.atol {
            Some(Num(a)) => positive(ctx, a, "forward.atol")?,
            None => DEFAULT_ATOL,
        };
        Ok(ForwardSpec {
            duration,
            samples,
            drive,
            start,
            stiction,
            rtol,
            atol,
        })
    }
}

/// The `start` table => the initial state in task order.
fn build_start(
    ctx: &Ctx,
    task: TaskCoordinates,
    m: &BTreeMap<String, StartEntry>,
) -> Result<StartSpec> {
    let names = task.0.map(|c| c.name());
    let mut pos = [f64::NAN; 3];
    let mut vel = [0.0; 3];
    for (k, v) in m {
        match (k.as_str(), v) {
            ("rates", StartEntry::Rates(r)) => {
                for (rk, Num(x)) in r {
                    let Some(i) = names.iter().position(|n| n == rk) else {
                        return Err(ctx.err(
                            &format!("forward.start.rates.{rk}"),
                            format!("unknown task coordinate (expected one of {})", task.names()),
                        ));
                    };
                    vel[i] = *x;
                }
            }
            (name, StartEntry::Value(Num(x))) => {
                let Some(i) = names.iter().position(|n| *n == name) else {
                    return Err(ctx.err(
                        &format!("forward.start.{name}"),
                        format!(
                            "unknown key (expected the task coordinates {} and rates)",
                            task.names()
                        ),
                    ));
                };
                pos[i] = *x;
            }
            (name, _) => {
                return Err(ctx.err(
                    &format!("forward.start.{name}"),
                    "expected a number (or, for `rates`, a table of numbers)",
                ))
            }
        }
    }
    if let Some(i) = pos.iter().position(|x| x.is_nan()) {
        return Err(ctx.err(
            &format!("forward.start.{}", names[i]),
            "missing: the start table needs every task coordinate",
        ));
    }
    Ok(StartSpec::State { pos, vel })
}

/// `[forward]` => config text that reads back to the same spec.
pub(super) fn write_forward(w: &mut String, f: &ForwardSpec, task: TaskCoordinates) {
    let _ = writeln!(w, "\n[forward]   # rps3 forward");
    let _ = writeln!(w, "duration = {}   # s", fmt_f64(f.duration));
    let _ = writeln!(w, "samples = {}   # output rows", f.samples);
    match &f.drive {
        DriveSpec::Inverse => {
            let _ = writeln!(w, "drive = \"inverse\"");
        }
        DriveSpec::Constant(t) => {
            let _ = writeln!(w, "drive = \"constant\"");
            let _ = writeln!(
                w,
                "forces = [{}, {}, {}]   # N",
                fmt_f64(t[0]),
                fmt_f64(t[1]),
                fmt_f64(t[2])
            );
        }
        DriveSpec::File { path, .. } => {
            let _ = writeln!(w, "drive = \"file\"");
            let _ = writeln!(w, "file = {path:?}");
        }
    }
    match &f.start {
        StartSpec::Trajectory => {
            let _ = writeln!(w, "start = \"trajectory\"");
        }
        StartSpec::State { pos, vel } => {
            let names = task.0.map(|c| c.name());
            let p: Vec<String> = (0..3)
                .map(|i| format!("{} = {}", names[i], fmt_f64(pos[i])))
                .collect();
            let v: Vec<String> = (0..3)
                .map(|i| format!("{} = {}", names[i], fmt_f64(vel[i])))
                .collect();
            let _ = writeln!(
                w,
                "start = {{ {}, rates = {{ {} }} }}",
                p.join(", "),
                v.join(", ")
            );
        }
    }
    let _ = writeln!(w, "stiction = \"{}\"", f.stiction.as_str());
    if let Stiction::Regularized {
        transition_velocity,
    } = f.stiction
    {
        let _ = writeln!(
            w,
            "transition_velocity = {}   # m/s",
            fmt_f64(transition_velocity)
        );
    }
    let _ = writeln!(w, "rtol = {}", fmt_f64(f.rtol));
    let _ = writeln!(w, "atol = {}", fmt_f64(f.atol));
}
