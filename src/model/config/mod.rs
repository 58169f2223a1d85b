//! TOML config files (docs/interface.md "Config file"): reading, validation, writing back.
//!
//! Data flow: `text => serde structs (one file per section) => validation pass => Robot`
//! ([`parse_config`]), `path => Robot` ([`load_config`]), `file-or-preset-name => Robot`
//! ([`load_robot`]) and `Robot => commented text` ([`to_toml`]), with
//! `parse_config(to_toml(r)) == r` for every robot.
//!
//! Reading is serde derive with `deny_unknown_fields` on every table; `serde_path_to_error`
//! gives the dotted key path of a bad value, the `toml` crate its line and column. Each section
//! has its own file: a `Raw…` struct (what the file says) and a `build` method (the one
//! validation pass, producing the model's types). To add a section `[foo]`: write `foo.rs`
//! with `RawFoo` (`#[serde(deny_unknown_fields)]`) and its `build(&self, &Ctx)`, add
//! `foo: Option<foo::RawFoo>` to [`RawConfig`], and call its `build` in [`RawConfig::build`].
//!
//! The schema is docs/interface.md's, plus (all optional): `[geometry] stroke = [q_min, q_max]`
//! (m), `revolute_axes` (unit vectors a_n, normalised on reading, default all ŷ),
//! `[friction] sign = "exact" | "tanh"`, `zero_velocity` (m/s, default 1e-12, exact sign
//! only), `transition_velocity` (m/s, required with `sign = "tanh"`), `static` (μ_s) and the
//! per-class tables `[friction.prismatic|revolute|spherical]` (`coulomb`, `static`,
//! `viscous`), inertias as three principal values or a 3×3 array (kg·m², about the COM,
//! body frame), and a trajectory that is either harmonic (`x`, `z`, `theta` tables, or a
//! plain number for a constant) or `file = "poses.csv"` (relative to the config's directory;
//! columns `t,x,z,theta` in s, m, m, rad, any order, header first, `#` comments; the duration
//! and the number of samples then come from the file).
//!
//! Every bad input is an [`Error::Config`] (exit 3) naming the file, the dotted key
//! (e.g. `geometry.zero_lengths[1]`), the reason and, where the key is in the file, its line
//! and column. Nothing here panics on any input.

mod bodies;
mod bounds;
mod control;
mod csv_file;
mod forward;
mod friction;
mod geometry;
mod identify;
mod load;
mod trajectory;
mod value;
mod write;

#[cfg(test)]
mod tests;

pub use forward::read_forces_csv;
pub use trajectory::{read_poses_csv, read_task_poses_csv};
pub use value::fmt_f64;
pub use write::to_toml;

use super::presets::preset;
use super::*;
use crate::error::{Error, Result};
use nalgebra::SymmetricEigen;
use serde::Deserialize;
use std::path::Path;
use toml::de::{DeTable, DeValue};
use value::{Text, Vec3};

/// Largest number of trajectory samples a config may ask for (guards against allocating
/// unbounded memory from a typo).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Joints closer than this times L_c (m/m) count as coincident.
pub const COINCIDENT_TOL: f64 = 1e-9;

/// A platform or base triangle whose area is below this times L_c² counts as degenerate
/// (its three joints are collinear).
pub const DEGENERATE_TOL: f64 = 1e-9;

/// Relative tolerance of the inertia checks: symmetry |I_ij − I_ji| ≤ tol·max|I|, and the
/// triangle inequality I_a + I_b ≥ I_c − tol·(I_a + I_b + I_c).
pub const INERTIA_TOL: f64 = 1e-9;

/// Standard gravity, m/s² (the default `gravity` is (0, 0, −G0)).
pub const G0: f64 = 9.80665;

/// The whole file as written: every top-level key. Unknown keys are an error.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    name: Option<Text>,
    gravity: Option<Vec3>,
    geometry: geometry::RawGeometry,
    platform: bodies::RawPlatform,
    base: bodies::RawBase,
    rod: bodies::RawRod,
    friction: Option<friction::RawFriction>,
    load: Option<load::RawLoad>,
    trajectory: Option<trajectory::RawTrajectory>,
    control: Option<control::RawControl>,
    plant: Option<control::RawPlant>,
    forward: Option<forward::RawForward>,
    identify: Option<identify::RawIdentify>,
}

