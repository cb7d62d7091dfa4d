//! The files that production pipelines carry (issue #11), written here as small documents:
//! quantized positions, morph targets, instancing, skins, required extensions, scenes, names and
//! existing animations. Each bound is checked against a second route to the same number: the
//! same geometry written plainly (floats, separate nodes, the mesh as the joint's child) must
//! give the same tolerance and the same errors. The suite in `tests/realworld/` does the same
//! with files that gltfpack, glTF-Transform and Blender wrote, played by three.js.

#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{json, Value};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ratmotion"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ratmotion-rw-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A glTF document under construction: its JSON and one binary buffer.
struct Doc {
    json: Value,
    bin: Vec<u8>,
}

impl Doc {
    fn new() -> Doc {
        Doc {
            json: json!({
                "asset": {"version": "2.0"},
                "scene": 0,
                "scenes": [{"nodes": []}],
                "nodes": [],
                "meshes": [],
                "accessors": [],
                "bufferViews": [],
            }),
            bin: Vec::new(),
        }
    }

    fn push(&mut self, key: &str, v: Value) -> usize {
        let a = self.json[key].as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    }

    /// An accessor over `bytes` (padded to 4), with the given fields.
    fn accessor(&mut self, bytes: &[u8], fields: Value) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let view = self.push(
            "bufferViews",
            json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}),
        );
        self.bin.extend_from_slice(bytes);
        let mut acc = fields;
        acc["bufferView"] = json!(view);
        self.push("accessors", acc)
    }

    fn vec3_f32(&mut self, points: &[[f64; 3]]) -> usize {
        let bytes: Vec<u8> = points
            .iter()
            .flat_map(|p| p.iter().flat_map(|&x| (x as f32).to_le_bytes()))
            .collect();
        let (lo, hi) = bounds(points);
        self.accessor(
            &bytes,
            json!({"componentType": 5126, "count": points.len(), "type": "VEC3",
                   "min": lo, "max": hi}),
        )
    }

    fn floats(&mut self, values: &[f32], kind: &str, min_max: bool) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        let width = match kind {
            "SCALAR" => 1,
            "VEC3" => 3,
            "VEC4" => 4,
            _ => 16,
        };
        let mut f = json!({"componentType": 5126, "count": values.len() / width, "type": kind});
        if min_max {
            let lo = values.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            f["min"] = json!([lo]);
            f["max"] = json!([hi]);
        }
        self.accessor(&bytes, f)
    }

    /// A triangle-list mesh (no indices) whose POSITION is accessor `pos`.
    fn mesh(&mut self, pos: usize, extra: Value) -> usize {
        let mut prim = json!({"attributes": {"POSITION": pos}});
        if let Value::Object(m) = extra {
            for (k, v) in m {
                prim[k] = v;
            }
        }
        self.push("meshes", json!({"primitives": [prim]}))
    }

    fn node(&mut self, v: Value) -> usize {
        self.push("nodes", v)
    }

    fn root(&mut self, node: usize) {
        self.json["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!(node));
    }

    fn write_glb(&mut self, path: &Path) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.json["buffers"] = json!([{"byteLength": self.bin.len()}]);
        for key in ["meshes", "accessors", "bufferViews"] {
            if self.json[key].as_array().is_some_and(|a| a.is_empty()) {
                self.json.as_object_mut().unwrap().remove(key);
            }
        }
        std::fs::write(path, common::glb(&self.json, &self.bin)).unwrap();
    }
}

fn bounds(points: &[[f64; 3]]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k] as f32);
            hi[k] = hi[k].max(p[k] as f32);
        }
    }
    (lo, hi)
}

/// Two triangles spanning a lopsided box: [-1, 3] x [0, 2] x [-0.5, 0.5].
fn shape() -> Vec<[f64; 3]> {
    vec![
        [-1.0, 0.0, -0.5],
        [3.0, 0.0, -0.5],
        [3.0, 2.0, 0.5],
        [-1.0, 0.0, 0.5],
        [3.0, 2.0, -0.5],
        [-1.0, 2.0, 0.5],
    ]
}

