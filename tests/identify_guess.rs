//! `[identify] guess` (docs/interface.md; docs/model.md §13): the pose whose nearest assembly
//! mode the forward kinematics takes at the first measured sample. Read, validated (every key
//! named, magnitudes bounded), written back; used by `identify` in place of the `[trajectory]`
//! pose at t = 0, so a config without a trajectory can be identified, and a guess near another
//! assembly mode makes the poses follow that mode.

use rps3::identify::synthetic::{measurements, Noise};
use rps3::identify::{identify, prepare, ParamSet, Prepare};
use rps3::kinematics::forward::assembly_modes;
use rps3::model::config::{parse_config, to_toml};
use rps3::model::presets::preset;
use std::path::Path;

mod common;
use common::*;

/// The regular preset with an exciting 2 s trajectory (as tests/identify_cli.rs) and `extra`.
fn config(extra: &str, with_trajectory: bool) -> String {
    let text = to_toml(&preset("zhang2018-regular").unwrap());
    let cut = text.find("[trajectory]").unwrap();
    let traj = "[trajectory]\nduration = 2.0\nsamples = 2001\n\
        x = { amplitude = 0.01, frequency = 1.0 }\n\
        z = { offset = 0.505, amplitude = 0.02, frequency = 0.7, phase = 1.5707963267948966 }\n\
        theta = { offset = 1.1344640137963142, amplitude = 0.1, frequency = 0.5 }\n";
    format!(
        "{}{}{extra}",
        &text[..cut],
        if with_trajectory { traj } else { "" }
    )
}

fn parse(text: &str) -> rps3::Result<rps3::Robot> {
    parse_config(text, "g.toml", Path::new("."))
}

/// The trajectory's pose at t = 0 (x, z, θ).
const X0: [f64; 3] = [0.0, 0.525, 1.1344640137963142];

#[test]
fn guess_reads_and_round_trips() {
    let r = parse(&config(
        "\n[identify]\nguess = { x = 0.0, z = 0.525, theta = 1.1344640137963142 }\n",
        true,
    ))
    .unwrap();
    assert_eq!(r.identify.as_ref().unwrap().guess, Some(X0));
    let text = to_toml(&r);
    assert!(text.contains("[identify]"), "{text}");
    assert_eq!(parse(&text).unwrap(), r);
    // An empty table is allowed (no guess), and round-trips too.
    let e = parse(&config("\n[identify]\n", true)).unwrap();
    assert_eq!(e.identify.as_ref().unwrap().guess, None);
    assert_eq!(parse(&to_toml(&e)).unwrap(), e);
}

#[test]
fn bad_guess_is_exit_3_naming_the_key() {
    let cases = [
        (
            "guess = { x = 0.0, y = 0.0, theta = 1.13 }",
            "identify.guess.y",
            "unknown key",
        ),
        (
            "guess = { x = 0.0, z = 0.525 }",
            "identify.guess.theta",
            "missing",
        ),
        (
            "guess = { x = 0.0, z = 0.525, theta = 65.0 }",
            "identify.guess.theta",
            "degrees",
        ),
        (
            "guess = { x = 0.0, z = 1e6, theta = 1.13 }",
            "identify.guess.z",
            "implausible",
        ),
        (
            "guess = { x = 0.0, z = nan, theta = 1.13 }",
            "identify.guess.z",
            "",
        ),
        ("window = 0.2", "identify", "window"),
    ];
    for (line, key, words) in cases {
        let e = parse(&config(&format!("\n[identify]\n{line}\n"), true)).unwrap_err();
        let m = e.to_string();
        assert_eq!(e.exit_code(), 3, "{line}: {m}");
        assert!(m.contains(key) && m.contains(words), "{line}: {m}");
    }
}

