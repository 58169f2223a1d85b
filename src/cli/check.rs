//! `rps3 check --config FILE [--pose x,z,theta_deg]` (docs/interface.md; docs/model.md §4).
//!
//! Loads the robot (file or preset), then reports mobility (constraint rank, freedoms, ξ*) and
//! singularities ([`rps3::statics::singularity::analyse`]) at the pose (at rest: Ẋ = Ẍ = 0;
//! x, z in m, θ in degrees) or at every trajectory sample, worst first: the worst
//! [`SHOWN_IN_FULL`] samples in full, then a one-line summary of the rest.
//!
//! Exit codes: 0 when every analysed state is regular; 4 when any is singular or unreachable
//! (the report is still printed on stdout; stderr names the worst sample and its measures);
//! 3 for a bad config, or no trajectory and no `--pose`.

use super::{parse_task_pose, print, CheckArgs};
use rayon::prelude::*;
use rps3::kinematics::State;
use rps3::model::config::load_robot;
use rps3::statics::singularity::{analyse, analyse_from, worst_first, SingularityReport};
use rps3::{Error, Result};
use std::fmt::Write as _;

/// How many of the worst trajectory samples are printed in full.
pub const SHOWN_IN_FULL: usize = 3;

/// `rps3 check`: args => exit code (0 regular), or [`Error::Infeasible`] (exit 4) when singular.
pub fn run(args: &CheckArgs) -> Result<i32> {
    let robot = load_robot(&args.config)?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "robot `{}` ({}), L_c = {:.6} m",
        robot.name,
        args.config,
        robot.geometry.characteristic_length()
    );
    let (times, reports): (Vec<Option<f64>>, Vec<SingularityReport>) = match &args.pose {
        Some(text) => {
            // Names that are not this robot's task coordinates are a bad command line (exit 2),
            // known only once the config is read.
            let x = match parse_task_pose(text, robot.task_coordinates()) {
                Ok(x) => x,
                Err(e) => {
                    super::eprint(&format!("error: {e}\n"));
                    return Ok(2);
                }
            };
            // Well-formed but not meant as given (a unit mix-up): exit 3.
            if let Some(why) = implausible_pose(&robot, text, &x) {
                return Err(Error::config("command line", "--pose", why));
            }
            let _ = writeln!(
                out,
                "check at --pose {text} (at rest; task coordinates {})",
                robot.task_coordinates().names()
            );
            let st = State {
                pos: x,
                vel: rps3::nalgebra::Vector3::zeros(),
                acc: rps3::nalgebra::Vector3::zeros(),
            };
            (vec![None], vec![analyse(&robot, &st)])
        }
        None => {
            let spec = robot.trajectory.as_ref().ok_or_else(|| {
                Error::config(
                    args.config.clone(),
                    "trajectory",
                    format!(
                        "no [trajectory] to check; give one or use --pose with the task coordinates \
                         by name ({}), or for the paper's family --pose x,z,theta_deg",
                        robot.task_coordinates().names()
                    ),
                )
            })?;
            let samples = rps3::trajectory::samples(spec);
            if samples.is_empty() {
                return Err(Error::config(
                    args.config.clone(),
                    "trajectory",
                    "the trajectory has no samples",
                ));
            }
            let _ = writeln!(
                out,
                "check at every trajectory sample ({} samples, {} s), worst first",
                samples.len(),
                spec.duration
            );
            // General geometry: the parasitic solve continued along the samples (a failed
            // sample starts from the last good one and reports its own failure).
            let (guesses, _) =
                rps3::trajectory::parasitic_starts(&robot, &samples, robot.parasitic_guess());
            let reports: Vec<SingularityReport> = samples
                .par_iter()
                .zip(guesses.par_iter())
                .map(|(s, g)| analyse_from(&robot, &s.state, *g))
                .collect();
            (samples.iter().map(|s| Some(s.t)).collect(), reports)
        }
    };
    let order = worst_first(&reports);
    let label = |i: usize| match times[i] {
        Some(t) => format!("t = {t:.6} s"),
        None => "pose".to_string(),
    };
    for &i in order.iter().take(SHOWN_IN_FULL) {
        let _ = writeln!(out, "\n[{}] {}", label(i), verdict(&reports[i]));
        out.push_str(&reports[i].render());
    }
    let rest = &order[order.len().min(SHOWN_IN_FULL)..];
    if !rest.is_empty() {
        let _ = writeln!(
            out,
            "\nother {} samples: {}",
            rest.len(),
            summarise(&reports, rest)
        );
    }
    let singular: Vec<usize> = (0..reports.len())
        .filter(|&i| reports[i].is_singular())
        .collect();
    let _ = writeln!(
        out,
        "\nresult: {} of {} analysed states singular",
        singular.len(),
        reports.len()
    );
    print(&out)?;
    if singular.is_empty() {
        return Ok(0);
    }
    let w = order[0];
    Err(Error::Infeasible(format!(
        "singular configuration at {} of {} states; worst at {}: {}",
        singular.len(),
        reports.len(),
        label(w),
        reports[w].summary()
    )))
}

