//! Python bindings of rps3 (`import rps3`): a thin layer over the library. Every number comes
//! from the library's own functions; this file converts arguments (numpy float64 arrays,
//! checked for dtype and shape), releases the GIL around long work, and maps the library's
//! errors onto the Python exception classes. The mechanics live in the library:
//!
//! - `Robot.preset` / `from_toml` / `from_toml_str` / `to_toml`: `rps3::model::presets`,
//!   `rps3::model::config` (the CLI's loader and writer);
//! - `Robot.inverse`: the real-time solver `rps3::realtime::Solver` (docs/model.md §6, §7),
//!   one state on the calling thread, a batch on the rayon pool with the GIL released;
//! - `Robot.fk`: `rps3::kinematics::forward` (all assembly modes, or the one nearest a guess);
//! - `Robot.check`: `rps3::statics::singularity::analyse` (the CLI's `check`);
//! - `Robot.simulate`: `rps3::simulate::stream` with the columns of `timeseries.csv`
//!   (`rps3::report::timeseries`) and `summary.json` (`rps3::report::summary`);
//! - `Robot.forward`: `rps3::dynamics::forward_job::run` with the columns and summary of
//!   `rps3 forward` (`rps3::report::forward_run`);
//! - `Robot.control`: `rps3::control::{plant_for, run_session}` with the columns and summary of
//!   `rps3 control` (`rps3::report::{control_csv, control_summary}`);
//! - `Robot.identify`: `rps3::identify::{read_measurements, identify}` with the keys of
//!   `rps3 identify`'s `identification.json` and its `identified.toml`
//!   (`rps3::report::identification`).