/// A quick turn and a slide, on the whole model or on `target`.
fn spec(dir: &Path, name: &str, target: Option<&str>) -> PathBuf {
    let mut m = json!({
        "name": "turn",
        "kind": "bezier",
        "duration": 1.0,
        "poses": [
            {"translation": [0, 0, 0]},
            {"translation": [1, 0.5, 0], "rotation": {"axis": [0, 0, 1], "angle_deg": 70}},
            {"translation": [2, 0, 1], "rotation": {"axis": [1, 1, 0], "angle_deg": 140}}
        ]
    });
    if let Some(t) = target {
        m["target"] = json!(t);
    }
    let path = dir.join(format!("{name}.json"));
    std::fs::write(
        &path,
        serde_json::to_string(&json!({"motions": [m]})).unwrap(),
    )
    .unwrap();
    path
}

fn run(args: &[&Path]) -> Output {
    bin().args(args).output().unwrap()
}

/// `bake INPUT --motion SPEC -o OUT --json` (and `verify`), parsed; panics unless both pass.
fn bake_ok(dir: &Path, input: &Path, spec: &Path, extra: &[&str]) -> (Value, Value, PathBuf) {
    let out = dir.join(format!(
        "{}_out.glb",
        input.file_stem().unwrap().to_string_lossy()
    ));
    let o = bin()
        .arg("bake")
        .arg(input)
        .arg("--motion")
        .arg(spec)
        .arg("-o")
        .arg(&out)
        .arg("--json")
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "bake {}: {}",
        input.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let report: Value = serde_json::from_slice(&o.stdout).unwrap();
    let v = bin()
        .arg("verify")
        .arg(&out)
        .arg("--motion")
        .arg(spec)
        .arg("--input")
        .arg(input)
        .arg("--json")
        .args(
            extra
                .iter()
                .filter(|a| a.starts_with("--player") || **a == "gltf"),
        )
        .output()
        .unwrap();
    assert!(
        v.status.success(),
        "verify {}: {}{}",
        out.display(),
        String::from_utf8_lossy(&v.stdout),
        String::from_utf8_lossy(&v.stderr)
    );
    let verified: Value = serde_json::from_slice(&v.stdout).unwrap();
    // The certified bound holds the bake within the tolerance, and verify finds it so too.
    let tol = report["tolerance"].as_f64().unwrap();
    assert!(
        report["certified_error"].as_f64().unwrap() <= tol,
        "{report}"
    );
    assert!(report["certified_error"].as_f64() >= report["max_error"].as_f64());
    assert_eq!(verified["outcome"], "within", "{verified}");
    assert!(verified["certified_error"].as_f64() >= verified["max_error"].as_f64());
    (report, verified, out)
}

fn refused(dir: &Path, input: &Path, spec: &Path) -> String {
    let out = dir.join("refused.glb");
    let o = bin()
        .arg("bake")
        .arg(input)
        .arg("--motion")
        .arg(spec)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.exists(), "a refused bake wrote {}", out.display());
    let e = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(e.lines().count(), 1, "{e}");
    e
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

fn channel_error(report: &Value) -> f64 {
    report["channels"][0]["max_error"].as_f64().unwrap()
}

