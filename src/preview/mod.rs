//! Pictures of motions, the way the paper draws them: the mesh at instants along the motion,
//! the control poses as small frames `C_i`, the affine control structure (the points `H_k P`
//! joined by lines) and exact point trajectories, orthographically projected and framed to fit;
//! written as SVG or PNG. And speed plots.

mod font;
pub mod plot;
mod raster;
mod svg;

use glam::DVec3;

use crate::io::{GltfView, InputError, Loaded};
use crate::motion::{control_matrices, point_trajectory, Motion};
use crate::scene::{Aabb, SceneError};
use crate::spec::{AnyMotion, MotionSpec};

pub use raster::{to_png, RenderError};
pub use svg::to_svg;

/// Why a preview cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PreviewError {
    /// The view direction is the zero vector.
    #[error("the view direction is zero")]
    ZeroView,
    /// Nothing to draw.
    #[error("the mesh has no triangles")]
    NoTriangles,
    /// The mesh's hierarchy.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// Where a label sits relative to its anchor point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts there.
    Start,
    /// The text is centred there.
    Middle,
    /// The text ends there.
    End,
}

/// One thing drawn, in picture coordinates (pixels, y down) once framed.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// A filled polygon.
    Polygon {
        /// Corners.
        points: Vec<[f64; 2]>,
        /// Fill.
        fill: Rgb,
    },
    /// An open polyline.
    Line {
        /// Vertices.
        points: Vec<[f64; 2]>,
        /// Colour.
        stroke: Rgb,
        /// Width in pixels.
        width: f64,
    },
    /// A filled dot.
    Dot {
        /// Centre.
        at: [f64; 2],
        /// Radius in pixels.
        radius: f64,
        /// Colour.
        fill: Rgb,
    },
    /// A label.
    Text {
        /// Baseline anchor point.
        at: [f64; 2],
        /// The text (`C_i` is drawn with the index as a subscript).
        text: String,
        /// Colour.
        color: Rgb,
        /// Height in pixels.
        size: f64,
        /// How the text sits on `at`.
        anchor: Anchor,
    },
}

/// A named group of items (`instant-M-K`, `controls-M`, `structure-M`, `trajectory-M-J`;
/// `axes-R`, `linear-M`, `angular-M`, `legend-M` in plots).
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Its id.
    pub id: String,
    /// What it holds.
    pub items: Vec<Item>,
}

/// A picture in pixels, written as SVG ([`to_svg`]) or PNG ([`to_png`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Background.
    pub background: Rgb,
    /// Groups, drawn in order.
    pub groups: Vec<Group>,
}

/// A preview: the picture, and how scene points land on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Preview {
    /// The picture.
    pub picture: Picture,
    /// The framing: pixel = (scale * x + dx, dy - scale * y) for projected (x, y).
    pub framing: (f64, f64, f64),
    /// The camera.
    pub camera: Camera,
}

/// An orthographic camera looking along `-dir`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Screen right.
    pub right: DVec3,
    /// Screen up.
    pub up: DVec3,
    /// Towards the viewer.
    pub dir: DVec3,
}

impl Camera {
    /// A camera seeing the scene from direction `dir` (from the scene towards the viewer),
    /// with the scene's +Y up on screen (for a view along Y, -Z is up).
    pub fn new(dir: DVec3) -> Option<Camera> {
        let dir = dir.try_normalize()?;
        let up0 = if dir.cross(DVec3::Y).length() < 1e-6 {
            -DVec3::Z * dir.y.signum()
        } else {
            DVec3::Y
        };
        let right = up0.cross(dir).normalize();
        let up = dir.cross(right);
        Some(Camera { right, up, dir })
    }

    /// Projected `(x, y)` and depth (larger is nearer).
    pub fn project(&self, p: DVec3) -> ([f64; 2], f64) {
        ([p.dot(self.right), p.dot(self.up)], p.dot(self.dir))
    }
}

/// The view direction for a name: `iso`, `front`, `side`, `top`.
pub fn named_view(name: &str) -> Option<DVec3> {
    match name {
        "iso" => Some(DVec3::new(1.0, 0.8, 1.2)),
        "front" => Some(DVec3::Z),
        "side" => Some(DVec3::X),
        "top" => Some(DVec3::Y),
        _ => None,
    }
}

