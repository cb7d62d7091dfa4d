//! The glTF/GLB loader on arbitrary bytes (the GLB header is checked before the gltf crate,
//! whose `Glb::from_slice` panics in debug builds on a header length under 12), then the
//! typed view's readers: the scene graph, every mesh's triangles and every channel's data.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("fuzz.glb");
    if let Ok(loaded) = ratmotion::io::from_bytes(data, path) {
        let bin = &loaded.document.bin;
        if let Ok(graph) = loaded.view.scene_graph(bin) {
            for n in 0..graph.nodes.len() {
                let _ = loaded.view.triangles(bin, n);
            }
        }
        for (a, anim) in loaded.view.animations.iter().enumerate() {
            for c in 0..anim.channels.len() {
                let _ = loaded.view.channel_data(bin, a, c);
            }
        }
    }
});
