//! `rps3-reference PRESET [coupled|one-pass|none]`: the real-time solver's values along the
//! preset's trajectory, one CSV row per sample, every float in Rust's shortest round-trip form
//! (so Python reads back the same bits). The Python tests compare `Robot.inverse` with these
//! rows exactly: `t,x,z,theta,xd,zd,thetad,xdd,zdd,thetadd,tau_ideal_1..3,tau_1..3,N_P1..3,
//! N_R1..3,N_S1..3,status` (SI units; empty numbers when a sample failed).
//!
//! Data flow: preset => trajectory samples (X, Ẋ, Ẍ) => `Solver::solve` => row.

use rps3::model::presets::preset;
use rps3::model::Coupling;
use rps3::realtime::{Options, Output, Solver};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(mut robot) = args.first().and_then(|n| preset(n)) else {
        eprintln!("usage: rps3-reference PRESET [coupled|one-pass|none]");
        return ExitCode::from(2);
    };
    let mut friction = true;
    match args.get(1).map(String::as_str) {
        None => {}
        Some("coupled") => robot.friction.coupling = Coupling::Coupled,
        Some("one-pass") => robot.friction.coupling = Coupling::OnePass,
        Some("none") => friction = false,
        Some(other) => {
            eprintln!("unknown coupling {other:?}");
            return ExitCode::from(2);
        }
    }
    let Some(spec) = robot.trajectory.as_ref() else {
        eprintln!("the preset has no trajectory");
        return ExitCode::from(3);
    };
    let sv = Solver::with_options(
        &robot,
        Options {
            friction,
            reactions: false,
        },
    );
    let mut out = Output::default();
    let mut text = String::new();
    for s in rps3::trajectory::samples(spec) {
        let st = s.state;
        let mut row: Vec<String> = vec![s.t.to_string()];
        for v in [st.pos, st.vel, st.acc] {
            row.extend(v.iter().map(f64::to_string));
        }
        match sv.solve(&st, &mut out) {
            Ok(()) => {
                row.extend(out.tau_ideal.iter().map(f64::to_string));
                row.extend(out.tau.iter().map(f64::to_string));
                let n = &out.normals;
                for a in [&n.prismatic, &n.revolute, &n.spherical] {
                    row.extend(a.iter().map(f64::to_string));
                }
                row.push("ok".into());
            }
            Err(e) => {
                row.extend(std::iter::repeat_n(String::new(), 15));
                row.push(e.tag().into());
            }
        }
        text.push_str(&row.join(","));
        text.push('\n');
    }
    print!("{text}");
    ExitCode::SUCCESS
}