/// The built-in mesh of `preview`: the generated Utah teapot fixture, compiled in.
pub fn builtin_teapot() -> Result<Loaded, InputError> {
    const TEAPOT: &[u8] = include_bytes!("../../fixtures/teapot.obj");
    crate::io::obj_from_bytes(TEAPOT.to_vec(), std::path::Path::new("teapot.obj"))
}

/// What to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct PreviewOptions {
    /// Instants along each motion (at least 1: the start).
    pub instants: usize,
    /// Model points whose trajectories are drawn (the first also gets the control structure);
    /// empty: the mesh's bounding-box centre.
    pub points: Vec<DVec3>,
    /// The view direction (from the scene towards the viewer).
    pub view: DVec3,
    /// Width and height in pixels.
    pub size: (u32, u32),
    /// Draw the control or key poses as frames `C_i`.
    pub controls: bool,
    /// Draw the affine control structure of the first point.
    pub structure: bool,
    /// Draw trajectories.
    pub trajectories: bool,
}

impl Default for PreviewOptions {
    fn default() -> Self {
        PreviewOptions {
            instants: 9,
            points: Vec::new(),
            view: DVec3::new(1.0, 0.8, 1.2),
            size: (1000, 750),
            controls: true,
            structure: true,
            trajectories: true,
        }
    }
}

/// The triangles of every mesh of a document's default scene, in scene space.
pub fn triangles(view: &GltfView, bin: &[u8]) -> Result<Vec<[DVec3; 3]>, PreviewError> {
    let graph = view.scene_graph(bin)?;
    let mut out = Vec::new();
    for n in graph.scene_nodes() {
        let world = graph.world(n);
        out.extend(
            view.triangles(bin, n)
                .into_iter()
                .map(|t| t.map(|p| world.transform_point3(p))),
        );
    }
    Ok(out)
}

const PALETTE: [(Rgb, Rgb); 2] = [
    (Rgb(214, 182, 128), Rgb(30, 60, 140)),
    (Rgb(130, 170, 220), Rgb(170, 40, 40)),
];

/// The poses the paper labels `C_i`: control poses, or key poses of an interpolation.
pub fn labelled_poses(m: &AnyMotion) -> Vec<crate::Pose> {
    match m {
        AnyMotion::Bezier(b) => b.poses().to_vec(),
        AnyMotion::BSpline(b) => b.controls().iter().filter_map(|c| c.to_pose()).collect(),
        AnyMotion::Interpolate(i) => i.keys().iter().map(|k| k.pose).collect(),
    }
}

/// What every part of a drawing needs to know.
struct Scene<'a> {
    camera: Camera,
    bbox: Aabb,
    points: Vec<DVec3>,
    mesh: &'a [[DVec3; 3]],
}

/// Draws motions (the first in the main colours, a second as the comparison) on a mesh.
pub fn preview(
    motions: &[&MotionSpec],
    mesh: &[[DVec3; 3]],
    opts: &PreviewOptions,
) -> Result<Preview, PreviewError> {
    let camera = Camera::new(opts.view).ok_or(PreviewError::ZeroView)?;
    let bbox = Aabb::around(mesh.iter().flatten().copied()).ok_or(PreviewError::NoTriangles)?;
    let points = if opts.points.is_empty() {
        vec![0.5 * (bbox.min + bbox.max)]
    } else {
        opts.points.clone()
    };
    let scene = Scene {
        camera,
        bbox,
        points,
        mesh,
    };
    let mut groups: Vec<(f64, Group)> = Vec::new();
    let mut overlays: Vec<Group> = Vec::new();
    for (mi, spec) in motions.iter().enumerate() {
        let m = &spec.motion;
        let (a, b) = m.domain();
        let n = opts.instants.max(1);
        for k in 0..n {
            let t = if n == 1 {
                a
            } else {
                a + (b - a) * k as f64 / (n - 1) as f64
            };
            groups.push(instant(&scene, m, mi, k, t));
        }
        if opts.controls {
            overlays.push(controls(&scene, m, mi));
        }
        if opts.structure {
            overlays.push(structure(&scene, m, mi));
        }
        if opts.trajectories {
            overlays.extend(trajectories(&scene, m, mi));
        }
    }
    // Far instants first, then the overlays on top.
    groups.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut all: Vec<Group> = groups.into_iter().map(|g| g.1).collect();
    all.extend(overlays);
    Ok(frame(all, opts.size, camera))
}

