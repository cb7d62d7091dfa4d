//! The glTF/GLB loader on arbitrary bytes (the GLB header is checked before the gltf crate,
//! whose `Glb::from_slice` panics in debug builds on a header length under 12).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(doc) = ratmotion::io::gltf_read::from_bytes(data, std::path::Path::new("fuzz.glb")) {
        let _ = ratmotion::scene::SceneGraph::of(&doc);
    }
});
