//! `reduce` and `verify --against` as processes (issue #13): round trips on dense and cubic
//! bakes, a parent and a child both animated, a turn of more than 180 degrees between two
//! input keys, STEP channels kept, bad input. Each re-keyed file is checked by `verify
//! --against` and by a playback written here (the gltf crate reads the keys, glam's slerp and
//! the Hermite basis play them) at dense times, at the corners of the mesh boxes.
#![allow(clippy::cast_possible_truncation)]

use crate::common;
use common::{bin, fixture};

use std::path::{Path, PathBuf};
use std::process::Output;

use glam::{DMat4, DQuat, DVec3};
use serde_json::{json, Value};

fn dir(name: &str) -> PathBuf {
    common::temp_dir("reduce", name)
}

fn ok(o: &Output) -> Value {
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn bake(input: &Path, spec: &Path, out: &Path, extra: &[&str]) {
    let o = bin()
        .arg("bake")
        .arg(input)
        .arg("--motion")
        .arg(spec)
        .arg("-o")
        .arg(out)
        .arg("--json")
        .args(extra)
        .output()
        .unwrap();
    ok(&o);
}

fn reduce(input: &Path, out: &Path, extra: &[&str]) -> Value {
    let o = bin()
        .arg("reduce")
        .arg(input)
        .arg("-o")
        .arg(out)
        .arg("--json")
        .args(extra)
        .output()
        .unwrap();
    let r = ok(&o);
    assert_eq!(r["input_bytes"].as_u64(), Some(on_disk(input)), "{r}");
    larger_says_why(&r);
    r
}

/// The bytes of a glTF or GLB file with the files its buffers and images refer to.
/// `reduce INPUT -o OUT` run as it is, its text summary (the run must succeed).
fn summary_text(input: &Path, out: &Path) -> String {
    let o = bin()
        .arg("reduce")
        .arg(input)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn on_disk(path: &Path) -> u64 {
    let bytes = std::fs::read(path).unwrap();
    let json: Value = if bytes.starts_with(b"glTF") {
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&bytes[20..20 + len]).unwrap()
    } else {
        serde_json::from_slice(&bytes).unwrap()
    };
    let dir = path.parent().unwrap();
    let referred: u64 = ["buffers", "images"]
        .iter()
        .filter_map(|k| json[*k].as_array())
        .flatten()
        .filter_map(|x| x["uri"].as_str())
        .filter(|u| !u.starts_with("data:"))
        .map(|u| std::fs::metadata(dir.join(u)).unwrap().len())
        .sum();
    bytes.len() as u64 + referred
}

/// An output larger than its input says so, and why, in a note: the files as written, each
/// measured here, against the input's bytes (measured here too, by `reduce`).
fn larger_says_why(r: &Value) {
    let written: u64 = r["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            let (path, size) = (f[0].as_str().unwrap(), f[1].as_u64().unwrap());
            assert_eq!(std::fs::metadata(path).unwrap().len(), size, "{r}");
            size
        })
        .sum();
    let input = r["input_bytes"].as_u64().unwrap();
    let said = r["notes"]
        .as_array()
        .unwrap()
        .iter()
        .any(|n| n.as_str().unwrap().contains("bytes larger than the input"));
    assert_eq!(
        written > input,
        said,
        "{written} bytes against {input}: {r}"
    );
}

/// `verify OUT --against IN --json --tolerance T`, as it exits.
fn against_at(out: &Path, input: &Path, tolerance: &str) -> Output {
    against_with(out, input, &["--tolerance", tolerance])
}

/// `verify OUT --against IN --json` with `extra`, as it exits.
fn against_with(out: &Path, input: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("verify")
        .arg(out)
        .arg("--against")
        .arg(input)
        .arg("--json")
        .args(extra)
        .output()
        .unwrap()
}

fn against(out: &Path, input: &Path) -> Value {
    ok(&against_with(out, input, &[]))
}

/// One channel as stored.
struct Chan {
    node: usize,
    path: String,
    interp: String,
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
}

struct Scene {
    locals: Vec<(DVec3, DQuat, DVec3)>,
    parents: Vec<Option<usize>>,
    boxes: Vec<Option<[DVec3; 2]>>,
    channels: Vec<Chan>,
}

fn read(path: &Path) -> Scene {
    read_only(path, None)
}

/// The scene, with the channels of every animation or only of the one named.
fn read_only(path: &Path, animation: Option<&str>) -> Scene {
    let doc = gltf::Gltf::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let blob = doc.blob.clone().unwrap();
    let get = |b: gltf::Buffer| (b.index() == 0).then_some(blob.as_slice());
    let n = doc.nodes().count();
    let mut parents = vec![None; n];
    let mut locals = Vec::new();
    let mut boxes = Vec::new();
    for node in doc.nodes() {
        for c in node.children() {
            parents[c.index()] = Some(node.index());
        }
        let (t, r, s) = node.transform().decomposed();
        locals.push((
            DVec3::from(t.map(f64::from)),
            DQuat::from_array(r.map(f64::from)),
            DVec3::from(s.map(f64::from)),
        ));
        boxes.push(node.mesh().map(|m| {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for p in m.primitives() {
                let b = p.bounding_box();
                lo = lo.min(DVec3::from(b.min.map(f64::from)));
                hi = hi.max(DVec3::from(b.max.map(f64::from)));
            }
            [lo, hi]
        }));
    }
    let mut channels = Vec::new();
    // An animation asked for by name is there: a still scene is no stand-in for it.
    if let Some(a) = animation {
        assert!(
            doc.animations().any(|x| x.name() == Some(a)),
            "{}: no animation `{a}`",
            path.display()
        );
    }
    for anim in doc.animations() {
        if animation.is_some_and(|a| anim.name() != Some(a)) {
            continue;
        }
        for ch in anim.channels() {
            let r = ch.reader(get);
            let times: Vec<f64> = r.read_inputs().unwrap().map(f64::from).collect();
            use gltf::animation::util::ReadOutputs;
            let values: Vec<Vec<f64>> = match r.read_outputs().unwrap() {
                ReadOutputs::Translations(v) | ReadOutputs::Scales(v) => {
                    v.map(|x| x.map(f64::from).to_vec()).collect()
                }
                ReadOutputs::Rotations(v) => {
                    v.into_f32().map(|x| x.map(f64::from).to_vec()).collect()
                }
                ReadOutputs::MorphTargetWeights(_) => continue,
            };
            channels.push(Chan {
                node: ch.target().node().index(),
                path: format!("{:?}", ch.target().property()),
                interp: format!("{:?}", ch.sampler().interpolation()),
                times,
                values,
            });
        }
    }
    Scene {
        locals,
        parents,
        boxes,
        channels,
    }
}

/// A channel's value at `t` by the glTF specification.
fn play(c: &Chan, t: f64) -> Vec<f64> {
    let n = c.times.len();
    let cubic = c.interp == "CubicSpline";
    let value = |k: usize| {
        if cubic {
            c.values[3 * k + 1].clone()
        } else {
            c.values[k].clone()
        }
    };
    if t <= c.times[0] {
        return value(0);
    }
    if t >= c.times[n - 1] {
        return value(n - 1);
    }
    let k = c.times.partition_point(|&x| x <= t) - 1;
    let td = c.times[k + 1] - c.times[k];
    let u = (t - c.times[k]) / td;
    match c.interp.as_str() {
        "Step" => value(k),
        "Linear" if c.path == "Rotation" => {
            let q = |v: Vec<f64>| DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize();
            q(value(k)).slerp(q(value(k + 1)), u).to_array().to_vec()
        }
        "Linear" => {
            let (a, b) = (value(k), value(k + 1));
            a.iter().zip(&b).map(|(x, y)| x + (y - x) * u).collect()
        }
        _ => {
            let (u2, u3) = (u * u, u * u * u);
            let h = [
                2.0 * u3 - 3.0 * u2 + 1.0,
                u3 - 2.0 * u2 + u,
                -2.0 * u3 + 3.0 * u2,
                u3 - u2,
            ];
            let (v0, b0) = (&c.values[3 * k + 1], &c.values[3 * k + 2]);
            let (a1, v1) = (&c.values[3 * k + 3], &c.values[3 * k + 4]);
            let mut out: Vec<f64> = (0..v0.len())
                .map(|i| h[0] * v0[i] + h[1] * td * b0[i] + h[2] * v1[i] + h[3] * td * a1[i])
                .collect();
            if c.path == "Rotation" {
                let l = out.iter().map(|x| x * x).sum::<f64>().sqrt();
                out.iter_mut().for_each(|x| *x /= l);
            }
            out
        }
    }
}

/// World positions of every mesh box corner at `t`.
fn corners_at(s: &Scene, t: f64) -> Vec<DVec3> {
    let mut locals = s.locals.clone();
    for c in &s.channels {
        let v = play(c, t);
        let l = &mut locals[c.node];
        match c.path.as_str() {
            "Translation" => l.0 = DVec3::new(v[0], v[1], v[2]),
            "Rotation" => l.1 = DQuat::from_xyzw(v[0], v[1], v[2], v[3]),
            "Scale" => l.2 = DVec3::new(v[0], v[1], v[2]),
            _ => {}
        }
    }
    let mut out = Vec::new();
    for (i, b) in s.boxes.iter().enumerate() {
        let Some([lo, hi]) = b else { continue };
        let mut m = DMat4::IDENTITY;
        let mut j = Some(i);
        while let Some(q) = j {
            let (t, r, sc) = locals[q];
            m = DMat4::from_scale_rotation_translation(sc, r, t) * m;
            j = s.parents[q];
        }
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            out.push(m.transform_point3(c));
        }
    }
    out
}

/// The largest distance between the two files' mesh corners over dense times of `[0, end]`.
fn played_distance(a: &Path, b: &Path, end: f64) -> f64 {
    scenes_apart(&read(a), &read(b), end, 20_000)
}

/// The largest distance between two scenes' mesh corners at `steps + 1` even times of
/// `[0, end]`.
fn scenes_apart(x: &Scene, y: &Scene, end: f64, steps: u32) -> f64 {
    let mut worst = 0.0f64;
    for j in 0..=steps {
        let t = end * f64::from(j) / f64::from(steps);
        for (p, q) in corners_at(x, t).iter().zip(corners_at(y, t)) {
            worst = worst.max(p.distance(q));
        }
    }
    worst
}

/// Times at 30 fps for `keys` keys, and a rotation about z swinging 1.5 rad at 1.7 Hz keyed
/// at them (each key far off its neighbours' chord: none can go).
fn swing(keys: u16) -> (Vec<f32>, Vec<f32>) {
    let times: Vec<f32> = (0..keys).map(|i| f32::from(i) / 30.0).collect();
    let omega = 2.0 * std::f64::consts::PI * 1.7;
    let rot = times
        .iter()
        .flat_map(|&t| quat_z((1.5 * (omega * f64::from(t)).sin()).to_degrees()))
        .collect();
    (times, rot)
}

fn check_round_trip(input: &Path, out: &Path, extra: &[&str], end: f64) -> Value {
    let r = reduce(input, out, extra);
    let tol = r["tolerance"].as_f64().unwrap();
    assert_eq!(r["within_tolerance"], true, "{r}");
    let v = against(out, input);
    assert_eq!(v["outcome"], "within", "{v}");
    let e = played_distance(input, out, end);
    assert!(e <= tol * (1.0 + 1e-6), "played {e} beyond {tol}: {r}");
    for a in r["animations"].as_array().unwrap() {
        assert!(a["certified_error"].as_f64().unwrap() <= tol, "{a}");
        assert!(a["certified_error"].as_f64().unwrap() + 1e-12 >= e * (1.0 - 1e-6) || e == 0.0);
    }
    r
}

#[test]
fn dense_and_cubic_bakes_are_re_keyed_within_the_tolerance() {
    let d = dir("dense");
    let teapot = fixture("teapot.obj");
    let spec = fixture("paper/fig5.json");
    let dense = d.join("dense.glb");
    bake(&teapot, &spec, &dense, &["--dense", "--fps", "240"]);
    for interp in ["linear", "cubic"] {
        let out = d.join(format!("reduced_{interp}.glb"));
        let r = check_round_trip(&dense, &out, &["--interpolation", interp], 3.0);
        let a = &r["animations"][0];
        assert_eq!(a["keys_before"], 2 * 721);
        let after = a["keys_after"].as_u64().unwrap();
        assert!(after < 2 * 721 / 4, "{a}");
        assert!(a["bytes_after"].as_u64() < a["bytes_before"].as_u64());
        // The old keys are gone from the file, not only from the animation.
        assert!(std::fs::metadata(&out).unwrap().len() < std::fs::metadata(&dense).unwrap().len());
    }
    // CUBICSPLINE input (the bake's own cubic keys), re-keyed as LINEAR.
    let cubic = d.join("cubic.glb");
    bake(&teapot, &spec, &cubic, &["--interpolation", "cubic"]);
    check_round_trip(&cubic, &d.join("from_cubic.glb"), &[], 3.0);
}

