use super::*;
use crate::model::presets::PRESETS;
use proptest::prelude::*;
use toml::Table;
fn parse(text: &str) -> Result<Robot> {
    parse_config(text, "test.toml", Path::new("."))
}

fn key_of(e: Error) -> (String, String) {
    match e {
        Error::Config { file, key, reason } => {
            assert_eq!(file, "test.toml");
            (key, reason)
        }
        other => panic!("expected a config error, got {other:?}"),
    }
}

/// The zhang2018 preset's text with `from` replaced by `to` (exactly once).
fn edited(from: &str, to: &str) -> String {
    let text = to_toml(&preset("zhang2018").unwrap());
    assert_eq!(text.matches(from).count(), 1, "pattern {from:?} not unique");
    text.replacen(from, to, 1)
}

#[test]
fn every_preset_round_trips() {
    for (name, _) in PRESETS {
        let r = preset(name).unwrap();
        let text = to_toml(&r);
        let back = parse(&text).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        assert_eq!(back, r, "{name}");
        assert!(text.contains("Built-in robot"), "{name}");
    }
}

#[test]
fn general_robot_round_trips() {
    let mut r = preset("zhang2018-regular").unwrap();
    r.name = "odd \"name\" \\ é".into();
    r.platform.inertia = Matrix3::new(
        0.03, 0.001, -0.002, 0.001, 0.02, 0.0005, -0.002, 0.0005, 0.025,
    );
    r.platform.com = Vector3::new(0.001, -0.002, 0.1 / 3.0);
    r.geometry.stroke = Some([-0.1, 0.25]);
    r.friction.sign = SignModel::Tanh {
        transition_velocity: 1e-4,
    };
    r.friction.coupling = Coupling::OnePass;
    r.gravity = Vector3::new(1e-300, -0.0, -9.81);
    let text = to_toml(&r);
    let back = parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back, r);
    assert!(!text.contains("Based on built-in robot"));
}

#[test]
fn modified_preset_is_marked() {
    let mut r = preset("zhang2018").unwrap();
    r.platform.mass = 6.0;
    assert!(to_toml(&r).contains("with further modifications"));
}

#[test]
fn defaults_apply() {
    let text = "[geometry]\nbase_joints = [[0,0.2,0],[0.4,0,0],[-0.4,0,0]]\n\
                platform_joints = [[0,0.1,0],[0.1,-0.1,0],[-0.1,-0.1,0]]\nzero_lengths = [0.5,0.5,0.5]\n\
                [platform]\nmass = 1\ninertia = [1,1,1]\n[base]\nmass = 1\ncom_from_revolute = 0.1\ninertia = [1,1,1]\n\
                [rod]\nmass = 1\ncom_from_spherical = 0.1\ninertia = [1,1,1]\n";
    let r = parse(text).unwrap();
    assert_eq!(r.name, "test");
    assert_eq!(r.gravity, Vector3::new(0.0, 0.0, -G0));
    assert_eq!(r.friction, Friction::none());
    assert_eq!(r.load.force, Vector3::zeros());
    assert_eq!(r.trajectory, None);
    assert_eq!(r.platform.com, Vector3::zeros());
}

#[test]
fn harmonic_defaults_and_constants() {
    let r = parse(&edited(
        "theta = { offset = 1.5707963267948966, amplitude = 0.0, frequency = 1.0, phase = 0.0 }",
        "theta = 1.25",
    ))
    .unwrap();
    let r2 = parse(&edited(
        "x = { offset = 0.0, amplitude = 0.005, frequency = 1.0, phase = 0.0 }",
        "x = { amplitude = 0.005 }",
    ))
    .unwrap();
    match (r.trajectory.unwrap().source, r2.trajectory.unwrap().source) {
        (TrajectorySource::Harmonic { coords: a }, TrajectorySource::Harmonic { coords: b }) => {
            assert_eq!(a[2], Harmonic::constant(1.25));
            assert_eq!(
                b[0],
                Harmonic {
                    offset: 0.0,
                    amplitude: 0.005,
                    frequency: 1.0,
                    phase: 0.0
                }
            );
        }
        _ => panic!("expected harmonic"),
    }
}

