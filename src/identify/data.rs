//! The measurement file of `rps3 identify --data` (docs/interface.md): CSV, header first,
//! columns `t,q1,q2,q3,tau_1,tau_2,tau_3` — time (s, uniform), leg displacements from the zero
//! lengths (m), measured drive forces (N); other columns are ignored.
//!
//! `file => Measurements`, with every defect an input error (exit 3) naming the file, the
//! column and the row: a missing column, a field that is not a finite number (NaN included),
//! times not strictly increasing, a non-uniform spacing (beyond [`UNIFORM_TOL`]), fewer than
//! [`MIN_SAMPLES`] rows.

use crate::{Error, Result};
use nalgebra::Vector3;
use std::path::Path;

/// The required columns, in the order of [`Measurements`].
pub const COLUMNS: [&str; 7] = ["t", "q1", "q2", "q3", "tau_1", "tau_2", "tau_3"];
/// Largest admissible deviation of a time step from the mean step, relative: |Δt_i − Δt̄| ≤
/// `UNIFORM_TOL`·Δt̄ (the filter of [`super::filter`] assumes a uniform grid).
pub const UNIFORM_TOL: f64 = 1e-3;
/// Fewest rows a measurement file may have (the filter window and the fit need more; the
/// estimator checks the samples left after the filter edges and the reversal handling).
pub const MIN_SAMPLES: usize = 10;

/// Measured samples, uniformly spaced in time.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements {
    /// The file, for messages.
    pub file: String,
    /// Times t_i, s (strictly increasing, uniform).
    pub t: Vec<f64>,
    /// Leg displacements q_i from the zero lengths, m.
    pub q: Vec<Vector3<f64>>,
    /// Measured drive forces τ_i, N (positive pushing the rod out).
    pub tau: Vec<Vector3<f64>>,
}

impl Measurements {
    /// The mean sample spacing Δt̄ = (t_last − t_0)/(n − 1), s.
    pub fn dt(&self) -> f64 {
        let n = self.t.len();
        (self.t[n - 1] - self.t[0]) / (n - 1) as f64
    }

