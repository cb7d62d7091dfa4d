//! One certificate (issue #24): on random animations, what `reduce` says of the file it writes
//! is what `verify --against` finds on it, at least what sampling finds, and a file against
//! its own copy certifies 0.
//!
//! The animations are chains of up to 12 animated joints (a box at the end of the chain),
//! each joint's translation and rotation keyed LINEAR or CUBICSPLINE at random times, the
//! rotations stored as floats (some off unit length by up to 1.5e-4, as exporters writing few
//! decimals leave them) or as normalized int8 or int16.
#![allow(clippy::cast_possible_truncation)]

use glam::{DQuat, DVec3};
use proptest::prelude::*;
use serde_json::{json, Map, Value};

use ratmotion::{reduce, ReduceOptions};
use ratmotion::{verify_against, Baked};
use ratmotion::{Document, GltfView};
use ratmotion::{Interpolation, Player, Rotations};

/// How a joint's rotation keys are stored.
#[derive(Clone, Copy, Debug)]
enum Stored {
    Float,
    OffUnit,
    Int8,
    Int16,
}

#[derive(Clone, Debug)]
struct Joint {
    keys: usize,
    cubic: bool,
    stored: Stored,
    /// Turn rate (rad/s) about an axis, and the translation's sway.
    rate: f64,
    axis: DVec3,
    sway: f64,
    phase: f64,
}

fn joint() -> impl Strategy<Value = Joint> {
    (
        2usize..40,
        any::<bool>(),
        0u8..4,
        0.0..3.0f64,
        (-1.0..1.0f64, -1.0..1.0f64, 0.2..1.0f64),
        0.0..0.3f64,
        0.0..6.0f64,
    )
        .prop_map(|(keys, cubic, s, rate, (x, y, z), sway, phase)| Joint {
            keys,
            cubic,
            stored: [Stored::Float, Stored::OffUnit, Stored::Int8, Stored::Int16][s as usize],
            rate,
            axis: DVec3::new(x, y, z).normalize(),
            sway,
            phase,
        })
}

