//! The exact-stiction forward plant under a closed loop (docs/model.md §11.2, §12): the
//! `rps3 control` situation — drive forces piecewise constant over 1 ms periods, changing at
//! every period by a PD law around the inverse model's coupled-friction forces — on
//! `zhang2018-regular` with its friction (μ_c = 0.12, μ_s = 0.15 here) runs 1 s without
//! jamming (formerly every such run stopped with "no consistent stick/slip mode" within the
//! first second), tracks the reference and keeps the friction power ≤ 0.

use nalgebra::Vector3;
use rps3::control::{ForwardPlant, Plant};
use rps3::dynamics::forward_run::Settings;
use rps3::dynamics::solve::solve_kinematics;
use rps3::kinematics::{inverse_kinematics, State};
use rps3::model::presets::preset;

fn legs(robot: &rps3::model::Robot, pos: &Vector3<f64>, vel: &Vector3<f64>) -> [(f64, f64); 3] {
    let k = inverse_kinematics(
        robot,
        &State {
            pos: *pos,
            vel: *vel,
            acc: Vector3::zeros(),
        },
    );
    std::array::from_fn(|n| (k.legs[n].q, k.legs[n].qd))
}

#[test]
fn pd_driven_exact_plant_runs_a_second_without_jamming() {
    let mut robot = preset("zhang2018-regular").unwrap();
    for c in rps3::model::JointClass::ALL {
        robot.friction.class_mut(c).stiction = 0.15;
    }
    let rate = 1000.0;
    // 1 s (1000 periods) in an optimised build; 0.2 s in debug `cargo test` to keep it short
    // (RPS3_PD_PERIODS sets the count).
    let periods = std::env::var("RPS3_PD_PERIODS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if cfg!(debug_assertions) {
            200
        } else {
            1000usize
        });
    let kp = [1.1e5, 1.1e5, 7.4e4]; // N/m, the control defaults (20 Hz, ζ = 0.7)
    let kd = [1.25e3, 1.23e3, 8.3e2]; // N·s/m
    let reference = |t: f64| {
        let st = rps3::trajectory::state_at(&robot, t).unwrap();
        let s = solve_kinematics(&robot, inverse_kinematics(&robot, &st)).unwrap();
        let ff = s.friction.as_ref().unwrap().reactions.drive();
        (st, ff)
    };
    let (st0, ff0) = reference(0.0);
    let mut plant = ForwardPlant::new(&robot, Settings::default());
    let mut sample = plant.start(0.0, &st0.pos, &st0.vel, &ff0).unwrap();
    let mut max_err = 0.0f64;
    let wall = std::time::Instant::now();
    for k in 0..periods {
        let t = k as f64 / rate;
        let (st, ff) = reference(t);
        let want = legs(&robot, &st.pos, &st.vel);
        let have = legs(&robot, &sample.pos, &sample.vel);
        let tau = Vector3::from_fn(|n, _| {
            ff[n] + kp[n] * (want[n].0 - have[n].0) + kd[n] * (want[n].1 - have[n].1)
        });
        max_err = max_err.max(
            (0..3)
                .map(|n| (want[n].0 - have[n].0).abs())
                .fold(0.0, f64::max),
        );
        sample = plant
            .step(&tau, (k + 1) as f64 / rate)
            .unwrap_or_else(|e| panic!("period {k}: {e}"));
        assert!(sample.pos.iter().all(|v| v.is_finite()));
    }
    let sim = plant.simulator().unwrap();
    let stick = sim.events.iter().filter(|e| e.kind == "stick").count();
    eprintln!(
        "{periods} periods: max leg error {:.3} µm, {} stick/slip events ({stick} sticks), {} \
         steps, {} rejected, {:.2} s wall",
        max_err * 1e6,
        sim.events.len(),
        sim.steps,
        sim.rejected,
        wall.elapsed().as_secs_f64()
    );
    // (The feedforward uses μ_c; the plant sticks up to μ_s: tens of µm near the reversals,
    // against ≈ 4 mm RMS without feedforward.)
    assert!(max_err < 150e-6, "tracking error {max_err} m");
    assert!(!sim.events.is_empty(), "the reversals make joints stop");
    assert!(
        sim.current().power[2] <= 1e-9,
        "friction power {}",
        sim.current().power[2]
    );
}
