//! The reproduction's `report.html`: `report.md` rendered to HTML (pulldown-cmark) in one
//! self-contained page — the SVG figures it references are inlined, the links to each run's own
//! `report.html`, CSV and JSON stay relative links. No script; nothing is fetched.

use pulldown_cmark::{html, CowStr, Event, Options, Parser, Tag, TagEnd};
use std::path::Path;

const PAGE_CSS: &str =
    "body{font-family:system-ui,sans-serif;max-width:60rem;margin:0 auto;padding:0 1rem 3rem;\
color:#1e1e1e;line-height:1.45}table{border-collapse:collapse;margin:0.6rem 0;font-size:0.9rem}\
th,td{border-bottom:1px solid #ddd;padding:0.2rem 0.5rem;text-align:left}pre{background:#f6f6f6;\
padding:0.6rem;overflow:auto;font-size:0.8rem}code{font-size:0.9em}figure{margin:1rem 0}\
figure svg{max-width:100%;height:auto}figcaption{font-size:0.85rem;color:#555}";

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `(title, markdown, directory of the relative paths) => HTML page`. An image whose target is
/// a relative `.svg` file that exists under `base` is replaced by the SVG text (its XML
/// declaration, if any, dropped) inside a `<figure>` with the alt text as caption; other images
/// stay `<img>` elements.
pub fn markdown_page(title: &str, markdown: &str, base: &Path) -> String {
    let mut events: Vec<Event> = Vec::new();
    let mut image: Option<(String, String)> = None; // (path, alt text so far)
    for ev in Parser::new_ext(markdown, Options::ENABLE_TABLES) {
        match (&mut image, ev) {
            (None, Event::Start(Tag::Image { dest_url, .. })) => {
                image = Some((dest_url.to_string(), String::new()));
            }
            (Some((_, alt)), Event::Text(t)) => alt.push_str(&t),
            (Some((_, alt)), Event::Code(t)) => alt.push_str(&t),
            (Some(_), Event::End(TagEnd::Image)) => {
                let (path, alt) = image.take().expect("inside an image");
                let svg =
                    (path.ends_with(".svg") && !path.contains("://") && !path.starts_with('/'))
                        .then(|| std::fs::read_to_string(base.join(&path)).ok())
                        .flatten();
                let html = match svg {
                    Some(svg) => {
                        let body = match svg.find("<svg") {
                            Some(at) => &svg[at..],
                            None => svg.as_str(),
                        };
                        format!(
                            "<figure role=\"group\" aria-label=\"{}\">{body}<figcaption>{}</figcaption></figure>",
                            escape(&alt),
                            escape(&alt)
                        )
                    }
                    None => format!("<img src=\"{}\" alt=\"{}\">", escape(&path), escape(&alt)),
                };
                events.push(Event::Html(CowStr::from(html)));
            }
            (Some(_), _) => {}
            (None, ev) => events.push(ev),
        }
    }
    let mut body = String::new();
    html::push_html(&mut body, events.into_iter());
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n\
         <style>{PAGE_CSS}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
        escape(title)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inlines_svg_and_keeps_links() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("f.svg"),
            "<?xml version=\"1.0\"?>\n<svg width=\"1\" height=\"1\"></svg>",
        )
        .unwrap();
        let md = "# T\n\n![a *figure*](f.svg)\n\n![missing](g.svg)\n\n[run](r/report.html)\n\n| a | b |\n|---|---|\n| 1 | 2 |\n";
        let page = markdown_page("T & co", md, dir.path());
        assert!(page.contains("<svg width=\"1\" height=\"1\"></svg>"));
        assert!(!page.contains("<?xml"));
        assert!(page.contains("<figcaption>a figure</figcaption>"));
        assert!(page.contains("<img src=\"g.svg\" alt=\"missing\">"));
        assert!(page.contains("<a href=\"r/report.html\">run</a>"));
        assert!(page.contains("<table>") && page.contains("<title>T &amp; co</title>"));
        assert!(!page.contains("<script"));
    }
}
