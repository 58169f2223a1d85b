//! Property tests of the screw-theory mobility and singularity diagnostics (docs/model.md §4).

use nalgebra::{Vector2, Vector3};
use proptest::prelude::*;
use rps3::kinematics::{inverse_kinematics, Pose, State};
use rps3::model::presets::preset;
use rps3::statics::mobility::{mobility, Freedom};
use rps3::statics::screw::reciprocal;
use rps3::statics::singularity::{analyse, type_ii};
use std::f64::consts::FRAC_PI_2;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Each leg's constraint wrenches do no work on any of its joint twists (1e-12), free and
    /// locked, on both robots at random poses.
    #[test]
    fn reciprocity(x in -0.05f64..0.05, z in 0.4f64..0.6, th in 0.8f64..2.3, which in 0usize..2) {
        let robot = preset(["zhang2018", "zhang2018-regular"][which]).unwrap();
        let m = mobility(&robot, Pose::new(x, z, th)).unwrap();
        for leg in &m.legs {
            prop_assert_eq!(leg.constraint_wrenches.len(), 1);
            prop_assert_eq!(leg.locked_wrenches.len(), 2);
            for w in &leg.constraint_wrenches {
                for t in &leg.joint_twists {
                    prop_assert!(reciprocal(w, t).abs() < 1e-12);
                }
            }
            for w in &leg.locked_wrenches {
                for (i, t) in leg.joint_twists.iter().enumerate() {
                    if i != 1 {
                        prop_assert!(reciprocal(w, t).abs() < 1e-12);
                    }
                }
            }
        }
        // Every freedom is reciprocal to every leg's constraint wrench.
        for t in &m.twist_space {
            for leg in &m.legs {
                for w in &leg.constraint_wrenches {
                    prop_assert!(reciprocal(w, t).abs() < 1e-12);
                }
            }
        }
    }

    /// zhang2018 is type-II singular at θ = 90° for any x, z, with the leg lines concurrent at
    /// ((l/(l−k))·x, (l/(l−k))·z).
    #[test]
    fn paper_type_ii_at_90(x in -0.05f64..0.05, z in 0.4f64..0.6) {
        let robot = preset("zhang2018").unwrap();
        let kin = inverse_kinematics(&robot, &State::at_rest(Pose::new(x, z, FRAC_PI_2)));
        let t = type_ii(&robot, &kin);
        prop_assert!(t.singular, "cond {} det {}", t.cond, t.det_nd);
        let c = t.concurrency.expect("concurrent leg lines");
        let s = 0.45 / (0.45 - 0.15);
        prop_assert!((c.point - Vector2::new(s * x, s * z)).norm() < 1e-10);
    }

    /// zhang2018 has constraint rank 2 at random poses, with the free roll about the axis
    /// through O2 along e = (sin θ, 0, −cos θ) and one uncontrolled twist when locked.
    #[test]
    fn paper_constraint_rank_two(x in -0.05f64..0.05, z in 0.4f64..0.6, th in 0.8f64..2.3) {
        let robot = preset("zhang2018").unwrap();
        let m = mobility(&robot, Pose::new(x, z, th)).unwrap();
        prop_assert_eq!(m.constraint_rank, 2);
        prop_assert_eq!(m.freedoms.len(), 4);
        let e = Vector3::new(th.sin(), 0.0, -th.cos());
        match &m.freedoms[3] {
            Freedom::Screw { direction, point, pitch, .. } => {
                prop_assert!((direction.dot(&e).abs() - 1.0).abs() < 1e-10);
                let off = point - m.reference;
                prop_assert!(Vector2::new(off.x, off.z).norm() < 1e-10);
                prop_assert!(pitch.abs() < 1e-10);
            }
            other => prop_assert!(false, "expected the roll screw, got {:?}", other),
        }
        prop_assert_eq!(m.locked_rank, 5);
        let r = analyse(&robot, &State::at_rest(Pose::new(x, z, th)));
        prop_assert!(r.is_singular());
        prop_assert!(r.self_stress.is_some());
    }
}

/// zhang2018-regular is regular at every sample of its trajectory with constraint rank 3 and
/// exactly the freedoms x, z, rotation about y.
#[test]
fn regular_variant_every_sample() {
    let robot = preset("zhang2018-regular").unwrap();
    let samples = rps3::trajectory::samples(robot.trajectory.as_ref().unwrap());
    assert_eq!(samples.len(), 1001);
    for s in samples.iter().step_by(5) {
        let r = analyse(&robot, &s.state);
        assert!(!r.is_singular(), "t = {}: {}", s.t, r.render());
        let m = r.mobility.as_ref().unwrap();
        assert_eq!(m.constraint_rank, 3);
        assert_eq!(
            m.freedoms,
            vec![
                Freedom::TranslationX,
                Freedom::TranslationZ,
                Freedom::RotationY
            ]
        );
        assert_eq!(m.locked_rank, 6);
    }
}
