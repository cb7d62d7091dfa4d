//! Writing a [`Document`] as GLB, or as `.gltf` with a `.bin` beside it or a data URI.

use std::path::{Path, PathBuf};

use base64::Engine;

use super::atomic::{write_atomic, Destination, OutputError};
use super::Document;

/// The output container, from the output's extension.
///
/// # Examples
///
/// `.gltf` with a `.bin` beside it writes two files, a data URI one:
///
/// ```
/// use ratmotion::{load, write, Container};
///
/// let dir = tempfile::tempdir()?;
/// let input = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/teapot.obj");
/// let doc = load(input.as_ref())?.document;
/// let split = write(doc.clone(), &dir.path().join("t.gltf"), Container::Gltf, &[])?;
/// assert!(split.files.iter().any(|(p, _)| p.ends_with("t.bin")));
/// assert_eq!(split.files.len(), 2);
/// let one = write(doc, &dir.path().join("u.gltf"), Container::GltfEmbedded, &[])?;
/// assert_eq!(one.files.len(), 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Container {
    /// Binary glTF.
    Glb,
    /// JSON glTF with a `.bin` file beside it.
    Gltf,
    /// JSON glTF with the buffer in a data URI.
    GltfEmbedded,
}

/// What was written.
///
/// # Examples
///
/// ```
/// use ratmotion::{load, write, Container};
///
/// let dir = tempfile::tempdir()?;
/// let out = dir.path().join("rig.glb");
/// let rig = load(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb").as_ref())?;
/// let written = write(rig.document, &out, Container::Glb, &[])?;
/// assert_eq!(written.files, [(out.clone(), std::fs::metadata(&out)?.len())]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// Files written, with their sizes in bytes.
    pub files: Vec<(PathBuf, u64)>,
}

/// Refuses a path whose extension names the other container ([`OutputError::WrongExtension`]).
fn check_extension(path: &Path, container: Container) -> Result<(), OutputError> {
    let Some(ext) = path.extension().and_then(|e| e.to_str()) else {
        return Ok(());
    };
    let (holds, should, other) = match container {
        Container::Glb => ("binary glTF", "glb", "gltf"),
        Container::Gltf | Container::GltfEmbedded => ("glTF JSON", "gltf", "glb"),
    };
    if ext.eq_ignore_ascii_case(other) {
        return Err(OutputError::WrongExtension {
            path: path.to_path_buf(),
            ext: ext.to_string(),
            holds,
            should,
        });
    }
    Ok(())
}

/// The `.bin` written beside `OUT.gltf`: `OUT.bin`.
pub fn bin_path(gltf: &Path) -> PathBuf {
    gltf.with_extension("bin")
}

