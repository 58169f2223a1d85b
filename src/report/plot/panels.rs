//! `panels_svg`: stacked time-series panels (the identification plot), as written by the
//! identify developer before the figure rework (kept as it was; not yet on the 10× canvas).

use plotters::prelude::*;
use std::path::Path;

/// One series: a label and (t, value) points.
type Series = (String, Vec<(f64, f64)>);

fn range(series: &[Series]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, pts) in series {
        for &(_, v) in pts {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9 + 0.01 * hi.abs().max(lo.abs()));
    // Extra head room so that the legend (upper right) sits above the curves.
    (lo - pad, hi + pad + 0.3 * (hi - lo + 2.0 * pad))
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    y_label: &str,
    t_range: (f64, f64),
    series: &[Series],
) -> Result<(), String> {
    let (lo, hi) = range(series);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(t_range.0..t_range.1, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_label)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    let colors = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
    ];
    for (i, (label, pts)) in series.iter().enumerate() {
        let c = colors[i % colors.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().cloned(), c.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// One panel of [`panels_svg`]: title, y-axis label with unit, and its series (label, points).
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// y-axis label with the unit.
    pub y_label: String,
    /// The curves: (legend label, (t in s, value) points).
    pub series: Vec<(String, Vec<(f64, f64)>)>,
}

/// `panels => SVG file` at `path`: the panels stacked vertically over a common time axis (s),
/// titled with `title`. Used by the identification plot.
pub fn panels_svg(path: &Path, title: &str, panels: &[Panel]) -> Result<(), String> {
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in panels {
        for (_, pts) in &p.series {
            for &(t, _) in pts {
                t0 = t0.min(t);
                t1 = t1.max(t);
            }
        }
    }
    if !(t0.is_finite() && t1.is_finite()) {
        (t0, t1) = (0.0, 1.0);
    }
    let t1 = t1.max(t0 + 1e-9);
    let height = 60 + 280 * panels.len().max(1) as u32;
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (head, body) = root.split_vertically(36);
    head.draw(&Text::new(title.to_string(), (12, 8), ("sans-serif", 20)))
        .map_err(|e| e.to_string())?;
    let areas = body.split_evenly((panels.len().max(1), 1));
    for (p, area) in panels.iter().zip(areas.iter()) {
        panel(area, &p.title, &p.y_label, (t0, t1), &p.series)?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