fn bound_names(report: &Value) -> Vec<String> {
    report["bound"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_str().unwrap().to_string())
        .collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

fn read_glb_json(path: &Path) -> Value {
    common::glb_parts(path).0
}

#[test]
fn quantized_positions_bound_as_the_floats_they_stand_for() {
    let dir = temp_dir("quantized");
    let points = shape();
    // Plain floats, the node unscaled.
    let mut plain = Doc::new();
    let pos = plain.vec3_f32(&points);
    let mesh = plain.mesh(pos, json!({}));
    let n = plain.node(json!({"name": "part", "mesh": mesh}));
    plain.root(n);
    let plain_path = dir.join("plain.glb");
    plain.write_glb(&plain_path);
    // The same as normalized u16 in [0, 1]^3: the node's scale and translation restore it, as
    // gltfpack writes it. Every corner of the shape is exact in u16 (0 and 65535).
    let (lo, hi) = bounds(&points);
    let mut q = Doc::new();
    let mut bytes = Vec::new();
    let mut qmin = [u16::MAX; 3];
    let mut qmax = [0u16; 3];
    for p in &points {
        for k in 0..3 {
            let u = ((p[k] - f64::from(lo[k])) / f64::from(hi[k] - lo[k]) * 65535.0).round() as u16;
            qmin[k] = qmin[k].min(u);
            qmax[k] = qmax[k].max(u);
            bytes.extend_from_slice(&u.to_le_bytes());
        }
        bytes.extend_from_slice(&[0, 0]); // each element padded to 4 bytes
    }
    let pos = q.accessor(
        &bytes,
        json!({"componentType": 5123, "normalized": true, "count": points.len(),
               "type": "VEC3", "min": qmin, "max": qmax}),
    );
    q.json["bufferViews"][0]["byteStride"] = json!(8);
    let mesh = q.mesh(pos, json!({}));
    let scale: Vec<f32> = (0..3).map(|k| hi[k] - lo[k]).collect();
    let n = q.node(json!({"name": "part", "mesh": mesh, "translation": lo, "scale": scale}));
    q.root(n);
    q.json["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
    q.json["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    let q_path = dir.join("quantized.glb");
    q.write_glb(&q_path);

    let s = spec(&dir, "turn", None);
    let (a, _, _) = bake_ok(&dir, &plain_path, &s, &[]);
    let (b, vb, out) = bake_ok(&dir, &q_path, &s, &[]);
    // The diagonal of [-1, 3] x [0, 2] x [-0.5, 0.5] is sqrt(21).
    let tol = 1e-4 * 21f64.sqrt();
    assert!(close(num(&a, "tolerance"), tol, 1e-6), "{a}");
    assert!(close(num(&b, "tolerance"), tol, 1e-6), "{b}");
    assert!(
        close(channel_error(&a), channel_error(&b), 1e-4),
        "{a}\n{b}"
    );
    assert_eq!(a["channels"][0]["keys"], b["channels"][0]["keys"]);
    assert!(num(&vb, "max_error") <= tol, "{vb}");
    // The quantized data and its extension are kept.
    let j = read_glb_json(&out);
    assert_eq!(j["extensionsRequired"], json!(["KHR_mesh_quantization"]));
    assert_eq!(j["accessors"][0]["componentType"], 5123);
    assert_eq!(j["accessors"][0]["normalized"], true);
}

#[test]
fn instances_are_part_of_the_driven_geometry() {
    let dir = temp_dir("instancing");
    let points = shape();
    let offsets = [
        [0.0f32, 0.0, 0.0],
        [6.0, 0.0, 0.0],
        [0.0, -4.0, 3.0],
        [-5.0, 2.0, 1.0],
    ];
    // Four separate nodes.
    let mut plain = Doc::new();
    let pos = plain.vec3_f32(&points);
    let mesh = plain.mesh(pos, json!({}));
    let group = plain.node(json!({"name": "crowd", "children": []}));
    for (i, o) in offsets.iter().enumerate() {
        let n = plain.node(json!({"name": format!("member{i}"), "mesh": mesh, "translation": o}));
        plain.json["nodes"][group]["children"]
            .as_array_mut()
            .unwrap()
            .push(json!(n));
    }
    plain.root(group);
    let plain_path = dir.join("plain.glb");
    plain.write_glb(&plain_path);
    // One node with EXT_mesh_gpu_instancing.
    let mut inst = Doc::new();
    let pos = inst.vec3_f32(&points);
    let mesh = inst.mesh(pos, json!({}));
    let flat: Vec<f32> = offsets.iter().flatten().copied().collect();
    let t = inst.floats(&flat, "VEC3", false);
    let n = inst.node(json!({"name": "crowd", "mesh": mesh,
        "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": t}}}}));
    inst.root(n);
    inst.json["extensionsUsed"] = json!(["EXT_mesh_gpu_instancing"]);
    let inst_path = dir.join("instanced.glb");
    inst.write_glb(&inst_path);

    for target in [None, Some("crowd")] {
        let s = spec(&dir, "turn", target);
        let (a, _, _) = bake_ok(&dir, &plain_path, &s, &[]);
        let (b, vb, _) = bake_ok(&dir, &inst_path, &s, &[]);
        assert!(
            close(num(&a, "tolerance"), num(&b, "tolerance"), 1e-6),
            "{a}\n{b}"
        );
        assert!(
            close(channel_error(&a), channel_error(&b), 1e-4),
            "{a}\n{b}"
        );
        assert!(bound_names(&b).contains(&"instanced".to_string()), "{b}");
        assert!(bound_names(&vb).contains(&"instanced".to_string()), "{vb}");
        // The instances span far more than one mesh: the tolerance says so.
        assert!(num(&b, "tolerance") > 2.0 * 1e-4 * 21f64.sqrt(), "{b}");
    }
}

