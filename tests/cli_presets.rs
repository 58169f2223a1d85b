//! `rps3 presets` / `rps3 preset NAME` through the built binary, and the CLI's exit codes.

use rps3::model::config::parse_config;
use rps3::model::presets::{preset, PRESETS};
use std::path::Path;
use std::process::{Command, Output};

fn rps3(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rps3"))
        .args(args)
        .output()
        .expect("run rps3")
}

#[test]
fn every_preset_round_trips_through_a_file() {
    let dir = tempfile::tempdir().unwrap();
    for (name, desc) in PRESETS {
        let out = rps3(&["preset", name]);
        assert_eq!(out.status.code(), Some(0), "{name}");
        let text = String::from_utf8(out.stdout).unwrap();
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(&path, &text).unwrap();
        let back = std::fs::read_to_string(&path).unwrap();
        let robot = parse_config(&back, path.to_str().unwrap(), dir.path()).unwrap();
        assert_eq!(Some(robot), preset(name), "{name}");
        // The header states the changes from the paper (the preset's description).
        assert!(text.contains(desc), "{name}: description missing");
        // The file is also accepted by the binary, with the preset's name.
        let v = rps3(&["validate", "--config", path.to_str().unwrap()]);
        assert_eq!(
            v.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&v.stderr)
        );
    }
}

#[test]
fn presets_lists_every_name() {
    let out = rps3(&["presets"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), PRESETS.len());
    for (line, (name, desc)) in text.lines().zip(PRESETS) {
        assert!(line.starts_with(name), "{line}");
        assert!(line.ends_with(desc), "{line}");
    }
    for required in ["zhang2018", "zhang2018-regular"] {
        assert!(text
            .lines()
            .any(|l| l.split_whitespace().next() == Some(required)));
    }
}

#[test]
fn unknown_preset_exits_3_naming_it() {
    let out = rps3(&["preset", "zhang2019"]);
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("error: ") && err.contains("zhang2019"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn config_accepts_a_preset_name() {
    let out = rps3(&["validate", "--config", "zhang2018-regular"]);
    assert_eq!(out.status.code(), Some(0));
    let out = rps3(&["validate", "--config", "no-such-robot"]);
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stderr).contains("see `rps3 presets`"));
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        &["frobnicate"][..],
        &["check"][..],
        &["preset"][..],
        &["simulate", "--config", "zhang2018"][..],
        &["check", "--config", "zhang2018", "--pose", "0.01,0.5"][..],
        &["check", "--config", "zhang2018", "--pose", "0.01,zero,65"][..],
        &["bench", "--json=maybe"][..],
    ] {
        let out = rps3(args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn help_states_the_csv_derivative_method() {
    let out = rps3(&["simulate", "--help"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("5 nearest samples"), "{text}");
}

#[test]
fn tests_data_csv_config_loads() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/csv_trajectory.toml");
    let out = rps3(&["validate", "--config", p.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("101 samples"));
}
