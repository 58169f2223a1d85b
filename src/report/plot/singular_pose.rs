//! `singular_pose.svg` (reproduce): the xz projection of a pose — base joints R_n, platform
//! joints S_n, the leg lines R_n S_n — with the leg lines' common point when they meet
//! (docs/model.md §4: at θ = 90° the three lines are concurrent, det J_q = 0). One panel per pose,
//! drawn to scale (equal metres per pixel on both axes).

use super::{font, px, render_svg, tick_label, GRID, INK, LEG};
use crate::kinematics::Kinematics;
use crate::model::Robot;
use crate::statics::singularity::concurrency_point;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One pose in the xz projection.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSketch {
    /// Panel title.
    pub title: String,
    /// R_n (x, z), m.
    pub base: [(f64, f64); 3],
    /// S_n (x, z), m.
    pub platform: [(f64, f64); 3],
    /// The leg lines' common point (x, z), m, when they meet
    /// ([`concurrency_point`]).
    pub concurrency: Option<(f64, f64)>,
}

impl PoseSketch {
    /// `(robot, kinematics of the pose) => sketch`: R_n and S_n from the inverse kinematics
    /// (R_n = `legs[n].s` − `legs[n].d`, S_n = `legs[n].s`), the common point from [`concurrency_point`] (kept only when
    /// every line passes within 1e-6 m of it).
    pub fn new(title: &str, robot: &Robot, kin: &Kinematics) -> Self {
        let xz = |v: &nalgebra::Vector3<f64>| (v.x, v.z);
        PoseSketch {
            title: title.into(),
            base: std::array::from_fn(|n| xz(&(kin.legs[n].s - kin.legs[n].d))),
            platform: std::array::from_fn(|n| xz(&kin.legs[n].s)),
            concurrency: concurrency_point(robot, kin)
                .filter(|c| c.max_distance < 1e-6)
                .map(|c| (c.point.x, c.point.y)),
        }
    }
}

const PANEL_W: f64 = 300.0;
const HEIGHT: f64 = 360.0;