impl RawConfig {
    /// The validation pass: raw sections => Robot.
    fn build(&self, ctx: &Ctx) -> Result<Robot> {
        let name = match &self.name {
            Some(t) => t.0.clone(),
            None => Path::new(ctx.file)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "unnamed".into()),
        };
        let trajectory = match &self.trajectory {
            Some(t) => Some(t.build(ctx)?),
            None => None,
        };
        let control = match &self.control {
            Some(c) => Some(c.build(ctx, trajectory.as_ref())?),
            None => None,
        };
        let plant = match &self.plant {
            Some(p) => Some(p.build(
                &ctx.sub("plant"),
                &control::ModelTables {
                    friction: self.friction.as_ref(),
                    platform: &self.platform,
                    load: self.load.as_ref(),
                },
            )?),
            None => None,
        };
        let robot = Robot {
            name,
            gravity: self
                .gravity
                .map_or(Vector3::new(0.0, 0.0, -G0), |g| g.vector()),
            geometry: self.geometry.build(ctx)?,
            platform: self.platform.build(ctx)?,
            base: self.base.build(ctx)?,
            rod: self.rod.build(ctx)?,
            friction: match &self.friction {
                Some(f) => f.build(ctx)?,
                None => Friction::none(),
            },
            load: match &self.load {
                Some(l) => l.build(),
                None => load::RawLoad::default().build(),
            },
            trajectory,
            control,
            plant,
            forward: None,
            identify: None,
        };
        let forward = match &self.forward {
            Some(f) => Some(f.build(ctx, robot.task_coordinates(), robot.trajectory.as_ref())?),
            None => None,
        };
        let identify = match &self.identify {
            Some(i) => Some(i.build(ctx, robot.task_coordinates())?),
            None => None,
        };
        let robot = Robot {
            forward,
            identify,
            ..robot
        };

        bounds::check(&robot, ctx)?;
        Ok(robot)
    }
}

/// Context of the validation pass: the file's name (for messages), its directory (for the
/// files it refers to) and its parsed document (for the line and column of a key).
pub(crate) struct Ctx<'a> {
    /// The file as named in messages.
    pub file: &'a str,
    /// Directory that relative paths in the file are resolved against.
    pub base_dir: &'a Path,
    text: &'a str,
    doc: Option<&'a DeTable<'a>>,
}

impl<'a> Ctx<'a> {
    /// The context of the sub-table `key` of the document (keys located inside it; same file,
    /// directory and text). Without such a table, keys are not located.
    pub fn sub(&self, key: &str) -> Ctx<'a> {
        let doc = self
            .doc
            .and_then(|d| match d.get(key).map(|v| v.get_ref()) {
                Some(DeValue::Table(t)) => Some(t),
                _ => None,
            });
        Ctx {
            file: self.file,
            base_dir: self.base_dir,
            text: self.text,
            doc,
        }
    }

    /// A config error at dotted `key` (e.g. `geometry.zero_lengths[1]`), with the key's line
    /// and column appended to the reason when the key is in the file.
    pub fn err(&self, key: &str, reason: impl Into<String>) -> Error {
        let mut reason = reason.into();
        if let Some(pos) = self.locate(key) {
            let (line, col) = line_col(self.text, pos);
            reason.push_str(&format!(" (line {line}, column {col})"));
        }
        Error::config(self.file, key, reason)
    }

    /// Byte offset of the value at dotted `key` in the text, if present.
    fn locate(&self, key: &str) -> Option<usize> {
        let mut segs = split_key(key)?.into_iter();
        let first = segs.next()?;
        let Seg::Key(k) = first else { return None };
        let mut cur = self.doc?.get(k.as_str())?;
        for s in segs {
            let next = match (&s, cur.get_ref()) {
                (Seg::Key(k), DeValue::Table(t)) => t.get(k.as_str()),
                (Seg::Index(i), v @ DeValue::Array(_)) => v.get(*i),
                _ => None,
            }?;
            cur = next;
        }
        Some(cur.span().start)
    }
}

/// A segment of a dotted key path.
enum Seg {
    Key(String),
    Index(usize),
}

/// `a.b[1].c` => [a, b, 1, c]; `None` if malformed (no location is then given).
fn split_key(key: &str) -> Option<Vec<Seg>> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, rest) = match part.find('[') {
            Some(i) => part.split_at(i),
            None => (part, ""),
        };
        if !name.is_empty() {
            out.push(Seg::Key(name.to_string()));
        }
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            out.push(Seg::Index(idx.strip_suffix(']')?.parse().ok()?));
        }
    }
    Some(out)
}

/// `path.key`, or `key` at the top level.
pub(crate) fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// serde_path_to_error's path as a dotted key (`a.b[1].c`; unknown segments dropped).
fn dotted(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut s = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => s.push_str(&format!("[{index}]")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(key);
            }
            Segment::Unknown => {}
        }
    }
    s
}

/// The text between the first pair of backticks after `prefix` in `msg`.
fn quoted_after<'m>(msg: &'m str, prefix: &str) -> Option<(&'m str, &'m str)> {
    let rest = msg.strip_prefix(prefix)?;
    let end = rest.find('`')?;
    Some((&rest[..end], &rest[end + 1..]))
}

