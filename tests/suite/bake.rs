//! Round trips: bake every fixture motion on every fixture input in every mode, re-import the
//! file and verify it against the exact motion with the independent player of `verify`.
#![allow(clippy::cast_possible_truncation)]

use std::path::{Path, PathBuf};

use ratmotion::job::{run_bake, run_verify, BakeJob, BakeOutcome, VerifyJob};
use ratmotion::Container;
use ratmotion::FrameRate;
use ratmotion::{BakeOptions, Interpolation, Player};
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

const FIGURES: [&str; 9] = [
    "fig1a", "fig1b", "fig2a", "fig2b", "fig3a", "fig3b", "fig4", "fig5", "fig6",
];

#[derive(Clone, Copy, Debug)]
enum Mode {
    Linear,
    Cubic,
    Dense(f64),
    Blender,
}

impl Mode {
    fn options(self) -> BakeOptions {
        BakeOptions {
            rotations: ratmotion::Rotations::Float,
            interpolation: match self {
                Mode::Cubic => Interpolation::Cubic,
                _ => Interpolation::Linear,
            },
            player: match self {
                Mode::Blender => Player::Blender,
                _ => Player::Gltf,
            },
            tolerance: None,
            dense_fps: match self {
                Mode::Dense(f) => Some(FrameRate::new(f).unwrap()),
                _ => None,
            },
        }
    }
}

fn bake(input: &Path, spec: &Path, out: &Path, mode: Mode) -> BakeOutcome {
    let container = match out.extension().and_then(|e| e.to_str()) {
        Some("glb") => Container::Glb,
        _ => Container::Gltf,
    };
    let job = BakeJob {
        input: input.to_path_buf(),
        spec: spec.to_path_buf(),
        output: out.to_path_buf(),
        container,
        options: mode.options(),
    };
    run_bake(&job, &mut |_, _| {}).unwrap_or_else(|e| panic!("{}: {e}", spec.display()))
}

fn round_trip(input: &str, spec: &Path, mode: Mode, ext: &str) -> (BakeOutcome, f64) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(format!("out.{ext}"));
    let outcome = bake(&fixture(input), spec, &out, mode);
    let player = match mode {
        Mode::Blender => Player::Blender,
        _ => Player::Gltf,
    };
    let report = run_verify(&VerifyJob {
        output: out.clone(),
        spec: spec.to_path_buf(),
        input: fixture(input),
        tolerance: None,
        player,
    })
    .unwrap();
    assert!(report.problems.is_empty(), "{:?}", report.problems);
    let baked_max = outcome
        .report
        .channels
        .iter()
        .map(|c| c.max_error)
        .fold(0.0, f64::max);
    match mode {
        Mode::Dense(fps) if fps < 100.0 => {
            // No guarantee at a low rate. The two routes still bound each other: the bake's
            // figure is an upper bound per channel (box of all driven meshes, parent's largest
            // stretch), errors add up along nested channels, and the measured one is close.
            let sum: f64 = outcome.report.channels.iter().map(|c| c.max_error).sum();
            assert!(
                report.max_error <= sum * 1.001 + 1e-7 && report.max_error >= 0.3 * baked_max,
                "{input} {spec:?} {mode:?}: verify {} vs bake {baked_max} (sum {sum})",
                report.max_error
            );
        }
        _ => {
            assert!(
                report.passed(),
                "{input} {} {mode:?}: {} > {}",
                spec.display(),
                report.max_error,
                report.tolerance
            );
            assert!(outcome.report.within_tolerance());
        }
    }
    (outcome, report.max_error)
}

#[test]
fn every_paper_motion_on_the_teapot_and_the_hierarchy_in_every_mode() {
    let mut count = 0;
    for fig in FIGURES {
        let spec = fixture(&format!("paper/{fig}.json"));
        for (input, ext) in [
            ("teapot.obj", "glb"),
            ("hierarchy.gltf", "gltf"),
            ("hierarchy.glb", "glb"),
        ] {
            for mode in [
                Mode::Linear,
                Mode::Cubic,
                Mode::Dense(30.0),
                Mode::Dense(480.0),
                Mode::Blender,
            ] {
                round_trip(input, &spec, mode, ext);
                count += 1;
            }
        }
    }
    assert_eq!(count, 135);
}

