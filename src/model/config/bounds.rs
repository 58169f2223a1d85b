//! Magnitude bounds, the last step of the validation pass: a finite but physically absurd
//! number (1e20 m, an inertia of 1e308 kg·m², a 1e154 N load) is refused at load time with its
//! key, instead of overflowing to inf/NaN deep inside a solve (where it would surface as a
//! misleading "not found" or "singular", or hang a decomposition).
//!
//! The bounds are stated relative to the robot's size, L = the largest of |R_n|, |s_n| and
//! L_n (m), and its weight W = m_total·g0 (N, g0 = 9.80665 m/s²), with absolute limits only
//! where no scale exists:
//!
//! | quantity | bound |
//! |---|---|
//! | every joint coordinate, zero length | ≤ [`MAX_LENGTH`] m (absolute) |
//! | L | ≥ [`MIN_LENGTH`] m |
//! | COM offsets, platform COM, stroke limits | ≤ 10·L |
//! | contact radii r_R, r_S | ≤ L |
//! | masses | in [[`MIN_MASS`], [`MAX_MASS`]] kg |
//! | inertia (largest entry) | ≤ m·(10·L)² |
//! | gravity | ≤ [`MAX_GRAVITY`] m/s² |
//! | load force, moment | ≤ 1e6·W, ≤ 1e6·W·L |
//! | μ_c, μ_s | ≤ [`MAX_MU`] |
//! | f_v | ≤ 1e6·W/(L/s) (N·s/m) |
//! | zero_velocity, transition_velocity | ≤ 10·L per second (m/s) |
//! | trajectory x, z (offset + amplitude, file values) | ≤ 10·L |
//! | trajectory θ (offset + amplitude, file values) | ≤ 2π rad (a larger value is most likely in degrees) |
//! | `[identify] guess`: lengths, angles | ≤ 10·L, ≤ 2π rad |
//! | frequency | ≤ [`MAX_FREQUENCY`] Hz; phase ≤ 1e6 rad; duration ≤ [`MAX_DURATION`] s |

use super::Ctx;
use crate::error::Result;
use crate::model::{Geometry, Robot, SignModel, TrajectorySource};

/// Largest joint coordinate or zero length, m (no 3-RPS robot is 10 km across).
pub const MAX_LENGTH: f64 = 1e4;
/// Smallest robot size L, m.
pub const MIN_LENGTH: f64 = 1e-6;
/// Mass range, kg.
pub const MIN_MASS: f64 = 1e-9;
/// Mass range, kg.
pub const MAX_MASS: f64 = 1e9;
/// Largest |gravity|, m/s² (≈ 100 g).
pub const MAX_GRAVITY: f64 = 1e3;
/// Largest friction coefficient.
pub const MAX_MU: f64 = 10.0;
/// Largest trajectory frequency, Hz.
pub const MAX_FREQUENCY: f64 = 1e4;
/// Largest duration, s.
pub const MAX_DURATION: f64 = 1e7;

/// `value <= bound` or an error at `key` stating the bound and its scale.
fn le(ctx: &Ctx, key: &str, value: f64, bound: f64, what: &str) -> Result<()> {
    if value.abs() <= bound {
        Ok(())
    } else {
        Err(ctx.err(
            key,
            format!("{value:e} is physically implausible: |value| must be ≤ {bound:.3e} ({what})"),
        ))
    }
}

/// The absolute bounds on joint coordinates and zero lengths (run before the geometry's own
/// checks, so that a huge coordinate is named as such, not as a planarity or coincidence
/// failure of another key).
pub(super) fn geometry(ctx: &Ctx, g: &Geometry) -> Result<()> {
    for (name, pts) in [
        ("base_joints", &g.base_joints),
        ("platform_joints", &g.platform_joints),
    ] {
        for (n, p) in pts.iter().enumerate() {
            for c in 0..3 {
                le(
                    ctx,
                    &format!("geometry.{name}[{n}][{c}]"),
                    p[c],
                    MAX_LENGTH,
                    "absolute limit, m",
                )?;
            }
        }
    }
    for n in 0..3 {
        le(
            ctx,
            &format!("geometry.zero_lengths[{n}]"),
            g.zero_lengths[n],
            MAX_LENGTH,
            "absolute limit, m",
        )?;
    }
    Ok(())
}

