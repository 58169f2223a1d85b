//! `[platform]`, `[base]`, `[rod]`: masses, COMs and inertias (docs/model.md §5).

use super::value::{Inertia, Num, Vec3};
use super::{check_inertia, positive, Ctx};
use crate::error::Result;
use crate::model::{LegBody, PlatformBody};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

/// An inertia tensor checked by [`check_inertia`], the error at `key`.
fn inertia(ctx: &Ctx, i: &Inertia, key: &str) -> Result<Matrix3<f64>> {
    check_inertia(&i.0).map_err(|reason| ctx.err(key, reason))?;
    Ok(i.0)
}

/// `[platform]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlatform {
    mass: Num,
    inertia: Inertia,
    com: Option<Vec3>,
}

/// `[plant.platform]` as written: every key optional, merged over the model's `[platform]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlatformPatch {
    mass: Option<Num>,
    inertia: Option<Inertia>,
    com: Option<Vec3>,
}

impl RawPlatformPatch {
    /// `self` over `base` key by key.
    pub(super) fn over(&self, base: &RawPlatform) -> RawPlatform {
        RawPlatform {
            mass: self.mass.unwrap_or(base.mass),
            inertia: self.inertia.unwrap_or(base.inertia),
            com: self.com.or(base.com),
        }
    }
}

impl RawPlatform {
    /// `[platform]` => PlatformBody: mass > 0, a physical inertia, COM default O2.
    pub(super) fn build(&self, ctx: &Ctx) -> Result<PlatformBody> {
        Ok(PlatformBody {
            mass: positive(ctx, self.mass.0, "platform.mass")?,
            inertia: inertia(ctx, &self.inertia, "platform.inertia")?,
            com: self.com.map_or(Vector3::zeros(), |c| c.vector()),
        })
    }
}

/// `[base]` as written (the legs' cylinders; COM from the revolute axis along the leg).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBase {
    mass: Num,
    com_from_revolute: Num,
    inertia: Inertia,
}

/// `[rod]` as written (the legs' telescopic rods; COM from the ball centre along the leg).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRod {
    mass: Num,
    com_from_spherical: Num,
    inertia: Inertia,
}

/// Mass > 0 and a physical inertia, keys under `p`.
fn leg_body(ctx: &Ctx, p: &str, mass: f64, com: f64, i: &Inertia) -> Result<LegBody> {
    Ok(LegBody {
        mass: positive(ctx, mass, &format!("{p}.mass"))?,
        com_offset: com,
        inertia: inertia(ctx, i, &format!("{p}.inertia"))?,
    })
}

impl RawBase {
    /// `[base]` => LegBody.
    pub(super) fn build(&self, ctx: &Ctx) -> Result<LegBody> {
        leg_body(
            ctx,
            "base",
            self.mass.0,
            self.com_from_revolute.0,
            &self.inertia,
        )
    }
}

impl RawRod {
    /// `[rod]` => LegBody.
    pub(super) fn build(&self, ctx: &Ctx) -> Result<LegBody> {
        leg_body(
            ctx,
            "rod",
            self.mass.0,
            self.com_from_spherical.0,
            &self.inertia,
        )
    }
}
