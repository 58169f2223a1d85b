//! Figures for a paper, drawn with plotters' SVG backend.
//!
//! plotters' SVG backend writes integer pixel coordinates, which turns a slowly varying curve
//! into a staircase. Every figure here is therefore drawn on a canvas [`S`] times larger than
//! its nominal size and the SVG root is given the nominal `width`/`height` with the large
//! `viewBox` ([`render_svg`]): coordinates keep a resolution of 1/[`S`] px and text, strokes and
//! margins are given in nominal pixels through [`px`].
//!
//! Conventions shared by every figure (one colour means one thing):
//! [`WITH_FRICTION`] is always "with friction", [`WITHOUT_FRICTION`] (dashed) "without friction",
//! [`LEG`]`[n]` is always "leg n+1", [`SWITCH`] marks Coulomb switching instants, [`PAPER`] is
//! the paper's value.
//!
//! Sizes are chosen for print: the single-column figures are 480 px wide with 15–16 px text,
//! i.e. 7.9–8.4 pt when the figure is scaled to a 252 pt (3.5 in) journal column.

pub mod drive_forces;
pub mod panels;
pub mod paper_chart;
pub mod png;
pub mod singular_pose;

pub use drive_forces::{drive_forces_figure, drive_forces_svg, sign_changes, LegForces, Switch};
pub use panels::{panels_svg, Panel};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Internal canvas units per nominal SVG pixel.
pub const S: i32 = 10;

/// "With friction" (τ): blue.
pub const WITH_FRICTION: RGBColor = RGBColor(31, 100, 180);
/// "Without friction" (τ0): dark grey, dashed.
pub const WITHOUT_FRICTION: RGBColor = RGBColor(90, 90, 90);
/// Leg n+1 (Δτ panel, leg lines of the pose figure): orange, green, purple (colour-blind safe,
/// none of them used for anything else).
pub const LEG: [RGBColor; 3] = [
    RGBColor(230, 97, 1),
    RGBColor(27, 158, 119),
    RGBColor(117, 112, 179),
];
/// Coulomb switching instants (a joint's sliding velocity changes sign).
pub const SWITCH: RGBColor = RGBColor(190, 60, 120);
/// The paper's values.
pub const PAPER: RGBColor = RGBColor(40, 40, 40);
/// Grid lines.
pub const GRID: RGBColor = RGBColor(228, 228, 228);
/// Axes and text.
pub const INK: RGBColor = RGBColor(30, 30, 30);

/// Nominal pixels => canvas units.
pub fn px(v: f64) -> i32 {
    (v * S as f64).round() as i32
}

/// A text style of `size` nominal pixels in `color`.
pub fn font<'a>(size: f64, color: &'a RGBColor) -> TextStyle<'a> {
    TextStyle::from(("sans-serif", size * S as f64).into_font()).color(color)
}

/// `(nominal size, drawing) => SVG text`: draws on a canvas [`S`] times larger and gives the
/// root element the nominal width and height (the `viewBox` keeps the large coordinates).
pub fn render_svg<F>(size: (u32, u32), draw: F) -> Result<String, String>
where
    F: FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
{
    let big = (size.0 * S as u32, size.1 * S as u32);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, big).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    let old = format!("width=\"{}\" height=\"{}\"", big.0, big.1);
    let new = format!("width=\"{}\" height=\"{}\"", size.0, size.1);
    if !buf.contains(&old) {
        return Err("unexpected SVG header from plotters".into());
    }
    Ok(buf.replacen(&old, &new, 1))
}

/// A tick label without needless decimals: the shortest of up to six decimals that shows `v`
/// (0.30000000000000004 → "0.3", 480.0 → "480", −0.0 → "0"), with a typographic minus sign.
pub fn tick_label(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    match s {
        "-0" => "0".into(),
        _ => s.replace('-', "\u{2212}"),
    }
}

/// How a legend entry's sample is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// A vertical tick (event marks).
    Mark,
    /// A filled square (bars).
    Box,
}

/// A legend entry: label, colour, swatch.
#[derive(Debug, Clone)]
pub struct LegendItem {
    /// Text.
    pub label: String,
    /// Colour of the sample.
    pub color: RGBColor,
    /// Kind of sample.
    pub swatch: Swatch,
}

