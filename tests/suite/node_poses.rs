//! Poses written as `{"node": NAME}` (issue #14): read off the rest transforms of a glTF
//! scene's nodes (fixtures/empties.gltf), against the same spec written out by hand from the
//! fixture's own numbers, and the refusals.

use crate::common;
use common::{bin, fixture};

use std::path::{Path, PathBuf};
use std::process::Output;

use glam::{DMat4, DQuat, DVec3};
use serde_json::{json, Value};

fn dir(name: &str) -> PathBuf {
    common::temp_dir("nodes", name)
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

/// The fixture's nodes as its JSON writes them: name -> (local matrix, parent name).
fn fixture_nodes() -> Vec<(String, DMat4, Option<String>)> {
    let j: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("empties.gltf")).unwrap()).unwrap();
    let nodes = j["nodes"].as_array().unwrap();
    let v3 = |v: &Value, d: f64| {
        v.as_array().map_or(DVec3::splat(d), |a| {
            DVec3::new(
                a[0].as_f64().unwrap(),
                a[1].as_f64().unwrap(),
                a[2].as_f64().unwrap(),
            )
        })
    };
    let parent = |i: usize| {
        nodes.iter().find_map(|n| {
            n["children"]
                .as_array()
                .filter(|c| c.iter().any(|x| x.as_u64() == Some(i as u64)))
                .map(|_| n["name"].as_str().unwrap().to_string())
        })
    };
    nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let r = n["rotation"].as_array().map_or(DQuat::IDENTITY, |a| {
                DQuat::from_xyzw(
                    a[0].as_f64().unwrap(),
                    a[1].as_f64().unwrap(),
                    a[2].as_f64().unwrap(),
                    a[3].as_f64().unwrap(),
                )
            });
            let m = DMat4::from_scale_rotation_translation(
                v3(&n["scale"], 1.0),
                r,
                v3(&n["translation"], 0.0),
            );
            (n["name"].as_str().unwrap().to_string(), m, parent(i))
        })
        .collect()
}

/// A node's world matrix at rest, by walking its parents.
fn world(name: &str) -> DMat4 {
    let nodes = fixture_nodes();
    let mut m = DMat4::IDENTITY;
    let mut at = Some(name.to_string());
    while let Some(n) = at {
        let (_, local, parent) = nodes.iter().find(|x| x.0 == n).unwrap().clone();
        m = local * m;
        at = parent;
    }
    m
}

/// A pose object as a hand-written spec has it.
fn written(m: DMat4) -> Value {
    let (_, r, t) = m.to_scale_rotation_translation();
    json!({"translation": t.to_array(), "rotation": {"quaternion": [r.x, r.y, r.z, r.w]}})
}

fn frames(spec: &Path, scene: Option<&Path>) -> Vec<Vec<f64>> {
    let mut c = bin();
    c.args(["frames", "--fps", "30", "-o", "-", "--motion"])
        .arg(spec);
    if let Some(s) = scene {
        c.arg("--scene").arg(s);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    v["motions"][0]["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            f["matrix"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

#[test]
fn node_poses_give_the_frames_of_the_same_spec_written_out_by_hand() {
    let d = dir("same");
    let spec: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("empties_spec.json")).unwrap())
            .unwrap();
    // With its target `Cube` (a child of `Rig`): each node's world transform in Rig's frame.
    let rig = world("Rig").inverse();
    let mut hand = spec.clone();
    for p in hand["poses"].as_array_mut().unwrap() {
        let name = p["node"].as_str().unwrap().to_string();
        let mut w = written(rig * world(&name));
        if let Some(weight) = p.get("weight") {
            w["weight"] = weight.clone();
        }
        *p = w;
    }
    let hand_path = d.join("hand.json");
    std::fs::write(&hand_path, serde_json::to_string_pretty(&hand).unwrap()).unwrap();
    let a = frames(
        &fixture("empties_spec.json"),
        Some(&fixture("empties.gltf")),
    );
    let b = frames(&hand_path, None);
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 50);
    for (x, y) in a.iter().zip(&b) {
        for (p, q) in x.iter().zip(y) {
            assert!((p - q).abs() < 1e-12, "{p} vs {q}");
        }
    }
    // Where the target will be: at the ends, Rig's world times the motion's pose is the
    // empty's own world transform.
    for (frame, empty) in [(&a[0], "P0"), (a.last().unwrap(), "P3")] {
        let placed = world("Rig") * DMat4::from_cols_slice(frame);
        let want = world(empty);
        for (p, q) in placed.to_cols_array().iter().zip(want.to_cols_array()) {
            assert!((p - q).abs() < 1e-12, "{empty}: {p} vs {q}");
        }
    }
    // Without a target: world transforms.
    let mut whole = spec.clone();
    whole.as_object_mut().unwrap().remove("target");
    let whole_path = d.join("whole.json");
    std::fs::write(&whole_path, whole.to_string()).unwrap();
    let mut hand_whole = whole.clone();
    for p in hand_whole["poses"].as_array_mut().unwrap() {
        let name = p["node"].as_str().unwrap().to_string();
        let mut w = written(world(&name));
        if let Some(weight) = p.get("weight") {
            w["weight"] = weight.clone();
        }
        *p = w;
    }
    let hand_whole_path = d.join("hand_whole.json");
    std::fs::write(&hand_whole_path, hand_whole.to_string()).unwrap();
    let a = frames(&whole_path, Some(&fixture("empties.gltf")));
    let b = frames(&hand_whole_path, None);
    for (x, y) in a.iter().zip(&b) {
        for (p, q) in x.iter().zip(y) {
            assert!((p - q).abs() < 1e-12, "{p} vs {q}");
        }
    }
}

