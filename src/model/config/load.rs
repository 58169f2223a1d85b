//! `[load]`: the external wrench on the platform at O2, fixed-frame components.

use super::value::Vec3;
use crate::model::Load;
use nalgebra::Vector3;
use serde::Deserialize;

/// `[load]` as written; omitted keys are zero.
#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLoad {
    force: Option<Vec3>,
    moment: Option<Vec3>,
}

impl RawLoad {
    /// `self` over `base` key by key (`[plant.load]` over the model's `[load]`).
    pub(super) fn over(&self, base: &RawLoad) -> RawLoad {
        RawLoad {
            force: self.force.or(base.force),
            moment: self.moment.or(base.moment),
        }
    }

    /// `[load]` => Load (force N, moment N·m; default zero).
    pub(super) fn build(&self) -> Load {
        Load {
            force: self.force.map_or(Vector3::zeros(), |v| v.vector()),
            moment: self.moment.map_or(Vector3::zeros(), |v| v.vector()),
        }
    }
}
