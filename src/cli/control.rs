//! `rps3 control --config FILE --out DIR [--compare]` (docs/interface.md; docs/model.md §12):
//! the closed loop on the plant, the configured feedforward or (`--compare`) every law; writes
//! `timeseries.csv`, `tracking_error.svg`, `report.html`, `summary.json` and prints the table.
//!
//! Exit 3: no harmonic `[trajectory]`, or gains that are unstable on the robot at the rate
//! (refused before any run). Exit 4: the plant or the controller fails part-way (stroke,
//! singularity, jamming, a diverging loop): what was computed is written first.

use super::ControlArgs;
use rps3::control::{plant_for, run_session};
use rps3::model::config::load_robot;
use rps3::report::{control_run, control_summary};
use rps3::{Error, Result};

/// args => exit code.
pub fn run(args: &ControlArgs) -> Result<i32> {
    let robot = load_robot(&args.config)?;
    let spec = robot.control.clone().unwrap_or_default();
    // The output directory is checked, created, locked and cleaned before any computation.
    let out = super::open_out(&args.out, &args.figures)?;
    let mut plant = plant_for(&robot)?;
    let session = run_session(&robot, &spec, &args.config, args.compare, plant.as_mut())?;
    control_run::write(&out, &robot, &session, args.compare)?;
    super::print(&control_summary::table(&session, &robot.name))?;
    super::print(&format!(
        "wrote {0}/timeseries.csv, {0}/tracking_error.svg, {0}/report.html, {0}/summary.json\n",
        args.out.display()
    ))?;
    match session.failure() {
        None => Ok(0),
        Some(f) => Err(Error::Infeasible(f)),
    }
}