/// `(robot, --pose text, X) => why the values cannot be meant as given`, or `None`
/// (docs/interface.md `--pose`): a length beyond 10·L_c (m: most likely an angle or
/// millimetres), roll or pitch beyond ±π/2 (θ = π/2 − pitch outside [0, π]) or yaw beyond ±π
/// (most likely degrees without the `deg` suffix), or a positional θ written as a plain number
/// below 2π (degrees by default there: most likely radians without the `rad` suffix).
fn implausible_pose(
    robot: &rps3::Robot,
    text: &str,
    x: &rps3::nalgebra::Vector3<f64>,
) -> Option<String> {
    use rps3::kinematics::Coordinate;
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let task = robot.task_coordinates();
    let ten_l = 10.0 * robot.geometry.characteristic_length();
    if !text.contains('=') {
        let theta = text.split(',').nth(2).map(str::trim).unwrap_or("");
        let plain = !(theta.ends_with("deg") || theta.ends_with("rad"));
        if plain && x[2].to_degrees().abs() < TAU {
            return Some(format!(
                "theta = {theta}: the positional θ is in degrees, and {theta}° is implausible \
                 (the platform almost perpendicular to the base); radians need the suffix: \
                 {theta}rad (or {theta}deg to mean degrees)"
            ));
        }
    }
    for (c, &v) in task.0.iter().zip(x.iter()) {
        let name = c.name();
        if !c.is_angle() {
            if !(v.abs() <= ten_l) {
                return Some(format!(
                    "{name} = {v} m is implausible for this robot: |{name}| ≤ 10·L_c = {ten_l:.3} m \
                     (lengths are in m; an angle or millimetres given here?)"
                ));
            }
            continue;
        }
        let (lo, hi, rule) = match c {
            Coordinate::Theta => (
                0.0,
                PI,
                "θ = π/2 − pitch lies in [0, π] (pitch within ±π/2)",
            ),
            Coordinate::Yaw => (-PI, PI, "yaw lies within ±π"),
            _ => (-FRAC_PI_2, FRAC_PI_2, "roll and pitch lie within ±π/2"),
        };
        if !(lo <= v && v <= hi) {
            let hint = if v.abs() > TAU {
                format!(
                    "; in the named form angles are in rad unless suffixed `deg` (e.g. {name}={v}deg)"
                )
            } else {
                String::new()
            };
            return Some(format!(
                "{name} = {v} rad ({:.1}°) is implausible: {rule}{hint}",
                v.to_degrees()
            ));
        }
    }
    None
}

/// "SINGULAR (…)" or "regular", naming each kind found.
fn verdict(r: &SingularityReport) -> String {
    let mut kinds = Vec::new();
    if r.parametrisation.is_some() {
        kinds.push("singular parametrisation");
    }
    if r.type_i {
        kinds.push("type I");
    }
    if r.type_ii.as_ref().is_some_and(|t| t.singular) {
        kinds.push("type II");
    }
    if r.constraint.as_ref().is_some_and(|c| c.singular) {
        kinds.push("constraint");
    }
    if r.uncontrolled.is_some() {
        kinds.push("uncontrolled twist with actuators locked");
    }
    if r.is_singular() {
        if kinds.is_empty() {
            kinds.push("not analysable");
        }
        format!("SINGULAR: {}", kinds.join(", "))
    } else {
        "regular".to_string()
    }
}

/// One line over `idx`: counts per kind, margin range, ranges of the type-II moment and the
/// ξ* residual where present.
fn summarise(reports: &[SingularityReport], idx: &[usize]) -> String {
    let (mut n1, mut n2, mut nc, mut nu, mut ns) = (0, 0, 0, 0, 0);
    let mut margin = (f64::INFINITY, f64::NEG_INFINITY);
    let mut moment = (f64::INFINITY, f64::NEG_INFINITY);
    let mut resid = (f64::INFINITY, f64::NEG_INFINITY);
    let mut rank = (usize::MAX, 0usize);
    let widen = |r: &mut (f64, f64), v: f64| {
        r.0 = r.0.min(v);
        r.1 = r.1.max(v);
    };
    for &i in idx {
        let r = &reports[i];
        ns += r.is_singular() as usize;
        n1 += r.type_i as usize;
        widen(&mut margin, r.margin());
        if let Some(t) = r.type_ii.as_ref().filter(|t| t.singular) {
            n2 += 1;
            widen(&mut moment, t.unbalanced);
        }
        if let Some(c) = &r.constraint {
            nc += c.singular as usize;
            rank = (rank.0.min(c.rank), rank.1.max(c.rank));
        }
        if let Some(u) = &r.uncontrolled {
            nu += 1;
            widen(&mut resid, u.residual);
        }
    }
    let mut s = format!(
        "{ns} singular (type I {n1}, type II {n2}, constraint {nc}, ξ* {nu}); margin {:.3e} … {:.3e}",
        margin.0, margin.1
    );
    if rank.1 > 0 {
        let _ = write!(s, "; constraint rank {} … {}", rank.0, rank.1);
    }
    if n2 > 0 {
        // The paper's (x, z, θ): the moment about the concurrency point; any other task
        // coordinates: the power of G on the uncontrolled motion.
        let what = if idx.iter().all(|&i| reports[i].task.is_paper()) {
            "moment of G about the concurrency point"
        } else {
            "power of G on the uncontrolled motion"
        };
        let unit = if what.starts_with("moment") {
            "N·m"
        } else {
            "W"
        };
        let _ = write!(
            s,
            "; type-II {what} {:.4} … {:.4} {unit}",
            moment.0, moment.1
        );
    }
    if nu > 0 {
        let _ = write!(
            s,
            "; ξ* residual {:.4} … {:.4} W per rad/s",
            resid.0, resid.1
        );
    }
    s
}
