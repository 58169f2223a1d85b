//! The `rps3` command line (docs/interface.md), a thin layer over the library.
//!
//! Exit codes: 0 success; 2 bad command line (clap usage errors, and a malformed `--pose`
//! value, rejected by clap's value parser before any command runs); 3 invalid input file or
//! unknown preset ([`rps3::Error::Config`]); 4 infeasible request; 1 failure writing output.

pub mod bench;
pub mod check;
pub mod control;
pub mod excite;
pub mod fk;
pub mod forward;
pub mod identify;
pub mod presets;
pub mod reproduce;
pub mod simulate;

use clap::{Args, Parser, Subcommand};
use rps3::kinematics::{Coordinate, TaskCoordinates};
use rps3::nalgebra::Vector3;
use rps3::report::out_dir::OutDir;
use rps3::{Error, Pose, Result};
use std::io::Write;
use std::path::PathBuf;

/// Kinematics and dynamics of 3-RPS parallel robots with load-dependent friction in every
/// joint (Zhang et al. 2018). SI units everywhere (m, kg, s, N, rad); `--pose` takes θ in degrees.
#[derive(Debug, Parser)]
#[command(name = "rps3", version, propagate_version = true)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate a robot: mobility (screw rank) and a singularity report at `--pose` or at every
    /// trajectory sample; exit 0 if regular, 4 if singular.
    Check(CheckArgs),
    /// Run the config's trajectory: kinematics, ideal and friction drive forces, reactions,
    /// energy audit; writes DIR/timeseries.csv, DIR/summary.json, DIR/drive_forces.svg.
    ///
    /// Harmonic trajectories are sampled at t_i = i·duration/(samples − 1) with exact
    /// derivatives. A `trajectory.file` CSV (columns t,x,z,theta in s, m, m, rad) keeps the
    /// file's samples; velocities and accelerations are the derivatives of the polynomial
    /// through the 5 nearest samples (centred; the first/last five at the ends; any grid
    /// spacing): 4th order in velocity, 3rd order in acceleration at the ends and on
    /// non-uniform grids, 4th order inside a uniform grid. Write poses with full precision.
    Simulate(SimulateArgs),
    /// Reproduce the paper's case (docs/model.md §8): evidence that it is singular, then the regular
    /// variants, with the paper's figures side by side.
    Reproduce(ReproduceArgs),
    /// List the built-in robots.
    Presets,
    /// Print a built-in robot as a commented config file (unknown name: exit 3).
    Preset(PresetArgs),
    /// Forward kinematics: every real assembly mode for the drive inputs q (m, displacements
    /// from the zero lengths), on both sides of the base plane; exit 4 if there is none.
    Fk(FkArgs),
    /// Time the per-sample pipeline.
    Bench(BenchArgs),
    /// Estimate the friction coefficients per joint class (and optionally the payload) from
    /// measured leg displacements and drive forces (docs/model.md §13): forward kinematics along
    /// the samples, Savitzky–Golay rates, one-pass least squares then Levenberg–Marquardt on the
    /// coupled model. Writes DIR/identification.json, DIR/identified.toml, DIR/identification.svg.
    Identify(IdentifyArgs),
    /// Design an exciting trajectory for `identify` (docs/model.md §13): a Fourier series in the
    /// task coordinates optimised (Nelder–Mead) for a low cond of the scaled coupled
    /// identification Jacobian within the strokes and a singularity margin. Writes
    /// DIR/excitation.csv (a pose file) and DIR/excitation.json (cond, margins, record).
    Excite(ExciteArgs),
    /// Only load and validate a config file (or preset); prints a one-line summary, exit 0 or 3.
    Validate(ValidateArgs),
    /// Closed-loop control with friction compensation (docs/model.md §12): a discrete PD +
    /// feedforward controller at `[control] rate` (zero-order hold) on the simulated robot (the
    /// config with its `[plant]` overrides), tracking `[trajectory]`. Writes
    /// DIR/timeseries.csv (one row per controller period), DIR/summary.json,
    /// DIR/tracking_error.svg; prints a table. Unstable gains: exit 3; a failing run: exit 4
    /// after writing its rows.
    Control(ControlArgs),
    /// Forward dynamics with load-dependent stick–slip friction (docs/model.md §11): integrate
    /// the robot under the `[forward]` drive forces (the inverse model along `[trajectory]`,
    /// constant, or a CSV file) from the trajectory's or an explicit start. Writes
    /// DIR/timeseries.csv (simulate's columns with τ the applied forces, stuck flags per joint,
    /// energy balance), DIR/forward.svg, DIR/summary.json (stick/slip events, energy drift,
    /// steps, wall time). Leaving the stroke or the workspace, a singularity or jamming stops
    /// the run: exit 4 after writing the rows computed.
    Forward(ForwardArgs),
}

