//! `[trajectory]`: harmonic task coordinates or poses from a CSV file (docs/interface.md).

use super::value::{Int, Num, Text};
use super::{positive, Ctx, MAX_SAMPLES};
use crate::error::Result;
use crate::kinematics::{Coordinate, TaskCoordinates};
use crate::model::{Harmonic, TrajectorySource, TrajectorySpec};
use nalgebra::Vector3;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use std::path::Path;

/// One harmonic coordinate's table as written; omitted keys: offset 0, amplitude 0,
/// frequency 1 Hz, phase 0.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHarmonic {
    offset: Option<Num>,
    amplitude: Option<Num>,
    frequency: Option<Num>,
    phase: Option<Num>,
}

/// A coordinate: a table { offset, amplitude, frequency, phase } or a plain number (a constant).
pub(super) struct Coord(Harmonic);

struct CoordVisitor;

const COORD_EXPECTED: &str = "a table { offset, amplitude, frequency, phase } or a number";

impl<'de> Visitor<'de> for CoordVisitor {
    type Value = Coord;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(COORD_EXPECTED)
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Coord, E> {
        if v.is_finite() {
            Ok(Coord(Harmonic::constant(v)))
        } else {
            Err(E::custom(format!("not a finite number ({v})")))
        }
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Coord, E> {
        Ok(Coord(Harmonic::constant(v as f64)))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Coord, E> {
        Ok(Coord(Harmonic::constant(v as f64)))
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> std::result::Result<Coord, A::Error> {
        let h = RawHarmonic::deserialize(de::value::MapAccessDeserializer::new(map))?;
        let g = |v: Option<Num>, d: f64| v.map_or(d, |n| n.0);
        Ok(Coord(Harmonic {
            offset: g(h.offset, 0.0),
            amplitude: g(h.amplitude, 0.0),
            frequency: g(h.frequency, 1.0),
            phase: g(h.phase, 0.0),
        }))
    }
    fn visit_str<E: de::Error>(self, _: &str) -> std::result::Result<Coord, E> {
        Err(E::custom(format!(
            "expected {COORD_EXPECTED}, found a string"
        )))
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> std::result::Result<Coord, E> {
        Err(E::custom(format!(
            "expected {COORD_EXPECTED}, found a boolean"
        )))
    }
    fn visit_seq<A: de::SeqAccess<'de>>(self, _: A) -> std::result::Result<Coord, A::Error> {
        Err(de::Error::custom(format!(
            "expected {COORD_EXPECTED}, found an array"
        )))
    }
}

impl<'de> Deserialize<'de> for Coord {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(CoordVisitor)
    }
}

/// `trajectory.guess` as written: a number per parasitic coordinate (m, rad).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGuess {
    x: Option<Num>,
    y: Option<Num>,
    z: Option<Num>,
    roll: Option<Num>,
    pitch: Option<Num>,
    yaw: Option<Num>,
    theta: Option<Num>,
}

/// `[trajectory]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTrajectory {
    duration: Option<Num>,
    samples: Option<Int>,
    x: Option<Coord>,
    y: Option<Coord>,
    z: Option<Coord>,
    roll: Option<Coord>,
    pitch: Option<Coord>,
    yaw: Option<Coord>,
    theta: Option<Coord>,
    guess: Option<RawGuess>,
    file: Option<Text>,
}

impl RawTrajectory {
    /// The coordinate tables given, with their names (canonical order, θ last).
    fn given(&self) -> Vec<(Coordinate, Harmonic)> {
        [
            (Coordinate::X, &self.x),
            (Coordinate::Y, &self.y),
            (Coordinate::Z, &self.z),
            (Coordinate::Roll, &self.roll),
            (Coordinate::Pitch, &self.pitch),
            (Coordinate::Yaw, &self.yaw),
            (Coordinate::Theta, &self.theta),
        ]
        .into_iter()
        .filter_map(|(c, h)| h.as_ref().map(|h| (c, h.0)))
        .collect()
    }

