//! TOML config files (docs/interface.md "Config file"): parsing, validation, writing back.
//!
//! Data flow: `text => toml::Table => Robot` ([`parse_config`]), `path => Robot`
//! ([`load_config`]), `file-or-preset-name => Robot` ([`load_robot`]) and
//! `Robot => commented text` ([`to_toml`]), with `parse_config(to_toml(r)) == r`.
//!
//! The schema is exactly docs/interface.md's, plus (all optional): `[geometry] stroke = [q_min, q_max]`
//! (m), `[friction] sign = "exact" | "tanh"`, `zero_velocity` (m/s, default 1e-12, exact sign
//! only), `transition_velocity` (m/s, required with `sign = "tanh"`), inertias as three
//! principal values or a 3×3 array (kg·m², about the COM, body frame), and a trajectory that is
//! either harmonic (`x`, `z`, `theta` tables, or a plain number for a constant) or
//! `file = "poses.csv"` (relative to the config's directory; columns `t,x,z,theta` in
//! s, m, m, rad, any order, header first, `#` comments; the duration and the number of
//! samples then come from the file).
//!
//! Every bad input is an [`Error::Config`] (exit 3) naming the file, the dotted key
//! (e.g. `geometry.zero_lengths[1]`) and the reason. Nothing here panics on any input.

use super::presets::{preset, PRESETS};
use super::*;
use crate::error::{Error, Result};
use nalgebra::SymmetricEigen;
use std::fmt::Write as _;
use std::path::Path;
use toml::{Table, Value};

/// Largest number of trajectory samples a config may ask for (guards against allocating
/// unbounded memory from a typo).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Joints closer than this times L_c (m/m) count as coincident.
pub const COINCIDENT_TOL: f64 = 1e-9;

/// Relative tolerance of the inertia checks: symmetry |I_ij − I_ji| ≤ tol·max|I|, and the
/// triangle inequality I_a + I_b ≥ I_c − tol·(I_a + I_b + I_c).
pub const INERTIA_TOL: f64 = 1e-9;

/// Top-level keys of a config file.
const TOP_KEYS: &[&str] = &[
    "name",
    "gravity",
    "geometry",
    "platform",
    "base",
    "rod",
    "friction",
    "load",
    "trajectory",
];

/// Standard gravity, m/s² (the default `gravity` is (0, 0, −G0)).
pub const G0: f64 = 9.80665;

/// Context for error messages: the file being read.
struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, key: &str, reason: impl Into<String>) -> Error {
        Error::config(self.file, key, reason)
    }
}

/// `path.key`, or `key` at the top level.
fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// TOML type name for messages.
fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a datetime",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Reject any key of `tab` (at dotted `path`) not in `allowed`.
fn check_keys(ctx: &Ctx, tab: &Table, path: &str, allowed: &[&str]) -> Result<()> {
    for k in tab.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(ctx.err(
                &join(path, k),
                format!("unknown key (allowed here: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

/// The value at `key` of `tab`, or a "missing key" error.
fn req<'a>(ctx: &Ctx, tab: &'a Table, path: &str, key: &str) -> Result<&'a Value> {
    tab.get(key)
        .ok_or_else(|| ctx.err(&join(path, key), "missing key"))
}

/// A sub-table, or a "wrong type" error.
fn as_table<'a>(ctx: &Ctx, v: &'a Value, key: &str) -> Result<&'a Table> {
    match v {
        Value::Table(t) => Ok(t),
        other => Err(ctx.err(key, format!("expected a table, found {}", type_name(other)))),
    }
}

/// A finite number (integer or float), or an error naming `key`.
fn as_f64(ctx: &Ctx, v: &Value, key: &str) -> Result<f64> {
    let x = match v {
        Value::Float(x) => *x,
        // i64 → f64 may round for |i| > 2^53; such inputs are not meaningful SI values here.
        Value::Integer(i) => *i as f64,
        other => {
            return Err(ctx.err(
                key,
                format!("expected a number, found {}", type_name(other)),
            ));
        }
    };
    if !x.is_finite() {
        return Err(ctx.err(key, format!("not a finite number ({x})")));
    }
    Ok(x)
}

/// An array of exactly `n` values, or an error naming `key`.
fn as_array<'a>(ctx: &Ctx, v: &'a Value, key: &str, n: usize) -> Result<&'a [Value]> {
    match v {
        Value::Array(a) if a.len() == n => Ok(a),
        Value::Array(a) => Err(ctx.err(
            key,
            format!("expected an array of {n} elements, found {}", a.len()),
        )),
        other => Err(ctx.err(
            key,
            format!(
                "expected an array of {n} elements, found {}",
                type_name(other)
            ),
        )),
    }
}

/// `[a, b, c]` => Vector3.
fn as_vec3(ctx: &Ctx, v: &Value, key: &str) -> Result<Vector3<f64>> {
    let a = as_array(ctx, v, key, 3)?;
    let mut out = Vector3::zeros();
    for i in 0..3 {
        out[i] = as_f64(ctx, &a[i], &format!("{key}[{i}]"))?;
    }
    Ok(out)
}

/// Three points `[[..], [..], [..]]` => [Vector3; 3].
fn as_points(ctx: &Ctx, v: &Value, key: &str) -> Result<[Vector3<f64>; 3]> {
    let a = as_array(ctx, v, key, 3)?;
    let mut out = [Vector3::zeros(); 3];
    for n in 0..3 {
        out[n] = as_vec3(ctx, &a[n], &format!("{key}[{n}]"))?;
    }
    Ok(out)
}