/// A glTF document of a chain of `joints` (each a unit further along x), a box at its end.
fn chain(joints: &[Joint]) -> Document {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut push = |bytes: Vec<u8>, acc: Value| -> usize {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()}));
        bin.extend(bytes);
        let mut acc = acc;
        acc["bufferView"] = json!(views.len() - 1);
        accessors.push(acc);
        accessors.len() - 1
    };
    let f32s =
        |v: &[f64]| -> Vec<u8> { v.iter().flat_map(|&x| (x as f32).to_le_bytes()).collect() };
    let corners = [-0.2, 0.2];
    let pos: Vec<f64> = (0..8)
        .flat_map(|i| [corners[i & 1], corners[(i >> 1) & 1], corners[(i >> 2) & 1]])
        .collect();
    let position = push(
        f32s(&pos),
        json!({"componentType": 5126, "count": 8, "type": "VEC3",
               "min": [-0.2, -0.2, -0.2], "max": [0.2, 0.2, 0.2]}),
    );
    let indices: Vec<u8> = [0u16, 1, 2, 1, 3, 2, 4, 5, 6, 5, 7, 6]
        .iter()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let index = push(
        indices,
        json!({"componentType": 5123, "count": 12, "type": "SCALAR"}),
    );
    let mut nodes = Vec::new();
    let (mut samplers, mut channels) = (Vec::new(), Vec::new());
    for (k, j) in joints.iter().enumerate() {
        let times: Vec<f64> = (0..j.keys)
            .map(|i| 2.0 * i as f64 / (j.keys - 1) as f64)
            .collect();
        let t_acc = push(
            f32s(&times),
            json!({"componentType": 5126, "count": j.keys, "type": "SCALAR",
                   "min": [0.0], "max": [2.0f32]}),
        );
        let per = if j.cubic { 3 } else { 1 };
        let mut tr = Vec::new();
        let mut rot = Vec::new();
        for &t in &times {
            let d = DVec3::new(1.0, j.sway * (t + j.phase).sin(), 0.0);
            let q = DQuat::from_axis_angle(j.axis, j.rate * t + 0.3 * j.phase);
            let q = match j.stored {
                Stored::OffUnit => q * (1.0 + 1.5e-4 * (t * 7.0).sin()),
                _ => q,
            };
            for part in 0..per {
                let value = !j.cubic || part == 1;
                let v = if value { d.to_array() } else { [0.0; 3] };
                tr.extend(v);
                let r = if value { q.to_array() } else { [0.0; 4] };
                rot.extend(r);
            }
        }
        let n = j.keys * per;
        let out_t = push(
            f32s(&tr),
            json!({"componentType": 5126, "count": n, "type": "VEC3"}),
        );
        let out_r = match j.stored {
            Stored::Int8 => push(
                rot.iter()
                    .map(|&x| ((x * 127.0).round() as i8) as u8)
                    .collect(),
                json!({"componentType": 5120, "normalized": true, "count": n, "type": "VEC4"}),
            ),
            Stored::Int16 => push(
                rot.iter()
                    .flat_map(|&x| ((x * 32767.0).round() as i16).to_le_bytes())
                    .collect(),
                json!({"componentType": 5122, "normalized": true, "count": n, "type": "VEC4"}),
            ),
            _ => push(
                f32s(&rot),
                json!({"componentType": 5126, "count": n, "type": "VEC4"}),
            ),
        };
        let interp = if j.cubic { "CUBICSPLINE" } else { "LINEAR" };
        samplers.push(json!({"input": t_acc, "output": out_t, "interpolation": interp}));
        samplers.push(json!({"input": t_acc, "output": out_r, "interpolation": interp}));
        channels.push(json!({"sampler": 2 * k, "target": {"node": k, "path": "translation"}}));
        channels.push(json!({"sampler": 2 * k + 1, "target": {"node": k, "path": "rotation"}}));
        let mut node = json!({"name": format!("joint{k}"), "translation": [1.0, 0.0, 0.0]});
        if k + 1 < joints.len() {
            node["children"] = json!([k + 1]);
        } else {
            node["mesh"] = json!(0);
        }
        nodes.push(node);
    }
    let mut json = Map::new();
    json.insert("asset".into(), json!({"version": "2.0"}));
    json.insert("scene".into(), json!(0));
    json.insert("scenes".into(), json!([{"nodes": [0]}]));
    json.insert("nodes".into(), Value::Array(nodes));
    json.insert(
        "meshes".into(),
        json!([{"primitives": [{"attributes": {"POSITION": position}, "indices": index}]}]),
    );
    json.insert("accessors".into(), Value::Array(accessors));
    json.insert("bufferViews".into(), Value::Array(views));
    json.insert("buffers".into(), json!([{"byteLength": bin.len()}]));
    json.insert(
        "animations".into(),
        json!([{"name": "chain", "samplers": samplers, "channels": channels}]),
    );
    Document { json, bin }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    #[test]
    #[ignore = "heavy (about 10 s): `cargo test -- --ignored` runs it, as CI does"]
    fn reduce_says_what_verify_against_finds(
        joints in prop::collection::vec(joint(), 1..12),
        cubic in any::<bool>(),
        short in any::<bool>(),
    ) {
        let doc = chain(&joints);
        let view = GltfView::new(&doc).unwrap();
        let graph = view.scene_graph(&doc.bin).unwrap();
        let opts = ReduceOptions {
            tolerance: Some(2e-3),
            interpolation: if cubic { Interpolation::Cubic } else { Interpolation::Linear },
            player: Player::Gltf,
            rotations: if short { Rotations::Short } else { Rotations::Float },
            animations: Vec::new(),
        };
        let (out, report) = reduce(doc.clone(), &view, &graph, &opts).unwrap();
        let out_view = GltfView::new(&out).unwrap();
        let v = verify_against(
            Baked { view: &out_view, bin: &out.bin },
            Baked { view: &view, bin: &doc.bin },
            &[],
            Some(2e-3),
            Player::Gltf,
        )
        .unwrap();
        prop_assert_eq!(v.certified_error, report.animations[0].certified_error);
        // The bound summed along the chain time by time holds where it is sampled densely.
        prop_assert!(v.max_error <= v.certified_error, "{:?}", v);
        prop_assert_eq!(report.within_tolerance, v.passed(), "{:?}", v);
        prop_assert!(report.within_tolerance, "{:?}", report);
        // The input against itself.
        let same = verify_against(
            Baked { view: &view, bin: &doc.bin },
            Baked { view: &view, bin: &doc.bin },
            &[],
            Some(2e-3),
            Player::Gltf,
        )
        .unwrap();
        prop_assert_eq!(same.certified_error, 0.0);
        prop_assert_eq!(same.max_error, 0.0);
    }
}
