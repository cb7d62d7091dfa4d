//! The generated fixtures: the Utah teapot as an OBJ tessellated from Newell's Bézier patch
//! data, and a glTF (and GLB) with a node hierarchy, a textured material and a second mesh.
//!
//! The test regenerates every file and compares it byte for byte with `fixtures/`; run it
//! with `RATMOTION_WRITE_FIXTURES=1` to write them after a change to the generator.
#![allow(clippy::cast_possible_truncation)]

use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};
use serde_json::{json, Value};

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures")
}

/// Grid steps per patch side.
const STEPS: usize = 8;

struct Patches {
    patches: Vec<[usize; 16]>,
    points: Vec<DVec3>,
}

fn read_patches() -> Patches {
    let text = std::fs::read_to_string(fixtures().join("teapot/newell_patches.txt")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let n: usize = lines.next().unwrap().trim().parse().unwrap();
    let patches = (0..n)
        .map(|_| {
            let v: Vec<usize> = lines
                .next()
                .unwrap()
                .split(',')
                .map(|x| x.trim().parse::<usize>().unwrap() - 1)
                .collect();
            v.try_into().unwrap()
        })
        .collect();
    let m: usize = lines.next().unwrap().trim().parse().unwrap();
    let points = (0..m)
        .map(|_| {
            let v: Vec<f64> = lines
                .next()
                .unwrap()
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect();
            DVec3::new(v[0], v[1], v[2])
        })
        .collect();
    Patches { patches, points }
}

fn bern(u: f64) -> [f64; 4] {
    let s = 1.0 - u;
    [s * s * s, 3.0 * s * s * u, 3.0 * s * u * u, u * u * u]
}

fn dbern(u: f64) -> [f64; 4] {
    let s = 1.0 - u;
    [
        -3.0 * s * s,
        3.0 * s * s - 6.0 * s * u,
        6.0 * s * u - 3.0 * u * u,
        3.0 * u * u,
    ]
}

/// Point and (unnormalized, outward) normal of a patch at (u, v), in Newell's z-up frame.
fn patch_eval(p: &Patches, patch: &[usize; 16], u: f64, v: f64) -> (DVec3, DVec3) {
    let (bu, bv, du, dv) = (bern(u), bern(v), dbern(u), dbern(v));
    let (mut x, mut xu, mut xv) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
    for i in 0..4 {
        for j in 0..4 {
            let c = p.points[patch[4 * i + j]];
            x += c * (bu[i] * bv[j]);
            xu += c * (du[i] * bv[j]);
            xv += c * (bu[i] * dv[j]);
        }
    }
    (x, -xu.cross(xv))
}

/// Newell's z-up to glTF's y-up: (x, y, z) -> (x, z, -y).
fn y_up(v: DVec3) -> DVec3 {
    DVec3::new(v.x, v.z, -v.y)
}

fn teapot_obj() -> (String, String) {
    let p = read_patches();
    let groups: [(&str, std::ops::Range<usize>, &str); 6] = [
        ("Rim", 0..4, "porcelain"),
        ("Body", 4..12, "porcelain"),
        ("Handle", 12..16, "porcelain"),
        ("Spout", 16..20, "porcelain"),
        ("Lid", 20..28, "glaze"),
        ("Bottom", 28..32, "porcelain"),
    ];
    let mut obj = String::from(
        "# The Utah teapot (Martin Newell, 1975), tessellated by ratmotion's fixture generator\n\
         # from the 32 Bezier patches of fixtures/teapot/newell_patches.txt; y up.\n\
         mtllib teapot.mtl\n",
    );
    let mut base = 0;
    for (name, range, material) in groups {
        obj.push_str(&format!("o {name}\nusemtl {material}\n"));
        let mut faces = String::new();
        for pi in range {
            let patch = &p.patches[pi];
            for i in 0..=STEPS {
                for j in 0..=STEPS {
                    let (u, v) = (i as f64 / STEPS as f64, j as f64 / STEPS as f64);
                    let (x, mut n) = patch_eval(&p, patch, u, v);
                    if n.length() < 1e-9 {
                        // A collapsed edge (the lid's knob, the bottom's centre): take the
                        // normal a little way into the patch.
                        let (uu, vv) = (0.5 + (u - 0.5) * 0.999, 0.5 + (v - 0.5) * 0.999);
                        n = patch_eval(&p, patch, uu, vv).1;
                    }
                    let (x, n) = (y_up(x), y_up(n).normalize());
                    obj.push_str(&format!("v {:.6} {:.6} {:.6}\n", x.x, x.y, x.z));
                    obj.push_str(&format!("vn {:.6} {:.6} {:.6}\n", n.x, n.y, n.z));
                    obj.push_str(&format!("vt {:.6} {:.6}\n", v, u));
                }
            }
            for i in 1..=STEPS {
                for j in 1..=STEPS {
                    let idx = |a: usize, b: usize| base + a * (STEPS + 1) + b + 1;
                    // Counter-clockwise seen from outside (glTF's front faces).
                    let q = [idx(i - 1, j - 1), idx(i - 1, j), idx(i, j), idx(i, j - 1)];
                    faces.push('f');
                    for k in q {
                        faces.push_str(&format!(" {k}/{k}/{k}"));
                    }
                    faces.push('\n');
                }
            }
            base += (STEPS + 1) * (STEPS + 1);
        }
        obj.push_str(&faces);
    }
    let mtl = "# Materials of the generated teapot\n\
               newmtl porcelain\nKd 0.90 0.86 0.78\nmap_Kd teapot.png\n\n\
               newmtl glaze\nKd 0.20 0.35 0.60\nd 0.85\n"
        .to_string();
    (obj, mtl)
}

fn png_checker(size: u32, a: [u8; 3], b: [u8; 3]) -> Vec<u8> {
    let mut data = Vec::new();
    for y in 0..size {
        for x in 0..size {
            data.extend_from_slice(if (x + y) % 2 == 0 { &a } else { &b });
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, size, size);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&data).unwrap();
    }
    out
}

