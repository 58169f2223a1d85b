//! The files of one `rps3 forward` run (docs/interface.md): `timeseries.csv` (simulate's
//! columns with τ the applied forces, then the stuck flags and the energy balance),
//! `forward.svg` (motion and friction state), `report.html` ([`super::html::forward`]), then
//! `summary.json` last, each through the
//! [`OutDir`] (temporary name, then rename). `(out dir, robot, run) => files`.

#[cfg(feature = "cli")]
use super::out_dir::OutDir;
#[cfg(feature = "cli")]
use super::plot::panels::{panels_svg, Panel};
use super::timeseries;
use crate::dynamics::forward_job::{Row, Run};
use crate::dynamics::newton_euler::joint_name;
use crate::model::Robot;
#[cfg(feature = "cli")]
use crate::{Error, Result};
use serde_json::json;
#[cfg(feature = "cli")]
use std::io::Write;

/// The columns after simulate's: stuck flags (1 while held at zero sliding speed by friction)
/// P1..P3, R1..R3, S1..S3; `energy` T + V (J); `work` W (J); `energy_balance`
/// T + V − W − (T₀ + V₀) (J); `tau_residual` max_n |τ_NE − τ_applied| (N).
pub fn extra_columns() -> Vec<String> {
    let mut h = Vec::new();
    for k in ["P", "R", "S"] {
        for n in 1..=3 {
            h.push(format!("stuck_{k}{n}"));
        }
    }
    for c in ["energy", "work", "energy_balance", "tau_residual"] {
        h.push(c.into());
    }
    h
}

/// The full header: [`timeseries::header`] then [`extra_columns`].
pub fn header() -> Vec<String> {
    let mut h = timeseries::header();
    h.extend(extra_columns());
    h
}

/// One row of a run => its CSV cells (same length as [`header`]).
pub fn row(r: &Row) -> Vec<String> {
    let mut row = timeseries::row(&r.record);
    row.extend(stuck_flags(r).map(String::from));
    row.extend(extra_values(r).map(super::float_text::text));
    row
}

/// Stuck flags in the order P, R, S (the run's joints are R, P, S).
fn stuck_flags(r: &Row) -> [&'static str; 9] {
    [3, 4, 5, 0, 1, 2, 6, 7, 8].map(|j| if r.stuck[j] { "1" } else { "0" })
}

/// energy, work, energy_balance, tau_residual.
fn extra_values(r: &Row) -> [f64; 4] {
    [r.energy, r.work, r.balance, r.tau_residual]
}

/// One row => (its CSV line with the newline, as [`row`] joined by commas; whether every
/// number in it is finite), formatting each number once.
pub fn line_checked(r: &Row) -> (String, bool) {
    let (mut s, mut finite) = timeseries::line_checked(&r.record);
    s.pop();
    for f in stuck_flags(r) {
        s.push(',');
        s.push_str(f);
    }
    for v in extra_values(r) {
        s.push(',');
        finite &= v.is_finite();
        super::float_text::push(&mut s, v);
    }
    s.push('\n');
    (s, finite)
}

/// `(row index, row) => its CSV line`, or the error naming the sample, its time and the first
/// non-finite column (exit 4: simulate's guard, [`timeseries::check_finite_in`]).
fn checked_line(header: &[String], i: usize, r: &Row) -> crate::Result<String> {
    let (line, finite) = line_checked(r);
    if !finite {
        timeseries::check_finite_in("timeseries.csv", header, i, &line)?;
    }
    Ok(line)
}

/// `run => Ok` when every cell is empty, a tag or finite; else the first non-finite cell
/// ([`checked_line`]'s error).
pub fn check_finite(run: &Run) -> crate::Result<()> {
    let h = header();
    for (i, r) in run.rows.iter().enumerate() {
        checked_line(&h, i, r)?;
    }
    Ok(())
}

/// `(writer, final path for messages, run) => timeseries.csv`, each number formatted once; a non-finite value stops
/// the writing with [`checked_line`]'s error (the caller drops the temporary file).
#[cfg(feature = "cli")]
fn write_csv<W: Write>(w: &mut W, path: &std::path::Path, run: &Run) -> Result<()> {
    let h = header();
    let io = |e: std::io::Error| Error::output(path.display(), e);
    w.write_all(h.join(",").as_bytes()).map_err(io)?;
    w.write_all(b"\n").map_err(io)?;
    for (i, r) in run.rows.iter().enumerate() {
        w.write_all(checked_line(&h, i, r)?.as_bytes())
            .map_err(io)?;
    }
    w.flush().map_err(io)
}

