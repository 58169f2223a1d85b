//! `drive_forces.svg`: the paper's Fig. 7 layout — one panel per leg with the drive force with
//! and without friction against time — plus a panel of Δτ = τ − τ0 for the three legs, with the
//! Coulomb switching instants (a prismatic or revolute joint's sliding velocity changes sign,
//! so its Coulomb force flips) marked in the leg panels.

use super::{
    draw_legend, finite_runs, font, padded_range, px, render_svg, text_width, tick_label,
    LegendItem, Swatch, GRID, INK, LEG, SWITCH, WITHOUT_FRICTION, WITH_FRICTION,
};
use crate::friction::model::JointVelocities;
use crate::simulate::Record;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A Coulomb switching instant: the sliding velocity of joint `joint` (`'P'` prismatic, `'R'`
/// revolute) of leg `leg` (0-based) changes sign at time `t`, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch {
    /// Time, s (linear interpolation between the two samples around the zero).
    pub t: f64,
    /// Leg, 0-based.
    pub leg: usize,
    /// `'P'` or `'R'`.
    pub joint: char,
}

/// The data of the figure, independent of where it came from (inverse dynamics, forward
/// dynamics, control): per sample time and the drive forces of the three legs. Missing values
/// (failed samples) are NaN and leave a gap in the line.
#[derive(Debug, Clone, Default)]
pub struct LegForces {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Drive force without friction τ0_n, N (positive pushes the rod out), one Vec per leg.
    pub ideal: [Vec<f64>; 3],
    /// Drive force with friction τ_n, N, one Vec per leg.
    pub friction: [Vec<f64>; 3],
    /// Coulomb switching instants to mark.
    pub switches: Vec<Switch>,
}

/// `(t, v) => instants where v changes sign`, by linear interpolation between the samples
/// around each zero (a sample exactly 0 between opposite signs is the instant itself). Samples
/// with a non-finite value break the sequence.
pub fn sign_changes(t: &[f64], v: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    let mut last: Option<(f64, f64)> = None; // last non-zero finite (t, v)
    for (&ti, &vi) in t.iter().zip(v) {
        if !(ti.is_finite() && vi.is_finite()) {
            last = None;
            continue;
        }
        if vi == 0.0 {
            continue;
        }
        if let Some((tp, vp)) = last {
            if vp.signum() != vi.signum() {
                out.push(tp + (ti - tp) * vp / (vp - vi));
            }
        }
        last = Some((ti, vi));
    }
    out
}

impl LegForces {
    /// `records => figure data`: τ0 and τ per leg (NaN where a sample has none) and the sign
    /// changes of q̇_n (prismatic) and of the base's angular velocity ω_R,n (revolute) from
    /// each sample's kinematics ([`JointVelocities::from_kinematics`]).
    pub fn from_records(records: &[Record]) -> Self {
        let t: Vec<f64> = records.iter().map(|r| r.t).collect();
        let pick = |f: &dyn Fn(&Record) -> Option<nalgebra::Vector3<f64>>, n: usize| -> Vec<f64> {
            records
                .iter()
                .map(|r| f(r).map_or(f64::NAN, |v| v[n]))
                .collect()
        };
        let ideal = std::array::from_fn(|n| pick(&|r| r.tau_ideal(), n));
        let friction = std::array::from_fn(|n| pick(&|r| r.tau(), n));
        let vel: Vec<Option<JointVelocities>> = records
            .iter()
            .map(|r| {
                r.solution
                    .as_ref()
                    .map(|s| JointVelocities::from_kinematics(&s.kin))
            })
            .collect();
        let mut switches = Vec::new();
        for leg in 0..3 {
            for joint in ['P', 'R'] {
                let v: Vec<f64> = vel
                    .iter()
                    .map(|jv| {
                        jv.map_or(f64::NAN, |jv| match joint {
                            'P' => jv.prismatic[leg],
                            _ => jv.revolute[leg],
                        })
                    })
                    .collect();
                switches.extend(
                    sign_changes(&t, &v)
                        .into_iter()
                        .map(|t| Switch { t, leg, joint }),
                );
            }
        }
        LegForces {
            t,
            ideal,
            friction,
            switches,
        }
    }
}

/// Nominal figure width, px.
const WIDTH: f64 = 480.0;
const HEADER: f64 = 76.0;
const LEG_PANEL: f64 = 186.0;
const DIFF_PANEL: f64 = 196.0;
const TITLE_ROW: f64 = 22.0;

/// One line of a panel: its finite runs of (t, value), its style, dashed.
type PanelLine = (Vec<Vec<(f64, f64)>>, ShapeStyle, bool);

