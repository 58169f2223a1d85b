//! What friction compensation buys (docs/model.md §12), on the forward-dynamics plant of §11
//! ([`ForwardPlant`], coupled friction in every joint, with the model's or the `[plant]`'s
//! friction). The friction runs use the **exact** (set-valued) stiction plant, `rps3 control`'s
//! default, at `rps3 forward`'s default tolerances (rtol 1e-9, atol 1e-12); one ordering test
//! keeps the **regularized** plant (v_s = [`V_S`], rtol [`RTOL`], atol [`ATOL`]), the `[forward]`
//! alternative. Horizons are 0.2 s (0.3 s for the frictionless run, 0.15 s for the tangent
//! robot) and the runs of the matched regular preset are shared by the ordering and the
//! mismatch test ([`matched`]), so the file runs in well under a minute.
//!
//! - perfect model (frictionless model and plant, exact stiction: nothing sticks), no noise:
//!   PD + `coupled` and `computed-torque` track within the zero-order-hold bound B_n
//!   ([`rps3::control::bound`]) on the forward plant;
//! - the ordering `coupled` < `ideal` < `none` (RMS tracking error, every leg) on
//!   `zhang2018-regular` (exact and regularized plant) and on a tangent-axis robot (exact);
//!   `computed-torque` (friction part at the reference) below `ideal` and within 1.5× of
//!   `coupled`;
//! - model mismatch: as the plant's μ departs from the model's (0.6, 0.8, 1.0, 1.2, 1.4 ×), the
//!   improvement of `coupled` over `ideal` is unimodal with its peak at the match (the exact
//!   plant is the model's own friction law there), positive for every under-compensation
//!   (plant μ above the model's).

use rps3::control::bound::zoh_bound;
use rps3::control::forward_plant::ForwardPlant;
use rps3::control::gains::choose;
use rps3::control::{improvement, run_law, Metrics, Settings};
use rps3::dynamics::forward_run::{Settings as ForwardSettings, Stiction};
use rps3::integrate::Tolerances;
use rps3::model::presets::preset;
use rps3::model::{ControlSpec, Feedforward, Friction, PlantSpec, Robot};
use std::sync::OnceLock;

/// Transition velocity of the regularized plant, m/s.
const V_S: f64 = 1e-3;
/// Relative tolerance of the regularized plant.
const RTOL: f64 = 1e-5;
/// Absolute tolerance of the regularized plant (m, rad, m/s, rad/s, J).
const ATOL: f64 = 1e-8;
/// Horizon of the friction runs on the regular preset, s.
const HORIZON: f64 = 0.2;

/// `(model with [plant], stiction) => the forward plant` of the model's `[plant]` robot
/// (exact: `rps3 forward`'s default tolerances; regularized: [`RTOL`], [`ATOL`]).
fn plant(model: &Robot, stiction: Stiction) -> ForwardPlant {
    let settings = match stiction {
        Stiction::Exact => ForwardSettings::default(),
        Stiction::Regularized { .. } => ForwardSettings {
            stiction,
            tol: Tolerances {
                rtol: RTOL,
                atol: ATOL,
            },
            ..ForwardSettings::default()
        },
    };
    ForwardPlant::with_task(
        &model.plant_robot(),
        model.task_coordinates(),
        settings,
        model.parasitic_guess(),
    )
}

fn regularized() -> Stiction {
    Stiction::Regularized {
        transition_velocity: V_S,
    }
}

/// The preset with its trajectory cut to `duration` s.
fn short(name: &str, duration: f64) -> Robot {
    let mut r = preset(name).unwrap();
    r.trajectory.as_mut().unwrap().duration = duration;
    r
}

fn settings(r: &Robot, spec: &ControlSpec) -> Settings {
    Settings {
        rate: spec.rate,
        duration: r.trajectory.as_ref().unwrap().duration,
        gains: choose(r, spec).unwrap(),
        noise: spec.noise,
        seed: spec.seed,
    }
}

