//! `rps3 excite`'s outputs (docs/interface.md): `excitation => excitation.csv, excitation.json`
//! through [`OutDir`] (temporary names, renamed; `excitation.json` last).
//!
//! - `excitation.csv`: header `t` and the task coordinates named as in `[trajectory]` (e.g.
//!   `t,x,z,theta`), one row per output sample t_i = i/rate (s; m or rad), every number in Rust's shortest
//!   round-trip form (full f64 precision): a pose file `simulate` and `check` accept as
//!   `[trajectory] file`.
//! - `excitation.json`: cond (and at the start, and on the config's own trajectory), the
//!   margins reached, the trajectory's coefficients, the optimiser's record.
//!
//! Every number is checked finite before anything is written: a non-finite value is an
//! [`Error::Infeasible`] (exit 4) naming the sample and the column, and no file is written.

use super::out_dir::OutDir;
use crate::identify::excite::Excitation;
use crate::{Error, Result};
use serde_json::{json, Value};
use std::fmt::Write as _;

/// The task-coordinate column names of excitation.csv, in the order of the state vector.
fn coordinates(e: &Excitation) -> [&'static str; 3] {
    std::array::from_fn(|k| e.task.0[k].name())
}

/// `excitation => excitation.csv text`, or the first non-finite value (sample, column).
pub fn csv(e: &Excitation) -> Result<String> {
    let names = coordinates(e);
    let mut s = String::from("t");
    for c in names {
        s.push(',');
        s.push_str(c);
    }
    s.push('\n');
    for (i, &t) in e.times().iter().enumerate() {
        let st = e.trajectory.state_at(t);
        let row = [t, st.pos[0], st.pos[1], st.pos[2]];
        for (k, v) in row.iter().enumerate() {
            if !v.is_finite() {
                let col = if k == 0 { "t" } else { names[k - 1] };
                return Err(Error::Infeasible(format!(
                    "excitation.csv: sample {i} (t = {t} s), column {col}: not finite ({v}); nothing written"
                )));
            }
        }
        let _ = writeln!(s, "{},{},{},{}", row[0], row[1], row[2], row[3]);
    }
    Ok(s)
}

/// A finite number or an error naming the key.
fn num(key: &str, v: f64) -> Result<Value> {
    if v.is_finite() {
        Ok(json!(v))
    } else {
        Err(Error::Infeasible(format!(
            "excitation.json: `{key}` is not finite ({v}); nothing written"
        )))
    }
}

