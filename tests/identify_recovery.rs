//! `rps3 identify`'s estimator on synthetic data from the project's own coupled model
//! (docs/model.md §13): exact recovery without noise, a Monte-Carlo test of the reported σ with
//! noise, one-pass vs coupled on a strongly coupled case, and identified.toml reproducing the fit.
//!
//! The Monte-Carlo test runs 50 seeded trials of 2 s at 1 kHz in the default suite; the full
//! 50 × 10 s version is `#[ignore]`d (run it with `cargo test --release --test identify_recovery
//! -- --ignored`).

use nalgebra::Vector3;
use rps3::identify::estimate::{estimate, model_forces, one_pass_start};
use rps3::identify::prepare::{select, REVERSAL_FRACTION};
use rps3::identify::synthetic::{measurements, Noise};
use rps3::identify::{identify, Param, ParamSet, Prepare};
use rps3::kinematics::State;
use rps3::model::config::parse_config;
use rps3::model::presets::preset;
use rps3::model::{Coupling, Robot};
use std::path::Path;

/// The regular preset with an exciting trajectory (all three coordinates moving, every leg
/// reversing) and the paper's uniform friction as the nominal values.
fn nominal() -> Robot {
    let text = rps3::model::config::to_toml(&preset("zhang2018-regular").unwrap());
    let cut = text.find("[trajectory]").unwrap();
    let text = format!(
        "{}[trajectory]\nduration = 10.0\nsamples = 10001\n\
         x = {{ amplitude = 0.01, frequency = 1.0 }}\n\
         z = {{ offset = 0.505, amplitude = 0.02, frequency = 0.7, phase = 1.5707963267948966 }}\n\
         theta = {{ offset = 1.1344640137963142, amplitude = 0.1, frequency = 0.5 }}\n",
        &text[..cut]
    );
    parse_config(&text, "test", Path::new(".")).unwrap()
}

/// True per-class coefficients (μ_c P, R, S; f_v P, R, S) different from the nominal ones.
const TRUTH: [f64; 6] = [0.10, 0.15, 0.08, 40.0, 5.0, 2.0];

fn truth_robot(base: &Robot, set: ParamSet) -> (Robot, Vec<f64>) {
    let params = set.params();
    let mut values = TRUTH.to_vec();
    if set == ParamSet::FrictionPayload {
        values.extend([base.platform.mass + 1.2, 0.01, 0.005, -0.02]);
    }
    (
        rps3::identify::params::with_values(base, &params, &values),
        values,
    )
}

/// Exact states at 1 kHz over `duration` and the truth's coupled drive forces.
fn exact_data(truth: &Robot, duration: f64) -> (Vec<f64>, Vec<State>, Vec<Vector3<f64>>) {
    let n = (duration * 1000.0) as usize + 1;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let states: Vec<State> = t
        .iter()
        .map(|&t| rps3::trajectory::state_at(truth, t).unwrap())
        .collect();
    let y = model_forces(truth, &states).unwrap();
    let tau = (0..n)
        .map(|i| Vector3::new(y[3 * i], y[3 * i + 1], y[3 * i + 2]))
        .collect();
    (t, states, tau)
}

fn check_exact(set: ParamSet) {
    let nom = nominal();
    let (truth, values) = truth_robot(&nom, set);
    let (t, states, tau) = exact_data(&truth, 4.0);
    let prep = select(&nom, "exact", &t, &states, &tau, REVERSAL_FRACTION).unwrap();
    let id = estimate(&nom, &prep, set).unwrap();
    for (e, v) in id.parameters.iter().zip(&values) {
        let rel = (e.estimate - v).abs() / v.abs();
        assert!(
            e.identifiable && rel <= 1e-6,
            "{}: {} vs {v} (rel {rel:.2e}, std {:.2e})",
            e.param.name(),
            e.estimate,
            e.std
        );
    }
    assert!(
        id.residual_rms.iter().all(|r| *r < 1e-6),
        "{:?}",
        id.residual_rms
    );
}

#[test]
fn noise_free_friction_recovered_to_1e_6() {
    check_exact(ParamSet::Friction);
}

#[test]
fn noise_free_friction_and_payload_recovered_to_1e_6() {
    check_exact(ParamSet::FrictionPayload);
}

