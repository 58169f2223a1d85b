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
    // Stuck flags in the order P, R, S (the run's joints are R, P, S).
    for j in [3, 4, 5, 0, 1, 2, 6, 7, 8] {
        row.push(if r.stuck[j] { "1" } else { "0" }.into());
    }
    for v in [r.energy, r.work, r.balance, r.tau_residual] {
        row.push(format!("{v}"));
    }
    row
}

/// `run => Ok` when every cell is empty, a tag or finite; else the first non-finite cell
/// (exit 4, naming the sample, its time and the column: simulate's guard,
/// [`timeseries::check_finite_in`]).
pub fn check_finite(run: &Run) -> crate::Result<()> {
    let h = header();
    for (i, r) in run.rows.iter().enumerate() {
        timeseries::check_finite_in("timeseries.csv", &h, i, &row(r).join(","))?;
    }
    Ok(())
}

#[cfg(feature = "cli")]
fn write_csv<W: Write>(w: W, run: &Run) -> csv::Result<()> {
    let mut wr = csv::Writer::from_writer(w);
    wr.write_record(header())?;
    for r in &run.rows {
        wr.write_record(row(r))?;
    }
    wr.flush()?;
    Ok(())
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
/// A non-finite value in a row is refused before anything is written ([`check_finite`]).
#[cfg(feature = "cli")]
pub fn write(out: &OutDir, robot: &Robot, run: &Run) -> Result<()> {
    check_finite(run)?;
    let name = "timeseries.csv";
    let f = out.create(name)?;
    let mut w = std::io::BufWriter::new(f);
    write_csv(&mut w, run)
        .map_err(|e| Error::output(out.join(name).display(), e))
        .and_then(|_| {
            w.flush()
                .map_err(|e| Error::output(out.join(name).display(), e))
        })?;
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
