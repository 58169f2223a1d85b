//! `rps3 excite` (docs/model.md §13, docs/interface.md): the CLI's outputs (a uniform ≥ 1 kHz
//! pose file at full precision that `simulate` and `check` accept; excitation.json with cond,
//! margins and the record), and the point of it: `identify` on synthetic measurements made on
//! the excitation determines the friction more precisely (about half the reported std, errors
//! consistent with it) than on the config's own trajectory.

use rps3::identify::excite::{design, Settings};
use rps3::identify::synthetic::{measurements, measurements_along, Noise};
use rps3::identify::{identify, Identification, Param, ParamSet, Prepare};
use rps3::model::presets::preset;
use rps3::model::Robot;

mod common;
use common::rps3;

#[test]
fn the_cli_writes_a_full_precision_pose_file_that_simulate_and_check_accept() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("exc");
    let (code, stdout, err) = rps3(&[
        "excite",
        "--config",
        "zhang2018-regular",
        "--out",
        out.to_str().unwrap(),
        "--harmonics",
        "2",
        "--periods",
        "2",
        "--grid",
        "40",
        "--evaluations",
        "40",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("cond of the scaled coupled Jacobian"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("excitation.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "t,x,z,theta");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    // 2 periods of 2 s at 1 kHz, uniform.
    assert_eq!(rows.len(), 4001);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i as f64 / 1000.0);
    }
    // Full precision: every cell is the shortest round-trip form of its f64.
    for l in csv.lines().skip(1).take(50) {
        for c in l.split(',') {
            assert_eq!(c.parse::<f64>().unwrap().to_string(), c);
        }
    }
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("excitation.json")).unwrap())
            .unwrap();
    let cond = js["cond"].as_f64().unwrap();
    assert!(cond > 1.0 && cond <= js["cond_start"].as_f64().unwrap());
    assert!(js["margins"]["stroke"]["min_distance"].as_f64().unwrap() > 0.0);
    assert!(
        js["margins"]["singularity"]["max_jq_cond"]
            .as_f64()
            .unwrap()
            < 200.0
    );
    assert!(!js["optimiser"]["record"].as_array().unwrap().is_empty());
    // The filter-bias bound (docs/model.md §13): reached within its default limit, for the
    // default identify filter.
    let fb = &js["margins"]["filter_bias"];
    assert_eq!(fb["limit"].as_f64(), Some(0.001));
    let rho = fb["rms_force"].as_f64().unwrap();
    assert!(rho > 0.0 && rho <= 0.001, "{rho}");
    assert_eq!(
        (fb["window_s"].as_f64(), fb["order"].as_u64()),
        (Some(0.16), Some(5))
    );
    assert!(stdout.contains("filter bias: "), "{stdout}");
    // The pose file drives simulate and check.
    let text = rps3::model::config::to_toml(&preset("zhang2018-regular").unwrap());
    let cut = text.find("[trajectory]").unwrap();
    let cfg = d.path().join("exc.toml");
    std::fs::write(
        &cfg,
        format!(
            "{}[trajectory]\nfile = {:?}\n",
            &text[..cut],
            out.join("excitation.csv").to_str().unwrap()
        ),
    )
    .unwrap();
    let sim = d.path().join("sim");
    let (code, _, err) = rps3(&[
        "simulate",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = rps3(&["check", "--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn bad_excite_options_and_configs_name_the_cause() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    for (opt, bad) in [
        ("--rate", "100"),
        ("--max-filter-bias", "0"),
        ("--window", "-1"),
        ("--order", "1"),
    ] {
        let arg = format!("{opt}={bad}");
        let (code, _, err) = rps3(&[
            "excite",
            "--config",
            "zhang2018-regular",
            "--out",
            out.to_str().unwrap(),
            &arg,
        ]);
        assert_eq!(code, 3, "{opt} {bad}: {err}");
        assert!(err.contains(&format!("key `{opt}`")), "{err}");
    }
    // No [trajectory]: no centre.
    let text = rps3::model::config::to_toml(&preset("zhang2018-regular").unwrap());
    let cut = text.find("[trajectory]").unwrap();
    let cfg = d.path().join("notraj.toml");
    std::fs::write(&cfg, &text[..cut]).unwrap();
    let (code, _, err) = rps3(&[
        "excite",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("[trajectory]"), "{err}");
}

#[test]
fn the_design_bounds_the_filter_bias_so_noise_free_estimates_stay_exact() {
    // On zhang2018-regular with its stroke, 10 s of noise-free measurements along the design,
    // identified through the default Savitzky–Golay filter: with the default bound ρ_f ≤ 1 mN
    // the Coulomb coefficients and the prismatic viscous one come out within 2e-4 relative
    // (measured ≤ 8.9e-5); without it the design fills the stroke at 1.5 Hz, ρ_f ≈ 1.8e-2 N,
    // and the revolute μ_c misses the 1e-3 tolerance of identify_recovery.rs (measured
    // 0.149803 for 0.15, 1.3e-3).
    let nominal = preset("zhang2018-regular").unwrap();
    let params: Vec<Param> = ParamSet::Friction.params();
    let truth = rps3::identify::params::with_values(&nominal, &params, &TRUTH);
    let times: Vec<f64> = (0..=10_000).map(|i| i as f64 / 1000.0).collect();
    let worst = |max_filter_bias: f64| {
        let exc = design(
            &nominal,
            &Settings {
                max_filter_bias,
                ..Settings::default()
            },
        )
        .unwrap();
        let meas = measurements_along(&truth, &times, &Noise::none(), &|t| {
            Ok(exc.trajectory.state_at(t))
        })
        .unwrap();
        let (_, id) = identify(&nominal, &meas, &Prepare::default(), ParamSet::Friction).unwrap();
        show(&format!("max_filter_bias {max_filter_bias}"), &id);
        let rel = id
            .parameters
            .iter()
            .zip(TRUTH)
            .take(4)
            .map(|(e, v)| (e.estimate - v).abs() / v)
            .fold(0.0, f64::max);
        (exc.filter_bias, rel)
    };
    let (rho, rel) = worst(rps3::identify::excite::MAX_FILTER_BIAS);
    assert!(rho <= rps3::identify::excite::MAX_FILTER_BIAS, "{rho}");
    assert!(rel < 2e-4, "bounded design: worst relative error {rel:.3e}");
    let (rho, rel) = worst(f64::INFINITY);
    assert!(rho > 1e-2, "{rho}");
    assert!(
        rel > 1e-3,
        "unbounded design: worst relative error {rel:.3e}"
    );
}

/// Per-class truth (μ_c P, R, S; f_v P, R, S), different from the preset's uniform 0.12 / 0.02
/// except the rotary viscous terms: they act at sliding speeds of mm/s, the preset's trajectory
/// does not make them identifiable (the excitation only the spherical one, loosely), and
/// `identify` holds them at nominal when not — a wrong nominal there would bias the others
/// (identify_recovery.rs does the same).
const TRUTH: [f64; 6] = [0.10, 0.15, 0.08, 40.0, 0.02, 0.02];

/// Over the three Coulomb coefficients and the prismatic viscous one (the parameters both
/// trajectories make identifiable; the rotary viscous terms act at sliding speeds of mm/s): (Σ |estimate − truth| / plausible magnitude,
/// Σ reported std / plausible magnitude), a parameter the data cannot identify counting with
/// its nominal value's error.
fn errors(id: &Identification, nominal: &Robot) -> (f64, f64) {
    let mut e = 0.0;
    let mut s = 0.0;
    for (p, v) in id.parameters.iter().zip(TRUTH).take(4) {
        let m = p.param.plausible(nominal);
        e += (p.estimate - v).abs() / m;
        s += p.std / m;
    }
    (e, s)
}

fn show(what: &str, id: &Identification) {
    eprintln!(
        "{what}: cond {:.3e}; (estimate, std, identifiable): {:?}",
        id.cond,
        id.parameters
            .iter()
            .map(|e| (e.estimate, e.std, e.identifiable))
            .collect::<Vec<_>>()
    );
}

#[test]
fn identify_on_the_excitation_determines_the_friction_better_than_the_default_trajectory() {
    let nominal = preset("zhang2018-regular").unwrap();
    let params: Vec<Param> = ParamSet::Friction.params();
    let truth = rps3::identify::params::with_values(&nominal, &params, &TRUTH);
    let duration = 10.0;
    let exc = design(
        &nominal,
        &Settings {
            evaluations: 200,
            ..Settings::default()
        },
    )
    .unwrap();
    assert!(exc.cond < exc.cond_config.unwrap(), "{:?}", exc);
    let times: Vec<f64> = (0..=(duration * 1000.0) as usize)
        .map(|i| i as f64 / 1000.0)
        .collect();
    // One error is one draw of the noise: compare the mean over seeded trials, and the
    // reported std (which the Monte-Carlo test of identify_recovery.rs validates).
    let seeds = 11..17u64;
    let (mut e_exc, mut s_exc, mut e_def, mut s_def) = (0.0, 0.0, 0.0, 0.0);
    for seed in seeds.clone() {
        let noise = Noise {
            tau: 0.5,
            q: 1e-6,
            seed,
        };
        let on_exc =
            measurements_along(&truth, &times, &noise, &|t| Ok(exc.trajectory.state_at(t)))
                .unwrap();
        let (_, id) = identify(&nominal, &on_exc, &Prepare::default(), ParamSet::Friction).unwrap();
        if seed == 11 {
            show("excitation", &id);
        }
        // The three Coulomb coefficients and the prismatic viscous one are identifiable.
        assert!(id.parameters.iter().take(4).all(|e| e.identifiable));
        let (e, s) = errors(&id, &nominal);
        e_exc += e;
        s_exc += s;
        // The preset's own trajectory (x and z harmonic, θ constant).
        let on_default = measurements(&truth, duration, 1000.0, &noise).unwrap();
        let (e, s) = match identify(
            &nominal,
            &on_default,
            &Prepare::default(),
            ParamSet::Friction,
        ) {
            Ok((_, id)) => {
                if seed == 11 {
                    show("default trajectory", &id);
                }
                errors(&id, &nominal)
            }
            Err(e) => {
                eprintln!("default trajectory: {e}");
                (f64::INFINITY, f64::INFINITY)
            }
        };
        e_def += e;
        s_def += s;
    }
    let k = seeds.count() as f64;
    let (e_exc, s_exc, e_def, s_def) = (e_exc / k, s_exc / k, e_def / k, s_def / k);
    eprintln!(
        "design cond {:.3e} (config trajectory {:?}); mean over {k} seeds of Σ|error|/plausible: \
         excitation {e_exc:.3e} (Σ std {s_exc:.3e}), default {e_def:.3e} (Σ std {s_def:.3e})",
        exc.cond, exc.cond_config
    );
    // Measured (6 seeds, the preset's stroke [−0.3, 0.3] m, filter bias ≤ 1 mN): Σ std 3.3e-3
    // on the excitation vs 1.9e-2 on the default trajectory; mean errors 3.2e-3 vs 6.3e-3: on
    // the default trajectory they come out well inside its std (0.33 Σ std), on the
    // excitation as expected of Gaussian errors (0.97 Σ std, E|e| = 0.8 σ).
    assert!(s_exc < 0.7 * s_def, "std {s_exc} vs {s_def}");
    assert!(e_exc < s_def, "error {e_exc} vs the default's std {s_def}");
    assert!(e_exc < 1.5 * s_exc, "error {e_exc} vs its std {s_exc}");
}
