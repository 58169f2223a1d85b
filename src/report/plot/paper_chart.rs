//! `paper_vs_ours.svg` (reproduce): the paper's relative drive-force differences per leg beside
//! ours, as grouped bars (one group per leg, one bar per series), values printed on the bars.

use super::{draw_legend, font, px, render_svg, tick_label, LegendItem, Swatch, GRID, INK};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One series of the chart: a label, a colour and one value per leg, in percent (non-finite
/// values are left out).
#[derive(Debug, Clone)]
pub struct BarSeries {
    /// Legend text.
    pub label: String,
    /// Fill colour.
    pub color: RGBColor,
    /// Values for legs 1–3, %.
    pub values: [f64; 3],
    /// Legend row (0-based) the entry is placed in.
    pub legend_row: usize,
}

const WIDTH: f64 = 480.0;
const HEIGHT: f64 = 360.0;

/// `(title, series) => SVG text`: bars grouped by leg, the y axis "Δτ relative to τ0 (%)",
/// the legend above the plot (never over a bar).
pub fn paper_chart_figure(title: &str, series: &[BarSeries]) -> Result<String, String> {
    let top = series
        .iter()
        .flat_map(|s| s.values)
        .filter(|v| v.is_finite())
        .fold(0.0_f64, f64::max);
    let hi = if top > 0.0 { top * 1.15 } else { 1.0 };
    let rows = series.iter().map(|s| s.legend_row + 1).max().unwrap_or(0);
    let legend_h = 22.0 * rows as f64;
    render_svg((WIDTH as u32, (HEIGHT + legend_h) as u32), |root| {
        let e = |e: DrawingAreaErrorKind<_>| format!("{e}");
        let (head, body) = root.split_vertically(px(30.0 + legend_h));
        head.draw(&Text::new(
            title.to_string(),
            (px(8.0), px(14.0)),
            font(15.0, &INK).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(e)?;
        for i in 0..rows {
            let items: Vec<LegendItem> = series
                .iter()
                .filter(|s| s.legend_row == i)
                .map(|s| LegendItem {
                    label: s.label.clone(),
                    color: s.color,
                    swatch: Swatch::Box,
                })
                .collect();
            draw_legend(&head, 8.0, 38.0 + 22.0 * i as f64, 13.5, &items)?;
        }
        let mut chart = ChartBuilder::on(&body)
            .margin_left(px(4.0))
            .margin_right(px(12.0))
            .margin_top(px(6.0))
            .x_label_area_size(px(34.0))
            .y_label_area_size(px(62.0))
            .build_cartesian_2d(0.0..3.0, 0.0..hi)
            .map_err(e)?;
        let xfmt = |v: &f64| {
            let k = v - 0.5;
            if (k - k.round()).abs() < 1e-9 && (0.0..3.0).contains(&k) {
                format!("leg {}", k.round() as i32 + 1)
            } else {
                String::new()
            }
        };
        let yfmt = |v: &f64| tick_label(*v);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID.stroke_width(px(1.0) as u32))
            .axis_style(INK.stroke_width(px(1.0) as u32))
            .set_all_tick_mark_size(px(0.0))
            .x_labels(7)
            .y_labels(5)
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .label_style(font(15.0, &INK))
            .axis_desc_style(font(15.0, &INK))
            .y_desc("Δτ relative to τ0 (%)")
            .draw()
            .map_err(e)?;
        let m = series.len().max(1) as f64;
        let w = 0.8 / m;
        for leg in 0..3 {
            for (j, s) in series.iter().enumerate() {
                let v = s.values[leg];
                if !v.is_finite() {
                    continue;
                }
                let a = leg as f64 + 0.1 + j as f64 * w;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a + 0.08 * w, 0.0), (a + 0.92 * w, v)],
                        s.color.filled(),
                    )))
                    .map_err(e)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{v:.1}"),
                        (a + 0.5 * w, v),
                        font(13.0, &INK).pos(Pos::new(HPos::Center, VPos::Bottom)),
                    )))
                    .map_err(e)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_and_labels() {
        let svg = paper_chart_figure(
            "t",
            &[
                BarSeries {
                    label: "paper".into(),
                    color: super::super::PAPER,
                    values: [18.1, 12.6, 16.5],
                    legend_row: 0,
                },
                BarSeries {
                    label: "ours".into(),
                    color: super::super::WITH_FRICTION,
                    values: [5.0, f64::NAN, 30.0],
                    legend_row: 1,
                },
            ],
        )
        .unwrap();
        for s in ["leg 1", "leg 3", "18.1", "30.0", "paper", "ours"] {
            assert!(svg.contains(s), "{s}");
        }
        // 5 bars (one value is NaN) + 2 legend swatches + the background rectangle.
        assert_eq!(svg.matches("<rect").count(), 8);
    }
}
