//! `[control]` and `[plant]` (docs/interface.md; docs/model.md §12): reading, validation and
//! writing back.
//!
//! `[control]` keys (all optional): `rate` (Hz, > 0, ≤ [`MAX_RATE`]), `kp` (N/m, three > 0),
//! `kd` (N·s/m, three ≥ 0), `bandwidth` (Hz, > 0, below rate/2: the default gains' target),
//! `damping` (ζ > 0, ≤ [`MAX_DAMPING`]), `feedforward` (`"none" | "ideal" | "one-pass" |
//! "coupled" | "computed-torque"`), `noise` (m, ≥ 0), `seed` (integer ≥ 0). With a trajectory,
//! the run's number of periods round(duration·rate) must not exceed [`super::MAX_SAMPLES`].
//! Whether the gains are stable on the robot is checked where the dynamics are known
//! ([`crate::control::gains`]).
//!
//! `[plant]` holds `[plant.friction]` (with its per-class tables), `[plant.platform]`,
//! `[plant.load]`: the same keys as the top-level tables, merged key by key over the model's
//! (a per-class value of the model stays unless `[plant.friction.<class>]` restates it), then
//! validated by the same pass as the model's tables. Errors name `plant.<key>`.

use super::bodies::{RawPlatform, RawPlatformPatch};
use super::friction::RawFriction;
use super::load::RawLoad;
use super::value::fmt_f64;
use super::value::{Int, Num, Text, Vec3};
use super::{non_negative, positive, Ctx, MAX_SAMPLES};
use crate::error::{Error, Result};
use crate::model::{
    ControlSpec, Feedforward, Friction, JointClass, PlantSpec, SignModel, TrajectorySpec,
};
use serde::Deserialize;
use std::fmt::Write as _;

/// Largest controller rate accepted, Hz.
pub const MAX_RATE: f64 = 1e7;
/// Largest damping ratio accepted for the default gains.
pub const MAX_DAMPING: f64 = 10.0;

/// `[control]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawControl {
    rate: Option<Num>,
    kp: Option<Vec3>,
    kd: Option<Vec3>,
    bandwidth: Option<Num>,
    damping: Option<Num>,
    feedforward: Option<Text>,
    noise: Option<Num>,
    seed: Option<Int>,
}

/// Three gains at `key`, each > 0 (`strict`) or ≥ 0.
fn gains(ctx: &Ctx, v: &Option<Vec3>, key: &str, strict: bool) -> Result<Option<[f64; 3]>> {
    let Some(v) = v else { return Ok(None) };
    let mut g = [0.0; 3];
    for n in 0..3 {
        let k = format!("{key}[{n}]");
        g[n] = if strict {
            positive(ctx, v.0[n].0, &k)?
        } else {
            non_negative(ctx, v.0[n].0, &k)?
        };
    }
    Ok(Some(g))
}

impl RawControl {
    /// `[control]` => ControlSpec (module doc: defaults and checks); `trajectory` bounds the
    /// number of periods.
    pub(super) fn build(
        &self,
        ctx: &Ctx,
        trajectory: Option<&TrajectorySpec>,
    ) -> Result<ControlSpec> {
        let d = ControlSpec::default();
        let rate = match self.rate {
            Some(Num(r)) => {
                let r = positive(ctx, r, "control.rate")?;
                if r > MAX_RATE {
                    return Err(ctx.err(
                        "control.rate",
                        format!("must be ≤ {MAX_RATE:e} Hz, found {r:?}"),
                    ));
                }
                r
            }
            None => d.rate,
        };
        if let Some(tr) = trajectory {
            let periods = (tr.duration * rate).round();
            if !(periods <= MAX_SAMPLES as f64) {
                return Err(ctx.err(
                    "control.rate",
                    format!(
                        "{periods:e} controller periods over the trajectory's {} s exceed the \
                         limit of {MAX_SAMPLES}",
                        tr.duration
                    ),
                ));
            }
        }
        let bandwidth = match self.bandwidth {
            Some(Num(b)) => {
                let b = positive(ctx, b, "control.bandwidth")?;
                if b >= 0.5 * rate {
                    return Err(ctx.err(
                        "control.bandwidth",
                        format!(
                            "{b:?} Hz must be below half the controller rate ({} Hz)",
                            0.5 * rate
                        ),
                    ));
                }
                b
            }
            None => crate::model::control::DEFAULT_BANDWIDTH.min(rate / 20.0),
        };
        let damping = match self.damping {
            Some(Num(z)) => {
                let z = positive(ctx, z, "control.damping")?;
                if z > MAX_DAMPING {
                    return Err(ctx.err(
                        "control.damping",
                        format!("must be ≤ {MAX_DAMPING}, found {z:?}"),
                    ));
                }
                z
            }
            None => d.damping,
        };
        let feedforward = match &self.feedforward {
            None => d.feedforward,
            Some(Text(s)) => Feedforward::parse(s).ok_or_else(|| {
                ctx.err(
                    "control.feedforward",
                    format!(
                        "unknown feedforward {s:?} (expected one of {})",
                        Feedforward::ALL
                            .map(|f| format!("\"{}\"", f.as_str()))
                            .join(", ")
                    ),
                )
            })?,
        };
        let seed = match self.seed {
            None => d.seed,
            Some(Int(s)) => u64::try_from(s)
                .map_err(|_| ctx.err("control.seed", format!("must be ≥ 0, found {s}")))?,
        };
        Ok(ControlSpec {
            rate,
            kp: gains(ctx, &self.kp, "control.kp", true)?,
            kd: gains(ctx, &self.kd, "control.kd", false)?,
            bandwidth,
            damping,
            feedforward,
            noise: match self.noise {
                Some(Num(s)) => non_negative(ctx, s, "control.noise")?,
                None => 0.0,
            },
            seed,
        })
    }
}