#[test]
fn error_keys() {
    let cases: &[(&str, &str, &str, &str)] = &[
        ("mass = 5.83", "mass = -1.0", "platform.mass", "> 0"),
        (
            "mass = 5.83",
            "masss = 5.83",
            "platform.masss",
            "unknown key",
        ),
        (
            "coulomb = 0.12",
            "coulomb = -0.12",
            "friction.coulomb",
            "≥ 0",
        ),
        (
            "coulomb = 0.12",
            "coulomb = nan",
            "friction.coulomb",
            "finite",
        ),
        (
            "coulomb = 0.12",
            "coulomb = \"a\"",
            "friction.coulomb",
            "a number",
        ),
        (
            "[0.505, 0.54316, 0.54316]",
            "[0.505, 0.0, 0.54316]",
            "geometry.zero_lengths[1]",
            "> 0",
        ),
        (
            "[0.505, 0.54316, 0.54316]",
            "[0.505, 0.5]",
            "geometry.zero_lengths",
            "3 elements",
        ),
        (
            "coupling = \"coupled\"",
            "coupling = \"twice\"",
            "friction.coupling",
            "unknown coupling",
        ),
        (
            "sign = \"exact\"",
            "sign = \"cubic\"",
            "friction.sign",
            "unknown sign",
        ),
        (
            "samples = 1001",
            "samples = 1",
            "trajectory.samples",
            "between 2",
        ),
        (
            "samples = 1001",
            "samples = 1001.0",
            "trajectory.samples",
            "integer",
        ),
        (
            "duration = 1.0",
            "duration = 0.0",
            "trajectory.duration",
            "> 0",
        ),
        (
            "inertia = [0.0142, 0.0142, 0.0142]",
            "inertia = [0.01, 0.01, 0.03]",
            "platform.inertia",
            "triangle",
        ),
        (
            "inertia = [0.0142, 0.0142, 0.0142]",
            "inertia = [0.01, -0.01, 0.01]",
            "platform.inertia",
            "positive definite",
        ),
        (
            "inertia = [0.0142, 0.0142, 0.0142]",
            "inertia = [[0.01, 0.001, 0], [0.002, 0.01, 0], [0, 0, 0.01]]",
            "platform.inertia",
            "not symmetric",
        ),
        (
            "0.17320508075688773",
            "0.18",
            "geometry.platform_joints",
            "not planar",
        ),
        (
            "[0.45, 0.0, 0.0], [-0.45, 0.0, 0.0]]",
            "[0.45, 0.0, 0.0], [0.45, 0.0, 0.0]]",
            "geometry.base_joints",
            "coincide",
        ),
    ];
    for (from, to, key, reason) in cases {
        let text = to_toml(&preset("zhang2018").unwrap());
        assert!(text.contains(from), "{from}");
        let text = text.replacen(from, to, 1);
        let (k, r) = key_of(parse(&text).expect_err(to));
        assert_eq!(&k, key, "{to}: {r}");
        assert!(r.contains(reason), "{to}: {r}");
    }
}

#[test]
fn malformed_toml_names_line() {
    let (k, r) = key_of(parse("name = \"a\"\n\n[geometry\n").unwrap_err());
    assert_eq!(k, "line 3");
    assert!(r.contains("line 3"), "{r}");
}

#[test]
fn missing_keys() {
    let (k, _) = key_of(parse(&edited("mass = 5.83   # kg\n", "")).unwrap_err());
    assert_eq!(k, "platform.mass");
    let (k, r) = key_of(
        parse(&edited("zero_velocity = 1e-12", "").replacen(
            "sign = \"exact\"",
            "sign = \"tanh\"",
            1,
        ))
        .unwrap_err(),
    );
    assert_eq!(k, "friction.transition_velocity", "{r}");
    let (k, _) = key_of(
        parse(&edited(
            "zero_velocity = 1e-12",
            "transition_velocity = 0.1",
        ))
        .unwrap_err(),
    );
    assert_eq!(k, "friction.transition_velocity");
}

#[test]
fn bad_stroke() {
    let (k, _) =
        key_of(parse(&edited("stroke = [-0.3, 0.3]", "stroke = [0.1, -0.1]")).unwrap_err());
    assert_eq!(k, "geometry.stroke");
}

