//! Textures whose image an extension supplies (issue #25): `KHR_texture_basisu` (KTX2),
//! `EXT_texture_webp`, `EXT_texture_avif` and `MSFT_texture_dds`, without a fallback (the
//! texture has no `source`, as the Khronos samples write it) in GLB and with a PNG fallback
//! in `.gltf` with image files beside it (`fixtures/textures/`, by `make.mjs`). `info`, `bake`
//! (to GLB and to `.gltf`), `verify` and `reduce` take each, and what they write holds the
//! images byte for byte, the textures and the extension lists as they were.

use crate::common;

use std::path::{Path, PathBuf};

use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/textures")
        .join(name)
}

const FILES: &[&str] = &[
    "basisu.glb",
    "webp.glb",
    "avif.glb",
    "dds.glb",
    "basisu_fallback.gltf",
    "webp_fallback.gltf",
    "avif_fallback.gltf",
    "dds_fallback.gltf",
];

/// The images' bytes, the textures, and the extension lists of a file.
fn textures(path: &Path) -> (Vec<Vec<u8>>, Value, Value, Value) {
    let (json, bin) = common::gltf_parts(path);
    let images = (0..json["images"].as_array().unwrap().len())
        .map(|i| common::image_bytes(path, &json, &bin, i))
        .collect();
    (
        images,
        json["textures"].clone(),
        json["extensionsUsed"].clone(),
        json["extensionsRequired"].clone(),
    )
}

fn ok(args: &[&std::ffi::OsStr]) -> String {
    let o = common::bin().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn images_from_extensions_pass_every_command_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let motion = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper/fig1a.json");
    for file in FILES {
        let input = fixture(file);
        let before = textures(&input);
        assert!(!before.0.is_empty() && before.0.iter().all(|b| !b.is_empty()));
        let text = ok(&["info".as_ref(), input.as_os_str()]);
        assert!(text.contains("1 node (1 with a mesh)"), "{file}: {text}");
        let stem = file.replace('.', "_");
        for out in [format!("{stem}.glb"), format!("{stem}.gltf")] {
            let out = dir.path().join(out);
            ok(&[
                "bake".as_ref(),
                input.as_os_str(),
                "--motion".as_ref(),
                motion.as_os_str(),
                "-o".as_ref(),
                out.as_os_str(),
            ]);
            assert_eq!(textures(&out), before, "bake {file} -> {}", out.display());
            let (json, _) = common::gltf_parts(&out);
            let (json_in, _) = common::gltf_parts(&input);
            for (i, image) in json["images"].as_array().unwrap().iter().enumerate() {
                // A declared type stands; an image file's type is its bytes'.
                let declared = &json_in["images"][i]["mimeType"];
                if declared.is_string() {
                    assert_eq!(&image["mimeType"], declared, "{file}");
                }
            }
            ok(&[
                "verify".as_ref(),
                out.as_os_str(),
                "--motion".as_ref(),
                motion.as_os_str(),
                "--input".as_ref(),
                input.as_os_str(),
            ]);
        }
        let reduced = dir.path().join(format!("{stem}_reduced.glb"));
        ok(&[
            "reduce".as_ref(),
            input.as_os_str(),
            "-o".as_ref(),
            reduced.as_os_str(),
        ]);
        assert_eq!(textures(&reduced), before, "reduce {file}");
    }
}

#[test]
fn image_files_are_typed_by_their_bytes_when_they_move_into_the_buffer() {
    let dir = tempfile::tempdir().unwrap();
    let motion = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper/fig1a.json");
    for (file, mime) in [
        ("basisu_fallback.gltf", "image/ktx2"),
        ("webp_fallback.gltf", "image/webp"),
        ("avif_fallback.gltf", "image/avif"),
        ("dds_fallback.gltf", "image/vnd-ms.dds"),
    ] {
        let out = dir.path().join(file.replace(".gltf", ".glb"));
        ok(&[
            "bake".as_ref(),
            fixture(file).as_os_str(),
            "--motion".as_ref(),
            motion.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        let (json, _) = common::glb_parts(&out);
        assert_eq!(json["images"][0]["mimeType"], mime, "{file}");
        assert_eq!(json["images"][1]["mimeType"], "image/png", "{file}");
    }
}

#[test]
fn an_extension_that_names_no_image_is_refused_with_its_place() {
    let dir = tempfile::tempdir().unwrap();
    let (mut json, bin) = common::glb_parts(&fixture("basisu.glb"));
    json["textures"][0]["extensions"]["KHR_texture_basisu"]["source"] = serde_json::json!(4);
    let bad = dir.path().join("bad.glb");
    std::fs::write(&bad, common::glb(&json, &bin)).unwrap();
    let out = dir.path().join("out.glb");
    let o = common::bin()
        .arg("bake")
        .arg(&bad)
        .arg("--motion")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper/fig1a.json"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("bad.glb")
            && e.contains("textures[0].extensions.KHR_texture_basisu.source: 4 is not an image index (the file has 1 images)"),
        "{e}"
    );
    assert!(!out.exists());
}