    /// `guess` => the start of the parasitic solve, in the order of
    /// [`TaskCoordinates::parasitic_indices`] (0 where not given). A task coordinate in the
    /// guess is an error (it is not solved for).
    fn guess(&self, ctx: &Ctx, task: TaskCoordinates) -> Result<[f64; 3]> {
        let mut out = [0.0; 3];
        let Some(g) = &self.guess else {
            return Ok(out);
        };
        let par = task.parasitic_indices();
        for (c, v) in [
            (Coordinate::X, g.x),
            (Coordinate::Y, g.y),
            (Coordinate::Z, g.z),
            (Coordinate::Roll, g.roll),
            (Coordinate::Pitch, g.pitch),
            (Coordinate::Yaw, g.yaw),
            (Coordinate::Theta, g.theta),
        ] {
            let Some(Num(v)) = v else { continue };
            let (k, s, o) = c.map();
            match par.iter().position(|&p| p == k) {
                Some(j) => out[j] = o + s * v,
                None => {
                    return Err(ctx.err(
                        &format!("trajectory.guess.{}", c.name()),
                        format!(
                            "`{}` is a task coordinate of this trajectory ({}); the guess takes                              only the parasitic ones ({})",
                            c.name(),
                            task.names(),
                            par.map(|k| Coordinate::ALL[k].name()).join(", ")
                        ),
                    ))
                }
            }
        }
        Ok(out)
    }

    /// `[trajectory]` => TrajectorySpec: exactly three harmonic task coordinates out of x, y,
    /// z, roll, pitch, yaw (θ = π/2 − pitch may stand for pitch) with duration > 0 and
    /// 2 ≤ samples ≤ [`MAX_SAMPLES`], or poses from a CSV file under the config's directory
    /// (its header names t and the three task coordinates; then no coordinate table, duration
    /// or samples may be given). `guess` (optional, either form): the parasitic coordinates at
    /// t = 0.
    pub(super) fn build(&self, ctx: &Ctx) -> Result<TrajectorySpec> {
        let given = self.given();
        if let Some(Text(path)) = &self.file {
            for (k, g) in [
                ("duration", self.duration.is_some()),
                ("samples", self.samples.is_some()),
            ] {
                if g {
                    return Err(ctx.err(
                        &format!("trajectory.{k}"),
                        "not allowed with trajectory.file: the poses, times and sample count come from the file",
                    ));
                }
            }
            if let Some((c, _)) = given.first() {
                return Err(ctx.err(
                    &format!("trajectory.{}", c.name()),
                    "not allowed with trajectory.file: the file's header names the task coordinates",
                ));
            }
            let (task, times, poses) = read_task_poses_csv(&ctx.base_dir.join(path))
                .map_err(|reason| ctx.err("trajectory.file", reason))?;
            let guess = self.guess(ctx, task)?;
            return Ok(TrajectorySpec {
                duration: times[times.len() - 1] - times[0],
                samples: times.len(),
                source: TrajectorySource::Samples {
                    path: path.clone(),
                    t: times,
                    poses,
                },
                task,
                guess,
            });
        }
        let missing = |k: &str| ctx.err(&format!("trajectory.{k}"), "missing key");
        let duration = positive(
            ctx,
            self.duration.ok_or_else(|| missing("duration"))?.0,
            "trajectory.duration",
        )?;
        let samples = match self.samples.ok_or_else(|| missing("samples"))?.0 {
            n if n >= 2 && (n as u64) <= MAX_SAMPLES as u64 => n as usize,
            n => {
                return Err(ctx.err(
                    "trajectory.samples",
                    format!("must be between 2 and {MAX_SAMPLES}, found {n}"),
                ))
            }
        };
        let names: Vec<&str> = given.iter().map(|(c, _)| c.name()).collect();
        let task = match given.len() {
            // Part I's message for the paper's keys: name the first one missing.
            n if n < 3 && given.iter().all(|(c, _)| TaskCoordinates::PAPER.0.contains(c)) => {
                let k = TaskCoordinates::PAPER
                    .0
                    .into_iter()
                    .find(|c| !given.iter().any(|(g, _)| g == c))
                    .map_or("x", |c| c.name());
                return Err(missing(k));
            }
            3 => TaskCoordinates::new([given[0].0, given[1].0, given[2].0])
                .map_err(|reason| ctx.err("trajectory", reason))?,
            n => {
                return Err(ctx.err(
                    "trajectory",
                    format!(
                        "exactly three task coordinates out of x, y, z, roll, pitch, yaw (or theta                          for pitch) are needed, found {n}{}",
                        if names.is_empty() {
                            String::new()
                        } else {
                            format!(": {}", names.join(", "))
                        }
                    ),
                ))
            }
        };
        let coords = task
            .0
            .map(|c| given.iter().find(|(g, _)| *g == c).map(|(_, h)| *h))
            .map(|h| h.unwrap_or(Harmonic::constant(0.0)));
        let guess = self.guess(ctx, task)?;
        Ok(TrajectorySpec {
            duration,
            samples,
            source: TrajectorySource::Harmonic { coords },
            task,
            guess,
        })
    }
}

