//! `rps3 forward` end to end: outputs (columns, rows at t_i, summary keys), config errors
//! (exit 3 naming the `forward.` key or the forces file's row and column), a run that leaves
//! the stroke (exit 4 after writing the rows computed).

use std::path::Path;

mod common;
use common::*;

/// The regular preset with `extra` appended (and `geometry_extra` in [geometry]; a `stroke`
/// there replaces the preset's).
fn config(dir: &Path, geometry_extra: &str, extra: &str) -> String {
    let (code, text, _) = rps3(&["preset", "zhang2018-regular"]);
    assert_eq!(code, 0);
    let text = match geometry_extra.strip_prefix("stroke = ") {
        Some(_) => text.replacen("stroke = [-0.3, 0.3]", geometry_extra, 1),
        None => text.replacen("[geometry]", &format!("[geometry]\n{geometry_extra}"), 1),
    };
    assert!(text.contains(geometry_extra), "{geometry_extra} not set");
    let path = dir.join("robot.toml");
    std::fs::write(&path, format!("{text}\n{extra}\n")).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn inverse_drive_writes_rows_at_the_output_times_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(
        dir.path(),
        "",
        "[forward]\nduration = 0.2\nsamples = 21\ndrive = \"inverse\"\nrtol = 1e-10",
    );
    let out = dir.path().join("out");
    let (code, stdout, stderr) =
        rps3(&["forward", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    for f in ["timeseries.csv", "summary.json", "forward.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let mut rd = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let h = rd.headers().unwrap().clone();
    for c in [
        "t",
        "x",
        "z",
        "theta",
        "tau_1",
        "stuck_P1",
        "stuck_R3",
        "stuck_S3",
        "energy_balance",
        "vx",
        "alpha_z",
    ] {
        assert!(h.iter().any(|x| x == c), "column {c}");
    }
    let rows: Vec<_> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 21);
    for (i, r) in rows.iter().enumerate() {
        let t: f64 = r[0].parse().unwrap();
        assert_eq!(t, 0.2 * i as f64 / 20.0);
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for k in [
        "events",
        "energy_drift",
        "steps",
        "rejected_steps",
        "wall_time_s",
        "failure",
    ] {
        assert!(s.get(k).is_some(), "summary key {k}");
    }
    assert!(s["failure"].is_null());
    assert!(s["energy_drift"].as_f64().unwrap() < 1e-8);
}

#[test]
fn config_errors_name_the_key_and_exit_3() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (extra, want) in [
        ("[forward]\nduration = 0.2\nspeed = 3", "speed"),
        ("[forward]\ndrive = \"constant\"", "forward.forces"),
        (
            "[forward]\nstiction = \"regularized\"",
            "forward.transition_velocity",
        ),
        ("[forward]\nrtol = -1", "forward.rtol"),
        (
            "[forward]\nstart = { x = 0.0, z = 0.5 }",
            "forward.start.theta",
        ),
        (
            "[forward]\ndrive = \"file\"\nfile = \"forces.csv\"",
            "forces.csv",
        ),
    ] {
        std::fs::write(
            dir.path().join("forces.csv"),
            "t,tau_1,tau_2,tau_3\n0,1,2,3\n0.1,1,x,3\n",
        )
        .unwrap();
        let cfg = config(dir.path(), "", extra);
        let (code, _, stderr) =
            rps3(&["forward", "--config", &cfg, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 3, "{extra}: {stderr}");
        assert!(stderr.contains(want), "{extra}: {stderr}");
    }
    // The forces file's error names the row and the column.
    let cfg = config(
        dir.path(),
        "",
        "[forward]\ndrive = \"file\"\nfile = \"forces.csv\"",
    );
    let (_, _, stderr) = rps3(&["forward", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert!(
        stderr.contains("row 2") && stderr.contains("tau_2"),
        "{stderr}"
    );
}

#[test]
fn leaving_the_stroke_stops_with_exit_4_after_writing_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    // Constant forces ≈ 300 N above the static ones on leg 3 push it out of its stroke (5 mm
    // from the start).
    // Frictionless (a breakaway from rest of all nine joints at once is not decided yet).
    let cfg = config(
        dir.path(),
        "stroke = [-0.17, 0.12]",
        "[forward]\nduration = 0.5\nsamples = 51\ndrive = \"constant\"\nforces = [-607.0, 494.0, 481.0]\nstart = { x = 0.0, z = 0.515, theta = 1.1344640137963142 }",
    );
    let text =
        std::fs::read_to_string(&cfg)
            .unwrap()
            .replacen("coulomb = 0.12", "coulomb = 0.0", 1);
    std::fs::write(&cfg, text).unwrap();
    let out = dir.path().join("out");
    let (code, stdout, stderr) =
        rps3(&["forward", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 4, "{stdout}{stderr}");
    assert!(stderr.contains("stroke"), "{stderr}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows = s["rows"].as_u64().unwrap();
    assert!((1..51).contains(&rows), "{rows}");
    assert_eq!(s["failure"]["sample"].as_u64().unwrap(), rows);
    let n = csv::Reader::from_path(out.join("timeseries.csv"))
        .unwrap()
        .records()
        .count();
    assert_eq!(n as u64, rows);
}

#[test]
fn forward_tables_read_back_from_the_written_config() {
    use rps3::model::config::{parse_config, to_toml};
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("f.csv"),
        "t,tau_1,tau_2,tau_3\n0,-600,490,180\n1,-590,495,185\n",
    )
    .unwrap();
    for extra in [
        "[forward]\nduration = 0.5\nsamples = 11\nstiction = \"regularized\"\ntransition_velocity = 1e-4\nrtol = 1e-8\natol = 1e-11\nstart = { theta = 1.13, x = 0.001, z = 0.515, rates = { z = 0.01 } }\ndrive = \"constant\"\nforces = [-600.0, 490.0, 180.0]",
        "[forward]\ndrive = \"file\"\nfile = \"f.csv\"",
        "[forward]",
    ] {
        let cfg = config(dir.path(), "", extra);
        let text = std::fs::read_to_string(&cfg).unwrap();
        let a = parse_config(&text, "robot.toml", dir.path()).unwrap();
        assert!(a.forward.is_some());
        let b = parse_config(&to_toml(&a), "written.toml", dir.path()).unwrap();
        assert_eq!(a, b, "{extra}");
    }
}
