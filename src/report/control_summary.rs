//! `summary.json` and the stdout table of `rps3 control` (docs/interface.md "Summary keys
//! added"): the configured law's `rms_error`, `max_error` (3 legs, m), `rms_effort` (N),
//! `platform_rms_position_error` (m), `platform_rms_orientation_error` (rad), computed over
//! exactly the rows of `timeseries.csv`; with `--compare`, `compare` keyed by feedforward name
//! holding the same keys plus `improvement_over_ideal` and `improvement_over_none`
//! (1 − RMS_with/RMS_without per leg). Beside them: the gains and how they were chosen, the
//! loop's spectral radius, rate, periods, noise, seed, the plant, the controller's cost per
//! period (ns; reference kinematics + feedforward + PD) and each run's wall time and failure.

use crate::control::{improvement, LawRun, Session};
use serde_json::{json, Map, Value};

/// `(run, ideal run, none run) => the keys of one law`.
fn law_keys(r: &LawRun, ideal: Option<&LawRun>, none: Option<&LawRun>) -> Map<String, Value> {
    let m = &r.metrics;
    let mut o = Map::new();
    o.insert("rms_error".into(), json!(m.rms_error));
    o.insert("max_error".into(), json!(m.max_error));
    o.insert("rms_effort".into(), json!(m.rms_effort));
    o.insert(
        "platform_rms_position_error".into(),
        json!(m.platform_rms_position_error),
    );
    o.insert(
        "platform_rms_orientation_error".into(),
        json!(m.platform_rms_orientation_error),
    );
    let imp = |base: Option<&LawRun>| match base {
        Some(b) if b.failure.is_none() && r.failure.is_none() => {
            json!(improvement(m, &b.metrics).map(|v| if v.is_finite() {
                json!(v)
            } else {
                Value::Null
            }))
        }
        _ => Value::Null,
    };
    o.insert("improvement_over_ideal".into(), imp(ideal));
    o.insert("improvement_over_none".into(), imp(none));
    o.insert("rows".into(), json!(r.rows.len()));
    o.insert("controller_ns_mean".into(), json!(r.period_ns_mean));
    o.insert("controller_ns_max".into(), json!(r.period_ns_max));
    o.insert("wall_s".into(), json!(r.wall_s));
    o.insert("failure".into(), json!(r.failure));
    o
}

/// `(session, robot name, compare) => summary.json text` (module doc).
pub fn to_json(s: &Session, robot: &str, compare: bool) -> String {
    let main = s.main();
    let ideal = s.run(crate::model::Feedforward::Ideal);
    let none = s.run(crate::model::Feedforward::None);
    let g = &s.settings.gains;
    let mut o = law_keys(main, ideal, none);
    o.insert("robot".into(), json!(robot));
    o.insert("feedforward".into(), json!(s.law.as_str()));
    o.insert("rate".into(), json!(s.settings.rate));
    o.insert(
        "periods".into(),
        json!((s.settings.duration * s.settings.rate).round() as u64),
    );
    o.insert("kp".into(), json!(g.kp));
    o.insert("kd".into(), json!(g.kd));
    o.insert("gains_source".into(), json!(g.source));
    o.insert("spectral_radius".into(), json!(g.spectral_radius));
    o.insert("noise".into(), json!(s.settings.noise));
    o.insert("seed".into(), json!(s.settings.seed));
    o.insert("plant".into(), json!(s.plant));
    o.insert("model_mismatch".into(), json!(s.mismatch));
    o.insert("velocity_estimate".into(), json!("backward difference"));
    if compare {
        let mut c = Map::new();
        for r in &s.runs {
            c.insert(
                r.law.as_str().into(),
                Value::Object(law_keys(r, ideal, none)),
            );
        }
        o.insert("compare".into(), Value::Object(c));
    }
    serde_json::to_string_pretty(&Value::Object(o)).unwrap_or_default() + "\n"
}