/// Figure options shared by every command that draws figures.
#[derive(Debug, Args)]
pub struct FigureArgs {
    /// Also write every figure as PNG beside its SVG (NAME.png, 3 pixels per SVG pixel: 1440 px
    /// wide for a single-column figure; text in the DejaVu Sans font shipped with rps3).
    #[arg(long)]
    pub png: bool,
}

/// `path, figure options => OutDir` checked, created, locked and cleaned
/// ([`rps3::report::out_dir::OutDir::open`]), rendering PNGs when `--png` is given.
pub fn open_out(path: &std::path::Path, figures: &FigureArgs) -> Result<OutDir> {
    let mut out = OutDir::open(path)?;
    if figures.png {
        out.set_rasterizer(Some(rps3::report::plot::png::svg_to_png));
    }
    Ok(out)
}

/// `rps3 forward` arguments.
#[derive(Debug, Args)]
pub struct ForwardArgs {
    /// Config file with a `[forward]` table, or a built-in robot name.
    #[arg(long, value_name = "FILE")]
    pub config: String,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
    /// Figure formats.
    #[command(flatten)]
    pub figures: FigureArgs,
}

/// `rps3 control` arguments.
#[derive(Debug, Args)]
pub struct ControlArgs {
    /// Config file, or a built-in robot name (see `rps3 presets`); `[control]` defaults apply
    /// when the file has none.
    #[arg(long, value_name = "FILE")]
    pub config: String,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
    /// Figure formats.
    #[command(flatten)]
    pub figures: FigureArgs,
    /// Run every feedforward (none, ideal, one-pass, coupled, computed-torque) from the same
    /// start on the same plant; summary.json gains `compare`.
    #[arg(long)]
    pub compare: bool,
}

/// `rps3 check` arguments.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Config file, or a built-in robot name (see `rps3 presets`).
    #[arg(long, value_name = "FILE")]
    pub config: String,
    /// A single pose, at rest: the robot's three task coordinates by name, "name=value,..."
    /// with names x, y, z, roll, pitch, yaw, theta (θ = π/2 − pitch), lengths in m and angles in
    /// rad unless suffixed "deg" (e.g. "z=0.45,roll=2deg,pitch=-3deg" for a robot driven in
    /// z, roll, pitch; "x=0,z=0.51,theta=65deg" or "x=0,z=0.51,pitch=25deg" for the paper's
    /// family; "rad" may be written), or for the paper's family "x,z,theta_deg" (x and z in m, θ in
    /// degrees, or with an explicit unit: "0,0.51,65deg", "0,0.51,1.134rad"). The
    /// task coordinates are those of the config's [trajectory] (without one: x, z, θ when every
    /// revolute axis is ŷ, else z, roll, pitch); the parasitic ones are solved from the
    /// trajectory's guess (default 0). A malformed value is a usage error, exit 2; names that
    /// are not the robot's task coordinates, exit 2 too. Without it, every trajectory sample is
    /// checked.
    #[arg(long, value_name = "POSE", value_parser = pose_value, allow_hyphen_values = true)]
    pub pose: Option<String>,
}

