//! `rps3 forward --config FILE --out DIR` (docs/interface.md): forward dynamics over the
//! config's `[forward]`; writes timeseries.csv, forward.svg, report.html, summary.json; prints a
//! summary.
//! Exit 4 when the run stopped early (after writing the rows computed).

use super::ForwardArgs;
use rps3::dynamics::forward_job;
use rps3::dynamics::newton_euler::joint_name;
use rps3::model::config::load_robot;
use rps3::{report, Error, Result};

/// args => exit code.
pub fn run(args: &ForwardArgs) -> Result<i32> {
    let robot = load_robot(&args.config)?;
    if robot.forward.is_none() {
        return Err(Error::config(
            args.config.clone(),
            "forward",
            "missing: `rps3 forward` needs a [forward] table",
        ));
    }
    let out = super::open_out(&args.out, &args.figures)?;
    let n = robot.forward.as_ref().map_or(0, |f| f.samples);
    let bar = super::simulate::progress_bar(n as u64, "forward dynamics");
    let run = forward_job::run(&robot, &|| bar.inc(1))?;
    bar.finish_and_clear();
    report::forward_run::write(&out, &robot, &run)?;
    let sim = run.rows.last().map_or(0.0, |r| r.record.t);
    let mut text = format!(
        "robot {}: {} of {} rows to t = {sim} s; {} steps ({} rejected), {} evaluations, \
         {:.3} s wall ({:.3}× real time); energy drift {:.2e}; {} stick/slip events\n",
        robot.name,
        run.rows.len(),
        run.samples,
        run.steps,
        run.rejected,
        run.evaluations,
        run.wall_s,
        if run.wall_s > 0.0 {
            sim / run.wall_s
        } else {
            0.0
        },
        run.energy_drift,
        run.events.len()
    );
    for e in run.events.iter().take(20) {
        text.push_str(&format!(
            "  t = {:.9} s: {} {}\n",
            e.t,
            joint_name(e.joint),
            e.kind
        ));
    }
    text.push_str(&format!(
        "wrote {0}/timeseries.csv, {0}/forward.svg, {0}/report.html, {0}/summary.json\n",
        args.out.display()
    ));
    super::print(&text)?;
    match &run.failure {
        None => Ok(0),
        Some((i, e)) => {
            let dur = robot.forward.as_ref().map_or(0.0, |f| f.duration);
            let ti = dur * *i as f64 / (n.max(2) - 1) as f64;
            Err(Error::Infeasible(format!(
                "sample {i} (t = {ti:.6} s) not reached: {e}"
            )))
        }
    }
}
