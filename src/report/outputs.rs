//! Writing a run's files: `(robot, records, DIR) => DIR/timeseries.csv, DIR/summary.json,
//! DIR/drive_forces.svg` (docs/interface.md).

use super::summary::Summary;
use crate::model::Robot;
use crate::simulate::Record;
use crate::{Error, Result};
use std::path::Path;

/// Create `dir` and write the three files; returns the summary.
pub fn write_run(dir: &Path, robot: &Robot, records: &[Record]) -> Result<Summary> {
    std::fs::create_dir_all(dir).map_err(|e| Error::output(dir.display(), e))?;
    let csv_path = dir.join("timeseries.csv");
    let f = std::fs::File::create(&csv_path).map_err(|e| Error::output(csv_path.display(), e))?;
    super::timeseries::write(std::io::BufWriter::new(f), records)
        .map_err(|e| Error::output(csv_path.display(), e))?;
    let summary = Summary::new(robot, records);
    let json_path = dir.join("summary.json");
    std::fs::write(&json_path, summary.to_json() + "\n")
        .map_err(|e| Error::output(json_path.display(), e))?;
    let svg_path = dir.join("drive_forces.svg");
    let title = format!(
        "{}: drive forces with and without friction (μ_c = {}, {})",
        robot.name,
        robot.friction.reference_coulomb(),
        robot.friction.coupling.as_str()
    );
    super::plot::drive_forces_svg(&svg_path, &title, records)
        .map_err(|e| Error::output(svg_path.display(), e))?;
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
        let s = write_run(dir.path(), &robot, &recs).unwrap();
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