/// `rps3 simulate` arguments.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Config file, or a built-in robot name (see `rps3 presets`).
    #[arg(long, value_name = "FILE")]
    pub config: String,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Figure formats.
    #[command(flatten)]
    pub figures: FigureArgs,
    /// Cross-check every sample against the dense 42 × 42 reference path and Lagrange's
    /// equations (≈ 0.25 ms per sample). Default: 1001 evenly spaced samples and every sample
    /// the real-time path refuses; the others take the real-time path (≈ 1 µs).
    #[arg(long)]
    pub check_all: bool,
}

/// `rps3 reproduce` arguments.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory for the report (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Figure formats.
    #[command(flatten)]
    pub figures: FigureArgs,
}

/// `rps3 preset` arguments.
#[derive(Debug, Args)]
pub struct PresetArgs {
    /// Built-in robot name (see `rps3 presets`).
    pub name: String,
}

/// `rps3 fk` arguments.
#[derive(Debug, Args)]
pub struct FkArgs {
    /// Config file, or a built-in robot name (see `rps3 presets`).
    #[arg(long, value_name = "FILE")]
    pub config: String,
    /// Drive inputs "q1,q2,q3" in m (leg length ρ_n = L_n + q_n); a bad value is a usage error
    /// (exit 2).
    #[arg(long, value_name = "Q1,Q2,Q3", value_parser = fk::q_value, allow_hyphen_values = true)]
    pub q: String,
    /// Print the modes as one JSON object `{"modes": [{"position", "rotation", "residual",
    /// "coordinates", "label", ...}]}`.
    #[arg(long)]
    pub json: bool,
}

/// `rps3 bench` arguments.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Config file or built-in robot name; default chosen by the bench command.
    #[arg(long, value_name = "FILE")]
    pub config: Option<String>,
    /// Print the timings as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `rps3 identify` arguments.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// Config file, or a built-in robot name: the nominal model (its coupling is the model fitted).
    #[arg(long, value_name = "FILE")]
    pub config: String,
    /// Measurement CSV: header with t,q1,q2,q3,tau_1,tau_2,tau_3 (s, m, N), uniform t.
    #[arg(long, value_name = "MEAS.csv")]
    pub data: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Figure formats.
    #[command(flatten)]
    pub figures: FigureArgs,
    /// What to estimate: the six friction coefficients, or those plus the platform mass and COM.
    #[arg(long, default_value = "friction", value_parser = ["friction", "friction+payload"])]
    pub params: String,
    /// Savitzky–Golay window duration 2mΔt, s (the first and last m samples are dropped).
    #[arg(long, default_value_t = rps3::identify::filter::DEFAULT_WINDOW_S)]
    pub window: f64,
    /// Savitzky–Golay polynomial degree.
    #[arg(long, default_value_t = rps3::identify::filter::DEFAULT_ORDER)]
    pub order: usize,
    /// A sample is dropped when a joint's sliding speed is below this fraction of its RMS speed.
    #[arg(long, default_value_t = rps3::identify::prepare::REVERSAL_FRACTION)]
    pub reversal_fraction: f64,
}

