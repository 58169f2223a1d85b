//! The files of one `rps3 control` run (docs/interface.md): `timeseries.csv` (the configured
//! law's rows, [`super::control_csv`]), `tracking_error.svg` (every law run, one figure,
//! [`super::control_plot`]), `report.html` ([`super::html::control`]), then `summary.json`
//! last ([`super::control_summary`]), each through the [`OutDir`] (temporary name, then rename).

use super::out_dir::OutDir;
use super::{control_csv, control_plot, control_summary};
use crate::control::Session;
use crate::model::Robot;
use crate::{Error, Result};
use std::io::Write;

/// `(out dir, model robot, session, compare) => files written`. Errors: an output failure
/// (exit 1) naming the file.
pub fn write(out: &OutDir, model: &Robot, s: &Session, compare: bool) -> Result<()> {
    let robot = model.name.as_str();
    let name = "timeseries.csv";
    let f = out.create(name)?;
    let mut w = std::io::BufWriter::new(f);
    control_csv::write(&mut w, &s.main().rows)
        .and_then(|_| w.flush())
        .map_err(|e| Error::output(out.join(name).display(), e))?;
    drop(w);
    out.commit(name)?;
    let title = format!(
        "{robot}: tracking error per leg, {} Hz, plant: {}{}",
        s.settings.rate,
        s.plant,
        if s.mismatch {
            " (differs from the model)"
        } else {
            ""
        }
    );
    out.write_with("tracking_error.svg", |p| {
        control_plot::tracking_error_svg(p, &title, &s.runs)
    })?;
    let exit_code = if s.failure().is_some() { 4 } else { 0 };
    super::html::write_report(
        out,
        &super::html::control::control_report(model, s, exit_code),
    )?;
    out.write(
        "summary.json",
        control_summary::to_json(s, robot, compare).as_bytes(),
    )
}