#[test]
fn morph_targets_grow_the_box_by_their_reach() {
    let dir = temp_dir("morph");
    let points = shape();
    let shift = [4.0, -1.0, 2.0];
    // The plain mesh already displaced by the target at weight 1.
    let moved: Vec<[f64; 3]> = points
        .iter()
        .map(|p| [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]])
        .collect();
    let both: Vec<[f64; 3]> = points.iter().chain(&moved).copied().collect();
    let mut plain = Doc::new();
    let pos = plain.vec3_f32(&both);
    let mesh = plain.mesh(pos, json!({}));
    let n = plain.node(json!({"name": "blob", "mesh": mesh}));
    plain.root(n);
    let plain_path = dir.join("plain.glb");
    plain.write_glb(&plain_path);
    // One target that moves every vertex by `shift`; its weight is animated over [0, 1], so
    // the file reaches both the rest shape and the displaced one.
    let mut m = Doc::new();
    let pos = m.vec3_f32(&points);
    let disp = m.vec3_f32(&vec![shift; points.len()]);
    let mesh = m.mesh(pos, json!({"targets": [{"POSITION": disp}]}));
    m.json["meshes"][mesh]["weights"] = json!([0.0]);
    let n = m.node(json!({"name": "blob", "mesh": mesh}));
    m.root(n);
    let times = m.floats(&[0.0, 1.0], "SCALAR", true);
    let weights = m.floats(&[0.0, 1.0], "SCALAR", false);
    m.json["animations"] = json!([{"name": "Grow",
        "samplers": [{"input": times, "output": weights}],
        "channels": [{"sampler": 0, "target": {"node": n, "path": "weights"}}]}]);
    let m_path = dir.join("morph.glb");
    m.write_glb(&m_path);

    let s = spec(&dir, "turn", Some("blob"));
    let (a, _, _) = bake_ok(&dir, &plain_path, &s, &[]);
    let (b, vb, _) = bake_ok(&dir, &m_path, &s, &[]);
    assert!(
        close(num(&a, "tolerance"), num(&b, "tolerance"), 1e-6),
        "{a}\n{b}"
    );
    assert!(
        close(channel_error(&a), channel_error(&b), 1e-4),
        "{a}\n{b}"
    );
    assert!(bound_names(&b).contains(&"morph".to_string()), "{b}");
    assert!(bound_names(&vb).contains(&"morph".to_string()), "{vb}");
}

/// A joint `bone` (child of `hips`) and a mesh skinned to it with weight 1 everywhere, its
/// inverse bind matrix the inverse of the bone's world transform at bind time (not its rest
/// pose): the same drawing as the mesh placed as the bone's child.
fn skinned_pair(dir: &Path) -> (PathBuf, PathBuf) {
    let points = shape();
    let hips_t = [0.5f32, 1.0, 0.0];
    // hips' inverse bind matrix is at its rest pose; only the bone's differs.
    let bone_t = [0.0f32, 2.0, 1.0];
    let world = [
        hips_t[0] + bone_t[0],
        hips_t[1] + bone_t[1],
        hips_t[2] + bone_t[2],
    ];
    // The skeleton was bound elsewhere than its rest pose: the bone's world translation at
    // bind time is `bound_at`, and the mesh in bind space is the child's points moved there.
    let bound_at = [world[0] + 0.75, world[1] - 0.5, world[2] + 0.25];
    let bind: Vec<[f64; 3]> = points
        .iter()
        .map(|p| {
            [
                p[0] + f64::from(bound_at[0]),
                p[1] + f64::from(bound_at[1]),
                p[2] + f64::from(bound_at[2]),
            ]
        })
        .collect();

    let mut plain = Doc::new();
    let pos = plain.vec3_f32(&points);
    let mesh = plain.mesh(pos, json!({}));
    let part = plain.node(json!({"name": "part", "mesh": mesh}));
    let bone = plain.node(json!({"name": "bone", "translation": bone_t, "children": [part]}));
    let hips = plain.node(json!({"name": "hips", "translation": hips_t, "children": [bone]}));
    plain.root(hips);
    let plain_path = dir.join("plain.glb");
    plain.write_glb(&plain_path);

    let mut s = Doc::new();
    let pos = s.vec3_f32(&bind);
    let joints: Vec<u8> = (0..bind.len()).flat_map(|_| [1u8, 0, 0, 0]).collect();
    let j = s.accessor(
        &joints,
        json!({"componentType": 5121, "count": bind.len(), "type": "VEC4"}),
    );
    let w: Vec<f32> = (0..bind.len())
        .flat_map(|_| [1.0f32, 0.0, 0.0, 0.0])
        .collect();
    let w = s.floats(&w, "VEC4", false);
    let mesh = s.mesh(
        pos,
        json!({"attributes": {"POSITION": pos, "JOINTS_0": j, "WEIGHTS_0": w}}),
    );
    #[rustfmt::skip]
    let ibm: Vec<f32> = [
        // hips: inverse of translate(hips_t); bone: inverse of translate(bound_at). Column-major.
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -hips_t[0], -hips_t[1], -hips_t[2], 1.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -bound_at[0], -bound_at[1], -bound_at[2], 1.0],
    ].concat();
    let ibm = s.floats(&ibm, "MAT4", false);
    let bone = s.node(json!({"name": "bone", "translation": bone_t}));
    let hips = s.node(json!({"name": "hips", "translation": hips_t, "children": [bone]}));
    let body = s.node(json!({"name": "body", "mesh": mesh, "skin": 0}));
    s.json["skins"] =
        json!([{"joints": [hips, bone], "inverseBindMatrices": ibm, "skeleton": hips}]);
    s.root(hips);
    s.root(body);
    let s_path = dir.join("skinned.glb");
    s.write_glb(&s_path);
    (plain_path, s_path)
}