/// `rps3 excite` arguments.
#[derive(Debug, Args)]
pub struct ExciteArgs {
    /// Config file, or a built-in robot name: the nominal model; the centre of its
    /// [trajectory] is the centre of the excitation.
    #[arg(long, value_name = "FILE")]
    pub config: String,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Harmonics N of the Fourier series (1 … 10).
    #[arg(long, default_value_t = 3)]
    pub harmonics: usize,
    /// Base frequency f₀, Hz (the period 1/f₀ is the motion's period).
    #[arg(long, default_value_t = 0.5)]
    pub base_frequency: f64,
    /// Periods written to excitation.csv.
    #[arg(long, default_value_t = 5)]
    pub periods: usize,
    /// Output rate, Hz (≥ 1000).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Samples per period at which the objective's Jacobian is evaluated.
    #[arg(long, default_value_t = 100)]
    pub grid: usize,
    /// Evaluation budget of the optimiser.
    #[arg(long, default_value_t = 400)]
    pub evaluations: usize,
    /// Fraction of the stroke range kept free at each end.
    #[arg(long, default_value_t = 0.05)]
    pub stroke_margin: f64,
    /// Singularity margin: the largest cond(J̃_q) allowed along the motion.
    #[arg(long, default_value_t = 100.0)]
    pub max_jq_cond: f64,
    /// The Savitzky–Golay window `identify` will use, s (its `--window`): the design keeps the
    /// filter's bias within --max-filter-bias.
    #[arg(long, default_value_t = rps3::identify::filter::DEFAULT_WINDOW_S)]
    pub window: f64,
    /// The filter's polynomial order (`identify --order`).
    #[arg(long, default_value_t = rps3::identify::filter::DEFAULT_ORDER)]
    pub order: usize,
    /// Largest RMS force error, N, that the filter's bias may leave in the span of the
    /// identification Jacobian (docs/model.md §13; inf: no limit).
    #[arg(long, default_value_t = rps3::identify::excite::MAX_FILTER_BIAS)]
    pub max_filter_bias: f64,
    /// The parameters whose Jacobian is conditioned.
    #[arg(long, default_value = "friction", value_parser = ["friction", "friction+payload"])]
    pub params: String,
}

/// `rps3 validate` arguments.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Config file, or a built-in robot name (see `rps3 presets`).
    #[arg(long, value_name = "FILE")]
    pub config: String,
}

/// Parse the command line and run the command. argv => exit code. Usage errors (and `--help`,
/// `--version`) exit from inside clap with 2 (0).
pub fn run() -> Result<i32> {
    let cli = Cli::parse();
    dispatch(&cli.command)
}

/// Run one parsed command. command => exit code.
pub fn dispatch(command: &Command) -> Result<i32> {
    match command {
        Command::Check(a) => check::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Presets => presets::list(),
        Command::Preset(a) => presets::show(a),
        Command::Fk(a) => fk::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Identify(a) => identify::run(a),
        Command::Excite(a) => excite::run(a),
        Command::Validate(a) => validate(a),
        Command::Control(a) => control::run(a),
        Command::Forward(a) => forward::run(a),
    }
}

/// `rps3 validate`: load the robot (file or preset) and print a summary. args => 0, or the
/// config error (exit 3).
fn validate(args: &ValidateArgs) -> Result<i32> {
    let r = rps3::model::config::load_robot(&args.config)?;
    let traj = match &r.trajectory {
        None => "no trajectory".to_string(),
        Some(t) => format!("trajectory {} samples over {} s", t.samples, t.duration),
    };
    print(&format!(
        "ok: {}: robot `{}`, {traj}\n",
        args.config, r.name
    ))?;
    Ok(0)
}

/// A pose from "x,z,theta_deg" (x, z in m; θ in degrees, converted to rad; or with an explicit
/// unit, "65deg" or "1.134rad"). text => Pose.
/// Errors (wrong count, not a finite number) are [`Error::Config`] naming `--pose`; on the
/// command line they are caught earlier by clap (exit 2).
pub fn parse_pose(s: &str) -> Result<Pose> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = |reason: String| Error::config("command line", "--pose", reason);
    if s.contains('=') {
        return parse_named_pose(&parts).map_err(bad);
    }
    if parts.len() != 3 {
        return Err(bad(format!(
            "expected three comma-separated numbers x,z,theta_deg (m, m, degrees), found {} in {s:?}",
            parts.len()
        )));
    }
    let mut v = [0.0; 3];
    for (i, (p, what)) in parts.iter().zip(["x", "z", "theta_deg"]).enumerate() {
        // θ takes an explicit unit: "65deg" or "1.134rad" (a plain number is degrees).
        let (num, deg) = match (i, p.strip_suffix("deg"), p.strip_suffix("rad")) {
            (2, Some(n), _) => (n.trim(), true),
            (2, None, Some(n)) => (n.trim(), false),
            (2, None, None) => (*p, true),
            _ => (*p, false),
        };
        v[i] = match num.parse::<f64>() {
            Ok(x) if x.is_finite() && deg => x.to_radians(),
            Ok(x) if x.is_finite() => x,
            _ => return Err(bad(format!("{what}: not a finite number: {p:?}"))),
        };
    }
    Ok(Pose::new(v[0], v[1], v[2]))
}