    /// `Measurements => ok or input error`: at least [`MIN_SAMPLES`] rows, finite values,
    /// strictly increasing and uniform t (to [`UNIFORM_TOL`]). Errors name the row (1-based data
    /// row, header excluded) and the time.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, reason: String| Error::config(&self.file, key, reason);
        let n = self.t.len();
        if n < MIN_SAMPLES {
            return Err(bad(
                "",
                format!("too short: {n} samples, at least {MIN_SAMPLES} are needed"),
            ));
        }
        for i in 0..n {
            let vals = [
                self.t[i],
                self.q[i][0],
                self.q[i][1],
                self.q[i][2],
                self.tau[i][0],
                self.tau[i][1],
                self.tau[i][2],
            ];
            if let Some(c) = vals.iter().position(|v| !v.is_finite()) {
                return Err(bad(
                    COLUMNS[c],
                    format!(
                        "row {} (t = {}): value {} is not a finite number",
                        i + 1,
                        self.t[i],
                        vals[c]
                    ),
                ));
            }
        }
        for i in 1..n {
            if !(self.t[i] > self.t[i - 1]) {
                return Err(bad(
                    "t",
                    format!(
                        "row {}: t = {} s does not increase (previous row t = {} s): samples unsorted",
                        i + 1,
                        self.t[i],
                        self.t[i - 1]
                    ),
                ));
            }
        }
        let dt = self.dt();
        for i in 1..n {
            let d = self.t[i] - self.t[i - 1];
            if (d - dt).abs() > UNIFORM_TOL * dt {
                return Err(bad(
                    "t",
                    format!(
                        "row {}: time step {d:.6e} s differs from the mean step {dt:.6e} s by more than \
                         {:.1} %: samples are not uniform (resample the log onto a uniform grid)",
                        i + 1,
                        100.0 * UNIFORM_TOL
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// `CSV text => Measurements` (validated). `file` names the source in messages.
pub fn parse_measurements(text: &str, file: &str) -> Result<Measurements> {
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = rd
        .headers()
        .map_err(|e| Error::config(file, "", format!("cannot read the header: {e}")))?
        .clone();
    let mut idx = [0usize; 7];
    for (k, c) in COLUMNS.iter().enumerate() {
        idx[k] = headers.iter().position(|h| h == *c).ok_or_else(|| {
            Error::config(
                file,
                *c,
                format!(
                    "missing column `{c}` (the header must name t,q1,q2,q3,tau_1,tau_2,tau_3; found: {})",
                    headers.iter().collect::<Vec<_>>().join(",")
                ),
            )
        })?;
    }
    let mut m = Measurements {
        file: file.to_string(),
        t: Vec::new(),
        q: Vec::new(),
        tau: Vec::new(),
    };
    for (row, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| Error::config(file, "", format!("row {}: {e}", row + 1)))?;
        let mut v = [0.0; 7];
        for k in 0..7 {
            let field = rec.get(idx[k]).unwrap_or("");
            v[k] = field.parse::<f64>().map_err(|_| {
                Error::config(
                    file,
                    COLUMNS[k],
                    format!("row {}: {field:?} is not a number", row + 1),
                )
            })?;
        }
        m.t.push(v[0]);
        m.q.push(Vector3::new(v[1], v[2], v[3]));
        m.tau.push(Vector3::new(v[4], v[5], v[6]));
    }
    m.validate()?;
    Ok(m)
}

/// `path => Measurements` (validated); a missing or unreadable file is an input error.
pub fn read_measurements(path: &Path) -> Result<Measurements> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::config(&file, "", format!("cannot read the measurement file: {e}")))?;
    parse_measurements(&text, &file)
}

/// `Measurements => CSV text` with the required columns, floats in round-trip precision.
pub fn to_csv(m: &Measurements) -> String {
    let mut s = COLUMNS.join(",");
    s.push('\n');
    for i in 0..m.t.len() {
        let (q, f) = (m.q[i], m.tau[i]);
        s.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            m.t[i], q[0], q[1], q[2], f[0], f[1], f[2]
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize) -> Measurements {
        Measurements {
            file: "m.csv".into(),
            t: (0..n).map(|i| i as f64 * 1e-3).collect(),
            q: (0..n).map(|i| Vector3::new(i as f64, 0.0, 1.0)).collect(),
            tau: (0..n)
                .map(|i| Vector3::new(0.0, -(i as f64), 2.0))
                .collect(),
        }
    }

    fn err(text: &str) -> String {
        let e = parse_measurements(text, "m.csv").unwrap_err();
        assert_eq!(e.exit_code(), 3, "{e}");
        e.to_string()
    }

    #[test]
    fn round_trip_and_extra_columns() {
        let m = sample(20);
        assert_eq!(parse_measurements(&to_csv(&m), "m.csv").unwrap(), m);
        let lines: Vec<String> = to_csv(&m)
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == 0 {
                    format!("extra,{l}")
                } else {
                    format!("7,{l}")
                }
            })
            .collect();
        let back = parse_measurements(&lines.join("\n"), "m.csv").unwrap();
        assert_eq!(back.t, m.t);
    }

    #[test]
    fn every_defect_is_named() {
        let good = to_csv(&sample(20));
        assert!(err(&good.replace("tau_2", "tau2")).contains("missing column `tau_2`"));
        let nan = good.replacen("0.005,5.0", "0.005,NaN", 1);
        assert!(err(&nan).contains("row 6") && err(&nan).contains("not a finite"));
        let word = good.replacen("0.005,5.0", "0.005,abc", 1);
        assert!(err(&word).contains("`q1`") && err(&word).contains("not a number"));
        let unsorted = good
            .replacen("0.005,", "0.0035,", 1)
            .replacen("0.004,", "0.0045,", 1);
        assert!(err(&unsorted).contains("unsorted"), "{}", err(&unsorted));
        let jitter = good.replacen("0.005,", "0.00501,", 1);
        assert!(err(&jitter).contains("not uniform"));
        let short = to_csv(&sample(5));
        assert!(err(&short).contains("too short"));
        let e = read_measurements(Path::new("/nonexistent/m.csv")).unwrap_err();
        assert_eq!(e.exit_code(), 3);
    }
}
