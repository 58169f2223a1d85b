//! `rps3 presets` and `rps3 preset NAME`: the built-in robots (docs/model.md §2, §4, §8).

use super::{print, PresetArgs};
use rps3::model::config::to_toml;
use rps3::model::presets::{preset, PRESETS};
use rps3::{Error, Result};

/// `rps3 presets`: one line per built-in robot, "name  description". () => 0.
pub fn list() -> Result<i32> {
    let width = PRESETS.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    let mut text = String::new();
    for (name, desc) in PRESETS {
        text += &format!("{name:<width$}  {desc}\n");
    }
    print(&text)?;
    Ok(0)
}

/// `rps3 preset NAME`: the robot as a commented config ([`to_toml`]). name => 0, or exit 3
/// naming the unknown preset.
pub fn show(args: &PresetArgs) -> Result<i32> {
    let robot = preset(&args.name).ok_or_else(|| {
        let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
        Error::config(
            format!("preset {}", args.name),
            "name",
            format!(
                "not a built-in robot `{}` (available: {})",
                args.name,
                names.join(", ")
            ),
        )
    })?;
    print(&to_toml(&robot))?;
    Ok(0)
}