/// The named form of `--pose` ("x=0,z=0.51,theta=65deg"): each part `name=value` with a
/// name of [`Coordinate`], lengths in m, angles in rad or with the suffix `deg`; each name at
/// most once (θ and pitch count as one); exactly three. parts => (coordinate, value) pairs
/// (angles in rad), or the reason.
fn parse_named(parts: &[&str]) -> std::result::Result<Vec<(Coordinate, f64)>, String> {
    let mut vals: Vec<(Coordinate, f64)> = Vec::new();
    for p in parts {
        let Some((name, value)) = p.split_once('=') else {
            return Err(format!("{p:?}: expected name=value"));
        };
        let name = name.trim();
        let c = Coordinate::from_name(name).ok_or_else(|| {
            format!("unknown coordinate {name:?} (expected x, y, z, roll, pitch, yaw or theta)")
        })?;
        let value = value.trim();
        let (num, deg) = match (value.strip_suffix("deg"), value.strip_suffix("rad")) {
            (Some(n), _) if c.is_angle() => (n.trim(), true),
            (None, Some(n)) if c.is_angle() => (n.trim(), false),
            (Some(_), _) | (None, Some(_)) => {
                return Err(format!("{name}: a length (m) takes no angle unit"))
            }
            (None, None) => (value, false),
        };
        let v = match num.parse::<f64>() {
            Ok(x) if x.is_finite() => {
                if deg {
                    x.to_radians()
                } else {
                    x
                }
            }
            _ => return Err(format!("{name}: not a finite number: {value:?}")),
        };
        if vals.iter().any(|(k, _)| k.map().0 == c.map().0) {
            return Err(format!(
                "{name} given twice (theta and pitch are the same coordinate)"
            ));
        }
        vals.push((c, v));
    }
    if vals.len() != 3 {
        return Err(format!(
            "three task coordinates expected (name=value,name=value,name=value), found {}",
            vals.len()
        ));
    }
    Ok(vals)
}

/// The named form for the paper's family: exactly x, z and θ (or pitch = π/2 − θ).
fn parse_named_pose(parts: &[&str]) -> std::result::Result<Pose, String> {
    let vals = parse_named(parts)?;
    let v = named_in(&vals, TaskCoordinates::PAPER)?;
    Ok(Pose::new(v[0], v[1], v[2]))
}

