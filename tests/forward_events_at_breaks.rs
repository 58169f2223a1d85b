//! Reversals that the inverse drive's breaks cause are decided at the break (docs/model.md
//! §11.1): on 1 s of the regular preset under the inverse drive (exact stiction, rtol 1e-9) every
//! stick/slip event is a `reverse` at exactly one of the drive's breaks, every break has one, and
//! the run needs far fewer evaluations than the 12 per step of a run that locates each reversal
//! a round-off after its break by re-stepping (about 1000 against 1668 measured before).
//!
//! Steps that land on targets much closer than the DOP853 step (output rows every 1 ms) are
//! taken by Dormand–Prince 5(4) (`forward_run::SHORT_SPAN`): the states at the rows agree with a
//! run without rows to the tolerance, at 6 evaluations per row, not 12.

use rps3::dynamics::forward_drive::{Drive, InverseDrive};
use rps3::dynamics::forward_run::{Settings, Simulator};
use rps3::kinematics::State;
use rps3::model::presets::preset;

/// The regular preset, its inverse drive over `duration` and a simulator at t = 0.
fn setup(duration: f64) -> (rps3::Robot, Drive, Simulator) {
    let robot = preset("zhang2018-regular").unwrap();
    let task = robot.task_coordinates();
    let r = robot.clone();
    let reference = move |t: f64| {
        rps3::trajectory::state_at(&r, t).unwrap_or(State::at_rest(rps3::Pose::new(0.0, 0.0, 0.0)))
    };
    let drive = Drive::Inverse(Box::new(
        InverseDrive::new(
            &robot,
            task,
            Box::new(reference),
            duration,
            robot.parasitic_guess(),
        )
        .unwrap(),
    ));
    let st0 = rps3::trajectory::state_at(&robot, 0.0).unwrap();
    let sim = Simulator::new(
        &robot,
        task,
        Settings::default(),
        0.0,
        &st0.pos,
        &st0.vel,
        &drive,
        robot.parasitic_guess(),
    )
    .unwrap();
    (robot, drive, sim)
}

#[test]
fn reversals_at_the_drive_breaks_are_decided_there() {
    let (robot, drive, mut sim) = setup(1.0);
    sim.advance_to(1.0, &drive).unwrap();
    let breaks = drive.breaks();
    assert!(!breaks.is_empty());
    for e in &sim.events {
        assert_eq!(e.kind, "reverse", "{e:?}");
        assert!(breaks.contains(&e.t), "{e:?} not at a break {breaks:?}");
    }
    for b in breaks {
        assert!(
            sim.events.iter().any(|e| e.t == *b),
            "no event at the break {b}"
        );
    }
    // The motion still follows the reference.
    let end = rps3::trajectory::state_at(&robot, 1.0).unwrap();
    let dx = (sim.y().fixed_rows::<3>(0) - end.pos).amax();
    assert!(dx <= 1e-7, "{dx:e}");
    eprintln!(
        "{} events, {} steps, {} rejected, {} evaluations",
        sim.events.len(),
        sim.steps,
        sim.rejected,
        sim.evaluations()
    );
    assert!(sim.evaluations() < 1300, "{}", sim.evaluations());
}

#[test]
fn short_landings_agree_with_long_steps() {
    // 1 s: past breaks where a Dormand–Prince landing is rejected (the rows after them must
    // return to it, not stay with DOP853).
    let (_, drive, mut long) = setup(1.0);
    let (_, drive2, mut rows) = setup(1.0);
    long.advance_to(1.0, &drive).unwrap();
    for i in 1..=1000 {
        rows.advance_to(1e-3 * i as f64, &drive2).unwrap();
    }
    let d = (long.y() - rows.y()).amax();
    eprintln!(
        "long {} evaluations, rows {} evaluations ({} steps); state difference {d:e}",
        long.evaluations(),
        rows.evaluations(),
        rows.steps
    );
    assert!(d <= 1e-9, "{d:e}");
    assert!(
        rows.evaluations() < 7 * 1000 + long.evaluations(),
        "{}",
        rows.evaluations()
    );
}