/// The mesh at time `t`, shaded, back faces left out, far triangles first; with its mean
/// depth (to sort instants).
fn instant(scene: &Scene, m: &AnyMotion, mi: usize, k: usize, t: f64) -> (f64, Group) {
    let (base, ink) = PALETTE[mi.min(1)];
    let camera = scene.camera;
    let light = (camera.dir + 0.5 * camera.up + 0.3 * camera.right).normalize();
    let pose = m.pose(t);
    let mut tris: Vec<(f64, Item)> = Vec::new();
    let mut top = f64::NEG_INFINITY;
    let mut mid = [0.0, 0.0];
    let mut depth_sum = 0.0;
    for tri in scene.mesh {
        let w = tri.map(|p| pose.transform_point(p));
        let pr = w.map(|p| camera.project(p));
        let (p0, p1, p2) = (pr[0].0, pr[1].0, pr[2].0);
        let area = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]);
        if area <= 0.0 {
            continue; // back face (glTF's front faces are counter-clockwise)
        }
        let normal = (w[1] - w[0]).cross(w[2] - w[0]).normalize_or_zero();
        let shade = 0.35 + 0.65 * normal.dot(light).abs();
        let fill = Rgb(
            scale(base.0, shade),
            scale(base.1, shade),
            scale(base.2, shade),
        );
        let depth = (pr[0].1 + pr[1].1 + pr[2].1) / 3.0;
        depth_sum += depth;
        for p in [p0, p1, p2] {
            if p[1] > top {
                top = p[1];
                mid = p;
            }
        }
        tris.push((
            depth,
            Item::Polygon {
                points: vec![p0, p1, p2],
                fill,
            },
        ));
    }
    tris.sort_by(|x, y| x.0.total_cmp(&y.0));
    let count = tris.len().max(1) as f64;
    let mut items: Vec<Item> = tris.into_iter().map(|x| x.1).collect();
    // Times are labelled on the main motion only (the comparison shares them).
    if mi == 0 {
        items.push(Item::Text {
            at: [mid[0], mid[1] + 0.04 * scene.bbox.diagonal()],
            text: format!("t = {t:.2} s"),
            color: ink,
            size: 14.0,
            anchor: Anchor::Middle,
        });
    }
    let group = Group {
        id: format!("instant-{mi}-{k}"),
        items,
    };
    (depth_sum / count, group)
}

/// The control or key poses as small frames labelled `C_i`.
fn controls(scene: &Scene, m: &AnyMotion, mi: usize) -> Group {
    let ink = PALETTE[mi.min(1)].1;
    let axis = 0.2 * scene.bbox.diagonal();
    let mut items = Vec::new();
    for (i, p) in labelled_poses(m).iter().enumerate() {
        let o = scene.camera.project(p.translation).0;
        for (e, c) in [
            (DVec3::X, Rgb(200, 40, 40)),
            (DVec3::Y, Rgb(40, 160, 40)),
            (DVec3::Z, Rgb(40, 80, 220)),
        ] {
            let tip = scene
                .camera
                .project(p.translation + p.rotation * (e * axis))
                .0;
            items.push(Item::Line {
                points: vec![o, tip],
                stroke: c,
                width: 2.0,
            });
        }
        items.push(Item::Text {
            at: [o[0], o[1] - 0.05 * scene.bbox.diagonal()],
            text: format!("C_{i}"),
            color: ink,
            size: 14.0,
            anchor: Anchor::Middle,
        });
    }
    Group {
        id: format!("controls-{mi}"),
        items,
    }
}

