//! `rps3 fk` (docs/interface.md): JSON and table output, exit codes 2 (bad --q), 3 (bad config),
//! 4 (no real assembly / unreachable q).

use std::process::Command;

fn rps3(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rps3"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn json_lists_every_mode_with_pose_rotation_residual_and_label() {
    let out = rps3(&[
        "fk",
        "--config",
        "zhang2018-regular",
        "--q",
        "0.01,-0.01,0",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1);
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert!(!modes.is_empty());
    let (mut above, mut below) = (0, 0);
    for m in modes {
        let p: Vec<f64> = serde_json::from_value(m["position"].clone()).unwrap();
        let r: Vec<Vec<f64>> = serde_json::from_value(m["rotation"].clone()).unwrap();
        assert_eq!((p.len(), r.len(), r[0].len()), (3, 3, 3));
        assert!(m["residual"].as_f64().unwrap() <= 1e-10);
        assert_eq!(m["coordinates"]["z"].as_f64().unwrap(), p[2]);
        assert!(m["label"].as_str().unwrap().contains("/J"));
        if p[2] > 0.0 {
            above += 1
        } else {
            below += 1
        }
    }
    // Both sides of the base plane.
    assert!(above > 0 && below > 0, "{text}");
    // The table says how many.
    let out = rps3(&["fk", "--config", "zhang2018-regular", "--q", "0.01,-0.01,0"]);
    assert!(out.status.success());
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains(&format!("{} real assembly modes", modes.len())),
        "{table}"
    );
}

#[test]
fn exit_codes() {
    // Bad --q: usage error.
    for bad in ["0,0", "a,0,0", "0,0,nan"] {
        let out = rps3(&["fk", "--config", "zhang2018-regular", "--q", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
    }
    // Unknown config: 3.
    let out = rps3(&["fk", "--config", "no-such-robot", "--q", "0,0,0"]);
    assert_eq!(out.status.code(), Some(3));
    // A leg length ρ = q + L ≤ 0: 4, naming the leg (the preset without its stroke, which
    // would refuse q = −2 m first).
    let (code, text, _) = {
        let o = rps3(&["preset", "zhang2018-regular"]);
        (o.status.code(), String::from_utf8(o.stdout).unwrap(), ())
    };
    assert_eq!(code, Some(0));
    let dir = tempfile::tempdir().unwrap();
    let free = dir.path().join("free.toml");
    let unlimited = text.replacen("stroke = [-0.3, 0.3]", "", 1);
    assert_ne!(unlimited, text);
    std::fs::write(&free, unlimited).unwrap();
    let out = rps3(&["fk", "--config", free.to_str().unwrap(), "--q", "0,-2,0"]);
    assert_eq!(out.status.code(), Some(4));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("leg 2") && !err.contains("stroke"), "{err}");
    // Outside the preset's stroke [−0.3, 0.3] m: 4, naming the leg and the stroke.
    let out = rps3(&["fk", "--config", "zhang2018-regular", "--q", "0,-0.45,0"]);
    assert_eq!(out.status.code(), Some(4));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("leg 2") && err.contains("outside the stroke [-0.3, 0.3] m"),
        "{err}"
    );
    // Legs too short for the platform to fit (inside the stroke): no real assembly, 4.
    let out = rps3(&[
        "fk",
        "--config",
        "zhang2018-regular",
        "--q",
        "-0.29,-0.29,-0.29",
    ]);
    assert_eq!(out.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no real assembly"));
}