#[test]
fn csv_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let csv =
        "# poses\nt, x, z, theta\n0, 0, 0.5, 1.5\n0.1, 0.001, 0.5, 1.5\n0.3, 0.002, 0.5, 1.5\n";
    std::fs::write(dir.path().join("p.csv"), csv).unwrap();
    let mut text = to_toml(&preset("zhang2018").unwrap());
    let cut = text.find("[trajectory]").unwrap();
    text.truncate(cut);
    text.push_str("[trajectory]\nfile = \"p.csv\"\n");
    let r = parse_config(&text, "c.toml", dir.path()).unwrap();
    let tr = r.trajectory.clone().unwrap();
    assert_eq!(tr.samples, 3);
    assert!((tr.duration - 0.3).abs() < 1e-15);
    // Writing back keeps the relative path.
    assert_eq!(parse_config(&to_toml(&r), "c.toml", dir.path()).unwrap(), r);
    // Errors: bad number (line 4 = second data row), decreasing time, extra column, too few rows.
    for (content, needle) in [
        (
            "t,x,z,theta\n0,0,0.5,1\n0.1,abc,0.5,1\n0.2,0,0.5,1\n",
            "line 3 (data row 2), column `x`",
        ),
        (
            "t,x,z,theta\n0,0,0.5,1\n0.1,0,0.5,1\n0.1,0,0.5,1\n",
            "column `t`: times must increase",
        ),
        ("t,x,z,theta,w\n0,0,0.5,1,1\n", "unknown column `w`"),
        ("t,x,theta\n0,0,1\n", "missing column `z`"),
        ("t,x,z,theta\n0,0,0.5,1\n0.1,0,0.5,1\n", "at least 3"),
        ("t,x,z,theta\n0,0,0.5,1\n0.1,0,0.5\n0.2,0,0.5,1\n", "line 3"),
    ] {
        std::fs::write(dir.path().join("p.csv"), content).unwrap();
        match parse_config(&text, "c.toml", dir.path()) {
            Err(Error::Config { key, reason, .. }) => {
                assert_eq!(key, "trajectory.file");
                assert!(reason.contains(needle), "{reason}");
                assert!(reason.contains("p.csv"), "{reason}");
            }
            other => panic!("{content}: {other:?}"),
        }
    }
    let with_dur = text.replacen("file = ", "duration = 1.0\nfile = ", 1);
    let (k, _) = match parse_config(&with_dur, "test.toml", dir.path()) {
        Err(e) => key_of(e),
        Ok(_) => panic!("duration with file accepted"),
    };
    assert_eq!(k, "trajectory.duration");
}

#[test]
fn load_robot_resolution() {
    assert_eq!(
        load_robot("zhang2018").unwrap(),
        preset("zhang2018").unwrap()
    );
    match load_robot("/nonexistent/nothing.toml") {
        Err(Error::Config { file, reason, .. }) => {
            assert_eq!(file, "/nonexistent/nothing.toml");
            assert!(reason.contains("rps3 presets"));
        }
        other => panic!("{other:?}"),
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.toml");
    std::fs::write(&p, to_toml(&preset("zhang2018-regular").unwrap())).unwrap();
    assert_eq!(
        load_robot(p.to_str().unwrap()).unwrap(),
        preset("zhang2018-regular").unwrap()
    );
    // A directory exists but is not a readable config.
    assert!(matches!(
        load_robot(dir.path().to_str().unwrap()),
        Err(Error::Config { .. })
    ));
}

proptest! {
    #[test]
    fn floats_round_trip(bits in any::<u64>()) {
        let x = f64::from_bits(bits);
        let text = format!("v = {}", fmt_f64(x));
        let t: Table = text.parse().unwrap();
        let y = t["v"].as_float().unwrap();
        prop_assert!(y.to_bits() == x.to_bits() || (x.is_nan() && y.is_nan()));
    }

    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,200}") {
        let _ = parse(&s);
    }

    /// One value of a valid config replaced by an odd one: an error or a robot, never a panic;
    /// and whatever parses must write back to an equal robot.
    #[test]
    fn mutated_values_never_panic(line in 0usize..60, pick in 0usize..16, x in any::<f64>()) {
        let odd = [
            "0", "-1", "nan", "-inf", "1e308", "\"text\"", "[]", "[1, 2]", "{}", "true",
            "[[1, 0, 0], [0, 1, 0], [0, 0]]", "[0.0, 0.0, 0.0]", "9223372036854775807", "-0.0",
            "[[0,0,0],[0,0,0],[0,0,0]]",
        ];
        let value = if pick < odd.len() { odd[pick].to_string() } else { fmt_f64(x) };
        let text = to_toml(&preset("zhang2018-regular").unwrap());
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let eq: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
        let i = eq[line % eq.len()];
        let key = lines[i].split(" = ").next().unwrap_or("").to_string();
        lines[i] = format!("{key} = {value}");
        if let Ok(r) = parse(&lines.join("\n")) {
            prop_assert_eq!(parse(&to_toml(&r)).ok(), Some(r));
        }
    }
}