/// `(model, law, stiction) => metrics` of one run on the forward plant (a failing run fails
/// the test).
fn run(model: &Robot, law: Feedforward, s: Stiction) -> Metrics {
    let st = settings(model, &ControlSpec::default());
    let mut p = plant(model, s);
    let run = run_law(model, &st, law, &mut p).unwrap();
    let sim = p.simulator().unwrap();
    eprintln!(
        "{} {law:?} {s:?}: RMS {:?} m, {:.3} s wall, {} stick/slip events, {} steps, {} rejected",
        model.name,
        run.metrics.rms_error,
        run.wall_s,
        sim.events.len(),
        sim.steps,
        sim.rejected
    );
    assert!(
        run.failure.is_none(),
        "{} {law:?}: {:?}",
        model.name,
        run.failure
    );
    run.metrics
}

/// The model with the plant's Coulomb coefficients (every class, μ_s too) scaled by `s`.
fn with_plant_mu(model: &Robot, s: f64) -> Robot {
    let mut r = model.clone();
    let mut f = model.friction.clone();
    for c in [&mut f.prismatic, &mut f.revolute, &mut f.spherical] {
        c.coulomb *= s;
        c.stiction *= s;
    }
    r.plant = Some(PlantSpec {
        friction: f,
        platform: model.platform.clone(),
        load: model.load.clone(),
    });
    r
}

/// `(none, ideal, coupled)` on the matched regular preset over [`HORIZON`] on the exact plant,
/// computed once for the tests that need them.
fn matched() -> &'static (Metrics, Metrics, Metrics) {
    static M: OnceLock<(Metrics, Metrics, Metrics)> = OnceLock::new();
    M.get_or_init(|| {
        let r = short("zhang2018-regular", HORIZON);
        (
            run(&r, Feedforward::None, Stiction::Exact),
            run(&r, Feedforward::Ideal, Stiction::Exact),
            run(&r, Feedforward::Coupled, Stiction::Exact),
        )
    })
}

/// Computed torque takes the friction part of its model at the reference state
/// (docs/model.md §12): on the matched regular preset it beats `ideal` and stays within 1.5×
/// of `coupled` on every leg. (With the friction at the estimated state, as before, it was
/// 2.3–3.9× `coupled`: 129/75/85 against 49/19/37 µm RMS.)
#[test]
fn computed_torque_with_reference_friction_tracks_like_coupled() {
    let r = short("zhang2018-regular", HORIZON);
    let ct = run(&r, Feedforward::ComputedTorque, Stiction::Exact).rms_error;
    let (_, ideal, coupled) = matched();
    eprintln!(
        "computed-torque {ct:?} coupled {:?} ideal {:?} (m RMS)",
        coupled.rms_error, ideal.rms_error
    );
    for n in 0..3 {
        assert!(
            ct[n] < ideal.rms_error[n] && ct[n] <= 1.5 * coupled.rms_error[n],
            "leg {}: computed torque {} coupled {} ideal {}",
            n + 1,
            ct[n],
            coupled.rms_error[n],
            ideal.rms_error[n]
        );
    }
}

fn assert_ordering(name: &str, none: &Metrics, ideal: &Metrics, coupled: &Metrics) {
    let (none, ideal, coupled) = (none.rms_error, ideal.rms_error, coupled.rms_error);
    eprintln!("{name}: RMS error per leg (m) none {none:?} ideal {ideal:?} coupled {coupled:?}");
    for n in 0..3 {
        assert!(
            coupled[n] < ideal[n] && ideal[n] < none[n],
            "{name} leg {}: coupled {} ideal {} none {}",
            n + 1,
            coupled[n],
            ideal[n],
            none[n]
        );
    }
}

#[test]
fn coupled_beats_ideal_beats_none_on_the_regular_preset() {
    let (none, ideal, coupled) = matched();
    assert_ordering("zhang2018-regular (exact plant)", none, ideal, coupled);
}

/// The same ordering on the regularized plant (`[forward] stiction = "regularized"`).
#[test]
fn coupled_beats_ideal_beats_none_on_the_regularized_plant() {
    let r = short("zhang2018-regular", HORIZON);
    let m = |law| run(&r, law, regularized());
    assert_ordering(
        "zhang2018-regular (regularized plant)",
        &m(Feedforward::None),
        &m(Feedforward::Ideal),
        &m(Feedforward::Coupled),
    );
}

