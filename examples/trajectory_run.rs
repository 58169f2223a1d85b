//! A whole trajectory run through the library: `robot => per-sample records => summary`,
//! what `rps3 simulate` does without writing files.
//!
//! Every sample goes through the reference path (the 42 × 42 Newton–Euler reactions with
//! coupled friction, the Lagrange cross-check and the energy audit). The friction effect per
//! leg is reported with the four metrics of docs/model.md §8.
//!
//! Run: `cargo run --release --example trajectory_run [CONFIG] [SAMPLES]` (default: the
//! built-in robot `zhang2018-regular`, its own number of samples).

use rps3::report::summary::Summary;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let spec = args.next().unwrap_or_else(|| "zhang2018-regular".into());
    let mut robot = rps3::model::config::load_robot(&spec)?;
    if let Some(n) = args.next() {
        let n: usize = n
            .parse()
            .map_err(|_| format!("SAMPLES: not a count: {n:?}"))?;
        match robot.trajectory.as_mut() {
            Some(t) if matches!(t.source, rps3::model::TrajectorySource::Harmonic { .. }) => {
                t.samples = n.max(2)
            }
            _ => return Err("SAMPLES needs a harmonic [trajectory]".into()),
        }
    }
    // The progress callback is called once per finished sample (here: nothing to show).
    let records = rps3::simulate::run(&robot, &|| {})?;

    // Failed samples (singular, out of stroke, jamming) are kept and marked, not dropped.
    for r in records.iter().filter(|r| r.tau().is_none()).take(3) {
        println!("t = {:.4} s: {}", r.t, r.status.tag());
    }
    let s = Summary::new(&robot, &records);
    println!(
        "`{}`: {} samples, {} failed; worst energy-audit residual {:.1e} of the largest power term",
        s.robot, s.samples, s.failed, s.audit_worst_relative
    );
    for (n, e) in s.friction_effect.iter().enumerate() {
        println!(
            "leg {}: peak |τ0| {:7.2} N, peak |τ| {:7.2} N; friction effect: peak {:5.2} %, rms {:5.2} %",
            n + 1,
            s.tau_ideal.peak[n],
            s.tau.peak[n],
            100.0 * e.peak,
            100.0 * e.rms
        );
    }
    Ok(())
}