#[test]
fn explicit_y_axes_give_the_same_robot() {
    let r0 = preset("zhang2018").unwrap();
    for axes in [
        "[[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]",
        "[[0, 2, 0], [0, 0.5, 0], [0, 1, 0]]",
    ] {
        let r = parse(&edited(
            "[geometry]   # every revolute axis is the fixed y axis\n",
            &format!("[geometry]\nrevolute_axes = {axes}\n"),
        ))
        .unwrap();
        assert_eq!(r, r0, "{axes}");
    }
}

#[test]
fn bad_revolute_axes() {
    for (axes, key, reason) in [
        (
            "[[0, 1, 0], [0, 0, 0], [0, 1, 0]]",
            "geometry.revolute_axes[1]",
            "not a usable direction",
        ),
        (
            "[[0, 1, 0], [0, 1, 0], [1e308, 1e308, 0]]",
            "geometry.revolute_axes[2]",
            "not a usable direction",
        ),
        (
            "[[0, 1, 0], [nan, 1, 0], [0, 1, 0]]",
            "geometry.revolute_axes[1][0]",
            "not a finite number",
        ),
        (
            "[[0, 1, 0], [0, 1, 0]]",
            "geometry.revolute_axes",
            "3 elements",
        ),
    ] {
        let (k, r) = key_of(
            parse(&edited(
                "[geometry]   # every revolute axis is the fixed y axis\n",
                &format!("[geometry]\nrevolute_axes = {axes}\n"),
            ))
            .unwrap_err(),
        );
        assert_eq!(k, key, "{axes}: {r}");
        assert!(r.contains(reason), "{axes}: {r}");
    }
}

#[test]
fn degenerate_platform_triangle() {
    let (k, r) = key_of(
        parse(&edited(
            "[0.0, 0.17320508075688773, -0.0]",
            "[0.0, -0.08660254037844387, 0.0]",
        ))
        .unwrap_err(),
    );
    assert_eq!(k, "geometry.platform_joints", "{r}");
    assert!(r.contains("degenerate"), "{r}");
}

#[test]
fn per_class_friction_defaults() {
    use crate::model::ClassFriction;
    let r = parse(&edited(
        "revolute_radius = ",
        "static = 0.15\nrevolute_radius = ",
    ))
    .unwrap();
    let all = ClassFriction {
        coulomb: 0.12,
        stiction: 0.15,
        viscous: 0.02,
    };
    assert_eq!(
        (
            r.friction.prismatic,
            r.friction.revolute,
            r.friction.spherical
        ),
        (all, all, all)
    );
    let text = to_toml(&preset("zhang2018").unwrap()).replacen(
        "\n[load]",
        "\n[friction.prismatic]\ncoulomb = 0.1\nviscous = 40.0\n\
         [friction.spherical]\nstatic = 0.3\n\n[load]",
        1,
    );
    let r = parse(&text).unwrap();
    assert_eq!(
        r.friction.prismatic,
        ClassFriction {
            coulomb: 0.1,
            stiction: 0.1,
            viscous: 40.0
        }
    );
    assert_eq!(r.friction.revolute, ClassFriction::new(0.12, 0.02));
    assert_eq!(
        r.friction.spherical,
        ClassFriction {
            coulomb: 0.12,
            stiction: 0.3,
            viscous: 0.02
        }
    );
    assert!(!r.friction.is_uniform());
    assert_eq!(r.friction.reference_coulomb(), 0.12);
    // Round trip of a per-class robot, and of one with a top-level static.
    let back = parse(&to_toml(&r)).unwrap();
    assert_eq!(back, r);
    let mut r2 = r.clone();
    r2.friction.prismatic.stiction = 0.2;
    r2.friction.revolute = r2.friction.prismatic;
    assert_eq!(parse(&to_toml(&r2)).unwrap(), r2);
}

