//! Instruction-count harness for the real-time solver (docs/realtime.md): one pass of
//! `Solver::solve_from` over a preset's trajectory samples, each continued from the previous
//! sample's parasitic solution as `rps3 bench` does. Run under `valgrind --tool=callgrind` and
//! divide the inclusive count of `Solver::solve_from` by the number of samples printed
//! (2001 on `tsai-3rps`): the figures of README's Performance section, independent of the
//! machine's load.
//!
//! Run: `cargo run --release --example realtime_profile [coupled|ideal] [ROBOT]`.

use rps3::realtime::{Options, Output, Solver};
use std::hint::black_box;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "coupled".into());
    let spec = std::env::args()
        .nth(2)
        .unwrap_or_else(|| "tsai-3rps".into());
    let robot = rps3::model::config::load_robot(&spec)?;
    let traj = robot
        .trajectory
        .as_ref()
        .ok_or("the robot has no [trajectory]")?;
    let samples = rps3::trajectory::samples(traj);
    let start = robot.parasitic_guess();
    let (solved, _) = rps3::trajectory::parasitic_starts(&robot, &samples, start);
    // Sample k starts from sample k−1's parasitic solution (the first from the robot's guess).
    let starts = std::iter::once(start).chain(solved.iter().copied());
    let options = Options {
        friction: mode == "coupled",
        reactions: false,
    };
    let solver = Solver::with_options(&robot, options);
    let mut out = Output::default();
    let (mut refused, mut iterations) = (0usize, 0usize);
    for (s, g) in samples.iter().zip(starts) {
        if black_box(solver.solve_from(black_box(&s.state), g, &mut out)).is_err() {
            refused += 1;
        }
        iterations += out.iterations;
    }
    println!(
        "{} samples ({mode}), {refused} refused, {iterations} fixed-point iterations",
        samples.len()
    );
    Ok(())
}
