//! `rps3 identify` end to end: outputs on good data, and every bad-data path's exit code and
//! message (docs/interface.md: 3 invalid input file, 4 data that cannot support the request).

use rps3::identify::data::{to_csv, Measurements};
use rps3::identify::synthetic::{measurements, Noise};
use std::path::Path;

mod common;
use common::*;

/// A config: the regular preset with trajectory `traj` (TOML lines of [trajectory]).
fn config(dir: &Path, name: &str, traj: &str) -> String {
    let text =
        rps3::model::config::to_toml(&rps3::model::presets::preset("zhang2018-regular").unwrap());
    let cut = text.find("[trajectory]").unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, format!("{}[trajectory]\n{traj}", &text[..cut])).unwrap();
    path.to_str().unwrap().to_string()
}

const EXCITING: &str = "duration = 2.0\nsamples = 2001\n\
    x = { amplitude = 0.01, frequency = 1.0 }\n\
    z = { offset = 0.505, amplitude = 0.02, frequency = 0.7, phase = 1.5707963267948966 }\n\
    theta = { offset = 1.1344640137963142, amplitude = 0.1, frequency = 0.5 }\n";

/// Synthetic noisy measurements of the config's own trajectory.
fn data(cfg: &str, duration: f64) -> Measurements {
    let robot = rps3::model::config::load_robot(cfg).unwrap();
    let noise = Noise {
        tau: 0.5,
        q: 1e-6,
        seed: 3,
    };
    measurements(&robot, duration, 1000.0, &noise).unwrap()
}

fn run_on(dir: &Path, cfg: &str, csv: &str) -> (i32, String, String) {
    let p = dir.join("meas.csv");
    std::fs::write(&p, csv).unwrap();
    let out = dir.join("out");
    rps3(&[
        "identify",
        "--config",
        cfg,
        "--data",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn good_data_writes_the_outputs_and_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "exciting", EXCITING);
    let (code, out, err) = run_on(dir.path(), &cfg, &to_csv(&data(&cfg, 2.0)));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("friction.prismatic.coulomb") && out.contains("residual RMS"));
    for f in [
        "identification.json",
        "identified.toml",
        "identification.svg",
    ] {
        assert!(dir.path().join("out").join(f).exists(), "{f}");
    }
    // identified.toml is a config the tool accepts.
    let id = dir.path().join("out/identified.toml");
    let (code, _, err) = rps3(&["validate", "--config", id.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

/// Replace the `col` field of data row `row` (1-based) with `value`.
fn set_field(csv: &str, row: usize, col: usize, value: &str) -> String {
    csv.lines()
        .enumerate()
        .map(|(i, l)| {
            if i == row {
                let mut f: Vec<&str> = l.split(',').collect();
                f[col] = value;
                f.join(",")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_bad_data_path_has_its_exit_code_and_message() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "exciting", EXCITING);
    let good = to_csv(&data(&cfg, 2.0));
    let cases: Vec<(&str, String, i32, &str)> = vec![
        (
            "missing column",
            good.replacen("tau_2", "force_2", 1),
            3,
            "missing column `tau_2`",
        ),
        ("NaN", set_field(&good, 10, 2, "NaN"), 3, "row 10"),
        (
            "not a number",
            set_field(&good, 10, 2, "x"),
            3,
            "not a number",
        ),
        ("unsorted", set_field(&good, 10, 0, "0.0075"), 3, "unsorted"),
        (
            "non-uniform",
            set_field(&good, 10, 0, "0.00905"),
            3,
            "not uniform",
        ),
        (
            "too short",
            good.lines().take(200).collect::<Vec<_>>().join("\n"),
            3,
            "too short",
        ),
    ];
    for (what, csv, code, msg) in cases {
        let (c, _, err) = run_on(dir.path(), &cfg, &csv);
        assert_eq!(c, code, "{what}: {err}");
        assert!(err.contains(msg), "{what}: {err}");
        assert!(
            err.contains("meas.csv"),
            "{what}: the message names the file: {err}"
        );
    }
    // At rest: the legs do not move.
    let mut rest = data(&cfg, 2.0);
    let q0 = rest.q[0];
    rest.q.iter_mut().for_each(|q| *q = q0);
    let (c, _, err) = run_on(dir.path(), &cfg, &to_csv(&rest));
    assert_eq!(c, 4, "{err}");
    assert!(
        err.contains("not exciting") && err.contains("do not move"),
        "{err}"
    );
    // A motion that never reverses: a quarter period of a slow z sine, every leg extending.
    let mono = config(
        dir.path(),
        "monotonic",
        "duration = 2.0\nsamples = 2001\n\
         x = { offset = 0.0 }\n\
         z = { offset = 0.5, amplitude = 0.02, frequency = 0.1 }\n\
         theta = { offset = 1.1344640137963142 }\n",
    );
    let (c, _, err) = run_on(dir.path(), &mono, &to_csv(&data(&mono, 2.0)));
    assert_eq!(c, 4, "{err}");
    assert!(
        err.contains("never reverses") && err.contains("leg 1"),
        "{err}"
    );
    // Forces buried in noise (σ = 20 kN): no Coulomb coefficient is identifiable.
    let mut w = data(&cfg, 2.0);
    let mut g = rps3::identify::synthetic::Gaussian::new(11);
    w.tau
        .iter_mut()
        .for_each(|f| f.iter_mut().for_each(|v| *v += 2e4 * g.sample()));
    let (c, _, err) = run_on(dir.path(), &cfg, &to_csv(&w));
    assert_eq!(c, 4, "{err}");
    assert!(err.contains("not exciting"), "{err}");
}

#[test]
fn bad_command_line_is_exit_2() {
    let (c, _, err) = rps3(&[
        "identify",
        "--config",
        "zhang2018-regular",
        "--data",
        "m.csv",
        "--out",
        "o",
        "--params",
        "everything",
    ]);
    assert_eq!(c, 2, "{err}");
}