use numpy::{
    ndarray::Array2, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use rayon::prelude::*;
use rps3::kinematics::forward::general::fk_all;
use rps3::kinematics::forward::{assembly_modes, mode_near};
use rps3::kinematics::{Pose, State};
use rps3::model::config::{load_config, parse_config, to_toml};
use rps3::model::Load;
use rps3::model::{presets as preset_list, Coupling};
use rps3::realtime::{batch::CHUNK, Options, Output, RtError, Solver};
use rps3::statics::singularity::analyse;
use std::path::Path;
use std::sync::OnceLock;

type V3 = rps3::nalgebra::Vector3<f64>;

create_exception!(
    rps3,
    Error,
    PyValueError,
    "Base class of every rps3 error (a ValueError); the message is the CLI's."
);
create_exception!(
    rps3,
    ConfigError,
    Error,
    "An invalid robot config: names the file (or preset), the key and the reason (CLI exit 3)."
);
create_exception!(
    rps3,
    SingularError,
    Error,
    "A singular configuration: type II (parallel), constraint singularity, or a leg along its \
     revolute axis (CLI exit 4)."
);
create_exception!(
    rps3,
    UnreachableError,
    Error,
    "An unreachable pose or drive input: a leg at zero length (type I) or outside its stroke, \
     or no assembly mode (CLI exit 4)."
);
create_exception!(
    rps3,
    JammingError,
    Error,
    "The coupled friction problem has no solution (jamming) or none was found (CLI exit 4)."
);
create_exception!(
    rps3,
    IdentificationError,
    Error,
    "Measurements that cannot support the requested identification: legs that do not move, a \
     velocity that never reverses, no Coulomb coefficient identifiable (CLI exit 4)."
);

/// A library error => the Python exception. `infeasible` builds the class for
/// `Error::Infeasible` (the library gives its message only; the caller knows the context).
fn lib_err(e: rps3::Error, infeasible: fn(String) -> PyErr) -> PyErr {
    match e {
        rps3::Error::Config { .. } => ConfigError::new_err(e.to_string()),
        rps3::Error::Infeasible(m) => infeasible(m),
        rps3::Error::Output { .. } => PyOSError::new_err(e.to_string()),
    }
}

/// An infeasible message (CLI exit 4) => the exception class of its cause, `default` when the
/// message names none. The library reports these as text (`rps3::Error::Infeasible`, the
/// failures of a forward or control run), so the class is read from the words its messages
/// use: friction jamming ("jamming", "fixed point not found", "no friction solution") before a
/// type-I singularity, a stroke or no assembly (unreachable) before any other singularity
/// ("singular…", a leg along its revolute axis); "singular or unreachable" names no one cause.
fn infeasible_class(msg: &str, default: fn(String) -> PyErr) -> fn(String) -> PyErr {
    let has = |words: &[&str]| words.iter().any(|w| msg.contains(w));
    if msg.contains("singular or unreachable") {
        // The cause is not known (e.g. the control reference without a joint-space model).
        default
    } else if has(&["jamming", "fixed point not found", "no friction solution"]) {
        JammingError::new_err
    } else if has(&[
        "type-I singularity",
        "stroke",
        "unreachable",
        "no real assembly",
    ]) {
        UnreachableError::new_err
    } else if has(&["singular", "along its revolute axis"]) {
        SingularError::new_err
    } else {
        default
    }
}

/// [`lib_err`] with an infeasible error classed by [`infeasible_class`] (default `Error`).
fn run_err(e: rps3::Error) -> PyErr {
    lib_err(e, |m| infeasible_class(&m, Error::new_err)(m))
}

/// A real-time failure => the Python exception of its kind, with the library's message.
fn rt_err(e: &RtError, prefix: &str) -> PyErr {
    let msg = format!("{prefix}{e}");
    match e {
        RtError::NonFinite => Error::new_err(msg),
        RtError::Reach(_) => UnreachableError::new_err(msg),
        RtError::LegAlongAxis { .. } | RtError::TypeII { .. } | RtError::Constraint { .. } => {
            SingularError::new_err(msg)
        }
        RtError::Friction(_) => JammingError::new_err(msg),
        // General geometry: the task coordinates do not fix the pose (singular
        // parametrisation) or the parasitic solve failed.
        RtError::Parametrisation(_) => SingularError::new_err(msg),
    }
}

/// Array arguments after checking: one row of W numbers or a batch of N rows (W = 3 for task
/// coordinates and drive inputs, 6 for a wrench).
enum Rows<const W: usize> {
    One([f64; W]),
    Many(Vec<[f64; W]>),
}

/// Task coordinates X, Ẋ, Ẍ or drive inputs q: (3,) or (N, 3).
type Coords = Rows<3>;

impl<const W: usize> Rows<W> {
    fn len(&self) -> usize {
        match self {
            Rows::One(_) => 1,
            Rows::Many(v) => v.len(),
        }
    }
    fn get(&self, i: usize) -> [f64; W] {
        match self {
            Rows::One(a) => *a,
            Rows::Many(v) => v[i],
        }
    }
    fn shape(&self) -> String {
        match self {
            Rows::One(_) => format!("({W},)"),
            Rows::Many(v) => format!("({}, {W})", v.len()),
        }
    }
}

/// `(name, object) => rows`: a float64 numpy array of shape (W,) or (N, W) (any strides), or a
/// sequence of W numbers / of rows of W numbers. Another dtype is a `TypeError`, another shape
/// a `ValueError`, both naming the argument.
fn rows<const W: usize>(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Rows<W>> {
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        let py = obj.py();
        if !arr.dtype().is_equiv_to(&numpy::dtype::<f64>(py)) {
            return Err(PyTypeError::new_err(format!(
                "{name}: expected a float64 array, got dtype {} (convert with np.asarray({name}, dtype=float))",
                arr.dtype()
            )));
        }
        let shape = arr.shape().to_vec();
        let arr = arr.cast::<PyArrayDyn<f64>>()?.readonly();
        let a = arr.as_array();
        return match shape.as_slice() {
            [w] if *w == W => Ok(Rows::One(std::array::from_fn(|c| a[[c]]))),
            [n, w] if *w == W => Ok(Rows::Many(
                (0..*n)
                    .map(|i| std::array::from_fn(|c| a[[i, c]]))
                    .collect(),
            )),
            _ => Err(PyValueError::new_err(format!(
                "{name}: expected shape ({W},) or (N, {W}), got {shape:?}"
            ))),
        };
    }
    if obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected a float64 array or a sequence of numbers, got str"
        )));
    }
    if let Ok(v) = obj.extract::<Vec<f64>>() {
        return match <[f64; W]>::try_from(v.as_slice()) {
            Ok(a) => Ok(Rows::One(a)),
            Err(_) => Err(PyValueError::new_err(format!(
                "{name}: expected {W} numbers, got {}",
                v.len()
            ))),
        };
    }
    if let Ok(rs) = obj.extract::<Vec<Vec<f64>>>() {
        let mut out = Vec::with_capacity(rs.len());
        for (i, r) in rs.iter().enumerate() {
            out.push(<[f64; W]>::try_from(r.as_slice()).map_err(|_| {
                PyValueError::new_err(format!(
                    "{name}: row {i} has {} numbers, expected {W} (shape (N, {W}))",
                    r.len()
                ))
            })?);
        }
        return Ok(Rows::Many(out));
    }
    Err(PyTypeError::new_err(format!(
        "{name}: expected a float64 array of shape ({W},) or (N, {W}) or a sequence of numbers, got {}",
        obj.get_type().name()?
    )))
}