/// `(named values, task coordinates) => X` in the task's order: the names must be the task's
/// three coordinates (θ for pitch or pitch for θ converted: θ = π/2 − pitch).
fn named_in(
    vals: &[(Coordinate, f64)],
    task: TaskCoordinates,
) -> std::result::Result<Vector3<f64>, String> {
    let mut x = Vector3::zeros();
    for (i, c) in task.0.iter().enumerate() {
        let (k, s, o) = c.map();
        let Some((given, v)) = vals.iter().find(|(g, _)| g.map().0 == k) else {
            return Err(format!(
                "the task coordinates of this robot are {}; found {}",
                task.names().replace(',', ", "),
                vals.iter()
                    .map(|(c, _)| c.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        };
        // Value of pose coordinate p_k, then of the task coordinate c: c = (p_k − o)/s.
        let (kg, sg, og) = given.map();
        debug_assert_eq!(kg, k);
        let pk = og + sg * v;
        x[i] = (pk - o) * s;
    }
    Ok(x)
}

/// `--pose` for a robot with task coordinates `task` => X (m, rad) in the task's order: the
/// named form (any robot), or the positional "x,z,theta_deg" (the paper's task coordinates
/// only). Errors ([`Error::Config`] naming `--pose`; `check` reports them as a usage error,
/// exit 2) say which coordinates the robot takes.
pub fn parse_task_pose(s: &str, task: TaskCoordinates) -> Result<Vector3<f64>> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = |reason: String| Error::config("command line", "--pose", reason);
    if s.contains('=') {
        let vals = parse_named(&parts).map_err(bad)?;
        return named_in(&vals, task).map_err(bad);
    }
    if !task.is_paper() {
        return Err(bad(format!(
            "this robot's task coordinates are {}: give them by name, e.g. --pose {}",
            task.names().replace(',', ", "),
            task.0
                .iter()
                .map(|c| format!("{}={}", c.name(), if c.is_angle() { "0deg" } else { "0.0" }))
                .collect::<Vec<_>>()
                .join(",")
        )));
    }
    parse_pose(s).map(|p| p.to_vector())
}

/// clap value parser for `--pose`: keeps the text, rejects what is malformed for every robot
/// (the positional form as [`parse_pose`]; the named form as [`parse_named`]); whether the
/// names are the robot's task coordinates is checked once the config is read.
fn pose_value(s: &str) -> std::result::Result<String, String> {
    if s.contains('=') {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        return parse_named(&parts).map(|_| s.to_string());
    }
    match parse_pose(s) {
        Ok(_) => Ok(s.to_string()),
        Err(Error::Config { reason, .. }) => Err(reason),
        Err(e) => Err(e.to_string()),
    }
}

/// Write `text` to stderr, ignoring every failure (a closed or full stderr must not turn a
/// result into a panic or change the exit code).
pub fn eprint(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes()).and_then(|_| err.flush());
}

/// Write `text` to stdout. A closed pipe (e.g. `| head`) is not an error; other write
/// failures are [`Error::Output`] (exit 1).
pub fn print(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Error::output("stdout", e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn pose_parsing() {
        let p = parse_pose(" 0.01, 0.5 ,65").unwrap();
        assert_eq!((p.x, p.z), (0.01, 0.5));
        assert!((p.theta - 65f64.to_radians()).abs() < 1e-15);
        let p = parse_pose("-0.01,0.5,90").unwrap();
        assert!((p.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        // Explicit units on θ: degrees or radians.
        let p = parse_pose("0.01,0.5,65deg").unwrap();
        assert!((p.theta - 65f64.to_radians()).abs() < 1e-15);
        let p = parse_pose("0.01,0.5, 1.134rad").unwrap();
        assert_eq!(p.theta, 1.134);
        let p = parse_pose("x=0,z=0.5,theta=1.134rad").unwrap();
        assert_eq!(p.theta, 1.134);
        for bad in [
            "",
            "1,2",
            "1,2,3,4",
            "a,2,3",
            "1,nan,3",
            "1,2,inf",
            "1deg,2,3",
            "1,2,3grad",
            "x=0rad,z=0.5,theta=1",
        ] {
            assert!(
                matches!(parse_pose(bad), Err(Error::Config { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn bad_pose_is_a_usage_error() {
        let e =
            Cli::try_parse_from(["rps3", "check", "--config", "x", "--pose", "1,2"]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let ok = Cli::try_parse_from(["rps3", "check", "--config", "x", "--pose", "-0.01,0.5,65"])
            .unwrap();
        match ok.command {
            Command::Check(a) => assert_eq!(a.pose.as_deref(), Some("-0.01,0.5,65")),
            other => panic!("{other:?}"),
        }
    }
}
