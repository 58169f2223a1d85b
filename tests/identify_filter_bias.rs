//! The filter-bias check of `identify` (docs/model.md §13, src/identify/bias.rs) on
//! `zhang2018-regular` with its stroke, 10 s at 1 kHz along excitations from `rps3 excite`:
//! along the unconstrained design (`--max-filter-bias inf`, a fast excitation filling the
//! stroke) the default Savitzky–Golay window biases the revolute Coulomb coefficient, and the
//! check names it — on noise-free data and, judging the shift by its own noise, under noise,
//! where it no longer flags the unbiased spherical coefficient that shift/std_correlated alone
//! flagged; along the default (filter-bias-bounded) design it stays quiet.

use rps3::identify::excite::{design, Settings};
use rps3::identify::synthetic::{measurements_along, Noise};
use rps3::identify::{identify, Identification, Param, ParamSet, Prepare};
use rps3::model::presets::preset;

/// The README's "real" robot: μ_c P, R, S; f_v P, R, S.
const TRUTH: [f64; 6] = [0.10, 0.15, 0.08, 40.0, 0.02, 0.02];

/// `(max_filter_bias of the design, noise) => identification` on 10 s at 1 kHz along the
/// preset's excitation, measured on the truth (README worked example).
fn run(max_filter_bias: f64, noise: &Noise) -> Identification {
    let nominal = preset("zhang2018-regular").unwrap();
    let params: Vec<Param> = ParamSet::Friction.params();
    let truth = rps3::identify::params::with_values(&nominal, &params, &TRUTH);
    let settings = Settings {
        max_filter_bias,
        ..Settings::default()
    };
    let exc = design(&nominal, &settings).unwrap();
    let times: Vec<f64> = (0..=10_000).map(|i| i as f64 / 1000.0).collect();
    let meas =
        measurements_along(&truth, &times, noise, &|t| Ok(exc.trajectory.state_at(t))).unwrap();
    let (prep, id) = identify(&nominal, &meas, &Prepare::default(), ParamSet::Friction).unwrap();
    let b = id.filter_bias.as_ref().unwrap();
    eprintln!("{:#?}\nwarnings: {:?}", b.shifts, prep.warnings);
    assert!(b.skipped.is_none() && b.jackknife_blocks == 10, "{b:?}");
    // The warning is among the run's warnings (stderr, identification.json `warnings`).
    assert_eq!(
        b.warning.is_some(),
        prep.warnings.iter().any(|w| w.contains("filter bias"))
    );
    id
}

/// The shift of `name` and the estimate's error in units of its std_correlated.
fn of<'a>(id: &'a Identification, name: &str) -> (&'a rps3::identify::bias::Shift, f64) {
    let k = id
        .parameters
        .iter()
        .position(|e| e.param.name() == name)
        .unwrap();
    let e = &id.parameters[k];
    let s = id
        .filter_bias
        .as_ref()
        .unwrap()
        .shifts
        .iter()
        .find(|s| s.name == name)
        .unwrap();
    (s, (e.estimate - TRUTH[k]) / e.std_correlated)
}

#[test]
fn a_fast_wide_excitation_warns_and_names_the_biased_parameter() {
    let id = run(f64::INFINITY, &Noise::none());
    let w = id.filter_bias.as_ref().unwrap().warning.as_deref();
    let w = w.expect("the check must warn");
    assert!(
        w.contains("friction.revolute.coulomb") && w.contains("--window"),
        "{w}"
    );
    let (rev, err) = of(&id, "friction.revolute.coulomb");
    // The estimate is biased (true 0.15; measured 0.149803, −5.1 std_correlated); the shift is
    // far beyond its own noise (measured 14.9) and the shorter window moves the one-pass value
    // towards the truth.
    assert!(err.abs() > 3.0, "{err}");
    assert!(rev.biased && rev.shift_z.abs() > 10.0, "{rev:?}");
    assert!(rev.shift * -err > 0.0, "{rev:?}");
}

#[test]
fn under_noise_the_shift_is_judged_by_its_own_noise() {
    // σ_q = 1 µm, σ_τ = 0.5 N (seed 1) along the same fast excitation: the revolute μ_c is
    // biased (measured −5.4 std) and flagged; the spherical μ_c is not biased (+0.6 std) but
    // shifts by 10 std_correlated — the shorter window's extra derivative noise — which the
    // former rule (shift/std_correlated > 3) reported as bias; against the shift's own noise
    // (jackknife) it is 1.8 and is not flagged.
    let id = run(
        f64::INFINITY,
        &Noise {
            tau: 0.5,
            q: 1e-6,
            seed: 1,
        },
    );
    let (rev, err) = of(&id, "friction.revolute.coulomb");
    assert!(err.abs() > 3.0 && rev.biased, "{err} {rev:?}");
    let (sph, err) = of(&id, "friction.spherical.coulomb");
    assert!(err.abs() < 2.0, "{err}");
    assert!(sph.shift_std.abs() > 3.0 && !sph.biased, "{sph:?}");
    let w = id.filter_bias.as_ref().unwrap().warning.as_deref().unwrap();
    assert!(!w.contains("friction.spherical.coulomb"), "{w}");
}

#[test]
fn the_bounded_default_excitation_stays_quiet() {
    // The README's default case: the design keeps the filter's bias below 1 mN in the
    // Jacobian's span, so neither noise-free nor noisy data are flagged.
    for noise in [
        Noise::none(),
        Noise {
            tau: 0.5,
            q: 1e-6,
            seed: 1,
        },
    ] {
        let id = run(rps3::identify::excite::MAX_FILTER_BIAS, &noise);
        let b = id.filter_bias.as_ref().unwrap();
        assert!(!b.shifts.is_empty(), "{b:?}");
        assert!(b.warning.is_none(), "{noise:?}: {:?}", b.warning);
    }
}
