//! `rps3 excite --config FILE --out DIR [options]` (docs/interface.md): design an exciting
//! Fourier trajectory for `rps3 identify` ([`rps3::identify::excite`]) and write
//! `excitation.csv` (a pose file) and `excitation.json`; print the summary.
//! Exit 3 for a bad config or option value, 4 when no feasible trajectory exists.

use super::ExciteArgs;
use rps3::identify::excite::{design, Settings};
use rps3::identify::ParamSet;
use rps3::model::config::load_robot;
use rps3::report::{excitation, out_dir::OutDir};
use rps3::Result;

/// args => exit code.
pub fn run(args: &ExciteArgs) -> Result<i32> {
    let robot = load_robot(&args.config)?;
    let out = OutDir::open(&args.out)?;
    let settings = Settings {
        harmonics: args.harmonics,
        base_frequency: args.base_frequency,
        periods: args.periods,
        rate: args.rate,
        grid: args.grid,
        evaluations: args.evaluations,
        stroke_margin: args.stroke_margin,
        max_jq_cond: args.max_jq_cond,
        params: ParamSet::parse(&args.params).unwrap_or(ParamSet::Friction),
        window_s: args.window,
        order: args.order,
        max_filter_bias: args.max_filter_bias,
    };
    let e = design(&robot, &settings)?;
    excitation::write(&out, &e)?;
    super::print(&excitation::table(&e))?;
    super::print(&format!(
        "wrote {0}/excitation.csv, {0}/excitation.json\n",
        args.out.display()
    ))?;
    Ok(0)
}
