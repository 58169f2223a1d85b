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
/// (exit 1) naming the file; a non-finite result (exit 4, below).
///
/// Before anything is written every number that would reach `timeseries.csv` or
/// `summary.json` is checked finite ([`control_csv::check_finite`] for the rows of every law
/// summarised, [`control_summary::check_finite`]): a NaN or an infinity is an error (exit 4)
/// naming the sample and column (or the summary key), and no file is written.
pub fn write(out: &OutDir, model: &Robot, s: &Session, compare: bool) -> Result<()> {
    let robot = model.name.as_str();
    control_csv::check_finite("timeseries.csv", &s.main().rows)?;
    if compare {
        for r in s.runs.iter().filter(|r| r.law != s.law) {
            control_csv::check_finite(
                &format!("the `{}` run (summary.json `compare`)", r.law.as_str()),
                &r.rows,
            )?;
        }
    }
    control_summary::check_finite(s, compare)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{run_session, RigidPlant};
    use crate::model::presets::preset;
    use crate::model::{ControlSpec, Feedforward, Friction};

    /// A short frictionless session on the rigid plant (every law with `compare`).
    fn session(compare: bool) -> (Robot, Session) {
        let mut r = preset("zhang2018-regular").unwrap();
        r.friction = Friction::none();
        r.trajectory.as_mut().unwrap().duration = 0.005;
        let mut p = RigidPlant::new(&r);
        let s = run_session(&r, &ControlSpec::default(), "t.toml", compare, &mut p).unwrap();
        (r, s)
    }

    fn files(dir: &std::path::Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with('.'))
            .collect();
        v.sort();
        v
    }

    /// A NaN in a row of the configured law, in a compared law's row or an infinity in a
    /// metric: exit 4 naming the sample and column (or the key), and no file written.
    #[test]
    fn a_non_finite_result_is_refused_before_any_file() {
        let d = tempfile::tempdir().unwrap();
        let (r, good) = session(true);
        let dir = d.path().join("ok");
        write(&OutDir::open(&dir).unwrap(), &r, &good, true).unwrap();
        assert!(files(&dir).contains(&"summary.json".to_string()));

        let mut s = good.clone();
        let main = s.runs.iter_mut().find(|x| x.law == s.law).unwrap();
        main.rows[3].tau[1] = f64::NAN;
        let dir = d.path().join("main");
        let e = write(&OutDir::open(&dir).unwrap(), &r, &s, true).unwrap_err();
        assert_eq!(e.exit_code(), 4);
        let m = e.to_string();
        assert!(
            m.contains("timeseries.csv: sample 3") && m.contains("column tau_cmd_2"),
            "{m}"
        );
        assert!(files(&dir).is_empty(), "{:?}", files(&dir));

        let mut s = good.clone();
        let other = s
            .runs
            .iter_mut()
            .find(|x| x.law == Feedforward::None)
            .unwrap();
        other.rows[2].qd_est[0] = f64::INFINITY;
        let dir = d.path().join("other");
        let m = write(&OutDir::open(&dir).unwrap(), &r, &s, true)
            .unwrap_err()
            .to_string();
        assert!(
            m.contains("`none` run") && m.contains("sample 2") && m.contains("column qd_est_1"),
            "{m}"
        );
        assert!(files(&dir).is_empty());

        let (r, mut s) = session(false);
        s.runs[0].metrics.rms_effort[2] = f64::INFINITY;
        let dir = d.path().join("metric");
        let e = write(&OutDir::open(&dir).unwrap(), &r, &s, false).unwrap_err();
        assert_eq!(e.exit_code(), 4);
        assert!(e.to_string().contains("`rms_effort[2]`"), "{e}");
        assert!(files(&dir).is_empty());
    }
}