#[test]
fn skinned_vertices_are_bounded_through_their_joints() {
    let dir = temp_dir("skin");
    let (plain_path, s_path) = skinned_pair(&dir);
    for target in ["bone", "hips"] {
        let s = spec(&dir, target, Some(target));
        let (a, _, _) = bake_ok(&dir, &plain_path, &s, &[]);
        let (b, vb, _) = bake_ok(&dir, &s_path, &s, &[]);
        assert_eq!(b["tolerance_basis"], "diagonal", "{b}");
        assert!(
            close(num(&a, "tolerance"), num(&b, "tolerance"), 1e-6),
            "{a}\n{b}"
        );
        assert!(
            close(channel_error(&a), channel_error(&b), 1e-4),
            "{a}\n{b}"
        );
        assert_eq!(bound_names(&b), vec!["skinned".to_string()], "{b}");
        // verify measures the skinned vertices: its error is not zero.
        assert!(num(&vb, "max_error") > 0.0, "{vb}");
        assert!(num(&vb, "max_error") <= num(&b, "tolerance"), "{vb}");
    }
}

#[test]
fn a_skinned_mesh_node_is_refused_as_target_and_stays_a_root_under_a_whole_model_motion() {
    let dir = temp_dir("skin-refuse");
    let (_, s_path) = skinned_pair(&dir);
    let e = refused(&dir, &s_path, &spec(&dir, "body", Some("body")));
    assert!(e.contains("glTF players ignore the transform"), "{e}");
    assert!(e.contains("`hips`"), "{e}");

    let (report, _, out) = bake_ok(&dir, &s_path, &spec(&dir, "whole", None), &[]);
    assert!(
        bound_names(&report).contains(&"skinned".to_string()),
        "{report}"
    );
    let j = read_glb_json(&out);
    let roots = j["scenes"][0]["nodes"].as_array().unwrap().clone();
    let new_root = report["channels"][0]["node"].as_u64().unwrap();
    // The skinned mesh's node (2) is still a root; the new root wraps the skeleton (`hips`, 1).
    assert!(roots.contains(&json!(2)), "{roots:?}");
    assert!(roots.contains(&json!(new_root)), "{roots:?}");
    assert!(!roots.contains(&json!(1)), "{roots:?}");
    assert_eq!(j["nodes"][new_root as usize]["children"], json!([1]));
}