#[test]
fn a_parent_and_a_child_both_animated() {
    let d = dir("nested");
    let input = d.join("nested.glb");
    bake(
        &fixture("hierarchy.glb"),
        &fixture("hierarchy_targets.json"),
        &input,
        &["--dense", "--fps", "120"],
    );
    let r = check_round_trip(
        &input,
        &d.join("out.glb"),
        &["--animation", "hierarchy_targets"],
        2.0,
    );
    let a = &r["animations"][0];
    assert_eq!(a["nodes"].as_array().unwrap().len(), 3, "{a}");
}

/// A document with one box mesh on node `spin` (child of `base`), and the given animation.
fn hand_made(path: &Path, channels: Value, samplers: Value, data: &[(Vec<f32>, &str, bool)]) {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let pos: Vec<f32> = vec![-1.0, -0.5, -0.25, 2.0, 0.5, 0.25, 2.0, -0.5, 0.25];
    let mut push = |v: &[f32], kind: &str, minmax: bool, accessors: &mut Vec<Value>| {
        let off = bin.len();
        for x in v {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        views.push(json!({"buffer": 0, "byteOffset": off, "byteLength": v.len() * 4}));
        let width = match kind {
            "SCALAR" => 1,
            "VEC3" => 3,
            _ => 4,
        };
        let mut a = json!({"bufferView": views.len() - 1, "componentType": 5126,
            "count": v.len() / width, "type": kind});
        if minmax {
            let lo: Vec<f32> = (0..width)
                .map(|k| {
                    v.iter()
                        .skip(k)
                        .step_by(width)
                        .copied()
                        .fold(f32::INFINITY, f32::min)
                })
                .collect();
            let hi: Vec<f32> = (0..width)
                .map(|k| {
                    v.iter()
                        .skip(k)
                        .step_by(width)
                        .copied()
                        .fold(f32::NEG_INFINITY, f32::max)
                })
                .collect();
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        accessors.push(a);
    };
    push(&pos, "VEC3", true, &mut accessors);
    for (v, kind, minmax) in data {
        push(v, kind, *minmax, &mut accessors);
    }
    let j = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "base", "children": [1], "translation": [0.0, 1.0, 0.0]},
            {"name": "spin", "mesh": 0, "translation": [3.0, 0.0, 0.0]}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
        "animations": [{"name": "Spin", "channels": channels, "samplers": samplers}],
    });
    let mut j = j;
    if j["animations"][0]["channels"]
        .as_array()
        .is_some_and(Vec::is_empty)
    {
        j.as_object_mut().unwrap().remove("animations");
    }
    std::fs::write(path, common::glb(&j, &bin)).unwrap();
}

/// [`hand_made`] with the spin's translation and rotation moving, LINEAR, on one times
/// accessor.
fn spin_moving(path: &Path, times: Vec<f32>, translations: Vec<f32>, rotations: Vec<f32>) {
    hand_made(
        path,
        json!([{"sampler": 0, "target": {"node": 1, "path": "translation"}},
               {"sampler": 1, "target": {"node": 1, "path": "rotation"}}]),
        json!([{"input": 1, "output": 2, "interpolation": "LINEAR"},
               {"input": 1, "output": 3, "interpolation": "LINEAR"}]),
        &[
            (times, "SCALAR", true),
            (translations, "VEC3", false),
            (rotations, "VEC4", false),
        ],
    );
}

/// [`hand_made`] with the spin's rotation alone moving, LINEAR.
fn spin_turning(path: &Path, times: Vec<f32>, rotations: Vec<f32>) {
    hand_made(
        path,
        json!([{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]),
        json!([{"input": 1, "output": 2, "interpolation": "LINEAR"}]),
        &[(times, "SCALAR", true), (rotations, "VEC4", false)],
    );
}

fn quat_z(deg: f64) -> [f32; 4] {
    let q = DQuat::from_rotation_z(deg.to_radians());
    [q.x as f32, q.y as f32, q.z as f32, q.w as f32]
}

#[test]
fn a_turn_of_more_than_180_degrees_between_two_keys_and_step_channels() {
    let d = dir("turn");
    let input = d.join("turn.glb");
    // Rotation keys every 5 degrees from 0 to 100 over the first second, then 290 degrees at
    // 2 s: the glTF player turns the short way between the last two (170 degrees back), a
    // turn the re-keyed file must follow.
    let mut angles: Vec<f64> = (0..=20).map(|i| 5.0 * f64::from(i)).collect();
    angles.push(290.0);
    let times: Vec<f32> = (0..=20).map(|i| i as f32 / 20.0).chain([2.0]).collect();
    let rot: Vec<f32> = angles.iter().flat_map(|&a| quat_z(a)).collect();
    hand_made(
        &input,
        json!([
            {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
            {"sampler": 1, "target": {"node": 0, "path": "translation"}}
        ]),
        json!([
            {"input": 1, "output": 2, "interpolation": "LINEAR"},
            {"input": 3, "output": 4, "interpolation": "STEP"}
        ]),
        &[
            (times, "SCALAR", true),
            (rot, "VEC4", false),
            (vec![0.0, 1.5], "SCALAR", true),
            (vec![0.0, 1.0, 0.0, 2.0, 1.0, 0.0], "VEC3", false),
        ],
    );
    let out = d.join("out.glb");
    let r = check_round_trip(&input, &out, &[], 2.0);
    let a = &r["animations"][0];
    assert_eq!(a["nodes"][0]["name"], "spin", "{a}");
    assert!(
        a["kept"]
            .as_array()
            .unwrap()
            .iter()
            .any(|k| k.as_str().unwrap().contains("base")),
        "{a}"
    );
    // The STEP channel is the same in the output.
    let s = read(&out);
    let step = s
        .channels
        .iter()
        .find(|c| c.interp == "Step")
        .expect("the STEP channel");
    assert_eq!(step.times, vec![0.0, 1.5]);
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let d = dir("bad");
    let out = d.join("out.glb");
    let cases: Vec<(PathBuf, Vec<&str>, &str)> = vec![
        (fixture("teapot.obj"), vec![], "glTF"),
        (
            fixture("hierarchy.glb"),
            vec!["--animation", "Nope"],
            "`Slide`",
        ),
    ];
    for (input, extra, says) in cases {
        let o = bin()
            .arg("reduce")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .args(&extra)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(says), "{e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(!out.exists());
    }
    // A file without animations.
    let none = d.join("none.glb");
    hand_made(&none, json!([]), json!([]), &[]);
    let o = bin()
        .arg("reduce")
        .arg(&none)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("no animations"), "{e}");
    assert!(!out.exists());
    // A rotation key of length nearly zero (found by fuzzing reduce: it was kept as it was, a
    // key no player can turn by): refused with its place.
    let (times, mut rot) = swing(31);
    for x in &mut rot[4 * 12..4 * 13] {
        *x *= 1e-12;
    }
    let zero = d.join("zero_key.glb");
    spin_turning(&zero, times, rot);
    let o = bin()
        .arg("reduce")
        .arg(&zero)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("zero_key.glb") && e.contains("channels[0]: rotation key 12 is not a unit"),
        "{e}"
    );
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(!out.exists());
}

#[test]
fn fit_gives_a_spec_whose_bake_plays_the_animation_back_within_twice_the_tolerance() {
    let d = dir("fit");
    let teapot = fixture("teapot.obj");
    let dense = d.join("dense.glb");
    bake(
        &teapot,
        &fixture("paper/fig5.json"),
        &dense,
        &["--dense", "--fps", "240"],
    );
    let spec = d.join("fitted.json");
    let o = bin()
        .arg("fit")
        .arg(&dense)
        .args(["--node", "teapot", "-o"])
        .arg(&spec)
        .arg("--json")
        .output()
        .unwrap();
    let r = ok(&o);
    let tol = r["tolerance"].as_f64().unwrap();
    assert!(r["certified_error"].as_f64().unwrap() <= tol, "{r}");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(&spec).unwrap()).unwrap();
    assert_eq!(s["kind"], "bspline");
    assert_eq!(s["target"], "teapot");
    assert!(
        s["poses"].as_array().unwrap().len() < 60,
        "{}",
        s["poses"].as_array().unwrap().len()
    );
    // Baked back onto the input, with the node as target: the original animation within 2T.
    let back = d.join("back.glb");
    bake(&dense, &spec, &back, &["--tolerance", &format!("{tol}")]);
    let (x, y) = (
        read_only(&dense, Some("fig5")),
        read_only(&back, Some("fitted")),
    );
    let worst = scenes_apart(&x, &y, 3.0, 6000);
    assert!(worst <= 2.0 * tol, "{worst} > 2 x {tol}");
    assert_eq!(r["keys"], 721, "{r}");
    assert_eq!(r["knots"], "uniform", "{r}");
    // Keys at 10 fps, played linearly: corners that uniform knots follow only with many
    // control poses (709), so the knots go at the key times, three times each (3 x 30 + 1
    // poses), which the summary says; baked back, the animation within 2T all the same.
    let sparse = d.join("sparse.glb");
    bake(
        &teapot,
        &fixture("paper/fig5.json"),
        &sparse,
        &["--dense", "--fps", "10"],
    );
    let sparse_spec = d.join("sparse.json");
    let run = |json: bool| {
        let mut c = bin();
        c.arg("fit")
            .arg(&sparse)
            .args(["--node", "teapot", "-o"])
            .arg(&sparse_spec);
        if json {
            c.arg("--json");
        }
        c.output().unwrap()
    };
    let r = ok(&run(true));
    assert_eq!(r["keys"], 31, "{r}");
    assert_eq!(r["knots"], "keys", "{r}");
    assert_eq!(r["controls"], 91, "{r}");
    let tol = r["tolerance"].as_f64().unwrap();
    assert!(r["certified_error"].as_f64().unwrap() <= tol, "{r}");
    let o = run(false);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("note: knots at the node's 31 key times, 3 times each"),
        "{text}"
    );
    let back = d.join("sparse_back.glb");
    bake(
        &sparse,
        &sparse_spec,
        &back,
        &["--tolerance", &format!("{tol}")],
    );
    let (x, y) = (
        read_only(&sparse, Some("fig5")),
        // The bake's animation is named after the spec's file.
        read_only(&back, Some("sparse")),
    );
    let worst = scenes_apart(&x, &y, 3.0, 6000);
    assert!(worst <= 2.0 * tol, "{worst} > 2 x {tol}");
}

#[test]
fn fit_refuses_what_it_cannot_fit() {
    let d = dir("fit-bad");
    let input = d.join("scaled.glb");
    hand_made(
        &input,
        json!([{"sampler": 0, "target": {"node": 1, "path": "scale"}}]),
        json!([{"input": 1, "output": 2, "interpolation": "LINEAR"}]),
        &[
            (vec![0.0, 1.0], "SCALAR", true),
            (vec![1.0, 1.0, 1.0, 2.0, 2.0, 2.0], "VEC3", false),
        ],
    );
    let out = d.join("spec.json");
    // The spec is JSON: another extension is refused before anything is read.
    let glb = d.join("spec.glb");
    for (node, out, says) in [
        ("spin", &out, "scale"),
        ("nope", &out, "`spin`"),
        ("spin", &glb, "spec.glb: the output must end in .json"),
    ] {
        let o = bin()
            .arg("fit")
            .arg(&input)
            .args(["--node", node, "-o"])
            .arg(out)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(says), "{e}");
        assert!(!out.exists());
    }
}

