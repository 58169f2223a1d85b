//! Writing a run's files: `(robot, records, DIR) => DIR/timeseries.csv, DIR/summary.json,
//! DIR/drive_forces.svg` (docs/interface.md), never half-written ([`super::out_dir`]).

use super::out_dir::OutDir;
use super::summary::{Summary, SummaryBuilder};
use crate::model::Robot;
use crate::simulate::Record;
use crate::{Error, Result};

/// Write the three files into the opened (checked, locked, cleaned) directory: each under a
/// temporary name, renamed when complete; `summary.json`, the run marker, last. Returns the
/// summary.
pub fn write_run(out: &OutDir, robot: &Robot, records: &[Record]) -> Result<Summary> {
    let csv_name = "timeseries.csv";
    let f = out.create(csv_name)?;
    super::timeseries::write(std::io::BufWriter::new(f), records)
        .map_err(|e| Error::output(out.temp_path(csv_name).display(), e))?;
    out.commit(csv_name)?;
    let summary = Summary::new(robot, records);
    let title = format!("{}: drive forces", robot.name);
    let subtitle = format!(
        "μc = {} (Coulomb), coupling: {}; τ > 0 pushes the rod out",
        robot.friction.reference_coulomb(),
        robot.friction.coupling.as_str()
    );
    out.write_with("drive_forces.svg", |p| {
        super::plot::drive_forces_svg(p, &title, &subtitle, records)
    })?;
    let exit_code = if summary.failed > 0 { 4 } else { 0 };
    let page = super::html::render(&super::html::simulate::simulate_report(
        robot, records, &summary, exit_code,
    ))
    .map_err(|e| Error::output(out.join("report.html").display(), e))?;
    out.write("report.html", page.as_bytes())?;
    out.write("summary.json", (summary.to_json() + "\n").as_bytes())?;
    Ok(summary)
}

/// Largest number of samples drawn in `drive_forces.svg` (a streamed run keeps every k-th).
pub const PLOT_POINTS: usize = 2001;

/// A streamed run into the opened directory (`rps3 simulate`): `timeseries.csv` written row by
/// row as the samples are computed ([`crate::simulate::stream`]; bounded memory), then the
/// plot of at most [`PLOT_POINTS`] samples, then `summary.json` last. Each file under a
/// temporary name until complete. Returns the summary builder's result and the first singular
/// sample's state, if any.
pub fn write_stream(
    out: &OutDir,
    robot: &Robot,
    policy: crate::simulate::CheckPolicy,
    progress: &(dyn Fn() + Sync),
) -> Result<(Summary, Option<crate::kinematics::State>)> {
    use std::io::Write as _;
    let n = robot
        .trajectory
        .as_ref()
        .map_or(0, crate::trajectory::sample_count);
    let every = n.div_ceil(PLOT_POINTS - 1).max(1);
    let csv_name = "timeseries.csv";
    let tmp = out.temp_path(csv_name);
    let io = |e: std::io::Error| Error::output(tmp.display(), e);
    let mut w = std::io::BufWriter::with_capacity(1 << 20, out.create(csv_name)?);
    w.write_all(super::timeseries::header().join(",").as_bytes())
        .and_then(|_| w.write_all(b"\n"))
        .map_err(io)?;
    let mut builder = SummaryBuilder::new(robot);
    let mut plotted = Vec::new();
    let mut i = 0usize;
    let line_of = super::timeseries::checked_line;
    let streamed = crate::simulate::stream(robot, policy, progress, &line_of, &mut |r, line| {
        // (checked_line refuses a line with a non-finite number before it gets here.)
        w.write_all(line.as_bytes()).map_err(io)?;
        builder.push(r);
        if i.is_multiple_of(every) || i + 1 == n {
            plotted.push(r.clone());
        }
        i += 1;
        Ok(())
    });
    if let Err(e) = streamed {
        // Nothing half-written: the temporary file goes, no final name appears.
        drop(w);
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    w.flush().map_err(io)?;
    drop(w);
    out.commit(csv_name)?;
    let first_singular = builder.first_singular;
    let summary = builder.finish();
    let title = format!("{}: drive forces", robot.name);
    let subtitle = format!(
        "μc = {} (Coulomb), coupling: {}; τ > 0 pushes the rod out",
        robot.friction.reference_coulomb(),
        robot.friction.coupling.as_str()
    );
    out.write_with("drive_forces.svg", |p| {
        super::plot::drive_forces_svg(p, &title, &subtitle, &plotted)
    })?;
    // report.html from the same (at most PLOT_POINTS) samples, before the run marker.
    let exit_code = if summary.failed > 0 { 4 } else { 0 };
    let page = super::html::render(&super::html::simulate::simulate_report(
        robot, &plotted, &summary, exit_code,
    ))
    .map_err(|e| Error::output(out.join("report.html").display(), e))?;
    out.write("report.html", page.as_bytes())?;
    out.write("summary.json", (summary.to_json() + "\n").as_bytes())?;
    Ok((summary, first_singular))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    #[test]
    fn writes_three_files_with_consistent_summary() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 41;
        let recs = crate::simulate::run(&robot, &|| {}).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let s = write_run(&OutDir::open(dir.path()).unwrap(), &robot, &recs).unwrap();
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(json["samples"], 41);
        assert_eq!(json["failed"], 0);
        assert!(json["audit_worst_relative"].as_f64().unwrap() <= 1e-9);
        assert_eq!(json["friction_effect"].as_array().unwrap().len(), 3);
        assert!(s.friction_effect[0].peak > 0.0);
        let svg = std::fs::read_to_string(dir.path().join("drive_forces.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("t (s)") && svg.contains("with friction"));
        let csv = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
        assert_eq!(csv.lines().count(), 42);
    }
}