/// A string, or an error naming `key`.
fn as_str<'a>(ctx: &Ctx, v: &'a Value, key: &str) -> Result<&'a str> {
    match v {
        Value::String(s) => Ok(s),
        other => Err(ctx.err(
            key,
            format!("expected a string, found {}", type_name(other)),
        )),
    }
}

/// A number required to be > 0.
fn positive(ctx: &Ctx, v: &Value, key: &str) -> Result<f64> {
    let x = as_f64(ctx, v, key)?;
    if x <= 0.0 {
        return Err(ctx.err(key, format!("must be > 0, found {x:?}")));
    }
    Ok(x)
}

/// A number required to be ≥ 0.
fn non_negative(ctx: &Ctx, v: &Value, key: &str) -> Result<f64> {
    let x = as_f64(ctx, v, key)?;
    if x < 0.0 {
        return Err(ctx.err(key, format!("must be ≥ 0, found {x:?}")));
    }
    Ok(x)
}

/// Inertia tensor about the COM (kg·m²): three principal values `[Ia, Ib, Ic]` (diagonal) or a
/// 3×3 array. Checked: symmetric (relative [`INERTIA_TOL`]), positive definite, and the
/// triangle inequality I_a + I_b ≥ I_c on the principal moments (eigenvalues).
fn as_inertia(ctx: &Ctx, v: &Value, key: &str) -> Result<Matrix3<f64>> {
    let a = as_array(ctx, v, key, 3)?;
    let m = if a.iter().all(|e| matches!(e, Value::Array(_))) {
        let rows = as_points(ctx, v, key)?;
        Matrix3::from_rows(&[
            rows[0].transpose(),
            rows[1].transpose(),
            rows[2].transpose(),
        ])
    } else if a.iter().any(|e| matches!(e, Value::Array(_))) {
        return Err(ctx.err(
            key,
            "expected three principal moments [Ia, Ib, Ic] or a 3x3 array, found a mix",
        ));
    } else {
        Matrix3::from_diagonal(&as_vec3(ctx, v, key)?)
    };
    check_inertia(&m).map_err(|reason| ctx.err(key, reason))?;
    Ok(m)
}

/// Inertia tensor validity (symmetric, positive definite, triangle inequality); the reason if not.
pub fn check_inertia(m: &Matrix3<f64>) -> std::result::Result<(), String> {
    let scale = m.amax();
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if (m[(i, j)] - m[(j, i)]).abs() > INERTIA_TOL * scale {
            return Err(format!(
                "not symmetric: [{i}][{j}] = {:?} but [{j}][{i}] = {:?}",
                m[(i, j)],
                m[(j, i)]
            ));
        }
    }
    let sym = (m + m.transpose()) * 0.5;
    let mut e: Vec<f64> = SymmetricEigen::new(sym)
        .eigenvalues
        .iter()
        .copied()
        .collect();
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

/// Parse a config from its text. `file` names it in messages; `base_dir` resolves a relative
/// `trajectory.file`. text => Robot (docs/interface.md schema, validated as the module doc says).
pub fn parse_config(text: &str, file: &str, base_dir: &Path) -> Result<Robot> {
    let ctx = Ctx { file };
    let root: Table = text.parse().map_err(|e: toml::de::Error| {
        let (line, col) = match e.span() {
            Some(r) => line_col(text, r.start),
            None => (0, 0),
        };
        ctx.err(
            &format!("line {line}"),
            format!(
                "malformed TOML at line {line}, column {col}: {}",
                e.message().trim()
            ),
        )
    })?;
    check_keys(&ctx, &root, "", TOP_KEYS)?;

    let name = match root.get("name") {
        Some(v) => as_str(&ctx, v, "name")?.to_string(),
        None => Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "unnamed".into()),
    };
    let gravity = match root.get("gravity") {
        Some(v) => as_vec3(&ctx, v, "gravity")?,
        None => Vector3::new(0.0, 0.0, -G0),
    };
    let geometry = parse_geometry(
        &ctx,
        as_table(&ctx, req(&ctx, &root, "", "geometry")?, "geometry")?,
    )?;
    let platform = {
        let t = as_table(&ctx, req(&ctx, &root, "", "platform")?, "platform")?;
        check_keys(&ctx, t, "platform", &["mass", "inertia", "com"])?;
        PlatformBody {
            mass: positive(&ctx, req(&ctx, t, "platform", "mass")?, "platform.mass")?,
            inertia: as_inertia(
                &ctx,
                req(&ctx, t, "platform", "inertia")?,
                "platform.inertia",
            )?,
            com: match t.get("com") {
                Some(v) => as_vec3(&ctx, v, "platform.com")?,
                None => Vector3::zeros(),
            },
        }
    };
    let base = parse_leg_body(&ctx, &root, "base", "com_from_revolute")?;
    let rod = parse_leg_body(&ctx, &root, "rod", "com_from_spherical")?;
    let friction = match root.get("friction") {
        Some(v) => parse_friction(&ctx, as_table(&ctx, v, "friction")?)?,
        None => Friction::none(),
    };
    let load = match root.get("load") {
        Some(v) => {
            let t = as_table(&ctx, v, "load")?;
            check_keys(&ctx, t, "load", &["force", "moment"])?;
            let get = |k: &str| match t.get(k) {
                Some(v) => as_vec3(&ctx, v, &join("load", k)),
                None => Ok(Vector3::zeros()),
            };
            Load {
                force: get("force")?,
                moment: get("moment")?,
            }
        }
        None => Load {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
        },
    };
    let trajectory = match root.get("trajectory") {
        Some(v) => Some(parse_trajectory(
            &ctx,
            as_table(&ctx, v, "trajectory")?,
            base_dir,
        )?),
        None => None,
    };
    Ok(Robot {
        name,
        gravity,
        geometry,
        platform,
        base,
        rod,
        friction,
        load,
        trajectory,
    })
}