#[test]
fn rotations_as_shorts_in_bake_and_reduce() {
    let d = dir("short");
    let teapot = fixture("teapot.obj");
    let spec = fixture("paper/fig5.json");
    let short = d.join("short.glb");
    bake(&teapot, &spec, &short, &["--rotations", "short"]);
    let j = common::glb_parts(&short).0;
    let anim = &j["animations"][0];
    let rot = anim["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["target"]["path"] == "rotation")
        .unwrap();
    let out = &j["accessors"][anim["samplers"][rot["sampler"].as_u64().unwrap() as usize]["output"]
        .as_u64()
        .unwrap() as usize];
    assert_eq!(out["componentType"], 5122);
    assert_eq!(out["normalized"], true);
    let o = bin()
        .arg("verify")
        .arg(&short)
        .arg("--motion")
        .arg(&spec)
        .arg("--input")
        .arg(&teapot)
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(ok(&o)["outcome"], "within");
    // Re-keyed with short rotations, checked by the playback written here.
    let dense = d.join("dense.glb");
    bake(&teapot, &spec, &dense, &["--dense", "--fps", "120"]);
    let r = check_round_trip(
        &dense,
        &d.join("reduced.glb"),
        &["--rotations", "short"],
        3.0,
    );
    assert!(
        r["animations"][0]["bytes_after"].as_u64() < r["animations"][0]["bytes_before"].as_u64()
    );
    // A bake's CUBICSPLINE tangents do not fit shorts in general: refused.
    let o = bin()
        .arg("bake")
        .arg(&teapot)
        .arg("--motion")
        .arg(&spec)
        .arg("-o")
        .arg(d.join("cubic.glb"))
        .args(["--rotations", "short", "--interpolation", "cubic"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--rotations short"), "{e}");
    // reduce stores each channel's keys LINEAR or CUBICSPLINE, whichever is smaller, and
    // CUBICSPLINE rotations as shorts where their tangents fit: within the tolerance either way.
    let out = d.join("cubic_short.glb");
    let r = reduce(
        &dense,
        &out,
        &["--rotations", "short", "--interpolation", "cubic"],
    );
    assert_eq!(r["within_tolerance"], true, "{r}");
    let v = against(&out, &dense);
    assert_eq!(v["outcome"], "within", "{v}");
}

#[test]
fn a_second_pass_changes_nothing() {
    let d = dir("twice");
    let dense = d.join("dense.glb");
    bake(
        &fixture("teapot.obj"),
        &fixture("paper/fig5.json"),
        &dense,
        &["--dense", "--fps", "240"],
    );
    let once = d.join("once.glb");
    let r1 = reduce(&dense, &once, &[]);
    let twice = d.join("twice.glb");
    let r2 = reduce(&once, &twice, &[]);
    // The re-keyed keys cannot be made smaller: they are kept as they are, so errors do not
    // add up over passes.
    assert_eq!(
        r2["animations"][0]["keys_after"],
        r1["animations"][0]["keys_after"]
    );
    assert_eq!(r2["animations"][0]["certified_error"], 0.0, "{r2}");
    let v = against(&twice, &dense);
    assert_eq!(v["outcome"], "within", "{v}");
    assert!(played_distance(&dense, &twice, 3.0) <= r1["tolerance"].as_f64().unwrap());
    // With 16-bit rotations too; what stays is said once, as it is: no fall back to floats.
    let short = ["--rotations", "short"];
    let once = d.join("once_short.glb");
    let r1 = reduce(&dense, &once, &short);
    let twice = d.join("twice_short.glb");
    let r2 = reduce(&once, &twice, &short);
    assert_eq!(
        r2["animations"][0]["keys_after"],
        r1["animations"][0]["keys_after"]
    );
    let kept: Vec<&str> = r2["animations"][0]["kept"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap())
        .collect();
    assert_eq!(kept.len(), 1, "{kept:?}");
    assert!(kept[0].contains("its own are kept, exactly"), "{kept:?}");
}

/// A Blender-style sampled export of `hand_made`'s scene: every channel keyed at 60 fps for
/// 2 s, the base's translation and scale held still at their rest values and the spin's
/// translation at `held_at` (its rest value is `[3, 0, 0]`), the spin turning and pulsing (its
/// scale `1 + amp sin t`).
fn sampled_pulse(path: &Path, amp: f64, held_at: [f32; 3]) {
    let times: Vec<f32> = (0..=120).map(|i| i as f32 / 60.0).collect();
    let rot: Vec<f32> = times
        .iter()
        .flat_map(|&t| quat_z(40.0 * f64::from(t) + 2.0 * f64::from(t).sin()))
        .collect();
    let pulse: Vec<f32> = times
        .iter()
        .flat_map(|&t| {
            let s = 1.0 + amp * f64::from(t).sin();
            [s as f32, 1.0, (1.0 / s) as f32]
        })
        .collect();
    let held = |v: [f32; 3]| -> Vec<f32> { times.iter().flat_map(|_| v).collect() };
    hand_made(
        path,
        json!([
            {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
            {"sampler": 1, "target": {"node": 1, "path": "scale"}},
            {"sampler": 2, "target": {"node": 1, "path": "translation"}},
            {"sampler": 3, "target": {"node": 0, "path": "translation"}},
            {"sampler": 4, "target": {"node": 0, "path": "scale"}}
        ]),
        json!([
            {"input": 1, "output": 2, "interpolation": "LINEAR"},
            {"input": 1, "output": 3, "interpolation": "LINEAR"},
            {"input": 1, "output": 4, "interpolation": "LINEAR"},
            {"input": 1, "output": 5, "interpolation": "LINEAR"},
            {"input": 1, "output": 6, "interpolation": "LINEAR"}
        ]),
        &[
            (times.clone(), "SCALAR", true),
            (rot, "VEC4", false),
            (pulse, "VEC3", false),
            (held(held_at), "VEC3", false),
            (held([0.0, 1.0, 0.0]), "VEC3", false),
            (held([1.0, 1.0, 1.0]), "VEC3", false),
        ],
    );
}

/// The number of keys of each channel of the animation named, by (node, path); none for a
/// channel that is gone.
fn channel_keys(path: &Path, animation: &str) -> impl Fn(usize, &str) -> Option<usize> + use<> {
    let s = read_only(path, Some(animation));
    move |node: usize, p: &str| {
        s.channels
            .iter()
            .find(|c| c.node == node && c.path == p)
            .map(|c| c.times.len())
    }
}

#[test]
fn still_channels_go_or_become_two_keys_and_moving_scales_are_thinned() {
    let d = dir("pulse");
    let input = d.join("pulse.glb");
    sampled_pulse(&input, 0.05, [3.0, 0.5, 0.0]);
    let out = d.join("out.glb");
    let r = check_round_trip(&input, &out, &[], 2.0);
    let a = &r["animations"][0];
    assert_eq!(a["keys_before"], 5 * 121, "{a}");
    let keys = channel_keys(&out, "Spin");
    // Held at the node's own values, moved by no other animation: the channels go, and the
    // round trip above played the nodes at rest there.
    assert_eq!(keys(0, "Translation"), None, "{a}");
    assert_eq!(keys(0, "Scale"), None, "{a}");
    // Held at another value: two keys of it.
    assert_eq!(keys(1, "Translation"), Some(2), "{a}");
    let s = read(&out);
    let held = s
        .channels
        .iter()
        .find(|c| c.node == 1 && c.path == "Translation");
    assert_eq!(held.unwrap().values, vec![vec![3.0, 0.5, 0.0]; 2]);
    // Moving: fewer keys, not two.
    let (rot, scale) = (keys(1, "Rotation").unwrap(), keys(1, "Scale").unwrap());
    assert!(rot > 2 && rot < 100, "rotation keys {rot}: {a}");
    assert!(scale > 2 && scale < 100, "scale keys {scale}: {a}");
    assert!(
        a["bytes_after"].as_u64() < a["bytes_before"].as_u64(),
        "{a}"
    );
    // A second pass adds no error.
    let twice = d.join("twice.glb");
    let r2 = reduce(&out, &twice, &[]);
    assert_eq!(r2["animations"][0]["certified_error"], 0.0, "{r2}");
}

#[test]
fn a_still_channel_another_animation_moves_stays_as_two_keys() {
    // The parent's translation is held at rest in `Spin`, but `Lift` moves it: without a
    // channel in `Spin`, a player would leave it wherever `Lift` put it.
    let d = dir("pulse-shared");
    let one = d.join("one.glb");
    sampled_pulse(&one, 0.05, [3.0, 0.0, 0.0]);
    let (mut j, mut bin) = common::glb_parts(&one);
    // `Lift`: times 0 and 1, translations (0, 1, 0) to (0, 3, 0).
    let off = bin.len();
    for x in [0.0f32, 1.0, 0.0, 1.0, 0.0, 0.0, 3.0, 0.0] {
        bin.extend_from_slice(&x.to_le_bytes());
    }
    let views = j["bufferViews"].as_array().unwrap().len();
    let accessors = j["accessors"].as_array().unwrap().len();
    j["bufferViews"].as_array_mut().unwrap().extend([
        json!({"buffer": 0, "byteOffset": off, "byteLength": 8}),
        json!({"buffer": 0, "byteOffset": off + 8, "byteLength": 24}),
    ]);
    j["accessors"].as_array_mut().unwrap().extend([
        json!({"bufferView": views, "componentType": 5126, "count": 2, "type": "SCALAR",
            "min": [0.0], "max": [1.0]}),
        json!({"bufferView": views + 1, "componentType": 5126, "count": 2, "type": "VEC3"}),
    ]);
    j["buffers"][0]["byteLength"] = json!(bin.len());
    j["animations"].as_array_mut().unwrap().push(json!({
        "name": "Lift",
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
        "samplers": [{"input": accessors, "output": accessors + 1, "interpolation": "LINEAR"}]
    }));
    let input = d.join("shared.glb");
    std::fs::write(&input, common::glb(&j, &bin)).unwrap();
    let out = d.join("out.glb");
    let r = reduce(&input, &out, &["--animation", "Spin"]);
    assert_eq!(r["within_tolerance"], true, "{r}");
    let keys = channel_keys(&out, "Spin");
    // Moved by `Lift`: kept as two keys in `Spin`. Moved by `Spin` alone: gone.
    assert_eq!(keys(0, "Translation"), Some(2), "{r}");
    assert_eq!(keys(0, "Scale"), None, "{r}");
    assert_eq!(keys(1, "Translation"), None, "{r}");
    assert_eq!(channel_keys(&out, "Lift")(0, "Translation"), Some(2), "{r}");
    let v = against(&out, &input);
    assert_eq!(v["outcome"], "within", "{v}");
}

#[test]
fn verify_against_bounds_a_changed_scale() {
    // The same animation, once with the spin's scale pulsing by 0.3 and once by 0.3 + 1e-3:
    // near sin = 1 the x scale differs by 1e-3, moving the box's far corner (x = 2 in the
    // spin's frame) by about 2e-3.
    let d = dir("scale-gap");
    let (a, b) = (d.join("a.glb"), d.join("b.glb"));
    sampled_pulse(&a, 0.3, [3.0, 0.0, 0.0]);
    sampled_pulse(&b, 0.301, [3.0, 0.0, 0.0]);
    let o = against_at(&b, &a, "1e-4");
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["outcome"], "beyond", "{v}");
    let sampled = v["max_error"].as_f64().unwrap();
    let certified = v["certified_error"].as_f64().unwrap();
    // The played gap, by this test's own playback, is what verify samples.
    let played = played_distance(&a, &b, 2.0);
    assert!(
        (sampled - played).abs() <= 1e-6 * played.max(1e-9) + 1e-7,
        "{sampled} vs {played}"
    );
    assert!(played > 1.5e-3, "{played}");
    assert!(certified >= played * (1.0 - 1e-6), "{certified} < {played}");
    // The bound is the scale gap (1e-3, and 1/s moves too) at the box's reach: not far off.
    assert!(certified < 10.0 * played, "{certified} vs {played}");
}

#[test]
fn fit_takes_a_scale_held_at_rest_and_refuses_a_moving_one() {
    let d = dir("fit-held");
    let (held, pulsing) = (d.join("held.glb"), d.join("pulsing.glb"));
    sampled_pulse(&held, 0.0, [3.0, 0.0, 0.0]);
    sampled_pulse(&pulsing, 0.05, [3.0, 0.0, 0.0]);
    let spec = d.join("spin.json");
    let fit = |input: &Path| {
        bin()
            .arg("fit")
            .arg(input)
            .args(["--node", "spin", "--json", "-o"])
            .arg(&spec)
            .output()
            .unwrap()
    };
    let o = fit(&pulsing);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("scale"));
    assert!(!spec.exists());
    let r = ok(&fit(&held));
    let tol = r["tolerance"].as_f64().unwrap();
    assert!(r["certified_error"].as_f64().unwrap() <= tol, "{r}");
    // Baked back onto the input: the original animation within 2T, by this test's playback
    // of both files (the input's held scale channel and the bake's rest scale).
    let back = d.join("back.glb");
    bake(&held, &spec, &back, &["--tolerance", &format!("{tol}")]);
    let (x, y) = (
        read_only(&held, Some("Spin")),
        read_only(&back, Some("spin")),
    );
    let worst = scenes_apart(&x, &y, 2.0, 4000);
    assert!(worst <= 2.0 * tol, "{worst} > 2 x {tol}");
}

#[test]
fn short_rotations_that_round_beyond_the_tolerance_stay_floats() {
    // The box reaches 2 from the spin's origin: 16-bit rounding turns it by up to ~1e-4,
    // beyond a tolerance of 2e-5, so that node's rotations stay floats, and it says so.
    let d = dir("short-floats");
    let input = d.join("in.glb");
    sampled_pulse(&input, 0.0, [3.0, 0.0, 0.0]);
    let out = d.join("out.glb");
    let r = reduce(
        &input,
        &out,
        &["--rotations", "short", "--tolerance", "2e-5"],
    );
    let a = &r["animations"][0];
    assert!(
        a["kept"]
            .as_array()
            .unwrap()
            .iter()
            .any(|k| k.as_str().unwrap().contains("spin.rotation as floats")),
        "{a}"
    );
    let o = against_at(&out, &input, "2e-5");
    assert_eq!(ok(&o)["outcome"], "within");
    assert!(played_distance(&input, &out, 2.0) <= 2e-5);
    let j = common::glb_parts(&out).0;
    for acc in j["accessors"].as_array().unwrap() {
        if acc["type"] == "VEC4" {
            assert_eq!(acc["componentType"], 5126, "{acc}");
        }
    }
}

/// A node's translation and rotation keys in the first animation of a loaded file, found by
/// the node's name.
fn keys_of(loaded: &ratmotion::Loaded, node: &str) -> (Vec<f64>, Vec<DVec3>, Vec<f64>, Vec<DQuat>) {
    use ratmotion::ChannelValues;
    let graph = loaded.view.scene_graph(&loaded.document.bin).unwrap();
    let (mut t, mut r) = ((Vec::new(), Vec::new()), (Vec::new(), Vec::new()));
    for (c, info) in loaded.view.animations[0].channels.iter().enumerate() {
        if graph.nodes[info.node].name.as_deref() != Some(node) {
            continue;
        }
        let d = loaded
            .view
            .channel_data(&loaded.document.bin, 0, c)
            .unwrap();
        match d.values {
            ChannelValues::Translation(v) => t = (d.times, v),
            ChannelValues::Rotation(v) => r = (d.times, v),
            _ => {}
        }
    }
    (t.0, t.1, r.0, r.1)
}

#[test]
fn meshopt_compressed_keys_are_decoded_and_re_keyed() {
    // fixtures/meshopt/fig5_dense60_gltfpack_cc.glb is gltfpack 1.3's
    //   gltfpack -i fig5_dense60.glb -o fig5_dense60_gltfpack_cc.glb -cc -af 0 -ar 16 -at 24 -kn -km
    // of `bake teapot.obj --motion paper/fig5.json --dense --fps 60`: its keys, compressed with
    // EXT_meshopt_compression (times unfiltered, translations EXPONENTIAL, rotations QUATERNION
    // at 16 bits), decoded here, against the bake's own float keys made again now.
    let d = dir("meshopt");
    let dense = d.join("fig5_dense60.glb");
    bake(
        &fixture("teapot.obj"),
        &fixture("paper/fig5.json"),
        &dense,
        &["--dense", "--fps", "60"],
    );
    let packed = fixture("meshopt/fig5_dense60_gltfpack_cc.glb");
    let mut loaded = ratmotion::load(&packed).unwrap();
    // Before decoding, the keys are refused by name.
    let info = &loaded.view.animations[0].channels[0];
    assert!(info.input < loaded.view.accessors.len());
    assert!(loaded
        .view
        .channel_data(&loaded.document.bin, 0, 0)
        .unwrap_err()
        .to_string()
        .contains("EXT_meshopt_compression"));
    assert!(loaded.decode_animations(&packed).unwrap() >= 3);
    let original = ratmotion::load(&dense).unwrap();
    let (t0, v0, s0, q0) = keys_of(&original, "teapot");
    let (t1, v1, s1, q1) = keys_of(&loaded, "teapot");
    assert_eq!((t1.len(), s1.len()), (t0.len(), s0.len()));
    assert_eq!(t1, t0, "times are stored unfiltered: exact");
    let scale = v0.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
    for (a, b) in v0.iter().zip(&v1) {
        // A 24-bit mantissa with a shared exponent: within 2^-22 of the largest component.
        assert!(
            (*a - *b).abs().max_element() <= scale * 2.0f64.powi(-22),
            "{a} vs {b}"
        );
    }
    for (a, b) in q0.iter().zip(&q1) {
        // 16-bit components (three stored, one rebuilt): the same rotation to about 1e-4 rad,
        // of unit norm to about 1e-4.
        assert!((b.length() - 1.0).abs() < 1e-4, "{b}");
        assert!(
            a.normalize().dot(b.normalize()).abs() > 1.0 - 1e-8,
            "{a} vs {b}"
        );
    }
    // reduce reads the compressed file, and its output plays within the tolerance of it (a
    // coarser one than the default: 60 fps keys with 16-bit rotations are already near it).
    let out = d.join("out.glb");
    let r = reduce(&packed, &out, &["--tolerance", "3e-3"]);
    let a = &r["animations"][0];
    assert!(a["keys_after"].as_u64() < a["keys_before"].as_u64(), "{a}");
    let o = against_at(&out, &packed, "3e-3");
    assert_eq!(ok(&o)["outcome"], "within");
    // The decoded views are plain ones now; geometry stays compressed.
    let j = common::glb_parts(&out).0;
    assert!(j["extensionsUsed"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e == "EXT_meshopt_compression"));
}

#[test]
fn a_fitted_spec_takes_reparam_like_any_other() {
    use ratmotion::Motion;
    let d = dir("fit-reparam");
    let dense = d.join("dense.glb");
    bake(
        &fixture("teapot.obj"),
        &fixture("paper/fig1a.json"),
        &dense,
        &["--dense", "--fps", "120"],
    );
    let fitted = d.join("fitted.json");
    let o = bin()
        .arg("fit")
        .arg(&dense)
        .args(["--node", "teapot", "--json", "-o"])
        .arg(&fitted)
        .output()
        .unwrap();
    ok(&o);
    let slow = d.join("slow.json");
    let o = bin()
        .arg("reparam")
        .arg("--motion")
        .arg(&fitted)
        .args(["--lambda", "2.5", "-o"])
        .arg(&slow)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = ratmotion::SpecFile::load(&fitted).unwrap();
    let b = ratmotion::SpecFile::load(&slow).unwrap();
    let (ma, mb) = (&a.motions[0], &b.motions[0]);
    assert_eq!(mb.target.as_deref(), Some("teapot"));
    let (t0, t1) = ma.motion.domain();
    assert_eq!(mb.motion.domain(), (t0, t1));
    // The same path at another speed: the written-back spec at u is the fitted one at
    // u / (2.5 (1 - u) + u), in normalized time.
    for k in 0..=50 {
        let u = f64::from(k) / 50.0;
        let s = u / (2.5 * (1.0 - u) + u);
        let (p, q) = (
            mb.motion.pose(t0 + u * (t1 - t0)),
            ma.motion.pose(t0 + s * (t1 - t0)),
        );
        assert!((p.translation - q.translation).length() < 1e-9, "{u}");
        assert!(p.rotation.dot(q.rotation).abs() > 1.0 - 1e-12, "{u}");
    }
}

/// A box mesh node `spin` (child of the animated `base`) whose positions are `scale_down`
/// times the box, the node scaled back up by `1 / scale_down`: the same vertices drawn.
fn quantized_like(path: &Path, scale_down: f32) {
    let pos: Vec<f32> = [-1.0f32, -0.5, -0.25, 2.0, 0.5, 0.25, 2.0, -0.5, 0.25]
        .iter()
        .map(|x| x * scale_down)
        .collect();
    let times: Vec<f32> = vec![0.0, 1.0, 2.0];
    let tr: Vec<f32> = vec![0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 2.0, 0.0, 1.0];
    let mut bin = Vec::new();
    for v in pos.iter().chain(&times).chain(&tr) {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    let lo: Vec<f32> = (0..3)
        .map(|k| {
            pos.iter()
                .skip(k)
                .step_by(3)
                .copied()
                .fold(f32::INFINITY, f32::min)
        })
        .collect();
    let hi: Vec<f32> = (0..3)
        .map(|k| {
            pos.iter()
                .skip(k)
                .step_by(3)
                .copied()
                .fold(f32::NEG_INFINITY, f32::max)
        })
        .collect();
    let s = 1.0 / scale_down;
    let j = json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "base", "children": [1]},
                  {"name": "spin", "mesh": 0, "translation": [3.0, 0.0, 0.0], "scale": [s, s, s]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [2.0]},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 12},
            {"buffer": 0, "byteOffset": 48, "byteLength": 36}],
        "buffers": [{"byteLength": bin.len()}],
        "animations": [{"name": "Move", "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
                        "samplers": [{"input": 1, "output": 2}]}]
    });
    std::fs::write(path, common::glb(&j, &bin)).unwrap();
}

