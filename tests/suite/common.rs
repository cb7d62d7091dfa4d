//! Helpers shared by the suite: files (GLB and glTF parts, accessors, images), the binary, the
//! fixtures and temporary folders; and, from `strategies`, random motions for property tests
//! and sign-free pose comparisons.
#![allow(dead_code)]

pub use crate::strategies::*;

/// A GLB file of `json` and the buffer `bin` (both padded as the container requires).
pub fn glb(json: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut text = serde_json::to_vec(json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let chunk = |n: usize| u32::try_from(n).unwrap().to_le_bytes();
    let mut out = Vec::with_capacity(28 + text.len() + bin.len());
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&chunk(28 + text.len() + bin.len()));
    out.extend_from_slice(&chunk(text.len()));
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&chunk(bin.len()));
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A GLB file's JSON chunk and its binary chunk.
pub fn glb_parts(path: &std::path::Path) -> (serde_json::Value, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    let bin = bytes.get(20 + len + 8..).unwrap_or(&[]).to_vec();
    (json, bin)
}

/// The binary under test.
pub fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_ratmotion"))
}

/// A file of `fixtures/`.
pub fn fixture(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

/// A fresh, empty temporary folder for one test: `ratmotion-{suite}-{pid}-{name}`.
pub fn temp_dir(suite: &str, name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ratmotion-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A glTF file's JSON and its buffer 0: a GLB's chunks, or a `.gltf` with its buffer in a file
/// beside it or in a data URI.
pub fn gltf_parts(path: &std::path::Path) -> (serde_json::Value, Vec<u8>) {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
    {
        return glb_parts(path);
    }
    use base64::Engine;
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let bin = match json["buffers"][0]["uri"].as_str() {
        None => Vec::new(),
        Some(u) if u.starts_with("data:") => base64::engine::general_purpose::STANDARD
            .decode(u.split_once(',').unwrap().1)
            .unwrap(),
        Some(u) => std::fs::read(path.parent().unwrap().join(u)).unwrap(),
    };
    (json, bin)
}

/// A JSON number as an index or a size.
pub fn index(v: &serde_json::Value) -> usize {
    usize::try_from(v.as_u64().unwrap()).unwrap()
}

/// The bytes of the elements of accessor `i` (tightly packed, as animation data is).
pub fn accessor_bytes(json: &serde_json::Value, bin: &[u8], i: usize) -> Vec<u8> {
    let a = &json["accessors"][i];
    let v = &json["bufferViews"][index(&a["bufferView"])];
    let width = match a["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        _ => 4,
    };
    let size = match a["componentType"].as_u64().unwrap() {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    };
    let offset = |x: &serde_json::Value| x.as_u64().map_or(0, |_| index(x));
    let start = offset(&v["byteOffset"]) + offset(&a["byteOffset"]);
    bin[start..start + index(&a["count"]) * width * size].to_vec()
}

/// The bytes of image `i`: its buffer view's, or the file its URI names beside `path`.
pub fn image_bytes(
    path: &std::path::Path,
    json: &serde_json::Value,
    bin: &[u8],
    i: usize,
) -> Vec<u8> {
    let image = &json["images"][i];
    match image["uri"].as_str() {
        Some(u) => std::fs::read(path.parent().unwrap().join(u)).unwrap(),
        None => {
            let v = &json["bufferViews"][index(&image["bufferView"])];
            let start = v["byteOffset"]
                .as_u64()
                .map_or(0, |_| index(&v["byteOffset"]));
            bin[start..start + index(&v["byteLength"])].to_vec()
        }
    }
}