struct Bin {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    fn view(&mut self, data: &[u8], target: Option<u32>) -> usize {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.bytes.extend_from_slice(data);
        self.views.push(v);
        self.views.len() - 1
    }

    fn floats(&mut self, data: &[f32], kind: &str, bounds: bool, target: Option<u32>) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let width = match kind {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            _ => 4,
        };
        let mut a = json!({"bufferView": view, "componentType": 5126, "count": data.len() / width, "type": kind});
        if bounds {
            let mut min = vec![f32::INFINITY; width];
            let mut max = vec![f32::NEG_INFINITY; width];
            for c in data.chunks(width) {
                for k in 0..width {
                    min[k] = min[k].min(c[k]);
                    max[k] = max[k].max(c[k]);
                }
            }
            a["min"] = json!(min);
            a["max"] = json!(max);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn indices(&mut self, data: &[u16]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(34963));
        self.accessors.push(json!({"bufferView": view, "componentType": 5123, "count": data.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

/// A box of half-size `h` with per-face normals and texture coordinates.
fn box_mesh(bin: &mut Bin, h: [f32; 3]) -> Value {
    let mut pos = Vec::new();
    let mut nrm = Vec::new();
    let mut uv = Vec::new();
    let mut idx = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let (u_ax, v_ax) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = u16::try_from(pos.len() / 3).unwrap();
            for (a, b) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0f32; 3];
                p[axis] = sign * h[axis];
                p[u_ax] = a * h[u_ax];
                p[v_ax] = b * h[v_ax];
                pos.extend_from_slice(&p);
                let mut n = [0.0f32; 3];
                n[axis] = sign;
                nrm.extend_from_slice(&n);
                uv.extend_from_slice(&[(a + 1.0) / 2.0, (b + 1.0) / 2.0]);
            }
            if sign > 0.0 {
                idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
            } else {
                idx.extend_from_slice(&[base, base + 2, base + 1, base, base + 3, base + 2]);
            }
        }
    }
    let p = bin.floats(&pos, "VEC3", true, Some(34962));
    let n = bin.floats(&nrm, "VEC3", false, Some(34962));
    let t = bin.floats(&uv, "VEC2", false, Some(34962));
    let i = bin.indices(&idx);
    json!({"attributes": {"POSITION": p, "NORMAL": n, "TEXCOORD_0": t}, "indices": i, "material": 0})
}

fn tetra_mesh(bin: &mut Bin) -> Value {
    let v = [
        [0.0f32, 0.6, 0.0],
        [-0.4, -0.2, 0.3],
        [0.4, -0.2, 0.3],
        [0.0, -0.2, -0.45],
    ];
    let faces = [[0usize, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
    let mut pos = Vec::new();
    let mut nrm = Vec::new();
    for f in faces {
        let (a, b, c) = (
            glam::Vec3::from(v[f[0]]),
            glam::Vec3::from(v[f[1]]),
            glam::Vec3::from(v[f[2]]),
        );
        let n = (b - a).cross(c - a).normalize();
        for p in [a, b, c] {
            pos.extend_from_slice(&p.to_array());
            nrm.extend_from_slice(&n.to_array());
        }
    }
    let p = bin.floats(&pos, "VEC3", true, Some(34962));
    let n = bin.floats(&nrm, "VEC3", false, Some(34962));
    json!({"attributes": {"POSITION": p, "NORMAL": n}, "material": 1})
}

/// The hierarchy document: (JSON for .gltf with external files, .bin bytes, GLB bytes).
fn hierarchy() -> (Vec<u8>, Vec<u8>, Vec<u8>, Vec<u8>) {
    let mut bin = Bin {
        bytes: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let box_prim = box_mesh(&mut bin, [0.5, 0.25, 0.75]);
    let arm_prim = box_mesh(&mut bin, [0.15, 0.6, 0.15]);
    let tetra_prim = tetra_mesh(&mut bin);
    // An existing animation: the camera node "Eye" slides along x.
    let times = bin.floats(&[0.0, 1.0, 2.0], "SCALAR", true, None);
    let slide = bin.floats(
        &[0.0, 2.0, 6.0, 1.0, 2.0, 6.0, 0.0, 2.0, 6.0],
        "VEC3",
        false,
        None,
    );
    let png = png_checker(4, [200, 40, 40], [240, 230, 210]);
    let hand =
        DMat4::from_rotation_translation(DQuat::from_rotation_x(0.5), DVec3::new(0.0, 0.8, 0.1));
    let hand: Vec<f32> = hand.to_cols_array().iter().map(|&x| x as f32).collect();
    let base_rot = DQuat::from_rotation_z(0.4).to_array().map(|x| x as f32);
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "ratmotion fixture generator"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"name": "Scene", "nodes": [0, 4], "extras": {"note": "scene extras survive"}}],
        "nodes": [
            {"name": "Base", "translation": [1.0, 0.0, -0.5], "rotation": base_rot, "scale": [2.0, 2.0, 2.0], "mesh": 0, "children": [1], "extras": {"part": "base"}},
            {"name": "Arm", "translation": [0.0, 0.6, 0.0], "mesh": 1, "children": [2]},
            {"name": "Hand", "matrix": hand, "mesh": 2, "children": [3]},
            {"name": "Finger", "translation": [0.0, 0.5, 0.0], "scale": [0.5, 0.5, 0.5], "mesh": 2},
            {"name": "Eye", "camera": 0, "translation": [0.0, 2.0, 6.0]}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 100.0, "aspectRatio": 1.5}}],
        "meshes": [
            {"name": "BaseBox", "primitives": [box_prim]},
            {"name": "ArmBox", "primitives": [arm_prim]},
            {"name": "Tetra", "primitives": [tetra_prim]}
        ],
        "materials": [
            {"name": "Checker", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0, "roughnessFactor": 0.8}},
            {"name": "Glow", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.6, 1.0, 1.0]}, "emissiveFactor": [0.1, 0.3, 0.5],
             "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2.0}}, "extras": {"tag": "glow"}}
        ],
        "samplers": [{"magFilter": 9728, "minFilter": 9728}],
        "textures": [{"sampler": 0, "source": 0}],
        "images": [{"name": "checker", "uri": "hierarchy.png"}],
        "animations": [{"name": "Slide", "channels": [{"sampler": 0, "target": {"node": 4, "path": "translation"}}],
                        "samplers": [{"input": times, "output": slide, "interpolation": "LINEAR"}]}],
        "extras": {"fixture": "hierarchy"}
    });
    let mut gltf = doc.clone();
    gltf["bufferViews"] = json!(bin.views.clone());
    gltf["accessors"] = json!(bin.accessors.clone());
    gltf["buffers"] = json!([{"uri": "hierarchy.bin", "byteLength": bin.bytes.len()}]);
    let gltf_text = serde_json::to_vec_pretty(&gltf).unwrap();
    // GLB: the image moves into the BIN chunk.
    let gltf_bin = bin.bytes.clone();
    let img_view = bin.view(&png, None);
    doc["images"] = json!([{"name": "checker", "bufferView": img_view, "mimeType": "image/png"}]);
    doc["bufferViews"] = json!(bin.views);
    doc["accessors"] = json!(bin.accessors);
    while !bin.bytes.len().is_multiple_of(4) {
        bin.bytes.push(0);
    }
    doc["buffers"] = json!([{"byteLength": bin.bytes.len()}]);
    let mut json_chunk = serde_json::to_vec(&doc).unwrap();
    while !json_chunk.len().is_multiple_of(4) {
        json_chunk.push(b' ');
    }
    let total = 12 + 8 + json_chunk.len() + 8 + bin.bytes.len();
    let mut glb = Vec::new();
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&u32::try_from(total).unwrap().to_le_bytes());
    glb.extend_from_slice(&u32::try_from(json_chunk.len()).unwrap().to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json_chunk);
    glb.extend_from_slice(&u32::try_from(bin.bytes.len()).unwrap().to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin.bytes);
    (gltf_text, gltf_bin, glb, png)
}