/// `(session, compare) => Ok` when every number summary.json carries is finite (the metrics,
/// costs and wall time of every run written — the configured law's, and every law's with
/// `compare` —, the gains, the loop's radius); else [`crate::Error::Infeasible`] (exit 4)
/// naming the key (`rms_effort[2]`, `compare.coupled.max_error[0]`, …). Called before
/// anything is written: serde_json would write a NaN as `null`. (An improvement whose baseline
/// has zero RMS error is undefined and written as `null`, as documented.)
pub fn check_finite(s: &Session, compare: bool) -> crate::Result<()> {
    let bad = |key: String, v: f64| {
        crate::Error::Infeasible(format!(
            "summary.json: `{key}` is not finite ({v}); the run is refused and nothing written \
             (a numerical overflow the checks did not catch)"
        ))
    };
    let mut numbers: Vec<(String, f64)> = Vec::new();
    let g = &s.settings.gains;
    for n in 0..3 {
        numbers.push((format!("kp[{n}]"), g.kp[n]));
        numbers.push((format!("kd[{n}]"), g.kd[n]));
    }
    numbers.push(("spectral_radius".into(), g.spectral_radius));
    numbers.push(("rate".into(), s.settings.rate));
    numbers.push(("noise".into(), s.settings.noise));
    let runs: Vec<(String, &LawRun)> = if compare {
        s.runs
            .iter()
            .map(|r| (format!("compare.{}.", r.law.as_str()), r))
            .collect()
    } else {
        vec![(String::new(), s.main())]
    };
    for (prefix, r) in runs {
        let m = &r.metrics;
        for n in 0..3 {
            numbers.push((format!("{prefix}rms_error[{n}]"), m.rms_error[n]));
            numbers.push((format!("{prefix}max_error[{n}]"), m.max_error[n]));
            numbers.push((format!("{prefix}rms_effort[{n}]"), m.rms_effort[n]));
        }
        numbers.push((
            format!("{prefix}platform_rms_position_error"),
            m.platform_rms_position_error,
        ));
        numbers.push((
            format!("{prefix}platform_rms_orientation_error"),
            m.platform_rms_orientation_error,
        ));
        numbers.push((format!("{prefix}controller_ns_mean"), r.period_ns_mean));
        numbers.push((format!("{prefix}controller_ns_max"), r.period_ns_max));
        numbers.push((format!("{prefix}wall_s"), r.wall_s));
    }
    match numbers.into_iter().find(|(_, v)| !v.is_finite()) {
        Some((k, v)) => Err(bad(k, v)),
        None => Ok(()),
    }
}

/// `session => table` for people: one line per law, errors in µm, effort in N, improvement
/// over `ideal` in %, controller cost in ns per period.
pub fn table(s: &Session, robot: &str) -> String {
    let g = &s.settings.gains;
    let mut t =
        format!(
        "rps3 control: robot `{robot}`, plant: {}{}, {} Hz, kp = [{:.3e}, {:.3e}, {:.3e}] N/m, \
         kd = [{:.3e}, {:.3e}, {:.3e}] N·s/m ({}), loop radius {:.4}, noise σ = {} m\n",
        s.plant,
        if s.mismatch { " (differs from the model)" } else { "" },
        s.settings.rate,
        g.kp[0],
        g.kp[1],
        g.kp[2],
        g.kd[0],
        g.kd[1],
        g.kd[2],
        g.source,
        g.spectral_radius,
        s.settings.noise
    );
    t += &format!(
        "  {:<16} {:>28} {:>28} {:>22} {:>19} {:>9} {:>9} {:>8}\n",
        "law",
        "RMS error legs 1-3 (µm)",
        "max error legs 1-3 (µm)",
        "RMS effort (N)",
        "vs ideal (%)",
        "pos (µm)",
        "ori (µrad)",
        "ns/per."
    );
    let ideal = s.run(crate::model::Feedforward::Ideal);
    for r in &s.runs {
        let m = &r.metrics;
        let um = |v: [f64; 3]| {
            format!(
                "{:>8.2} {:>8.2} {:>8.2}",
                v[0] * 1e6,
                v[1] * 1e6,
                v[2] * 1e6
            )
        };
        let imp = match ideal {
            Some(i) if r.failure.is_none() && i.failure.is_none() => {
                let v = improvement(m, &i.metrics);
                format!(
                    "{:>5.1} {:>5.1} {:>5.1}",
                    v[0] * 100.0,
                    v[1] * 100.0,
                    v[2] * 100.0
                )
            }
            _ => "-".into(),
        };
        t += &format!(
            "  {:<16} {:>28} {:>28} {:>6.1} {:>6.1} {:>6.1}   {:>19} {:>9.2} {:>9.2} {:>8.0}{}\n",
            r.law.as_str(),
            um(m.rms_error),
            um(m.max_error),
            m.rms_effort[0],
            m.rms_effort[1],
            m.rms_effort[2],
            imp,
            m.platform_rms_position_error * 1e6,
            m.platform_rms_orientation_error * 1e6,
            r.period_ns_mean,
            match &r.failure {
                Some(_) => "  FAILED",
                None => "",
            }
        );
    }
    t
}