#[test]
fn required_extensions_are_kept_when_they_leave_geometry_alone_and_refused_by_name_otherwise() {
    let dir = temp_dir("extensions");
    let make = |name: &str, ext: &str| {
        let mut d = Doc::new();
        let pos = d.vec3_f32(&shape());
        let mesh = d.mesh(pos, json!({}));
        let n = d.node(json!({"name": "part", "mesh": mesh}));
        d.root(n);
        d.json["extensionsUsed"] = json!([ext]);
        d.json["extensionsRequired"] = json!([ext]);
        let p = dir.join(format!("{name}.glb"));
        d.write_glb(&p);
        p
    };
    let s = spec(&dir, "turn", None);
    let kept = make("texture", "KHR_texture_transform");
    let (_, _, out) = bake_ok(&dir, &kept, &s, &[]);
    assert_eq!(
        read_glb_json(&out)["extensionsRequired"],
        json!(["KHR_texture_transform"])
    );
    let i = run(&[Path::new("info"), &kept]);
    assert!(i.status.success(), "{}", String::from_utf8_lossy(&i.stderr));

    let unknown = make("made_up", "EXT_made_up");
    let e = refused(&dir, &unknown, &s);
    let file = unknown.display().to_string();
    assert!(
        e.starts_with(&format!("ratmotion: error: {file}: EXT_made_up")),
        "{e}"
    );
}

