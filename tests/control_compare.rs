//! What friction compensation buys (docs/model.md §12), on the forward-dynamics plant of §11
//! ([`ForwardPlant`], coupled friction in every joint, with the model's or the `[plant]`'s
//! friction). The friction runs use the **regularized** stiction law (v_s = [`V_S`]): the exact
//! (set-valued) plant currently stops these closed-loop runs with "no consistent stick/slip
//! mode" within the first second (an open issue of the forward-dynamics plant, reported to its
//! owner), so it cannot serve the comparison yet.
//!
//! - perfect model (frictionless model and plant, exact stiction: nothing sticks), no noise:
//!   PD + `coupled` and `computed-torque` track within the zero-order-hold bound B_n
//!   ([`rps3::control::bound`]) on the forward plant;
//! - the ordering `coupled` < `ideal` < `none` (RMS tracking error, every leg) on
//!   `zhang2018-regular` and on a tangent-axis robot;
//! - model mismatch: as the plant's μ departs from the model's (0.6…1.4 ×), the improvement
//!   of `coupled` over `ideal` is unimodal — largest at or just above the match, falling off on
//!   both sides, faster for over-compensation (plant μ below the model's: at 0.6 × coupled is
//!   worse than ideal) than for under-compensation (still > 0 at 1.4 ×).

use rps3::control::bound::zoh_bound;
use rps3::control::forward_plant::ForwardPlant;
use rps3::control::gains::choose;
use rps3::control::{improvement, run_law, Settings};
use rps3::dynamics::forward_run::{Settings as ForwardSettings, Stiction};
use rps3::model::presets::preset;
use rps3::model::{ControlSpec, Feedforward, Friction, PlantSpec, Robot};

/// Transition velocity of the regularized plant, m/s.
const V_S: f64 = 1e-3;

/// `(model with [plant], stiction) => the forward plant` of the model's `[plant]` robot.
fn plant(model: &Robot, stiction: Stiction) -> ForwardPlant {
    ForwardPlant::with_task(
        &model.plant_robot(),
        model.task_coordinates(),
        ForwardSettings {
            stiction,
            ..ForwardSettings::default()
        },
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

/// `(model, law, stiction) => RMS and max error per leg` on the forward plant (a failing run
/// fails the test).
fn rms(model: &Robot, st: &Settings, law: Feedforward, s: Stiction) -> ([f64; 3], [f64; 3]) {
    let mut p = plant(model, s);
    let run = run_law(model, st, law, &mut p).unwrap();
    assert!(run.failure.is_none(), "{law:?}: {:?}", run.failure);
    (run.metrics.rms_error, run.metrics.max_error)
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

fn ordering(model: &Robot) {
    let st = settings(model, &ControlSpec::default());
    let (none, _) = rms(model, &st, Feedforward::None, regularized());
    let (ideal, _) = rms(model, &st, Feedforward::Ideal, regularized());
    let (coupled, _) = rms(model, &st, Feedforward::Coupled, regularized());
    eprintln!(
        "{}: RMS error per leg (m) none {none:?} ideal {ideal:?} coupled {coupled:?}",
        model.name
    );
    for n in 0..3 {
        assert!(
            coupled[n] < ideal[n] && ideal[n] < none[n],
            "leg {}: coupled {} ideal {} none {}",
            n + 1,
            coupled[n],
            ideal[n],
            none[n]
        );
    }
}

#[test]
fn coupled_beats_ideal_beats_none_on_the_regular_preset() {
    ordering(&short("zhang2018-regular", 0.4));
}

/// Perfect model (frictionless model and forward plant), no noise: the laws that cancel the
/// model's forces track within the ZOH bound.
#[test]
fn perfect_model_on_the_forward_plant_tracks_within_the_zoh_bound() {
    let mut r = preset("zhang2018-regular").unwrap();
    r.friction = Friction::none();
    let st = settings(&r, &ControlSpec::default());
    let b = zoh_bound(&r, &st).unwrap();
    for law in [Feedforward::Coupled, Feedforward::ComputedTorque] {
        let (_, max) = rms(&r, &st, law, Stiction::Exact);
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

/// The plant's μ at 0.6, 0.8, …, 1.4 × the model's: improvement of coupled over ideal per leg.
#[test]
fn mismatch_degrades_smoothly() {
    let model = short("zhang2018-regular", 0.3);
    let st = settings(&model, &ControlSpec::default());
    let scales: Vec<f64> = (0..=4).map(|i| 0.6 + 0.2 * i as f64).collect();
    let imp: Vec<[f64; 3]> = scales
        .iter()
        .map(|&s| {
            let r = with_plant_mu(&model, s);
            let m = |law| {
                let mut p = plant(&r, regularized());
                let run = run_law(&r, &st, law, &mut p).unwrap();
                assert!(run.failure.is_none(), "{s} {law:?}: {:?}", run.failure);
                run.metrics
            };
            improvement(&m(Feedforward::Coupled), &m(Feedforward::Ideal))
        })
        .collect();
    for (s, i) in scales.iter().zip(&imp) {
        eprintln!("plant μ × {s:.1}: improvement of coupled over ideal {i:?}");
    }
    // Unimodal in μ: rising to a peak at the match or just above it (the regularized plant has
    // less friction than the model's exact sign law at low speed), falling beyond; positive
    // for every under-compensation (plant μ ≥ model μ); over 50 % when matched.
    for n in 0..3 {
        let peak = (0..scales.len())
            .max_by(|&a, &b| imp[a][n].total_cmp(&imp[b][n]))
            .unwrap();
        assert!(
            (0.99..1.21).contains(&scales[peak]),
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
        assert!(imp[2][n] > 0.5, "matched: leg {} {}", n + 1, imp[2][n]);
    }
}

#[test]
fn coupled_beats_ideal_beats_none_on_a_tangent_axis_robot() {
    let mut r = rps3::model::config::load_robot("tests/data/tangent_3rps.toml").unwrap();
    r.trajectory.as_mut().unwrap().duration = 0.3;
    ordering(&r);
}