/// `[plant]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlant {
    friction: Option<RawFriction>,
    platform: Option<RawPlatformPatch>,
    load: Option<RawLoad>,
}

/// The model's tables as written, that `[plant]` merges over.
pub(super) struct ModelTables<'a> {
    pub friction: Option<&'a RawFriction>,
    pub platform: &'a RawPlatform,
    pub load: Option<&'a RawLoad>,
}

/// A config error of the merged plant tables, re-keyed under `plant.`.
fn rekey(e: Error) -> Error {
    match e {
        Error::Config { file, key, reason } => Error::Config {
            file,
            key: format!("plant.{key}"),
            reason,
        },
        other => other,
    }
}

impl RawPlant {
    /// `[plant]` over the model's tables => PlantSpec; `plant_ctx` locates keys inside the
    /// `[plant]` table (module doc).
    pub(super) fn build(&self, plant_ctx: &Ctx, model: &ModelTables) -> Result<PlantSpec> {
        let empty_f = RawFriction::default();
        let base_f = model.friction.unwrap_or(&empty_f);
        let friction = match &self.friction {
            Some(f) => f.over(base_f).build(plant_ctx).map_err(rekey)?,
            None => match model.friction {
                Some(f) => f.build(plant_ctx).map_err(rekey)?,
                None => Friction::none(),
            },
        };
        let platform = match &self.platform {
            Some(p) => p.over(model.platform).build(plant_ctx).map_err(rekey)?,
            None => model.platform.build(plant_ctx).map_err(rekey)?,
        };
        let empty_l = RawLoad::default();
        let base_l = model.load.unwrap_or(&empty_l);
        let load = match &self.load {
            Some(l) => l.over(base_l).build(),
            None => base_l.build(),
        };
        Ok(PlantSpec {
            friction,
            platform,
            load,
        })
    }
}

/// `[control]` => config text (every key explicit; reads back to the same spec).
pub(super) fn write_control(w: &mut String, c: &ControlSpec) {
    let v3 = |g: &[f64; 3]| format!("[{}, {}, {}]", fmt_f64(g[0]), fmt_f64(g[1]), fmt_f64(g[2]));
    let _ = writeln!(
        w,
        "\n[control]   # rps3 control: the reference is [trajectory]"
    );
    let _ = writeln!(w, "rate = {}   # Hz, zero-order hold", fmt_f64(c.rate));
    if let Some(kp) = &c.kp {
        let _ = writeln!(w, "kp = {}   # N/m", v3(kp));
    }
    if let Some(kd) = &c.kd {
        let _ = writeln!(w, "kd = {}   # N·s/m", v3(kd));
    }
    let _ = writeln!(
        w,
        "bandwidth = {}   # Hz, of the default gains (kp, kd omitted)",
        fmt_f64(c.bandwidth)
    );
    let _ = writeln!(
        w,
        "damping = {}   # ζ of the default gains",
        fmt_f64(c.damping)
    );
    let _ = writeln!(w, "feedforward = \"{}\"", c.feedforward.as_str());
    let _ = writeln!(w, "noise = {}   # encoder σ, m", fmt_f64(c.noise));
    let _ = writeln!(w, "seed = {}", c.seed);
}