#[allow(clippy::too_many_arguments)]
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    legend: &[LegendItem],
    y_desc: &str,
    x_desc: bool,
    t_range: (f64, f64),
    lines: &[PanelLine],
    marks: &[(f64, String)],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (head, body) = area.split_vertically(px(TITLE_ROW));
    head.draw(&Text::new(
        title.to_string(),
        (px(8.0), px(TITLE_ROW / 2.0 + 1.0)),
        font(15.0, &INK).pos(Pos::new(HPos::Left, VPos::Center)),
    ))
    .map_err(e)?;
    if !legend.is_empty() {
        draw_legend(
            &head,
            8.0 + text_width(title, 15.0) + 10.0,
            TITLE_ROW / 2.0 + 1.0,
            14.0,
            legend,
        )?;
    }
    let (lo, mut hi) = padded_range(
        lines
            .iter()
            .flat_map(|(runs, _, _)| runs.iter().flatten().map(|(_, v)| v)),
    );
    if !marks.is_empty() {
        // Head room of two label rows (28 px) above the data.
        let plot_h = (area.dim_in_pixel().1 as f64 / super::S as f64) - TITLE_ROW - 30.0;
        hi += (hi - lo) * 28.0 / (plot_h - 28.0).max(20.0);
    }
    let mut chart = ChartBuilder::on(&body)
        .margin_left(px(4.0))
        .margin_right(px(16.0))
        .margin_top(px(4.0))
        .x_label_area_size(px(if x_desc { 44.0 } else { 26.0 }))
        .y_label_area_size(px(66.0))
        .build_cartesian_2d(t_range.0..t_range.1, lo..hi)
        .map_err(e)?;
    let fmt = |v: &f64| tick_label(*v);
    let mut mesh = chart.configure_mesh();
    mesh.max_light_lines(0)
        .bold_line_style(GRID.stroke_width(px(1.0) as u32))
        .axis_style(INK.stroke_width(px(1.0) as u32))
        .set_all_tick_mark_size(px(4.0))
        .x_labels(6)
        .y_labels(5)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .label_style(font(15.0, &INK))
        .axis_desc_style(font(16.0, &INK))
        .y_desc(y_desc);
    if x_desc {
        mesh.x_desc("t (s)");
    }
    mesh.draw().map_err(e)?;
    // Event marks: a thin vertical line each; labels alternate between two rows so that
    // neighbouring instants stay readable.
    let mut sorted: Vec<&(f64, String)> = marks.iter().collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (i, (t, label)) in sorted.into_iter().enumerate() {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(*t, lo), (*t, hi)],
                SWITCH.mix(0.6).stroke_width(px(1.0) as u32),
            )))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((*t, hi))
                    + Text::new(
                        label.clone(),
                        (px(2.0), px(1.0 + 13.0 * (i % 2) as f64)),
                        font(12.5, &SWITCH).pos(Pos::new(HPos::Left, VPos::Top)),
                    ),
            ))
            .map_err(e)?;
    }
    for (runs, style, dashed) in lines {
        for run in runs {
            if *dashed {
                chart
                    .draw_series(DashedLineSeries::new(
                        run.iter().cloned(),
                        px(6.0),
                        px(4.0),
                        *style,
                    ))
                    .map_err(e)?;
            } else {
                chart
                    .draw_series(LineSeries::new(run.iter().cloned(), *style))
                    .map_err(e)?;
            }
        }
    }
    Ok(())
}

