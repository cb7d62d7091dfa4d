//! Helpers shared by the integration tests: random motions for property tests, and pose
//! comparisons that do not depend on the quaternion sign.
#![allow(dead_code)]

use glam::{DQuat, DVec3};
use proptest::prelude::*;
use ratmotion::{BSplineMotion, BezierMotion, Dual, InterpolatingMotion, Key, Pose};

/// Corners of a box of half-size 2 around (1, -0.5, 0.25): points at which poses are compared.
pub fn probe_points() -> Vec<DVec3> {
    let mut v = Vec::new();
    for &x in &[-1.0, 3.0] {
        for &y in &[-2.5, 1.5] {
            for &z in &[-1.75, 2.25] {
                v.push(DVec3::new(x, y, z));
            }
        }
    }
    v
}

/// The largest distance between the images of the probe points under two poses.
pub fn pose_distance(a: &Pose, b: &Pose) -> f64 {
    probe_points()
        .into_iter()
        .map(|p| a.transform_point(p).distance(b.transform_point(p)))
        .fold(0.0, f64::max)
}

/// A random unit quaternion from an axis and an angle (up to a full turn).
pub fn rotation() -> impl Strategy<Value = DQuat> {
    (
        -1.0..1.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        -std::f64::consts::PI..std::f64::consts::PI,
    )
        .prop_filter("axis away from zero", |(x, y, z, _)| {
            x * x + y * y + z * z > 0.01
        })
        .prop_map(|(x, y, z, a)| DQuat::from_axis_angle(DVec3::new(x, y, z).normalize(), a))
}

/// A random pose with translations in [-10, 10]^3.
pub fn pose() -> impl Strategy<Value = Pose> {
    (rotation(), -10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64)
        .prop_map(|(r, x, y, z)| Pose::new(r, DVec3::new(x, y, z)))
}

/// A random dual weight: positive real part in [0.3, 3], dual part in [-3, 3].
pub fn weight() -> impl Strategy<Value = Dual> {
    (0.3..3.0f64, -3.0..3.0f64).prop_map(|(w, w0)| Dual::new(w, w0))
}

/// Poses with consecutive rotations on the short way round (as the spec's default rule).
pub fn short_way(mut poses: Vec<Pose>) -> Vec<Pose> {
    for i in 1..poses.len() {
        if poses[i].rotation.dot(poses[i - 1].rotation) < 0.0 {
            poses[i].rotation = -poses[i].rotation;
        }
    }
    poses
}

/// A random clamped knot vector on [a, b] for `controls` controls of degree `p`, with interior
/// knots drawn from a small grid so that repeats (up to multiplicity `p`) occur.
pub fn knots(p: usize, controls: usize, a: f64, b: f64, picks: &[u32]) -> Vec<f64> {
    let interior = controls - p - 1;
    let mut inner: Vec<f64> = (0..interior)
        .map(|i| a + (b - a) * f64::from(1 + picks[i % picks.len()] % 7) / 8.0)
        .collect();
    inner.sort_by(f64::total_cmp);
    // Cap multiplicity at p.
    let mut capped: Vec<f64> = Vec::new();
    for k in inner {
        let mult = capped.iter().filter(|&&c| c == k).count();
        if mult < p {
            capped.push(k);
        }
    }
    // Refill to the needed count with distinct midpoints.
    let mut extra = 0;
    while capped.len() < interior {
        extra += 1;
        let k = a + (b - a) * (extra as f64 * 0.123_456_7).fract().clamp(0.01, 0.99);
        if capped.iter().filter(|&&c| c == k).count() < p {
            capped.push(k);
        }
        capped.sort_by(f64::total_cmp);
    }
    let mut v = vec![a; p + 1];
    v.extend(capped);
    v.extend(std::iter::repeat_n(b, p + 1));
    v
}

/// A random Bézier motion of degree 1 to 6 with dual weights.
pub fn bezier() -> impl Strategy<Value = BezierMotion> {
    (1usize..=6)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(pose(), n + 1),
                prop::collection::vec(weight(), n + 1),
                0.5..5.0f64,
            )
        })
        .prop_filter_map("non-degenerate", |(poses, weights, d)| {
            BezierMotion::try_new(short_way(poses), weights, d).ok()
        })
}