#[test]
fn noise_free_through_the_filter_is_close_and_its_bias_is_flagged() {
    // End to end (forward kinematics and Savitzky–Golay rates from q samples): the filter's bias
    // is the only error. It leaves a smooth residual (lag-1 autocorrelation near 1), so the
    // white-noise std understates the error by an order of magnitude (the revolute viscous term
    // came out 5.51 vs 5.0 with std 0.04); the std for correlated residuals covers it, and a
    // parameter it does not determine is flagged not identifiable.
    let nom = nominal();
    let (truth, values) = truth_robot(&nom, ParamSet::Friction);
    let meas = measurements(&truth, 4.0, 1000.0, &Noise::none()).unwrap();
    let (prep, id) = identify(&nom, &meas, &Prepare::default(), ParamSet::Friction).unwrap();
    eprintln!("{}", rps3::report::identification::table(&prep, &id));
    assert!(
        id.residual_autocorrelation.iter().all(|r| *r > 0.9),
        "{:?}",
        id.residual_autocorrelation
    );
    assert!(id.std_inflation > 10.0, "{}", id.std_inflation);
    for (e, v) in id.parameters.iter().zip(&values) {
        let err = (e.estimate - v).abs();
        if matches!(e.param, Param::Coulomb(_) | Param::Viscous(0)) {
            assert!(e.identifiable, "{}", e.param.name());
            assert!(
                err / v.abs() < 1e-3,
                "{}: {} vs {v}",
                e.param.name(),
                e.estimate
            );
        }
        if e.identifiable {
            // Honest error bars: the correlated std covers the filter's bias, to a few std (the
            // bias is deterministic, not a random error: measured 3.0 std_correlated at worst,
            // the revolute Coulomb coefficient, 7e-5 relative; 1.0 for the prismatic viscous).
            assert!(
                err <= 4.0 * e.std_correlated,
                "{}: error {err:.3e} vs std_correlated {:.3e} (std {:.3e})",
                e.param.name(),
                e.std_correlated,
                e.std
            );
        }
    }
    let rev = &id.parameters[4];
    assert_eq!(rev.param, Param::Viscous(1));
    assert!(
        !rev.identifiable,
        "revolute viscous {} ± {:.3e} (corr. {:.3e}) should be flagged",
        rev.estimate, rev.std, rev.std_correlated
    );
}