/// `(title, subtitle, data) => SVG text` of the figure: a header (title, subtitle, shared
/// legend), three leg panels (τ0 dashed grey, τ blue, and every Coulomb switch of the nine
/// joints' P and R as a labelled vertical mark: the coupled friction makes a switch in any
/// joint change every leg's force) and the Δτ = τ − τ0 panel in the leg colours.
pub fn drive_forces_figure(title: &str, subtitle: &str, f: &LegForces) -> Result<String, String> {
    let height = HEADER + 3.0 * LEG_PANEL + DIFF_PANEL;
    let t0 = f.t.iter().cloned().fold(f64::INFINITY, f64::min);
    let t1 = f.t.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (t0, t1) = if t0.is_finite() && t1 > t0 {
        (t0, t1)
    } else {
        (0.0, 1.0)
    };
    render_svg((WIDTH as u32, height as u32), |root| {
        let e = |e: DrawingAreaErrorKind<_>| format!("{e}");
        let (head, rest) = root.split_vertically(px(HEADER));
        head.draw(&Text::new(
            title.to_string(),
            (px(8.0), px(14.0)),
            font(16.0, &INK).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(e)?;
        head.draw(&Text::new(
            subtitle.to_string(),
            (px(8.0), px(35.0)),
            font(14.0, &INK).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(e)?;
        draw_legend(
            &head,
            8.0,
            58.0,
            14.0,
            &[
                LegendItem {
                    label: "with friction τ".into(),
                    color: WITH_FRICTION,
                    swatch: Swatch::Line,
                },
                LegendItem {
                    label: "without friction τ0".into(),
                    color: WITHOUT_FRICTION,
                    swatch: Swatch::Dashed,
                },
                LegendItem {
                    label: "Coulomb switch".into(),
                    color: SWITCH,
                    swatch: Swatch::Mark,
                },
            ],
        )?;
        let (legs, diff) = rest.split_vertically(px(3.0 * LEG_PANEL));
        let legs = legs.split_evenly((3, 1));
        for n in 0..3 {
            let marks: Vec<(f64, String)> = f
                .switches
                .iter()
                .map(|s| (s.t, format!("{}{}", s.joint, s.leg + 1)))
                .collect();
            panel(
                &legs[n],
                &format!("Leg {}: drive force τ{}", n + 1, n + 1),
                &[],
                &format!("τ{} (N)", n + 1),
                false,
                (t0, t1),
                &[
                    (
                        finite_runs(&f.t, &f.ideal[n]),
                        WITHOUT_FRICTION.stroke_width(px(1.6) as u32),
                        true,
                    ),
                    (
                        finite_runs(&f.t, &f.friction[n]),
                        WITH_FRICTION.stroke_width(px(2.0) as u32),
                        false,
                    ),
                ],
                &marks,
            )?;
        }
        let lines: Vec<_> = (0..3)
            .map(|n| {
                let d: Vec<f64> = f.friction[n]
                    .iter()
                    .zip(&f.ideal[n])
                    .map(|(a, b)| a - b)
                    .collect();
                (
                    finite_runs(&f.t, &d),
                    LEG[n].stroke_width(px(2.0) as u32),
                    false,
                )
            })
            .collect();
        let legend: Vec<LegendItem> = (0..3)
            .map(|n| LegendItem {
                label: format!("leg {}", n + 1),
                color: LEG[n],
                swatch: Swatch::Line,
            })
            .collect();
        panel(
            &diff,
            "Δτ = τ − τ0",
            &legend,
            "Δτ (N)",
            true,
            (t0, t1),
            &lines,
            &[],
        )
    })
}

/// `(path, title, subtitle, records) => SVG file` ([`drive_forces_figure`] on
/// [`LegForces::from_records`]).
pub fn drive_forces_svg(
    path: &Path,
    title: &str,
    subtitle: &str,
    records: &[Record],
) -> Result<(), String> {
    let svg = drive_forces_figure(title, subtitle, &LegForces::from_records(records))?;
    std::fs::write(path, svg).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    #[test]
    fn sign_changes_interpolate_and_skip_gaps() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let v = [1.0, -1.0, -2.0, 0.0, 2.0, f64::NAN, -1.0];
        // 1 → −1 at 0.5; −2 → (0) → 2 at 2 + 1·(−2)/(−4) = 3; NaN breaks 2 → −1.
        assert_eq!(sign_changes(&t, &v), vec![0.5, 3.0]);
        assert!(sign_changes(&t[..1], &v[..1]).is_empty());
    }

    #[test]
    fn figure_is_fine_grained_and_labelled() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 201;
        let recs = crate::simulate::run(&robot, &|| {}).unwrap();
        let f = LegForces::from_records(&recs);
        // q̇_n is harmonic over one period: two sign changes per leg.
        for n in 0..3 {
            let p = f
                .switches
                .iter()
                .filter(|s| s.leg == n && s.joint == 'P')
                .count();
            assert_eq!(p, 2, "leg {n}");
        }
        let svg = drive_forces_figure("title", "τ > 0 pushes the rod out", &f).unwrap();
        for text in [
            "Leg 1: drive force τ1",
            "Δτ = τ − τ0",
            "t (s)",
            "with friction τ",
        ] {
            assert!(svg.contains(text), "{text}");
        }
        // Nominal 480 px wide, drawn on a 10× canvas.
        assert!(svg.contains("width=\"480\""));
        // No tick label with a needless ".0".
        assert!(!svg.contains(".0<"), "needless decimals");
        // The τ1 line: consecutive polyline points differ by less than one nominal pixel in y
        // somewhere (a staircase would only have whole-pixel steps of ≥ 10 canvas units).
        let pts: Vec<(i32, i32)> = svg
            .split("<polyline")
            .filter(|p| p.contains("stroke=\"#1F64B4\""))
            .map(|poly| {
                poly.split("points=\"")
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap()
                    .split_whitespace()
                    .map(|p| {
                        let (a, b) = p.split_once(',').unwrap();
                        (a.parse().unwrap(), b.parse().unwrap())
                    })
                    .collect::<Vec<_>>()
            })
            .max_by_key(|p| p.len())
            .expect("friction line");
        assert!(pts.len() > 100);
        assert!(pts.windows(2).any(|w| (w[1].1 - w[0].1).abs() % 10 != 0));
    }
}