/// `(robot, run) => summary.json text`.
pub fn summary_json(robot: &Robot, run: &Run) -> String {
    let spec = robot.forward.as_ref();
    let events: Vec<_> = run
        .events
        .iter()
        .map(|e| json!({"t": e.t, "joint": joint_name(e.joint), "kind": e.kind}))
        .collect();
    let audit = run
        .rows
        .iter()
        .filter_map(|r| r.record.audit)
        .fold((0.0f64, f64::NEG_INFINITY), |(a, p), x| {
            (a.max(x.relative), p.max(x.friction))
        });
    let simulated = run.rows.last().map_or(0.0, |r| r.record.t);
    let failure = run
        .failure
        .as_ref()
        .map(|(i, e)| json!({"sample": i, "t": e.t, "cause": e.cause, "jamming": e.jamming}));
    let v = json!({
        "robot": robot.name,
        "task_coordinates": robot.task_coordinates().names(),
        "drive": spec.map(|s| match s.drive {
            crate::model::forward::DriveSpec::Inverse => "inverse",
            crate::model::forward::DriveSpec::Constant(_) => "constant",
            crate::model::forward::DriveSpec::File { .. } => "file",
        }),
        "stiction": spec.map(|s| s.stiction.as_str()),
        "rtol": spec.map(|s| s.rtol),
        "atol": spec.map(|s| s.atol),
        "samples": run.samples,
        "rows": run.rows.len(),
        "simulated_time": simulated,
        "steps": run.steps,
        "rejected_steps": run.rejected,
        "evaluations": run.evaluations,
        "wall_time_s": run.wall_s,
        "real_time_factor": if run.wall_s > 0.0 { simulated / run.wall_s } else { 0.0 },
        "energy_drift": run.energy_drift,
        "max_audit_relative": audit.0,
        "max_friction_power": if audit.1.is_finite() { audit.1 } else { 0.0 },
        "max_tau_residual": run.rows.iter().map(|r| r.tau_residual).fold(0.0, f64::max),
        "events": events,
        "failure": failure,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

/// `(out, robot, run) => timeseries.csv, forward.svg, report.html, summary.json` (module doc).
/// A non-finite value in a row is refused before any file gets its final name
/// ([`checked_line`]; the temporary `timeseries.csv` is removed).
#[cfg(feature = "cli")]
pub fn write(out: &OutDir, robot: &Robot, run: &Run) -> Result<()> {
    let name = "timeseries.csv";
    let mut w = std::io::BufWriter::with_capacity(1 << 20, out.create(name)?);
    if let Err(e) = write_csv(&mut w, &out.join(name), run) {
        drop(w);
        let _ = std::fs::remove_file(out.temp_path(name));
        return Err(e);
    }
    drop(w);
    out.commit(name)?;
    let t: Vec<f64> = run.rows.iter().map(|r| r.record.t).collect();
    let names = robot.task_coordinate_names();
    let motion = Panel {
        title: "task coordinates".into(),
        y_label: "m or rad".into(),
        series: (0..3)
            .map(|i| {
                (
                    names[i].to_string(),
                    run.rows
                        .iter()
                        .zip(&t)
                        .map(|(r, &t)| (t, r.record.state.pos[i]))
                        .collect(),
                )
            })
            .collect(),
    };
    let prismatic = Panel {
        title: "prismatic friction (on the rod, along the leg)".into(),
        y_label: "N".into(),
        series: (0..3)
            .map(|n| {
                (
                    format!("P{}", n + 1),
                    run.rows
                        .iter()
                        .zip(&t)
                        .map(|(r, &t)| {
                            let f = r
                                .record
                                .solution
                                .as_ref()
                                .and_then(|s| s.friction.as_ref().ok())
                                .map_or(f64::NAN, |f| f.loads.prismatic[n]);
                            (t, f)
                        })
                        .collect(),
                )
            })
            .collect(),
    };
    let stuck = Panel {
        title: "stuck joints (offset per joint: 1 = stuck)".into(),
        y_label: "joint".into(),
        series: (0..9)
            .map(|j| {
                (
                    joint_name(j),
                    run.rows
                        .iter()
                        .zip(&t)
                        .map(|(r, &t)| (t, j as f64 * 1.5 + if r.stuck[j] { 1.0 } else { 0.0 }))
                        .collect(),
                )
            })
            .collect(),
    };
    let title = format!(
        "{}: forward dynamics ({} stiction)",
        robot.name,
        robot
            .forward
            .as_ref()
            .map_or("exact", |s| s.stiction.as_str())
    );
    out.write_with("forward.svg", |p| {
        panels_svg(p, &title, &[motion, prismatic, stuck])
    })?;
    // report.html before the run marker, also for a run that stopped early (exit 4).
    let exit_code = if run.failure.is_some() { 4 } else { 0 };
    super::html::write_report(
        out,
        &super::html::forward::forward_report(robot, run, exit_code),
    )?;
    out.write("summary.json", summary_json(robot, run).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;
    use std::path::Path;

    /// A short inverse-drive run of the regular preset (6 rows).
    fn short_run() -> (Robot, Run) {
        let text = crate::model::config::to_toml(&preset("zhang2018-regular").unwrap())
            + "\n[forward]\nduration = 0.05\nsamples = 6\ndrive = \"inverse\"\n";
        let robot = crate::model::config::parse_config(&text, "t.toml", Path::new(".")).unwrap();
        let run = crate::dynamics::forward_job::run(&robot, &|| {}).unwrap();
        (robot, run)
    }

    #[test]
    fn one_formatting_pass_gives_the_cells_of_row() {
        let (_, mut run) = short_run();
        assert_eq!(run.rows.len(), 6);
        for r in &run.rows {
            let (line, finite) = line_checked(r);
            assert!(finite);
            assert_eq!(line, row(r).join(",") + "\n");
            assert_eq!(row(r).len(), header().len());
        }
        check_finite(&run).unwrap();
        run.rows[3].balance = f64::NAN;
        assert!(!line_checked(&run.rows[3]).1);
        let e = check_finite(&run).unwrap_err().to_string();
        assert!(
            e.contains("sample 3") && e.contains("energy_balance"),
            "{e}"
        );
    }

    #[cfg(feature = "cli")]
    #[test]
    fn a_non_finite_row_leaves_no_timeseries_file() {
        let (robot, mut run) = short_run();
        run.rows[5].tau_residual = f64::INFINITY;
        let dir = tempfile::tempdir().unwrap();
        let out = OutDir::open(&dir.path().join("out")).unwrap();
        let e = write(&out, &robot, &run).unwrap_err();
        assert_eq!(e.exit_code(), crate::error::EXIT_INFEASIBLE, "{e}");
        assert!(e.to_string().contains("tau_residual"), "{e}");
        assert!(!out.join("timeseries.csv").exists());
        assert!(!out.temp_path("timeseries.csv").exists());
        assert!(!out.join("summary.json").exists());
    }
}