#[test]
fn verify_against_compares_what_each_file_draws() {
    // The same vertices from other numbers (a mesh scaled down into its node's transform, as
    // quantizers write it): nothing between them, where comparing the one box under both
    // transforms would see the scale.
    let d = dir("own-boxes");
    let (a, b) = (d.join("a.glb"), d.join("b.glb"));
    quantized_like(&a, 1.0);
    quantized_like(&b, 0.25);
    let v = against(&b, &a);
    assert_eq!(v["outcome"], "within", "{v}");
    assert!(v["max_error"].as_f64().unwrap() < 1e-6, "{v}");
    assert!(played_distance(&a, &b, 2.0) < 1e-6);
}

#[test]
fn a_one_key_channel_below_moves_what_its_parent_is_measured_at() {
    // `base` turns (60 fps); its child `spin` has a single translation key far from its rest
    // value: what base moves is the box there, 50 away, not at rest.
    let d = dir("one-key");
    let input = d.join("in.glb");
    let times: Vec<f32> = (0..=120).map(|i| i as f32 / 60.0).collect();
    let rot: Vec<f32> = times
        .iter()
        .flat_map(|&t| quat_z(60.0 * f64::from(t) + 10.0 * (5.0 * f64::from(t)).sin()))
        .collect();
    hand_made(
        &input,
        json!([
            {"sampler": 0, "target": {"node": 0, "path": "rotation"}},
            {"sampler": 1, "target": {"node": 1, "path": "translation"}}
        ]),
        json!([
            {"input": 1, "output": 2, "interpolation": "LINEAR"},
            {"input": 3, "output": 4, "interpolation": "LINEAR"}
        ]),
        &[
            (times, "SCALAR", true),
            (rot, "VEC4", false),
            (vec![0.0], "SCALAR", true),
            (vec![50.0, 0.0, 0.0], "VEC3", false),
        ],
    );
    let out = d.join("out.glb");
    let r = reduce(&input, &out, &["--tolerance", "0.05"]);
    let a = &r["animations"][0];
    assert!(a["keys_after"].as_u64() < a["keys_before"].as_u64(), "{a}");
    let certified = a["certified_error"].as_f64().unwrap();
    let played = played_distance(&input, &out, 2.0);
    assert!(
        played <= 0.05 && certified >= played * (1.0 - 1e-6),
        "{played} vs {certified}: {a}"
    );
    let o = against_at(&out, &input, "0.05");
    assert_eq!(ok(&o)["outcome"], "within");
}

#[test]
fn compressed_keys_that_claim_too_much_are_refused_before_decoding() {
    // The gltfpack fixture with one compressed animation view claiming 10^12 elements, and
    // one claiming a count that does not fill its view: exit 2, the view named, nothing written.
    let d = dir("meshopt-bad");
    let (json, bin_data) = common::glb_parts(&fixture("meshopt/fig5_dense60_gltfpack_cc.glb"));
    let times = json["animations"][0]["samplers"][0]["input"]
        .as_u64()
        .unwrap() as usize;
    let view = json["accessors"][times]["bufferView"].as_u64().unwrap() as usize;
    for (k, count) in [(0, 1_000_000_000_000u64), (1, 7)] {
        let mut j = json.clone();
        j["bufferViews"][view]["extensions"]["EXT_meshopt_compression"]["count"] = json!(count);
        let input = d.join(format!("bad{k}.glb"));
        std::fs::write(&input, common::glb(&j, &bin_data)).unwrap();
        let out = d.join(format!("out{k}.glb"));
        let o = bin()
            .arg("reduce")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains(&format!("bufferViews[{view}]")) && e.contains("byte"),
            "{e}"
        );
        assert!(!out.exists());
    }
}

