//! Pictures as SVG, written directly.

use std::fmt::Write;

use super::{Anchor, Item, Picture, Rgb};

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

fn points(p: &[[f64; 2]]) -> String {
    let mut s = String::new();
    for q in p {
        let _ = write!(s, "{:.1},{:.1} ", q[0], q[1]);
    }
    s.trim_end().to_string()
}

/// Text as SVG character data.
fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The picture as an SVG document; each group becomes `<g id="...">`.
pub fn to_svg(pic: &Picture) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
        w = pic.width,
        h = pic.height
    );
    let _ = writeln!(
        s,
        r#"<rect width="100%" height="100%" fill="{}"/>"#,
        hex(pic.background)
    );
    for g in &pic.groups {
        let _ = writeln!(s, r#"<g id="{}">"#, escape(&g.id));
        for it in &g.items {
            match it {
                Item::Polygon { points: p, fill } => {
                    let _ = writeln!(
                        s,
                        r#"<polygon points="{}" fill="{}"/>"#,
                        points(p),
                        hex(*fill)
                    );
                }
                Item::Line {
                    points: p,
                    stroke,
                    width,
                } => {
                    let _ = writeln!(
                        s,
                        r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{width}"/>"#,
                        points(p),
                        hex(*stroke)
                    );
                }
                Item::Dot { at, radius, fill } => {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="{radius}" fill="{}"/>"#,
                        at[0],
                        at[1],
                        hex(*fill)
                    );
                }
                Item::Text {
                    at,
                    text,
                    color,
                    size,
                    anchor,
                } => {
                    let anchor = match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    };
                    let label = match text.strip_prefix("C_") {
                        Some(i) => format!(
                            "C<tspan baseline-shift=\"sub\" font-size=\"{:.0}\">{}</tspan>",
                            size * 0.7,
                            escape(i)
                        ),
                        None => escape(text),
                    };
                    let _ = writeln!(
                        s,
                        r#"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="{size}" fill="{}" text-anchor="{anchor}">{label}</text>"#,
                        at[0],
                        at[1],
                        hex(*color)
                    );
                }
            }
        }
        let _ = writeln!(s, "</g>");
    }
    s.push_str("</svg>\n");
    s
}