/// `sketches => SVG text`, one panel per sketch side by side, same scale in every panel.
/// Legs in the leg colours (solid R_n → S_n; dashed continuation of the line, to the common
/// point when there is one, else 0.25 m beyond S_n), R_n open circles, S_n filled, the
/// platform as the polygon S1 S2 S3, the common point as a black ring with its coordinates.
pub fn singular_pose_figure(sketches: &[PoseSketch]) -> Result<String, String> {
    // Extended leg ends.
    let ends: Vec<[(f64, f64); 3]> = sketches
        .iter()
        .map(|s| {
            std::array::from_fn(|n| {
                let (r, p) = (s.base[n], s.platform[n]);
                match s.concurrency {
                    Some(c) => c,
                    None => {
                        let (dx, dz) = (p.0 - r.0, p.1 - r.1);
                        let l = (dx * dx + dz * dz).sqrt().max(1e-12);
                        (p.0 + 0.25 * dx / l, p.1 + 0.25 * dz / l)
                    }
                }
            })
        })
        .collect();
    let mut xs: Vec<f64> = Vec::new();
    let mut zs: Vec<f64> = Vec::new();
    for (s, e) in sketches.iter().zip(&ends) {
        for p in s.base.iter().chain(&s.platform).chain(e) {
            xs.push(p.0);
            zs.push(p.1);
        }
    }
    let fold = |v: &[f64]| {
        v.iter()
            .filter(|a| a.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &c| {
                (a.min(c), b.max(c))
            })
    };
    let (x0, x1) = fold(&xs);
    let (z0, z1) = fold(&zs);
    if !(x0.is_finite() && z0.is_finite()) {
        return Err("pose sketch: no finite points".into());
    }
    // Plot area of each panel (nominal px) and one scale for all.
    let (aw, ah) = (PANEL_W - 74.0, HEIGHT - 30.0 - 52.0);
    let pad = 0.06 * (x1 - x0).max(z1 - z0);
    let (dx, dz) = (x1 - x0 + 2.0 * pad, z1 - z0 + 2.0 * pad);
    let k = (aw / dx).min(ah / dz);
    let (cx, cz) = (0.5 * (x0 + x1), 0.5 * (z0 + z1));
    let xr = (cx - 0.5 * aw / k, cx + 0.5 * aw / k);
    let zr = (cz - 0.5 * ah / k, cz + 0.5 * ah / k);
    let width = (PANEL_W * sketches.len().max(1) as f64) as u32;
    render_svg((width, HEIGHT as u32), |root| {
        let e = |e: DrawingAreaErrorKind<_>| format!("{e}");
        let panels = root.split_evenly((1, sketches.len().max(1)));
        for ((s, end), area) in sketches.iter().zip(&ends).zip(&panels) {
            let (head, body) = area.split_vertically(px(30.0));
            head.draw(&Text::new(
                s.title.clone(),
                (px(PANEL_W / 2.0), px(15.0)),
                font(15.0, &INK).pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(e)?;
            let mut chart = ChartBuilder::on(&body)
                .margin_left(px(4.0))
                .margin_right(px(10.0))
                .margin_top(px(2.0))
                .x_label_area_size(px(44.0))
                .y_label_area_size(px(60.0))
                .build_cartesian_2d(xr.0..xr.1, zr.0..zr.1)
                .map_err(e)?;
            let fmt = |v: &f64| tick_label(*v);
            chart
                .configure_mesh()
                .max_light_lines(0)
                .bold_line_style(GRID.stroke_width(px(1.0) as u32))
                .axis_style(INK.stroke_width(px(1.0) as u32))
                .set_all_tick_mark_size(px(4.0))
                .x_labels(4)
                .y_labels(5)
                .x_label_formatter(&fmt)
                .y_label_formatter(&fmt)
                .label_style(font(14.0, &INK))
                .axis_desc_style(font(15.0, &INK))
                .x_desc("x (m)")
                .y_desc("z (m)")
                .draw()
                .map_err(e)?;
            // Base line through the R_n (they are collinear in xz: all at z = 0 here; drawn
            // as the polygon R1 R2 R3 in general).
            let mut base: Vec<(f64, f64)> = s.base.to_vec();
            base.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(std::iter::once(PathElement::new(
                    base,
                    INK.stroke_width(px(3.0) as u32),
                )))
                .map_err(e)?;
            let mut plat: Vec<(f64, f64)> = s.platform.to_vec();
            plat.push(s.platform[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    plat,
                    INK.stroke_width(px(2.5) as u32),
                )))
                .map_err(e)?;
            for n in 0..3 {
                let c = LEG[n];
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![s.base[n], s.platform[n]],
                        c.stroke_width(px(3.0) as u32),
                    )))
                    .map_err(e)?;
                chart
                    .draw_series(DashedLineSeries::new(
                        [s.platform[n], end[n]],
                        px(6.0),
                        px(4.0),
                        c.stroke_width(px(1.5) as u32),
                    ))
                    .map_err(e)?;
                chart
                    .draw_series([
                        Circle::new(s.base[n], px(4.5), WHITE.filled()),
                        Circle::new(s.base[n], px(4.5), c.stroke_width(px(2.0) as u32)),
                        Circle::new(s.platform[n], px(4.0), c.filled()),
                    ])
                    .map_err(e)?;
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(s.base[n])
                            + Text::new(
                                format!("R{}", n + 1),
                                (0, px(8.0)),
                                font(13.0, &c).pos(Pos::new(HPos::Center, VPos::Top)),
                            ),
                    ))
                    .map_err(e)?;
            }
            if let Some(p) = s.concurrency {
                chart
                    .draw_series([
                        Circle::new(p, px(6.0), INK.stroke_width(px(2.0) as u32)),
                        Circle::new(p, px(1.5), INK.filled()),
                    ])
                    .map_err(e)?;
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(p)
                            + Text::new(
                                format!("lines meet at ({:.3}, {:.3}) m", p.0, p.1),
                                (0, -px(10.0)),
                                font(13.0, &INK).pos(Pos::new(HPos::Center, VPos::Bottom)),
                            ),
                    ))
                    .map_err(e)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::inverse_kinematics;
    use crate::model::presets::preset;

    #[test]
    fn paper_pose_lines_meet_regular_do_not() {
        let paper = preset("zhang2018").unwrap();
        let st = crate::trajectory::state_at(&paper, 0.0).unwrap();
        let a = PoseSketch::new("paper", &paper, &inverse_kinematics(&paper, &st));
        let c = a.concurrency.expect("θ = 90°: concurrent");
        // docs/model.md §4: ((l/(l−k))·x, (l/(l−k))·z) with l = 0.45, k = 0.15, x = 0.
        assert!(c.0.abs() < 1e-9);
        assert!((c.1 - 1.5 * st.pos[1]).abs() < 1e-9, "{c:?}");
        let reg = preset("zhang2018-regular").unwrap();
        let st = crate::trajectory::state_at(&reg, 0.0).unwrap();
        let b = PoseSketch::new("regular", &reg, &inverse_kinematics(&reg, &st));
        assert!(b.concurrency.is_none());
        let svg = singular_pose_figure(&[a, b]).unwrap();
        let label = format!("lines meet at ({:.3}, {:.3}) m", c.0, c.1);
        assert!(svg.contains(&label), "{label}");
        assert!(svg.contains("x (m)") && svg.contains("width=\"600\""));
    }
}
