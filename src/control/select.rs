//! Which plant `rps3 control` drives (docs/model.md §12): the model robot with its `[plant]`
//! overrides applied ([`crate::model::Robot::plant_robot`]: friction, payload, load), simulated
//! by the plant model.

use super::plant::Plant;
use super::rigid::RigidPlant;
use crate::model::Robot;
use crate::Result;

/// `model robot (with [plant]) => the plant` the closed loop runs on.
pub fn plant_for(model: &Robot) -> Result<Box<dyn Plant>> {
    Ok(Box::new(RigidPlant::new(&model.plant_robot())))
}