#[test]
fn an_animation_held_at_rest_keeps_one_channel() {
    // Every channel holds its node's own value: all but one go (an animation has a channel).
    let d = dir("all-rest");
    let input = d.join("rest.glb");
    let times: Vec<f32> = (0..=30).map(|i| i as f32 / 30.0).collect();
    let held = |v: [f32; 3]| -> Vec<f32> { times.iter().flat_map(|_| v).collect() };
    hand_made(
        &input,
        json!([
            {"sampler": 0, "target": {"node": 1, "path": "translation"}},
            {"sampler": 1, "target": {"node": 0, "path": "translation"}},
            {"sampler": 2, "target": {"node": 1, "path": "scale"}}
        ]),
        json!([
            {"input": 1, "output": 2, "interpolation": "LINEAR"},
            {"input": 1, "output": 3, "interpolation": "LINEAR"},
            {"input": 1, "output": 4, "interpolation": "LINEAR"}
        ]),
        &[
            (times.clone(), "SCALAR", true),
            (held([3.0, 0.0, 0.0]), "VEC3", false),
            (held([0.0, 1.0, 0.0]), "VEC3", false),
            (held([1.0, 1.0, 1.0]), "VEC3", false),
        ],
    );
    let out = d.join("out.glb");
    let r = check_round_trip(&input, &out, &[], 1.0);
    let (j, _) = common::glb_parts(&out);
    let channels = j["animations"][0]["channels"].as_array().unwrap();
    assert_eq!(channels.len(), 1, "{r}");
    assert_eq!(j["animations"][0]["samplers"].as_array().unwrap().len(), 1);
    // The one that stays: two keys of its node's value, over the animation's whole time.
    let s = read(&out);
    let c = &s.channels[0];
    assert_eq!(c.times, vec![0.0, 1.0], "{r}");
    let rest = match c.path.as_str() {
        "Translation" if c.node == 1 => vec![3.0, 0.0, 0.0],
        "Translation" => vec![0.0, 1.0, 0.0],
        _ => vec![1.0, 1.0, 1.0],
    };
    assert_eq!(c.values, vec![rest.clone(), rest], "{r}");
    assert_eq!(r["animations"][0]["keys_after"], 2, "{r}");
    // And the nodes' lines count them.
    let nodes = r["animations"][0]["nodes"].as_array().unwrap();
    let per_node: u64 = nodes
        .iter()
        .map(|n| n["keys_after"].as_u64().unwrap())
        .sum();
    assert_eq!(per_node, 2, "{r}");
}

#[test]
fn a_still_channel_that_lasts_longest_stays_for_the_animation_s_length() {
    // The spin lasts 1 s, the parent's translation (held at rest) 2 s: three.js plays the
    // animation for 2 s, so a channel must still end there.
    let d = dir("longest-rest");
    let input = d.join("rest.glb");
    let times: Vec<f32> = (0..=30).map(|i| i as f32 / 30.0).collect();
    let long: Vec<f32> = (0..=60).map(|i| i as f32 / 30.0).collect();
    let rot: Vec<f32> = times
        .iter()
        .flat_map(|&t| quat_z(90.0 * f64::from(t)))
        .collect();
    let held: Vec<f32> = long.iter().flat_map(|_| [0.0f32, 1.0, 0.0]).collect();
    hand_made(
        &input,
        json!([
            {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
            {"sampler": 1, "target": {"node": 0, "path": "translation"}}
        ]),
        json!([
            {"input": 1, "output": 2, "interpolation": "LINEAR"},
            {"input": 3, "output": 4, "interpolation": "LINEAR"}
        ]),
        &[
            (times, "SCALAR", true),
            (rot, "VEC4", false),
            (long, "SCALAR", true),
            (held, "VEC3", false),
        ],
    );
    let out = d.join("out.glb");
    let r = check_round_trip(&input, &out, &[], 2.0);
    let held = channel_keys(&out, "Spin")(0, "Translation");
    assert_eq!(held, Some(2), "{r}");
    let s = read(&out);
    let end = s
        .channels
        .iter()
        .flat_map(|c| c.times.iter().copied())
        .fold(0.0, f64::max);
    assert_eq!(end, 2.0, "{r}");
}

#[test]
fn a_turning_node_gets_keys_that_straddle_its_rotation() {
    // A rotation alone (no translation written), sampled at 240 fps with a varying rate: the
    // new keys are turned off the input's rotations by half the sag beside them, and the
    // round trip (played here by the glTF rules) stays within the tolerance.
    let d = dir("turned");
    let input = d.join("spin.glb");
    let times: Vec<f32> = (0..=480).map(|i| i as f32 / 240.0).collect();
    let angle = |t: f64| 120.0 * t + 40.0 * (2.0 * t).sin();
    let rot: Vec<f32> = times
        .iter()
        .flat_map(|&t| quat_z(angle(f64::from(t))))
        .collect();
    spin_turning(&input, times, rot);
    let out = d.join("out.glb");
    let r = check_round_trip(&input, &out, &[], 2.0);
    let (s, before) = (read(&out), read(&input));
    let c = s.channels.iter().find(|c| c.path == "Rotation").unwrap();
    let original = before
        .channels
        .iter()
        .find(|c| c.path == "Rotation")
        .unwrap();
    assert!(c.times.len() > 4 && c.times.len() < 481 / 3, "{r}");
    // Keys off the input's own playback at their times (which plain keys meet to f32's
    // rounding, about 1e-7).
    let quat = |v: &[f64]| DQuat::from_array([v[0], v[1], v[2], v[3]]).normalize();
    let off = c
        .times
        .iter()
        .zip(&c.values)
        .map(|(&t, v)| {
            let played = quat(&play(original, t));
            2.0 * quat(v).dot(played).abs().min(1.0).acos()
        })
        .fold(0.0, f64::max);
    assert!(off > 1e-5, "no key is turned: {off} ({r})");
}

/// `fixtures/hierarchy.gltf` with `edit` applied to its JSON, beside a copy of its buffer.
fn edited_hierarchy(d: &Path, name: &str, edit: impl Fn(&mut Value)) -> PathBuf {
    let mut j: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("hierarchy.gltf")).unwrap()).unwrap();
    edit(&mut j);
    for f in ["hierarchy.bin", "hierarchy.png"] {
        std::fs::copy(fixture(f), d.join(f)).unwrap();
    }
    let p = d.join(format!("{name}.gltf"));
    std::fs::write(&p, serde_json::to_string(&j).unwrap()).unwrap();
    p
}

#[test]
fn malformed_channels_are_refused_by_every_command_with_their_place() {
    let d = dir("malformed");
    let good = fixture("hierarchy.gltf");
    let motion = fixture("paper/fig5.json");
    let output = |j: &Value| {
        j["animations"][0]["samplers"][0]["output"]
            .as_u64()
            .unwrap() as usize
    };
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "path",
            Box::new(|j| j["animations"][0]["channels"][0]["target"]["path"] = json!("foo")),
            "animations[0].channels[0].target.path: \"foo\" is not one of",
        ),
        (
            "pointer",
            Box::new(|j| j["animations"][0]["channels"][0]["target"]["path"] = json!("pointer")),
            "animations[0].channels[0].target.path: \"pointer\" (KHR_animation_pointer)",
        ),
        (
            "node",
            Box::new(|j| j["animations"][0]["channels"][0]["target"]["node"] = json!(99)),
            "animations[0].channels[0].target.node: 99 is not a node index (the file has 5 nodes)",
        ),
        (
            "count",
            Box::new(move |j| {
                let a = output(j);
                j["accessors"][a]["count"] = json!(2);
            }),
            "animations[0].channels[0]: the sampler output has 2 values for 3 key times (LINEAR \
             needs 3)",
        ),
        (
            "cubic",
            Box::new(|j| {
                j["animations"][0]["samplers"][0]["interpolation"] = json!("CUBICSPLINE");
            }),
            "animations[0].channels[0]: the sampler output has 3 values for 3 key times \
             (CUBICSPLINE needs 9)",
        ),
    ];
    for (name, edit, says) in cases {
        let bad = edited_hierarchy(&d, name, edit);
        let out = d.join(format!("{name}_out.glb"));
        let spec = d.join(format!("{name}_out.json"));
        let runs: Vec<Vec<&std::ffi::OsStr>> = vec![
            vec!["info".as_ref(), bad.as_ref()],
            vec!["reduce".as_ref(), bad.as_ref(), "-o".as_ref(), out.as_ref()],
            vec![
                "fit".as_ref(),
                bad.as_ref(),
                "--node".as_ref(),
                "Eye".as_ref(),
                "-o".as_ref(),
                spec.as_ref(),
            ],
            vec![
                "verify".as_ref(),
                good.as_ref(),
                "--against".as_ref(),
                bad.as_ref(),
            ],
            vec![
                "verify".as_ref(),
                bad.as_ref(),
                "--against".as_ref(),
                good.as_ref(),
            ],
            vec![
                "bake".as_ref(),
                bad.as_ref(),
                "--motion".as_ref(),
                motion.as_ref(),
                "-o".as_ref(),
                out.as_ref(),
            ],
        ];
        for args in runs {
            let o = bin().args(&args).output().unwrap();
            let e = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {e}");
            assert!(e.contains(&format!("{name}.gltf")), "{name} {args:?}: {e}");
            assert!(e.contains(says), "{name} {args:?}: {e}");
            assert_eq!(e.trim().lines().count(), 1, "{name} {args:?}: {e}");
            assert!(!out.exists() && !spec.exists(), "{name} {args:?}");
        }
    }
}

#[test]
fn verify_against_refuses_a_file_without_animations_and_another_node_tree() {
    let d = dir("against_nothing");
    let good = fixture("hierarchy.gltf");
    let still = edited_hierarchy(&d, "still", |j| {
        j.as_object_mut().unwrap().remove("animations");
    });
    let fewer = edited_hierarchy(&d, "fewer", |j| {
        // Another tree: the last node (`Eye`, a child of `Hand`) goes with its channel.
        j["nodes"].as_array_mut().unwrap().pop();
        for n in j["nodes"].as_array_mut().unwrap() {
            if let Some(c) = n.get_mut("children").and_then(Value::as_array_mut) {
                c.retain(|x| x != 4);
            }
        }
        j["animations"][0]["channels"][0]["target"]["node"] = json!(0);
        for s in j["scenes"].as_array_mut().unwrap() {
            s["nodes"].as_array_mut().unwrap().retain(|x| x != 4);
        }
    });
    for (args, file, says) in [
        (
            vec![&good, &still],
            &still,
            "no animations: nothing to compare",
        ),
        (
            vec![&fewer, &good],
            &fewer,
            "the input has 5 nodes, the file 4",
        ),
    ] {
        let o = bin()
            .arg("verify")
            .arg(args[0])
            .arg("--against")
            .arg(args[1])
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(&*file.to_string_lossy()), "{e}");
        assert!(e.contains(says), "{e}");
    }
}

/// Times at 30 fps over 6 s and a translation round the unit circle keyed at them (half a
/// turn a second), with the least distance of a key from its neighbours' chord.
fn circle() -> (Vec<f32>, Vec<f32>, f64) {
    let (fps, omega) = (30.0f64, std::f64::consts::PI);
    let times: Vec<f32> = (0..=180).map(|i| (f64::from(i) / fps) as f32).collect();
    let tr: Vec<f32> = times
        .iter()
        .flat_map(|&t| {
            let a = omega * f64::from(t);
            [a.cos() as f32, a.sin() as f32, 0.0]
        })
        .collect();
    let p = |i: usize| DVec3::new(f64::from(tr[3 * i]), f64::from(tr[3 * i + 1]), 0.0);
    let depth = (1..times.len() - 1)
        .map(|i| (p(i) - 0.5 * (p(i - 1) + p(i + 1))).length())
        .fold(f64::INFINITY, f64::min);
    (times, tr, depth)
}

#[test]
fn keys_too_dense_to_thin_on_the_input_are_halved_by_straddling() {
    // A translation round a circle keyed at 30 fps: each key lies 1.5 tolerances off the chord
    // of its neighbours, so no subset of the input's own keys plays within the tolerance (any
    // dropped key is missed by that much), and keys on its playback keep most of them (130 of
    // 181 before straddling was tried here). Keys moved off the circle by half the sag
    // straddle it: about every other key goes (88), and the round trip stays within.
    let d = dir("straddled_circle");
    let input = d.join("circle.glb");
    let (times, tr, depth) = circle();
    hand_made(
        &input,
        json!([{"sampler": 0, "target": {"node": 1, "path": "translation"}}]),
        json!([{"input": 1, "output": 2, "interpolation": "LINEAR"}]),
        &[(times.clone(), "SCALAR", true), (tr.clone(), "VEC3", false)],
    );
    let tolerance = depth / 1.5;
    let out = d.join("out.glb");
    let tol = format!("{tolerance:e}");
    let r = reduce(&input, &out, &["--tolerance", &tol]);
    assert_eq!(r["within_tolerance"], true, "{r}");
    let v = ok(&against_at(&out, &input, &tol));
    assert_eq!(v["outcome"], "within", "{v}");
    let e = played_distance(&input, &out, 6.0);
    assert!(
        e <= tolerance * (1.0 + 1e-6),
        "played {e} beyond {tolerance}: {r}"
    );
    let c = read(&out);
    let c = c.channels.iter().find(|c| c.path == "Translation").unwrap();
    assert!(
        c.times.len() * 10 < times.len() * 6,
        "{} keys of {}: {r}",
        c.times.len(),
        times.len()
    );
}

