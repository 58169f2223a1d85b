//! Which plant `rps3 control` drives (docs/model.md §12): the forward dynamics of §11
//! ([`ForwardPlant`]: coupled friction in every joint, exact stiction, rtol 1e-9, atol 1e-12 —
//! the defaults of `rps3 forward`) on the model robot with its `[plant]` overrides applied
//! ([`crate::model::Robot::plant_robot`]: friction, payload, load), in the model's task
//! coordinates from its parasitic guess.

use super::forward_plant::ForwardPlant;
use super::plant::Plant;
use crate::dynamics::forward_run::Settings;
use crate::model::Robot;
use crate::Result;

/// `model robot (with [plant]) => the plant` the closed loop runs on.
pub fn plant_for(model: &Robot) -> Result<Box<dyn Plant>> {
    Ok(Box::new(ForwardPlant::with_task(
        &model.plant_robot(),
        model.task_coordinates(),
        Settings::default(),
        model.parasitic_guess(),
    )))
}
