//! Reading a robot config: from a file, from TOML text, or a built-in robot; what a bad
//! config's error looks like; and writing a robot back as TOML.
//!
//! Every key, its unit and its default are in docs/interface.md ("Config file"). A bad input
//! is an `rps3::Error::Config` naming the file, the dotted key and the reason (the CLI exits
//! with code 3 for it).
//!
//! Run: `cargo run --example read_config [CONFIG]`.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 1. A file path or a built-in robot name (as `--config` takes them).
    let spec = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "zhang2018-regular".into());
    let robot = rps3::model::config::load_robot(&spec)?;
    let g = &robot.geometry;
    println!(
        "`{}`: platform {} kg, L_c = {:.4} m, zero lengths {:?} m, stroke {:?}",
        robot.name,
        robot.platform.mass,
        g.characteristic_length(),
        g.zero_lengths,
        g.stroke
    );
    println!(
        "friction μ_c = {} (prismatic), {} (revolute), {} (spherical), coupling {}; \
         load F = {:?} N, M = {:?} N·m",
        robot.friction.prismatic.coulomb,
        robot.friction.revolute.coulomb,
        robot.friction.spherical.coulomb,
        robot.friction.coupling.as_str(),
        robot.load.force.as_slice(),
        robot.load.moment.as_slice()
    );

    // 2. Back to TOML (commented, every key with its unit) and in again: the same robot.
    let text = rps3::model::config::to_toml(&robot);
    let again = rps3::model::config::parse_config(&text, "round trip", Path::new("."))?;
    assert_eq!(again, robot);
    println!(
        "TOML round trip: identical ({} lines)",
        text.lines().count()
    );

    // 3. A mistake in the text: the error names the key and the reason.
    let bad = text.replacen("mass = 5.83", "mass = -5.83", 1);
    match rps3::model::config::parse_config(&bad, "edited.toml", Path::new(".")) {
        Err(e) => println!("bad config rejected: {e}"),
        Ok(_) => println!("(this robot has no platform mass of 5.83 kg to break)"),
    }
    Ok(())
}