/// `[plant]` => config text with every key explicit (per-class tables included), so that it
/// reads back to the same spec whatever the model's tables say.
pub(super) fn write_plant(w: &mut String, p: &PlantSpec) {
    let f = &p.friction;
    let _ = writeln!(
        w,
        "\n[plant.friction]   # the simulated robot where it differs from the model"
    );
    let _ = writeln!(w, "revolute_radius = {}   # m", fmt_f64(f.revolute_radius));
    let _ = writeln!(
        w,
        "spherical_radius = {}   # m",
        fmt_f64(f.spherical_radius)
    );
    let _ = writeln!(w, "coupling = \"{}\"", f.coupling.as_str());
    match f.sign {
        SignModel::Exact { zero_velocity } => {
            let _ = writeln!(w, "sign = \"exact\"");
            let _ = writeln!(w, "zero_velocity = {}   # m/s", fmt_f64(zero_velocity));
        }
        SignModel::Tanh {
            transition_velocity,
        } => {
            let _ = writeln!(w, "sign = \"tanh\"");
            let _ = writeln!(
                w,
                "transition_velocity = {}   # m/s",
                fmt_f64(transition_velocity)
            );
        }
    }
    for class in JointClass::ALL {
        let c = f.class(class);
        let _ = writeln!(w, "\n[plant.friction.{}]", class.as_str());
        let _ = writeln!(w, "coulomb = {}", fmt_f64(c.coulomb));
        let _ = writeln!(w, "static = {}", fmt_f64(c.stiction));
        let _ = writeln!(w, "viscous = {}   # N·s/m", fmt_f64(c.viscous));
    }
    let pl = &p.platform;
    let _ = writeln!(w, "\n[plant.platform]");
    let _ = writeln!(w, "mass = {}   # kg", fmt_f64(pl.mass));
    let i = &pl.inertia;
    let rows: Vec<String> = (0..3)
        .map(|r| {
            format!(
                "[{}, {}, {}]",
                fmt_f64(i[(r, 0)]),
                fmt_f64(i[(r, 1)]),
                fmt_f64(i[(r, 2)])
            )
        })
        .collect();
    let _ = writeln!(w, "inertia = [{}]   # kg·m², 3x3", rows.join(", "));
    let c = &pl.com;
    let _ = writeln!(
        w,
        "com = [{}, {}, {}]   # m",
        fmt_f64(c[0]),
        fmt_f64(c[1]),
        fmt_f64(c[2])
    );
    let (fo, mo) = (&p.load.force, &p.load.moment);
    let _ = writeln!(w, "\n[plant.load]");
    let _ = writeln!(
        w,
        "force = [{}, {}, {}]   # N",
        fmt_f64(fo[0]),
        fmt_f64(fo[1]),
        fmt_f64(fo[2])
    );
    let _ = writeln!(
        w,
        "moment = [{}, {}, {}]   # N·m",
        fmt_f64(mo[0]),
        fmt_f64(mo[1]),
        fmt_f64(mo[2])
    );
}

#[cfg(test)]
mod tests {
    use super::super::{parse_config, to_toml};
    use crate::error::Error;
    use crate::model::presets::preset;
    use crate::model::{Feedforward, Robot};
    use std::path::Path;

    fn parse(text: &str) -> crate::Result<Robot> {
        parse_config(text, "test.toml", Path::new("."))
    }

    fn base() -> String {
        to_toml(&preset("zhang2018-regular").unwrap())
    }

    fn err_key(text: &str) -> (String, String) {
        match parse(text) {
            Err(Error::Config { key, reason, .. }) => (key, reason),
            other => panic!("expected a config error, got {other:?}"),
        }
    }

    #[test]
    fn control_defaults_and_values() {
        let r = parse(&(base() + "\n[control]\n")).unwrap();
        let c = r.control.unwrap();
        assert_eq!(c, crate::model::ControlSpec::default());
        assert_eq!((c.rate, c.bandwidth, c.damping), (1000.0, 20.0, 0.7));
        let r = parse(
            &(base()
                + "\n[control]\nrate = 200\nkp = [1e5, 2e5, 3e5]\nkd = [0, 1, 2]\n\
                   feedforward = \"computed-torque\"\nnoise = 1e-6\nseed = 7\n"),
        )
        .unwrap();
        let c = r.control.unwrap();
        assert_eq!(c.rate, 200.0);
        assert_eq!(c.bandwidth, 10.0, "capped at rate / 20");
        assert_eq!(c.kp, Some([1e5, 2e5, 3e5]));
        assert_eq!(c.kd, Some([0.0, 1.0, 2.0]));
        assert_eq!(c.feedforward, Feedforward::ComputedTorque);
        assert_eq!((c.noise, c.seed), (1e-6, 7));
        assert!(r.plant.is_none());
    }

