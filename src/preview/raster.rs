//! Pictures as PNG through tiny-skia (no system fonts: labels use a built-in stroke font).

use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform,
};

use super::{font, Anchor, Item, Picture, Rgb};

/// Why a picture cannot be rendered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// A picture of zero pixels.
    #[error("the picture size is zero")]
    Empty,
    /// PNG encoding failed.
    #[error("cannot encode the PNG: {0}")]
    Encode(String),
}

fn paint(c: Rgb) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(c.0, c.1, c.2, 255));
    p.anti_alias = true;
    p
}

#[allow(clippy::cast_possible_truncation)]
fn f(x: f64) -> f32 {
    x as f32
}

fn polyline(points: &[[f64; 2]], close: bool) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    let (first, rest) = points.split_first()?;
    pb.move_to(f(first[0]), f(first[1]));
    for p in rest {
        pb.line_to(f(p[0]), f(p[1]));
    }
    if close {
        pb.close();
    }
    pb.finish()
}

fn fill_with(pm: &mut Pixmap, path: &tiny_skia::Path, color: Rgb) {
    pm.fill_path(
        path,
        &paint(color),
        FillRule::Winding,
        Transform::identity(),
        None,
    );
}

/// The picture rendered to PNG bytes.
pub fn to_png(pic: &Picture) -> Result<Vec<u8>, RenderError> {
    let mut pm = Pixmap::new(pic.width, pic.height).ok_or(RenderError::Empty)?;
    let bg = pic.background;
    pm.fill(Color::from_rgba8(bg.0, bg.1, bg.2, 255));
    for g in &pic.groups {
        for it in &g.items {
            match it {
                Item::Polygon { points, fill } => {
                    if let Some(path) = polyline(points, true) {
                        fill_with(&mut pm, &path, *fill);
                        // A hairline of the same colour closes the seams between triangles.
                        let stroke = Stroke {
                            width: 0.6,
                            line_join: LineJoin::Round,
                            ..Stroke::default()
                        };
                        pm.stroke_path(&path, &paint(*fill), &stroke, Transform::identity(), None);
                    }
                }
                Item::Line {
                    points,
                    stroke,
                    width,
                } => {
                    if let Some(path) = polyline(points, false) {
                        let s = Stroke {
                            width: f(*width),
                            line_cap: LineCap::Round,
                            line_join: LineJoin::Round,
                            ..Stroke::default()
                        };
                        pm.stroke_path(&path, &paint(*stroke), &s, Transform::identity(), None);
                    }
                }
                Item::Dot { at, radius, fill } => {
                    if let Some(path) = PathBuilder::from_circle(f(at[0]), f(at[1]), f(*radius)) {
                        fill_with(&mut pm, &path, *fill);
                    }
                }
                Item::Text {
                    at,
                    text,
                    color,
                    size,
                    anchor,
                } => {
                    let shift = match anchor {
                        Anchor::Start => 0.5,
                        Anchor::Middle => 0.0,
                        Anchor::End => -0.5,
                    };
                    let width = text_width(text, *size);
                    draw_text(
                        &mut pm,
                        &[at[0] + shift * width, at[1]],
                        text,
                        *color,
                        *size,
                    );
                }
            }
        }
    }
    pm.encode_png()
        .map_err(|e| RenderError::Encode(e.to_string()))
}

/// The width of a label in the stroke font.
fn text_width(text: &str, size: f64) -> f64 {
    5.0 * size / 7.0 * text.chars().count() as f64
}

fn draw_text(pm: &mut Pixmap, at: &[f64; 2], text: &str, color: Rgb, size: f64) {
    // `C_i`: a C with the index as a subscript.
    if let Some(index) = text.strip_prefix("C_") {
        let scale = size / 7.0;
        draw_text(pm, &[at[0] - 3.0 * scale, at[1]], "C", color, size);
        let n = index.chars().count() as f64;
        draw_text(
            pm,
            &[at[0] + 2.5 * scale + 1.75 * scale * n, at[1] + 2.0 * scale],
            index,
            color,
            size * 0.7,
        );
        return;
    }
    let scale = size / 7.0;
    let advance = 5.0 * scale;
    let width = advance * text.chars().count() as f64;
    let x0 = at[0] - 0.5 * width;
    let stroke = Stroke {
        width: f(scale * 0.9),
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    };
    for (i, c) in text.chars().enumerate() {
        let Some(strokes) = font::glyph(c) else {
            continue;
        };
        for s in strokes {
            let pts: Vec<[f64; 2]> = s
                .iter()
                .map(|&(x, y)| {
                    [
                        x0 + advance * i as f64 + f64::from(x) * scale,
                        at[1] - f64::from(y) * scale,
                    ]
                })
                .collect();
            if let Some(path) = polyline(&pts, false) {
                pm.stroke_path(&path, &paint(color), &stroke, Transform::identity(), None);
            }
        }
    }
}