/// 1-based line and column of byte offset `pos` in `text`.
fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = text.get(..pos).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// `[geometry]` => Geometry, with the checks of docs/model.md §1 (planarity, coincident joints,
/// positive zero lengths, a proper stroke interval).
fn parse_geometry(ctx: &Ctx, t: &Table) -> Result<Geometry> {
    let p = "geometry";
    check_keys(
        ctx,
        t,
        p,
        &["base_joints", "platform_joints", "zero_lengths", "stroke"],
    )?;
    let base_joints = as_points(ctx, req(ctx, t, p, "base_joints")?, "geometry.base_joints")?;
    let platform_joints = as_points(
        ctx,
        req(ctx, t, p, "platform_joints")?,
        "geometry.platform_joints",
    )?;
    let zl = as_array(
        ctx,
        req(ctx, t, p, "zero_lengths")?,
        "geometry.zero_lengths",
        3,
    )?;
    let mut zero_lengths = [0.0; 3];
    for n in 0..3 {
        zero_lengths[n] = positive(ctx, &zl[n], &format!("geometry.zero_lengths[{n}]"))?;
    }
    let stroke = match t.get("stroke") {
        Some(v) => {
            let a = as_array(ctx, v, "geometry.stroke", 2)?;
            let lo = as_f64(ctx, &a[0], "geometry.stroke[0]")?;
            let hi = as_f64(ctx, &a[1], "geometry.stroke[1]")?;
            if lo >= hi {
                return Err(ctx.err(
                    "geometry.stroke",
                    format!("q_min = {lo:?} m must be < q_max = {hi:?} m"),
                ));
            }
            Some([lo, hi])
        }
        None => None,
    };
    let g = Geometry {
        base_joints,
        platform_joints,
        zero_lengths,
        stroke,
    };
    let lc = g.characteristic_length();
    if lc <= 0.0 || lc.is_nan() {
        return Err(ctx.err(
            "geometry.platform_joints",
            "all platform joints are at O2: the characteristic length L_c is zero",
        ));
    }
    for (key, pts) in [
        ("geometry.base_joints", &g.base_joints),
        ("geometry.platform_joints", &g.platform_joints),
    ] {
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let d = (pts[i] - pts[j]).norm();
            if d < COINCIDENT_TOL * lc {
                return Err(ctx.err(
                    key,
                    format!(
                        "joints {} and {} coincide (distance {d:?} m < {COINCIDENT_TOL:e}·L_c, L_c = {lc:?} m)",
                        i + 1,
                        j + 1
                    ),
                ));
            }
        }
    }
    let err = g.planarity_error();
    if err > PLANARITY_TOL * lc {
        let y = g.leg_plane_offsets().map(|v| format!("{v:?}"));
        return Err(ctx.err(
            "geometry.platform_joints",
            format!(
                "legs not planar: R_n,y − s_n,y = ({}) m differ by {err:?} m > {PLANARITY_TOL:e}·L_c \
                 (L_c = {lc:?} m); every leg must stay in a plane y = const (docs/model.md §1)",
                y.join(", ")
            ),
        ));
    }
    Ok(g)
}

/// `[base]` / `[rod]` => LegBody; `com_key` is `com_from_revolute` / `com_from_spherical`.
fn parse_leg_body(ctx: &Ctx, root: &Table, p: &str, com_key: &str) -> Result<LegBody> {
    let t = as_table(ctx, req(ctx, root, "", p)?, p)?;
    check_keys(ctx, t, p, &["mass", com_key, "inertia"])?;
    Ok(LegBody {
        mass: positive(ctx, req(ctx, t, p, "mass")?, &join(p, "mass"))?,
        com_offset: as_f64(ctx, req(ctx, t, p, com_key)?, &join(p, com_key))?,
        inertia: as_inertia(ctx, req(ctx, t, p, "inertia")?, &join(p, "inertia"))?,
    })
}

