//! Bake then verify on arbitrary valid specs (any spec the parser accepts): the verification
//! must pass. The mesh is the teapot fixture.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ratmotion::{bake, BakeOptions, Interpolation, Player, Tolerance};
use ratmotion::{verify, Baked};

fuzz_target!(|data: &[u8]| {
    if data.len() < 2 {
        return;
    }
    let Ok(spec) = ratmotion::SpecFile::parse(&data[1..], std::path::Path::new("fuzz.json"))
    else {
        return;
    };
    // Keep each run short: skip very long motions.
    if spec.motions.iter().any(|m| {
        use ratmotion::Motion;
        let (a, b) = m.motion.domain();
        b - a > 100.0 || a < 0.0
    }) {
        return;
    }
    let teapot = ratmotion::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/teapot.obj"
    )))
    .expect("teapot");
    let opts = BakeOptions {
        rotations: ratmotion::Rotations::Float,
        interpolation: if data[0] & 1 == 0 {
            Interpolation::Linear
        } else {
            Interpolation::Cubic
        },
        player: if data[0] & 2 == 0 || data[0] & 1 == 1 {
            Player::Gltf
        } else {
            Player::Blender
        },
        tolerance: Some(Tolerance::new(0.05).expect("a tolerance")),
        dense_fps: None,
    };
    let spec_path = std::path::Path::new("fuzz.json");
    let Ok(placements) = ratmotion::job::placements(&spec, teapot.source, spec_path) else {
        return; // several motions, or a target, on an OBJ: an error, fine
    };
    let graph = teapot
        .view
        .scene_graph(&teapot.document.bin)
        .expect("graph");
    let Ok((doc, _)) = bake(
        teapot.document.clone(),
        &graph,
        &placements,
        "fuzz",
        &opts,
        &mut |_| {},
    ) else {
        return; // e.g. a tolerance below what f32 can hold for a far-away motion: an error, fine
    };
    let view = ratmotion::GltfView::new(&doc).expect("the bake is a valid document");
    let baked = Baked {
        view: &view,
        bin: &doc.bin,
    };
    let report = verify(
        baked,
        &graph,
        &placements,
        "fuzz",
        opts.tolerance,
        opts.player,
    )
    .expect("verify reads what bake wrote");
    assert!(
        report.passed(),
        "verify failed: {} > {} ({:?})",
        report.max_error,
        report.tolerance,
        report.problems
    );
});