#[test]
fn a_rotation_too_fast_to_thin_is_rounded_to_16_bit_on_its_own_times() {
    // A rotation swinging 1.5 rad at 1.7 Hz keyed at 30 fps (each key far off its neighbours'
    // chord, so none can go) beside a translation along a straight line on the same times
    // accessor. Placed together, both would keep every key. With `--rotations short` the
    // rotation keeps its keys, rounded to 16-bit, on the input's own times accessor, and the
    // translation, placed alone, needs two.
    let d = dir("rounded_on_own_times");
    let input = d.join("swing.glb");
    let (times, rot) = swing(121);
    let tr: Vec<f32> = times
        .iter()
        .flat_map(|&t| [3.0 + 0.5 * t, 0.25 * t, 0.0])
        .collect();
    spin_moving(&input, times, tr, rot);
    let out = d.join("out.glb");
    let r = check_round_trip(&input, &out, &["--rotations", "short"], 4.0);
    let a = &r["animations"][0];
    // 121 times, translations and rotations as floats; then the times, the rotations as
    // 16-bit, and two translation keys with their times.
    assert_eq!(a["bytes_before"], 121 * (4 + 12 + 16), "{r}");
    assert_eq!(a["bytes_after"], 121 * (4 + 8) + 2 * (4 + 12), "{r}");
    assert_eq!(a["keys_after"], 121 + 2, "{r}");
    let j = common::glb_parts(&out).0;
    let anim = &j["animations"][0];
    let sampler_of = |path: &str| {
        let c = anim["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["target"]["path"] == path)
            .unwrap();
        anim["samplers"][c["sampler"].as_u64().unwrap() as usize].clone()
    };
    let q = sampler_of("rotation");
    let values = &j["accessors"][q["output"].as_u64().unwrap() as usize];
    assert_eq!(values["componentType"], 5122);
    assert_eq!(values["normalized"], true);
    assert_eq!(values["count"], 121);
    // The rotation's times are the input's, bit for bit.
    let (ji, bi) = common::glb_parts(&input);
    let (jo, bo) = common::glb_parts(&out);
    let floats = |j: &Value, b: &[u8], acc: u64| -> Vec<u32> {
        let a = &j["accessors"][acc as usize];
        let v = &j["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let off = (v["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0))
            as usize;
        (0..a["count"].as_u64().unwrap() as usize)
            .map(|i| u32::from_le_bytes(b[off + 4 * i..off + 4 * i + 4].try_into().unwrap()))
            .collect()
    };
    assert_eq!(
        floats(&jo, &bo, q["input"].as_u64().unwrap()),
        floats(&ji, &bi, 1)
    );
    let said = a["kept"].to_string();
    assert!(!said.contains("spin.rotation"), "{said}");
}

#[test]
fn a_child_takes_the_tolerance_its_kept_parent_leaves() {
    // A parent whose rotation is too fast to thin (kept exactly: it adds no error) and a child
    // turning smoothly at 240 fps. The chain shares the tolerance (half each) at first; the
    // parent leaving its half unused, the child is re-keyed within all of it, as it is where
    // the parent does not move at all.
    let d = dir("slack");
    let spin_times: Vec<f32> = (0..=480).map(|i| i as f32 / 240.0).collect();
    let spin: Vec<f32> = spin_times
        .iter()
        .flat_map(|&t| {
            let t = f64::from(t);
            quat_z(120.0 * t + 40.0 * (2.0 * t).sin())
        })
        .collect();
    let (base_times, base) = swing(61);
    let both = d.join("both.glb");
    hand_made(
        &both,
        json!([{"sampler": 0, "target": {"node": 1, "path": "rotation"}},
               {"sampler": 1, "target": {"node": 0, "path": "rotation"}}]),
        json!([{"input": 1, "output": 2, "interpolation": "LINEAR"},
               {"input": 3, "output": 4, "interpolation": "LINEAR"}]),
        &[
            (spin_times.clone(), "SCALAR", true),
            (spin.clone(), "VEC4", false),
            (base_times, "SCALAR", true),
            (base, "VEC4", false),
        ],
    );
    let alone = d.join("alone.glb");
    spin_turning(&alone, spin_times, spin);
    let tol = 1e-3;
    let spin_of = |r: &Value| {
        r["animations"][0]["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|n| n["name"] == "spin")
            .cloned()
            .unwrap()
    };
    let r = reduce(&both, &d.join("both_out.glb"), &["--tolerance", "1e-3"]);
    assert_eq!(r["within_tolerance"], true, "{r}");
    let v = ok(&against_at(&d.join("both_out.glb"), &both, "1e-3"));
    assert_eq!(v["outcome"], "within", "{v}");
    let e = played_distance(&both, &d.join("both_out.glb"), 2.0);
    assert!(e <= tol * (1.0 + 1e-6), "played {e}: {r}");
    let said = r["animations"][0]["kept"].to_string();
    assert!(
        said.contains("base.rotation (new keys would not be smaller"),
        "{said}"
    );
    let (with_parent, by_itself) = (
        spin_of(&r),
        spin_of(&reduce(
            &alone,
            &d.join("alone_out.glb"),
            &["--tolerance", "1e-3"],
        )),
    );
    let certified = with_parent["certified_error"].as_f64().unwrap();
    assert!(certified > 0.5 * tol && certified <= tol, "{with_parent}");
    let keys = |n: &Value| n["keys_after"].as_i64().unwrap();
    assert!(
        (keys(&with_parent) - keys(&by_itself)).abs() <= 2,
        "{with_parent} {by_itself}"
    );
}

#[test]
fn rotations_whose_keys_another_channel_reads_stay_as_they_are() {
    // Two nodes' rotations read one sampler's accessors (keys too fast to thin): rounding one
    // of them to 16-bit would free nothing, so both stay, and the round trip is exact.
    let d = dir("shared_rotation");
    let input = d.join("shared.glb");
    let (times, rot) = swing(61);
    hand_made(
        &input,
        json!([{"sampler": 0, "target": {"node": 1, "path": "rotation"}},
               {"sampler": 1, "target": {"node": 0, "path": "rotation"}}]),
        json!([{"input": 1, "output": 2, "interpolation": "LINEAR"},
               {"input": 1, "output": 2, "interpolation": "LINEAR"}]),
        &[(times, "SCALAR", true), (rot, "VEC4", false)],
    );
    let out = d.join("out.glb");
    let r = check_round_trip(&input, &out, &["--rotations", "short"], 2.0);
    let a = &r["animations"][0];
    assert_eq!(a["bytes_after"], a["bytes_before"], "{r}");
    assert_eq!(a["certified_error"].as_f64().unwrap(), 0.0, "{r}");
}

#[test]
fn a_rotation_beside_a_translation_that_cannot_be_thinned_is_re_keyed_alone() {
    // A translation round a circle keyed at 30 fps, each key four tolerances off its
    // neighbours' chord (no key can go, straddled or not), and on the same times accessor a
    // slow swing about z that few keys play. Keys for both on one set of times would keep
    // every key of the circle, so nothing would be re-keyed; the rotation placed alone, the
    // translation kept exactly, frees most of the rotation's bytes.
    let d = dir("rotation_alone");
    let input = d.join("circle_swing.glb");
    let (times, tr, depth) = circle();
    let rot: Vec<f32> = times
        .iter()
        .flat_map(|&t| {
            quat_z((0.5 * (0.4 * std::f64::consts::PI * f64::from(t)).sin()).to_degrees())
        })
        .collect();
    spin_moving(&input, times.clone(), tr.clone(), rot);
    let tolerance = depth / 4.0;
    let tol = format!("{tolerance:e}");
    let out = d.join("out.glb");
    let r = reduce(&input, &out, &["--tolerance", &tol]);
    assert_eq!(r["within_tolerance"], true, "{r}");
    let v = ok(&against_at(&out, &input, &tol));
    assert_eq!(v["outcome"], "within", "{v}");
    let e = played_distance(&input, &out, 6.0);
    assert!(
        e <= tolerance * (1.0 + 1e-6),
        "played {e} beyond {tolerance}: {r}"
    );
    let a = &r["animations"][0];
    let c = read(&out);
    let keys = |path: &str| {
        c.channels
            .iter()
            .find(|c| c.path == path)
            .map(|c| c.times.len())
            .unwrap()
    };
    let (kt, kr) = (keys("Translation"), keys("Rotation"));
    assert_eq!(kt, 181, "{r}");
    assert!(kr * 3 < 181, "{kr} rotation keys: {r}");
    assert_eq!(a["keys_after"], 181 + kr as u64, "{r}");
    // The summary says why the translation stays, and nothing of the rotation staying.
    let said = a["kept"].to_string();
    assert!(
        said.contains("spin.translation (its own keys kept, exactly"),
        "{said}"
    );
    assert!(!said.contains("spin.rotation"), "{said}");
    // The times and translations stay; the rotation's keys are new, with their own times.
    assert_eq!(a["bytes_before"], 181 * (4 + 12 + 16), "{r}");
    assert_eq!(
        a["bytes_after"],
        181 * (4 + 12) + kr as u64 * (4 + 16),
        "{r}"
    );
    // The translation plays the input's own keys, bit for bit.
    let (ji, bi) = common::glb_parts(&input);
    let (jo, bo) = common::glb_parts(&out);
    let anim = &jo["animations"][0];
    let c = anim["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["target"]["path"] == "translation")
        .unwrap();
    let s = &anim["samplers"][c["sampler"].as_u64().unwrap() as usize];
    let bytes = |j: &Value, b: &[u8], acc: u64| -> Vec<u8> {
        let a = &j["accessors"][acc as usize];
        let v = &j["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let off = (v["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0))
            as usize;
        b[off..off + 12 * a["count"].as_u64().unwrap() as usize].to_vec()
    };
    assert_eq!(
        bytes(&jo, &bo, s["output"].as_u64().unwrap()),
        bytes(&ji, &bi, 2)
    );
}

#[test]
fn key_times_with_nan_are_refused_or_flagged_never_a_panic() {
    // Found by fuzzing reduce then `verify --against`: a NaN key time passed the check that
    // times increase (every comparison with NaN is false) and the playback's search then
    // underflowed. `reduce` refuses it with its place; `verify --against` says the problem.
    let d = dir("nan_time");
    let input = d.join("nan_time.glb");
    let (mut times, rot) = swing(31);
    times[7] = f32::NAN;
    spin_turning(&input, times, rot);
    let out = d.join("out.glb");
    let o = bin()
        .arg("reduce")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("channels[0]: key 7: the time is NaN, not a finite number"),
        "{e}"
    );
    assert!(!out.exists());
    let o = bin()
        .arg("verify")
        .arg(&input)
        .arg("--against")
        .arg(&input)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!text.contains("panicked"), "{text}");
    assert!(matches!(o.status.code(), Some(1 | 2)), "{text}");
}

#[test]
fn a_rotation_too_fast_to_thin_is_rounded_at_its_own_keys_and_said_so_truly() {
    // A turn about z whose speed flips at every key by 2 degrees: at the box's reach of 2, each
    // key is some 0.03 off its neighbours' arc, far beyond the tolerance, so no key can go; its
    // 16-bit rounding (about 1e-4 at that reach) fits. The rotation keeps its 31 keys, rounded,
    // on the input's times; nothing said of it claims it stays as floats or as it was.
    let d = dir("short-own-keys");
    let input = d.join("in.glb");
    let times: Vec<f32> = (0..31).map(|i| i as f32 / 10.0).collect();
    let rot: Vec<f32> = (0..31)
        .flat_map(|i| quat_z(10.0 * f64::from(i) + if i % 2 == 0 { -1.0 } else { 1.0 }))
        .collect();
    spin_turning(&input, times, rot);
    let out = d.join("out.glb");
    let r = reduce(
        &input,
        &out,
        &["--rotations", "short", "--tolerance", "1e-3"],
    );
    let a = &r["animations"][0];
    assert_eq!(a["keys_after"], 31, "{a}");
    // The times stay (4 bytes a key), the values become 8 bytes a key instead of 16.
    assert_eq!(a["bytes_before"], 31 * (4 + 16), "{a}");
    assert_eq!(a["bytes_after"], 31 * (4 + 8), "{a}");
    let said = a["kept"].to_string();
    assert!(!said.contains("spin.rotation as floats"), "{said}");
    assert!(
        !said.contains("spin.rotation (new keys would not"),
        "{said}"
    );
    let j = common::glb_parts(&out).0;
    let shorts = j["accessors"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|acc| acc["type"] == "VEC4")
        .all(|acc| acc["componentType"] == 5122 && acc["normalized"] == true);
    assert!(shorts, "{j}");
    let v = ok(&against_at(&out, &input, "1e-3"));
    assert_eq!(v["outcome"], "within", "{v}");
    assert!(played_distance(&input, &out, 3.0) <= 1e-3);
}