/// `[friction]` => Friction. Omitted keys take [`Friction::none`]'s values.
fn parse_friction(ctx: &Ctx, t: &Table) -> Result<Friction> {
    let p = "friction";
    check_keys(
        ctx,
        t,
        p,
        &[
            "coulomb",
            "viscous",
            "revolute_radius",
            "spherical_radius",
            "coupling",
            "sign",
            "zero_velocity",
            "transition_velocity",
        ],
    )?;
    let nn = |k: &str| -> Result<f64> {
        match t.get(k) {
            Some(v) => non_negative(ctx, v, &join(p, k)),
            None => Ok(0.0),
        }
    };
    let coupling = match t.get("coupling") {
        None => Coupling::Coupled,
        Some(v) => match as_str(ctx, v, "friction.coupling")? {
            "coupled" => Coupling::Coupled,
            "one-pass" => Coupling::OnePass,
            other => {
                return Err(ctx.err(
                    "friction.coupling",
                    format!("unknown coupling {other:?} (expected \"coupled\" or \"one-pass\")"),
                ))
            }
        },
    };
    let sign_name = match t.get("sign") {
        None => "exact",
        Some(v) => as_str(ctx, v, "friction.sign")?,
    };
    let sign = match sign_name {
        "exact" => {
            if t.contains_key("transition_velocity") {
                return Err(ctx.err(
                    "friction.transition_velocity",
                    "applies only to sign = \"tanh\"",
                ));
            }
            SignModel::Exact {
                zero_velocity: match t.get("zero_velocity") {
                    Some(v) => non_negative(ctx, v, "friction.zero_velocity")?,
                    None => ZERO_VELOCITY,
                },
            }
        }
        "tanh" => {
            if t.contains_key("zero_velocity") {
                return Err(ctx.err("friction.zero_velocity", "applies only to sign = \"exact\""));
            }
            SignModel::Tanh {
                transition_velocity: positive(
                    ctx,
                    req(ctx, t, p, "transition_velocity").map_err(|_| {
                        ctx.err(
                            "friction.transition_velocity",
                            "missing key (required with sign = \"tanh\")",
                        )
                    })?,
                    "friction.transition_velocity",
                )?,
            }
        }
        other => {
            return Err(ctx.err(
                "friction.sign",
                format!("unknown sign model {other:?} (expected \"exact\" or \"tanh\")"),
            ))
        }
    };
    Ok(Friction {
        coulomb: nn("coulomb")?,
        viscous: nn("viscous")?,
        revolute_radius: nn("revolute_radius")?,
        spherical_radius: nn("spherical_radius")?,
        coupling,
        sign,
    })
}

/// One harmonic coordinate: a table {offset, amplitude, frequency, phase} (omitted: 0, 0, 1 Hz,
/// 0) or a plain number (a constant).
fn parse_harmonic(ctx: &Ctx, v: &Value, key: &str) -> Result<Harmonic> {
    match v {
        Value::Integer(_) | Value::Float(_) => Ok(Harmonic::constant(as_f64(ctx, v, key)?)),
        Value::Table(t) => {
            check_keys(ctx, t, key, &["offset", "amplitude", "frequency", "phase"])?;
            let get = |k: &str, default: f64| match t.get(k) {
                Some(v) => as_f64(ctx, v, &join(key, k)),
                None => Ok(default),
            };
            Ok(Harmonic {
                offset: get("offset", 0.0)?,
                amplitude: get("amplitude", 0.0)?,
                frequency: get("frequency", 1.0)?,
                phase: get("phase", 0.0)?,
            })
        }
        other => Err(ctx.err(
            key,
            format!(
                "expected a table {{ offset, amplitude, frequency, phase }} or a number, found {}",
                type_name(other)
            ),
        )),
    }
}

/// `[trajectory]` => TrajectorySpec (harmonic, or poses from a CSV file under `base_dir`).
fn parse_trajectory(ctx: &Ctx, t: &Table, base_dir: &Path) -> Result<TrajectorySpec> {
    let p = "trajectory";
    check_keys(
        ctx,
        t,
        p,
        &["duration", "samples", "x", "z", "theta", "file"],
    )?;
    if let Some(v) = t.get("file") {
        for k in ["duration", "samples", "x", "z", "theta"] {
            if t.contains_key(k) {
                return Err(ctx.err(
                    &join(p, k),
                    "not allowed with trajectory.file: the poses, times and sample count come from the file",
                ));
            }
        }
        let path = as_str(ctx, v, "trajectory.file")?;
        let (times, poses) = read_poses_csv(&base_dir.join(path))
            .map_err(|reason| ctx.err("trajectory.file", reason))?;
        return Ok(TrajectorySpec {
            duration: times[times.len() - 1] - times[0],
            samples: times.len(),
            source: TrajectorySource::Samples {
                path: path.to_string(),
                t: times,
                poses,
            },
        });
    }
    let duration = positive(ctx, req(ctx, t, p, "duration")?, "trajectory.duration")?;
    let samples = match req(ctx, t, p, "samples")? {
        Value::Integer(n) if *n >= 2 && (*n as u64) <= MAX_SAMPLES as u64 => *n as usize,
        Value::Integer(n) => {
            return Err(ctx.err(
                "trajectory.samples",
                format!("must be between 2 and {MAX_SAMPLES}, found {n}"),
            ))
        }
        other => {
            return Err(ctx.err(
                "trajectory.samples",
                format!("expected an integer, found {}", type_name(other)),
            ))
        }
    };
    let x = parse_harmonic(ctx, req(ctx, t, p, "x")?, "trajectory.x")?;
    let z = parse_harmonic(ctx, req(ctx, t, p, "z")?, "trajectory.z")?;
    let theta = parse_harmonic(ctx, req(ctx, t, p, "theta")?, "trajectory.theta")?;
    Ok(TrajectorySpec {
        duration,
        samples,
        source: TrajectorySource::Harmonic { x, z, theta },
    })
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

/// A float in TOML syntax that reads back to the same bits (Rust's shortest round-trip
/// formatting; `nan`, `inf`, `-inf` for the non-finite values).
pub fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{x:?}")
    }
}

/// `[a, b, c]`.
fn fmt_vec3(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2]))
}