/// [`rows`] for task coordinates and drive inputs (W = 3).
fn coords(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Coords> {
    rows::<3>(name, obj)
}

/// The optional per-sample wrench of `inverse`: (6,) for every sample or (N, 6) per sample
/// (batch only), F then M, N and N·m at O2, fixed frame.
fn loads(obj: Option<&Bound<'_, PyAny>>, like: &Coords) -> PyResult<Option<Vec<Load>>> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let r = rows::<6>("load", o)?;
    let load = |w: [f64; 6]| Load {
        force: V3::new(w[0], w[1], w[2]),
        moment: V3::new(w[3], w[4], w[5]),
    };
    match (&r, like) {
        (Rows::One(w), _) => Ok(Some(vec![load(*w)])),
        (Rows::Many(v), Rows::Many(x)) if v.len() == x.len() => {
            Ok(Some(v.iter().map(|w| load(*w)).collect()))
        }
        _ => Err(PyValueError::new_err(format!(
            "load: shape {} does not fit X's {} (give (6,) or (N, 6) for X (N, 3))",
            r.shape(),
            like.shape()
        ))),
    }
}

/// An optional rate argument: `None` => zeros shaped like `like`.
fn rates(name: &str, obj: Option<&Bound<'_, PyAny>>, like: &Coords) -> PyResult<Coords> {
    let c = match obj {
        None => {
            return Ok(match like {
                Coords::One(_) => Coords::One([0.0; 3]),
                Coords::Many(v) => Coords::Many(vec![[0.0; 3]; v.len()]),
            })
        }
        Some(o) if o.is_none() => return rates(name, None, like),
        Some(o) => coords(name, o)?,
    };
    let same = matches!(
        (&c, like),
        (Coords::One(_), Coords::One(_)) | (Coords::Many(_), Coords::Many(_))
    ) && c.len() == like.len();
    if !same {
        return Err(PyValueError::new_err(format!(
            "{name}: shape {} differs from X's {}",
            c.shape(),
            like.shape()
        )));
    }
    Ok(c)
}

/// Which friction computation `inverse` uses.
#[derive(Clone, Copy)]
enum Mode {
    Coupled,
    OnePass,
    Frictionless,
}

/// Per-sample result of [`Robot::inverse`] before conversion: NaN where a value does not exist.
struct Sample {
    tau_ideal: [f64; 3],
    tau: [f64; 3],
    /// N_P1..3, N_R1..3, N_S1..3 (the Python order), N.
    normals: [f64; 9],
    iterations: u32,
    error: Option<RtError>,
}

const NAN3: [f64; 3] = [f64::NAN; 3];

/// A 3-RPS robot: geometry, bodies, friction, load and (optionally) a trajectory, as read from
/// a config or a preset. Immutable; solvers are built on first use and cached.
#[pyclass(module = "rps3", frozen)]
struct Robot {
    robot: rps3::Robot,
    /// Real-time solvers: coupled, one-pass, frictionless (friction off).
    solvers: [OnceLock<Solver>; 3],
}

impl Robot {
    fn new(robot: rps3::Robot) -> Self {
        Robot {
            robot,
            solvers: Default::default(),
        }
    }

    fn solver(&self, mode: Mode) -> &Solver {
        let (i, coupling, friction) = match mode {
            Mode::Coupled => (0, Coupling::Coupled, true),
            Mode::OnePass => (1, Coupling::OnePass, true),
            Mode::Frictionless => (2, self.robot.friction.coupling, false),
        };
        self.solvers[i].get_or_init(|| {
            let mut r = self.robot.clone();
            r.friction.coupling = coupling;
            Solver::with_options(
                &r,
                Options {
                    friction,
                    reactions: false,
                },
            )
        })
    }

    fn mode(&self, coupling: Option<&str>) -> PyResult<Mode> {
        Ok(match coupling {
            None => match self.robot.friction.coupling {
                Coupling::Coupled => Mode::Coupled,
                Coupling::OnePass => Mode::OnePass,
            },
            Some("coupled") => Mode::Coupled,
            Some("one-pass") => Mode::OnePass,
            Some("none") => Mode::Frictionless,
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "coupling: expected 'coupled', 'one-pass' or 'none', got {other:?}"
                )))
            }
        })
    }
}

/// `(solver, ideal solver, state, optional load) => sample`: the real-time solve (with the
/// config's load, or `load` in its place); on a friction failure the frictionless forces still
/// come from the ideal solver (as the CSV keeps τ_ideal).
fn solve_one(
    sv: &Solver,
    ideal: &Solver,
    st: &State,
    load: Option<&Load>,
    out: &mut Output,
) -> Sample {
    let solve = |s: &Solver, out: &mut Output| match load {
        None => s.solve(st, out),
        Some(w) => s.solve_with_load(st, w, out),
    };
    match solve(sv, out) {
        Ok(()) => {
            let n = &out.normals;
            let mut normals = [0.0; 9];
            normals[..3].copy_from_slice(&n.prismatic);
            normals[3..6].copy_from_slice(&n.revolute);
            normals[6..].copy_from_slice(&n.spherical);
            Sample {
                tau_ideal: out.tau_ideal.into(),
                tau: out.tau.into(),
                normals,
                iterations: out.iterations as u32,
                error: None,
            }
        }
        Err(e) => {
            let tau_ideal = match e {
                RtError::Friction(_) => match solve(ideal, out) {
                    Ok(()) => out.tau_ideal.into(),
                    Err(_) => NAN3,
                },
                _ => NAN3,
            };
            Sample {
                tau_ideal,
                tau: NAN3,
                normals: [f64::NAN; 9],
                iterations: 0,
                error: Some(e),
            }
        }
    }
}

fn state(x: [f64; 3], xd: [f64; 3], xdd: [f64; 3]) -> State {
    State {
        pos: V3::from(x),
        vel: V3::from(xd),
        acc: V3::from(xdd),
    }
}

/// The result of `Robot.inverse` (fields documented in rps3/_rps3.pyi).
#[pyclass(module = "rps3", frozen, get_all)]
struct Inverse {
    tau_ideal: Py<PyAny>,
    tau: Py<PyAny>,
    normals: Py<PyAny>,
    status: Py<PyAny>,
    ok: Py<PyAny>,
    iterations: Py<PyAny>,
    failures: Py<PyDict>,
}

