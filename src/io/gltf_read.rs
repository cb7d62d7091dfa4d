//! glTF and GLB input through the gltf crate, keeping the whole document.
//!
//! The GLB container is checked by hand before the gltf crate sees it (its `Glb::from_slice`
//! subtracts without checking on a header length under 12). The JSON is kept as a value, so
//! every field, extension and extra passes through; the gltf crate validates it. Buffers are
//! consolidated into one, and images stored in files are moved into it as buffer views: their
//! bytes pass through, never decoded.

use std::path::{Path, PathBuf};

use base64::Engine;
use serde_json::{json, Map, Value};

use super::{image_mime, Document, Extension, GltfView, InputError, Loaded, Source};

/// Loads a `.gltf` or `.glb` file.
pub fn load(path: &Path) -> Result<Loaded, InputError> {
    let bytes = std::fs::read(path).map_err(|source| InputError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    if Extension::of(path) == Some(Extension::Glb) && !bytes.starts_with(b"glTF") {
        // A .glb must be a GLB container: say what is wrong with it, not with its "JSON".
        split_glb(&bytes, path)?;
    }
    from_vec(bytes, path)
}

/// The files a document's buffers and images name (relative URIs), for the no-overwrite check.
fn resource_files(root: &Map<String, Value>, path: &Path) -> Vec<PathBuf> {
    let base = path.parent().unwrap_or(Path::new("."));
    ["buffers", "images"]
        .iter()
        .flat_map(|k| external_uris(root, k))
        .map(|u| base.join(percent_decode(u)))
        .collect()
}

/// The URIs of `root[key]` (buffers or images) that name files outside the document.
fn external_uris<'a>(root: &'a Map<String, Value>, key: &str) -> impl Iterator<Item = &'a str> {
    root.get(key)
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(|v| v.get("uri").and_then(Value::as_str))
        .filter(|u| !u.starts_with("data:"))
}

/// How many images a glTF or GLB file that loads refers to by a URI outside it (which a
/// document loaded from it carries in its buffer); 0 where it cannot be read again.
pub(crate) fn external_images(file: &Path) -> usize {
    let Ok(bytes) = std::fs::read(file) else {
        return 0;
    };
    let json = if bytes.starts_with(b"glTF") {
        match split_glb(&bytes, file) {
            Ok((json, _)) => json,
            Err(_) => return 0,
        }
    } else {
        &bytes[..]
    };
    let Ok(Value::Object(root)) = serde_json::from_slice::<Value>(json) else {
        return 0;
    };
    external_uris(&root, "images").count()
}

/// Splits a GLB file into its JSON and BIN chunks, checking every length against the data.
pub(crate) fn split_glb<'a>(
    bytes: &'a [u8],
    file: &Path,
) -> Result<(&'a [u8], Option<&'a [u8]>), InputError> {
    let err = |offset: usize, message: String| InputError::Glb {
        file: file.to_path_buf(),
        offset,
        message,
    };
    let u32_at = |o: usize| -> Option<usize> {
        let b = bytes.get(o..o + 4)?;
        usize::try_from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])).ok()
    };
    if bytes.len() < 12 {
        return Err(err(
            0,
            format!("a GLB header is 12 bytes; the file has {}", bytes.len()),
        ));
    }
    if &bytes[0..4] != b"glTF" {
        return Err(err(0, "not a GLB file (the magic is not `glTF`)".into()));
    }
    let version = u32_at(4).unwrap_or(0);
    if version != 2 {
        return Err(err(
            4,
            format!("GLB version {version}; only version 2 is read"),
        ));
    }
    let length = u32_at(8).unwrap_or(0);
    if length < 12 || length > bytes.len() {
        return Err(err(
            8,
            format!(
                "the header gives a length of {length} bytes; the file has {}",
                bytes.len()
            ),
        ));
    }
    let data = &bytes[..length];
    let mut chunks = Vec::new();
    let mut offset = 12;
    while offset < length {
        let (Some(len), Some(kind)) = (u32_at(offset), bytes.get(offset + 4..offset + 8)) else {
            return Err(err(offset, "a chunk header is cut short".into()));
        };
        let start = offset + 8;
        let end = start
            .checked_add(len)
            .filter(|&e| e <= length)
            .ok_or_else(|| {
                err(
                    offset,
                    format!("chunk length {len} runs past the end of the file ({length} bytes)"),
                )
            })?;
        chunks.push((offset, kind, &data[start..end]));
        offset = end;
    }
    let Some(&(_, kind, json)) = chunks.first() else {
        return Err(err(12, "the GLB has no JSON chunk".into()));
    };
    if kind != b"JSON" {
        return Err(err(16, "the first chunk is not of type JSON".into()));
    }
    let bin = chunks
        .get(1)
        .filter(|(_, kind, _)| *kind == b"BIN\0")
        .map(|c| c.2);
    Ok((json, bin))
}