/// Serializes the document into the container and writes it (atomically, file by file: the
/// `.bin` first, then the `.gltf` that names it). `inputs` are never overwritten.
///
/// # Errors
///
/// [`OutputError::WrongExtension`] when `path` ends in `.gltf` for a GLB or `.glb` for a
/// glTF (in any case); [`OutputError::SameAsInput`] when `path` (or the `.bin` beside it) is
/// one of `inputs`;
/// [`OutputError::NoFolder`] when the folder it goes in does not exist; [`OutputError::Io`]
/// when a step of the write fails (the target is then left as it was), or a GLB would exceed
/// 4 GiB.
///
/// # Examples
///
/// A document written as GLB loads back with its nodes:
///
/// ```
/// use ratmotion::{load, write, Container};
///
/// let dir = tempfile::tempdir()?;
/// let out = dir.path().join("hierarchy.glb");
/// let input = load(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/hierarchy.gltf").as_ref())?;
/// let nodes = input.document.array("nodes").len();
/// write(input.document.clone(), &out, Container::Glb, &[])?;
/// assert_eq!(load(&out)?.document.array("nodes").len(), nodes);
/// // A name that says the other container is refused, and nothing is written.
/// let e = write(input.document, &dir.path().join("h.gltf"), Container::Glb, &[]).unwrap_err();
/// assert!(e.to_string().ends_with("a .gltf file cannot hold binary glTF; name it .glb"));
/// assert!(!dir.path().join("h.gltf").exists());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn write(
    mut doc: Document,
    path: &Path,
    container: Container,
    inputs: &[&Path],
) -> Result<Written, OutputError> {
    check_extension(path, container)?;
    let mut files = Vec::new();
    match container {
        Container::Glb => {
            embed_data_uri_images(&mut doc);
            doc.finish_buffers(None);
            let json = pad_json(doc.json_bytes());
            let bin = &doc.bin;
            let chunk_len = |n: usize| {
                u32::try_from(n).map_err(|_| OutputError::Io {
                    path: path.to_path_buf(),
                    source: std::io::Error::other("a GLB cannot hold more than 4 GiB"),
                })
            };
            let padded_bin = bin.len().div_ceil(4) * 4;
            let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + padded_bin };
            let total32 = chunk_len(total)?;
            let json32 = chunk_len(json.len())?;
            let bin32 = chunk_len(padded_bin)?;
            // Streamed: header, JSON chunk, BIN chunk, without assembling a copy in memory.
            write_atomic(&Destination::File(path.to_path_buf()), inputs, |w| {
                w.write_all(b"glTF")?;
                w.write_all(&2u32.to_le_bytes())?;
                w.write_all(&total32.to_le_bytes())?;
                w.write_all(&json32.to_le_bytes())?;
                w.write_all(b"JSON")?;
                w.write_all(&json)?;
                if !bin.is_empty() {
                    w.write_all(&bin32.to_le_bytes())?;
                    w.write_all(b"BIN\0")?;
                    // In pieces: one huge write(2) is slower here than a stream of modest ones.
                    for piece in bin.chunks(1 << 20) {
                        w.write_all(piece)?;
                    }
                    w.write_all(&[0u8; 3][..padded_bin - bin.len()])?;
                }
                Ok(())
            })?;
            files.push((path.to_path_buf(), total as u64));
        }
        Container::Gltf => {
            let bin = bin_path(path);
            let name = bin
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !doc.bin.is_empty() {
                doc.finish_buffers(Some(percent_encode(&name)));
                write_atomic(&Destination::File(bin.clone()), inputs, |w| {
                    w.write_all(&doc.bin)
                })?;
                files.push((bin, doc.bin.len() as u64));
            } else {
                doc.finish_buffers(None);
            }
            let json = serde_json::to_vec_pretty(&doc.json).expect("a JSON map serializes");
            write_atomic(&Destination::File(path.to_path_buf()), inputs, |w| {
                w.write_all(&json)
            })?;
            files.push((path.to_path_buf(), json.len() as u64));
        }
        Container::GltfEmbedded => {
            let uri = format!(
                "data:application/octet-stream;base64,{}",
                base64::engine::general_purpose::STANDARD.encode(&doc.bin)
            );
            if doc.bin.is_empty() {
                doc.finish_buffers(None);
            } else {
                doc.finish_buffers(Some(uri));
            }
            let json = serde_json::to_vec_pretty(&doc.json).expect("a JSON map serializes");
            write_atomic(&Destination::File(path.to_path_buf()), inputs, |w| {
                w.write_all(&json)
            })?;
            files.push((path.to_path_buf(), json.len() as u64));
        }
    }
    Ok(Written { files })
}

/// Moves images held in data URIs into the buffer (a GLB keeps its images in its binary
/// chunk; the validator warns `DATA_URI_GLB` otherwise), their bytes unchanged.
fn embed_data_uri_images(doc: &mut Document) {
    for i in 0..doc.array("images").len() {
        let uri = doc.array("images")[i]
            .get("uri")
            .and_then(serde_json::Value::as_str);
        let Some(uri) = uri.filter(|u| u.starts_with("data:")).map(str::to_string) else {
            continue;
        };
        // A URI that does not decode is kept as it is.
        let Some(bytes) = super::gltf_read::decode_data_uri(&uri) else {
            continue;
        };
        let declared = uri
            .strip_prefix("data:")
            .and_then(|r| r.split(';').next())
            .filter(|m| m.starts_with("image/"))
            .map(str::to_string);
        let mime = declared.unwrap_or_else(|| super::image_mime(&bytes, "").to_string());
        let view = doc.push_view(&bytes, None);
        if let serde_json::Value::Object(obj) = &mut doc.array_mut("images")[i] {
            obj.remove("uri");
            obj.insert("bufferView".into(), serde_json::json!(view));
            obj.insert("mimeType".into(), serde_json::json!(mime));
        }
    }
}

fn pad_json(mut json: Vec<u8>) -> Vec<u8> {
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    json
}

fn percent_encode(name: &str) -> String {
    let mut out = String::new();
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}
