//! The filter-bias check of `identify` (docs/model.md §13, src/identify/bias.rs): on a fast,
//! large excitation (the wide-stroke regular preset, noise-free) the default Savitzky–Golay
//! window biases the revolute Coulomb coefficient by many std and the check names it; on the
//! README's default case (the preset without a stroke, its default excitation, σ_q = 1 µm,
//! σ_τ = 0.5 N) it stays quiet.

use rps3::identify::excite::{design, Settings};
use rps3::identify::synthetic::{measurements_along, Noise};
use rps3::identify::{identify, Identification, Param, ParamSet, Prepare};
use rps3::model::config::{parse_config, to_toml};
use rps3::model::presets::preset;
use rps3::model::Robot;
use std::path::Path;

/// The README's "real" robot: μ_c P, R, S; f_v P, R, S.
const TRUTH: [f64; 6] = [0.10, 0.15, 0.08, 40.0, 0.02, 0.02];

/// `(nominal, noise) => identification` on 10 s at 1 kHz along `nominal`'s default excitation,
/// measured on the truth (README worked example).
fn run(nominal: &Robot, noise: &Noise) -> Identification {
    let params: Vec<Param> = ParamSet::Friction.params();
    let truth = rps3::identify::params::with_values(nominal, &params, &TRUTH);
    let exc = design(nominal, &Settings::default()).unwrap();
    let times: Vec<f64> = (0..=10_000).map(|i| i as f64 / 1000.0).collect();
    let meas =
        measurements_along(&truth, &times, noise, &|t| Ok(exc.trajectory.state_at(t))).unwrap();
    let (prep, id) = identify(nominal, &meas, &Prepare::default(), ParamSet::Friction).unwrap();
    let b = id.filter_bias.as_ref().unwrap();
    eprintln!("{:#?}\nwarnings: {:?}", b.shifts, prep.warnings);
    // The warning is among the run's warnings (stderr, identification.json `warnings`).
    assert_eq!(
        b.warning.is_some(),
        prep.warnings.iter().any(|w| w.contains("filter bias"))
    );
    id
}

#[test]
fn a_fast_wide_excitation_warns_and_names_the_biased_parameter() {
    let text = to_toml(&preset("zhang2018-regular").unwrap());
    let at = text.find("zero_lengths = ").unwrap();
    let eol = at + text[at..].find('\n').unwrap();
    let text = format!("{}\nstroke = [-0.3, 0.3]{}", &text[..eol], &text[eol..]);
    let nominal = parse_config(&text, "wide", Path::new(".")).unwrap();
    let id = run(&nominal, &Noise::none());
    let b = id.filter_bias.as_ref().unwrap();
    assert!(b.skipped.is_none(), "{b:?}");
    let w = b.warning.as_deref().expect("the check must warn");
    assert!(
        w.contains("friction.revolute.coulomb") && w.contains("--window"),
        "{w}"
    );
    let rev = b
        .shifts
        .iter()
        .find(|s| s.name == "friction.revolute.coulomb")
        .unwrap();
    // The estimate is biased (true 0.15) by more than its std; the shorter window moves the
    // one-pass value towards the truth.
    let e = &id.parameters[1];
    assert!((e.estimate - 0.15).abs() > 3.0 * e.std_correlated, "{e:?}");
    assert!(
        rev.biased && rev.shift * (0.15 - e.estimate) > 0.0,
        "{rev:?}"
    );
}

#[test]
fn the_readme_default_case_stays_quiet() {
    let nominal = preset("zhang2018-regular").unwrap();
    let noise = Noise {
        tau: 0.5,
        q: 1e-6,
        seed: 1,
    };
    let id = run(&nominal, &noise);
    let b = id.filter_bias.as_ref().unwrap();
    assert!(b.skipped.is_none() && !b.shifts.is_empty(), "{b:?}");
    assert!(b.warning.is_none(), "{:?}", b.warning);
}
