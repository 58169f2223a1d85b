//! The inverse drive's fast path (`InverseDrive::tau`: the real-time solver where every joint
//! slides in its segment's direction, docs/model.md §11.1) against its reference path
//! (`InverseDrive::tau_reference`: the inverse model on the affine data with the segment's
//! friction directions): τ to 1e-10 relative at every stage-like time of 1 s of the regular
//! preset — on a fine grid, and at, just before and just after every reversal, on both of its
//! segments — with the fast path serving most of them and the reference path the reversals.

use rps3::dynamics::forward_drive::InverseDrive;
use rps3::kinematics::State;
use rps3::model::presets::preset;

/// Relative tolerance on τ (of max_n |τ_n|).
const TOL: f64 = 1e-10;

fn drive(name: &str, duration: f64) -> InverseDrive {
    let robot = preset(name).unwrap();
    let r = robot.clone();
    let reference = move |t: f64| {
        rps3::trajectory::state_at(&r, t).unwrap_or(State::at_rest(rps3::Pose::new(0.0, 0.0, 0.0)))
    };
    InverseDrive::new(
        &robot,
        robot.task_coordinates(),
        Box::new(reference),
        duration,
        robot.parasitic_guess(),
    )
    .unwrap()
}

#[test]
fn fast_drive_equals_the_reference_path_on_the_regular_preset() {
    let d = drive("zhang2018-regular", 1.0);
    let breaks = d.breaks().to_vec();
    assert!(breaks.len() >= 4, "{breaks:?}");
    let mut times: Vec<(f64, usize)> = (0..=2000)
        .map(|i| {
            let t = i as f64 * 5e-4 + 1.3e-5;
            (t, breaks.partition_point(|&b| b <= t))
        })
        .collect();
    for (k, &b) in breaks.iter().enumerate() {
        for dt in [0.0, 1e-13, 1e-10, 1e-7, 1e-4] {
            // Both one-sided values at the break and its neighbours in their segments.
            times.push((b, k));
            times.push((b, k + 1));
            times.push((b - dt, k));
            times.push((b + dt, k + 1));
        }
    }
    let mut worst = 0.0f64;
    for &(t, seg) in &times {
        let fast = d.tau(t, seg).unwrap();
        let reference = d.tau_reference(t, seg).unwrap();
        let rel = (fast - reference).amax() / reference.amax();
        worst = worst.max(rel);
        assert!(
            rel <= TOL,
            "t = {t}, segment {seg}: {fast:?} vs {reference:?} ({rel:e})"
        );
    }
    let (fast, slow) = d.served();
    eprintln!("fast drive vs reference: worst {worst:.2e}; served fast {fast}, reference {slow}");
    assert!(
        fast > 9 * times.len() / 10,
        "fast path served {fast} of {}",
        times.len()
    );
    assert!(
        slow >= breaks.len(),
        "the reversals go to the reference path ({slow})"
    );
}

#[test]
fn other_geometries_take_the_reference_path() {
    let d = drive("tsai-3rps", 0.2);
    for i in 0..20 {
        let t = 0.01 * i as f64;
        let seg = d.breaks().partition_point(|&b| b <= t);
        assert_eq!(d.tau(t, seg).unwrap(), d.tau_reference(t, seg).unwrap());
    }
    assert_eq!(d.served().0, 0);
}

/// The second one-sided value at a reversal (the next segment's, asked for at the same t) reuses
/// the affine data built for the first: equal to a fresh drive's value for that segment alone
/// to 1e-13, and the first value unchanged by the order.
#[test]
fn both_one_sided_values_at_a_reversal_equal_fresh_ones() {
    let d = drive("zhang2018-regular", 1.0);
    let breaks = d.breaks().to_vec();
    for (k, &b) in breaks.iter().enumerate() {
        let left = d.tau_reference(b, k).unwrap();
        let right = d.tau_reference(b, k + 1).unwrap();
        let fresh_right = drive("zhang2018-regular", 1.0)
            .tau_reference(b, k + 1)
            .unwrap();
        let fresh_left = drive("zhang2018-regular", 1.0).tau_reference(b, k).unwrap();
        let rel = |a: nalgebra::Vector3<f64>, w: nalgebra::Vector3<f64>| (a - w).amax() / w.amax();
        assert!(
            rel(right, fresh_right) <= 1e-13,
            "break {k}: {right:?} vs {fresh_right:?}"
        );
        assert!(
            rel(left, fresh_left) <= 1e-13,
            "break {k}: {left:?} vs {fresh_left:?}"
        );
        assert!(rel(left, right) > 1e-9, "break {k}: the two sides differ");
    }
}