#[pymethods]
impl Inverse {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let status = self.status.bind(py);
        let n_fail = self.failures.bind(py).len();
        Ok(if status.is_instance_of::<PyString>() {
            format!("Inverse(status={})", status.repr()?)
        } else {
            format!(
                "Inverse(samples={}, failed={n_fail})",
                status.len().unwrap_or(0)
            )
        })
    }
}

/// The `status` string of a sample.
fn tag(s: &Sample) -> &'static str {
    s.error.as_ref().map_or("ok", RtError::tag)
}

#[pymethods]
impl Robot {
    /// A built-in robot by name (see `rps3.presets()`).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        preset_list::preset(name).map(Robot::new).ok_or_else(|| {
            ConfigError::new_err(format!(
                "{name}: not a built-in robot; see rps3.presets() (`rps3 presets`)"
            ))
        })
    }

    /// A robot from a TOML config file (`trajectory.file` relative to the file's directory).
    #[staticmethod]
    fn from_toml(path: std::path::PathBuf) -> PyResult<Self> {
        load_config(&path)
            .map(Robot::new)
            .map_err(|e| lib_err(e, ConfigError::new_err))
    }

    /// A robot from TOML text; `name` labels messages, `base_dir` resolves `trajectory.file`.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>", base_dir = None))]
    fn from_toml_str(
        text: &str,
        name: &str,
        base_dir: Option<std::path::PathBuf>,
    ) -> PyResult<Self> {
        let dir = base_dir.unwrap_or_else(|| ".".into());
        parse_config(text, name, Path::new(&dir))
            .map(Robot::new)
            .map_err(|e| lib_err(e, ConfigError::new_err))
    }

    /// The config as TOML text (reads back to the same robot).
    fn to_toml(&self) -> String {
        to_toml(&self.robot)
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> &str {
        &self.robot.name
    }

    /// The task coordinates of X, in order, with their units: the library's
    /// `Robot::task_coordinates` (the trajectory's; without one (x, z, θ) for the paper's family,
    /// else (z, roll, pitch)).
    #[getter]
    fn coordinates(&self) -> Vec<(&'static str, &'static str)> {
        self.robot
            .task_coordinates()
            .0
            .iter()
            .map(|c| (c.name(), if c.is_angle() { "rad" } else { "m" }))
            .collect()
    }

    /// The config's friction coupling, 'coupled' or 'one-pass'.
    #[getter]
    fn coupling(&self) -> &'static str {
        self.robot.friction.coupling.as_str()
    }

    fn __repr__(&self) -> String {
        format!("rps3.Robot({:?})", self.robot.name)
    }

    /// Inverse dynamics by the real-time solver.
    #[pyo3(signature = (X, Xd = None, Xdd = None, coupling = None, raise_on_error = false, threads = None, load = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn inverse<'py>(
        &self,
        py: Python<'py>,
        X: &Bound<'py, PyAny>,
        Xd: Option<&Bound<'py, PyAny>>,
        Xdd: Option<&Bound<'py, PyAny>>,
        coupling: Option<&str>,
        raise_on_error: bool,
        threads: Option<usize>,
        load: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Inverse> {
        let mode = self.mode(coupling)?;
        let pool = match threads {
            None => None,
            Some(0) => return Err(PyValueError::new_err("threads: expected at least 1")),
            Some(k) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(k)
                    .build()
                    .map_err(|e| PyOSError::new_err(format!("threads: {e}")))?,
            ),
        };
        let x = coords("X", X)?;
        let xd = rates("Xd", Xd, &x)?;
        let xdd = rates("Xdd", Xdd, &x)?;
        let loads = loads(load, &x)?;
        let load_of = |i: usize| loads.as_ref().map(|l| &l[if l.len() == 1 { 0 } else { i }]);
        let sv = self.solver(mode);
        let ideal = self.solver(Mode::Frictionless);
        let failures = PyDict::new(py);
        if let Coords::One(x0) = x {
            let st = state(x0, xd.get(0), xdd.get(0));
            let s = solve_one(sv, ideal, &st, load_of(0), &mut Output::default());
            if let Some(e) = &s.error {
                if raise_on_error {
                    return Err(rt_err(e, ""));
                }
                failures.set_item(0, e.to_string())?;
            }
            return Ok(Inverse {
                tau_ideal: PyArray1::from_slice(py, &s.tau_ideal).into_any().unbind(),
                tau: PyArray1::from_slice(py, &s.tau).into_any().unbind(),
                normals: PyArray1::from_slice(py, &s.normals).into_any().unbind(),
                status: PyString::intern(py, tag(&s)).into_any().unbind(),
                ok: s
                    .error
                    .is_none()
                    .into_pyobject(py)?
                    .to_owned()
                    .into_any()
                    .unbind(),
                iterations: s.iterations.into_pyobject(py)?.into_any().unbind(),
                failures: failures.unbind(),
            });
        }
        let n = x.len();
        let states: Vec<State> = (0..n)
            .map(|i| state(x.get(i), xd.get(i), xdd.get(i)))
            .collect();
        drop((x, xd, xdd));
        // The batch: rayon over chunks, the GIL released.
        let samples: Vec<Sample> = py.detach(|| {
            let run = || {
                states
                    .par_chunks(CHUNK)
                    .enumerate()
                    .flat_map_iter(|(k, chunk)| {
                        let mut out = Output::default();
                        chunk
                            .iter()
                            .enumerate()
                            .map(|(j, st)| {
                                solve_one(sv, ideal, st, load_of(k * CHUNK + j), &mut out)
                            })
                            .collect::<Vec<_>>()
                    })
                    .collect()
            };
            match &pool {
                Some(p) => p.install(run),
                None => run(),
            }
        });
        if raise_on_error {
            if let Some((i, e)) = samples
                .iter()
                .enumerate()
                .find_map(|(i, s)| s.error.as_ref().map(|e| (i, e)))
            {
                return Err(rt_err(e, &format!("sample {i}: ")));
            }
        }
        let mut tau_ideal = Array2::<f64>::zeros((n, 3));
        let mut tau = Array2::<f64>::zeros((n, 3));
        let mut normals = Array2::<f64>::zeros((n, 9));
        let mut ok = Vec::with_capacity(n);
        let mut iterations = Vec::with_capacity(n);
        let tags: Vec<(&str, Bound<'py, PyString>)> = [
            "ok",
            "non_finite",
            "leg_length",
            "stroke",
            "singular",
            "no_fixed_point",
            "not_found",
        ]
        .iter()
        .map(|t| (*t, PyString::intern(py, t)))
        .collect();
        let mut status = Vec::with_capacity(n);
        for (i, s) in samples.iter().enumerate() {
            for c in 0..3 {
                tau_ideal[[i, c]] = s.tau_ideal[c];
                tau[[i, c]] = s.tau[c];
            }
            for c in 0..9 {
                normals[[i, c]] = s.normals[c];
            }
            ok.push(s.error.is_none());
            iterations.push(s.iterations);
            let t = tag(s);
            status.push(
                tags.iter()
                    .find(|p| p.0 == t)
                    .map(|p| p.1.clone())
                    .unwrap_or_else(|| PyString::new(py, t)),
            );
            if let Some(e) = &s.error {
                failures.set_item(i, e.to_string())?;
            }
        }
        Ok(Inverse {
            tau_ideal: PyArray2::from_owned_array(py, tau_ideal)
                .into_any()
                .unbind(),
            tau: PyArray2::from_owned_array(py, tau).into_any().unbind(),
            normals: PyArray2::from_owned_array(py, normals).into_any().unbind(),
            status: PyList::new(py, status)?.into_any().unbind(),
            ok: PyArray1::from_vec(py, ok).into_any().unbind(),
            iterations: PyArray1::from_vec(py, iterations).into_any().unbind(),
            failures: failures.unbind(),
        })
    }

    /// Forward kinematics: every assembly mode, or the one nearest `guess`.
    #[pyo3(signature = (q, guess = None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        guess: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let Coords::One(q) = coords("q", q)? else {
            return Err(PyValueError::new_err("q: expected shape (3,)"));
        };
        let q = V3::from(q);
        match guess {
            Some(g) if !g.is_none() => {
                let Coords::One(g) = coords("guess", g)? else {
                    return Err(PyValueError::new_err("guess: expected shape (3,)"));
                };
                let p = mode_near(&self.robot, &q, Pose::new(g[0], g[1], g[2]))
                    .map_err(|e| lib_err(e, UnreachableError::new_err))?;
                Ok(PyArray1::from_slice(py, p.to_vector().as_slice()).into_any())
            }
            _ => {
                let modes = py.detach(|| assembly_modes(&self.robot, &q));
                let mut a = Array2::<f64>::zeros((modes.len(), 3));
                for (i, m) in modes.iter().enumerate() {
                    a[[i, 0]] = m.x;
                    a[[i, 1]] = m.z;
                    a[[i, 2]] = m.theta;
                }
                Ok(PyArray2::from_owned_array(py, a).into_any())
            }
        }
    }

    /// Forward kinematics for any geometry: every real assembly mode with its full pose.
    fn fk_all<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyList>> {
        let Coords::One(q) = coords("q", q)? else {
            return Err(PyValueError::new_err("q: expected shape (3,)"));
        };
        let q = V3::from(q);
        let modes = py
            .detach(|| fk_all(&self.robot, &q))
            .map_err(|e| lib_err(e, UnreachableError::new_err))?;
        let out = PyList::empty(py);
        for m in &modes {
            let d = PyDict::new(py);
            let p = &m.pose;
            let pose = [
                p.position.x,
                p.position.y,
                p.position.z,
                p.roll,
                p.pitch,
                p.yaw,
            ];
            d.set_item("pose", PyArray1::from_slice(py, &pose))?;
            let rot = Array2::from_shape_fn((3, 3), |(i, j)| m.rotation[(i, j)]);
            d.set_item("rotation", PyArray2::from_owned_array(py, rot))?;
            d.set_item("leg_angles", PyArray1::from_slice(py, &m.leg_angles))?;
            let joints = Array2::from_shape_fn((3, 3), |(n, c)| m.joints[n][c]);
            d.set_item("joints", PyArray2::from_owned_array(py, joints))?;
            d.set_item("residual", m.residual)?;
            d.set_item("label", m.label.to_string())?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Singularity diagnostics of one state (the CLI's `check --pose`).
    #[pyo3(signature = (X, Xd = None, Xdd = None))]
    #[allow(non_snake_case)]
    fn check<'py>(
        &self,
        py: Python<'py>,
        X: &Bound<'py, PyAny>,
        Xd: Option<&Bound<'py, PyAny>>,
        Xdd: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x = coords("X", X)?;
        let Coords::One(x0) = x else {
            return Err(PyValueError::new_err(
                "X: check takes one state, shape (3,)",
            ));
        };
        let st = state(
            x0,
            rates("Xd", Xd, &x)?.get(0),
            rates("Xdd", Xdd, &x)?.get(0),
        );
        let r = py.detach(|| analyse(&self.robot, &st));
        let d = PyDict::new(py);
        d.set_item("singular", r.is_singular())?;
        d.set_item("margin", r.margin())?;
        d.set_item("summary", r.summary())?;
        d.set_item("report", r.render())?;
        d.set_item("characteristic_length", r.characteristic_length)?;
        d.set_item("type_i", r.type_i)?;
        let legs = PyDict::new(py);
        legs.set_item("rho", PyArray1::from_iter(py, r.legs.iter().map(|l| l.rho)))?;
        legs.set_item("q", PyArray1::from_iter(py, r.legs.iter().map(|l| l.q)))?;
        legs.set_item("degenerate", r.legs.map(|l| l.degenerate).to_vec())?;
        legs.set_item("out_of_stroke", r.legs.map(|l| l.out_of_stroke).to_vec())?;
        d.set_item("legs", legs)?;
        match &r.type_ii {
            None => d.set_item("type_ii", py.None())?,
            Some(t) => {
                let e = PyDict::new(py);
                e.set_item("singular", t.singular)?;
                e.set_item("cond", t.cond)?;
                e.set_item("det", t.det_nd)?;
                e.set_item(
                    "singular_values",
                    PyArray1::from_slice(py, &t.singular_values),
                )?;
                e.set_item(
                    "null_motion",
                    PyArray1::from_slice(py, t.null_motion.as_slice()),
                )?;
                e.set_item("unbalanced", t.unbalanced)?;
                e.set_item(
                    "concurrency_point",
                    t.concurrency
                        .map(|c| PyArray1::from_slice(py, c.point.as_slice()).into_any())
                        .unwrap_or_else(|| py.None().into_bound(py)),
                )?;
                d.set_item("type_ii", e)?;
            }
        }
        match &r.constraint {
            None => d.set_item("constraint", py.None())?,
            Some(c) => {
                let e = PyDict::new(py);
                e.set_item("singular", c.singular)?;
                e.set_item("rank", c.rank)?;
                e.set_item("ratio", c.ratio)?;
                e.set_item(
                    "singular_values",
                    PyArray1::from_slice(py, &c.singular_values),
                )?;
                d.set_item("constraint", e)?;
            }
        }
        d.set_item("uncontrolled", r.uncontrolled.is_some())?;
        d.set_item("reaction_rank", r.reaction_system.as_ref().map(|s| s.rank))?;
        Ok(d)
    }

    /// The config's trajectory sampled as `simulate` samples it.
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let spec = self.robot.trajectory.as_ref().ok_or_else(|| {
            ConfigError::new_err(format!(
                "{}: key `trajectory`: the robot has no [trajectory]",
                self.robot.name
            ))
        })?;
        let samples = rps3::trajectory::samples(spec);
        let n = samples.len();
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_iter(py, samples.iter().map(|s| s.t)))?;
        for (key, f) in [
            ("X", (|s: &State| s.pos) as fn(&State) -> V3),
            ("Xd", |s: &State| s.vel),
            ("Xdd", |s: &State| s.acc),
        ] {
            let a = Array2::from_shape_fn((n, 3), |(i, c)| f(&samples[i].state)[c]);
            d.set_item(key, PyArray2::from_owned_array(py, a))?;
        }
        Ok(d)
    }

    /// The CLI's `simulate` run in memory: every `timeseries.csv` column and `summary.json`.
    fn simulate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        use rps3::report::{summary::SummaryBuilder, timeseries};
        let robot = &self.robot;
        let (header, rows, summary) = py
            .detach(|| -> rps3::Result<_> {
                // The CLI's stream (rps3::report::outputs::write_stream): the same rows and summary.
                let mut rows: Vec<Vec<String>> = Vec::new();
                let mut builder = SummaryBuilder::new(robot);
                let policy = rps3::simulate::CheckPolicy {
                    every_sample: false,
                };
                let line_of = timeseries::checked_line;
                rps3::simulate::stream(robot, policy, &|| {}, &line_of, &mut |r, line| {
                    builder.push(r);
                    rows.push(line.trim_end().split(',').map(String::from).collect());
                    Ok(())
                })?;
                Ok((timeseries::header(), rows, builder.finish().to_json()))
            })
            .map_err(|e| lib_err(e, Error::new_err))?;
        let d = columns(py, &header, &rows)?;
        d.set_item("summary", json_loads(py, &summary)?)?;
        Ok(d)
    }

    /// The CLI's `forward` run in memory: every `timeseries.csv` column and `summary.json`.
    #[pyo3(signature = (raise_on_error = false))]
    fn forward<'py>(&self, py: Python<'py>, raise_on_error: bool) -> PyResult<Bound<'py, PyDict>> {
        use rps3::report::forward_run;
        let robot = &self.robot;
        if robot.forward.is_none() {
            return Err(ConfigError::new_err(format!(
                "{}: key `forward`: missing: forward dynamics needs a [forward] table",
                robot.name
            )));
        }
        let run = py
            .detach(|| rps3::dynamics::forward_job::run(robot, &|| {}))
            .map_err(run_err)?;
        if let (true, Some((i, e))) = (raise_on_error, &run.failure) {
            // The CLI's message (`rps3 forward`, exit 4).
            let (dur, n) = robot
                .forward
                .as_ref()
                .map_or((0.0, 2), |f| (f.duration, f.samples));
            let ti = dur * *i as f64 / (n.max(2) - 1) as f64;
            let msg = format!("sample {i} (t = {ti:.6} s) not reached: {e}");
            return Err(if e.jamming {
                JammingError::new_err(msg)
            } else {
                infeasible_class(&msg, Error::new_err)(msg)
            });
        }
        // As the CLI: a non-finite value in a row is an error (exit 4 there), not a result.
        forward_run::check_finite(&run).map_err(|e| lib_err(e, Error::new_err))?;
        let rows: Vec<Vec<String>> = run.rows.iter().map(forward_run::row).collect();
        let d = columns(py, &forward_run::header(), &rows)?;
        d.set_item(
            "summary",
            json_loads(py, &forward_run::summary_json(robot, &run))?,
        )?;
        Ok(d)
    }

    /// The CLI's `control` run in memory: every `timeseries.csv` column and `summary.json`.
    #[pyo3(signature = (compare = false, raise_on_error = false))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        compare: bool,
        raise_on_error: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        use rps3::report::{control_csv, control_summary};
        let robot = &self.robot;
        let spec = robot.control.clone().unwrap_or_default();
        let session = py
            .detach(|| -> rps3::Result<_> {
                let mut plant = rps3::control::plant_for(robot)?;
                rps3::control::run_session(robot, &spec, &robot.name, compare, plant.as_mut())
            })
            .map_err(run_err)?;
        if let (true, Some(f)) = (raise_on_error, session.failure()) {
            return Err(infeasible_class(&f, Error::new_err)(f));
        }
        let table = |rows: &[rps3::control::Row]| -> Vec<Vec<String>> {
            rows.iter().map(control_csv::cells).collect()
        };
        let header = control_csv::header();
        let d = columns(py, &header, &table(&session.main().rows))?;
        if compare {
            let laws = PyDict::new(py);
            for r in &session.runs {
                laws.set_item(r.law.as_str(), columns(py, &header, &table(&r.rows))?)?;
            }
            d.set_item("laws", laws)?;
        }
        d.set_item(
            "summary",
            json_loads(
                py,
                &control_summary::to_json(&session, &robot.name, compare),
            )?,
        )?;
        Ok(d)
    }

    /// The CLI's `identify` in memory (docs/model.md §13): the friction per joint class (and
    /// with `params="friction+payload"` the platform mass and COM) from measured drive inputs
    /// and forces, the GIL released. `t` is the (N,) sample times (s), `q` the (N, 3) leg
    /// displacements (m), `tau` the (N, 3) drive forces (N); or `t` is a measurement CSV path
    /// and `q`, `tau` are omitted. Returns the keys of `identification.json` plus
    /// `identified_toml`, `robot` (the identified model), `table` and the samples used.
    #[pyo3(signature = (
        t, q = None, tau = None, *, params = "friction",
        window = rps3::identify::filter::DEFAULT_WINDOW_S,
        order = rps3::identify::filter::DEFAULT_ORDER,
        reversal_fraction = rps3::identify::prepare::REVERSAL_FRACTION,
        guess = None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn identify<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: Option<&Bound<'py, PyAny>>,
        tau: Option<&Bound<'py, PyAny>>,
        params: &str,
        window: f64,
        order: usize,
        reversal_fraction: f64,
        guess: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use rps3::identify::{identify, read_measurements, Measurements, ParamSet, Prepare};
        use rps3::report::identification;
        let set = ParamSet::parse(params).ok_or_else(|| {
            PyValueError::new_err(format!(
                "params: expected 'friction' or 'friction+payload', got {params:?}"
            ))
        })?;
        let guess = match guess.filter(|g| !g.is_none()) {
            None => None,
            Some(g) => match coords("guess", g)? {
                Coords::One(g) => Some(Pose::new(g[0], g[1], g[2])),
                Coords::Many(_) => {
                    return Err(PyValueError::new_err("guess: expected shape (3,)"));
                }
            },
        };
        let path = t.is_instance(&py.import("os")?.getattr("PathLike")?)?
            || t.is_instance_of::<PyString>();
        let given = |a: Option<&Bound<'py, PyAny>>| a.is_some_and(|a| !a.is_none());
        let meas = if path {
            if given(q) || given(tau) {
                return Err(PyValueError::new_err(
                    "q, tau: give either a measurement CSV path or the arrays t, q, tau",
                ));
            }
            let p: std::path::PathBuf = t.extract()?;
            py.detach(|| read_measurements(&p))
                .map_err(|e| lib_err(e, Error::new_err))?
        } else {
            let (Some(q), Some(tau)) = (q.filter(|a| !a.is_none()), tau.filter(|a| !a.is_none()))
            else {
                return Err(PyValueError::new_err(
                    "q, tau: required with the array t (shapes (N,), (N, 3), (N, 3)); or pass a \
                     measurement CSV path as t",
                ));
            };
            let t = samples_1d("t", t)?;
            let rows_of = |name: &str, a: &Bound<'py, PyAny>| -> PyResult<Vec<V3>> {
                match rows::<3>(name, a)? {
                    Rows::Many(v) if v.len() == t.len() => {
                        Ok(v.into_iter().map(V3::from).collect())
                    }
                    r => Err(PyValueError::new_err(format!(
                        "{name}: expected shape ({}, 3) to match t's ({},), got {}",
                        t.len(),
                        t.len(),
                        r.shape()
                    ))),
                }
            };
            Measurements {
                file: MEASURED_ARRAYS.to_string(),
                q: rows_of("q", q)?,
                tau: rows_of("tau", tau)?,
                t,
            }
        };
        let settings = Prepare {
            window_s: window,
            order,
            reversal_fraction,
            guess,
        };
        let robot = &self.robot;
        let (prep, id) = py
            .detach(|| identify(robot, &meas, &settings, set))
            .map_err(|e| lib_err(e, |m| infeasible_class(&m, IdentificationError::new_err)(m)))?;
        let d = json_loads(py, &identification::to_json(&prep, &id))?.cast_into::<PyDict>()?;
        d.set_item(
            "identified_toml",
            identification::identified_toml(robot, &id),
        )?;
        d.set_item("table", identification::table(&prep, &id))?;
        d.set_item("t_used", PyArray1::from_slice(py, &prep.t))?;
        let n = prep.t.len();
        let arr = |f: &dyn Fn(usize) -> V3| Array2::from_shape_fn((n, 3), |(i, c)| f(i)[c]);
        for (key, a) in [
            ("X", arr(&|i| prep.states[i].pos)),
            ("Xd", arr(&|i| prep.states[i].vel)),
            ("Xdd", arr(&|i| prep.states[i].acc)),
            ("tau_measured", arr(&|i| prep.tau[i])),
            ("tau_model", arr(&|i| id.tau_model[i])),
        ] {
            d.set_item(key, PyArray2::from_owned_array(py, a))?;
        }
        d.set_item("robot", Py::new(py, Robot::new(id.robot))?)?;
        Ok(d)
    }
}