#[test]
fn a_config_without_trajectory_identifies_from_its_guess() {
    let truth = parse(&config("", true)).unwrap();
    let noise = Noise {
        tau: 0.5,
        q: 1e-6,
        seed: 3,
    };
    let meas = measurements(&truth, 2.0, 1000.0, &noise).unwrap();
    // No [trajectory], no guess: the assembly mode to follow is not defined (exit 3).
    let bare = parse(&config("", false)).unwrap();
    let e = identify(&bare, &meas, &Prepare::default(), ParamSet::Friction).unwrap_err();
    assert_eq!(e.exit_code(), 3, "{e}");
    assert!(e.to_string().contains("[identify] guess"), "{e}");
    // With [identify] guess at the start pose: the same fit as from the trajectory.
    let guessed = parse(&config(
        "\n[identify]\nguess = { x = 0.0, z = 0.525, theta = 1.1344640137963142 }\n",
        false,
    ))
    .unwrap();
    let (_, a) = identify(&guessed, &meas, &Prepare::default(), ParamSet::Friction).unwrap();
    let (_, b) = identify(&truth, &meas, &Prepare::default(), ParamSet::Friction).unwrap();
    assert_eq!(a.parameters, b.parameters);
    // Prepare::guess (the CLI's and Python's explicit guess) overrides the config's.
    let p = Prepare {
        guess: Some(rps3::kinematics::Pose::new(X0[0], X0[1], X0[2])),
        ..Prepare::default()
    };
    let (_, c) = identify(&bare, &meas, &p, ParamSet::Friction).unwrap();
    assert_eq!(c.parameters, b.parameters);
}

#[test]
fn the_guess_picks_the_assembly_mode() {
    let truth = parse(&config("", true)).unwrap();
    let meas = measurements(&truth, 2.0, 1000.0, &Noise::none()).unwrap();
    let modes = assembly_modes(&truth, &meas.q[0]);
    assert!(modes.len() >= 2, "{modes:?}");
    let d = |m: &rps3::kinematics::Pose| (m.x - X0[0]).abs() + (m.z - X0[1]).abs();
    let other = modes
        .iter()
        .copied()
        .find(|m| d(m) > 1e-3)
        .expect("a second assembly mode");
    let settings = |g: rps3::kinematics::Pose| Prepare {
        guess: Some(g),
        ..Prepare::default()
    };
    // From the trajectory's mode: the poses are the trajectory's (to the filter edge).
    let own = prepare(&truth, &meas, &Prepare::default()).unwrap();
    let m = own.dropped_edges / 2;
    let want = rps3::trajectory::state_at(&truth, meas.t[m]).unwrap().pos;
    assert!((own.states[0].pos - want).amax() < 1e-9);
    // From a guess at the other mode: the poses follow that mode, far from the trajectory.
    match prepare(&truth, &meas, &settings(other)) {
        Ok(p) => assert!(
            (p.states[0].pos - want).amax() > 1e-3,
            "{:?}",
            p.states[0].pos
        ),
        // The other mode may leave the workspace or reach a singularity along the samples:
        // then the message names the sample.
        Err(e) => assert!(e.to_string().contains("row"), "{e}"),
    }
}

#[test]
fn identify_cli_uses_the_config_guess() {
    let dir = tempfile::tempdir().unwrap();
    let truth = parse(&config("", true)).unwrap();
    let noise = Noise {
        tau: 0.5,
        q: 1e-6,
        seed: 3,
    };
    let meas = measurements(&truth, 2.0, 1000.0, &noise).unwrap();
    let csv = dir.path().join("meas.csv");
    std::fs::write(&csv, rps3::identify::data::to_csv(&meas)).unwrap();
    let run = |cfg_text: &str, name: &str| {
        let cfg = dir.path().join(format!("{name}.toml"));
        std::fs::write(&cfg, cfg_text).unwrap();
        let out = dir.path().join(name);
        rps3(&[
            "identify",
            "--config",
            cfg.to_str().unwrap(),
            "--data",
            csv.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (code, _, err) = run(&config("", false), "bare");
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("[identify] guess"), "{err}");
    let (code, out, err) = run(
        &config(
            "\n[identify]\nguess = { x = 0.0, z = 0.525, theta = 1.1344640137963142 }\n",
            false,
        ),
        "guessed",
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("friction.prismatic.coulomb"), "{out}");
    // identified.toml keeps the guess and loads.
    let id = std::fs::read_to_string(dir.path().join("guessed/identified.toml")).unwrap();
    assert!(
        id.contains("[identify]") && id.contains("guess = {"),
        "{id}"
    );
    assert!(parse(&id).is_ok());
}