#[test]
fn targets_inside_the_hierarchy_in_every_mode() {
    let spec = fixture("hierarchy_targets.json");
    for input in ["hierarchy.gltf", "hierarchy.glb"] {
        for mode in [
            Mode::Linear,
            Mode::Cubic,
            Mode::Dense(30.0),
            Mode::Dense(480.0),
            Mode::Blender,
        ] {
            let (outcome, _) = round_trip(input, &spec, mode, "glb");
            let names: Vec<_> = outcome
                .report
                .channels
                .iter()
                .map(|c| c.node_name.clone().unwrap())
                .collect();
            assert_eq!(names, ["Arm", "Hand", "Eye"]);
        }
    }
}

/// Adaptive keys against a uniform 30 fps bake of the same motion, both measured.
#[test]
fn adaptive_keys_against_uniform_30_fps() {
    let mut over = 0;
    let mut lines = Vec::new();
    for fig in FIGURES {
        let spec = fixture(&format!("paper/{fig}.json"));
        let (linear, e_lin) = round_trip("teapot.obj", &spec, Mode::Linear, "glb");
        let (cubic, e_cub) = round_trip("teapot.obj", &spec, Mode::Cubic, "glb");
        let (uniform, e_uni) = round_trip("teapot.obj", &spec, Mode::Dense(30.0), "glb");
        let tol = linear.report.tolerance;
        assert!(e_lin <= tol && e_cub <= tol);
        if e_uni > tol {
            over += 1;
        }
        let keys = |o: &BakeOutcome| o.report.channels[0].keys;
        assert!(keys(&cubic) < keys(&linear));
        lines.push(format!(
            "{fig}: linear {} keys ({e_lin:.2e}), cubic {} ({e_cub:.2e}), 30 fps {} ({e_uni:.2e}), tolerance {tol:.2e}",
            keys(&linear),
            keys(&cubic),
            keys(&uniform)
        ));
    }
    eprintln!("{}", lines.join("\n"));
    assert!(
        over >= 6,
        "the 30 fps bake exceeds the tolerance on only {over} of 9 figures"
    );
}

fn json_of(path: &Path) -> Value {
    let bytes = std::fs::read(path).unwrap();
    let json = if bytes.starts_with(b"glTF") {
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        bytes[20..20 + len].to_vec()
    } else {
        bytes
    };
    serde_json::from_slice(&json).unwrap()
}

