//! Writing a run's files: `(robot, records, DIR) => DIR/timeseries.csv, DIR/summary.json,
//! DIR/drive_forces.svg` (docs/interface.md), never half-written ([`super::out_dir`]).

use super::out_dir::OutDir;
use super::summary::Summary;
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
    let title = format!(
        "{}: drive forces with and without friction (μ_c = {}, {})",
        robot.name,
        robot.friction.reference_coulomb(),
        robot.friction.coupling.as_str()
    );
    out.write_with("drive_forces.svg", |p| {
        super::plot::drive_forces_svg(p, &title, records)
    })?;
    out.write("summary.json", (summary.to_json() + "\n").as_bytes())?;
    Ok(summary)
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
