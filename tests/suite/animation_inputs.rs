//! Animation inputs other tools write (issue #25), each run through the real binary: every
//! malformed one (`tests/bad/anim_*.gltf`, listed with its place in `tests/bad/animations.json`)
//! refused by every command that plays it with one line naming the file and the place, and
//! nothing written; every valid unusual one (`fixtures/animations/`: Blender's rig, STEP keys,
//! shape-key weights and scale, hand-made one-key, 8- and 16-bit, sparse, sign-flipping, far
//! and KHR_animation_pointer files) re-keyed LINEAR and CUBICSPLINE and then found within by
//! `verify --against`, which plays both files with a player of its own. The Khronos validator's
//! findings on each file (`fixtures/animations/validator.json`, by `validate.mjs`) are the
//! second opinion on which files are malformed.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ratmotion"))
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    bin().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json_file(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// The validator's errors for a file of the repository.
fn validator_errors(file: &str) -> Vec<String> {
    let v = json_file(&root().join("fixtures/animations/validator.json"));
    let e = &v[file]["errors"];
    assert!(
        e.is_array(),
        "validator.json has no entry for {file}: run validate.mjs"
    );
    e.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn every_malformed_animation_is_refused_by_every_command_that_plays_it() {
    let cases = json_file(&root().join("tests/bad/animations.json"));
    let motion = root().join("fixtures/paper/fig1a.json");
    let dir = tempfile::tempdir().unwrap();
    let (out, spec) = (dir.path().join("out.glb"), dir.path().join("out.json"));
    let mut count = 0;
    for case in cases.as_array().unwrap() {
        let name = case["file"].as_str().unwrap();
        let says = case["says"].as_str().unwrap();
        let bad = root().join("tests/bad").join(name);
        let o = |s: &str| std::ffi::OsString::from(s);
        let runs: Vec<Vec<std::ffi::OsString>> = vec![
            vec![o("reduce"), bad.clone().into(), o("-o"), out.clone().into()],
            vec![
                o("reduce"),
                bad.clone().into(),
                o("-o"),
                out.clone().into(),
                o("--interpolation"),
                o("cubic"),
            ],
            vec![
                o("verify"),
                bad.clone().into(),
                o("--against"),
                bad.clone().into(),
            ],
            vec![
                o("verify"),
                bad.clone().into(),
                o("--motion"),
                motion.clone().into(),
                o("--input"),
                bad.clone().into(),
            ],
            vec![
                o("fit"),
                bad.clone().into(),
                o("--node"),
                o("Box"),
                o("-o"),
                spec.clone().into(),
            ],
            vec![
                o("bake"),
                bad.clone().into(),
                o("--motion"),
                motion.clone().into(),
                o("-o"),
                out.clone().into(),
            ],
        ];
        for args in runs {
            let refs: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
            let r = run(&refs);
            let e = stderr(&r);
            assert_eq!(r.status.code(), Some(2), "{args:?}: {e}");
            assert!(
                e.contains(name) && e.contains(says),
                "{args:?}: {e:?} lacks {says:?}"
            );
            assert!(!e.contains("panicked"), "{args:?}: {e}");
            assert_eq!(e.lines().count(), 1, "one line: {e}");
            assert!(r.stdout.is_empty(), "{args:?}");
            assert!(!out.exists() && !spec.exists(), "{args:?} wrote");
        }
        // info describes a file: it lists what it can count, and refuses what it cannot.
        let r = run(&["info".as_ref(), bad.as_os_str(), "--json".as_ref()]);
        match case["info"].as_str().unwrap() {
            "list" => {
                assert!(r.status.success(), "info {name}: {}", stderr(&r));
                let doc: Value = serde_json::from_slice(&r.stdout).unwrap();
                let listed = doc["problems"].as_array().unwrap();
                assert!(
                    listed.iter().any(|p| p.as_str().unwrap().contains(says)),
                    "info {name}: {listed:?}"
                );
            }
            _ => {
                assert_eq!(r.status.code(), Some(2), "info {name}");
                assert!(stderr(&r).contains(says), "info {name}: {}", stderr(&r));
            }
        }
        count += 1;
    }
    assert_eq!(count, 22);
}

#[test]
fn the_validator_finds_every_malformed_file_malformed_and_every_valid_one_valid() {
    let cases = json_file(&root().join("tests/bad/animations.json"));
    for case in cases.as_array().unwrap() {
        let name = case["file"].as_str().unwrap();
        let errors = validator_errors(&format!("tests/bad/{name}"));
        // The validator's support of KHR_animation_pointer is incomplete (it says so): a
        // pointer channel without its pointer passes it, and a pointer into a node's
        // translation is valid there but moves what ratmotion's bound would not see.
        let unseen = ["anim_pointer_missing.gltf", "anim_pointer_node.gltf"];
        assert_eq!(
            errors.is_empty(),
            unseen.contains(&name),
            "{name}: {errors:?}"
        );
    }
    let valid = std::fs::read_dir(root().join("fixtures/animations")).unwrap();
    let mut n = 0;
    for f in valid {
        let f = f.unwrap().file_name().into_string().unwrap();
        if f.ends_with(".gltf") || f.ends_with(".glb") {
            let errors = validator_errors(&format!("fixtures/animations/{f}"));
            assert!(errors.is_empty(), "{f}: {errors:?}");
            n += 1;
        }
    }
    assert_eq!(n, 12);
}

/// Re-keys `file` with `extra` flags, then verifies the output against it; returns the
/// output's path (in `dir`).
fn rekeyed(dir: &Path, file: &str, extra: &[&str]) -> PathBuf {
    let input = root().join("fixtures/animations").join(file);
    let out = dir.join(format!("{file}.out.glb"));
    let r = bin()
        .arg("reduce")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        r.status.success(),
        "reduce {file} {extra:?}: {}",
        stderr(&r)
    );
    let v = bin()
        .arg("verify")
        .arg(&out)
        .arg("--against")
        .arg(&input)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&v.stdout);
    assert!(
        v.status.success(),
        "verify --against {file} {extra:?}: {text}{}",
        stderr(&v)
    );
    assert!(text.trim_end().ends_with(": ok"), "{text}");
    out
}

