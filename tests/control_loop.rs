//! The closed loop on the frictionless rigid-body plant (docs/model.md §12): ZOH bound and its
//! first order in T, law ordering on a frictionless robot, the in-loop feedforward against the
//! dense reference, seeded noise, the stability refusal.

use rps3::control::bound::zoh_bound;
use rps3::control::gains::choose;
use rps3::control::{run_law, RigidPlant, Settings};
use rps3::model::presets::preset;
use rps3::model::{ControlSpec, Feedforward, Friction, Robot};

fn robot(friction: bool) -> Robot {
    let mut r = preset("zhang2018-regular").unwrap();
    if !friction {
        r.friction = Friction::none();
    }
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

/// Perfect model (frictionless robot and plant), no noise: PD + coupled (= ideal here) and
/// computed torque track within the ZOH bound B_n; PD alone is far outside it; the error is
/// first order in T.
#[test]
fn perfect_model_tracks_within_the_zoh_bound() {
    let r = robot(false);
    let spec = ControlSpec::default();
    let st = settings(&r, &spec);
    let b = zoh_bound(&r, &st).unwrap();
    let mut plant = RigidPlant::new(&r);
    let mut max_at = |law, st: &Settings| {
        let run = run_law(&r, st, law, &mut plant).unwrap();
        assert!(run.failure.is_none(), "{:?}", run.failure);
        assert_eq!(run.rows.len(), (st.duration * st.rate).round() as usize + 1);
        run.metrics.max_error
    };
    for law in [Feedforward::Coupled, Feedforward::ComputedTorque] {
        let e = max_at(law, &st);
        for n in 0..3 {
            assert!(e[n] <= b[n], "{law:?} leg {n}: {} > bound {}", e[n], b[n]);
            assert!(
                e[n] > 0.02 * b[n],
                "{law:?} leg {n}: bound vacuous? {} vs {}",
                e[n],
                b[n]
            );
        }
    }
    let none = max_at(Feedforward::None, &st);
    assert!((0..3).all(|n| none[n] > 5.0 * b[n]), "{none:?} vs {b:?}");
    // First order in T: at 2 f_c (same gains) the error halves.
    let fast = Settings {
        rate: 2.0 * st.rate,
        ..st.clone()
    };
    let e1 = max_at(Feedforward::Coupled, &st);
    let e2 = max_at(Feedforward::Coupled, &fast);
    for n in 0..3 {
        let ratio = e2[n] / e1[n];
        assert!((0.35..0.65).contains(&ratio), "leg {n}: ratio {ratio}");
    }
}

/// The feedforward computed in the loop by the real-time solver equals the dense 42 × 42
/// reference at every row to 1e-10 relative (coupled and one-pass, friction on).
#[test]
fn in_loop_feedforward_equals_the_dense_reference() {
    let mut r = robot(true);
    r.trajectory.as_mut().unwrap().duration = 0.25;
    let spec = ControlSpec::default();
    let st = settings(&r, &spec);
    let mut plant = RigidPlant::new(&r);
    for law in [
        Feedforward::Coupled,
        Feedforward::OnePass,
        Feedforward::Ideal,
    ] {
        let run = run_law(&r, &st, law, &mut plant).unwrap();
        assert!(run.failure.is_none());
        let mut dense_robot = r.clone();
        dense_robot.friction.coupling = if law == Feedforward::OnePass {
            rps3::model::Coupling::OnePass
        } else {
            rps3::model::Coupling::Coupled
        };
        let mut worst = 0.0f64;
        for row in &run.rows {
            let s = rps3::trajectory::state_at(&r, row.t).unwrap();
            let d = rps3::dynamics::solve::solve_sample(&dense_robot, &s).unwrap();
            let want = if law == Feedforward::Ideal {
                d.ideal.drive()
            } else {
                d.friction.as_ref().unwrap().reactions.drive()
            };
            worst = worst.max((row.tau_ff - want).amax() / want.amax());
        }
        assert!(worst <= 1e-10, "{law:?}: {worst:e}");
    }
}

/// Seeded encoder noise: the same seed gives the same run, another seed another; the
/// readings differ from the true q by the stated σ.
#[test]
fn noise_is_seeded() {
    let mut r = robot(false);
    r.trajectory.as_mut().unwrap().duration = 0.2;
    let quiet = settings(&r, &ControlSpec::default());
    let noisy = Settings {
        noise: 2e-6,
        ..quiet.clone()
    };
    let mut plant = RigidPlant::new(&r);
    let a = run_law(&r, &noisy, Feedforward::Ideal, &mut plant).unwrap();
    let b = run_law(&r, &noisy, Feedforward::Ideal, &mut plant).unwrap();
    let c = run_law(
        &r,
        &Settings {
            seed: 2,
            ..noisy.clone()
        },
        Feedforward::Ideal,
        &mut plant,
    )
    .unwrap();
    let q = run_law(&r, &quiet, Feedforward::Ideal, &mut plant).unwrap();
    assert_eq!(a.rows, b.rows);
    assert_ne!(a.rows, c.rows);
    for n in 0..3 {
        assert_ne!(a.metrics.rms_error[n], q.metrics.rms_error[n]);
        // The measured q differs from the true q by the noise only.
        let d: f64 = a
            .rows
            .iter()
            .map(|r| (r.q_meas[n] - r.q[n]).powi(2))
            .sum::<f64>()
            / a.rows.len() as f64;
        assert!((d.sqrt() / 2e-6 - 1.0).abs() < 0.15, "{}", d.sqrt());
    }
}

/// Gains that make the discrete loop unstable are refused before any run; the same gains at a
/// high enough rate pass, and an actually diverging run (check bypassed) stops with the leg.
#[test]
fn unstable_gains_refused_and_divergence_reported() {
    let r = robot(false);
    let bad = ControlSpec {
        rate: 100.0,
        kp: Some([4e6; 3]),
        kd: Some([0.0; 3]),
        ..ControlSpec::default()
    };
    let (key, msg) = choose(&r, &bad).unwrap_err();
    assert_eq!(key, "control.kp");
    assert!(msg.contains("unstable"), "{msg}");
    // Run it anyway with the check's gains forced: the loop diverges and says so.
    let g = rps3::control::Gains {
        kp: [4e6; 3],
        kd: [0.0; 3],
        source: "test".into(),
        spectral_radius: f64::NAN,
        worst_t: 0.0,
    };
    let st = Settings {
        rate: 100.0,
        duration: 1.0,
        gains: g,
        noise: 0.0,
        seed: 1,
    };
    let mut plant = RigidPlant::new(&r);
    let run = run_law(&r, &st, Feedforward::Ideal, &mut plant).unwrap();
    let f = run.failure.expect("diverges");
    assert!(f.contains("diverging") || f.contains("plant"), "{f}");
    assert!(run.rows.len() < 101);
}

/// summary.json's RMS and max figures equal the ones recomputed from timeseries.csv (as
/// written, round-trip numbers), for the configured law and in `compare` for every law.
#[test]
fn summary_equals_what_the_csv_gives() {
    let mut r = robot(false);
    r.trajectory.as_mut().unwrap().duration = 0.3;
    let spec = ControlSpec::default();
    let mut plant = RigidPlant::new(&r);
    let s = rps3::control::run_session(&r, &spec, "test.toml", true, &mut plant).unwrap();
    assert_eq!(s.runs.len(), 5);
    assert!(s.failure().is_none());
    let json: serde_json::Value =
        serde_json::from_str(&rps3::report::control_summary::to_json(&s, &r.name, true)).unwrap();
    for run in &s.runs {
        let mut buf = Vec::new();
        rps3::report::control_csv::write(&mut buf, &run.rows).unwrap();
        let mut rd = csv::Reader::from_reader(&buf[..]);
        let h = rd.headers().unwrap().clone();
        let col = |name: &str| h.iter().position(|c| c == name).unwrap();
        let recs: Vec<csv::StringRecord> = rd.records().map(|x| x.unwrap()).collect();
        assert_eq!(recs.len(), 301);
        let keyed = &json["compare"][run.law.as_str()];
        for n in 0..3 {
            let e: Vec<f64> = recs
                .iter()
                .map(|x| x[col(&format!("e_{}", n + 1))].parse().unwrap())
                .collect();
            let tau: Vec<f64> = recs
                .iter()
                .map(|x| x[col(&format!("tau_cmd_{}", n + 1))].parse().unwrap())
                .collect();
            let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
            let max = e.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
            assert!(close(keyed["rms_error"][n].as_f64().unwrap(), rms(&e)));
            assert!(close(keyed["max_error"][n].as_f64().unwrap(), max));
            assert!(close(keyed["rms_effort"][n].as_f64().unwrap(), rms(&tau)));
        }
    }
    // The top-level keys are the configured law's (coupled).
    assert_eq!(json["rms_error"], json["compare"]["coupled"]["rms_error"]);
    assert_eq!(json["feedforward"], "coupled");
    // Improvement over ideal of ideal itself is 0.
    assert_eq!(
        json["compare"]["ideal"]["improvement_over_ideal"][0].as_f64(),
        Some(0.0)
    );
}