#[test]
fn per_class_friction_errors() {
    let with = |extra: &str| {
        to_toml(&preset("zhang2018").unwrap()).replacen(
            "\n[load]",
            &format!("\n{extra}\n[load]"),
            1,
        )
    };
    for (extra, key, reason) in [
        (
            "[friction.prismatic]\ncolomb = 0.1\n",
            "friction.prismatic.colomb",
            "unknown key",
        ),
        (
            "[friction.revolute]\ncoulomb = -0.1\n",
            "friction.revolute.coulomb",
            "must be ≥ 0",
        ),
        (
            "[friction.revolute]\ncoulomb = 0.2\nstatic = 0.1\n",
            "friction.revolute.static",
            "must be ≥",
        ),
        (
            "[friction.helical]\ncoulomb = 0.2\n",
            "friction.helical",
            "unknown key",
        ),
    ] {
        let (k, r) = key_of(parse(&with(extra)).unwrap_err());
        assert_eq!(k, key, "{extra}: {r}");
        assert!(r.contains(reason), "{extra}: {r}");
    }
    // A top-level static below a class's own coulomb names the top-level key.
    let (k, r) = key_of(
        parse(&with("[friction.spherical]\ncoulomb = 0.2\n").replacen(
            "revolute_radius = ",
            "static = 0.12\nrevolute_radius = ",
            1,
        ))
        .unwrap_err(),
    );
    assert_eq!(k, "friction.static", "{r}");
    assert!(r.contains("spherical"), "{r}");
}

#[test]
fn errors_carry_line_and_column() {
    let text = edited("mass = 5.83", "mass = -1.0");
    let line = text
        .lines()
        .position(|l| l.starts_with("mass = -1.0"))
        .unwrap()
        + 1;
    let (k, r) = key_of(parse(&text).unwrap_err());
    assert_eq!(k, "platform.mass");
    assert!(r.contains(&format!("(line {line}, column 8)")), "{r}");
    let text = edited("coulomb = 0.12", "coulomb = \"x\"");
    let line = text
        .lines()
        .position(|l| l.starts_with("coulomb = \"x\""))
        .unwrap()
        + 1;
    let (k, r) = key_of(parse(&text).unwrap_err());
    assert_eq!(k, "friction.coulomb");
    assert!(r.contains("expected a number, found a string"), "{r}");
    assert!(r.contains(&format!("line {line}")), "{r}");
}

#[test]
fn general_trajectory_round_trips() {
    // Tangent axes, task (z, roll, pitch), a guess: to_toml and back give the same robot.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut r = super::load_config(&dir.join("tangent_3rps.toml")).unwrap();
    assert_eq!(
        r.task_coordinates(),
        crate::kinematics::TaskCoordinates::HEAVE_ROLL_PITCH
    );
    assert_eq!(r.task_coordinate_names(), ["z", "roll", "pitch"]);
    assert!(!r.is_paper_family());
    r.trajectory.as_mut().unwrap().guess = [0.001, -0.002, 0.0];
    let text = to_toml(&r);
    assert!(
        text.contains("guess = { x = 0.001, y = -0.002, yaw = 0.0 }"),
        "{text}"
    );
    assert_eq!(parse(&text).unwrap(), r);
    // The paper's presets keep (x, z, θ).
    let p = preset("zhang2018-regular").unwrap();
    assert!(p.is_paper_family());
    assert_eq!(p.task_coordinate_names(), ["x", "z", "theta"]);
}
