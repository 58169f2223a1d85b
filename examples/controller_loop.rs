//! A 1 kHz controller loop that calls the real-time inverse dynamics every millisecond.
//!
//! Each period: the reference state (X, Ẋ, Ẍ) of the robot's trajectory at t_k = k·1 ms, the
//! external wrench on the platform at that instant (here the robot's load plus a tool contact
//! force that ramps in over the first half second), then one
//! `Solver::solve_with_load` call => the feedforward drive forces τ with coupled friction in
//! all nine joints. Nothing is allocated inside the loop; a sample the model cannot serve
//! (singular, out of stroke, friction jamming) comes back as an error the controller must
//! handle — here it holds the last good command.
//!
//! Run: `cargo run --release --example controller_loop [CONFIG]` (default: the built-in robot
//! `zhang2018-regular`). Timings printed are wall-clock on this machine, not a benchmark
//! (see `rps3 bench`).

use rps3::nalgebra::Vector3;
use rps3::{Load, Output, Solver};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let spec = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "zhang2018-regular".into());
    // A config file path or a built-in robot name; errors name the file, key and reason.
    let robot = rps3::model::config::load_robot(&spec)?;
    let duration = robot.trajectory.as_ref().map_or(1.0, |t| t.duration);

    // Built once, before the loop: copies the robot, precomputes the constant parts.
    let solver = Solver::new(&robot);
    let mut out = Output::default();
    let mut command = Vector3::zeros(); // the last good feedforward, N
    let rate = 1000.0; // Hz
    let periods = (duration * rate).round() as usize + 1;
    let (mut worst_ns, mut total_ns, mut refused) = (0u128, 0u128, 0usize);
    let mut peak = Vector3::<f64>::zeros();

    for k in 0..periods {
        let t = k as f64 / rate;
        // The reference at t (exact derivatives of the config's harmonic trajectory).
        let Some(state) = rps3::trajectory::state_at(&robot, t) else {
            return Err(
                "the config's trajectory is a CSV file; this example needs a harmonic one".into(),
            );
        };
        // This period's wrench: the configured load plus a contact force of up to 40 N
        // pressing down on the tool, ramped in over 0.5 s.
        let contact = 40.0 * (t / 0.5).min(1.0);
        let load = Load {
            force: robot.load.force + Vector3::new(0.0, 0.0, -contact),
            moment: robot.load.moment,
        };

        let t0 = Instant::now();
        let result = solver.solve_with_load(&state, &load, &mut out);
        let ns = t0.elapsed().as_nanos();
        worst_ns = worst_ns.max(ns);
        total_ns += ns;

        match result {
            Ok(()) => {
                command = out.tau;
                peak = peak.zip_map(&out.tau, |p, v| p.max(v.abs()));
            }
            // A real controller would also raise an alarm here.
            Err(e) => {
                refused += 1;
                if refused <= 3 {
                    eprintln!("t = {t:.3} s: {e}; holding the last command");
                }
            }
        }
        if k % 250 == 0 {
            println!(
                "t = {t:.3} s  τ = ({:8.2}, {:8.2}, {:8.2}) N  (frictionless {:8.2}, {:8.2}, {:8.2})  {} fixed-point steps",
                command[0], command[1], command[2],
                out.tau_ideal[0], out.tau_ideal[1], out.tau_ideal[2],
                out.iterations
            );
        }
    }
    println!(
        "{periods} periods at {rate} Hz on `{}`: {refused} refused; peak |τ| = ({:.2}, {:.2}, {:.2}) N; \
         solve time mean {:.0} ns, worst {} ns",
        robot.name,
        peak[0],
        peak[1],
        peak[2],
        total_ns as f64 / periods as f64,
        worst_ns
    );
    Ok(())
}
