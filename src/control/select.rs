//! Which plant `rps3 control` drives (docs/model.md §12): the forward dynamics of §11
//! ([`ForwardPlant`]: coupled friction in every joint) on the model robot with its `[plant]`
//! overrides applied ([`crate::model::Robot::plant_robot`]: friction, payload, load), in the
//! model's task coordinates from its parasitic guess, integrated with the config's `[forward]`
//! stiction model and tolerances (`stiction`, `transition_velocity`, `rtol`, `atol`; without a
//! `[forward]` table the defaults of `rps3 forward`: exact stiction, rtol 1e-9, atol 1e-12).
//! The other `[forward]` keys (duration, samples, drive, start) are `rps3 forward`'s alone: the
//! closed loop runs over `[trajectory]` from its state at t = 0 under the controller's forces.

use super::forward_plant::ForwardPlant;
use super::plant::Plant;
use crate::dynamics::forward_run::Settings;
use crate::integrate::Tolerances;
use crate::model::Robot;
use crate::Result;

/// `model robot => the plant's integrator settings` (module doc): the `[forward]` stiction
/// model and tolerances, or [`Settings::default`] without a `[forward]` table.
pub fn plant_settings(model: &Robot) -> Settings {
    match &model.forward {
        Some(f) => Settings {
            stiction: f.stiction,
            tol: Tolerances {
                rtol: f.rtol,
                atol: f.atol,
            },
            ..Settings::default()
        },
        None => Settings::default(),
    }
}

/// `model robot (with [plant] and [forward]) => the plant` the closed loop runs on.
pub fn plant_for(model: &Robot) -> Result<Box<dyn Plant>> {
    Ok(Box::new(ForwardPlant::with_task(
        &model.plant_robot(),
        model.task_coordinates(),
        plant_settings(model),
        model.parasitic_guess(),
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::forward_run::Stiction;
    use crate::model::config::parse_config;
    use crate::model::presets::preset;

    /// Without `[forward]` the plant takes `rps3 forward`'s defaults; with it, the table's
    /// stiction model and tolerances (and the plant's description says so).
    #[test]
    fn forward_table_sets_the_plant() {
        let base = preset("zhang2018-regular").unwrap();
        assert_eq!(plant_settings(&base), Settings::default());
        assert!(plant_for(&base)
            .unwrap()
            .describe()
            .contains("exact stiction"));
        let text = format!(
            "{}\n[forward]\nstiction = \"regularized\"\ntransition_velocity = 2e-3\nrtol = 1e-7\natol = 1e-10\n",
            crate::model::config::to_toml(&base)
        );
        let r = parse_config(&text, "t.toml", std::path::Path::new(".")).unwrap();
        let s = plant_settings(&r);
        assert_eq!(
            s.stiction,
            Stiction::Regularized {
                transition_velocity: 2e-3
            }
        );
        assert_eq!((s.tol.rtol, s.tol.atol), (1e-7, 1e-10));
        let d = plant_for(&r).unwrap().describe();
        assert!(d.contains("regularized") && d.contains("1e-7"), "{d}");
    }
}
