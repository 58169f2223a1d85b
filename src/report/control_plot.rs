//! `tracking_error.svg` of `rps3 control`: one panel per leg, the tracking error
//! e_n = q_ref,n − q_n (µm) against time for every law run, one colour per law, on one figure.

use crate::control::LawRun;
use plotters::prelude::*;
use std::path::Path;

/// One colour per law, in [`crate::model::Feedforward::ALL`] order.
const COLORS: [RGBColor; 5] = [
    RGBColor(90, 90, 90),
    RGBColor(230, 97, 1),
    RGBColor(117, 112, 179),
    RGBColor(31, 100, 180),
    RGBColor(27, 158, 119),
];

/// `(runs, title) => SVG file` at `path`.
pub fn tracking_error_svg(path: &Path, title: &str, runs: &[LawRun]) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<_>| x.to_string();
    let t1 = runs
        .iter()
        .filter_map(|r| r.rows.last().map(|w| w.t))
        .fold(1e-9, f64::max);
    let root = SVGBackend::new(path, (900, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (head, body) = root.split_vertically(36);
    head.draw(&Text::new(title.to_string(), (12, 8), ("sans-serif", 18)))
        .map_err(e)?;
    let areas = body.split_evenly((3, 1));
    for n in 0..3 {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in runs {
            for w in &r.rows {
                let v = w.e[n] * 1e6;
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
        if !lo.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        let pad = ((hi - lo) * 0.08).max(1e-6 + 0.02 * hi.abs().max(lo.abs()));
        let (lo, hi) = (lo - pad, hi + pad + 0.35 * (hi - lo + 2.0 * pad));
        let mut chart = ChartBuilder::on(&areas[n])
            .caption(
                format!("leg {}: tracking error q_ref − q", n + 1),
                ("sans-serif", 16),
            )
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..t1, lo..hi)
            .map_err(|x| x.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(format!("e{} (µm)", n + 1))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| x.to_string())?;
        for r in runs {
            let i = crate::model::Feedforward::ALL
                .iter()
                .position(|f| *f == r.law)
                .unwrap_or(0);
            let c = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    r.rows.iter().map(|w| (w.t, w.e[n] * 1e6)),
                    c.stroke_width(2),
                ))
                .map_err(|x| x.to_string())?
                .label(r.law.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|x| x.to_string())?;
    }
    root.present().map_err(|x| x.to_string())?;
    Ok(())
}