/// The affine control structure of the first point: the points `H_k P`, joined by lines.
fn structure(scene: &Scene, m: &AnyMotion, mi: usize) -> Group {
    let ink = PALETTE[mi.min(1)].1;
    let p = scene.points[0].extend(1.0);
    let mut items = Vec::new();
    for piece in m.curve().pieces() {
        let pts: Vec<[f64; 2]> = control_matrices(&piece.controls)
            .into_iter()
            .map(|h| h * p)
            .filter(|h| h.w.abs() > 1e-12)
            .map(|h| scene.camera.project(h.truncate() / h.w).0)
            .collect();
        for &q in &pts {
            items.push(Item::Dot {
                at: q,
                radius: 3.0,
                fill: ink,
            });
        }
        items.push(Item::Line {
            points: pts,
            stroke: ink,
            width: 1.0,
        });
    }
    Group {
        id: format!("structure-{mi}"),
        items,
    }
}

/// The exact trajectory of every point, 200 steps per piece.
fn trajectories(scene: &Scene, m: &AnyMotion, mi: usize) -> Vec<Group> {
    let ink = PALETTE[mi.min(1)].1;
    let mut out = Vec::new();
    for (j, &p) in scene.points.iter().enumerate() {
        let mut pts = Vec::new();
        for piece in point_trajectory(m.curve(), p) {
            for s in 0..=200 {
                let t = piece.start + (piece.end - piece.start) * f64::from(s) / 200.0;
                pts.push(scene.camera.project(piece.eval(t)).0);
            }
        }
        out.push(Group {
            id: format!("trajectory-{mi}-{j}"),
            items: vec![Item::Line {
                points: pts,
                stroke: ink,
                width: 1.5,
            }],
        });
    }
    out
}

fn scale(c: u8, s: f64) -> u8 {
    // Clamped to 0..=255 first: the cast cannot truncate.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let v = (f64::from(c) * s).round().clamp(0.0, 255.0) as u8;
    v
}

/// Maps projected coordinates onto the picture with a margin, keeping the aspect ratio.
fn frame(mut groups: Vec<Group>, (w, h): (u32, u32), camera: Camera) -> Preview {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut visit = |p: &[f64; 2]| {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    };
    for g in &groups {
        for it in &g.items {
            match it {
                Item::Polygon { points, .. } | Item::Line { points, .. } => {
                    points.iter().for_each(&mut visit)
                }
                Item::Dot { at, .. } | Item::Text { at, .. } => visit(at),
            }
        }
    }
    let margin = 0.06 * f64::from(w.min(h));
    let sx = (f64::from(w) - 2.0 * margin) / (hi[0] - lo[0]).max(1e-12);
    let sy = (f64::from(h) - 2.0 * margin) / (hi[1] - lo[1]).max(1e-12);
    let s = sx.min(sy);
    let dx = 0.5 * f64::from(w) - s * 0.5 * (lo[0] + hi[0]);
    let dy = 0.5 * f64::from(h) + s * 0.5 * (lo[1] + hi[1]);
    let map = |p: &mut [f64; 2]| *p = [s * p[0] + dx, dy - s * p[1]];
    for g in &mut groups {
        for it in &mut g.items {
            match it {
                Item::Polygon { points, .. } | Item::Line { points, .. } => {
                    points.iter_mut().for_each(map)
                }
                Item::Dot { at, .. } | Item::Text { at, .. } => map(at),
            }
        }
    }
    // Labels that would overprint an earlier one are left out.
    let mut kept: Vec<([f64; 2], f64)> = Vec::new();
    for g in &mut groups {
        g.items.retain(|it| match it {
            Item::Text { at, text, size, .. } => {
                let half = 0.36 * size * text.chars().count() as f64;
                let clash = kept.iter().any(|(p, hw)| {
                    (p[0] - at[0]).abs() < half + hw && (p[1] - at[1]).abs() < *size
                });
                if !clash {
                    kept.push((*at, half));
                }
                !clash
            }
            _ => true,
        });
    }
    Preview {
        picture: Picture {
            width: w,
            height: h,
            background: BACKGROUND,
            groups,
        },
        framing: (s, dx, dy),
        camera,
    }
}

/// The background of every picture.
pub(crate) const BACKGROUND: Rgb = Rgb(250, 248, 243);

impl Preview {
    /// Where a scene point lands in the picture.
    #[cfg(test)]
    pub fn to_pixels(&self, p: DVec3) -> [f64; 2] {
        let (s, dx, dy) = self.framing;
        let q = self.camera.project(p).0;
        [s * q[0] + dx, dy - s * q[1]]
    }
}

#[cfg(test)]
mod tests;