/// Rough width of `text` at `size` nominal px (≈ 0.47 em per character, counting characters,
/// not bytes), nominal px.
pub fn text_width(text: &str, size: f64) -> f64 {
    0.47 * size * text.chars().count() as f64
}

/// Draw `items` in a row starting at (`x`, `y`) nominal px (y = text middle); returns the x
/// after the last item.
pub fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x: f64,
    y: f64,
    size: f64,
    items: &[LegendItem],
) -> Result<f64, String> {
    let mut x = x;
    let style = font(size, &INK).pos(Pos::new(HPos::Left, VPos::Center));
    for it in items {
        if it.swatch == Swatch::Mark {
            area.draw(&PathElement::new(
                vec![(px(x + 6.0), px(y - 7.0)), (px(x + 6.0), px(y + 7.0))],
                it.color.stroke_width(px(1.5) as u32),
            ))
            .map_err(|e| e.to_string())?;
            x += 16.0;
        } else if it.swatch == Swatch::Box {
            area.draw(&Rectangle::new(
                [(px(x), px(y - 6.0)), (px(x + 12.0), px(y + 6.0))],
                it.color.filled(),
            ))
            .map_err(|e| e.to_string())?;
            x += 18.0;
        } else {
            let seg = 22.0;
            let st = it.color.stroke_width(px(2.0) as u32);
            if it.swatch == Swatch::Dashed {
                let mut a = x;
                while a < x + seg {
                    let b = (a + 5.0).min(x + seg);
                    area.draw(&PathElement::new(vec![(px(a), px(y)), (px(b), px(y))], st))
                        .map_err(|e| e.to_string())?;
                    a += 8.0;
                }
            } else {
                area.draw(&PathElement::new(
                    vec![(px(x), px(y)), (px(x + seg), px(y))],
                    st,
                ))
                .map_err(|e| e.to_string())?;
            }
            x += seg + 5.0;
        }
        area.draw(&Text::new(it.label.clone(), (px(x), px(y)), style.clone()))
            .map_err(|e| e.to_string())?;
        x += text_width(&it.label, size) + 14.0;
    }
    Ok(x)
}

/// `(series) => y range` with 6 % padding; NaN values are skipped; (−1, 1) when empty.
pub fn padded_range<'a>(values: impl IntoIterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-9 + 0.02 * hi.abs().max(lo.abs()));
    (lo - pad, hi + pad)
}

/// Split `(t, v)` at non-finite values into the runs a line is drawn through.
pub fn finite_runs(t: &[f64], v: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for (&a, &b) in t.iter().zip(v) {
        if a.is_finite() && b.is_finite() {
            cur.push((a, b));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_drop_needless_decimals() {
        assert_eq!(tick_label(480.0), "480");
        assert_eq!(tick_label(0.30000000000000004), "0.3");
        assert_eq!(tick_label(-0.0), "0");
        assert_eq!(tick_label(-12.5), "\u{2212}12.5");
        assert_eq!(tick_label(0.25), "0.25");
    }

    #[test]
    fn render_svg_keeps_nominal_size_and_fine_coordinates() {
        let svg = render_svg((100, 50), |root| {
            root.draw(&PathElement::new(
                vec![(px(10.25), px(10.0)), (px(90.0), px(40.7))],
                INK.stroke_width(px(1.0) as u32),
            ))
            .map_err(|e| e.to_string())
        })
        .unwrap();
        assert!(svg.contains("width=\"100\" height=\"50\" viewBox=\"0 0 1000 500\""));
        // 10.25 px → 102.5 → 103 canvas units: sub-pixel resolution of 0.1 px.
        assert!(svg.contains("103,100"), "{svg}");
    }

    #[test]
    fn runs_split_at_nan() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let v = [1.0, f64::NAN, 2.0, 3.0, f64::INFINITY];
        let r = finite_runs(&t, &v);
        assert_eq!(r, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }

    #[test]
    fn padded_range_skips_nan_and_pads() {
        let (lo, hi) = padded_range(&[1.0, f64::NAN, 3.0]);
        assert!(lo < 1.0 && hi > 3.0 && (hi - 3.0 - (1.0 - lo)).abs() < 1e-12);
        assert_eq!(padded_range(&[f64::NAN]), (-1.0, 1.0));
    }
}