/// `[[..], [..], [..]]`.
fn fmt_points(p: &[Vector3<f64>; 3]) -> String {
    format!(
        "[{}, {}, {}]",
        fmt_vec3(&p[0]),
        fmt_vec3(&p[1]),
        fmt_vec3(&p[2])
    )
}

/// Principal values if diagonal, else the 3×3 array.
fn fmt_inertia(m: &Matrix3<f64>) -> String {
    let off = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];
    if off.iter().all(|&(i, j)| m[(i, j)] == 0.0) {
        fmt_vec3(&m.diagonal())
    } else {
        let rows: [Vector3<f64>; 3] =
            std::array::from_fn(|i| Vector3::new(m[(i, 0)], m[(i, 1)], m[(i, 2)]));
        fmt_points(&rows)
    }
}

/// A TOML basic string with escapes.
fn fmt_str(s: &str) -> String {
    Value::String(s.to_string()).to_string()
}

/// `{ offset = .., amplitude = .., frequency = .., phase = .. }`.
fn fmt_harmonic(h: &Harmonic) -> String {
    format!(
        "{{ offset = {}, amplitude = {}, frequency = {}, phase = {} }}",
        fmt_f64(h.offset),
        fmt_f64(h.amplitude),
        fmt_f64(h.frequency),
        fmt_f64(h.phase)
    )
}