#[test]
fn the_rest_of_the_document_survives() {
    let dir = tempfile::tempdir().unwrap();
    for (input, out) in [("hierarchy.gltf", "a.glb"), ("hierarchy.glb", "b.gltf")] {
        let out = dir.path().join(out);
        bake(
            &fixture(input),
            &fixture("hierarchy_targets.json"),
            &out,
            Mode::Linear,
        );
        let before = json_of(&fixture(input));
        let after = json_of(&out);
        for key in [
            "materials",
            "textures",
            "samplers",
            "cameras",
            "meshes",
            "extras",
            "extensionsUsed",
            "scenes",
        ] {
            assert_eq!(before[key], after[key], "{input}: {key}");
        }
        assert_eq!(
            before["animations"][0], after["animations"][0],
            "the Slide animation"
        );
        assert_eq!(after["animations"].as_array().unwrap().len(), 2);
        assert_eq!(after["animations"][1]["name"], "hierarchy_targets");
        // Node names and extras kept; Hand's matrix rewritten as TRS.
        for i in 0..5 {
            assert_eq!(before["nodes"][i]["name"], after["nodes"][i]["name"]);
            assert_eq!(before["nodes"][i]["extras"], after["nodes"][i]["extras"]);
        }
        assert!(after["nodes"][2].get("matrix").is_none());
        assert!(after["nodes"][2].get("translation").is_some());
        // The image bytes pass through: find them in the output's buffer.
        let png = std::fs::read(fixture("hierarchy.png")).unwrap();
        let bin = if out.extension().unwrap() == "glb" {
            let bytes = std::fs::read(&out).unwrap();
            let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
            bytes[28 + len..].to_vec()
        } else {
            std::fs::read(out.with_extension("bin")).unwrap()
        };
        let view =
            &after["bufferViews"][after["images"][0]["bufferView"].as_u64().unwrap() as usize];
        let (o, l) = (
            view["byteOffset"].as_u64().unwrap() as usize,
            view["byteLength"].as_u64().unwrap() as usize,
        );
        assert_eq!(&bin[o..o + l], png.as_slice(), "{input}: image bytes");
        // Mesh data decodes to the same positions.
        let a = gltf::Gltf::from_slice(&std::fs::read(fixture("hierarchy.glb")).unwrap()).unwrap();
        let blob = a.blob.clone().unwrap();
        let pos_in: Vec<[f32; 3]> = a
            .meshes()
            .next()
            .unwrap()
            .primitives()
            .next()
            .unwrap()
            .reader(|_| Some(&blob))
            .read_positions()
            .unwrap()
            .collect();
        let acc = &after["accessors"][after["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize];
        let view = &after["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let o = view["byteOffset"].as_u64().unwrap() as usize
            + acc.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
        let pos_out: Vec<[f32; 3]> = bin[o..o + 12 * pos_in.len()]
            .chunks(12)
            .map(|c| [0, 1, 2].map(|k| f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap())))
            .collect();
        assert_eq!(pos_in, pos_out);
    }
}

#[test]
fn obj_becomes_one_node_per_object_under_a_root_named_after_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.gltf");
    let outcome = bake(
        &fixture("teapot.obj"),
        &fixture("paper/fig5.json"),
        &out,
        Mode::Cubic,
    );
    assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
    let doc = json_of(&out);
    let nodes = doc["nodes"].as_array().unwrap();
    let root = nodes.iter().position(|n| n["name"] == "teapot").unwrap();
    assert_eq!(doc["scenes"][0]["nodes"], serde_json::json!([root]));
    let children: Vec<&str> = nodes[root]["children"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            nodes[c.as_u64().unwrap() as usize]["name"]
                .as_str()
                .unwrap()
        })
        .collect();
    assert_eq!(
        children,
        ["Rim", "Body", "Handle", "Spout", "Lid", "Bottom"]
    );
    let mats = doc["materials"].as_array().unwrap();
    let porcelain = mats.iter().find(|m| m["name"] == "porcelain").unwrap();
    let glaze = mats.iter().find(|m| m["name"] == "glaze").unwrap();
    assert!(porcelain["pbrMetallicRoughness"]["baseColorTexture"].is_object());
    let f = porcelain["pbrMetallicRoughness"]["baseColorFactor"]
        .as_array()
        .unwrap();
    assert!((f[0].as_f64().unwrap() - 0.9).abs() < 1e-6);
    assert!(
        (glaze["pbrMetallicRoughness"]["baseColorFactor"][3]
            .as_f64()
            .unwrap()
            - 0.85)
            .abs()
            < 1e-6
    );
    assert_eq!(glaze["alphaMode"], "BLEND");
    let anim = &doc["animations"][0];
    assert_eq!(anim["name"], "fig5");
    assert_eq!(anim["samplers"][0]["interpolation"], "CUBICSPLINE");
    assert_eq!(anim["channels"][0]["target"]["node"], root);
    // The texture image is carried into the .bin.
    let png = std::fs::read(fixture("teapot.png")).unwrap();
    let bin = std::fs::read(out.with_extension("bin")).unwrap();
    assert!(bin.windows(png.len()).any(|w| w == png.as_slice()));
}

