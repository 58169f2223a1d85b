//! `[geometry]`: joint positions, revolute axes, zero lengths, stroke (docs/model.md §1, §10).

use super::value::{Arr, Num, Points, Vec3};
use super::{positive, Ctx, COINCIDENT_TOL, DEGENERATE_TOL};
use crate::error::Result;
use crate::model::{Geometry, PLANARITY_TOL};
use nalgebra::Vector3;
use serde::Deserialize;

/// `[geometry]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGeometry {
    base_joints: Points,
    platform_joints: Points,
    zero_lengths: Vec3,
    revolute_axes: Option<Points>,
    stroke: Option<Arr<Num, 2>>,
}

impl RawGeometry {
    /// `[geometry]` => Geometry, with the checks of docs/model.md §1 and §10: positive zero
    /// lengths, a proper stroke interval, finite non-zero axes (normalised), no coincident
    /// joints, non-degenerate base and platform triangles, and for the paper's layout (all
    /// axes ŷ) planar legs. Any other axes serve the general paths of docs/model.md §10.
    pub(super) fn build(&self, ctx: &Ctx) -> Result<Geometry> {
        let mut zero_lengths = [0.0; 3];
        for n in 0..3 {
            zero_lengths[n] = positive(
                ctx,
                self.zero_lengths.0[n].0,
                &format!("geometry.zero_lengths[{n}]"),
            )?;
        }
        let stroke = match self.stroke {
            Some(Arr([Num(lo), Num(hi)])) => {
                if lo >= hi {
                    return Err(ctx.err(
                        "geometry.stroke",
                        format!("q_min = {lo:?} m must be < q_max = {hi:?} m"),
                    ));
                }
                Some([lo, hi])
            }
            None => None,
        };
        let revolute_axes = match &self.revolute_axes {
            None => Geometry::parallel_y_axes(),
            Some(a) => {
                let raw = a.points();
                let mut out = [Vector3::zeros(); 3];
                for n in 0..3 {
                    out[n] = unit_axis(raw[n]).ok_or_else(|| {
                        ctx.err(
                            &format!("geometry.revolute_axes[{n}]"),
                            format!(
                                "not a usable direction: {:?} (zero length, a length that is not a finite number, or a component above {AXIS_COMPONENT_MAX:e})",
                                [raw[n].x, raw[n].y, raw[n].z]
                            ),
                        )
                    })?;
                }
                out
            }
        };
        let g = Geometry {
            base_joints: self.base_joints.points(),
            revolute_axes,
            platform_joints: self.platform_joints.points(),
            zero_lengths,
            stroke,
        };
        super::bounds::geometry(ctx, &g)?;
        check_geometry(ctx, &g)?;
        Ok(g)
    }
}

/// Largest accepted |component| of a revolute axis as written (only its direction matters; a
/// larger number is most likely a slip, and its square would overflow).
pub const AXIS_COMPONENT_MAX: f64 = 1e6;

/// a/|a| if |a| is finite and non-zero and no component exceeds [`AXIS_COMPONENT_MAX`] (an
/// axis read as exactly ŷ stays bit-exact ŷ; one of unit length to 4ε is kept as written).
fn unit_axis(a: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = a.norm();
    if n.is_finite() && n > 0.0 && a.amax() <= AXIS_COMPONENT_MAX {
        // A unit vector to round-off is kept as written, so that a written-back config reads
        // back bit for bit (normalising is not idempotent in floating point).
        if (n - 1.0).abs() <= 4.0 * f64::EPSILON {
            Some(a)
        } else {
            Some(a / n)
        }
    } else {
        None
    }
}

/// The shape checks of a geometry (key names as in the config file).
fn check_geometry(ctx: &Ctx, g: &Geometry) -> Result<()> {
    let lc = g.characteristic_length();
    if lc <= 0.0 || lc.is_nan() {
        return Err(ctx.err(
            "geometry.platform_joints",
            "all platform joints are at O2: the characteristic length L_c is zero",
        ));
    }
    for (key, pts) in [
        ("geometry.base_joints", &g.base_joints),
        ("geometry.platform_joints", &g.platform_joints),
    ] {
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let d = (pts[i] - pts[j]).norm();
            if d < COINCIDENT_TOL * lc {
                return Err(ctx.err(
                    key,
                    format!(
                        "joints {} and {} coincide (distance {d:?} m < {COINCIDENT_TOL:e}·L_c, L_c = {lc:?} m)",
                        i + 1,
                        j + 1
                    ),
                ));
            }
        }
        let area = 0.5 * (pts[1] - pts[0]).cross(&(pts[2] - pts[0])).norm();
        if !(area >= DEGENERATE_TOL * lc * lc) {
            return Err(ctx.err(
                key,
                format!(
                    "degenerate triangle: the three joints are collinear (area {area:?} m² < \
                     {DEGENERATE_TOL:e}·L_c², L_c = {lc:?} m)"
                ),
            ));
        }
    }
    if g.axes_are_y() {
        let err = g.planarity_error();
        if err > PLANARITY_TOL * lc {
            let y = g.leg_plane_offsets().map(|v| format!("{v:?}"));
            return Err(ctx.err(
                "geometry.platform_joints",
                format!(
                    "legs not planar: R_n,y − s_n,y = ({}) m differ by {err:?} m > {PLANARITY_TOL:e}·L_c \
                     (L_c = {lc:?} m); with every revolute axis along y, every leg must stay in a \
                     plane y = const (docs/model.md §1)",
                    y.join(", ")
                ),
            ));
        }
    }
    Ok(())
}
