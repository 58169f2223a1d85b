//! The `tsai-3rps` preset (docs/model.md §10; `src/model/presets.rs`): the textbook 3-RPS with
//! every revolute axis tangent to the base circle. Its trajectory in (z, roll, pitch) is regular
//! at every sample (no type I/II/constraint singularity, constraint rank 3, within the stroke),
//! its parasitic motion obeys the closed form of docs/model.md §10, and the real-time general
//! path equals the dense path at every sample (this trajectory found an inaccurate dense SVD
//! solve at t = 0.872 s, now re-solved by LU: `DenseSystem::solve`).

use rps3::dynamics::solve::solve_sample_general;
use rps3::kinematics::TaskCoordinates;
use rps3::model::presets::preset;
use rps3::realtime::{Output, Solver};
use rps3::statics::singularity::analyse_from;

#[path = "common/angles.rs"]
mod angles;
use angles::{wrap, zyz};

#[test]
fn regular_along_its_trajectory_with_the_classic_parasitic_motion() {
    let robot = preset("tsai-3rps").unwrap();
    assert!(!robot.is_paper_family());
    assert_eq!(robot.task_coordinates(), TaskCoordinates::HEAVE_ROLL_PITCH);
    let spec = robot.trajectory.as_ref().unwrap();
    let samples = rps3::trajectory::samples(spec);
    assert_eq!(samples.len(), 2001);
    let (guess, _) = rps3::trajectory::parasitic_starts(&robot, &samples, robot.parasitic_guess());
    let h = rps3::model::presets::TSAI_PLATFORM_RADIUS;
    let stroke = robot.geometry.stroke.unwrap();
    for (i, s) in samples.iter().enumerate().step_by(4) {
        let r = analyse_from(&robot, &s.state, guess[i]);
        assert!(!r.is_singular(), "t = {}: {}", s.t, r.summary());
        assert_eq!(r.constraint.as_ref().unwrap().rank, 3);
        assert!(r.margin() > 0.3, "t = {}: margin {}", s.t, r.margin());
        for l in &r.legs {
            assert!(
                l.q > stroke[0] + 0.02 && l.q < stroke[1] - 0.02,
                "t = {}: q {}",
                s.t,
                l.q
            );
        }
        // docs/model.md §10: γ = −α, x_c = −(h/2)(1 − cos β) cos 2α, y_c = (h/2)(1 − cos β) sin 2α.
        let p = r.full.unwrap();
        let pose = rps3::kinematics::FullPose::from_array(p);
        let (a, b, g) = zyz(&pose.rotation());
        let k = 0.5 * h * (1.0 - b.cos());
        assert!(wrap(g + a).abs() <= 1e-12, "t = {}", s.t);
        assert!((p[0] + k * (2.0 * a).cos()).abs() <= 1e-12, "t = {}", s.t);
        assert!((p[1] - k * (2.0 * a).sin()).abs() <= 1e-12, "t = {}", s.t);
    }
}

#[test]
fn realtime_equals_dense_along_the_trajectory() {
    let robot = preset("tsai-3rps").unwrap();
    let samples = rps3::trajectory::samples(robot.trajectory.as_ref().unwrap());
    let (guess, _) = rps3::trajectory::parasitic_starts(&robot, &samples, robot.parasitic_guess());
    let sv = Solver::new(&robot);
    let mut out = Output::default();
    let mut worst = 0.0f64;
    let mut n = 0;
    // Every 7th sample and the one where the dense SVD once went wrong.
    let picks = (0..samples.len()).step_by(7).chain([872]);
    for i in picks {
        let s = &samples[i];
        sv.solve_from(&s.state, guess[i], &mut out).unwrap();
        let (d, _) =
            solve_sample_general(&robot, robot.task_coordinates(), &s.state, guess[i]).unwrap();
        let f = d.friction.unwrap();
        let tau = f.reactions.drive();
        worst = worst.max((out.tau - tau).amax() / tau.amax());
        worst = worst.max((out.tau_ideal - d.ideal.drive()).amax() / tau.amax());
        n += 1;
    }
    assert!(n > 280);
    assert!(worst <= 1e-10, "real-time vs dense {worst:e}");
}