fn all_files() -> Vec<(&'static str, Vec<u8>)> {
    let (obj, mtl) = teapot_obj();
    let (gltf, bin, glb, png) = hierarchy();
    vec![
        ("teapot.obj", obj.into_bytes()),
        ("teapot.mtl", mtl.into_bytes()),
        (
            "teapot.png",
            png_checker(8, [235, 225, 205], [190, 170, 150]),
        ),
        ("hierarchy.gltf", gltf),
        ("hierarchy.bin", bin),
        ("hierarchy.png", png),
        ("hierarchy.glb", glb),
    ]
}

#[test]
fn fixtures_are_what_the_generator_makes() {
    let dir = fixtures();
    let write = std::env::var_os("RATMOTION_WRITE_FIXTURES").is_some();
    for (name, bytes) in all_files() {
        let path: &Path = &dir.join(name);
        if write {
            std::fs::write(path, &bytes).unwrap();
        }
        let on_disk = std::fs::read(path).unwrap_or_default();
        assert!(
            on_disk == bytes,
            "fixtures/{name} differs from the generator's output; \
             run with RATMOTION_WRITE_FIXTURES=1 to regenerate"
        );
    }
}

#[test]
fn teapot_has_newells_extent_and_outward_normals() {
    let (obj, _) = teapot_obj();
    let mut min = DVec3::splat(f64::INFINITY);
    let mut max = DVec3::splat(f64::NEG_INFINITY);
    let mut outward = 0usize;
    let mut total = 0usize;
    let mut last = DVec3::ZERO;
    for line in obj.lines() {
        let parts: Vec<&str> = line.split_whitespace().collect();
        let v = |k: usize| parts[k].parse::<f64>().unwrap();
        match parts.first() {
            Some(&"v") => {
                last = DVec3::new(v(1), v(2), v(3));
                min = min.min(last);
                max = max.max(last);
            }
            Some(&"vn") => {
                let n = DVec3::new(v(1), v(2), v(3));
                // Body points face away from the vertical axis.
                let radial = DVec3::new(last.x, 0.0, last.z);
                if radial.length() > 1.2 && last.y > 0.5 && last.y < 2.2 && last.x.abs() < 1.6 {
                    total += 1;
                    if n.dot(radial) > 0.0 {
                        outward += 1;
                    }
                }
            }
            _ => {}
        }
    }
    // Newell's teapot spans x in [-3, 3.434], height [0, 3.15], depth [-2, 2].
    assert!(
        (min.y - 0.0).abs() < 1e-6 && (max.y - 3.15).abs() < 1e-6,
        "{min} {max}"
    );
    assert!(
        (min.x + 3.0).abs() < 0.01 && max.x > 3.4 && max.x < 3.53,
        "{min} {max}"
    );
    assert!((max.z - 2.0).abs() < 1e-6, "{max}");
    assert!(
        total > 50 && outward == total,
        "{outward} of {total} body normals point outward"
    );
}