/// Read a poses CSV in the paper's task coordinates: as [`read_task_poses_csv`] with a
/// header that must name t, x, z, theta. path => (t, X).
pub fn read_poses_csv(path: &Path) -> std::result::Result<(Vec<f64>, Vec<Vector3<f64>>), String> {
    let (task, t, p) = read_task_poses_csv(path)?;
    if !task.is_paper() {
        return Err(format!(
            "{}: header: columns t, x, z, theta expected, found t, {}",
            path.display(),
            task.names().replace(',', ", ")
        ));
    }
    Ok((t, p))
}

/// A poses file as read: its task coordinates, the times (s) and the poses in those
/// coordinates (canonical order; m, rad).
pub type TaskPoses = (TaskCoordinates, Vec<f64>, Vec<Vector3<f64>>);

/// Read a poses CSV: header naming `t` and three task coordinates out of x, y, z, roll,
/// pitch, yaw, theta (any order, each once, nothing else), then rows of finite numbers (s, m,
/// rad) with strictly increasing t; at least 3 rows (the derivative stencils need them).
/// path => (task coordinates, t, X in canonical order). Errors name the file, line (data row)
/// and column.
pub fn read_task_poses_csv(path: &Path) -> std::result::Result<TaskPoses, String> {
    let shown = path.display();
    let (mut rdr, headers) = super::csv_file::open(path)?;
    let mut t_col = None;
    let mut found: Vec<(Coordinate, usize)> = Vec::new();
    for (i, h) in headers.iter().enumerate() {
        if h == "t" {
            if t_col.replace(i).is_some() {
                return Err(format!("{shown}: header: column `t` appears twice"));
            }
            continue;
        }
        match Coordinate::from_name(h) {
            Some(c) if found.iter().any(|(g, _)| *g == c) => {
                return Err(format!("{shown}: header: column `{h}` appears twice"))
            }
            Some(c) => found.push((c, i)),
            None => {
                return Err(format!(
                    "{shown}: header: unknown column `{h}` (expected t and three of x, y, z, roll, pitch, yaw, theta)"
                ))
            }
        }
    }
    let Some(t_col) = t_col else {
        return Err(format!("{shown}: header: missing column `t`"));
    };
    if found.len() != 3 {
        // Part I's message when the paper's columns are meant: name the first one missing.
        if found.len() < 3
            && found
                .iter()
                .all(|(c, _)| TaskCoordinates::PAPER.0.contains(c))
        {
            let m = TaskCoordinates::PAPER
                .0
                .into_iter()
                .find(|c| !found.iter().any(|(g, _)| g == c))
                .map_or("x", |c| c.name());
            return Err(format!("{shown}: header: missing column `{m}`"));
        }
        return Err(format!(
            "{shown}: header: t and exactly three task coordinates expected, found {} coordinate columns",
            found.len()
        ));
    }
    let task = TaskCoordinates::new([found[0].0, found[1].0, found[2].0])
        .map_err(|e| format!("{shown}: header: {e}"))?;
    // Column indices in the order t, then the task coordinates in canonical order.
    let mut idx = [t_col; 4];
    let mut cols = ["t"; 4];
    for (k, c) in task.0.iter().enumerate() {
        idx[k + 1] = found.iter().find(|(g, _)| g == c).map_or(0, |x| x.1);
        cols[k + 1] = c.name();
    }
    let mut times = Vec::new();
    let mut poses = Vec::new();
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            format!("{shown}: line {line} (data row {}): {e}", row + 1)
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        let mut vals = [0.0; 4];
        for c in 0..4 {
            let s = rec.get(idx[c]).unwrap_or("");
            vals[c] = match s.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                _ => {
                    return Err(format!(
                    "{shown}: line {line} (data row {}), column `{}`: not a finite number: {s:?}",
                    row + 1,
                    cols[c]
                ))
                }
            };
        }
        if let Some(&prev) = times.last() {
            if vals[0] <= prev {
                return Err(format!(
                    "{shown}: line {line} (data row {}), column `t`: times must increase strictly ({:?} s after {prev:?} s)",
                    row + 1,
                    vals[0]
                ));
            }
        }
        times.push(vals[0]);
        poses.push(Vector3::new(vals[1], vals[2], vals[3]));
    }
    if times.len() < 3 {
        return Err(format!(
            "{shown}: {} data rows; at least 3 are needed to estimate velocities and accelerations",
            times.len()
        ));
    }
    Ok((task, times, poses))
}
