//! `reduce` on any glTF/GLB that loads (its meshopt-compressed keys decoded and its animations
//! checked against the glTF rules, as the command does), with LINEAR, LINEAR with 16-bit rotations, CUBICSPLINE keys or LINEAR keys for
//! Blender's player (by the input's length), then `verify --against` of what it wrote against
//! the input, with the same player: re-keying never panics, what it writes is a document the
//! view reads, and where the input passes `verify --against` itself and reduce says it is
//! within, `verify --against` certifies it within with the very bound reduce reported.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ratmotion::bake::{Interpolation, Player, Rotations};
use ratmotion::reduce::{reduce, ReduceOptions};
use ratmotion::verify::{verify_against, Baked, Outcome};

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("fuzz.glb");
    let Ok(mut loaded) = ratmotion::io::from_bytes(data, path) else {
        return;
    };
    // As the command: keys decoded, then the animations checked against the glTF rules.
    if loaded.decode_animations(path).is_err() || loaded.check_animations(path).is_err() {
        return;
    }
    let Ok(graph) = loaded.scene_graph(path) else {
        return;
    };
    let (interpolation, rotations, player) = match data.len() % 4 {
        0 => (Interpolation::Linear, Rotations::Float, Player::Gltf),
        1 => (Interpolation::Linear, Rotations::Short, Player::Gltf),
        2 => (Interpolation::Cubic, Rotations::Float, Player::Gltf),
        _ => (Interpolation::Linear, Rotations::Float, Player::Blender),
    };
    let opts = ReduceOptions {
        tolerance: None,
        interpolation,
        player,
        rotations,
        animations: Vec::new(),
    };
    // No animations, a tolerance f32 cannot hold, keys it cannot read: errors, fine.
    let Ok((doc, report)) = reduce(loaded.document.clone(), &loaded.view, &graph, &opts) else {
        return;
    };
    assert!(report.tolerance.is_finite() && report.tolerance > 0.0);
    let view = ratmotion::GltfView::new(&doc).expect("reduce writes a document the view reads");
    let out = Baked {
        view: &view,
        bin: &doc.bin,
    };
    let input = Baked {
        view: &loaded.view,
        bin: &loaded.document.bin,
    };
    // An input that verify --against does not pass against itself (a problem of its own that
    // the keys kept carry over, such as times whose min/max are not exact) is no oracle.
    let tolerance = Some(report.tolerance);
    match verify_against(input, input, &[], tolerance, Player::Gltf) {
        Ok(v) if v.outcome == Outcome::Within => {}
        _ => return,
    }
    // Blender's nlerp of keys that could not be re-keyed may leave the output beyond: said.
    if !report.within_tolerance {
        assert!(player == Player::Blender, "reduce said beyond: {report:?}");
        return;
    }
    let Ok(v) = verify_against(out, input, &[], tolerance, player) else {
        return; // what verify --against cannot compare (another node tree): said, fine
    };
    // One certificate (issue #24): reduce's bound is the one verify --against finds.
    let said = report
        .animations
        .iter()
        .map(|a| a.certified_error)
        .fold(0.0, f64::max);
    assert_eq!(
        v.certified_error, said,
        "reduce said certified {said}, verify --against {}",
        v.certified_error
    );
    assert!(
        v.outcome == Outcome::Within,
        "reduce said within, verify --against {:?}: sampled {} certified {} of {} ({:?})",
        v.outcome,
        v.max_error,
        v.certified_error,
        v.tolerance,
        v.problems,
    );
});
