//! `rps3 simulate --config FILE --out DIR` (docs/interface.md): run the trajectory, write
//! `timeseries.csv`, `summary.json`, `drive_forces.svg`, print the summary table. Exit 4 when
//! some samples failed (all samples are still written; the failed ones are named on stderr).

use super::SimulateArgs;
use indicatif::{ProgressBar, ProgressStyle};
use rps3::model::config::load_robot;
use rps3::{report, simulate, Error, Result};
use std::io::IsTerminal;

/// args => exit code.
pub fn run(args: &SimulateArgs) -> Result<i32> {
    let robot = load_robot(&args.config)?;
    // The output directory is checked, created, locked and cleaned before any computation.
    let out = super::open_out(&args.out, &args.figures)?;
    let n = robot
        .trajectory
        .as_ref()
        .map_or(0, rps3::trajectory::sample_count);
    let bar = progress_bar(n as u64, "simulating");
    let policy = simulate::CheckPolicy {
        every_sample: args.check_all,
    };
    let (summary, first_singular) =
        report::outputs::write_stream(&out, &robot, policy, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let files = format!(
        "wrote {0}/timeseries.csv, {0}/summary.json, {0}/drive_forces.svg, {0}/report.html\n",
        args.out.display()
    );
    if summary.failed < summary.samples {
        super::print(&format!("{}{files}", summary.table()))?;
    } else {
        // No sample has forces: a table would hold only NaN.
        super::print(&format!(
            "robot {}: none of the {} samples has drive forces (every sample failed; causes on stderr)\n{files}",
            summary.robot, summary.samples
        ))?;
    }
    if summary.failed == 0 {
        return Ok(0);
    }
    for f in summary.failures.iter().take(20) {
        super::eprint(&format!("failed: {}\n", f.message));
    }
    if summary.failed > 20 {
        super::eprint(&format!(
            "... and {} more failed samples (see the status column)\n",
            summary.failed - 20
        ));
    }
    let hint = match first_singular {
        Some(state) => format!(
            ": the reaction system is singular (docs/model.md §4); first singular sample {}; \
             `rps3 check --config {}` prints the full type-II and constraint-singularity report",
            rps3::statics::singularity::analyse(&robot, &state).summary(),
            args.config
        ),
        None => String::new(),
    };
    Err(Error::Infeasible(format!(
        "{} of {} samples failed{hint}",
        summary.failed, summary.samples
    )))
}

/// A progress bar on stderr when stderr is a terminal, hidden otherwise. (len, label) => bar.
pub fn progress_bar(len: u64, label: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} samples ({eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(label.to_string());
    bar
}
