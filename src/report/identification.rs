//! The outputs of `rps3 identify` (docs/interface.md): `identification.json`, `identified.toml`,
//! `identification.svg` (measured vs model drive forces and the residuals) and the stdout table.
//! `(nominal robot, prepared samples, identification) => files, text`. The JSON, the TOML and
//! the table are library (the Python binding returns them); the plot and [`fn@write`] need the
//! `cli` feature.

#[cfg(feature = "cli")]
use super::plot::{panels_svg, Panel};
use crate::identify::{Identification, Prepared};
use crate::model::Robot;
#[cfg(feature = "cli")]
use crate::{Error, Result};
use serde_json::{json, Value};
use std::fmt::Write;
#[cfg(feature = "cli")]
use std::path::Path;

/// A float for JSON: non-finite values become `null`.
fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// `identification => identification.json` text. Keys of docs/interface.md (`parameters` with
/// `name, estimate, std, rel_std_percent, nominal, identifiable`; `residual_rms`; `cond`;
/// `samples_used`; `method`) plus the unit, plausible magnitude and one-pass start of each
/// parameter, σ, the sample accounting, the filter, the reversal rule and the optimiser record.
pub fn to_json(prep: &Prepared, id: &Identification) -> String {
    let params: Vec<Value> = id
        .parameters
        .iter()
        .map(|e| {
            json!({
                "name": e.param.name(),
                "estimate": num(e.estimate),
                "std": num(e.std),
                "std_correlated": num(e.std_correlated),
                "rel_std_percent": num(e.rel_std_percent),
                "nominal": num(e.nominal),
                "identifiable": e.identifiable,
                "unit": e.param.unit(),
                "plausible_magnitude": num(e.plausible),
                "one_pass_start": num(e.one_pass),
            })
        })
        .collect();
    let v = json!({
        "parameters": params,
        "residual_rms": id.residual_rms.iter().map(|x| num(*x)).collect::<Vec<_>>(),
        "sigma": num(id.sigma),
        "cond": num(id.cond),
        "residual_autocorrelation": id.residual_autocorrelation.iter().map(|x| num(*x)).collect::<Vec<_>>(),
        "std_inflation": num(id.std_inflation),
        "samples_used": id.samples_used,
        "samples_total": prep.samples_total,
        "dropped_edges": prep.dropped_edges,
        "dropped_reversal": prep.dropped_reversal,
        "method": id.method,
        "warnings": prep.warnings,
        "coupling": id.robot.friction.coupling.as_str(),
        "identifiable_rule": format!(
            "std_correlated = std·sqrt((1 + ρ)/(1 − ρ)) (ρ: the largest lag-1 autocorrelation of \
             the residual per leg) < {} x plausible magnitude (μ_c: {}, f_v: {} N·s/m, mass: \
             nominal, COM: L_c); otherwise held at nominal",
            crate::identify::params::IDENTIFIABLE_FRACTION,
            crate::identify::params::PLAUSIBLE_COULOMB,
            crate::identify::params::PLAUSIBLE_VISCOUS
        ),
        "filter": prep.filter.as_ref().map(|f| json!({
            "kind": "savitzky-golay",
            "order": f.order,
            "window_samples": 2 * f.half_width + 1,
            "window_s": 2.0 * f.half_width as f64 * f.dt,
            "dt": f.dt,
        })),
        "reversal": {
            "rule": "a sample is dropped when a joint's sliding-surface speed is below the threshold (a fraction of its RMS speed)",
            "threshold_m_per_s": prep.reversal_speeds.iter().map(|x| num(*x)).collect::<Vec<_>>(),
            "joints": ["R1", "R2", "R3", "P1", "P2", "P3", "S1", "S2", "S3"],
        },
        "filter_bias": id.filter_bias.as_ref().map(|b| json!({
            "rule": format!(
                "one-pass estimates with the window scaled by {} (same order) minus those with \
                 the window used, over the same samples; the shift's noise std by the \
                 delete-a-block jackknife over jackknife_blocks blocks; an identifiable \
                 parameter whose |shift| exceeds {} times both that noise and its \
                 std_correlated is biased by the filter (docs/model.md §13)",
                crate::identify::bias::SHORT_WINDOW_FACTOR,
                b.threshold_std
            ),
            "jackknife_blocks": b.jackknife_blocks,
            "short_window_s": num(b.short_window_s),
            "threshold_std": num(b.threshold_std),
            "parameters": b.shifts.iter().map(|s| json!({
                "name": s.name,
                "one_pass": num(s.one_pass),
                "one_pass_short": num(s.one_pass_short),
                "shift": num(s.shift),
                "shift_std": num(s.shift_std),
                "shift_noise_std": num(s.shift_noise_std),
                "shift_z": num(s.shift_z),
                "biased": s.biased,
            })).collect::<Vec<_>>(),
            "skipped": b.skipped,
            "warning": b.warning,
        })),
        "optimizer": {
            "name": "levenberg-marquardt",
            "iterations": id.iterations,
            "converged": id.converged,
            "cost": id.record.iter().map(|s| num(s.cost)).collect::<Vec<_>>(),
            "lambda": id.record.iter().map(|s| num(s.lambda)).collect::<Vec<_>>(),
        },
    });
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

/// Significant-digit formatting for the table.
fn g(x: f64) -> String {
    if !x.is_finite() {
        return "inf".into();
    }
    format!("{x:.5e}")
}

/// `identification => the stdout table`: one row per parameter, then residuals, cond, samples.
pub fn table(prep: &Prepared, id: &Identification) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<30} {:>13} {:>12} {:>12} {:>8} {:>13} {:>13}  identifiable",
        "parameter", "estimate", "std", "std (corr.)", "%σ", "nominal", "one-pass"
    );
    for e in &id.parameters {
        let _ = writeln!(
            s,
            "{:<30} {:>13} {:>12} {:>12} {:>8} {:>13} {:>13}  {}",
            e.param.name(),
            g(e.estimate),
            format!("{:.3e}", e.std),
            format!("{:.3e}", e.std_correlated),
            if e.rel_std_percent.is_finite() {
                format!("{:.3}", e.rel_std_percent)
            } else {
                "inf".into()
            },
            g(e.nominal),
            g(e.one_pass),
            if e.identifiable {
                "yes"
            } else {
                "no (held at nominal)"
            }
        );
    }
    let r = id.residual_rms;
    let _ = writeln!(
        s,
        "residual RMS per leg: {:.4} N, {:.4} N, {:.4} N (σ = {:.4} N); cond (scaled) = {:.3e}",
        r[0], r[1], r[2], id.sigma, id.cond
    );
    let a = id.residual_autocorrelation;
    let _ = writeln!(
        s,
        "residual lag-1 autocorrelation per leg: {:.3}, {:.3}, {:.3}; std (corr.) = std × {:.3} \
         (1 for white residuals; large when the residual is a smooth model error)",
        a[0], a[1], a[2], id.std_inflation
    );
    let _ = writeln!(
        s,
        "samples used {} of {} ({} filter edges, {} near velocity reversals); LM {} iterations{}",
        id.samples_used,
        prep.samples_total,
        prep.dropped_edges,
        prep.dropped_reversal,
        id.iterations,
        if id.converged { "" } else { " (not converged)" }
    );
    let _ = writeln!(s, "method: {}", id.method);
    s
}