/// `excitation => excitation.json value` (module doc).
pub fn to_json(e: &Excitation) -> Result<Value> {
    let s = &e.settings;
    let f = &e.trajectory;
    let names = coordinates(e);
    let mut coef = serde_json::Map::new();
    for (k, name) in names.iter().enumerate() {
        let sine: Result<Vec<Value>> = f.sine[k]
            .iter()
            .map(|v| num(&format!("coefficients.{name}.sine"), *v))
            .collect();
        let cosine: Result<Vec<Value>> = f.cosine[k]
            .iter()
            .map(|v| num(&format!("coefficients.{name}.cosine"), *v))
            .collect();
        coef.insert(
            name.to_string(),
            json!({"centre": num(&format!("coefficients.{name}.centre"), f.centre[k])?,
                   "sine": sine?, "cosine": cosine?}),
        );
    }
    let record: Result<Vec<Value>> = e
        .record
        .iter()
        .map(|(n, c)| Ok(json!({"evaluations": n, "cond": num("optimiser.record.cond", *c)?})))
        .collect();
    Ok(json!({
        "cond": num("cond", e.cond)?,
        "cond_start": num("cond_start", e.cond_start)?,
        "cond_config_trajectory": match e.cond_config {
            Some(c) => num("cond_config_trajectory", c)?,
            None => Value::Null,
        },
        "parameters": e.params.iter().map(|p| p.name()).collect::<Vec<_>>(),
        "columns": std::iter::once("t").chain(names).collect::<Vec<_>>(),
        "harmonics": s.harmonics,
        "base_frequency": num("base_frequency", f.base_frequency)?,
        "period": num("period", f.period())?,
        "periods": s.periods,
        "duration": num("duration", s.periods as f64 * f.period())?,
        "rate": num("rate", s.rate)?,
        "samples": e.times().len(),
        "coefficients": Value::Object(coef),
        "margins": {
            "stroke": {
                "limits": e.stroke.iter().map(|[a, b]| json!([a, b])).collect::<Vec<_>>(),
                "configured": e.stroke_configured,
                "required_fraction": num("margins.stroke.required_fraction", s.stroke_margin)?,
                "min_distance": num("margins.stroke.min_distance", e.margins.stroke_distance)?,
                "min_fraction": num("margins.stroke.min_fraction", e.margins.stroke_fraction)?,
            },
            "singularity": {
                "max_jq_cond": num("margins.singularity.max_jq_cond", e.margins.max_jq_cond)?,
                "limit": num("margins.singularity.limit", s.max_jq_cond)?,
            },
            "filter_bias": {
                "rule": "rho_f = |P_J dtau| / sqrt(3 grid): the force error of the \
                         identification filter in the span of the Jacobian; every parameter's \
                         filter bias is at most rho_f sqrt(3 n) / sigma_tau of its std \
                         (docs/model.md §13)",
                "rms_force": num("margins.filter_bias.rms_force", e.filter_bias)?,
                "limit": if s.max_filter_bias.is_finite() {
                    json!(s.max_filter_bias)
                } else {
                    Value::Null
                },
                "window_s": num("margins.filter_bias.window_s", s.window_s)?,
                "order": s.order,
            },
        },
        "optimiser": {
            "method": "Nelder–Mead on log10 cond (penalised stroke, singularity and filter-bias margins)",
            "grid_per_period": s.grid,
            "evaluations": e.evaluations,
            "budget": s.evaluations,
            "record": record?,
        },
    }))
}

/// The stdout summary.
pub fn table(e: &Excitation) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "excitation: {} harmonics of {} Hz, {} periods ({} s) at {} Hz",
        e.settings.harmonics,
        e.trajectory.base_frequency,
        e.settings.periods,
        e.settings.periods as f64 * e.trajectory.period(),
        e.settings.rate
    );
    let cfg = e
        .cond_config
        .map(|c| format!("{c:.4e}"))
        .unwrap_or_else(|| "n/a".into());
    let _ = writeln!(
        s,
        "cond of the scaled coupled Jacobian: {:.4e} (start {:.4e}, config trajectory {cfg}); {} evaluations",
        e.cond, e.cond_start, e.evaluations
    );
    let _ = writeln!(
        s,
        "margins: stroke {:.4e} m ({:.1} % of the range, required {:.1} %), max cond(J̃_q) {:.4e} (limit {})",
        e.margins.stroke_distance,
        100.0 * e.margins.stroke_fraction,
        100.0 * e.settings.stroke_margin,
        e.margins.max_jq_cond,
        e.settings.max_jq_cond
    );
    let _ = writeln!(
        s,
        "filter bias: {:.3e} N RMS in the Jacobian's span (limit {} N) for identify's \
         Savitzky–Golay window {} s, order {}",
        e.filter_bias, e.settings.max_filter_bias, e.settings.window_s, e.settings.order
    );
    s
}

/// Write excitation.csv then excitation.json into `out` (module doc); nothing is written when a
/// value is not finite.
pub fn write(out: &OutDir, e: &Excitation) -> Result<()> {
    let text = csv(e)?;
    let js = serde_json::to_string_pretty(&to_json(e)?)
        .map_err(|err| Error::output(out.join("excitation.json").display(), err))?;
    out.write("excitation.csv", text.as_bytes())?;
    out.write("excitation.json", (js + "\n").as_bytes())
}