/// A B-spline motion together with the knot vector and duration it was built from.
pub fn bspline() -> impl Strategy<Value = (BSplineMotion, Vec<f64>, f64)> {
    (1usize..=4, 0usize..=5)
        .prop_flat_map(|(p, extra)| {
            let m = p + 1 + extra;
            (
                Just(p),
                prop::collection::vec(pose(), m),
                prop::collection::vec(weight(), m),
                prop::collection::vec(any::<u32>(), 1..6),
                -2.0..2.0f64,
                0.5..4.0f64,
                0.5..5.0f64,
            )
        })
        .prop_filter_map(
            "non-degenerate",
            |(p, poses, weights, picks, a, len, duration)| {
                let k = knots(p, poses.len(), a, a + len, &picks);
                let poses = short_way(poses);
                BSplineMotion::try_new(&poses, &weights, p, &k, duration)
                    .ok()
                    .map(|m| (m, k, duration))
            },
        )
}

pub fn interpolating() -> impl Strategy<Value = InterpolatingMotion> {
    (2usize..=8, 1usize..=4)
        .prop_flat_map(|(m, p)| {
            (
                prop::collection::vec(pose(), m),
                prop::collection::vec(weight(), m),
                prop::collection::vec(0.2..2.0f64, m),
                -3.0..3.0f64,
                Just(p),
            )
        })
        .prop_filter_map("non-degenerate", |(poses, weights, gaps, t0, p)| {
            let mut t = t0;
            let keys = short_way(poses)
                .into_iter()
                .zip(weights)
                .zip(gaps)
                .map(|((pose, weight), gap)| {
                    let key = Key {
                        time: t,
                        pose,
                        weight,
                    };
                    t += gap;
                    key
                })
                .collect();
            InterpolatingMotion::try_new(keys, p).ok()
        })
}

/// A GLB file of `json` and the buffer `bin` (both padded as the container requires).
pub fn glb(json: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut text = serde_json::to_vec(json).unwrap();
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let mut bin = bin.to_vec();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let chunk = |n: usize| u32::try_from(n).unwrap().to_le_bytes();
    let mut out = Vec::with_capacity(28 + text.len() + bin.len());
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&chunk(28 + text.len() + bin.len()));
    out.extend_from_slice(&chunk(text.len()));
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&chunk(bin.len()));
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A GLB file's JSON chunk and its binary chunk.
pub fn glb_parts(path: &std::path::Path) -> (serde_json::Value, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    let bin = bytes.get(20 + len + 8..).unwrap_or(&[]).to_vec();
    (json, bin)
}

/// The binary under test.
pub fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_ratmotion"))
}

/// A file of `fixtures/`.
pub fn fixture(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

/// A fresh, empty temporary folder for one test: `ratmotion-{suite}-{pid}-{name}`.
pub fn temp_dir(suite: &str, name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ratmotion-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A glTF file's JSON and its buffer 0: a GLB's chunks, or a `.gltf` with its buffer in a file
/// beside it or in a data URI.
pub fn gltf_parts(path: &std::path::Path) -> (serde_json::Value, Vec<u8>) {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
    {
        return glb_parts(path);
    }
    use base64::Engine;
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let bin = match json["buffers"][0]["uri"].as_str() {
        None => Vec::new(),
        Some(u) if u.starts_with("data:") => base64::engine::general_purpose::STANDARD
            .decode(u.split_once(',').unwrap().1)
            .unwrap(),
        Some(u) => std::fs::read(path.parent().unwrap().join(u)).unwrap(),
    };
    (json, bin)
}

/// A JSON number as an index or a size.
pub fn index(v: &serde_json::Value) -> usize {
    usize::try_from(v.as_u64().unwrap()).unwrap()
}

/// The bytes of the elements of accessor `i` (tightly packed, as animation data is).
pub fn accessor_bytes(json: &serde_json::Value, bin: &[u8], i: usize) -> Vec<u8> {
    let a = &json["accessors"][i];
    let v = &json["bufferViews"][index(&a["bufferView"])];
    let width = match a["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        _ => 4,
    };
    let size = match a["componentType"].as_u64().unwrap() {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    };
    let offset = |x: &serde_json::Value| x.as_u64().map_or(0, |_| index(x));
    let start = offset(&v["byteOffset"]) + offset(&a["byteOffset"]);
    bin[start..start + index(&a["count"]) * width * size].to_vec()
}

/// The bytes of image `i`: its buffer view's, or the file its URI names beside `path`.
pub fn image_bytes(
    path: &std::path::Path,
    json: &serde_json::Value,
    bin: &[u8],
    i: usize,
) -> Vec<u8> {
    let image = &json["images"][i];
    match image["uri"].as_str() {
        Some(u) => std::fs::read(path.parent().unwrap().join(u)).unwrap(),
        None => {
            let v = &json["bufferViews"][index(&image["bufferView"])];
            let start = v["byteOffset"]
                .as_u64()
                .map_or(0, |_| index(&v["byteOffset"]));
            bin[start..start + index(&v["byteLength"])].to_vec()
        }
    }
}