/// A deserialization error => a config error with the key path, in our wording for the
/// "missing field" and "unknown field" messages of serde derive.
fn serde_error(ctx: &Ctx, e: serde_path_to_error::Error<toml::de::Error>) -> Error {
    let path = dotted(e.path());
    let inner = e.into_inner();
    let msg = inner.message().trim().to_string();
    let (key, reason) = if let Some((field, _)) = quoted_after(&msg, "missing field `") {
        (join(&path, field), "missing key".to_string())
    } else if let Some((field, rest)) = quoted_after(&msg, "unknown field `") {
        let key = if path == field || path.ends_with(&format!(".{field}")) {
            path.clone()
        } else {
            join(&path, field)
        };
        let allowed = rest
            .trim_start_matches(", ")
            .trim_start_matches("expected one of ")
            .trim_start_matches("expected ")
            .replace('`', "");
        (key, format!("unknown key (allowed here: {allowed})"))
    } else {
        (path, msg)
    };
    let err = ctx.err(&key, reason);
    match (&err, ctx.locate(&key), inner.span()) {
        // No key to point at (e.g. a missing one): use the toml crate's span.
        (Error::Config { file, key, reason }, None, Some(span)) => {
            let (line, col) = line_col(ctx.text, span.start);
            Error::config(
                file.clone(),
                key.clone(),
                format!("{reason} (line {line}, column {col})"),
            )
        }
        _ => err,
    }
}

/// Parse a config from its text. `file` names it in messages; `base_dir` resolves a relative
/// `trajectory.file`. text => Robot (docs/interface.md schema, validated as the module doc says).
pub fn parse_config(text: &str, file: &str, base_dir: &Path) -> Result<Robot> {
    let mut ctx = Ctx {
        file,
        base_dir,
        text,
        doc: None,
    };
    let doc = DeTable::parse(text).map_err(|e| {
        let (line, col) = match e.span() {
            Some(r) => line_col(text, r.start),
            None => (0, 0),
        };
        Error::config(
            file,
            format!("line {line}"),
            format!(
                "malformed TOML at line {line}, column {col}: {}",
                e.message().trim()
            ),
        )
    })?;
    ctx.doc = Some(doc.get_ref());
    let de = toml::de::Deserializer::from(doc.clone());
    let raw: RawConfig = serde_path_to_error::deserialize(de).map_err(|e| serde_error(&ctx, e))?;
    raw.build(&ctx)
}

/// 1-based line and column of byte offset `pos` in `text`.
fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = text.get(..pos).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Inertia tensor validity (symmetric, positive definite, triangle inequality); the reason if not.
pub fn check_inertia(m: &Matrix3<f64>) -> std::result::Result<(), String> {
    let scale = m.amax();
    if !(scale.is_finite() && scale > 0.0) {
        return Err(format!(
            "not a usable inertia tensor: largest entry {scale:e} kg·m² (must be finite and > 0)"
        ));
    }
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if (m[(i, j)] - m[(j, i)]).abs() > INERTIA_TOL * scale {
            return Err(format!(
                "not symmetric: [{i}][{j}] = {:?} but [{j}][{i}] = {:?}",
                m[(i, j)],
                m[(j, i)]
            ));
        }
    }
    // Eigenvalues of the tensor scaled to a largest entry of 1 (no overflow for any finite
    // input), with a bounded iteration count.
    let sym = (m / scale + (m / scale).transpose()) * 0.5;
    let Some(eig) = SymmetricEigen::try_new(sym, f64::EPSILON, 1000) else {
        return Err(
            "the principal moments could not be computed (eigenvalue iteration did not converge)"
                .into(),
        );
    };
    let mut e: Vec<f64> = eig.eigenvalues.iter().map(|v| v * scale).collect();
    e.sort_by(f64::total_cmp);
    if e[0] <= 0.0 || e[0].is_nan() {
        return Err(format!(
            "not positive definite: principal moments {:?}, {:?}, {:?} kg·m²",
            e[0], e[1], e[2]
        ));
    }
    if e[0] + e[1] < e[2] - INERTIA_TOL * (e[0] + e[1] + e[2]) {
        return Err(format!(
            "principal moments {:?}, {:?}, {:?} kg·m² violate the triangle inequality \
             I_a + I_b ≥ I_c (no rigid body has them)",
            e[0], e[1], e[2]
        ));
    }
    Ok(())
}

/// `x` if > 0, else the error "must be > 0" at `key`.
pub(crate) fn positive(ctx: &Ctx, x: f64, key: &str) -> Result<f64> {
    if x <= 0.0 {
        return Err(ctx.err(key, format!("must be > 0, found {x:?}")));
    }
    Ok(x)
}

/// `x` if ≥ 0, else the error "must be ≥ 0" at `key`.
pub(crate) fn non_negative(ctx: &Ctx, x: f64, key: &str) -> Result<f64> {
    if x < 0.0 {
        return Err(ctx.err(key, format!("must be ≥ 0, found {x:?}")));
    }
    Ok(x)
}

/// Read and parse a config file. path => Robot; `trajectory.file` is relative to the file's directory.
pub fn load_config(path: &Path) -> Result<Robot> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::config(&file, "", format!("cannot read the file: {e}")))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    parse_config(&text, &file, dir)
}

/// A robot from a config file or a built-in preset name: an existing file wins, then a preset
/// ([`preset`]), else a config error naming `spec`. spec => Robot.
pub fn load_robot(spec: &str) -> Result<Robot> {
    let path = Path::new(spec);
    if path.exists() {
        return load_config(path);
    }
    preset(spec).ok_or_else(|| {
        Error::config(
            spec,
            "",
            "no such file, and not a built-in robot; see `rps3 presets`",
        )
    })
}