#[test]
fn scenes_names_and_existing_animations() {
    let dir = temp_dir("scenes");
    let s = spec(&dir, "turn", None);

    // No scenes: a whole-model motion is refused; a targeted one is baked.
    let mut d = Doc::new();
    let pos = d.vec3_f32(&shape());
    let mesh = d.mesh(pos, json!({}));
    d.node(json!({"name": "part", "mesh": mesh}));
    let o = d.json.as_object_mut().unwrap();
    o.remove("scene");
    o.remove("scenes");
    let p = dir.join("no_scenes.glb");
    d.write_glb(&p);
    let e = refused(&dir, &p, &s);
    assert!(e.contains("no scene"), "{e}");
    bake_ok(&dir, &p, &spec(&dir, "part", Some("part")), &[]);

    // A root of two scenes: the new root goes into both. A node named `turn` exists: the new
    // root gets another name. A matrix node keeps its rest pose as TRS.
    let mut d = Doc::new();
    let pos = d.vec3_f32(&shape());
    let mesh = d.mesh(pos, json!({}));
    #[rustfmt::skip]
    let m = d.node(json!({"name": "turn", "mesh": mesh, "matrix":
        [0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 5.0, 6.0, 7.0, 1.0]}));
    d.root(m);
    d.json["scenes"] = json!([{"nodes": [m]}, {"name": "again", "nodes": [m]}]);
    let p = dir.join("two_scenes.glb");
    d.write_glb(&p);
    let (report, _, out) = bake_ok(&dir, &p, &s, &[]);
    let j = read_glb_json(&out);
    let root = report["channels"][0]["node"].as_u64().unwrap() as usize;
    assert_eq!(j["nodes"][root]["name"], "turn.1");
    assert_eq!(j["scenes"][0]["nodes"], json!([root]));
    assert_eq!(j["scenes"][1]["nodes"], json!([root]));

    // The same node as a target: its rest pose becomes TRS, equal to the matrix.
    let (_, _, out) = bake_ok(&dir, &p, &spec(&dir, "target", Some("turn")), &[]);
    let n = &read_glb_json(&out)["nodes"][0];
    assert!(n.get("matrix").is_none(), "{n}");
    let t: Vec<f64> = n["translation"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let r: Vec<f64> = n["rotation"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(t, vec![5.0, 6.0, 7.0]);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let want = [0.0, 0.0, h, h];
    let sign = if r[3] < 0.0 { -1.0 } else { 1.0 };
    for k in 0..4 {
        assert!((sign * r[k] - want[k]).abs() < 1e-6, "{r:?}");
    }

    // The output already holds an animation named like the spec: refused.
    let e = refused(&dir, &out, &spec(&dir, "target", Some("turn")));
    assert!(e.contains("`target`"), "{e}");
}

#[test]
fn verify_refuses_files_that_are_not_this_input_plus_the_bake() {
    let dir = temp_dir("verify-merged");
    let (plain_path, _) = skinned_pair(&dir);
    let s = spec(&dir, "bone", Some("bone"));
    let (_, _, out) = bake_ok(&dir, &plain_path, &s, &[]);
    // A tool merged nodes: the output has fewer nodes than the input.
    let mut d = Doc::new();
    let pos = d.vec3_f32(&shape());
    let mesh = d.mesh(pos, json!({}));
    let n = d.node(json!({"name": "bone", "mesh": mesh}));
    d.root(n);
    let other = dir.join("merged.glb");
    d.write_glb(&other);
    let o = bin()
        .arg("verify")
        .arg(&other)
        .arg("--motion")
        .arg(&s)
        .arg("--input")
        .arg(&plain_path)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.exists());
}

/// Rewrites the JSON chunk of a GLB.
fn rewrite_glb_json(path: &Path, edit: impl FnOnce(&mut Value)) {
    let (mut j, bin) = common::glb_parts(path);
    edit(&mut j);
    std::fs::write(path, common::glb(&j, &bin)).unwrap();
}

#[test]
fn verify_takes_f32_bounds_written_with_f64_digits_and_empty_samplers() {
    let dir = temp_dir("verify-rewritten");
    let mut d = Doc::new();
    let pos = d.vec3_f32(&shape());
    let mesh = d.mesh(pos, json!({}));
    let n = d.node(json!({"name": "part", "mesh": mesh}));
    d.root(n);
    // Another animation whose sampler accessors are empty (count 0), as some tools leave them.
    let empty_in = d.accessor(
        &[0; 4],
        json!({"componentType": 5126, "count": 0, "type": "SCALAR"}),
    );
    let empty_out = d.accessor(
        &[0; 4],
        json!({"componentType": 5126, "count": 0, "type": "VEC3"}),
    );
    d.json["animations"] = json!([{"name": "Empty",
        "samplers": [{"input": empty_in, "output": empty_out}],
        "channels": [{"sampler": 0, "target": {"node": n, "path": "scale"}}]}]);
    let input = dir.join("input.glb");
    d.write_glb(&input);
    // A duration that f32 does not hold exactly.
    let s = dir.join("slow.json");
    std::fs::write(
        &s,
        r#"{"name": "slow", "kind": "bezier", "duration": 0.7, "poses": [
            {"translation": [0, 0, 0]},
            {"translation": [1, 2, 0], "rotation": {"axis": [0, 1, 0], "angle_deg": 50}}]}"#,
    )
    .unwrap();
    let o = bin()
        .arg("bake")
        .arg(&input)
        .arg("--motion")
        .arg(&s)
        .arg("-o")
        .arg(dir.join("out.glb"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.join("out.glb");
    let verify = || {
        bin()
            .arg("verify")
            .arg(&out)
            .arg("--motion")
            .arg(&s)
            .arg("--input")
            .arg(&input)
            .output()
            .unwrap()
    };
    let v = verify();
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    // Tools write an f32 bound with its shortest f32 digits (0.7) or with the digits of the
    // f64 it widens to (0.699999988079071): both are the same glTF float.
    let shortest = |x: f64| format!("{}", x as f32).parse::<f64>().unwrap();
    let widened = |x: f64| f64::from(x as f32);
    for form in [shortest, widened] {
        let mut changed = 0;
        rewrite_glb_json(&out, |j| {
            let times: Vec<usize> = j["animations"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|a| a["samplers"].as_array().unwrap().clone())
                .map(|s| s["input"].as_u64().unwrap() as usize)
                .collect();
            for t in times {
                for key in ["min", "max"] {
                    if let Some(x) = j["accessors"][t][key][0].as_f64() {
                        if form(x) != x {
                            changed += 1;
                        }
                        j["accessors"][t][key] = json!([form(x)]);
                    }
                }
            }
        });
        assert!(
            changed > 0,
            "0.7 s is not an f32: each form changes the file"
        );
        let v = verify();
        assert!(
            v.status.success(),
            "{}{}",
            String::from_utf8_lossy(&v.stdout),
            String::from_utf8_lossy(&v.stderr)
        );
    }
}

#[test]
fn infinite_inverse_bind_matrices_fall_back_to_the_conservative_skin_bound() {
    // Found by the fuzzer: Blender's skinned export with its inverse bind matrices mutated to
    // infinities. The bake must bound the skin conservatively (rest pose as bind pose) and
    // verify must pass it, not compare infinities.
    let dir = temp_dir("inf-ibm");
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds/gltf/fuzz_infinite_ibm.glb");
    let (report, _, _) = bake_ok(&dir, &input, &spec(&dir, "whole", None), &[]);
    assert!(
        bound_names(&report).contains(&"skinned (conservative)".to_string()),
        "{report}"
    );
}