#[test]
fn coupled_beats_ideal_beats_none_on_a_tangent_axis_robot() {
    let mut r = rps3::model::config::load_robot("tests/data/tangent_3rps.toml").unwrap();
    r.trajectory.as_mut().unwrap().duration = 0.15;
    let m = |law| run(&r, law, Stiction::Exact);
    assert_ordering(
        &r.name,
        &m(Feedforward::None),
        &m(Feedforward::Ideal),
        &m(Feedforward::Coupled),
    );
}

/// Perfect model (frictionless model and forward plant), no noise: the laws that cancel the
/// model's forces track within the ZOH bound.
#[test]
fn perfect_model_on_the_forward_plant_tracks_within_the_zoh_bound() {
    let mut r = short("zhang2018-regular", 0.3);
    r.friction = Friction::none();
    let st = settings(&r, &ControlSpec::default());
    let b = zoh_bound(&r, &st).unwrap();
    for law in [Feedforward::Coupled, Feedforward::ComputedTorque] {
        let max = run(&r, law, Stiction::Exact).max_error;
        eprintln!("{law:?}: max error {max:?} m, bound {b:?} m");
        for n in 0..3 {
            assert!(
                max[n] <= b[n],
                "{law:?} leg {}: {} > {}",
                n + 1,
                max[n],
                b[n]
            );
        }
    }
}

/// The plant's μ at 0.6, 1.0, 1.2, 1.4 × the model's: improvement of coupled over ideal per
/// leg.
#[test]
fn mismatch_degrades_smoothly() {
    let model = short("zhang2018-regular", HORIZON);
    let scales = [0.6, 0.8, 1.0, 1.2, 1.4];
    let matched_at = 2;
    let imp: Vec<[f64; 3]> = scales
        .iter()
        .map(|&s| {
            if s == 1.0 {
                let (_, ideal, coupled) = matched();
                return improvement(coupled, ideal);
            }
            let r = with_plant_mu(&model, s);
            improvement(
                &run(&r, Feedforward::Coupled, Stiction::Exact),
                &run(&r, Feedforward::Ideal, Stiction::Exact),
            )
        })
        .collect();
    for (s, i) in scales.iter().zip(&imp) {
        eprintln!("plant μ × {s:.1}: improvement of coupled over ideal {i:?}");
    }
    // Unimodal in μ with the peak at the match (the exact plant is then the model's own
    // friction law: only the zero-order hold is left), rising before it and falling after;
    // positive for every under-compensation (plant μ ≥ model μ), negative at 0.6 × (40 %
    // over-compensation); over 90 % when matched. Measured (0.2 s): 0.6 × −74, −19, −421 %;
    // 0.8 × 28, 59, −137 %; matched 99.7, 99.3, 96.6 %; 1.2 × 75, 88, 61 %; 1.4 × 64, 72, 50 %.
    for n in 0..3 {
        let peak = (0..scales.len())
            .max_by(|&a, &b| imp[a][n].total_cmp(&imp[b][n]))
            .unwrap();
        assert_eq!(
            peak,
            matched_at,
            "leg {}: peak at μ × {}",
            n + 1,
            scales[peak]
        );
        for k in 0..scales.len() {
            if k < peak {
                assert!(
                    imp[k][n] < imp[k + 1][n],
                    "leg {}: not rising at {k}",
                    n + 1
                );
            }
            if k > peak {
                assert!(
                    imp[k][n] < imp[k - 1][n],
                    "leg {}: not falling at {k}",
                    n + 1
                );
            }
            if scales[k] >= 0.99 {
                assert!(
                    imp[k][n] > 0.0,
                    "μ × {}: leg {} {}",
                    scales[k],
                    n + 1,
                    imp[k][n]
                );
            }
        }
        assert!(imp[0][n] < 0.0, "μ × 0.6: leg {} {}", n + 1, imp[0][n]);
        assert!(
            imp[matched_at][n] > 0.9,
            "matched: leg {} {}",
            n + 1,
            imp[matched_at][n]
        );
    }
}
