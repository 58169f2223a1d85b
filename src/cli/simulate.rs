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
    let out = report::out_dir::OutDir::open(&args.out)?;
    let n = robot
        .trajectory
        .as_ref()
        .map_or(0, |t| rps3::trajectory::samples(t).len());
    let bar = progress_bar(n as u64, "simulating");
    let records = simulate::run(&robot, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let summary = report::outputs::write_run(&out, &robot, &records)?;
    super::print(&format!(
        "{}wrote {1}/timeseries.csv, {1}/summary.json, {1}/drive_forces.svg\n",
        summary.table(),
        args.out.display()
    ))?;
    if summary.failed == 0 {
        return Ok(0);
    }
    let bad: Vec<_> = records
        .iter()
        .filter_map(|r| r.failure_message(robot.friction.reference_coulomb()))
        .collect();
    for m in bad.iter().take(20) {
        super::eprint(&format!("failed: {m}\n"));
    }
    if bad.len() > 20 {
        super::eprint(&format!(
            "... and {} more failed samples (see the status column)\n",
            bad.len() - 20
        ));
    }
    let hint = match records.iter().find(|r| r.status.tag() == "singular") {
        Some(first) => format!(
            ": the reaction system is singular (docs/model.md §4); first singular sample {}; \
             `rps3 check --config {}` prints the full type-II and constraint-singularity report",
            rps3::statics::singularity::analyse(&robot, &first.state).summary(),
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
