//! `rps3 identify --config FILE --data MEAS.csv --out DIR [--params friction|friction+payload]`
//! (docs/interface.md): estimate the friction (and payload) from measurements, write
//! `identification.json`, `identified.toml`, `identification.svg`, print the table.
//! Exit 3 for an invalid measurement file (or too short), 4 for data that cannot support the
//! request (not exciting, velocities never reversing, unreachable or singular samples).

use super::IdentifyArgs;
use rps3::identify::{identify, read_measurements, ParamSet, Prepare};
use rps3::model::config::load_robot;
use rps3::report::identification;
use rps3::Result;

/// args => exit code.
pub fn run(args: &IdentifyArgs) -> Result<i32> {
    let robot = load_robot(&args.config)?;
    let out = super::open_out(&args.out, &args.figures)?;
    let meas = read_measurements(&args.data)?;
    let set = ParamSet::parse(&args.params).unwrap_or(ParamSet::Friction);
    let settings = Prepare {
        window_s: args.window,
        order: args.order,
        reversal_fraction: args.reversal_fraction,
        guess: None,
    };
    let (prep, id) = identify(&robot, &meas, &settings, set)?;
    for w in &prep.warnings {
        super::eprint(&format!("warning: {w}\n"));
    }
    identification::write(&out, &robot, &prep, &id)?;
    super::print(&identification::table(&prep, &id))?;
    super::print(&format!(
        "wrote {0}/identification.json, {0}/identified.toml, {0}/identification.svg\n",
        args.out.display()
    ))?;
    Ok(0)
}