#[test]
fn white_noise_residuals_leave_the_std_unchanged() {
    // Exact states, white force noise: ρ ≈ 0, std_correlated ≈ std (the Monte-Carlo test below
    // validates that std).
    let nom = nominal();
    let (truth, _) = truth_robot(&nom, ParamSet::Friction);
    let (t, states, tau) = exact_data(&truth, 2.0);
    let mut x = 99u64;
    let mut next = || {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let noisy: Vec<Vector3<f64>> = tau
        .iter()
        .map(|f| f + Vector3::new(next(), next(), next()))
        .collect();
    // The rotary viscous terms are not identifiable from 2 s of noisy data (held at nominal):
    // nominal = truth there, so that holding them leaves no model error.
    let mut nom = nom;
    for p in [Param::Viscous(1), Param::Viscous(2)] {
        p.set(&mut nom, p.get(&truth));
    }
    let prep = select(&nom, "noisy", &t, &states, &noisy, REVERSAL_FRACTION).unwrap();
    let id = estimate(&nom, &prep, ParamSet::Friction).unwrap();
    assert!(
        id.residual_autocorrelation.iter().all(|r| r.abs() < 0.1),
        "{:?}",
        id.residual_autocorrelation
    );
    assert!((id.std_inflation - 1.0).abs() < 0.1, "{}", id.std_inflation);
}

/// One Monte-Carlo trial: (all identifiable estimates within 3σ of the truth, residual RMS).
fn trial(nom: &Robot, truth: &Robot, values: &[f64], duration: f64, seed: u64) -> (bool, [f64; 3]) {
    let noise = Noise {
        tau: 0.5,
        q: 1e-6,
        seed,
    };
    let meas = measurements(truth, duration, 1000.0, &noise).unwrap();
    let (prep, id) = identify(nom, &meas, &Prepare::default(), ParamSet::Friction).unwrap();
    if seed == 1000 {
        eprintln!("{}", rps3::report::identification::table(&prep, &id));
    }
    let ok = id
        .parameters
        .iter()
        .zip(values)
        .all(|(e, v)| !e.identifiable || (e.estimate - v).abs() <= 3.0 * e.std);
    (ok, id.residual_rms)
}

fn monte_carlo(duration: f64) {
    let base = nominal();
    let (truth, values) = truth_robot(&base, ParamSet::Friction);
    // The rotary viscous terms are not identifiable at these speeds (held at nominal): make the
    // nominal equal to the truth there so that holding them is not a bias.
    let mut nom = base.clone();
    for p in [Param::Viscous(1), Param::Viscous(2)] {
        p.set(&mut nom, p.get(&truth));
    }
    let trials = 50;
    let mut hits = 0;
    for seed in 0..trials {
        let (ok, rms) = trial(&nom, &truth, &values, duration, 1000 + seed);
        hits += ok as usize;
        for r in rms {
            assert!(
                (r / 0.5 - 1.0).abs() < 0.05,
                "seed {seed}: residual RMS {r}"
            );
        }
    }
    assert!(
        hits * 10 >= trials as usize * 9,
        "{hits} of {trials} within 3σ"
    );
}

#[test]
fn reported_sigma_covers_the_truth_monte_carlo_short() {
    monte_carlo(2.0);
}

#[test]
#[ignore = "50 trials of 10 s at 1 kHz: run with --ignored"]
fn reported_sigma_covers_the_truth_monte_carlo_full() {
    monte_carlo(10.0);
}

#[test]
fn one_pass_is_biased_under_strong_coupling_coupled_is_not() {
    // Large Coulomb coefficients make the normals depend strongly on the friction (loop gain
    // well above the paper's case): the one-pass model cannot fit coupled data.
    let nom = nominal();
    let params = ParamSet::Friction.params();
    let strong = [0.3, 0.3, 0.3, 40.0, 5.0, 2.0];
    let truth = rps3::identify::params::with_values(&nom, &params, &strong);
    let (t, states, tau) = exact_data(&truth, 4.0);
    let prep = select(&nom, "exact", &t, &states, &tau, REVERSAL_FRACTION).unwrap();
    let coupled = estimate(&nom, &prep, ParamSet::Friction).unwrap();
    // The one-pass fit: linear least squares on the one-pass regressor (exact for one-pass data).
    let one_pass = one_pass_start(&nom, &prep, &params).unwrap();
    let mut worst_one_pass: f64 = 0.0;
    for k in 0..3 {
        let c = &coupled.parameters[k];
        assert!(
            (c.estimate - strong[k]).abs() <= 1e-6 * strong[k],
            "{}",
            c.estimate
        );
        worst_one_pass = worst_one_pass.max((one_pass[k] - strong[k]).abs() / strong[k]);
    }
    assert!(worst_one_pass > 0.02, "one-pass bias only {worst_one_pass}");
    // The estimator with the one-pass model (Levenberg–Marquardt from that start) cannot fit the
    // coupled data either: its residual is a smooth model error, so its correlated std leaves
    // nothing identifiable and it is refused as a model that does not fit (not as "not
    // exciting"), rather than returning biased coefficients with small error bars.
    let mut op = nom.clone();
    op.friction.coupling = Coupling::OnePass;
    match estimate(&op, &prep, ParamSet::Friction) {
        Err(e) => {
            let m = e.to_string();
            assert_eq!(e.exit_code(), 4, "{m}");
            assert!(
                m.contains("does not fit") && m.contains("serially correlated"),
                "{m}"
            );
        }
        Ok(fit) => {
            // If it does return, its residual is far above the coupled fit's and its error bars
            // are inflated over the white-noise std.
            assert!(
                fit.residual_rms.iter().sum::<f64>()
                    > 100.0 * coupled.residual_rms.iter().sum::<f64>()
            );
            assert!(fit.std_inflation > 3.0, "{}", fit.std_inflation);
        }
    }
}

#[test]
fn identified_toml_loads_and_reproduces_the_fit() {
    let nom = nominal();
    let (truth, _) = truth_robot(&nom, ParamSet::Friction);
    let noise = Noise {
        tau: 0.5,
        q: 1e-6,
        seed: 7,
    };
    let meas = measurements(&truth, 2.0, 1000.0, &noise).unwrap();
    let (prep, id) = identify(&nom, &meas, &Prepare::default(), ParamSet::Friction).unwrap();
    let dir = tempfile::tempdir().unwrap();
    rps3::report::identification::write(
        &rps3::report::out_dir::OutDir::open(dir.path()).unwrap(),
        &nom,
        &prep,
        &id,
    )
    .unwrap();
    let loaded = rps3::model::config::load_config(&dir.path().join("identified.toml")).unwrap();
    for e in &id.parameters {
        assert_eq!(e.param.get(&loaded), e.estimate, "{}", e.param.name());
    }
    let y = model_forces(&loaded, &prep.states).unwrap();
    for (i, f) in id.tau_model.iter().enumerate() {
        for n in 0..3 {
            assert!((y[3 * i + n] - f[n]).abs() <= 1e-9 * f[n].abs().max(1.0));
        }
    }
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("identification.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["parameters"].as_array().unwrap().len(), 6);
    assert_eq!(json["samples_used"], id.samples_used);
    for key in [
        "name",
        "estimate",
        "std",
        "rel_std_percent",
        "nominal",
        "identifiable",
    ] {
        assert!(json["parameters"][0].get(key).is_some(), "{key}");
    }
    assert_eq!(json["residual_rms"].as_array().unwrap().len(), 3);
    assert!(json["cond"].as_f64().unwrap() >= 1.0);
    // The filter-bias check (docs/interface.md): the shift, its own noise (jackknife) and both
    // ratios, as computed.
    let fb = &json["filter_bias"];
    let b = id.filter_bias.as_ref().unwrap();
    assert_eq!(fb["jackknife_blocks"], b.jackknife_blocks);
    assert_eq!(fb["parameters"].as_array().unwrap().len(), b.shifts.len());
    for (j, s) in fb["parameters"].as_array().unwrap().iter().zip(&b.shifts) {
        assert_eq!(j["name"], s.name);
        for (key, v) in [
            ("shift", s.shift),
            ("shift_std", s.shift_std),
            ("shift_noise_std", s.shift_noise_std),
            ("shift_z", s.shift_z),
        ] {
            match j[key].as_f64() {
                Some(x) => assert!((x - v).abs() <= 1e-15 * v.abs(), "{key}: {x} vs {v}"),
                None => assert!(!v.is_finite(), "{key}: null for {v}"),
            }
        }
        assert_eq!(j["biased"], s.biased);
    }
    let svg = std::fs::read_to_string(dir.path().join("identification.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("residual"));
}
