//! The stick/slip decisions at which the closed loop on the exact-stiction plant used to stop
//! with "no consistent stick/slip mode" (docs/model.md §11.2, condition 3): `rps3 control` on
//! `zhang2018-regular` (its 1 s trajectory and default gains, 1 kHz, no noise), each law run to
//! just past the time it stopped at before the slip-direction restarts and the round-off rule:
//!
//! - `ideal`, 0.074172 s: R2 reverses while S1 is stuck; the consistent mode has both slipping,
//!   R2 reversed and S1 along the direction opposite to its frictionless start (the start from
//!   the frictionless accelerations cycled between the two other sign patterns);
//! - `one-pass`, 0.119649 s: S2 breaks away exactly on its cone (μ_s = μ_c): it slips with an
//!   acceleration of round-off size;
//! - `none`, ≈ 0.505 s: P1 and S3 leave zero speed together (the same two-cycle as `ideal`).
//!
//! Each run must pass its former stopping time without a failure, with stick/slip events of
//! the named joints at that time (the analytic reference of each decision is in
//! docs/model.md §11.2), and end with friction power ≤ 0.

use rps3::control::forward_plant::ForwardPlant;
use rps3::control::gains::choose;
use rps3::control::{run_law, Settings};
use rps3::dynamics::forward_run::Settings as ForwardSettings;
use rps3::dynamics::newton_euler::joint_name;
use rps3::model::presets::preset;
use rps3::model::{ControlSpec, Feedforward};

/// `(law, run to (s), former stop window (s), joints that must switch there)`.
fn passes(law: Feedforward, until: f64, window: (f64, f64), joints: &[usize]) {
    let model = preset("zhang2018-regular").unwrap();
    let spec = ControlSpec::default();
    // The gains of the whole 1 s trajectory (as `rps3 control` chooses them), run shorter.
    let st = Settings {
        rate: spec.rate,
        duration: until,
        gains: choose(&model, &spec).unwrap(),
        noise: spec.noise,
        seed: spec.seed,
    };
    let mut plant = ForwardPlant::new(&model, ForwardSettings::default());
    let run = run_law(&model, &st, law, &mut plant).unwrap();
    let sim = plant.simulator().unwrap();
    let near: Vec<_> = sim
        .events
        .iter()
        .filter(|e| e.t >= window.0 && e.t <= window.1)
        .collect();
    eprintln!(
        "{law:?}: {} rows to {until} s, {} events ({} in [{}, {}] s: {:?}), {} steps, {} rejected, \
         failure {:?}",
        run.rows.len(),
        sim.events.len(),
        near.len(),
        window.0,
        window.1,
        near.iter()
            .map(|e| format!("{} {} at {:.9}", joint_name(e.joint), e.kind, e.t))
            .collect::<Vec<_>>(),
        sim.steps,
        sim.rejected,
        run.failure
    );
    assert!(run.failure.is_none(), "{law:?}: {:?}", run.failure);
    assert!(sim.t() >= until - 1e-9, "{law:?} stopped at {}", sim.t());
    for &j in joints {
        assert!(
            near.iter().any(|e| e.joint == j),
            "{law:?}: no event of {} in {window:?}",
            joint_name(j)
        );
    }
    // The friction power at the end of the run (the plant's last evaluation) is ≤ 0.
    let p_fric = sim.current().power[2];
    assert!(p_fric <= 1e-9, "{law:?}: friction power {p_fric} W");
}

#[test]
fn ideal_passes_the_reversal_of_r2_with_s1_stuck() {
    passes(Feedforward::Ideal, 0.08, (0.0741, 0.0743), &[1, 6]);
}

#[test]
fn one_pass_passes_the_breakaway_of_s2_on_its_cone() {
    passes(
        Feedforward::OnePass,
        0.125,
        (0.119649 - 1e-6, 0.119649 + 1e-6),
        &[7],
    );
}

#[test]
fn none_passes_p1_and_s3_leaving_zero_speed_together() {
    passes(Feedforward::None, 0.51, (0.5, 0.51), &[3, 8]);
}