/// `(prepared, identification) => identification.svg`: per leg the measured and model drive
/// forces, then the residuals of the three legs.
#[cfg(feature = "cli")]
pub fn svg(path: &Path, name: &str, prep: &Prepared, id: &Identification) -> Result<()> {
    let mut panels = Vec::new();
    for n in 0..3 {
        let meas: Vec<(f64, f64)> = prep
            .t
            .iter()
            .zip(&prep.tau)
            .map(|(t, f)| (*t, f[n]))
            .collect();
        let model: Vec<(f64, f64)> = prep
            .t
            .iter()
            .zip(&id.tau_model)
            .map(|(t, f)| (*t, f[n]))
            .collect();
        panels.push(Panel {
            title: format!("leg {}: measured and identified model", n + 1),
            y_label: format!("τ{} (N)", n + 1),
            series: vec![("measured".into(), meas), ("model".into(), model)],
        });
    }
    panels.push(Panel {
        title: "residual: measured − model".into(),
        y_label: "Δτ (N)".into(),
        series: (0..3)
            .map(|n| {
                (
                    format!("leg {}", n + 1),
                    (0..prep.t.len())
                        .map(|i| (prep.t[i], prep.tau[i][n] - id.tau_model[i][n]))
                        .collect(),
                )
            })
            .collect(),
    });
    panels_svg(
        path,
        &format!("{name}: identification ({} samples)", id.samples_used),
        &panels,
    )
    .map_err(|e| Error::output(path.display(), e))
}

/// `(nominal, identification) => identified.toml` text: the input config with the estimates
/// (non-identifiable parameters at nominal), loadable by `--config`.
pub fn identified_toml(nominal: &Robot, id: &Identification) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Identified by `rps3 identify` from the config `{}`: friction (and payload) estimates.",
        nominal.name
    );
    for e in &id.parameters {
        let _ = writeln!(
            s,
            "#   {} = {} ± {:.3e} {}{}",
            e.param.name(),
            crate::model::config::fmt_f64(e.estimate),
            e.std,
            e.param.unit(),
            if e.identifiable {
                ""
            } else {
                " (not identifiable: nominal)"
            }
        );
    }
    s.push_str(&crate::model::config::to_toml(&id.robot));
    s
}

/// Write `identified.toml`, `identification.svg`, then `identification.json` (the run marker,
/// last) into `out` ([`crate::report::out_dir::OutDir`]: temporary names, renamed).
#[cfg(feature = "cli")]
pub fn write(
    out: &crate::report::out_dir::OutDir,
    nominal: &Robot,
    prep: &Prepared,
    id: &Identification,
) -> Result<()> {
    out.write("identified.toml", identified_toml(nominal, id).as_bytes())?;
    out.write_with("identification.svg", |p| {
        svg(p, &nominal.name, prep, id).map_err(|e| e.to_string())
    })?;
    out.write("identification.json", (to_json(prep, id) + "\n").as_bytes())
}
