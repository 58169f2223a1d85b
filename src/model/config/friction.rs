//! `[friction]` and `[friction.prismatic|revolute|spherical]` (paper §5, docs/model.md §7, §11).
//!
//! Defaulting: a class's `coulomb` and `viscous` default to the top-level ones (themselves
//! default 0); a class's `static` defaults to the top-level `static` if given, else to the
//! class's own `coulomb`. Every coefficient is ≥ 0 and μ_s ≥ μ_c in every class.

use super::value::{Num, Text};
use super::{non_negative, positive, Ctx};
use crate::error::Result;
use crate::model::{ClassFriction, Coupling, Friction, JointClass, SignModel, ZERO_VELOCITY};
use serde::Deserialize;

/// `[friction.<class>]` as written.
#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RawClass {
    coulomb: Option<Num>,
    #[serde(rename = "static")]
    stiction: Option<Num>,
    viscous: Option<Num>,
}

/// `[friction]` as written.
#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFriction {
    coulomb: Option<Num>,
    #[serde(rename = "static")]
    stiction: Option<Num>,
    viscous: Option<Num>,
    revolute_radius: Option<Num>,
    spherical_radius: Option<Num>,
    coupling: Option<Text>,
    sign: Option<Text>,
    zero_velocity: Option<Num>,
    transition_velocity: Option<Num>,
    prismatic: Option<RawClass>,
    revolute: Option<RawClass>,
    spherical: Option<RawClass>,
}

/// An optional coefficient ≥ 0 at `key`, or `default`.
fn coef(ctx: &Ctx, v: Option<Num>, key: &str, default: f64) -> Result<f64> {
    match v {
        Some(Num(x)) => non_negative(ctx, x, key),
        None => Ok(default),
    }
}

impl RawClass {
    /// `self` over `base` key by key (a key of `self` wins).
    fn over(&self, base: &RawClass) -> RawClass {
        RawClass {
            coulomb: self.coulomb.or(base.coulomb),
            stiction: self.stiction.or(base.stiction),
            viscous: self.viscous.or(base.viscous),
        }
    }
}

impl RawFriction {
    /// `self` over `base` key by key, per-class tables too (a key of `self` wins; a per-class
    /// key of `base` stays unless `self`'s table restates it): `[plant.friction]` over the
    /// model's `[friction]`.
    pub(super) fn over(&self, base: &RawFriction) -> RawFriction {
        let class = |a: &Option<RawClass>, b: &Option<RawClass>| match (a, b) {
            (Some(a), Some(b)) => Some(a.over(b)),
            (a, b) => a.clone().or_else(|| b.clone()),
        };
        RawFriction {
            coulomb: self.coulomb.or(base.coulomb),
            stiction: self.stiction.or(base.stiction),
            viscous: self.viscous.or(base.viscous),
            revolute_radius: self.revolute_radius.or(base.revolute_radius),
            spherical_radius: self.spherical_radius.or(base.spherical_radius),
            coupling: self.coupling.clone().or_else(|| base.coupling.clone()),
            sign: self.sign.clone().or_else(|| base.sign.clone()),
            zero_velocity: self.zero_velocity.or(base.zero_velocity),
            transition_velocity: self.transition_velocity.or(base.transition_velocity),
            prismatic: class(&self.prismatic, &base.prismatic),
            revolute: class(&self.revolute, &base.revolute),
            spherical: class(&self.spherical, &base.spherical),
        }
    }

    /// `[friction]` => Friction (module doc: defaults and checks).
    pub(super) fn build(&self, ctx: &Ctx) -> Result<Friction> {
        let mu = coef(ctx, self.coulomb, "friction.coulomb", 0.0)?;
        let fv = coef(ctx, self.viscous, "friction.viscous", 0.0)?;
        let top_static = match self.stiction {
            Some(Num(x)) => Some(non_negative(ctx, x, "friction.static")?),
            None => None,
        };
        let mut classes = [ClassFriction::new(0.0, 0.0); 3];
        for (i, class) in JointClass::ALL.into_iter().enumerate() {
            let name = class.as_str();
            let raw = match class {
                JointClass::Prismatic => &self.prismatic,
                JointClass::Revolute => &self.revolute,
                JointClass::Spherical => &self.spherical,
            };
            let empty = RawClass::default();
            let raw = raw.as_ref().unwrap_or(&empty);
            let coulomb = coef(ctx, raw.coulomb, &format!("friction.{name}.coulomb"), mu)?;
            let viscous = coef(ctx, raw.viscous, &format!("friction.{name}.viscous"), fv)?;
            let (stiction, static_key) = match (raw.stiction, top_static) {
                (Some(Num(x)), _) => {
                    let key = format!("friction.{name}.static");
                    (non_negative(ctx, x, &key)?, key)
                }
                (None, Some(s)) => (s, "friction.static".to_string()),
                (None, None) => (coulomb, String::new()),
            };
            if stiction < coulomb {
                return Err(ctx.err(
                    &static_key,
                    format!(
                        "the static coefficient μ_s = {stiction:?} of the {name} joints must be ≥ \
                         their Coulomb coefficient μ_c = {coulomb:?}"
                    ),
                ));
            }
            classes[i] = ClassFriction {
                coulomb,
                stiction,
                viscous,
            };
        }
        let coupling = match &self.coupling {
            None => Coupling::Coupled,
            Some(Text(s)) => match s.as_str() {
                "coupled" => Coupling::Coupled,
                "one-pass" => Coupling::OnePass,
                other => {
                    return Err(ctx.err(
                        "friction.coupling",
                        format!(
                            "unknown coupling {other:?} (expected \"coupled\" or \"one-pass\")"
                        ),
                    ))
                }
            },
        };
        let sign = match self.sign.as_ref().map_or("exact", |t| t.0.as_str()) {
            "exact" => {
                if self.transition_velocity.is_some() {
                    return Err(ctx.err(
                        "friction.transition_velocity",
                        "applies only to sign = \"tanh\"",
                    ));
                }
                SignModel::Exact {
                    zero_velocity: coef(
                        ctx,
                        self.zero_velocity,
                        "friction.zero_velocity",
                        ZERO_VELOCITY,
                    )?,
                }
            }
            "tanh" => {
                if self.zero_velocity.is_some() {
                    return Err(
                        ctx.err("friction.zero_velocity", "applies only to sign = \"exact\"")
                    );
                }
                let Some(Num(v)) = self.transition_velocity else {
                    return Err(ctx.err(
                        "friction.transition_velocity",
                        "missing key (required with sign = \"tanh\")",
                    ));
                };
                SignModel::Tanh {
                    transition_velocity: positive(ctx, v, "friction.transition_velocity")?,
                }
            }
            other => {
                return Err(ctx.err(
                    "friction.sign",
                    format!("unknown sign model {other:?} (expected \"exact\" or \"tanh\")"),
                ))
            }
        };
        Ok(Friction {
            prismatic: classes[0],
            revolute: classes[1],
            spherical: classes[2],
            revolute_radius: coef(ctx, self.revolute_radius, "friction.revolute_radius", 0.0)?,
            spherical_radius: coef(ctx, self.spherical_radius, "friction.spherical_radius", 0.0)?,
            coupling,
            sign,
        })
    }
}