#[test]
fn a_missing_mtl_or_image_is_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("m.obj"),
        "mtllib nowhere.mtl\no Quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("n.mtl"),
        "newmtl a\nKd 1 0 0\nmap_Kd missing.png\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("n.obj"),
        "mtllib n.mtl\no Quad\nusemtl a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n",
    )
    .unwrap();
    for (name, needle) in [("m", "nowhere.mtl"), ("n", "missing.png")] {
        let out = dir.path().join(format!("{name}.glb"));
        let o = bake(
            &dir.path().join(format!("{name}.obj")),
            &fixture("paper/fig1a.json"),
            &out,
            Mode::Linear,
        );
        assert!(
            o.warnings.iter().any(|w| w.contains(needle)),
            "{:?}",
            o.warnings
        );
        assert!(out.exists());
    }
}

/// The verification is not vacuous: a file whose keys were tampered with fails it.
#[test]
fn verify_catches_a_tampered_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.gltf");
    let spec = fixture("paper/fig2a.json");
    bake(&fixture("teapot.obj"), &spec, &out, Mode::Linear);
    let doc = json_of(&out);
    let sampler = &doc["animations"][0]["samplers"][0];
    let acc = &doc["accessors"][sampler["output"].as_u64().unwrap() as usize];
    let view = &doc["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let offset = view["byteOffset"].as_u64().unwrap() as usize + 12 * 5; // key 5, x
    let mut bin = std::fs::read(out.with_extension("bin")).unwrap();
    let v = f32::from_le_bytes(bin[offset..offset + 4].try_into().unwrap()) + 0.01;
    bin[offset..offset + 4].copy_from_slice(&v.to_le_bytes());
    std::fs::write(out.with_extension("bin"), &bin).unwrap();
    let report = run_verify(&VerifyJob {
        output: out.clone(),
        spec: spec.clone(),
        input: fixture("teapot.obj"),
        tolerance: None,
        player: Player::Gltf,
    })
    .unwrap();
    assert!(!report.passed());
    assert!(report.max_error > 0.005, "{}", report.max_error);
}

/// At a C0 knot (multiplicity 2 in a quadratic B-spline: `camera_orbit` at 1 s), LINEAR and
/// CUBICSPLINE bakes both put a key on the knot, and the cubic one's in- and out-tangents
/// there are the one-sided derivatives, which differ.
#[test]
fn keys_sit_on_c0_knots_with_one_sided_tangents() {
    let dir = tempfile::tempdir().unwrap();
    for mode in [Mode::Linear, Mode::Cubic] {
        let out = dir.path().join("k.glb");
        bake(
            &fixture("hierarchy.glb"),
            &fixture("hierarchy_targets.json"),
            &out,
            mode,
        );
        let g = gltf::Gltf::from_slice(&std::fs::read(&out).unwrap()).unwrap();
        let blob = g.blob.clone().unwrap();
        let anim = g
            .animations()
            .find(|a| a.name() == Some("hierarchy_targets"))
            .unwrap();
        let ch = anim
            .channels()
            .find(|c| {
                c.target().node().name() == Some("Eye")
                    && c.target().property() == gltf::animation::Property::Translation
            })
            .unwrap();
        let reader = ch.reader(|_| Some(&blob));
        let times: Vec<f32> = reader.read_inputs().unwrap().collect();
        let k = times
            .iter()
            .position(|&t| t == 1.0)
            .expect("a key on the knot");
        if let Mode::Cubic = mode {
            let Some(gltf::animation::util::ReadOutputs::Translations(v)) = reader.read_outputs()
            else {
                panic!()
            };
            let v: Vec<[f32; 3]> = v.collect();
            let (a, b) = (glam::Vec3::from(v[3 * k]), glam::Vec3::from(v[3 * k + 2]));
            assert!((a - b).length() > 0.5, "in {a} out {b}");
            // The in-tangent matches the left difference quotient of the played values.
            let (v0, v1) = (
                glam::Vec3::from(v[3 * (k - 1) + 1]),
                glam::Vec3::from(v[3 * k + 1]),
            );
            let slope = (v1 - v0) / (times[k] - times[k - 1]);
            assert!(slope.dot(a) > 0.0 && slope.dot(b) < slope.dot(a) * 2.0);
        }
    }
}
