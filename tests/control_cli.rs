//! `rps3 control` end to end (docs/interface.md): the files, one row per controller period at
//! t_k = k/f_c, summary.json's RMS/max figures equal to the ones recomputed from
//! timeseries.csv, `--compare` keys, unstable gains refused (exit 3) before any output, a run
//! that fails part-way (exit 4) still writes its rows and summary.

use std::path::Path;

mod common;
use common::*;

/// The regular preset without friction (short CLI runs; the friction runs of the exact plant
/// are in tests/control_compare.rs), its trajectory cut to `duration` s,
/// `extra` TOML appended and the geometry's stroke set if given.
fn config(dir: &Path, name: &str, duration: f64, stroke: Option<[f64; 2]>, extra: &str) -> String {
    let mut r = rps3::model::presets::preset("zhang2018-regular").unwrap();
    r.friction = rps3::model::Friction::none();
    r.trajectory.as_mut().unwrap().duration = duration;
    r.geometry.stroke = stroke;
    let text = rps3::model::config::to_toml(&r);
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path.to_str().unwrap().to_string()
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let rows = rd
        .records()
        .map(|r| {
            r.unwrap()
                .iter()
                .map(|c| c.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    (h, rows)
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn compare_run_writes_consistent_files() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config(
        d.path(),
        "c",
        0.2,
        None,
        "[control]\nrate = 500.0\nfeedforward = \"ideal\"\n",
    );
    let out = d.path().join("out");
    let (code, stdout, stderr) = rps3(&[
        "control",
        "--config",
        &cfg,
        "--out",
        out.to_str().unwrap(),
        "--compare",
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    for law in ["none", "ideal", "one-pass", "coupled", "computed-torque"] {
        assert!(stdout.contains(law), "{law} missing in\n{stdout}");
    }
    assert!(out.join("tracking_error.svg").is_file());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("aria-label=\"time\"") && html.contains("\"command\":\"control\""));
    assert!(html.contains("computed-torque"));
    let (h, rows) = read_csv(&out.join("timeseries.csv"));
    // One row per period: t_k = k/500 for k = 0..=100.
    assert_eq!(rows.len(), 101);
    let col = |name: &str| {
        h.iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[col("t")], k as f64 / 500.0);
    }
    for c in [
        "q_ref_1",
        "e_2",
        "tau_cmd_3",
        "stuck_P1",
        "stuck_S3",
        "y",
        "roll",
        "wz",
        "alpha_x",
    ] {
        col(c);
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["feedforward"], "ideal");
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
    for n in 0..3 {
        let e: Vec<f64> = rows
            .iter()
            .map(|r| r[col(&format!("e_{}", n + 1))])
            .collect();
        let tau: Vec<f64> = rows
            .iter()
            .map(|r| r[col(&format!("tau_cmd_{}", n + 1))])
            .collect();
        let max = e.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        assert!(close(json["rms_error"][n].as_f64().unwrap(), rms(&e)));
        assert!(close(json["max_error"][n].as_f64().unwrap(), max));
        assert!(close(json["rms_effort"][n].as_f64().unwrap(), rms(&tau)));
    }
    let pe: Vec<f64> = rows.iter().map(|r| r[col("position_error")]).collect();
    let oe: Vec<f64> = rows.iter().map(|r| r[col("orientation_error")]).collect();
    assert!(close(
        json["platform_rms_position_error"].as_f64().unwrap(),
        rms(&pe)
    ));
    assert!(close(
        json["platform_rms_orientation_error"].as_f64().unwrap(),
        rms(&oe)
    ));
    // compare: every law with the keys and the improvement over ideal; the top level is the
    // configured law's.
    let c = json["compare"].as_object().unwrap();
    assert_eq!(c.len(), 5);
    for (_, v) in c {
        for k in [
            "rms_error",
            "max_error",
            "rms_effort",
            "platform_rms_position_error",
            "platform_rms_orientation_error",
            "improvement_over_ideal",
        ] {
            assert!(!v[k].is_null(), "{k}");
        }
    }
    assert_eq!(json["rms_error"], json["compare"]["ideal"]["rms_error"]);
    let none = json["compare"]["none"]["rms_error"][0].as_f64().unwrap();
    let ideal = json["compare"]["ideal"]["rms_error"][0].as_f64().unwrap();
    let imp = json["compare"]["none"]["improvement_over_ideal"][0]
        .as_f64()
        .unwrap();
    assert!(close(imp, 1.0 - none / ideal));
    assert!(json["controller_ns_mean"].as_f64().unwrap() > 0.0);
}

/// `[forward]` sets the plant's stiction model and tolerances: the friction preset on the
/// regularized plant runs, and summary.json's `plant` says so.
#[test]
fn forward_table_sets_the_plant() {
    let d = tempfile::tempdir().unwrap();
    let mut r = rps3::model::presets::preset("zhang2018-regular").unwrap();
    r.trajectory.as_mut().unwrap().duration = 0.1;
    let cfg = d.path().join("p.toml");
    std::fs::write(
        &cfg,
        format!(
            "{}\n[forward]\nstiction = \"regularized\"\ntransition_velocity = 1e-3\nrtol = 1e-8\n",
            rps3::model::config::to_toml(&r)
        ),
    )
    .unwrap();
    let out = d.path().join("out");
    let (code, stdout, stderr) = rps3(&[
        "control",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let plant = json["plant"].as_str().unwrap();
    assert!(
        plant.contains("regularized stiction, v_s = 1e-3") && plant.contains("rtol 1e-8"),
        "{plant}"
    );
}

#[test]
fn unstable_gains_exit_3_before_any_output() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config(
        d.path(),
        "u",
        0.2,
        None,
        "[control]\nrate = 100.0\nkp = [4e6, 4e6, 4e6]\nkd = [0.0, 0.0, 0.0]\n",
    );
    let out = d.path().join("out");
    let (code, _, stderr) = rps3(&["control", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 3, "{stderr}");
    assert!(
        stderr.contains("control.kp") && stderr.contains("unstable"),
        "{stderr}"
    );
    assert!(!out.join("summary.json").exists());
    assert!(!out.join("timeseries.csv").exists());
}

/// A stroke the reference stays inside but PD alone (sagging by millimetres under gravity and
/// the load) leaves: the plant stops there, exit 4, rows and summary written.
#[test]
fn failure_part_way_exits_4_after_writing() {
    let d = tempfile::tempdir().unwrap();
    let r = rps3::model::presets::preset("zhang2018-regular").unwrap();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..=200 {
        let st = rps3::trajectory::state_at(&r, i as f64 * 1e-3).unwrap();
        for l in rps3::kinematics::inverse_kinematics(&r, &st).legs {
            lo = lo.min(l.q);
            hi = hi.max(l.q);
        }
    }
    let cfg = config(
        d.path(),
        "f",
        0.2,
        Some([lo - 5e-4, hi + 5e-4]),
        "[control]\nfeedforward = \"none\"\n",
    );
    let out = d.path().join("out");
    let (code, _, stderr) = rps3(&["control", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 4, "{stderr}");
    assert!(stderr.contains("stroke"), "{stderr}");
    let (_, rows) = read_csv(&out.join("timeseries.csv"));
    assert!(!rows.is_empty() && rows.len() < 201, "{}", rows.len());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(json["failure"].as_str().unwrap().contains("stroke"));
    assert_eq!(json["rows"].as_u64().unwrap() as usize, rows.len());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("\"exit_code\":4") && html.contains("\"kind\":\"failure\""));
}

/// A reference that leaves the stroke has no joint-space model there: infeasible, exit 4.
#[test]
fn unreachable_reference_exits_4() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config(d.path(), "r", 0.2, Some([-0.2, 0.0]), "");
    let out = d.path().join("out");
    let (code, _, stderr) = rps3(&["control", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 4, "{stderr}");
    assert!(stderr.contains("control reference"), "{stderr}");
}
