//! Pictures: the SVG parses and has one group per instant, the PNG puts the mesh where its
//! projection is, an interpolating motion's trajectory passes through its key poses, and the
//! plotted speeds equal finite differences.
#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]

use std::path::PathBuf;

use glam::DVec3;

use super::plot::speeds;
use super::{preview, to_png, to_svg, triangles, Item, PreviewOptions};
use crate::motion::Motion;
use crate::spec::{AnyMotion, SpecFile};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

fn teapot() -> Vec<[DVec3; 3]> {
    let mesh = crate::io::load(&fixture("teapot.obj")).unwrap();
    triangles(&mesh.view, &mesh.document.bin).unwrap()
}

/// Whether an element of the parsed SVG has the id `id`.
fn has_id(doc: &roxmltree::Document, id: &str) -> bool {
    doc.descendants().any(|n| n.attribute("id") == Some(id))
}

#[test]
fn svg_parses_with_one_group_per_instant() {
    let spec = SpecFile::load(&fixture("paper/fig5.json")).unwrap();
    let other = SpecFile::load(&fixture("paper/fig2a.json")).unwrap();
    let opts = PreviewOptions {
        instants: 7,
        ..Default::default()
    };
    let pic = preview(&[&spec.motions[0], &other.motions[0]], &teapot(), &opts).unwrap();
    let svg = to_svg(&pic.picture);
    let tree = roxmltree::Document::parse(&svg).unwrap();
    for m in 0..2 {
        for k in 0..7 {
            let id = format!("instant-{m}-{k}");
            assert!(has_id(&tree, &id), "{id} missing");
        }
        for id in [
            format!("controls-{m}"),
            format!("structure-{m}"),
            format!("trajectory-{m}-0"),
        ] {
            assert!(has_id(&tree, &id), "{id} missing");
        }
    }
    assert!(!has_id(&tree, "instant-0-7"));
    let svg = tree.root_element();
    let size = |a: &str| svg.attribute(a).and_then(|v| v.parse::<f64>().ok());
    assert_eq!(svg.tag_name().name(), "svg");
    assert_eq!((size("width"), size("height")), (Some(1000.0), Some(750.0)));
}

#[test]
fn png_pixels_fall_where_the_projected_mesh_is() {
    let spec = SpecFile::load(&fixture("paper/fig1a.json")).unwrap();
    let mesh = teapot();
    let opts = PreviewOptions {
        instants: 1,
        controls: false,
        structure: false,
        trajectories: false,
        size: (400, 300),
        ..Default::default()
    };
    let pic = preview(&[&spec.motions[0]], &mesh, &opts).unwrap();
    let png = to_png(&pic.picture).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(png));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (400, 300));
    let px = |x: f64, y: f64| {
        let i = ((y as usize) * 400 + x as usize) * 4;
        [buf[i], buf[i + 1], buf[i + 2]]
    };
    let bg = [250, 248, 243];
    // The mesh at t = 0 (the identity pose of fig1a), projected by the picture's own framing:
    // every vertex lands inside, and the covered pixels span the projected vertices' box.
    let pose = spec.motions[0].motion.pose(0.0);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in mesh.iter().flatten() {
        let p = pic.to_pixels(pose.transform_point(*v));
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    assert!(lo[0] >= 0.0 && lo[1] >= 0.0 && hi[0] <= 400.0 && hi[1] <= 300.0);
    let (mut plo, mut phi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut covered = 0;
    for y in 0..300 {
        for x in 0..400 {
            // Mesh pixels are tan (red over blue); the time label is blue ink.
            let c = px(f64::from(x), f64::from(y));
            if c != bg && i32::from(c[0]) > i32::from(c[2]) + 20 {
                covered += 1;
                plo = [plo[0].min(f64::from(x)), plo[1].min(f64::from(y))];
                phi = [phi[0].max(f64::from(x)), phi[1].max(f64::from(y))];
            }
        }
    }
    for k in 0..2 {
        assert!(
            (plo[k] - lo[k]).abs() < 3.0 && (phi[k] - hi[k]).abs() < 3.0,
            "pixels {plo:?}-{phi:?}, mesh {lo:?}-{hi:?}"
        );
    }
    assert!(covered > 10_000, "{covered} pixels");
    // Inside every large projected front face, the pixel is drawn.
    let group = &pic.picture.groups[0];
    for it in &group.items {
        if let Item::Polygon { points, .. } = it {
            let [a, b, c] = [points[0], points[1], points[2]];
            let area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs();
            if area > 30.0 {
                let (x, y) = ((a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0);
                assert_ne!(px(x, y), bg, "face centroid {x},{y} not drawn");
            }
        }
    }
}

#[test]
fn an_interpolating_trajectory_passes_through_the_projected_key_poses() {
    let spec = SpecFile::load(&fixture("paper/fig6.json")).unwrap();
    let point = DVec3::new(0.3, 1.0, -0.2);
    let opts = PreviewOptions {
        points: vec![point],
        view: DVec3::new(0.2, 1.0, 0.5),
        ..Default::default()
    };
    let pic = preview(&[&spec.motions[0]], &teapot(), &opts).unwrap();
    let traj = pic
        .picture
        .groups
        .iter()
        .find(|g| g.id == "trajectory-0-0")
        .unwrap();
    let Item::Line { points, .. } = &traj.items[0] else {
        panic!()
    };
    let AnyMotion::Interpolate(m) = &spec.motions[0].motion else {
        panic!()
    };
    for key in m.keys() {
        let target = pic.to_pixels(key.pose.transform_point(point));
        // Distance to the polyline's segments (dense samples of the exact rational curve).
        let nearest = points
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let len2 = (dx * dx + dy * dy).max(1e-18);
                let u =
                    (((target[0] - a[0]) * dx + (target[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
                ((a[0] + u * dx - target[0]).powi(2) + (a[1] + u * dy - target[1]).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 0.5,
            "key at {} s: the curve passes {nearest} px away",
            key.time
        );
    }
}

#[test]
fn speeds_equal_finite_differences_and_the_plot_parses() {
    let a = SpecFile::load(&fixture("paper/fig3a.json")).unwrap();
    let b = SpecFile::load(&fixture("paper/fig3b.json")).unwrap();
    let p = DVec3::new(0.5, 1.0, 0.0);
    let m = &a.motions[0].motion;
    let samples = speeds(m, p, 50);
    let h = 1e-6;
    for s in &samples[1..50] {
        let t = s.time;
        let fd = (m.pose(t + h).transform_point(p) - m.pose(t - h).transform_point(p)).length()
            / (2.0 * h);
        assert!(
            (s.linear - fd).abs() < 1e-5 * (1.0 + fd),
            "t {t}: {} vs {fd}",
            s.linear
        );
        let (q0, q1) = (m.pose(t - h).rotation, m.pose(t + h).rotation);
        let angle = 2.0 * q0.dot(q1).abs().min(1.0).acos() / (2.0 * h);
        assert!(
            (s.angular - angle).abs() < 1e-3 * (1.0 + angle),
            "t {t}: {} vs {angle}",
            s.angular
        );
    }
    // Same path, other speed (Fig. 3): the reparameterized motion is faster at the start.
    let sb = speeds(&b.motions[0].motion, p, 50);
    assert!(sb[1].linear > samples[1].linear);
    let svg = to_svg(&super::plot::plot(&[
        ("a".into(), samples),
        ("b".into(), sb),
    ]));
    let tree = roxmltree::Document::parse(&svg).unwrap();
    for id in ["linear-0", "angular-0", "linear-1", "angular-1"] {
        assert!(has_id(&tree, id), "{id}");
    }
}
