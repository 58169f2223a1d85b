//! `rps3 check` end to end (docs/interface.md, docs/model.md §4): the paper's case is singular (type II and
//! constraint, with numbers; exit 4), the canonical regular variant is regular (exit 0).

use std::process::Command;

fn rps3(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rps3"))
        .args(args)
        .output()
        .expect("run rps3");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn paper_case_is_singular_with_both_singularities() {
    let (code, out, err) = rps3(&["check", "--config", "zhang2018"]);
    assert_eq!(code, 4, "stdout:\n{out}\nstderr:\n{err}");
    assert!(out.contains("type II: det"), "{out}");
    assert!(out.contains("SINGULAR: type II, constraint"), "{out}");
    assert!(out.contains("constraint: rank 2 of 3"), "{out}");
    assert!(out.contains("leg lines concurrent at"), "{out}");
    assert!(
        out.contains("moment of G about the instantaneous centre"),
        "{out}"
    );
    assert!(out.contains("uncontrolled twist ξ*"), "{out}");
    assert!(out.contains("self-stress with τ = 0"), "{out}");
    assert!(
        out.contains("1001 of 1001 analysed states singular"),
        "{out}"
    );
    assert!(
        err.contains("singular configuration") && err.contains("type II"),
        "{err}"
    );
    assert!(err.contains("constraint (rank 2"), "{err}");
}

#[test]
fn regular_variant_is_regular() {
    let (code, out, err) = rps3(&["check", "--config", "zhang2018-regular"]);
    assert_eq!(code, 0, "stdout:\n{out}\nstderr:\n{err}");
    assert!(out.contains("constraint: rank 3 of 3"), "{out}");
    assert!(out.contains("0 of 1001 analysed states singular"), "{out}");
    assert!(
        out.contains("translation along x; translation along z; rotation about y"),
        "{out}"
    );
}

#[test]
fn single_pose() {
    // The paper's robot off θ = 90°: not type II, still constraint-singular (exit 4).
    let (code, out, _) = rps3(&["check", "--config", "zhang2018", "--pose", "0,0.505,65"]);
    assert_eq!(code, 4);
    assert!(out.contains("SINGULAR: constraint"), "{out}");
    assert!(
        out.contains("type II: det") && out.contains(": regular (thresholds"),
        "{out}"
    );
    // The regular variant at a pose of its trajectory.
    let (code, out, _) = rps3(&[
        "check",
        "--config",
        "zhang2018-regular",
        "--pose",
        "0.001,0.51,65",
    ]);
    assert_eq!(code, 0, "{out}");
    // Unreachable: leg 1 of zero length (O2 at R1's x, z).
    let (code, out, _) = rps3(&["check", "--config", "zhang2018", "--pose", "0,0,90"]);
    assert_eq!(code, 4);
    assert!(out.contains("type I: SINGULAR"), "{out}");
    // Bad pose text: usage error.
    let (code, _, _) = rps3(&["check", "--config", "zhang2018", "--pose", "0,0.5"]);
    assert_eq!(code, 2);
}

#[test]
fn config_without_trajectory_needs_a_pose() {
    let dir = tempfile::tempdir().unwrap();
    let (code, text, _) = rps3(&["preset", "zhang2018-regular"]);
    assert_eq!(code, 0);
    // Drop the [trajectory] table.
    let cut = text.find("[trajectory]").expect("preset has a trajectory");
    let path = dir.path().join("robot.toml");
    std::fs::write(&path, &text[..cut]).unwrap();
    let p = path.to_str().unwrap();
    let (code, _, err) = rps3(&["check", "--config", p]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("trajectory"), "{err}");
    let (code, _, err) = rps3(&["check", "--config", p, "--pose", "0,0.5,65"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn named_pose_is_the_same_pose() {
    let positional = rps3(&[
        "check",
        "--config",
        "zhang2018-regular",
        "--pose",
        "0.001,0.51,65",
    ]);
    for named in [
        "x=0.001,z=0.51,theta=65deg",
        "theta=65 deg, z=0.51, x=1e-3",
        "x=0.001,z=0.51,pitch=25deg",
        &format!("x=0.001,z=0.51,theta={}", 65f64.to_radians()),
    ] {
        let (code, out, err) = rps3(&["check", "--config", "zhang2018-regular", "--pose", named]);
        assert_eq!(code, positional.0, "{named}: {err}");
        // The report without the line that repeats the --pose text is the same.
        let body = |s: &str| {
            s.lines()
                .filter(|l| !l.starts_with("check at --pose"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(body(&out), body(&positional.1), "{named}");
    }
    for bad in [
        "x=0,z=0.5",
        "x=0,z=0.5,theta=65deg,pitch=0.1",
        "x=0,z=0.5,roll=0.1",
        "x=0deg,z=0.5,theta=1",
        "x=0,z=0.5,theta=abc",
        "w=0,z=0.5,theta=1",
    ] {
        let (code, _, err) = rps3(&["check", "--config", "zhang2018", "--pose", bad]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("--pose"), "{bad}: {err}");
    }
}

#[test]
fn a_pose_outside_the_preset_stroke_is_refused_naming_the_leg_and_the_stroke() {
    // Every zhang2018 preset has q ∈ [−0.3, 0.3] m (docs/interface.md, Built-in robots):
    // z = 1.5 m needs q ≈ +0.8 … +1.05 m, so `check` refuses it (exit 4, type I) naming each
    // leg, its q and the stroke, instead of answering.
    for preset in ["zhang2018-regular", "zhang2018", "zhang2018-near-singular"] {
        let (code, out, err) = rps3(&["check", "--config", preset, "--pose", "0,1.5,65deg"]);
        assert_eq!(code, 4, "{preset}: {out}{err}");
        for leg in 1..=3 {
            let named = format!("leg {leg} outside its stroke (q = ");
            assert!(out.contains(&named), "{preset}: {out}");
        }
        assert!(out.contains(" m, stroke [-0.3, 0.3] m)"), "{preset}: {out}");
        if preset == "zhang2018-regular" {
            assert!(
                out.contains("leg 1 outside its stroke (q = 0.816444 m"),
                "{out}"
            );
        }
        assert!(err.contains("type I"), "{err}");
    }
    // Inside the stroke the same robot answers (exit 0).
    let (code, out, err) = rps3(&[
        "check",
        "--config",
        "zhang2018-regular",
        "--pose",
        "0,0.515,65deg",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(!out.contains("outside its stroke"), "{out}");
}
