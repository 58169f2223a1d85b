//! `rps3 simulate` and `rps3 reproduce` end to end: outputs, exit codes and messages.

mod common;
use common::*;

/// A preset written to a config file with the trajectory shortened to `samples`.
fn short_config(dir: &std::path::Path, preset: &str, samples: usize) -> String {
    let (code, text, _) = rps3(&["preset", preset]);
    assert_eq!(code, 0);
    let text = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("samples =") {
                format!("samples = {samples}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join(format!("{preset}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn regular_robot_writes_all_outputs_and_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = short_config(dir.path(), "zhang2018-regular", 51);
    let out = dir.path().join("run");
    let (code, stdout, stderr) =
        rps3(&["simulate", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("energy audit"));
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.starts_with("t,x,z,theta,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3,tau_ideal_1,tau_ideal_2,tau_ideal_3,tau_1,tau_2,tau_3,"));
    assert_eq!(csv.lines().count(), 52);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "tau_ideal",
        "tau",
        "friction_effect",
        "audit_worst_relative",
        "friction_iterations_mean",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    assert!(std::fs::read_to_string(out.join("drive_forces.svg"))
        .unwrap()
        .contains("<svg"));
}

/// (width, height) of a PNG file from its IHDR chunk, after checking the signature.
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn png_figures_on_request_are_three_times_the_svg_size() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = short_config(dir.path(), "zhang2018-regular", 51);
    let plain = dir.path().join("plain");
    let (code, _, stderr) = rps3(&[
        "simulate",
        "--config",
        &cfg,
        "--out",
        plain.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        !plain.join("drive_forces.png").exists(),
        "PNG only on request"
    );
    let out = dir.path().join("png");
    let (code, _, stderr) = rps3(&[
        "simulate",
        "--config",
        &cfg,
        "--out",
        out.to_str().unwrap(),
        "--png",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let svg = std::fs::read_to_string(out.join("drive_forces.svg")).unwrap();
    let attr = |name: &str| -> u32 {
        let i = svg.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
        svg[i..].split('"').next().unwrap().parse().unwrap()
    };
    assert_eq!(
        png_size(&out.join("drive_forces.png")),
        (3 * attr("width"), 3 * attr("height"))
    );
    // The same figure with and without --png.
    assert_eq!(
        std::fs::read_to_string(plain.join("drive_forces.svg")).unwrap(),
        svg
    );
}

#[test]
fn paper_robot_is_refused_with_the_explanation() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = short_config(dir.path(), "zhang2018", 11);
    let out = dir.path().join("run");
    let (code, _, stderr) = rps3(&["simulate", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 4);
    assert!(
        stderr.contains("singular") && stderr.contains("type II") && stderr.contains("rank 41"),
        "{stderr}"
    );
    // Every sample is still written, marked singular, with no forces.
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| l.contains(",singular,")).count(), 11);
}

#[test]
fn jamming_samples_are_named_and_exit_4() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = short_config(dir.path(), "zhang2018-near-singular", 21);
    let out = dir.path().join("run");
    let (code, _, stderr) = rps3(&["simulate", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 4);
    assert!(
        stderr.contains("t = 0.0000 s")
            && stderr.contains("no friction fixed point")
            && stderr.contains("μ*"),
        "{stderr}"
    );
    assert!(stderr.contains("joint") && stderr.contains("loop gain"));
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count(), 22);
    assert!(csv.contains(",no_fixed_point,") && csv.contains(",ok,"));
}

#[test]
fn bad_inputs_have_distinct_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = out.to_str().unwrap();
    // Missing file: exit 3 naming it.
    let (code, _, stderr) = rps3(&[
        "simulate",
        "--config",
        "/nonexistent/robot.toml",
        "--out",
        o,
    ]);
    assert_eq!(code, 3);
    assert!(stderr.contains("/nonexistent/robot.toml"));
    // No trajectory: exit 3 naming the key.
    let cfg = short_config(dir.path(), "zhang2018-regular", 5);
    let text = std::fs::read_to_string(&cfg).unwrap();
    let cut = text.find("[trajectory]").unwrap();
    let notraj = dir.path().join("notraj.toml");
    std::fs::write(&notraj, &text[..cut]).unwrap();
    let (code, _, stderr) = rps3(&["simulate", "--config", notraj.to_str().unwrap(), "--out", o]);
    assert_eq!(code, 3, "{stderr}");
    assert!(stderr.contains("trajectory"));
    // Missing --out: usage error, exit 2.
    let (code, _, _) = rps3(&["simulate", "--config", &cfg]);
    assert_eq!(code, 2);
    // An output directory that cannot be created: exit 1 naming it.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    let bad = blocker.join("sub");
    let (code, _, stderr) = rps3(&["simulate", "--config", &cfg, "--out", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(stderr.contains("sub"));
}

#[test]
fn reproduce_writes_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    let (code, stdout, stderr) = rps3(&["reproduce", "--out", out.to_str().unwrap(), "--png"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("18.1 %") && stdout.contains("no drive forces exist"));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("type-II") || md.contains("Type II"));
    assert!(md.contains("rank 41"));
    for d in [
        "zhang2018-regular-coupled",
        "zhang2018-regular-one-pass",
        "zhang2018-regular-load-b-coupled",
        "zhang2018-regular-load-b-one-pass",
    ] {
        assert!(out.join(d).join("drive_forces.svg").exists(), "{d}");
        assert!(md.contains(&format!("{d}/drive_forces.svg")));
        png_size(&out.join(d).join("drive_forces.png"));
    }
    for f in ["singular_pose.png", "paper_vs_ours.png"] {
        png_size(&out.join(f));
    }
    // Section 5: the textbook 3-RPS, regular, with and without friction under both couplings.
    assert!(md.contains("## 5. The same friction model on the textbook 3-RPS"));
    assert!(md.contains("0 of 2001 samples singular"), "{md}");
    assert!(stdout.contains("tsai-3rps"));
    for d in ["tsai-3rps-coupled", "tsai-3rps-one-pass"] {
        assert!(out.join(d).join("drive_forces.svg").exists(), "{d}");
        assert!(md.contains(&format!("{d}/drive_forces.svg")));
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(d).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(json["failed"], 0, "{d}");
        assert!(
            json["audit_worst_relative"].as_f64().unwrap() <= 1e-9,
            "{d}"
        );
        assert!(
            json["ne_vs_lagrange_worst"].as_f64().unwrap() <= 1e-9,
            "{d}"
        );
    }
}
