//! General geometry end to end (docs/model.md §10, docs/interface.md Part II): a 3-RPS whose
//! revolute axes are tangent to the base circle, driven in (z, roll, pitch), through `check`,
//! `check --pose` with named task coordinates, `simulate`, a poses file in the task
//! coordinates, and the errors (exit 3 naming the key, file, row and column; exit 4 naming the
//! sample of a singular parametrisation).

use std::path::{Path, PathBuf};

mod common;
use common::*;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The tangent config with its `[trajectory]` replaced by `traj` (written into `dir`).
fn with_trajectory(dir: &Path, traj: &str) -> String {
    let text = std::fs::read_to_string(data("tangent_3rps.toml")).unwrap();
    let head = &text[..text.find("[trajectory]").unwrap()];
    let path = dir.join("robot.toml");
    std::fs::write(&path, format!("{head}[trajectory]\n{traj}\n")).unwrap();
    path.to_str().unwrap().to_string()
}

fn columns(csv: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = csv.lines();
    let h = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (h, rows)
}

#[test]
fn tangent_robot_checks_and_simulates() {
    let cfg = data("tangent_3rps.toml");
    let cfg = cfg.to_str().unwrap();
    let (code, out, err) = rps3(&["check", "--config", cfg]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("0 of 201 analysed states singular"), "{out}");
    assert!(out.contains("constraint: rank 3 of 3"), "{out}");
    let (code, out, err) = rps3(&[
        "check",
        "--config",
        cfg,
        "--pose",
        "z=0.45,roll=2deg,pitch=-3deg",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("full pose (parasitic coordinates solved)"),
        "{out}"
    );
    // θ may stand for pitch: θ = 93° is pitch = −3°, the same report.
    let (code, out2, _) = rps3(&[
        "check",
        "--config",
        cfg,
        "--pose",
        "theta=93deg,z=0.45,roll=2deg",
    ]);
    assert_eq!(code, 0);
    let tail = |s: &str| s.lines().skip(2).skip(2).collect::<Vec<_>>().join("\n");
    assert_eq!(tail(&out), tail(&out2));
    // Names that are not this robot's task coordinates, or the positional form: a bad
    // command line (exit 2).
    let (code, _, err) = rps3(&["check", "--config", cfg, "--pose", "x=0,z=0.45,theta=90deg"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--pose") && err.contains("z, roll, pitch"),
        "{err}"
    );
    let (code, _, err) = rps3(&["check", "--config", cfg, "--pose", "0,0.45,90"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("by name"), "{err}");

    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let (code, out, err) = rps3(&["simulate", "--config", cfg, "--out", run.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    let csv = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    let (h, rows) = columns(&csv);
    assert_eq!(rows.len(), 201);
    let col = |n: &str| {
        h.iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let get = |r: &Vec<String>, n: &str| -> f64 { r[col(n)].parse().unwrap() };
    let w = std::f64::consts::PI; // 0.5 Hz
    for r in &rows {
        assert_eq!(r[col("status")], "ok");
        let t = get(r, "t");
        // The task coordinates are the trajectory's; θ = π/2 − pitch; the parasitic ones move.
        assert!((get(r, "z") - (0.45 + 0.02 * (w * t).sin())).abs() < 1e-12);
        assert!((get(r, "roll") - 0.08 * (w * t).sin()).abs() < 1e-12);
        let pitch = 0.10 * (w * t + std::f64::consts::FRAC_PI_2).sin();
        assert!((get(r, "pitch") - pitch).abs() < 1e-12);
        assert!((get(r, "theta") - (std::f64::consts::FRAC_PI_2 - pitch)).abs() < 1e-12);
        assert!(get(r, "audit_relative") <= 1e-9);
        assert!(get(r, "ne_vs_lagrange") <= 1e-9);
        // Friction changes the forces (same sign convention as Part I).
        for n in 1..=3 {
            let (a, b) = (
                get(r, &format!("tau_ideal_{n}")),
                get(r, &format!("tau_{n}")),
            );
            assert!(a.is_finite() && b.is_finite() && a != b);
        }
    }
    // Parasitic motion present (x, y, yaw not constant).
    let spread = |n: &str| {
        let v: Vec<f64> = rows.iter().map(|r| get(r, n)).collect();
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert!(spread("x") > 1e-6 && spread("y") > 1e-6 && spread("yaw") > 1e-6);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["failed"], 0);
    assert!(json["ne_vs_lagrange_worst"].as_f64().unwrap() <= 1e-9);
    assert!(run.join("report.html").exists());
}

#[test]
fn poses_file_in_task_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("t,pitch,z,roll\n");
    for i in 0..=100 {
        let t = i as f64 * 0.01;
        let w = std::f64::consts::PI;
        text += &format!(
            "{t:?},{:?},{:?},{:?}\n",
            0.1 * (w * t).cos(),
            0.45 + 0.02 * (w * t).sin(),
            0.08 * (w * t).sin()
        );
    }
    std::fs::write(dir.path().join("poses.csv"), &text).unwrap();
    let cfg = with_trajectory(
        dir.path(),
        "file = \"poses.csv\"\nguess = { x = 0.0, yaw = 0.0 }",
    );
    let run = dir.path().join("run");
    let (code, out, err) = rps3(&["simulate", "--config", &cfg, "--out", run.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    let csv = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count(), 102);
    // A bad number names the file, the row and the column: exit 3.
    std::fs::write(
        dir.path().join("poses.csv"),
        "t,z,roll,pitch\n0,0.45,0,0\n0.01,0.45,zero,0\n0.02,0.45,0,0\n",
    )
    .unwrap();
    let (code, _, err) = rps3(&["check", "--config", &cfg]);
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("poses.csv") && err.contains("data row 2") && err.contains("`roll`"),
        "{err}"
    );
    // Four coordinates in the header.
    std::fs::write(
        dir.path().join("poses.csv"),
        "t,x,z,roll,pitch\n0,0,0.45,0,0\n0.01,0,0.45,0,0\n0.02,0,0.45,0,0\n",
    )
    .unwrap();
    let (code, _, err) = rps3(&["check", "--config", &cfg]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("exactly three task coordinates"), "{err}");
}

#[test]
fn trajectory_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for (traj, key, reason) in [
        (
            "duration = 1.0\nsamples = 11\nz = 0.45\nroll = 0.0",
            "trajectory",
            "exactly three task coordinates",
        ),
        (
            "duration = 1.0\nsamples = 11\nz = 0.45\nroll = 0.0\npitch = 0.0\nyaw = 0.0",
            "trajectory",
            "found 4",
        ),
        (
            "duration = 1.0\nsamples = 11\nz = 0.45\ntheta = 1.5\npitch = 0.0",
            "trajectory",
            "twice",
        ),
        (
            "duration = 1.0\nsamples = 11\nz = 0.45\nroll = 0.0\npitch = 0.0\nguess = { roll = 0.1 }",
            "trajectory.guess.roll",
            "task coordinate",
        ),
        (
            "duration = 1.0\nsamples = 11\nz = 0.45\nroll = 0.0\npitch = 0.0\nguess = { w = 0.1 }",
            "trajectory.guess.w",
            "unknown key",
        ),
    ] {
        let cfg = with_trajectory(dir.path(), traj);
        let (code, _, err) = rps3(&["check", "--config", &cfg]);
        assert_eq!(code, 3, "{traj}: {err}");
        assert!(err.contains(key) && err.contains(reason), "{traj}: {err}");
    }
}

#[test]
fn singular_parametrisation_is_exit_4_naming_the_sample() {
    // Tangent axes driven in (x, y, yaw): ∂c/∂(z, roll, pitch) is singular at the home pose
    // (every a_n is horizontal and the platform level), so z, roll, pitch are not fixed.
    let dir = tempfile::tempdir().unwrap();
    let cfg = with_trajectory(
        dir.path(),
        "duration = 1.0\nsamples = 5\nx = 0.0\ny = 0.0\nyaw = 0.0\nguess = { z = 0.45 }",
    );
    let run = dir.path().join("run");
    let (code, _, err) = rps3(&["simulate", "--config", &cfg, "--out", run.to_str().unwrap()]);
    assert_eq!(code, 4, "{err}");
    assert!(
        err.contains("t = 0.0000 s") && err.contains("singular parametrisation"),
        "{err}"
    );
    let csv = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    assert_eq!(
        csv.lines()
            .filter(|l| l.contains(",parametrisation,"))
            .count(),
        5
    );
    let (code, out, err) = rps3(&["check", "--config", &cfg]);
    assert_eq!(code, 4, "{out}{err}");
    assert!(out.contains("singular parametrisation"), "{out}");
}
