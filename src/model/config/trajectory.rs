//! `[trajectory]`: harmonic task coordinates or poses from a CSV file (docs/interface.md).

use super::value::{Int, Num, Text};
use super::{positive, Ctx, MAX_SAMPLES};
use crate::error::Result;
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

/// `[trajectory]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTrajectory {
    duration: Option<Num>,
    samples: Option<Int>,
    x: Option<Coord>,
    z: Option<Coord>,
    theta: Option<Coord>,
    file: Option<Text>,
}

impl RawTrajectory {
    /// `[trajectory]` => TrajectorySpec: harmonic (duration > 0, 2 ≤ samples ≤
    /// [`MAX_SAMPLES`], every coordinate given), or poses from a CSV file under the config's
    /// directory (then nothing else may be given).
    pub(super) fn build(&self, ctx: &Ctx) -> Result<TrajectorySpec> {
        if let Some(Text(path)) = &self.file {
            for (k, given) in [
                ("duration", self.duration.is_some()),
                ("samples", self.samples.is_some()),
                ("x", self.x.is_some()),
                ("z", self.z.is_some()),
                ("theta", self.theta.is_some()),
            ] {
                if given {
                    return Err(ctx.err(
                        &format!("trajectory.{k}"),
                        "not allowed with trajectory.file: the poses, times and sample count come from the file",
                    ));
                }
            }
            let (times, poses) = read_poses_csv(&ctx.base_dir.join(path))
                .map_err(|reason| ctx.err("trajectory.file", reason))?;
            return Ok(TrajectorySpec {
                duration: times[times.len() - 1] - times[0],
                samples: times.len(),
                source: TrajectorySource::Samples {
                    path: path.clone(),
                    t: times,
                    poses,
                },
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
        let coord = |c: &Option<Coord>, k: &str| c.as_ref().map(|c| c.0).ok_or_else(|| missing(k));
        Ok(TrajectorySpec {
            duration,
            samples,
            source: TrajectorySource::Harmonic {
                x: coord(&self.x, "x")?,
                z: coord(&self.z, "z")?,
                theta: coord(&self.theta, "theta")?,
            },
        })
    }
}

/// Read a poses CSV: header naming `t, x, z, theta` (any order, each once, nothing else),
/// then rows of finite numbers (s, m, m, rad) with strictly increasing t; at least 3 rows
/// (the derivative stencils need them). path => (t, X). Errors name the file, line and column.
pub fn read_poses_csv(path: &Path) -> std::result::Result<(Vec<f64>, Vec<Vector3<f64>>), String> {
    let shown = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{shown}: cannot read: {e}"))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| format!("{shown}: header: {e}"))?
        .clone();
    const COLS: [&str; 4] = ["t", "x", "z", "theta"];
    let mut idx = [usize::MAX; 4];
    for (i, h) in headers.iter().enumerate() {
        match COLS.iter().position(|c| *c == h) {
            Some(c) if idx[c] == usize::MAX => idx[c] = i,
            Some(_) => return Err(format!("{shown}: header: column `{h}` appears twice")),
            None => {
                return Err(format!(
                    "{shown}: header: unknown column `{h}` (expected t, x, z, theta)"
                ))
            }
        }
    }
    if let Some(c) = (0..4).find(|&c| idx[c] == usize::MAX) {
        return Err(format!("{shown}: header: missing column `{}`", COLS[c]));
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
                    COLS[c]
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
    Ok((times, poses))
}