/// Parses glTF JSON or GLB bytes; `file` names the document and is the base of relative URIs.
///
/// # Errors
///
/// [`InputError::Glb`] for a malformed GLB container (with the byte offset);
/// [`InputError::Gltf`] for JSON that is not a valid glTF document (with its JSON path where
/// known); [`InputError::Resource`] for a buffer or image URI that cannot be read;
/// [`InputError::UnknownExtension`] for a required extension ratmotion does not know;
/// [`InputError::Meshopt`] for compressed data it cannot decode.
///
/// # Examples
///
/// ```
/// use ratmotion::{from_bytes, InputError};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// let rig = from_bytes(&std::fs::read(path)?, path.as_ref())?;
/// assert_eq!(rig.view.animations[0].name.as_deref(), Some("Nod"));
///
/// let text = br#"{"asset": {"version": "2.0"}, "extensionsRequired": ["EXT_warp"]}"#;
/// let e = from_bytes(text, "warp.gltf".as_ref()).unwrap_err();
/// assert!(matches!(&e, InputError::UnknownExtension { name, .. } if name == "EXT_warp"), "{e}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn from_bytes(bytes: &[u8], file: &Path) -> Result<Loaded, InputError> {
    from_vec(bytes.to_vec(), file)
}

/// As [`from_bytes`], taking the bytes: a GLB's BIN chunk becomes the document's buffer in
/// place, without a copy (what keeps the peak memory of a large passthrough near its size).
/// The JSON text is parsed once; the gltf crate validates the value once, for the view.
fn from_vec(bytes: Vec<u8>, file: &Path) -> Result<Loaded, InputError> {
    let is_glb = bytes.starts_with(b"glTF");
    let gltf_err = |message: String| InputError::Gltf {
        file: file.to_path_buf(),
        message,
    };
    let (value, glb_bin) = if is_glb {
        let (json, bin) = split_glb(&bytes, file)?;
        let range = bin.map(|b| {
            let start = b.as_ptr() as usize - bytes.as_ptr() as usize;
            start..start + b.len()
        });
        let value = serde_json::from_slice::<Value>(json);
        let bin = range.map(|r| {
            let mut v = bytes;
            v.truncate(r.end);
            v.drain(..r.start);
            v
        });
        (value, bin)
    } else {
        (serde_json::from_slice::<Value>(&bytes), None)
    };
    let value = value.map_err(|e| {
        gltf_err(format!(
            "the glTF JSON does not parse: {e}{}",
            if is_glb {
                " (in the GLB's JSON chunk, which starts at byte 20)"
            } else {
                ""
            }
        ))
    })?;
    let Value::Object(mut root) = value else {
        return Err(gltf_err("the glTF JSON is not an object".into()));
    };
    let resources = resource_files(&root, file);
    let required: Vec<String> = root
        .get("extensionsRequired")
        .and_then(Value::as_array)
        .map(|l| {
            l.iter()
                .filter_map(|e| e.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    if let Some((_, name)) = super::extensions::unknown_required(&required) {
        return Err(InputError::UnknownExtension {
            file: file.to_path_buf(),
            name: name.to_string(),
        });
    }
    // gltf-json 1.4.1 indexes the POSITION accessor without a bounds check while validating
    // (a panic on a bad index, found by fuzzing): check it first.
    check_position_indices(&root, file)?;
    // Nor does it check a channel's target: its node and path are read unchecked.
    super::animation_check::check_targets(&root, file)?;
    // Nor the images that texture extensions (KTX2, WebP, AVIF, DDS) supply.
    check_texture_sources(&root, file)?;
    // KHR_animation_pointer channels follow each animation's node channels (io::pointer).
    let written_order = super::pointer::pointer_channels_last(&mut root);
    // The gltf crate checks structure and indices of the document as written, before its
    // buffers are consolidated and its image files moved into buffer views.
    GltfView::check(&root).map_err(|e| gltf_err(e.to_string()))?;
    let base = file.parent().unwrap_or(Path::new("."));
    let buffers = load_buffers(&root, glb_bin, base, file)?;
    let mut doc = consolidate(root, buffers, file)?;
    embed_image_files(&mut doc, base, file)?;
    let view = GltfView::from_checked(&doc).map_err(|e| gltf_err(e.to_string()))?;
    check_ranges(&doc, file)?;
    Ok(Loaded {
        document: doc,
        view,
        warnings: Vec::new(),
        source: Source::Gltf,
        resources,
        written_order,
    })
}

fn check_position_indices(root: &Map<String, Value>, file: &Path) -> Result<(), InputError> {
    let quantized = ["extensionsUsed", "extensionsRequired"].iter().any(|k| {
        root.get(*k)
            .and_then(Value::as_array)
            .is_some_and(|l| l.iter().any(|e| e == "KHR_mesh_quantization"))
    });
    let accessors = root
        .get("accessors")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let meshes = root.get("meshes").and_then(Value::as_array);
    for (i, mesh) in meshes.into_iter().flatten().enumerate() {
        let prims = mesh.get("primitives").and_then(Value::as_array);
        for (j, prim) in prims.into_iter().flatten().enumerate() {
            let Some(pos) = prim.get("attributes").and_then(|a| a.get("POSITION")) else {
                continue;
            };
            let ok = pos
                .as_u64()
                .and_then(|v| usize::try_from(v).ok())
                .is_some_and(|v| v < accessors);
            if !ok {
                return Err(InputError::Gltf {
                    file: file.to_path_buf(),
                    message: format!(
                        "invalid glTF: meshes[{i}].primitives[{j}].attributes.POSITION: {pos} \
                         is not an accessor index (the file has {accessors} accessors)"
                    ),
                });
            }
            // The spec requires VEC3 positions, of floats or, with KHR_mesh_quantization, of
            // 8- or 16-bit integers (read by io's own reader, not the gltf crate's).
            let acc = pos
                .as_u64()
                .and_then(|v| usize::try_from(v).ok())
                .and_then(|v| root.get("accessors")?.as_array()?.get(v));
            let kind = acc.and_then(|a| a.get("type")).and_then(Value::as_str);
            let comp = acc
                .and_then(|a| a.get("componentType"))
                .and_then(Value::as_u64);
            let integer = matches!(comp, Some(5120..=5123)) && quantized;
            if kind != Some("VEC3") || (comp != Some(5126) && !integer) {
                return Err(InputError::Gltf {
                    file: file.to_path_buf(),
                    message: format!(
                        "invalid glTF: meshes[{i}].primitives[{j}].attributes.POSITION: accessor \
                         {pos} must be a float VEC3 accessor, or an 8- or 16-bit integer one with \
                         KHR_mesh_quantization (type {}, componentType {})",
                        kind.unwrap_or("?"),
                        comp.map_or("?".to_string(), |c| c.to_string())
                    ),
                });
            }
        }
    }
    Ok(())
}

/// The texture extensions that supply an image by index, in place of (or beside) `source`.
const IMAGE_EXTENSIONS: [&str; 4] = [
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_texture_avif",
    "MSFT_texture_dds",
];

/// Every image a texture extension names is an image of the file (the gltf crate reads only
/// `source`; the images pass through as they are).
fn check_texture_sources(root: &Map<String, Value>, file: &Path) -> Result<(), InputError> {
    let images = root
        .get("images")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let textures = root.get("textures").and_then(Value::as_array);
    for (t, texture) in textures.into_iter().flatten().enumerate() {
        for ext in IMAGE_EXTENSIONS {
            let Some(source) = texture.pointer(&format!("/extensions/{ext}/source")) else {
                continue;
            };
            let ok = source
                .as_u64()
                .and_then(|v| usize::try_from(v).ok())
                .is_some_and(|v| v < images);
            if !ok {
                return Err(InputError::Gltf {
                    file: file.to_path_buf(),
                    message: format!(
                        "invalid glTF: textures[{t}].extensions.{ext}.source: {source} is not an \
                         image index (the file has {images} images)"
                    ),
                });
            }
        }
    }
    Ok(())
}

pub(super) fn decode_data_uri(uri: &str) -> Option<Vec<u8>> {
    let rest = uri.strip_prefix("data:")?;
    let (meta, data) = rest.split_once(',')?;
    if !meta.ends_with(";base64") {
        return None;
    }
    base64::engine::general_purpose::STANDARD.decode(data).ok()
}

fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(b) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn read_uri(uri: &str, base: &Path, file: &Path, what: String) -> Result<Vec<u8>, InputError> {
    if uri.starts_with("data:") {
        return decode_data_uri(uri).ok_or_else(|| InputError::Gltf {
            file: file.to_path_buf(),
            message: format!("{what}: the data URI is not base64 data"),
        });
    }
    let path: PathBuf = base.join(percent_decode(uri));
    std::fs::read(&path).map_err(|source| InputError::Resource {
        file: file.to_path_buf(),
        what,
        uri: uri.to_string(),
        source,
    })
}

/// Whether buffer `b` is an `EXT_meshopt_compression` fallback: no data of its own, only
/// room that a decoder fills in.
fn is_fallback(b: &Value) -> bool {
    b.get("uri").is_none()
        && b.pointer("/extensions/EXT_meshopt_compression/fallback")
            .and_then(Value::as_bool)
            == Some(true)
}

/// The data of every buffer (`None` for a meshopt fallback buffer).
fn load_buffers(
    root: &Map<String, Value>,
    mut glb_bin: Option<Vec<u8>>,
    base: &Path,
    file: &Path,
) -> Result<Vec<Option<Vec<u8>>>, InputError> {
    let empty = Vec::new();
    let list = root
        .get("buffers")
        .and_then(Value::as_array)
        .unwrap_or(&empty);
    list.iter()
        .enumerate()
        .map(|(i, b)| {
            let what = format!("buffers[{i}]");
            let len = b.get("byteLength").and_then(Value::as_u64).unwrap_or(0);
            let data = match b.get("uri").and_then(Value::as_str) {
                Some(uri) => read_uri(uri, base, file, what.clone())?,
                None if i == 0 && glb_bin.is_some() => glb_bin.take().unwrap_or_default(),
                None if is_fallback(b) => return Ok(None),
                None => {
                    return Err(InputError::Gltf {
                        file: file.to_path_buf(),
                        message: format!("{what} has no uri and there is no GLB BIN chunk"),
                    });
                }
            };
            if (data.len() as u64) < len {
                return Err(InputError::Gltf {
                    file: file.to_path_buf(),
                    message: format!(
                        "{what}: byteLength is {len} but the data has {} bytes",
                        data.len()
                    ),
                });
            }
            Ok(Some(data))
        })
        .collect()
}

/// Puts every buffer with data into one, in order, each starting 8-byte aligned, and
/// re-points the views (and the compressed data that `EXT_meshopt_compression` views name);
/// meshopt fallback buffers, which hold no data, stay buffers of their own after it.
fn consolidate(
    mut root: Map<String, Value>,
    buffers: Vec<Option<Vec<u8>>>,
    file: &Path,
) -> Result<Document, InputError> {
    let had_buffers = !buffers.is_empty();
    let old: Vec<Value> = root
        .get("buffers")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let mut bin = Vec::new();
    // Where each old buffer goes: (new index, offset of its bytes there).
    let mut moved: Vec<(usize, u64)> = Vec::with_capacity(buffers.len());
    let mut fallbacks = Vec::new();
    for (i, b) in buffers.into_iter().enumerate() {
        match b {
            Some(b) => {
                while bin.len() % 8 != 0 {
                    bin.push(0);
                }
                moved.push((0, bin.len() as u64));
                if bin.is_empty() {
                    bin = b; // the first buffer moves, not copied
                } else {
                    bin.extend_from_slice(&b);
                }
            }
            None => {
                fallbacks.push(old[i].clone());
                moved.push((fallbacks.len(), 0));
            }
        }
    }
    let repoint = |v: &mut Value, at: &str, i: usize| -> Result<(), InputError> {
        let buffer = v.get("buffer").and_then(Value::as_u64).unwrap_or(0);
        let (index, base) = usize::try_from(buffer)
            .ok()
            .and_then(|b| moved.get(b))
            .copied()
            .ok_or_else(|| InputError::Gltf {
                file: file.to_path_buf(),
                message: format!("bufferViews[{i}]{at}.buffer: no buffer {buffer}"),
            })?;
        let offset = v.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
        v["buffer"] = json!(index);
        v["byteOffset"] = json!(offset + base);
        Ok(())
    };
    if let Some(Value::Array(views)) = root.get_mut("bufferViews") {
        for (i, v) in views.iter_mut().enumerate() {
            if !v.is_object() {
                continue;
            }
            repoint(v, "", i)?;
            if let Some(m) = v.pointer_mut("/extensions/EXT_meshopt_compression")
                && m.is_object()
            {
                repoint(m, ".extensions.EXT_meshopt_compression", i)?;
            }
        }
    }
    if had_buffers {
        let mut list = vec![json!({})];
        list.extend(fallbacks);
        root.insert("buffers".into(), Value::Array(list));
    }
    let mut doc = Document { json: root, bin };
    if had_buffers {
        doc.finish_buffers(None);
    }
    Ok(doc)
}

fn embed_image_files(doc: &mut Document, base: &Path, file: &Path) -> Result<(), InputError> {
    let count = doc.array("images").len();
    for i in 0..count {
        let uri = doc.array("images")[i]
            .get("uri")
            .and_then(Value::as_str)
            .map(str::to_string);
        let Some(uri) = uri.filter(|u| !u.starts_with("data:")) else {
            continue;
        };
        let bytes = read_uri(&uri, base, file, format!("images[{i}]"))?;
        let view = doc.push_view(&bytes, None);
        let image = &mut doc.array_mut("images")[i];
        if let Value::Object(obj) = image {
            // A declared type stands; else the bytes tell it.
            let mime = obj
                .get("mimeType")
                .and_then(Value::as_str)
                .map_or_else(|| image_mime(&bytes, &uri).to_string(), str::to_string);
            obj.remove("uri");
            obj.insert("bufferView".into(), json!(view));
            obj.insert("mimeType".into(), json!(mime));
        }
    }
    doc.finish_buffers(None);
    Ok(())
}

/// Every buffer view inside the buffer, every accessor inside its view.
fn check_ranges(doc: &Document, file: &Path) -> Result<(), InputError> {
    let err = |message: String| InputError::Gltf {
        file: file.to_path_buf(),
        message,
    };
    // Buffer 0 holds the data; the others are meshopt fallbacks of their declared length.
    let length = |b: u64| -> u64 {
        if b == 0 {
            doc.bin.len() as u64
        } else {
            usize::try_from(b)
                .ok()
                .and_then(|b| doc.array("buffers").get(b))
                .and_then(|b| b.get("byteLength"))
                .and_then(Value::as_u64)
                .unwrap_or(0)
        }
    };
    let views = doc.array("bufferViews");
    for (i, v) in views.iter().enumerate() {
        let meshopt = v.pointer("/extensions/EXT_meshopt_compression");
        for (at, r) in [
            ("", Some(v)),
            (".extensions.EXT_meshopt_compression", meshopt),
        ] {
            let Some(r) = r else { continue };
            let off = r.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
            let len = r.get("byteLength").and_then(Value::as_u64).unwrap_or(0);
            let total = length(r.get("buffer").and_then(Value::as_u64).unwrap_or(0));
            if off.checked_add(len).is_none_or(|end| end > total) {
                return Err(err(format!(
                    "bufferViews[{i}]{at}: bytes {off}..{} lie past the end of the buffer",
                    off.saturating_add(len)
                )));
            }
        }
    }
    for (i, a) in doc.array("accessors").iter().enumerate() {
        let Some(view) = a.get("bufferView").and_then(Value::as_u64) else {
            continue;
        };
        let Some(v) = usize::try_from(view).ok().and_then(|v| views.get(v)) else {
            return Err(err(format!(
                "accessors[{i}].bufferView: no buffer view {view}"
            )));
        };
        let comp = match a.get("componentType").and_then(Value::as_u64) {
            Some(5120) | Some(5121) => 1,
            Some(5122) | Some(5123) => 2,
            _ => 4,
        };
        let width = match a.get("type").and_then(Value::as_str) {
            Some("VEC2") => 2,
            Some("VEC3") => 3,
            Some("VEC4") | Some("MAT2") => 4,
            Some("MAT3") => 9,
            Some("MAT4") => 16,
            _ => 1,
        };
        let elem = comp * width;
        let count = a.get("count").and_then(Value::as_u64).unwrap_or(0);
        let stride = v.get("byteStride").and_then(Value::as_u64).unwrap_or(elem);
        if stride < elem {
            // Elements that overlap: no reader takes them (the validator refuses the file).
            return Err(err(format!(
                "accessors[{i}]: its elements are {elem} bytes, but bufferViews[{view}].byteStride \
                 is {stride}: they would overlap"
            )));
        }
        let off = a.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
        let len = v.get("byteLength").and_then(Value::as_u64).unwrap_or(0);
        let need = if count == 0 {
            0
        } else {
            off.saturating_add(stride.saturating_mul(count - 1))
                .saturating_add(elem)
        };
        if need > len {
            return Err(err(format!(
                "accessors[{i}]: {count} elements need {need} bytes of bufferViews[{view}], \
                 which has {len}"
            )));
        }
    }
    Ok(())
}
