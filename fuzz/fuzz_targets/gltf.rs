//! The glTF/GLB loader on arbitrary bytes (the GLB header is checked before the gltf crate,
//! whose `Glb::from_slice` panics in debug builds on a header length under 12), then the
//! typed view's readers: the scene graph with every node's geometry (quantized and compressed
//! positions, skins, instancing, morph targets), every mesh's triangles and every channel's
//! data (and again after decoding meshopt-compressed keys, with the check of the animations
//! against the glTF rules that the commands make); then, on every document that loads, a
//! whole-model bake and its verification, which must pass.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ratmotion::{bake, BakeOptions, Interpolation, Player, Tolerance};
use ratmotion::{verify, Baked};

const SPEC: &str = r#"{"name": "fuzz", "kind": "bezier", "duration": 1.0, "poses": [
    {"translation": [0, 0, 0]},
    {"translation": [1, 0.5, 0], "rotation": {"axis": [0, 0, 1], "angle_deg": 70}, "weight": [2, 1]},
    {"translation": [2, 0, 1], "rotation": {"axis": [1, 1, 0], "angle_deg": 140}}]}"#;

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("fuzz.glb");
    let Ok(loaded) = ratmotion::from_bytes(data, path) else {
        return;
    };
    let bin = &loaded.document.bin;
    for (a, anim) in loaded.view.animations.iter().enumerate() {
        for c in 0..anim.channels.len() {
            let _ = loaded.view.channel_data(bin, a, c);
        }
    }
    // The meshopt-compressed keys decoded (as reduce, fit and verify --against do), then read.
    let mut decoded = loaded.clone();
    if decoded.decode_animations(path).is_ok() {
        for (a, anim) in decoded.view.animations.iter().enumerate() {
            for c in 0..anim.channels.len() {
                let _ = decoded.view.channel_data(&decoded.document.bin, a, c);
            }
            for p in &anim.pointers {
                let _ = decoded.view.key_times(&decoded.document.bin, p.input);
            }
        }
        // The check every command that plays animations makes (issue #25), and info's list.
        let _ = decoded.check_animations(path);
        let _ = decoded.animation_problems();
    }
    let Ok(graph) = loaded.view.scene_graph(bin) else {
        return;
    };
    for n in 0..graph.nodes.len() {
        let _ = loaded.view.triangles(bin, n);
    }
    let spec_path = std::path::Path::new("fuzz.json");
    let spec = ratmotion::SpecFile::parse(SPEC.as_bytes(), spec_path).expect("the spec");
    let Ok(placements) = ratmotion::job::placements(&spec, loaded.source, spec_path) else {
        return;
    };
    let opts = BakeOptions {
        rotations: ratmotion::Rotations::Float,
        interpolation: Interpolation::Linear,
        player: Player::Gltf,
        tolerance: None,
        dense_fps: None,
    };
    let Ok((doc, baked_report)) = bake(
        loaded.document.clone(),
        &graph,
        &placements,
        "fuzz",
        &opts,
        &mut |_| {},
    ) else {
        return; // no scene, a shared root, a tolerance f32 cannot hold: errors, fine
    };
    let view = ratmotion::GltfView::new(&doc).expect("the bake is a valid document");
    let baked = Baked {
        view: &view,
        bin: &doc.bin,
    };
    let tolerance = Tolerance::new(baked_report.tolerance).ok();
    let report = verify(baked, &graph, &placements, "fuzz", tolerance, opts.player)
        .expect("verify reads what bake wrote");
    assert!(
        report.passed(),
        "verify failed: {} > {} ({:?})",
        report.max_error,
        report.tolerance,
        report.problems
    );
});