#[test]
fn verify_against_does_not_count_f64_rounding_far_from_the_origin_as_deviation() {
    // Found by the reduce fuzz target: a translation jumping between keys, three of them some
    // 1e13 to 1e28 from the origin (kept exactly, as no key of it can go), beside a swing
    // re-keyed within the tolerance. Positions that far out round to 1/128 and more in f64,
    // so the sampled comparison once saw the rounding of two rotated corners as a deviation
    // far beyond the tolerance and the certified bound.
    let d = dir("far-from-origin");
    let input = d.join("in.glb");
    let times: Vec<f32> = (0..181).map(|i| i as f32 / 30.0).collect();
    let tr: Vec<f32> = (0..181)
        .flat_map(|i| {
            let a = f64::from(i) * 0.7;
            if (27..=29).contains(&i) {
                [1.9e28, 4.5e13, 0.0]
            } else {
                [a.cos() as f32, a.sin() as f32, 0.0]
            }
        })
        .collect();
    let rot: Vec<f32> = times
        .iter()
        .flat_map(|&t| quat_z(20.0 * (0.4 * std::f64::consts::PI * f64::from(t)).sin()))
        .collect();
    spin_moving(&input, times, tr, rot);
    let out = d.join("out.glb");
    let r = reduce(
        &input,
        &out,
        &["--interpolation", "cubic", "--tolerance", "3e-4"],
    );
    assert_eq!(r["within_tolerance"], true, "{r}");
    let v = ok(&against_at(&out, &input, "3e-4"));
    assert_eq!(v["outcome"], "within", "{v}");
    let sampled = v["max_error"].as_f64().unwrap();
    let certified = v["certified_error"].as_f64().unwrap();
    assert!(sampled <= certified && certified <= 3e-4, "{v}");
}

#[test]
fn each_node_s_sampled_deviation_is_at_most_its_certified_bound() {
    // A node's `max_error` is the deviation at the certificate's own samples of the file as
    // written (it was the planner's figure, and on this rig came out at 8.3e-7 for a node
    // certified 0). A sample of a deviation is never above a bound on it.
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/animations/rig.glb");
    let d = dir("node-sampled");
    for extra in [
        &[][..],
        &["--interpolation", "cubic"],
        &["--rotations", "short"],
    ] {
        let out = d.join("out.glb");
        let r = reduce(&input, &out, extra);
        let nodes = r["animations"][0]["nodes"].as_array().unwrap();
        assert!(!nodes.is_empty(), "{r}");
        for n in nodes {
            let (m, c) = (
                n["max_error"].as_f64().unwrap(),
                n["certified_error"].as_f64().unwrap(),
            );
            assert!((0.0..=c).contains(&m), "{extra:?}: {n}");
        }
    }
}

#[test]
fn channels_holding_one_value_certify_zero_however_many_keys_hold_it() {
    // Found by the reduce fuzz target: Blender's three-joint nod with one translation key of
    // the head 3e34 from its parent (fuzz/seeds/reduce/fuzz_far_child.glb).
    // - The neck's channels hold one value; reduce wrote them as 2 keys where the input has 24.
    //   Compared key by key, the f64 rounding of interpolating that one value, times the 3e34
    //   reach, was certified as 3.3e18. One value held by both plays alike and bounds 0,
    //   however many keys hold it.
    // - In `fuzz_far_child_turn.glb` the spine also turns by 1.9e-34 rad at some keys, which
    //   moves the far head by 5.8. The acos of a dot of 1 in f64 said no turn, so the channel
    //   was held still, certified 7.0 and every round of re-keying tried the same. The turn is
    //   now measured from the vector part, and the spine keeps its keys.
    // - In `fuzz_far_child_rounds.glb` (a longer fuzz run) keys of the neck certified 2.7e27,
    //   and each round of settling chose the same keys made at another share for their
    //   planned bound, until the rounds ran out: beyond. Keys certified beyond the tolerance on
    //   their own now take that bound in every choice that wrote them.
    // - In `fuzz_far_scale_rounding.glb` the spine's scale reaches 2.1e37 and the neck's
    //   translation 1.5e37. The neck's rotation holds one value (certified 0, rightly), but
    //   slerped over 2 keys instead of 24 it rounds 1 unit in the last place apart, which the
    //   world transforms' entries of 1e32 made a sampled deviation of 7.2e16: verify --against
    //   said FAILED at a certified 0. Where the terms of a position cancel, f64 rounding is
    //   now measured against their sizes, not against the position's.
    for name in [
        "fuzz_far_child.glb",
        "fuzz_far_child_turn.glb",
        "fuzz_far_child_rounds.glb",
        "fuzz_far_scale_rounding.glb",
    ] {
        let input = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fuzz/seeds/reduce")
            .join(name);
        let d = dir("held-values");
        let out = d.join(name);
        let r = reduce(&input, &out, &[]);
        assert_eq!(r["within_tolerance"], true, "{name}: {r}");
        let t = r["tolerance"].as_f64().unwrap();
        let said = r["animations"][0]["certified_error"].as_f64().unwrap();
        let v = ok(&against_with(&out, &input, &[]));
        assert_eq!(v["outcome"], "within", "{name}: {v}");
        let certified = v["certified_error"].as_f64().unwrap();
        let sampled = v["max_error"].as_f64().unwrap();
        assert_eq!(certified, said, "{name}: {v}");
        assert!(sampled <= certified && certified <= t, "{name}: {v}");
        // The input against itself, and the output against itself, bound 0.
        for f in [&input, &out] {
            let v = ok(&against_with(f, f, &[]));
            assert_eq!(v["certified_error"].as_f64().unwrap(), 0.0, "{name}: {v}");
        }
    }
}

#[test]
fn a_channel_f32_keys_cannot_re_key_keeps_its_own_and_the_rest_is_re_keyed() {
    // A translation 1e5 from the origin at its first key, where f32 values are 7.8e-3 apart,
    // far beyond the tolerance: no new CUBICSPLINE key can meet it there. Its own keys play it
    // exactly, so it stays as it is and the rotation beside it is re-keyed (the whole file was
    // once refused, exit 2, for that one channel).
    let d = dir("f32-coarse");
    let times: Vec<f32> = (0..181).map(|i| i as f32 / 30.0).collect();
    let rot: Vec<f32> = times
        .iter()
        .flat_map(|&t| quat_z(20.0 * (0.4 * std::f64::consts::PI * f64::from(t)).sin()))
        .collect();
    let tr: Vec<f32> = (0..181)
        .flat_map(|i| {
            let a = f64::from(i) * 0.05;
            if i == 0 {
                [1e5, 0.0, 0.0]
            } else {
                [a.cos() as f32, a.sin() as f32, 0.0]
            }
        })
        .collect();
    let both = d.join("both.glb");
    spin_moving(&both, times.clone(), tr.clone(), rot);
    let alone = d.join("alone.glb");
    hand_made(
        &alone,
        json!([{"sampler": 0, "target": {"node": 1, "path": "translation"}}]),
        json!([{"input": 1, "output": 2, "interpolation": "LINEAR"}]),
        &[(times, "SCALAR", true), (tr.clone(), "VEC3", false)],
    );
    let stored: Vec<Vec<f64>> = tr
        .chunks(3)
        .map(|c| c.iter().map(|&x| f64::from(x)).collect())
        .collect();
    for (input, re_keyed) in [(&both, true), (&alone, false)] {
        let out = d.join("out.glb");
        let r = reduce(
            input,
            &out,
            &["--interpolation", "cubic", "--tolerance", "3e-4"],
        );
        assert_eq!(r["within_tolerance"], true, "{r}");
        let s = read(&out);
        let t = s.channels.iter().find(|c| c.path == "Translation").unwrap();
        assert_eq!((t.interp.as_str(), &t.values), ("Linear", &stored), "{r}");
        let rotation = s.channels.iter().find(|c| c.path == "Rotation");
        if re_keyed {
            let q = rotation.unwrap();
            assert!(q.interp == "CubicSpline" && q.times.len() < 181, "{r}");
        }
        // Why, beside a rotation re-keyed alone too.
        let kept = r["animations"][0]["kept"].to_string();
        assert!(
            kept.contains("spin.translation (its own keys kept, exactly: the tolerance")
                && kept.contains("cannot be met"),
            "{r}"
        );
        let v = ok(&against_at(&out, input, "3e-4"));
        assert_eq!(v["outcome"], "within", "{v}");
        let e = played_distance(input, &out, 6.0);
        assert!(e <= 3e-4, "played {e}: {r}");
    }
}

#[test]
fn with_blender_s_player_rotation_keys_it_plays_too_far_off_are_re_keyed() {
    // A swing keyed at 30 fps, 1.5 rad at 1.7 Hz: no key can go by the glTF rules, but Blender
    // plays the keys by nlerp, not slerp, 1.3e-3 off at these steps, beyond the tolerance. The
    // rotation gets new keys whatever the bytes, and Blender's playback of them is within the
    // tolerance by `verify --against --player blender` (the keys were once kept, the summary
    // saying 0).
    let d = dir("blender-kept");
    let input = d.join("in.glb");
    let (times, rot) = swing(61);
    spin_turning(&input, times, rot);
    let out = d.join("out.glb");
    let blender = |out: &Path| {
        let o = against_with(out, &input, &["--tolerance", "3e-4", "--player", "blender"]);
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        (o.status.code(), v)
    };
    // The input as Blender plays it is beyond the tolerance.
    let (code, v) = blender(&input);
    assert_eq!(code, Some(1), "{v}");
    assert!(v["certified_error"].as_f64().unwrap() > 1e-3, "{v}");
    let r = reduce(
        &input,
        &out,
        &["--player", "blender", "--tolerance", "3e-4"],
    );
    let a = &r["animations"][0];
    assert!(
        a["keys_after"].as_u64().unwrap() > a["keys_before"].as_u64().unwrap(),
        "{r}"
    );
    assert_eq!(r["within_tolerance"], true, "{r}");
    assert!(
        a["kept"]
            .to_string()
            .contains("spin.rotation re-keyed whatever the bytes"),
        "{r}"
    );
    // More keys than the input's, so a larger file: the note says why.
    assert!(
        r["notes"]
            .to_string()
            .contains("re-keyed whatever the bytes"),
        "{r}"
    );
    let (code, v) = blender(&out);
    assert_eq!(code, Some(0), "{v}");
    let certified = v["certified_error"].as_f64().unwrap();
    assert!(certified <= 3e-4, "{v}");
    assert!(
        a["certified_error"].as_f64().unwrap() >= certified,
        "{r} {v}"
    );
    assert!(a["max_error"].as_f64().unwrap() >= v["max_error"].as_f64().unwrap() * (1.0 - 1e-9));
    // With the glTF rules' player the same keys play exactly.
    let r = reduce(&input, &out, &["--tolerance", "3e-4"]);
    assert_eq!(r["within_tolerance"], true, "{r}");
    assert_eq!(r["animations"][0]["certified_error"], 0.0, "{r}");
}

#[test]
fn a_vertex_view_whose_stride_is_shorter_than_its_elements_is_refused() {
    // Found by fuzzing reduce: gltfpack's quantized teapot with a POSITION view's byteStride
    // cut to 4 (its elements are 6 bytes), on which the gltf crate's reader panicked. Elements
    // that overlap are no data any reader takes (the validator refuses the file): every
    // command refuses it, naming the accessor and the view, and writes nothing.
    let d = dir("short-stride");
    let input =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/bad/short_stride_positions.glb");
    let out = d.join("out.glb");
    let copy = d.join("copy.glb");
    std::fs::copy(&input, &copy).unwrap();
    for args in [
        vec!["info".to_string(), input.display().to_string()],
        vec![
            "reduce".into(),
            input.display().to_string(),
            "-o".into(),
            out.display().to_string(),
        ],
        vec![
            "verify".into(),
            copy.display().to_string(),
            "--against".into(),
            input.display().to_string(),
        ],
    ] {
        let o = bin().args(&args).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert!(e.contains("short_stride_positions.glb"), "{args:?}: {e}");
        assert!(
            e.contains("accessors[5]") && e.contains("bufferViews[1].byteStride is 4"),
            "{args:?}: {e}"
        );
    }
    assert!(!out.exists());
}