macro_rules! rekeys {
    ($($(#[$attr:meta])* $name:ident: $file:literal $flags:expr;)*) => {$(
        #[test]
        $(#[$attr])*
        fn $name() {
            let dir = tempfile::tempdir().unwrap();
            rekeyed(dir.path(), $file, $flags);
        }
    )*};
}

rekeys! {
    blender_rig_rekeys_linear: "rig.glb" &[];
    blender_rig_rekeys_cubic: "rig.glb" &["--interpolation", "CUBICSPLINE"];
    blender_step_keys_rekey_linear: "step.glb" &[];
    blender_step_keys_rekey_cubic: "step.glb" &["--interpolation", "cubic"];
    blender_shape_key_weights_rekey_linear: "shape_keys.glb" &[];
    blender_shape_key_weights_rekey_cubic: "shape_keys.glb" &["--interpolation", "cubic"];
    blender_scale_rekeys_linear: "scale.glb" &[];
    blender_scale_rekeys_cubic: "scale.glb" &["--interpolation", "cubic"];
    one_key_beside_many_rekeys_linear: "one_key.gltf" &[];
    one_key_beside_many_rekeys_cubic: "one_key.gltf" &["--interpolation", "cubic"];
    one_key_only_rekeys_linear: "one_key_only.gltf" &[];
    one_key_only_rekeys_cubic: "one_key_only.gltf" &["--interpolation", "cubic"];
    int8_rotation_rekeys_linear: "int8_rotation.gltf" &[];
    int8_rotation_rekeys_cubic: "int8_rotation.gltf" &["--interpolation", "cubic"];
    int16_rotation_rekeys_linear: "int16_rotation.gltf" &[];
    int16_rotation_rekeys_cubic: "int16_rotation.gltf" &["--interpolation", "cubic"];
    sparse_outputs_rekey_linear: "sparse_output.gltf" &[];
    sparse_outputs_rekey_cubic: "sparse_output.gltf" &["--interpolation", "cubic"];
    alternating_signs_rekey_linear: "alternating_signs.gltf" &[];
    alternating_signs_rekey_cubic: "alternating_signs.gltf" &["--interpolation", "cubic"];
    far_from_origin_rekeys_linear: "far_from_origin.gltf" &[];
    far_from_origin_rekeys_cubic: "far_from_origin.gltf" &["--interpolation", "cubic"];
    pointer_channels_beside_node_channels_rekey_linear: "pointer_material.gltf" &[];
    pointer_channels_beside_node_channels_rekey_cubic: "pointer_material.gltf" &["--interpolation", "cubic"];
}

/// The node each fixture moves, for fit.
const MOVED: &[(&str, &str)] = &[
    ("rig.glb", "Head"),
    ("shape_keys.glb", "Blob"),
    ("one_key.gltf", "Lid"),
    ("int8_rotation.gltf", "Box"),
    ("int16_rotation.gltf", "Box"),
    ("sparse_output.gltf", "Box"),
    ("alternating_signs.gltf", "Box"),
    ("far_from_origin.gltf", "Box"),
    ("pointer_material.gltf", "Box"),
];

#[test]
fn fit_refuses_step_keys_that_jump_saying_why() {
    let input = root().join("fixtures/animations/step.glb");
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("s.json");
    let r = bin()
        .arg("fit")
        .arg(&input)
        .args(["--node", "Stepper", "-o"])
        .arg(&spec)
        .output()
        .unwrap();
    let e = stderr(&r);
    assert_eq!(r.status.code(), Some(2), "{e}");
    assert!(
        e.contains("step.glb") && e.contains("by STEP keys, which jump"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(!spec.exists());
}

#[test]
fn fit_takes_every_valid_unusual_animation_and_its_spec_bakes() {
    let dir = tempfile::tempdir().unwrap();
    for (file, node) in MOVED {
        let input = root().join("fixtures/animations").join(file);
        let spec = dir
            .path()
            .join(format!("{node}_{}.json", file.replace('.', "_")));
        let r = bin()
            .arg("fit")
            .arg(&input)
            .arg("--node")
            .arg(node)
            .arg("-o")
            .arg(&spec)
            .arg("--json")
            .output()
            .unwrap();
        assert!(r.status.success(), "fit {file}: {}", stderr(&r));
        let report: Value = serde_json::from_slice(&r.stdout).unwrap();
        assert!(
            report["certified_error"].as_f64().unwrap() <= report["tolerance"].as_f64().unwrap(),
            "{file}: {report}"
        );
        let baked = dir.path().join(format!("{node}_{file}.baked.glb"));
        let b = bin()
            .arg("bake")
            .arg(&input)
            .arg("--motion")
            .arg(&spec)
            .arg("-o")
            .arg(&baked)
            .arg("-q")
            .output()
            .unwrap();
        assert!(b.status.success(), "bake {file}: {}", stderr(&b));
    }
}

/// A KHR_animation_pointer channel as a file holds it: the pointer, the sampler's
/// interpolation, and the bytes and declarations of its input and output accessors.
#[derive(Debug, PartialEq)]
struct Pointer {
    pointer: String,
    interpolation: String,
    input: Vec<u8>,
    output: Vec<u8>,
    declared: Value,
}

/// Per animation (by name), its KHR_animation_pointer channels.
fn pointer_channels(path: &Path) -> Vec<(String, Vec<Pointer>)> {
    let (json, bin) = common::gltf_parts(path);
    let mut out = Vec::new();
    for a in json["animations"].as_array().unwrap() {
        let mut list = Vec::new();
        for c in a["channels"].as_array().unwrap() {
            if c["target"]["path"] != "pointer" {
                continue;
            }
            let s = &a["samplers"][common::index(&c["sampler"])];
            let (i, o) = (common::index(&s["input"]), common::index(&s["output"]));
            let declared = |k: usize| {
                let mut d = json["accessors"][k].clone();
                let m = d.as_object_mut().unwrap();
                m.remove("bufferView");
                m.remove("byteOffset");
                d
            };
            list.push(Pointer {
                pointer: c["target"]["extensions"]["KHR_animation_pointer"]["pointer"]
                    .as_str()
                    .unwrap()
                    .to_string(),
                interpolation: s["interpolation"].as_str().unwrap_or("LINEAR").to_string(),
                input: common::accessor_bytes(&json, &bin, i),
                output: common::accessor_bytes(&json, &bin, o),
                declared: serde_json::json!([declared(i), declared(o)]),
            });
        }
        out.push((a["name"].as_str().unwrap_or("").to_string(), list));
    }
    out
}

#[test]
fn pointer_channels_pass_reduce_and_bake_byte_for_byte_and_info_lists_them() {
    let input = root().join("fixtures/animations/pointer_material.gltf");
    let before = pointer_channels(&input);
    assert_eq!(before.iter().map(|a| a.1.len()).sum::<usize>(), 3);
    let dir = tempfile::tempdir().unwrap();
    // reduce re-keys the node channel beside them, and says that they are kept.
    let out = dir.path().join("reduced.glb");
    let r = bin()
        .arg("reduce")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(text.contains("3 KHR_animation_pointer channels"), "{text}");
    assert_eq!(pointer_channels(&out), before);
    let (json, _) = common::glb_parts(&out);
    let keys = |j: &Value| {
        let a = &j["animations"][0];
        let c = a["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["target"]["path"] == "translation")
            .unwrap();
        let s = &a["samplers"][common::index(&c["sampler"])];
        j["accessors"][common::index(&s["input"])]["count"]
            .as_u64()
            .unwrap()
    };
    let (json_in, _) = common::gltf_parts(&input);
    assert!(keys(&json) < keys(&json_in), "the translation is re-keyed");
    // The summary's keys and bytes, before and after, are the files' own, pointer channels
    // counted on both sides (they were once left out before and counted after): read here
    // from each file's JSON, every channel's times and each sampler accessor once.
    let totals = |j: &Value| -> Vec<(u64, u64)> {
        j["animations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| {
                let samplers = a["samplers"].as_array().unwrap();
                let accessor = |i: &Value| &j["accessors"][common::index(i)];
                let keys = a["channels"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|c| {
                        let s = &samplers[common::index(&c["sampler"])];
                        accessor(&s["input"])["count"].as_u64().unwrap()
                    })
                    .sum();
                let mut used = std::collections::BTreeSet::new();
                for s in samplers {
                    used.insert(common::index(&s["input"]));
                    used.insert(common::index(&s["output"]));
                }
                let bytes = used
                    .iter()
                    .map(|&i| {
                        let x = &j["accessors"][i];
                        let width = match x["type"].as_str().unwrap() {
                            "SCALAR" => 1,
                            "VEC3" => 3,
                            _ => 4,
                        };
                        let size = match x["componentType"].as_u64().unwrap() {
                            5120 | 5121 => 1,
                            5122 | 5123 => 2,
                            _ => 4,
                        };
                        x["count"].as_u64().unwrap() * width * size
                    })
                    .sum();
                (keys, bytes)
            })
            .collect()
    };
    let r = bin()
        .arg("reduce")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", stderr(&r));
    let report: Value = serde_json::from_slice(&r.stdout).unwrap();
    let said = |before: bool| -> Vec<(u64, u64)> {
        let (k, b) = if before {
            ("keys_before", "bytes_before")
        } else {
            ("keys_after", "bytes_after")
        };
        report["animations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| (a[k].as_u64().unwrap(), a[b].as_u64().unwrap()))
            .collect()
    };
    let (json, _) = common::glb_parts(&out);
    assert_eq!(said(true), totals(&json_in), "{report}");
    assert_eq!(said(false), totals(&json), "{report}");
    // bake (a whole-model motion) keeps them as they are, in .glb and .gltf.
    for name in ["baked.glb", "baked.gltf"] {
        let baked = dir.path().join(name);
        let b = bin()
            .arg("bake")
            .arg(&input)
            .arg("--motion")
            .arg(root().join("fixtures/paper/fig1a.json"))
            .arg("-o")
            .arg(&baked)
            .output()
            .unwrap();
        assert!(b.status.success(), "{}", stderr(&b));
        let after = pointer_channels(&baked);
        assert_eq!(&after[..2], &before[..], "{name}");
    }
    // info: the pointer channels in the listing, text and JSON.
    let i = bin()
        .arg("info")
        .arg(&input)
        .arg("--verbose")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&i.stdout);
    assert!(
        text.contains("pointer /materials/0/pbrMetallicRoughness/baseColorFactor: 5 keys, LINEAR"),
        "{text}"
    );
    assert!(
        text.contains("pointer /materials/0/emissiveFactor: 3 keys, STEP"),
        "{text}"
    );
    assert!(
        text.contains("animation `Glow`: 2.000 s, 3 channels (2 KHR_animation_pointer)"),
        "{text}"
    );
    let j = bin()
        .arg("info")
        .arg(&input)
        .arg("--json")
        .output()
        .unwrap();
    let doc: Value = serde_json::from_slice(&j.stdout).unwrap();
    let fade = &doc["animations"][1];
    assert_eq!(fade["channels"].as_array().unwrap().len(), 0);
    assert_eq!(
        fade["pointers"][0]["pointer"],
        "/materials/0/pbrMetallicRoughness/baseColorFactor"
    );
    assert_eq!(fade["pointers"][0]["keys"], 2);
    assert_eq!(fade["duration"], 1.0);
}

#[test]
fn a_channel_is_named_by_its_place_in_the_file_when_pointer_channels_come_first() {
    // The loader moves pointer channels after the node channels; messages still count the
    // channels as the file writes them.
    let (mut json, _) = common::gltf_parts(&root().join("tests/bad/anim_translation_inf.gltf"));
    let a = &mut json["animations"][0];
    a["samplers"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"input": 3, "output": 3}));
    let pointer = serde_json::json!({"sampler": 1, "target": {"path": "pointer",
        "extensions": {"KHR_animation_pointer": {"pointer": "/materials/0/alphaCutoff"}}}});
    a["channels"].as_array_mut().unwrap().insert(0, pointer);
    json["materials"] = serde_json::json!([{"alphaCutoff": 0.5}]);
    json["extensionsUsed"] = serde_json::json!(["KHR_animation_pointer"]);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("pointer_first.gltf");
    std::fs::write(&file, json.to_string()).unwrap();
    let out = dir.path().join("o.glb");
    let r = bin()
        .arg("reduce")
        .arg(&file)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let e = stderr(&r);
    assert_eq!(r.status.code(), Some(2), "{e}");
    assert!(
        e.contains("animations[0].channels[1]: key 2: a value is inf"),
        "{e}"
    );
}

#[test]
fn info_refuses_keys_it_cannot_count_even_after_a_problem_it_lists() {
    let (mut json, _) = common::gltf_parts(&root().join("tests/bad/anim_cubic_count.gltf"));
    json["animations"].as_array_mut().unwrap().insert(
        0,
        serde_json::json!({"name": "Empty", "channels": [], "samplers": []}),
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("listed_then_not.gltf");
    std::fs::write(&file, json.to_string()).unwrap();
    let r = bin().arg("info").arg(&file).output().unwrap();
    let e = stderr(&r);
    assert_eq!(r.status.code(), Some(2), "{e}");
    assert!(
        e.contains("animations[1].channels[0]: the sampler output has 5 values for 5 key times"),
        "{e}"
    );
}
