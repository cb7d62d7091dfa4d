//! `reduce` on deep rigs as real tools write them (issue #24): Blender's 34-joint walk sampled
//! at every frame at 24 and 60 fps, gltfpack's and glTF-Transform's outputs of it
//! (`tests/realworld/make_rigs.sh` makes them; `RATMOTION_RIGS=DIR` points the suite at
//! freshly made ones), and, derived here following the glTF specification, its rotations
//! written with 3 decimals (off unit length by about 1e-4) and as normalized int8 and int16.
//!
//! For each input and LINEAR, CUBICSPLINE and 16-bit rotations: the output is smaller than the
//! input; no byte of its buffer is dead (read here by a reader of this file's own, from the
//! accessors, images and extensions); `verify --against` certifies it within the tolerance,
//! with the very bound `reduce` reported; a copy of the input certifies 0; and CUBICSPLINE
//! writes no more bytes than LINEAR.
#![allow(clippy::cast_possible_truncation)]

use crate::common;

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use common::{bin, glb, glb_parts, temp_dir};

fn rigs() -> PathBuf {
    std::env::var_os("RATMOTION_RIGS").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/rigs"),
        PathBuf::from,
    )
}

fn run(args: &[&str]) -> (i32, Value, String) {
    let o = bin().args(args).output().expect("runs");
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let v = serde_json::from_str(&text).unwrap_or(Value::Null);
    (
        o.status.code().unwrap_or(-1),
        v,
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The bytes of one element of accessor `a`, laid out as the specification says.
fn element(a: &Value) -> usize {
    let c = match a["componentType"].as_u64().unwrap() {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    };
    match a["type"].as_str().unwrap() {
        "SCALAR" => c,
        "VEC2" => 2 * c,
        "VEC3" => 3 * c,
        "VEC4" => 4 * c,
        "MAT2" => 2 * (2 * c).next_multiple_of(4),
        "MAT3" => 3 * (3 * c).next_multiple_of(4),
        _ => 16 * c,
    }
}

fn at(v: &Value, k: &str) -> usize {
    v[k].as_u64().unwrap_or(0) as usize
}

/// The bytes of a GLB's buffer that nothing reads (accessors, sparse parts, images, views an
/// extension names, meshopt's compressed ranges), not counting padding to 4 bytes.
fn dead_bytes(path: &Path) -> usize {
    let (j, data) = glb_parts(path);
    let views = j["bufferViews"].as_array().cloned().unwrap_or_default();
    let mut read = vec![false; data.len()];
    let mut mark = |start: usize, len: usize| {
        for b in read.iter_mut().skip(start).take(len) {
            *b = true;
        }
    };
    let view_start = |v: usize| at(&views[v], "byteOffset");
    for a in j["accessors"].as_array().into_iter().flatten() {
        let count = at(a, "count");
        if let Some(v) = a["bufferView"].as_u64().map(|v| v as usize) {
            // A strided (vertex) view is read `count * byteStride` long, as three.js reads it.
            let stride = views[v]["byteStride"].as_u64().map(|x| x as usize);
            let e = element(a);
            let len = stride.map_or(count * e, |s| count * s);
            let room = at(&views[v], "byteLength").saturating_sub(at(a, "byteOffset"));
            mark(view_start(v) + at(a, "byteOffset"), len.min(room));
        }
        if let Some(sp) = a.get("sparse") {
            let n = at(sp, "count");
            let i = &sp["indices"];
            let isize = match i["componentType"].as_u64() {
                Some(5121) => 1,
                Some(5123) => 2,
                _ => 4,
            };
            mark(
                view_start(at(i, "bufferView")) + at(i, "byteOffset"),
                n * isize,
            );
            let v = &sp["values"];
            mark(
                view_start(at(v, "bufferView")) + at(v, "byteOffset"),
                n * element(a),
            );
        }
    }
    for img in j["images"].as_array().into_iter().flatten() {
        if let Some(v) = img["bufferView"].as_u64().map(|v| v as usize) {
            mark(view_start(v), at(&views[v], "byteLength"));
        }
    }
    // Views that an extension names (Draco) and meshopt's compressed ranges are read whole.
    let text = j.to_string();
    for (i, v) in views.iter().enumerate() {
        if let Some(m) = v.pointer("/extensions/EXT_meshopt_compression") {
            mark(at(m, "byteOffset"), at(m, "byteLength"));
        }
        let named = format!("\"bufferView\":{i}");
        if j["meshes"].to_string().contains(&named) && text.contains("KHR_draco") {
            mark(at(v, "byteOffset"), at(v, "byteLength"));
        }
    }
    // Unread bytes, less the padding before a 4-byte-aligned read.
    let mut dead = 0;
    let mut k = 0;
    while k < data.len() {
        if read[k] {
            k += 1;
            continue;
        }
        let start = k;
        while k < data.len() && !read[k] {
            k += 1;
        }
        let gap = k - start;
        let padding = gap < 4 && (k == data.len() || k % 4 == 0);
        if !padding {
            dead += gap;
        }
    }
    dead
}

/// The input rewritten with every rotation output `f` of its float values: `Some(kind)` stores
/// them as normalized integers of that component type, `None` as floats.
fn rotations_as(input: &Path, out: &Path, f: impl Fn(f32) -> f32, ints: Option<u64>) {
    let (mut j, mut data) = glb_parts(input);
    let outputs: Vec<usize> = j["animations"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|a| {
            let samplers = a["samplers"].as_array().unwrap().clone();
            a["channels"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|c| c["target"]["path"] == "rotation")
                .map(move |c| at(&samplers[at(c, "sampler")], "output"))
                .collect::<Vec<_>>()
        })
        .collect();
    for acc in outputs {
        let a = j["accessors"][acc].clone();
        assert_eq!(a["componentType"], 5126, "float rotations in the input");
        let v = at(&a, "bufferView");
        let start = at(&j["bufferViews"][v], "byteOffset") + at(&a, "byteOffset");
        let n = 4 * at(&a, "count");
        let values: Vec<f32> = data[start..start + 4 * n]
            .chunks(4)
            .map(|b| f(f32::from_le_bytes(b.try_into().unwrap())))
            .collect();
        let bytes: Vec<u8> = match ints {
            None => values.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Some(5120) => values
                .iter()
                .map(|&x| ((x * 127.0).round() as i8) as u8)
                .collect(),
            Some(_) => values
                .iter()
                .flat_map(|&x| ((x * 32767.0).round() as i16).to_le_bytes())
                .collect(),
        };
        let view = j["bufferViews"].as_array().unwrap().len();
        while data.len() % 4 != 0 {
            data.push(0);
        }
        j["bufferViews"]
            .as_array_mut()
            .unwrap()
            .push(json!({"buffer": 0, "byteOffset": data.len(), "byteLength": bytes.len()}));
        data.extend_from_slice(&bytes);
        let mut a = json!({"bufferView": view, "componentType": 5126, "count": at(&a, "count"),
                           "type": "VEC4"});
        if let Some(c) = ints {
            a["componentType"] = json!(c);
            a["normalized"] = json!(true);
        }
        j["accessors"][acc] = a;
    }
    while data.len() % 4 != 0 {
        data.push(0);
    }
    j["buffers"][0]["byteLength"] = json!(data.len());
    std::fs::write(out, glb(&j, &data)).unwrap();
}

/// The inputs: the rigs as the tools wrote them, and the walk's rotations with 3 decimals, as
/// int8 and as int16 (in `dir`); the old bytes these leave unread are compacted by reduce too.
fn inputs(dir: &Path) -> Vec<PathBuf> {
    let r = rigs();
    let mut out: Vec<PathBuf> = [
        "walk24.glb",
        "walk60.glb",
        "walk24_gltfpack.glb",
        "walk24_gltf_transform.glb",
    ]
    .iter()
    .map(|f| r.join(f))
    .collect();
    let walk = r.join("walk24.glb");
    let three = dir.join("walk24_3_decimals.glb");
    rotations_as(&walk, &three, |x| (x * 1000.0).round() / 1000.0, None);
    let int8 = dir.join("walk24_int8.glb");
    rotations_as(&walk, &int8, |x| x, Some(5120));
    let int16 = dir.join("walk24_int16.glb");
    rotations_as(&walk, &int16, |x| x, Some(5122));
    out.extend([three, int8, int16]);
    out
}

/// A reduce of `input` with `extra`, checked: within, smaller, no dead bytes, verify --against
/// agreeing; returns its summary and the output's size.
fn checked_reduce(input: &Path, out: &Path, extra: &[&str]) -> (Value, u64) {
    let mut args = vec!["reduce", s(input), "-o", s(out), "--json"];
    args.extend(extra);
    let (code, r, err) = run(&args);
    assert_eq!(code, 0, "{}: {err}", input.display());
    let name = format!("{} {extra:?}", input.display());
    assert_eq!(r["within_tolerance"], true, "{name}: {r}");
    let (size_in, size_out) = (
        std::fs::metadata(input).unwrap().len(),
        std::fs::metadata(out).unwrap().len(),
    );
    assert!(
        size_out < size_in,
        "{name}: {size_out} bytes from {size_in}"
    );
    assert_eq!(dead_bytes(out), 0, "{name}: dead bytes");
    let (code, v, err) = run(&["verify", s(out), "--against", s(input), "--json"]);
    assert_eq!(code, 0, "{name}: {err} {v}");
    assert_eq!(v["outcome"], "within", "{name}: {v}");
    let mine = r["animations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["certified_error"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(
        v["certified_error"].as_f64().unwrap(),
        mine,
        "{name}: {r} {v}"
    );
    (r, size_out)
}

/// Bytes of animation data reduce reports after.
fn animation_bytes(r: &Value) -> u64 {
    r["animations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["bytes_after"].as_u64().unwrap())
        .sum()
}

#[test]
#[ignore = "heavy (about 20 s): `cargo test -- --ignored` runs it, as CI does"]
fn deep_rigs_other_tools_wrote_are_smaller_certified_and_compact() {
    let d = temp_dir("rigs", "reduce");
    for input in inputs(&d) {
        let stem = input.file_stem().unwrap().to_string_lossy().to_string();
        let out = |tag: &str| d.join(format!("{stem}_{tag}.glb"));
        let (linear, linear_size) = checked_reduce(&input, &out("linear"), &[]);
        let (cubic, cubic_size) =
            checked_reduce(&input, &out("cubic"), &["--interpolation", "cubic"]);
        checked_reduce(&input, &out("short"), &["--rotations", "short"]);
        // Where CUBICSPLINE asked for writes none, the summary says why: LINEAR samplers were
        // smaller, or no sampler is written anew.
        let written = |kind: &str| -> u64 {
            cubic["animations"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a["samplers"][kind].as_u64().unwrap())
                .sum()
        };
        let notes = cubic["notes"].to_string();
        let says = notes.contains("no CUBICSPLINE sampler is written");
        assert_eq!(written("cubicspline") == 0, says, "{stem}: {cubic}");
        if says {
            let why = if written("linear") > 0 {
                "LINEAR keys are fewer bytes for every channel re-keyed here"
            } else {
                "no channel is given new keys"
            };
            assert!(notes.contains(why), "{stem}: {cubic}");
        }
        assert!(
            animation_bytes(&cubic) <= animation_bytes(&linear) && cubic_size <= linear_size,
            "{stem}: CUBICSPLINE {} bytes ({cubic_size} in the file), LINEAR {} ({linear_size})",
            animation_bytes(&cubic),
            animation_bytes(&linear)
        );
        // A deep skeleton's moving channels are re-keyed, not only its still ones collapsed;
        // but rotation keys off unit length, as a player that slerps them as stored (three.js)
        // draws them, move points farther than any other keys could follow, and stay.
        let written = linear["animations"][0]["samplers"]["linear"]
            .as_u64()
            .unwrap();
        let kept = linear["animations"][0]["kept"].to_string();
        if stem.ends_with("3_decimals") || stem.ends_with("int8") {
            assert!(
                kept.contains("they are off unit length"),
                "{stem}: {linear}"
            );
        } else if !stem.ends_with("int16") {
            // (16-bit rotations are as small as float keys for a fraction of them.)
            assert!(written > 0, "{stem}: {linear}");
        }
    }
}

/// The bytes of animation data a GLB holds, read here from its JSON: every accessor that an
/// animation sampler reads (input or output), each once, at its element size times its count.
fn sampler_bytes(path: &Path) -> usize {
    let (j, _) = glb_parts(path);
    let mut read: Vec<usize> = j["animations"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|a| a["samplers"].as_array().cloned().unwrap_or_default())
        .flat_map(|s| [at(&s, "input"), at(&s, "output")])
        .collect();
    read.sort_unstable();
    read.dedup();
    read.iter()
        .map(|&i| {
            let a = &j["accessors"][i];
            element(a) * at(a, "count")
        })
        .sum()
}

#[test]
#[ignore = "heavy (about 15 s): `cargo test -- --ignored` runs it, as CI does"]
fn sixteen_bit_rotations_of_the_rigs_are_no_more_bytes_than_gltfpack_s() {
    // gltfpack -af 0 -noq -kn -km keeps every key, stores rotations in 16 bits and shares one
    // times accessor per set of times (verify --against does not prove it within the
    // tolerance on these rigs); reduce --rotations short, certified within it, writes at most
    // its bytes of animation data (issue #24), as counted by one reader here from both files.
    let d = temp_dir("rigs", "gltfpack");
    for (walk, packed) in [
        ("walk24.glb", "walk24_gltfpack_af0.glb"),
        ("walk60.glb", "walk60_gltfpack_af0.glb"),
    ] {
        let (input, theirs) = (rigs().join(walk), rigs().join(packed));
        let out = d.join(walk);
        let (r, _) = checked_reduce(&input, &out, &["--rotations", "short"]);
        let (ours, gltfpack) = (sampler_bytes(&out), sampler_bytes(&theirs));
        assert_eq!(ours as u64, animation_bytes(&r), "{walk}: {r}");
        assert!(
            ours <= gltfpack,
            "{walk}: {ours} bytes against gltfpack's {gltfpack}"
        );
    }
}

#[test]
fn a_copy_of_every_rig_certifies_zero() {
    let d = temp_dir("rigs", "copies");
    for input in inputs(&d) {
        let copy = d.join("copy.glb");
        std::fs::copy(&input, &copy).unwrap();
        for player in ["gltf", "blender"] {
            let (code, v, err) = run(&[
                "verify",
                s(&copy),
                "--against",
                s(&input),
                "--player",
                player,
                "--json",
            ]);
            if player == "gltf" {
                assert_eq!(code, 0, "{}: {err}", input.display());
                assert_eq!(v["certified_error"], 0.0, "{}: {v}", input.display());
                assert_eq!(v["max_error"], 0.0, "{}: {v}", input.display());
            } else {
                // Blender plays the copy's rotations by nlerp, the input by the glTF rules'
                // slerp: only the translations and scales, the same in both, cancel.
                assert!(v["certified_error"].as_f64().is_some(), "{v} {err}");
            }
        }
    }
}

#[test]
fn the_dead_bytes_reader_finds_the_bytes_it_should() {
    // The reader itself: the gltf-transform copy packs every animation accessor into one view;
    // an accessor of it cut to one element leaves exactly the rest of its bytes unread.
    let d = temp_dir("rigs", "reader");
    let input = rigs().join("walk24_gltf_transform.glb");
    assert_eq!(dead_bytes(&input), 0);
    let (mut j, data) = glb_parts(&input);
    let output = at(&j["animations"][0]["samplers"][0], "output");
    let a = j["accessors"][output].clone();
    let unread = (at(&a, "count") - 1) * element(&a);
    j["accessors"][output]["count"] = json!(1);
    let edited = d.join("edited.glb");
    std::fs::write(&edited, glb(&j, &data)).unwrap();
    assert_eq!(dead_bytes(&edited), unread);
}