#[test]
fn bake_and_verify_read_node_poses_off_their_gltf_input() {
    let d = dir("bake");
    let out = d.join("out.glb");
    let spec = fixture("empties_spec.json");
    let input = fixture("empties.gltf");
    let o = bin()
        .arg("bake")
        .arg(&input)
        .arg("--motion")
        .arg(&spec)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin()
        .arg("verify")
        .arg(&out)
        .arg("--motion")
        .arg(&spec)
        .arg("--input")
        .arg(&input)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["outcome"], "within", "{v}");
    // preview and trajectory take --scene as frames does.
    let svg = d.join("preview.svg");
    let o = bin()
        .arg("preview")
        .arg("--motion")
        .arg(&spec)
        .arg("--scene")
        .arg(&input)
        .arg("-o")
        .arg(&svg)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin()
        .args([
            "trajectory",
            "--point",
            "0",
            "0",
            "0",
            "-o",
            "-",
            "--motion",
        ])
        .arg(&spec)
        .arg("--scene")
        .arg(&input)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn node_poses_that_cannot_be_read_are_refused_with_the_place_and_write_nothing() {
    let d = dir("bad");
    let scene = fixture("empties.gltf");
    let cases: Vec<(Value, Vec<&str>)> = vec![
        (
            json!({"poses": [{"node": "P0"}, {"node": "Nope"}]}),
            vec!["poses[1].node", "no node named `Nope`", "`P0`", "`Scaled`"],
        ),
        (
            json!({"poses": [{"node": "P0", "translation": [1, 0, 0]}, {"node": "P1"}]}),
            vec!["poses[0].node", "never both"],
        ),
        (
            json!({"poses": [{"node": "P0"}, {"node": "Scaled"}]}),
            vec!["poses[1].node", "`Scaled`", "scale [2, 2, 2]", "must be 1"],
        ),
        (
            json!({"target": "Nope", "poses": [{"node": "P0"}, {"node": "P1"}]}),
            vec!["target: ", "no node named `Nope`"],
        ),
    ];
    for (k, (spec, says)) in cases.iter().enumerate() {
        let path = d.join(format!("bad{k}.json"));
        std::fs::write(&path, spec.to_string()).unwrap();
        let out = d.join(format!("out{k}.json"));
        let o = bin()
            .args(["frames", "--fps", "10", "--motion"])
            .arg(&path)
            .arg("--scene")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(&format!("bad{k}.json")), "{e}");
        for s in says {
            assert!(e.contains(s), "{k}: `{s}` not in {e}");
        }
        assert!(!out.exists());
    }
    // No scene to read them from: the message says where they come from.
    let o = run(&[
        "frames",
        "--fps",
        "10",
        "--motion",
        fixture("empties_spec.json").to_str().unwrap(),
        "-o",
        d.join("x.json").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--scene"), "{e}");
    // An OBJ input has no nodes.
    let o = run(&[
        "bake",
        fixture("teapot.obj").to_str().unwrap(),
        "--motion",
        fixture("empties_spec.json").to_str().unwrap(),
        "-o",
        d.join("x.glb").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.join("x.glb").exists());
}
