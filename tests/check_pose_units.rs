//! `rps3 check --pose` refuses values that cannot be meant as given (exit 3, naming the
//! coordinate, the rule and the likely mix-up): a length beyond 10·L_c, roll or pitch beyond
//! ±π/2 (θ outside [0, π]), a named angle in rad that is most likely degrees, a positional θ
//! that is most likely radians; plausible poses in either unit pass (exit 0 or 4).

mod common;
use common::*;

fn check(config: &str, pose: &str) -> (i32, String) {
    let (code, out, err) = rps3(&["check", "--config", config, "--pose", pose]);
    (code, format!("{out}{err}"))
}

#[test]
fn implausible_values_are_exit_3_with_the_likely_mix_up() {
    for (config, pose, words) in [
        // Positional θ is degrees; 1.134 (radians without the suffix) is 1.134°.
        (
            "zhang2018-regular",
            "0,0.515,1.134",
            &["--pose", "1.134rad"][..],
        ),
        // A length in degrees' place (z and θ swapped).
        (
            "zhang2018-regular",
            "0,65,0.515deg",
            &["z = 65 m", "10·L_c"][..],
        ),
        // The named form is rad unless suffixed: θ = 65 rad.
        (
            "zhang2018-regular",
            "x=0,z=0.515,theta=65",
            &["theta = 65 rad", "65deg"][..],
        ),
        // Pitch beyond ±π/2 (θ = π/2 − pitch below 0).
        (
            "zhang2018-regular",
            "x=0,z=0.515,pitch=100deg",
            &["θ = π/2 − pitch", "[0, π]"][..],
        ),
        // Roll beyond ±π/2 on a robot driven in (z, roll, pitch).
        (
            "tsai-3rps",
            "z=0.45,roll=100deg,pitch=0deg",
            &["roll = ", "±π/2"][..],
        ),
        // Millimetres for metres.
        (
            "tsai-3rps",
            "z=450,roll=0deg,pitch=0deg",
            &["z = 450 m"][..],
        ),
    ] {
        let (code, text) = check(config, pose);
        assert_eq!(code, 3, "{config} --pose {pose}: {text}");
        for w in words {
            assert!(
                text.contains(w),
                "{config} --pose {pose}: missing {w:?} in {text}"
            );
        }
    }
}

#[test]
fn plausible_values_in_either_unit_pass() {
    for (config, pose) in [
        ("zhang2018-regular", "0,0.515,65"),
        ("zhang2018-regular", "0,0.515,65deg"),
        ("zhang2018-regular", "0,0.515,1.1344640137963142rad"),
        ("zhang2018-regular", "x=0,z=0.515,theta=1.1344640137963142"),
        ("tsai-3rps", "z=0.45,roll=2deg,pitch=-3deg"),
    ] {
        let (code, text) = check(config, pose);
        assert!(
            code == 0 || code == 4,
            "{config} --pose {pose}: exit {code}: {text}"
        );
    }
}