/// The bounds of the module comment. `(robot, ctx) => ()` or the first offending key.
pub(super) fn check(r: &Robot, ctx: &Ctx) -> Result<()> {
    let g = &r.geometry;
    geometry(ctx, g)?;
    let l = g
        .base_joints
        .iter()
        .chain(g.platform_joints.iter())
        .map(|p| p.norm())
        .chain(g.zero_lengths.iter().copied())
        .fold(0.0, f64::max);
    if !(l >= MIN_LENGTH) {
        return Err(ctx.err(
            "geometry",
            format!("the robot's size L = {l:e} m (largest joint distance or zero length) is below {MIN_LENGTH:e} m"),
        ));
    }
    let ten_l = 10.0 * l;
    let size = format!("10·L, L = {l:.4} m the robot's size");
    if let Some(s) = g.stroke {
        for (i, v) in s.iter().enumerate() {
            le(ctx, &format!("geometry.stroke[{i}]"), *v, ten_l, &size)?;
        }
    }
    for (key, m) in [
        ("platform.mass", r.platform.mass),
        ("base.mass", r.base.mass),
        ("rod.mass", r.rod.mass),
    ] {
        if !(MIN_MASS..=MAX_MASS).contains(&m) {
            return Err(ctx.err(
                key,
                format!("{m:e} kg is physically implausible: a mass must be in [{MIN_MASS:e}, {MAX_MASS:e}] kg"),
            ));
        }
    }
    for c in 0..3 {
        le(
            ctx,
            &format!("platform.com[{c}]"),
            r.platform.com[c],
            ten_l,
            &size,
        )?;
    }
    le(
        ctx,
        "base.com_from_revolute",
        r.base.com_offset,
        ten_l,
        &size,
    )?;
    le(
        ctx,
        "rod.com_from_spherical",
        r.rod.com_offset,
        ten_l,
        &size,
    )?;
    for (key, m, i) in [
        ("platform.inertia", r.platform.mass, &r.platform.inertia),
        ("base.inertia", r.base.mass, &r.base.inertia),
        ("rod.inertia", r.rod.mass, &r.rod.inertia),
    ] {
        let bound = m * ten_l * ten_l;
        le(
            ctx,
            key,
            i.amax(),
            bound,
            &format!("mass·(10·L)² with mass {m} kg and L = {l:.4} m"),
        )?;
    }
    le(
        ctx,
        "gravity",
        r.gravity.norm(),
        MAX_GRAVITY,
        "m/s², ≈ 100 g",
    )?;
    let weight = (r.platform.mass + 3.0 * (r.base.mass + r.rod.mass)) * super::G0;
    le(
        ctx,
        "load.force",
        r.load.force.norm(),
        1e6 * weight,
        &format!("1e6·W, W = {weight:.4} N the robot's weight"),
    )?;
    le(
        ctx,
        "load.moment",
        r.load.moment.norm(),
        1e6 * weight * l,
        &format!("1e6·W·L, W = {weight:.4} N, L = {l:.4} m"),
    )?;
    let f = &r.friction;
    le(
        ctx,
        "friction.revolute_radius",
        f.revolute_radius,
        l,
        &format!("L = {l:.4} m"),
    )?;
    le(
        ctx,
        "friction.spherical_radius",
        f.spherical_radius,
        l,
        &format!("L = {l:.4} m"),
    )?;
    match f.sign {
        SignModel::Exact { zero_velocity } => le(
            ctx,
            "friction.zero_velocity",
            zero_velocity,
            ten_l,
            &format!("10·L per second, m/s, L = {l:.4} m"),
        )?,
        SignModel::Tanh {
            transition_velocity,
        } => le(
            ctx,
            "friction.transition_velocity",
            transition_velocity,
            ten_l,
            &format!("10·L per second, m/s, L = {l:.4} m"),
        )?,
    }
    let fv_max = 1e6 * weight / l;
    for (class, c) in [
        ("prismatic", &f.prismatic),
        ("revolute", &f.revolute),
        ("spherical", &f.spherical),
    ] {
        // The class key when the class table exists, else the top-level one it defaults to.
        let key = |k: &str| {
            let ck = format!("friction.{class}.{k}");
            if ctx.locate(&ck).is_some() {
                ck
            } else {
                format!("friction.{k}")
            }
        };
        le(
            ctx,
            &key("coulomb"),
            c.coulomb,
            MAX_MU,
            "a friction coefficient",
        )?;
        le(
            ctx,
            &key("static"),
            c.stiction,
            MAX_MU,
            "a friction coefficient",
        )?;
        le(
            ctx,
            &key("viscous"),
            c.viscous,
            fv_max,
            &format!("1e6·W/(L/s) N·s/m, W = {weight:.4} N, L = {l:.4} m"),
        )?;
    }
    let deg = "2π rad; a larger angle is most likely given in degrees (files and [trajectory] take radians)";
    if let Some(g) = r.identify.as_ref().and_then(|i| i.guess) {
        for (c, v) in r.task_coordinates().0.iter().zip(g) {
            let (bound, what) = if c.is_angle() {
                (std::f64::consts::TAU, deg)
            } else {
                (ten_l, size.as_str())
            };
            le(ctx, &format!("identify.guess.{}", c.name()), v, bound, what)?;
        }
    }
    let Some(tr) = &r.trajectory else {
        return Ok(());
    };
    le(ctx, "trajectory.duration", tr.duration, MAX_DURATION, "s")?;
    match &tr.source {
        TrajectorySource::Harmonic { coords } => {
            for (c, h) in tr.task.0.iter().zip(coords) {
                let (bound, what) = if c.is_angle() {
                    (std::f64::consts::TAU, deg)
                } else {
                    (ten_l, size.as_str())
                };
                let name = c.name();
                let k = |f: &str| format!("trajectory.{name}.{f}");
                le(ctx, &k("offset"), h.offset, bound, what)?;
                le(ctx, &k("amplitude"), h.amplitude, bound, what)?;
                le(ctx, &k("frequency"), h.frequency, MAX_FREQUENCY, "Hz")?;
                le(ctx, &k("phase"), h.phase, 1e6, "rad")?;
            }
        }
        TrajectorySource::Samples { path, t, poses } => {
            let span = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
            le(ctx, "trajectory.file", span, MAX_DURATION, "time span, s")?;
            for (i, p) in poses.iter().enumerate() {
                for (c, coord) in tr.task.0.iter().enumerate() {
                    let name = coord.name();
                    let (bound, what) = if coord.is_angle() {
                        (std::f64::consts::TAU, deg)
                    } else {
                        (ten_l, size.as_str())
                    };
                    if !(p[c].abs() <= bound) {
                        return Err(ctx.err(
                            "trajectory.file",
                            format!(
                                "{path}: pose {} (data row {}), column {name}: {:e} is physically implausible: \
                                 |value| must be ≤ {bound:.3e} ({what})",
                                i + 1,
                                i + 1,
                                p[c]
                            ),
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}