/// A scene like bench/reduce.py's long input: `nodes` boxes under one still root, each with
/// its own smooth translation and rotation sampled at 30 fps for `seconds` (LINEAR), at rest
/// in their first frame's pose.
fn flat_scene(path: &Path, nodes: usize, seconds: f64) {
    use std::f64::consts::TAU;
    let frames = (seconds * 30.0) as usize + 1;
    let times: Vec<f32> = (0..frames).map(|i| i as f32 / 30.0).collect();
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors) = (Vec::new(), Vec::new());
    let mut push = |v: &[f32], kind: &str, minmax: Option<(Vec<f32>, Vec<f32>)>| {
        let off = bin.len();
        bin.extend(v.iter().flat_map(|x| x.to_le_bytes()));
        views.push(json!({"buffer": 0, "byteOffset": off, "byteLength": v.len() * 4}));
        let width = [("SCALAR", 1), ("VEC3", 3), ("VEC4", 4)]
            .iter()
            .find(|k| k.0 == kind)
            .unwrap()
            .1;
        let mut a = json!({"bufferView": views.len() - 1, "componentType": 5126,
            "count": v.len() / width, "type": kind});
        if let Some((lo, hi)) = minmax {
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        accessors.push(a);
        accessors.len() - 1
    };
    let bx = [-0.5f32, -0.5, -0.5, 0.5, -0.5, -0.5, 0.5, 0.5, 0.5];
    let pos = push(&bx, "VEC3", Some((vec![-0.5; 3], vec![0.5; 3])));
    let t_acc = push(
        &times,
        "SCALAR",
        Some((vec![0.0], vec![*times.last().unwrap()])),
    );
    let (mut samplers, mut channels) = (Vec::new(), Vec::new());
    let mut node_list = vec![json!({"name": "root", "children": (1..=nodes).collect::<Vec<_>>()})];
    for k in 0..nodes {
        let f = 0.05 + 0.01 * k as f64;
        let (mut tr, mut rot) = (Vec::new(), Vec::<f64>::new());
        for &t in &times {
            let t = f64::from(t);
            tr.extend([
                3.0 * (TAU * f * t).cos() + (k % 10) as f64,
                2.0 * (TAU * 1.3 * f * t).sin(),
                (k / 10) as f64 + 0.5 * (TAU * 0.7 * f * t).sin(),
            ]);
            let ang = TAU * f * t * (1.0 + 0.3 * (0.5 * t).sin());
            let ax = DVec3::new((0.1 * k as f64).sin(), (0.1 * k as f64).cos(), 0.5).normalize();
            let s = (ang / 2.0).sin();
            let q = [ax.x * s, ax.y * s, ax.z * s, (ang / 2.0).cos()];
            let n = rot.len();
            let flip = n >= 4 && (0..4).map(|j| q[j] * rot[n - 4 + j]).sum::<f64>() < 0.0;
            rot.extend(q.map(|c| if flip { -c } else { c }));
        }
        let tr: Vec<f32> = tr.iter().map(|&x| x as f32).collect();
        let rot: Vec<f32> = rot.iter().map(|&x| x as f32).collect();
        let (a_t, a_r) = (push(&tr, "VEC3", None), push(&rot, "VEC4", None));
        samplers.push(json!({"input": t_acc, "output": a_t}));
        samplers.push(json!({"input": t_acc, "output": a_r}));
        channels.push(json!({"sampler": 2 * k, "target": {"node": k + 1, "path": "translation"}}));
        channels.push(json!({"sampler": 2 * k + 1, "target": {"node": k + 1, "path": "rotation"}}));
        node_list.push(json!({"name": format!("part{k}"), "mesh": 0,
            "translation": &tr[0..3], "rotation": &rot[0..4]}));
    }
    let j = json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": node_list,
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
        "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": bin.len()}],
        "animations": [{"name": "long", "samplers": samplers, "channels": channels}],
    });
    std::fs::write(path, common::glb(&j, &bin)).unwrap();
}

#[test]
fn on_independent_chains_no_node_is_starved_where_its_certificate_comes_out_a_little_higher() {
    // Twelve boxes, each alone on its chain below a still root: each may take the whole
    // tolerance. With 16-bit rotations the written file's certificate of some nodes came out
    // a little above the plan's (both bounds, refined apart), and such a node was kept whole
    // ("the tolerance went to the nodes of its chains"), though no other node shares its
    // chain. Now it is re-keyed within a smaller share.
    let d = dir("flat-chains");
    let (input, out) = (d.join("flat.glb"), d.join("out.glb"));
    flat_scene(&input, 12, 20.0);
    for extra in [&["--rotations", "short"][..], &[][..]] {
        let r = reduce(&input, &out, extra);
        let a = &r["animations"][0];
        assert_eq!(r["within_tolerance"], true, "{extra:?}: {r}");
        let kept = a["kept"].to_string();
        assert!(!kept.contains("save more with it"), "{extra:?}: {kept}");
        // Every node is re-keyed (each saves bytes, alone on its chain).
        assert_eq!(a["nodes"].as_array().unwrap().len(), 12, "{extra:?}: {a}");
        let v = against(&out, &input);
        assert_eq!(v["outcome"], "within", "{extra:?}: {v}");
        assert_eq!(
            v["certified_error"], a["certified_error"],
            "{extra:?}: {v} {a}"
        );
        assert!(
            a["bytes_after"].as_u64().unwrap() < a["bytes_before"].as_u64().unwrap() / 2,
            "{extra:?}: {a}"
        );
    }
}

/// Every channel that `r` (reduce's `--json`) says stays as it is, exactly, is the input's:
/// the same interpolation, key times and values, each file read by the gltf crate. Returns
/// how many channels were compared.
fn kept_channels_are_the_input_s(input: &Path, out: &Path, r: &Value) -> usize {
    let doc = gltf::Gltf::from_slice(&std::fs::read(input).unwrap()).unwrap();
    let names: Vec<Option<String>> = doc.nodes().map(|n| n.name().map(str::to_owned)).collect();
    let (a, b) = (read(input), read(out));
    let mut compared = 0;
    for anim in r["animations"].as_array().unwrap() {
        for k in anim["kept"].as_array().unwrap() {
            let k = k.as_str().unwrap();
            if !k.contains("kept, exactly") {
                continue;
            }
            let (node, paths) = k.split(" (").next().unwrap().rsplit_once('.').unwrap();
            let n = names
                .iter()
                .position(|x| x.as_deref() == Some(node))
                .unwrap_or_else(|| panic!("{k}: no node `{node}`"));
            for p in paths.split('+') {
                let path = format!("{}{}", p[..1].to_uppercase(), &p[1..]);
                let of = |s: &Scene| -> Vec<(String, Vec<f64>, Vec<Vec<f64>>)> {
                    s.channels
                        .iter()
                        .filter(|c| c.node == n && c.path == path)
                        .map(|c| (c.interp.clone(), c.times.clone(), c.values.clone()))
                        .collect()
                };
                assert_eq!(of(&a), of(&b), "{}: {k}", out.display());
                compared += of(&a).len();
            }
        }
    }
    compared
}

#[test]
fn channels_said_to_be_kept_exactly_are_the_input_s() {
    // Found by trying the tool on its own cubic bake: with `--interpolation cubic`, the rotation
    // re-keyed alone as CUBICSPLINE was also listed as kept ("new keys would not be smaller"),
    // what its LINEAR placement had said.
    let d = dir("kept-exactly");
    let teapot = fixture("teapot.obj");
    let spec = fixture("paper/fig5.json");
    let cubic = d.join("cubic.glb");
    bake(&teapot, &spec, &cubic, &["--interpolation", "cubic"]);
    let dense = d.join("dense.glb");
    bake(&teapot, &spec, &dense, &["--dense", "--fps", "60"]);
    let rig = fixture("animations/rig.glb");
    let mut compared = 0;
    for input in [&cubic, &dense, &rig] {
        for extra in [
            &["--interpolation", "cubic"][..],
            &["--interpolation", "linear"],
            &["--rotations", "short"],
            &["--interpolation", "cubic", "--rotations", "short"],
        ] {
            let out = d.join("out.glb");
            let r = reduce(input, &out, extra);
            compared += kept_channels_are_the_input_s(input, &out, &r);
        }
    }
    assert!(compared >= 4, "{compared} channels said kept");
}

#[test]
fn an_output_that_carries_the_input_s_images_says_why_it_is_larger() {
    // Found by trying the tool: a .gltf whose texture is a file beside it, nothing to re-key.
    // The output's buffer carries the image, whose buffer view's JSON makes the output 101
    // bytes larger than the input with its files; a note says so (`larger_says_why`, in
    // `reduce`, checks every output of this suite).
    let d = dir("images-larger");
    for f in ["hierarchy.gltf", "hierarchy.bin", "hierarchy.png"] {
        std::fs::copy(fixture(f), d.join(f)).unwrap();
    }
    let input = d.join("hierarchy.gltf");
    let r = reduce(&input, &d.join("out.gltf"), &[]);
    let notes = r["notes"].to_string();
    assert!(notes.contains("images the input refers to"), "{r}");
    // As a GLB it is smaller: no note.
    let r = reduce(&input, &d.join("out.glb"), &[]);
    assert_eq!(r["notes"], json!([]), "{r}");
}

#[test]
fn rotations_the_input_stores_as_integers_point_to_16_bit_keys() {
    // Found by a new-user trial: gltfpack's file stores its rotations as 16-bit integers, so
    // new float keys (4 bytes a component) save little or nothing, and `reduce` keeps them;
    // a note says which option writes new ones 16-bit. Files with float rotations get no such
    // note.
    let d = dir("integer-rotations");
    let r = reduce(
        &fixture("rigs/walk24_gltfpack_af0.glb"),
        &d.join("float.glb"),
        &[],
    );
    let notes = r["notes"].to_string();
    assert!(
        notes.contains("normalized integers") && notes.contains("--rotations short"),
        "{r}"
    );
    let r = reduce(&fixture("animations/rig.glb"), &d.join("rig.glb"), &[]);
    assert!(
        !r["notes"].to_string().contains("normalized integers"),
        "{r}"
    );
}

#[test]
fn the_summary_counts_one_node_and_one_group_in_the_singular() {
    // Found by a new-user trial: "1 channel groups kept as they are".
    let d = dir("singular");
    let text = summary_text(&fixture("animations/rig.glb"), &d.join("out.glb"));
    assert!(
        text.contains("3 nodes re-keyed, 1 channel group kept as it is"),
        "{text}"
    );
}

#[test]
fn still_channels_removed_are_counted_as_a_reader_of_the_files_counts_them() {
    // Found by a new-user trial: rig.glb's summary read "0 CUBICSPLINE and 0 LINEAR written,
    // 1 kept" beside "3 nodes re-keyed", and `--interpolation cubic` said nothing of why.
    let d = dir("removed");
    let channels = |p: &Path| {
        let (json, _) = common::glb_parts(p);
        json["animations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["channels"].as_array().unwrap().len())
            .collect::<Vec<_>>()
    };
    for (name, removed) in [("animations/rig.glb", 8), ("rigs/walk24.glb", 67)] {
        let out = d.join("out.glb");
        let r = reduce(&fixture(name), &out, &[]);
        let (before, after) = (channels(&fixture(name)), channels(&out));
        for (a, report) in r["animations"].as_array().unwrap().iter().enumerate() {
            let n = report["channels_removed"].as_u64().unwrap() as usize;
            assert_eq!(n, before[a] - after[a], "{name}: {report}");
            assert_eq!(n, removed, "{name}: {report}");
        }
        let text = summary_text(&fixture(name), &out);
        assert!(
            text.contains(&format!(
                "{removed} still channels removed: their nodes keep their own values"
            )),
            "{text}"
        );
    }
    let r = reduce(
        &fixture("animations/rig.glb"),
        &d.join("cubic.glb"),
        &["--interpolation", "cubic"],
    );
    let s = &r["animations"][0]["samplers"];
    assert_eq!(
        (s["cubicspline"].as_u64(), s["linear"].as_u64()),
        (Some(0), Some(0)),
        "{r}"
    );
    assert!(
        r["notes"]
            .to_string()
            .contains("no channel is given new keys (8 still channels are removed"),
        "{r}"
    );
}

#[test]
fn a_gltf_written_larger_with_no_new_keys_says_why_and_counts_both_files() {
    // Found by a new-user trial: int8_rotation.gltf (its buffer a data URI, its JSON indented
    // by one space) comes out 64 bytes larger with nothing re-keyed, and the note blamed "the
    // JSON of the accessors written"; each file's line repeated the input's size.
    let d = dir("larger_gltf");
    let out = d.join("out.gltf");
    let text = summary_text(&fixture("animations/int8_rotation.gltf"), &out);
    let size = |p: &Path| std::fs::metadata(p).unwrap().len();
    let (gltf, bin_file) = (size(&out), size(&d.join("out.bin")));
    let input = size(&fixture("animations/int8_rotation.gltf"));
    assert!(gltf + bin_file > input, "{text}");
    assert!(
        text.contains("samplers: 0 CUBICSPLINE and 0 LINEAR written"),
        "{text}"
    );
    assert!(text.contains("no keys are written anew"), "{text}");
    assert!(
        !text.contains("the JSON of the accessors written"),
        "{text}"
    );
    let wrote = format!(
        "wrote {} ({bin_file} bytes) and {} ({gltf} bytes): {} bytes; the input {input} bytes",
        d.join("out.bin").display(),
        out.display(),
        gltf + bin_file
    );
    assert!(text.contains(&wrote), "{text}\n{wrote}");
}