/// Robot => a commented config file that [`parse_config`] reads back to an equal `Robot`
/// (floats written with round-trip formatting). For a built-in robot the header comment states
/// its changes from the paper (from [`PRESETS`]); a robot that carries a preset's name but
/// differs from it is marked as modified.
pub fn to_toml(robot: &Robot) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(
        w,
        "# rps3 robot config (SI units: m, kg, s, N, rad). See docs/interface.md."
    );
    if let Some((name, desc)) = PRESETS.iter().find(|(n, _)| *n == robot.name) {
        if preset(name).as_ref() == Some(robot) {
            let _ = writeln!(w, "# Built-in robot `{name}`: {desc}.");
        } else {
            let _ = writeln!(
                w,
                "# Based on built-in robot `{name}` ({desc}), with further modifications."
            );
        }
        if name.starts_with("zhang2018") {
            let _ = writeln!(
                w,
                "# Source: Zhang, Jin, Gong, Liu 2018, Trans. CSAM 49(9):374-381, §6. Readings (docs/model.md §8):\n\
                 #   z of trajectory (29) measured from z0 = L1 = 0.505 m; the five load numbers read as a\n\
                 #   wrench at O2 in fixed-frame components; the paper's zero-input leg lengths are kept\n\
                 #   although inconsistent with its side lengths (they only offset q_n)."
            );
        }
    }
    let _ = writeln!(w, "name = {}", fmt_str(&robot.name));
    let _ = writeln!(
        w,
        "gravity = {}   # m/s², fixed frame",
        fmt_vec3(&robot.gravity)
    );
    let g = &robot.geometry;
    let _ = writeln!(
        w,
        "\n[geometry]   # every revolute axis is the fixed y axis"
    );
    let _ = writeln!(
        w,
        "base_joints = {}   # R_n, fixed frame, m",
        fmt_points(&g.base_joints)
    );
    let _ = writeln!(
        w,
        "platform_joints = {}   # s_n, platform frame, m",
        fmt_points(&g.platform_joints)
    );
    let _ = writeln!(
        w,
        "zero_lengths = [{}, {}, {}]   # leg length at q = 0, m",
        fmt_f64(g.zero_lengths[0]),
        fmt_f64(g.zero_lengths[1]),
        fmt_f64(g.zero_lengths[2])
    );
    if let Some([lo, hi]) = g.stroke {
        let _ = writeln!(
            w,
            "stroke = [{}, {}]   # [q_min, q_max], m",
            fmt_f64(lo),
            fmt_f64(hi)
        );
    }
    let p = &robot.platform;
    let _ = writeln!(w, "\n[platform]");
    let _ = writeln!(w, "mass = {}   # kg", fmt_f64(p.mass));
    let _ = writeln!(
        w,
        "inertia = {}   # kg·m² about the COM, platform frame (principal values or 3x3)",
        fmt_inertia(&p.inertia)
    );
    let _ = writeln!(w, "com = {}   # platform frame, m", fmt_vec3(&p.com));
    for (title, body, key, what) in [
        (
            "base",
            &robot.base,
            "com_from_revolute",
            "the legs' cylinders",
        ),
        (
            "rod",
            &robot.rod,
            "com_from_spherical",
            "the legs' telescopic rods",
        ),
    ] {
        let _ = writeln!(w, "\n[{title}]   # {what}");
        let _ = writeln!(w, "mass = {}   # kg", fmt_f64(body.mass));
        let _ = writeln!(
            w,
            "{key} = {}   # m, along the leg",
            fmt_f64(body.com_offset)
        );
        let _ = writeln!(
            w,
            "inertia = {}   # kg·m² about the COM, leg frame (z along the leg, y = fixed y)",
            fmt_inertia(&body.inertia)
        );
    }
    let f = &robot.friction;
    let _ = writeln!(
        w,
        "\n[friction]   # the same in all nine joints (paper §5, docs/model.md §7)"
    );
    let _ = writeln!(w, "coulomb = {}   # μ_c", fmt_f64(f.coulomb));
    let _ = writeln!(
        w,
        "viscous = {}   # N·s/m at the sliding surface",
        fmt_f64(f.viscous)
    );
    let _ = writeln!(w, "revolute_radius = {}   # m", fmt_f64(f.revolute_radius));
    let _ = writeln!(
        w,
        "spherical_radius = {}   # m",
        fmt_f64(f.spherical_radius)
    );
    let _ = writeln!(
        w,
        "coupling = {}   # \"coupled\" (fixed point) or \"one-pass\" (the paper's)",
        fmt_str(f.coupling.as_str())
    );
    match f.sign {
        SignModel::Exact { zero_velocity } => {
            let _ = writeln!(w, "sign = \"exact\"   # sgn(v), sgn(0) = 0; or \"tanh\"");
            let _ = writeln!(
                w,
                "zero_velocity = {}   # m/s at the sliding surface counted as zero",
                fmt_f64(zero_velocity)
            );
        }
        SignModel::Tanh {
            transition_velocity,
        } => {
            let _ = writeln!(
                w,
                "sign = \"tanh\"   # tanh(v / transition_velocity); or \"exact\""
            );
            let _ = writeln!(
                w,
                "transition_velocity = {}   # m/s",
                fmt_f64(transition_velocity)
            );
        }
    }
    let _ = writeln!(
        w,
        "\n[load]   # on the platform at O2, fixed-frame components"
    );
    let _ = writeln!(w, "force = {}   # N", fmt_vec3(&robot.load.force));
    let _ = writeln!(w, "moment = {}   # N·m", fmt_vec3(&robot.load.moment));
    if let Some(tr) = &robot.trajectory {
        match &tr.source {
            TrajectorySource::Harmonic { x, z, theta } => {
                let _ = writeln!(
                    w,
                    "\n[trajectory]   # each coordinate: offset + amplitude·sin(2π·frequency·t + phase)"
                );
                let _ = writeln!(
                    w,
                    "duration = {}   # s; samples at t_i = i·duration/(samples − 1)",
                    fmt_f64(tr.duration)
                );
                let _ = writeln!(w, "samples = {}", tr.samples);
                let _ = writeln!(w, "x = {}   # m, Hz, rad", fmt_harmonic(x));
                let _ = writeln!(w, "z = {}   # m", fmt_harmonic(z));
                let _ = writeln!(w, "theta = {}   # rad", fmt_harmonic(theta));
            }
            TrajectorySource::Samples { path, .. } => {
                let _ = writeln!(
                    w,
                    "\n[trajectory]   # poses from a CSV file (t,x,z,theta in s, m, m, rad)"
                );
                let _ = writeln!(
                    w,
                    "file = {}   # relative to this file's directory; derivatives: see `rps3 simulate --help`",
                    fmt_str(path)
                );
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn parse(text: &str) -> Result<Robot> {
        parse_config(text, "test.toml", Path::new("."))
    }

    fn key_of(e: Error) -> (String, String) {
        match e {
            Error::Config { file, key, reason } => {
                assert_eq!(file, "test.toml");
                (key, reason)
            }
            other => panic!("expected a config error, got {other:?}"),
        }
    }

    /// The zhang2018 preset's text with `from` replaced by `to` (exactly once).
    fn edited(from: &str, to: &str) -> String {
        let text = to_toml(&preset("zhang2018").unwrap());
        assert_eq!(text.matches(from).count(), 1, "pattern {from:?} not unique");
        text.replacen(from, to, 1)
    }

    #[test]
    fn every_preset_round_trips() {
        for (name, _) in PRESETS {
            let r = preset(name).unwrap();
            let text = to_toml(&r);
            let back = parse(&text).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
            assert_eq!(back, r, "{name}");
            assert!(text.contains("Built-in robot"), "{name}");
        }
    }

    #[test]
    fn general_robot_round_trips() {
        let mut r = preset("zhang2018-regular").unwrap();
        r.name = "odd \"name\" \\ é".into();
        r.platform.inertia = Matrix3::new(
            0.03, 0.001, -0.002, 0.001, 0.02, 0.0005, -0.002, 0.0005, 0.025,
        );
        r.platform.com = Vector3::new(0.001, -0.002, 0.1 / 3.0);
        r.geometry.stroke = Some([-0.1, 0.25]);
        r.friction.sign = SignModel::Tanh {
            transition_velocity: 1e-4,
        };
        r.friction.coupling = Coupling::OnePass;
        r.gravity = Vector3::new(1e-300, -0.0, -9.81);
        let text = to_toml(&r);
        let back = parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, r);
        assert!(!text.contains("Based on built-in robot"));
    }

    #[test]
    fn modified_preset_is_marked() {
        let mut r = preset("zhang2018").unwrap();
        r.platform.mass = 6.0;
        assert!(to_toml(&r).contains("with further modifications"));
    }

    #[test]
    fn defaults_apply() {
        let text = "[geometry]\nbase_joints = [[0,0.2,0],[0.4,0,0],[-0.4,0,0]]\n\
                    platform_joints = [[0,0.1,0],[0.1,-0.1,0],[-0.1,-0.1,0]]\nzero_lengths = [0.5,0.5,0.5]\n\
                    [platform]\nmass = 1\ninertia = [1,1,1]\n[base]\nmass = 1\ncom_from_revolute = 0.1\ninertia = [1,1,1]\n\
                    [rod]\nmass = 1\ncom_from_spherical = 0.1\ninertia = [1,1,1]\n";
        let r = parse(text).unwrap();
        assert_eq!(r.name, "test");
        assert_eq!(r.gravity, Vector3::new(0.0, 0.0, -G0));
        assert_eq!(r.friction, Friction::none());
        assert_eq!(r.load.force, Vector3::zeros());
        assert_eq!(r.trajectory, None);
        assert_eq!(r.platform.com, Vector3::zeros());
    }

    #[test]
    fn harmonic_defaults_and_constants() {
        let r = parse(&edited(
            "theta = { offset = 1.5707963267948966, amplitude = 0.0, frequency = 1.0, phase = 0.0 }",
            "theta = 1.25",
        ))
        .unwrap();
        let r2 = parse(&edited(
            "x = { offset = 0.0, amplitude = 0.005, frequency = 1.0, phase = 0.0 }",
            "x = { amplitude = 0.005 }",
        ))
        .unwrap();
        match (r.trajectory.unwrap().source, r2.trajectory.unwrap().source) {
            (TrajectorySource::Harmonic { theta, .. }, TrajectorySource::Harmonic { x, .. }) => {
                assert_eq!(theta, Harmonic::constant(1.25));
                assert_eq!(
                    x,
                    Harmonic {
                        offset: 0.0,
                        amplitude: 0.005,
                        frequency: 1.0,
                        phase: 0.0
                    }
                );
            }
            _ => panic!("expected harmonic"),
        }
    }

    #[test]
    fn error_keys() {
        let cases: &[(&str, &str, &str, &str)] = &[
            ("mass = 5.83", "mass = -1.0", "platform.mass", "> 0"),
            (
                "mass = 5.83",
                "masss = 5.83",
                "platform.masss",
                "unknown key",
            ),
            (
                "coulomb = 0.12",
                "coulomb = -0.12",
                "friction.coulomb",
                "≥ 0",
            ),
            (
                "coulomb = 0.12",
                "coulomb = nan",
                "friction.coulomb",
                "finite",
            ),
            (
                "coulomb = 0.12",
                "coulomb = \"a\"",
                "friction.coulomb",
                "a number",
            ),
            (
                "[0.505, 0.54316, 0.54316]",
                "[0.505, 0.0, 0.54316]",
                "geometry.zero_lengths[1]",
                "> 0",
            ),
            (
                "[0.505, 0.54316, 0.54316]",
                "[0.505, 0.5]",
                "geometry.zero_lengths",
                "3 elements",
            ),
            (
                "coupling = \"coupled\"",
                "coupling = \"twice\"",
                "friction.coupling",
                "unknown coupling",
            ),
            (
                "sign = \"exact\"",
                "sign = \"cubic\"",
                "friction.sign",
                "unknown sign",
            ),
            (
                "samples = 1001",
                "samples = 1",
                "trajectory.samples",
                "between 2",
            ),
            (
                "samples = 1001",
                "samples = 1001.0",
                "trajectory.samples",
                "integer",
            ),
            (
                "duration = 1.0",
                "duration = 0.0",
                "trajectory.duration",
                "> 0",
            ),
            (
                "inertia = [0.0142, 0.0142, 0.0142]",
                "inertia = [0.01, 0.01, 0.03]",
                "platform.inertia",
                "triangle",
            ),
            (
                "inertia = [0.0142, 0.0142, 0.0142]",
                "inertia = [0.01, -0.01, 0.01]",
                "platform.inertia",
                "positive definite",
            ),
            (
                "inertia = [0.0142, 0.0142, 0.0142]",
                "inertia = [[0.01, 0.001, 0], [0.002, 0.01, 0], [0, 0, 0.01]]",
                "platform.inertia",
                "not symmetric",
            ),
            (
                "0.17320508075688773",
                "0.18",
                "geometry.platform_joints",
                "not planar",
            ),
            (
                "[0.45, 0.0, 0.0], [-0.45, 0.0, 0.0]]",
                "[0.45, 0.0, 0.0], [0.45, 0.0, 0.0]]",
                "geometry.base_joints",
                "coincide",
            ),
        ];
        for (from, to, key, reason) in cases {
            let text = to_toml(&preset("zhang2018").unwrap());
            assert!(text.contains(from), "{from}");
            let text = text.replacen(from, to, 1);
            let (k, r) = key_of(parse(&text).expect_err(to));
            assert_eq!(&k, key, "{to}: {r}");
            assert!(r.contains(reason), "{to}: {r}");
        }
    }

    #[test]
    fn malformed_toml_names_line() {
        let (k, r) = key_of(parse("name = \"a\"\n\n[geometry\n").unwrap_err());
        assert_eq!(k, "line 3");
        assert!(r.contains("line 3"), "{r}");
    }

    #[test]
    fn missing_keys() {
        let (k, _) = key_of(parse(&edited("mass = 5.83   # kg\n", "")).unwrap_err());
        assert_eq!(k, "platform.mass");
        let (k, r) = key_of(
            parse(&edited("zero_velocity = 1e-12", "").replacen(
                "sign = \"exact\"",
                "sign = \"tanh\"",
                1,
            ))
            .unwrap_err(),
        );
        assert_eq!(k, "friction.transition_velocity", "{r}");
        let (k, _) = key_of(
            parse(&edited(
                "zero_velocity = 1e-12",
                "transition_velocity = 0.1",
            ))
            .unwrap_err(),
        );
        assert_eq!(k, "friction.transition_velocity");
    }

    #[test]
    fn bad_stroke() {
        let (k, _) =
            key_of(parse(&edited("[geometry]", "[geometry]\nstroke = [0.1, -0.1]")).unwrap_err());
        assert_eq!(k, "geometry.stroke");
    }

    #[test]
    fn csv_trajectory() {
        let dir = tempfile::tempdir().unwrap();
        let csv =
            "# poses\nt, x, z, theta\n0, 0, 0.5, 1.5\n0.1, 0.001, 0.5, 1.5\n0.3, 0.002, 0.5, 1.5\n";
        std::fs::write(dir.path().join("p.csv"), csv).unwrap();
        let mut text = to_toml(&preset("zhang2018").unwrap());
        let cut = text.find("[trajectory]").unwrap();
        text.truncate(cut);
        text.push_str("[trajectory]\nfile = \"p.csv\"\n");
        let r = parse_config(&text, "c.toml", dir.path()).unwrap();
        let tr = r.trajectory.clone().unwrap();
        assert_eq!(tr.samples, 3);
        assert!((tr.duration - 0.3).abs() < 1e-15);
        // Writing back keeps the relative path.
        assert_eq!(parse_config(&to_toml(&r), "c.toml", dir.path()).unwrap(), r);
        // Errors: bad number (line 4 = second data row), decreasing time, extra column, too few rows.
        for (content, needle) in [
            (
                "t,x,z,theta\n0,0,0.5,1\n0.1,abc,0.5,1\n0.2,0,0.5,1\n",
                "line 3 (data row 2), column `x`",
            ),
            (
                "t,x,z,theta\n0,0,0.5,1\n0.1,0,0.5,1\n0.1,0,0.5,1\n",
                "column `t`: times must increase",
            ),
            ("t,x,z,theta,w\n0,0,0.5,1,1\n", "unknown column `w`"),
            ("t,x,theta\n0,0,1\n", "missing column `z`"),
            ("t,x,z,theta\n0,0,0.5,1\n0.1,0,0.5,1\n", "at least 3"),
            ("t,x,z,theta\n0,0,0.5,1\n0.1,0,0.5\n0.2,0,0.5,1\n", "line 3"),
        ] {
            std::fs::write(dir.path().join("p.csv"), content).unwrap();
            match parse_config(&text, "c.toml", dir.path()) {
                Err(Error::Config { key, reason, .. }) => {
                    assert_eq!(key, "trajectory.file");
                    assert!(reason.contains(needle), "{reason}");
                    assert!(reason.contains("p.csv"), "{reason}");
                }
                other => panic!("{content}: {other:?}"),
            }
        }
        let with_dur = text.replacen("file = ", "duration = 1.0\nfile = ", 1);
        let (k, _) = match parse_config(&with_dur, "test.toml", dir.path()) {
            Err(e) => key_of(e),
            Ok(_) => panic!("duration with file accepted"),
        };
        assert_eq!(k, "trajectory.duration");
    }

    #[test]
    fn load_robot_resolution() {
        assert_eq!(
            load_robot("zhang2018").unwrap(),
            preset("zhang2018").unwrap()
        );
        match load_robot("/nonexistent/nothing.toml") {
            Err(Error::Config { file, reason, .. }) => {
                assert_eq!(file, "/nonexistent/nothing.toml");
                assert!(reason.contains("rps3 presets"));
            }
            other => panic!("{other:?}"),
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.toml");
        std::fs::write(&p, to_toml(&preset("zhang2018-regular").unwrap())).unwrap();
        assert_eq!(
            load_robot(p.to_str().unwrap()).unwrap(),
            preset("zhang2018-regular").unwrap()
        );
        // A directory exists but is not a readable config.
        assert!(matches!(
            load_robot(dir.path().to_str().unwrap()),
            Err(Error::Config { .. })
        ));
    }

    proptest! {
        #[test]
        fn floats_round_trip(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            let text = format!("v = {}", fmt_f64(x));
            let t: Table = text.parse().unwrap();
            let y = t["v"].as_float().unwrap();
            prop_assert!(y.to_bits() == x.to_bits() || (x.is_nan() && y.is_nan()));
        }

        #[test]
        fn arbitrary_text_never_panics(s in "\\PC{0,200}") {
            let _ = parse(&s);
        }

        /// One value of a valid config replaced by an odd one: an error or a robot, never a panic;
        /// and whatever parses must write back to an equal robot.
        #[test]
        fn mutated_values_never_panic(line in 0usize..60, pick in 0usize..16, x in any::<f64>()) {
            let odd = [
                "0", "-1", "nan", "-inf", "1e308", "\"text\"", "[]", "[1, 2]", "{}", "true",
                "[[1, 0, 0], [0, 1, 0], [0, 0]]", "[0.0, 0.0, 0.0]", "9223372036854775807", "-0.0",
                "[[0,0,0],[0,0,0],[0,0,0]]",
            ];
            let value = if pick < odd.len() { odd[pick].to_string() } else { fmt_f64(x) };
            let text = to_toml(&preset("zhang2018-regular").unwrap());
            let mut lines: Vec<String> = text.lines().map(String::from).collect();
            let eq: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
            let i = eq[line % eq.len()];
            let key = lines[i].split(" = ").next().unwrap_or("").to_string();
            lines[i] = format!("{key} = {value}");
            if let Ok(r) = parse(&lines.join("\n")) {
                prop_assert_eq!(parse(&to_toml(&r)).ok(), Some(r));
            }
        }
    }
}