    #[test]
    fn control_errors_name_the_key() {
        for (text, key, what) in [
            ("rate = 0", "control.rate", "must be > 0"),
            ("rate = 1e9", "control.rate", "must be ≤"),
            ("kp = [1, -1, 1]", "control.kp[1]", "must be > 0"),
            ("kd = [1, 1, -2]", "control.kd[2]", "must be ≥ 0"),
            (
                "bandwidth = 600",
                "control.bandwidth",
                "half the controller rate",
            ),
            ("damping = 0", "control.damping", "must be > 0"),
            (
                "feedforward = \"pid\"",
                "control.feedforward",
                "\"computed-torque\"",
            ),
            ("noise = -1e-3", "control.noise", "must be ≥ 0"),
            ("seed = -1", "control.seed", "must be ≥ 0"),
            ("gain = 1", "control.gain", "unknown key"),
        ] {
            let (k, reason) = err_key(&(base() + "\n[control]\n" + text + "\n"));
            assert_eq!(k, key, "{text}: {reason}");
            assert!(reason.contains(what), "{text}: {reason}");
        }
        let long = base().replacen("duration = 1.0", "duration = 2.0", 1);
        let (k, reason) = err_key(&(long + "\n[control]\nrate = 1e7\n"));
        assert_eq!(k, "control.rate");
        assert!(reason.contains("exceed the limit"), "{reason}");
    }

    #[test]
    fn plant_merges_key_by_key() {
        let model = base().replace(
            "\n[load]",
            "\n[friction.prismatic]\ncoulomb = 0.10\nviscous = 40.0\n\n[load]",
        );
        let r = parse(
            &(model
                + "\n[plant.friction]\ncoulomb = 0.144\n[plant.platform]\nmass = 6.5\n\
                   [plant.load]\nforce = [0, 0, 50]\n"),
        )
        .unwrap();
        let p = r.plant.as_ref().unwrap();
        // The model's per-class value stays; the others follow the plant's top level.
        assert_eq!(r.friction.prismatic.coulomb, 0.10);
        assert_eq!(p.friction.prismatic.coulomb, 0.10);
        assert_eq!(p.friction.prismatic.viscous, 40.0);
        assert_eq!(p.friction.revolute.coulomb, 0.144);
        assert_eq!(p.friction.spherical.coulomb, 0.144);
        assert_eq!(p.friction.revolute.viscous, r.friction.revolute.viscous);
        assert_eq!(p.platform.mass, 6.5);
        assert_eq!(p.platform.inertia, r.platform.inertia);
        assert_eq!(p.load.force, nalgebra::Vector3::new(0.0, 0.0, 50.0));
        assert_eq!(p.load.moment, r.load.moment);
        let plant = r.plant_robot();
        assert_eq!(plant.platform.mass, 6.5);
        assert_eq!(plant.geometry, r.geometry);
        // Restating the class in the plant overrides it.
        let r2 = parse(&(parse_text_with_class())).unwrap();
        assert_eq!(r2.plant.unwrap().friction.prismatic.coulomb, 0.2);
    }

    fn parse_text_with_class() -> String {
        base().replace(
            "\n[load]",
            "\n[friction.prismatic]\ncoulomb = 0.10\n\n[load]",
        ) + "\n[plant.friction]\ncoulomb = 0.144\n[plant.friction.prismatic]\ncoulomb = 0.2\n"
    }

    #[test]
    fn plant_errors_name_the_plant_key() {
        let (k, reason) = err_key(&(base() + "\n[plant.friction]\ncoulomb = -0.1\n"));
        assert_eq!(k, "plant.friction.coulomb");
        assert!(
            reason.contains("must be ≥ 0") && reason.contains("line"),
            "{reason}"
        );
        let (k, _) = err_key(&(base() + "\n[plant.platform]\nmass = 0\n"));
        assert_eq!(k, "plant.platform.mass");
        let (k, reason) = err_key(&(base() + "\n[plant.friction]\nstatic = 0.01\n"));
        assert_eq!(k, "plant.friction.static", "{reason}");
        let (k, reason) = err_key(&(base() + "\n[plant.geometry]\nzero_lengths = [1, 1, 1]\n"));
        assert!(k.starts_with("plant"), "{k}: {reason}");
        assert!(reason.contains("unknown key"), "{reason}");
    }

    #[test]
    fn control_and_plant_round_trip() {
        let text = base()
            + "\n[control]\nkp = [1e5, 2e5, 3e5]\nfeedforward = \"one-pass\"\nnoise = 2e-7\n\
               \n[plant.friction]\ncoulomb = 0.096\n[plant.friction.revolute]\nviscous = 3.0\n\
               [plant.platform]\nmass = 7.0\ncom = [0, 0, 0.01]\n";
        let r = parse(&text).unwrap();
        assert!(r.control.is_some() && r.plant.is_some());
        let back = parse(&to_toml(&r)).unwrap();
        assert_eq!(back, r);
    }
}
