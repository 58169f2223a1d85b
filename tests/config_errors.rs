//! Every config error path, through the built binary: `rps3 preset zhang2018` → file, edit one
//! key, `rps3 validate --config file` → exit 3 with stderr naming the file, the key and the reason.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rps3(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rps3"))
        .args(args)
        .output()
        .expect("run rps3")
}

/// The zhang2018 preset as printed by the binary.
fn preset_text() -> String {
    let out = rps3(&["preset", "zhang2018"]);
    assert_eq!(out.status.code(), Some(0));
    String::from_utf8(out.stdout).unwrap()
}

/// Replace the unique occurrence of `from` in `text` by `to`.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "pattern {from:?} not unique in\n{text}"
    );
    text.replacen(from, to, 1)
}

/// Write `text` as robot.toml in a fresh directory; returns (dir guard, path).
fn write(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.toml");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

/// Validate `path` and expect exit 3 with the file, `key` and `reason` in the message.
fn expect_error_at(path: &Path, key: &str, reason: &str) {
    let p = path.to_str().unwrap();
    let out = rps3(&["validate", "--config", p]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "stderr: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains(p), "file not named: {err}");
    assert!(
        err.contains(&format!("key `{key}`")),
        "key `{key}` not named: {err}"
    );
    assert!(err.contains(reason), "reason {reason:?} missing: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// Edit the zhang2018 preset and expect the error.
fn expect_error(from: &str, to: &str, key: &str, reason: &str) {
    let (_dir, path) = write(&edit(&preset_text(), from, to));
    expect_error_at(&path, key, reason);
}

#[test]
fn unedited_preset_is_valid() {
    let (_dir, path) = write(&preset_text());
    let out = rps3(&["validate", "--config", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("robot `zhang2018`"));
}

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("absent.toml");
    let out = rps3(&["validate", "--config", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3));
    assert!(
        err.contains(p.to_str().unwrap()) && err.contains("not a built-in robot"),
        "{err}"
    );
}

#[test]
fn directory_is_not_a_config() {
    let dir = tempfile::tempdir().unwrap();
    let out = rps3(&["validate", "--config", dir.path().to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn malformed_toml_names_the_line() {
    expect_error(
        "[platform]\n",
        "[platform\n",
        "line 17",
        "malformed TOML at line 17",
    );
}

#[test]
fn unknown_top_level_key() {
    expect_error(
        "name = ",
        "colour = \"red\"\nname = ",
        "colour",
        "unknown key",
    );
}

#[test]
fn unknown_nested_key() {
    expect_error(
        "coulomb = 0.12",
        "colomb = 0.12",
        "friction.colomb",
        "unknown key",
    );
}

#[test]
fn unknown_harmonic_key() {
    expect_error(
        "amplitude = 0.005,",
        "amplitud = 0.005,",
        "trajectory.x.amplitud",
        "unknown key",
    );
}

#[test]
fn missing_key() {
    expect_error("mass = 5.83   # kg\n", "", "platform.mass", "missing key");
}

#[test]
fn missing_table() {
    let text = preset_text();
    let start = text.find("[rod]").unwrap();
    let end = text.find("[friction]").unwrap();
    let (_dir, path) = write(&format!("{}{}", &text[..start], &text[end..]));
    expect_error_at(&path, "rod", "missing key");
}

#[test]
fn wrong_type() {
    expect_error(
        "zero_lengths = [0.505, 0.54316, 0.54316]",
        "zero_lengths = [0.505, \"long\", 0.54316]",
        "geometry.zero_lengths[1]",
        "expected a number, found a string",
    );
}

#[test]
fn wrong_array_length() {
    expect_error(
        "moment = [80.0, 80.0, 80.0]",
        "moment = [80.0, 80.0]",
        "load.moment",
        "expected an array of 3 elements, found 2",
    );
}

#[test]
fn non_finite_number() {
    expect_error(
        "[100.0, 0.0, 100.0]",
        "[100.0, inf, 100.0]",
        "load.force[1]",
        "not a finite number",
    );
}

#[test]
fn mass_not_positive() {
    expect_error("mass = 5.15", "mass = 0.0", "base.mass", "must be > 0");
}

#[test]
fn inertia_not_symmetric() {
    expect_error(
        "inertia = [0.0142, 0.0142, 0.0142]",
        "inertia = [[0.0142, 0.001, 0.0], [0.0, 0.0142, 0.0], [0.0, 0.0, 0.0142]]",
        "platform.inertia",
        "not symmetric",
    );
}

#[test]
fn inertia_not_positive_definite() {
    expect_error(
        "inertia = [0.0185, 0.0185, 0.0185]",
        "inertia = [[0.01, 0.02, 0.0], [0.02, 0.01, 0.0], [0.0, 0.0, 0.01]]",
        "rod.inertia",
        "not positive definite",
    );
}

#[test]
fn inertia_triangle_inequality() {
    expect_error(
        "inertia = [0.0502, 0.0502, 0.0502]",
        "inertia = [0.01, 0.02, 0.05]",
        "base.inertia",
        "triangle inequality",
    );
}

#[test]
fn legs_not_planar() {
    expect_error(
        "[0.15, -0.08660254037844387, 0.0], [-0.15",
        "[0.15, -0.09, 0.0], [-0.15",
        "geometry.platform_joints",
        "legs not planar",
    );
}

#[test]
fn coincident_joints() {
    expect_error(
        "[0.45, 0.0, 0.0], [-0.45, 0.0, 0.0]]",
        "[0.45, 0.0, 0.0], [0.45, 0.0, 0.0]]",
        "geometry.base_joints",
        "joints 2 and 3 coincide",
    );
}

#[test]
fn zero_length_not_positive() {
    expect_error(
        "zero_lengths = [0.505, 0.54316, 0.54316]",
        "zero_lengths = [0.505, 0.54316, -0.5]",
        "geometry.zero_lengths[2]",
        "must be > 0",
    );
}

#[test]
fn bad_stroke() {
    expect_error(
        "stroke = [-0.3, 0.3]",
        "stroke = [0.2, 0.1]",
        "geometry.stroke",
        "must be < q_max",
    );
}

#[test]
fn negative_friction_coefficient() {
    expect_error(
        "viscous = 0.02",
        "viscous = -0.02",
        "friction.viscous",
        "must be ≥ 0",
    );
}

#[test]
fn negative_friction_radius() {
    expect_error(
        "spherical_radius = 0.025",
        "spherical_radius = -0.025",
        "friction.spherical_radius",
        "must be ≥ 0",
    );
}

#[test]
fn unknown_coupling() {
    expect_error(
        "coupling = \"coupled\"",
        "coupling = \"two-pass\"",
        "friction.coupling",
        "unknown coupling",
    );
}

#[test]
fn unknown_sign() {
    expect_error(
        "sign = \"exact\"",
        "sign = \"smooth\"",
        "friction.sign",
        "unknown sign model",
    );
}

#[test]
fn tanh_needs_transition_velocity() {
    let text = edit(&preset_text(), "sign = \"exact\"", "sign = \"tanh\"");
    let text = edit(&text, "zero_velocity = 1e-12", "");
    let (_dir, path) = write(&text);
    expect_error_at(
        &path,
        "friction.transition_velocity",
        "required with sign = \"tanh\"",
    );
}

#[test]
fn too_few_samples() {
    expect_error(
        "samples = 1001",
        "samples = 1",
        "trajectory.samples",
        "between 2",
    );
}

#[test]
fn duration_not_positive() {
    expect_error(
        "duration = 1.0",
        "duration = -1.0",
        "trajectory.duration",
        "must be > 0",
    );
}

/// The preset with its harmonic trajectory replaced by `file = "poses.csv"` holding `csv`.
fn with_csv(csv: &str) -> (tempfile::TempDir, PathBuf) {
    let text = preset_text();
    let cut = text.find("[trajectory]").unwrap();
    let (dir, path) = write(&format!(
        "{}[trajectory]\nfile = \"poses.csv\"\n",
        &text[..cut]
    ));
    std::fs::write(dir.path().join("poses.csv"), csv).unwrap();
    (dir, path)
}

#[test]
fn csv_trajectory_is_read() {
    let (_dir, path) = with_csv("t,x,z,theta\n0,0,0.505,1.2\n0.5,0.001,0.505,1.2\n1,0,0.505,1.2\n");
    let out = rps3(&["validate", "--config", path.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("3 samples over 1 s"));
}

#[test]
fn csv_bad_number_names_row_and_column() {
    let (_dir, path) = with_csv("t,x,z,theta\n0,0,0.505,1.2\n0.5,0.001,oops,1.2\n1,0,0.505,1.2\n");
    expect_error_at(
        &path,
        "trajectory.file",
        "line 3 (data row 2), column `z`: not a finite number",
    );
}

#[test]
fn csv_times_must_increase() {
    let (_dir, path) = with_csv("t,x,z,theta\n0,0,0.505,1.2\n0.5,0,0.505,1.2\n0.4,0,0.505,1.2\n");
    expect_error_at(
        &path,
        "trajectory.file",
        "line 4 (data row 3), column `t`: times must increase",
    );
}

#[test]
fn csv_missing_column() {
    let (_dir, path) = with_csv("t,x,theta\n0,0,1.2\n");
    expect_error_at(&path, "trajectory.file", "missing column `z`");
}

#[test]
fn csv_file_missing() {
    let text = preset_text();
    let cut = text.find("[trajectory]").unwrap();
    let (_dir, path) = write(&format!(
        "{}[trajectory]\nfile = \"nowhere.csv\"\n",
        &text[..cut]
    ));
    expect_error_at(&path, "trajectory.file", "nowhere.csv: cannot read");
}

#[test]
fn csv_with_duration_is_rejected() {
    let text = preset_text();
    let cut = text.find("[trajectory]").unwrap();
    let (dir, path) = write(&format!(
        "{}[trajectory]\nfile = \"poses.csv\"\nsamples = 3\n",
        &text[..cut]
    ));
    std::fs::write(
        dir.path().join("poses.csv"),
        "t,x,z,theta\n0,0,0.5,1\n1,0,0.5,1\n2,0,0.5,1\n",
    )
    .unwrap();
    expect_error_at(
        &path,
        "trajectory.samples",
        "not allowed with trajectory.file",
    );
}

#[test]
fn zero_revolute_axis() {
    expect_error(
        "[geometry]   # every revolute axis is the fixed y axis\n",
        "[geometry]\nrevolute_axes = [[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n",
        "geometry.revolute_axes[1]",
        "not a usable direction",
    );
}

#[test]
fn unknown_key_in_a_friction_class() {
    expect_error(
        "\n[load]",
        "\n[friction.prismatic]\nviscus = 40.0\n\n[load]",
        "friction.prismatic.viscus",
        "unknown key",
    );
}