/// The name measurement arrays go by in `identify`'s messages (the CLI names the file).
const MEASURED_ARRAYS: &str = "measurements (t, q, tau arrays)";

/// `(name, object) => values`: a float64 (N,) numpy array (any strides) or a sequence of
/// numbers. Another dtype is a `TypeError`, another shape a `ValueError`, naming the argument.
fn samples_1d(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        if !arr.dtype().is_equiv_to(&numpy::dtype::<f64>(obj.py())) {
            return Err(PyTypeError::new_err(format!(
                "{name}: expected a float64 array, got dtype {} (convert with np.asarray({name}, dtype=float))",
                arr.dtype()
            )));
        }
        if arr.ndim() != 1 {
            return Err(PyValueError::new_err(format!(
                "{name}: expected shape (N,), got {:?}",
                arr.shape()
            )));
        }
        let arr = arr.cast::<PyArray1<f64>>()?.readonly();
        return Ok(arr.as_array().to_vec());
    }
    if obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected a float64 array or a sequence of numbers, got str"
        )));
    }
    obj.extract::<Vec<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name}: expected a float64 array of shape (N,) or a sequence of numbers, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })
}

/// `(header, rows of CSV cells) => {column name: float64 (N,) array, NaN for an empty cell}`;
/// a column with any non-numeric cell (e.g. `status`) becomes a list of str. The numbers are
/// parsed from the CSV text, so they equal what the CLI writes bit for bit.
fn columns<'py>(
    py: Python<'py>,
    header: &[String],
    rows: &[Vec<String>],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (c, name) in header.iter().enumerate() {
        let cells: Vec<&str> = rows
            .iter()
            .map(|r| r.get(c).map_or("", String::as_str))
            .collect();
        let nums: Option<Vec<f64>> = cells
            .iter()
            .map(|v| {
                if v.is_empty() {
                    Some(f64::NAN)
                } else {
                    v.parse().ok()
                }
            })
            .collect();
        match nums {
            Some(v) => d.set_item(name, PyArray1::from_vec(py, v))?,
            None => d.set_item(name, cells)?,
        }
    }
    Ok(d)
}

/// JSON text => the Python object (`json.loads`).
fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// `rps3.presets()`: the built-in robots as (name, description) pairs.
#[pyfunction(name = "presets")]
fn list_presets() -> Vec<(&'static str, &'static str)> {
    preset_list::PRESETS.to_vec()
}

#[pymodule]
fn _rps3(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("SingularError", py.get_type::<SingularError>())?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add("JammingError", py.get_type::<JammingError>())?;
    m.add("IdentificationError", py.get_type::<IdentificationError>())?;
    m.add_class::<Robot>()?;
    m.add_class::<Inverse>()?;
    m.add_function(wrap_pyfunction!(list_presets, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
