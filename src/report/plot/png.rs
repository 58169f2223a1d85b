//! PNG figures: `SVG bytes => PNG bytes` by resvg, with the font shipped in the repository
//! (`src/report/plot/fonts/`, DejaVu Sans 2.37.3), so a PNG has the same text on every machine
//! and never depends on the fonts installed.
//!
//! The PNG is rendered from the very SVG written beside it (see
//! [`crate::report::out_dir::OutDir::set_rasterizer`]): its pixel size is the SVG's nominal
//! size times [`SCALE`] on a white background: a single-column figure (480 px nominal) becomes
//! 1440 px wide, 300 dpi when printed 4.8 in wide and 411 dpi at a 3.5 in journal column.

use resvg::{tiny_skia, usvg};
use std::sync::{Arc, OnceLock};

/// Output pixels per nominal SVG pixel.
pub const SCALE: f32 = 3.0;

/// The shipped font (see the module doc).
static FONT: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// The font database with the shipped font as every generic family (loaded once).
fn fonts() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        db.set_serif_family("DejaVu Sans");
        db.set_monospace_family("DejaVu Sans");
        Arc::new(db)
    })
    .clone()
}

/// `SVG bytes => PNG bytes` at [`SCALE`] × the SVG's nominal size, white background. Errors: an
/// SVG resvg cannot parse, an empty or oversized (> 2^28 pixels) image, a PNG encoder failure.
pub fn svg_to_png(svg: &[u8]) -> Result<Vec<u8>, String> {
    let opt = usvg::Options {
        fontdb: fonts(),
        font_family: "DejaVu Sans".into(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_data(svg, &opt).map_err(|e| format!("cannot read the SVG: {e}"))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * SCALE).ceil() as u32,
        (size.height() * SCALE).ceil() as u32,
    );
    if w == 0 || h == 0 || u64::from(w) * u64::from(h) > 1 << 28 {
        return Err(format!("cannot render a {w} × {h} pixel image"));
    }
    let mut pixmap =
        tiny_skia::Pixmap::new(w, h).ok_or_else(|| format!("cannot allocate {w} × {h} pixels"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(SCALE, SCALE),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| format!("cannot encode the PNG: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decode `png` into (width, height, RGBA pixels).
    fn decode(png: &[u8]) -> (u32, u32, Vec<u8>) {
        let p = tiny_skia::Pixmap::decode_png(png).unwrap();
        (p.width(), p.height(), p.data().to_vec())
    }

    #[test]
    fn text_and_lines_are_drawn_at_the_scale() {
        let svg = br##"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100" viewBox="0 0 2000 1000">
            <line x1="0" y1="500" x2="2000" y2="500" stroke="#1f64b4" stroke-width="20"/>
            <text x="100" y="300" font-family="sans-serif" font-size="200">T 12 N</text></svg>"##;
        let (w, h, px) = decode(&svg_to_png(svg).unwrap());
        assert_eq!((w, h), (600, 300));
        let at = |x: u32, y: u32| &px[4 * (y * w + x) as usize..4 * (y * w + x) as usize + 3];
        // The line (y = 50 nominal → 150 px) is blue, the corner is the white background.
        assert_eq!(at(300, 150), &[31, 100, 180]);
        assert_eq!(at(599, 299), &[255, 255, 255]);
        // The text is rendered with the shipped font: dark pixels in its box (x 30–180, y 40–90).
        let dark = (30..180)
            .flat_map(|x| (40..95).map(move |y| (x, y)))
            .filter(|&(x, y)| at(x, y)[0] < 128)
            .count();
        assert!(dark > 200, "text not rendered ({dark} dark pixels)");
    }

    #[test]
    fn bad_svg_is_an_error_not_a_panic() {
        assert!(svg_to_png(b"<svg").unwrap_err().contains("SVG"));
        assert!(svg_to_png(b"").is_err());
        let zero = br#"<svg xmlns="http://www.w3.org/2000/svg" width="0" height="0"></svg>"#;
        assert!(svg_to_png(zero).is_err());
    }
}
