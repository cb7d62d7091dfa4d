//! `EXT_meshopt_compression`, decoded (meshoptimizer's own decoder and filters, by the
//! `meshopt` crate) into plain views of buffer 0: the views that animation samplers read, so
//! that `reduce`, `fit` and `verify --against` read the keys that gltfpack `-c` and
//! `gltf-transform meshopt` compress (geometry stays compressed in what they write); and, in a
//! copy that only geometry is read from, every view, so that the bounds see the real
//! positions, skin weights and inverse bind matrices. Where no compressed view is left, the
//! extension and its fallback buffers go.

use std::collections::BTreeSet;

use serde_json::{json, Value};

use super::Document;

const EXT: &str = "EXT_meshopt_compression";

/// The most bytes one view is decoded into.
const MAX_DECODED: usize = 1 << 30;

/// Why a compressed view cannot be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MeshoptError {
    /// A filter the extension does not define for the stride.
    #[error("the filter {filter} with a {stride}-byte stride is not one the extension defines")]
    Filter {
        /// The filter as written.
        filter: String,
        /// The stride in bytes.
        stride: usize,
    },
    /// A mode and stride not decoded here.
    #[error("mode {mode} with a byteStride of {stride} is not decoded here")]
    Mode {
        /// The mode as written.
        mode: String,
        /// The stride in bytes.
        stride: usize,
    },
    /// A field that must be a count.
    #[error("`{0}` is missing or not a count")]
    Missing(&'static str),
    /// Compressed data in another buffer than the file's own.
    #[error("the compressed data is not in the file's own buffer")]
    OtherBuffer,
    /// More than [`MAX_DECODED`] bytes.
    #[error(
        "{count} elements of {stride} bytes are more than ratmotion decodes ({MAX_DECODED} bytes)"
    )]
    TooLarge {
        /// Elements.
        count: usize,
        /// Bytes per element.
        stride: usize,
    },
    /// A decoded size that is not the view's.
    #[error("count * byteStride = {decoded} bytes, but the view's byteLength is {view}")]
    Length {
        /// `count * byteStride`.
        decoded: usize,
        /// The view's byteLength.
        view: usize,
    },
    /// Compressed bytes outside the buffer.
    #[error("the compressed data lies outside the buffer")]
    Outside,
    /// meshoptimizer's decoder refused the data.
    #[error("meshoptimizer cannot decode it: {0}")]
    Decode(String),
}

/// A compressed view that cannot be decoded, by its index.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("bufferViews[{view}].extensions.{EXT}: {source}")]
pub struct ViewDecodeError {
    /// The buffer view.
    pub view: usize,
    /// Why.
    pub source: MeshoptError,
}

fn decode_error(e: meshopt::Error) -> MeshoptError {
    MeshoptError::Decode(e.to_string())
}

/// An index in a JSON value.
fn index(v: &Value) -> Option<usize> {
    v.as_u64().and_then(|x| usize::try_from(x).ok())
}

/// The buffer views that animation samplers' accessors read.
fn animation_views(doc: &Document) -> BTreeSet<usize> {
    let accessors = doc.array("accessors");
    doc.array("animations")
        .iter()
        .filter_map(|a| a.get("samplers").and_then(Value::as_array))
        .flatten()
        .flat_map(|s| [&s["input"], &s["output"]])
        .filter_map(index)
        .filter_map(|a| accessors.get(a).and_then(|x| index(&x["bufferView"])))
        .collect()
}

/// `N` 32-bit words per element (arrays of any length have no `Default`: a wrapper).
#[derive(Clone, Copy)]
#[repr(transparent)]
struct Words<const N: usize>([u32; N]);

impl<const N: usize> Default for Words<N> {
    fn default() -> Self {
        Words([0; N])
    }
}

fn bytes_of<T: Copy, const K: usize>(v: &[[T; K]], to: impl Fn(T) -> Vec<u8>) -> Vec<u8> {
    v.iter().flatten().flat_map(|&x| to(x)).collect()
}

/// Reinterprets decoded bytes as `K`-component elements of 2-byte components.
fn halves<const K: usize>(b: &[u8]) -> Vec<[u16; K]> {
    b.chunks_exact(2 * K)
        .map(|c| std::array::from_fn(|k| u16::from_ne_bytes([c[2 * k], c[2 * k + 1]])))
        .collect()
}

/// Decodes `count` ATTRIBUTES elements of `4 N` bytes, then applies the filter.
fn words<const N: usize>(
    encoded: &[u8],
    count: usize,
    filter: &str,
) -> Result<Vec<u8>, MeshoptError> {
    let w: Vec<Words<N>> = meshopt::decode_vertex_buffer(encoded, count).map_err(decode_error)?;
    let mut v: Vec<[u32; N]> = w.into_iter().map(|x| x.0).collect();
    let raw = bytes_of(&v, |x: u32| x.to_ne_bytes().to_vec());
    match (filter, N) {
        ("NONE", _) => Ok(raw),
        ("EXPONENTIAL", _) => {
            meshopt::decode_filter_exp(&mut v);
            Ok(bytes_of(&v, |x: u32| x.to_ne_bytes().to_vec()))
        }
        ("QUATERNION", 2) => {
            let mut q: Vec<[i16; 4]> = halves::<4>(&raw)
                .iter()
                .map(|h| h.map(|x| i16::from_ne_bytes(x.to_ne_bytes())))
                .collect();
            meshopt::decode_filter_quat(&mut q);
            Ok(bytes_of(&q, |x: i16| x.to_ne_bytes().to_vec()))
        }
        ("OCTAHEDRAL" | "COLOR", 1) => {
            let mut q: Vec<[i8; 4]> = raw
                .chunks_exact(4)
                .map(|c| std::array::from_fn(|k| i8::from_ne_bytes([c[k]])))
                .collect();
            if filter == "OCTAHEDRAL" {
                meshopt::decode_filter_oct(&mut q);
            } else {
                meshopt::decode_filter_color(&mut q);
            }
            Ok(bytes_of(&q, |x: i8| x.to_ne_bytes().to_vec()))
        }
        ("OCTAHEDRAL" | "COLOR", 2) => {
            let mut q: Vec<[i16; 4]> = halves::<4>(&raw)
                .iter()
                .map(|h| h.map(|x| i16::from_ne_bytes(x.to_ne_bytes())))
                .collect();
            if filter == "OCTAHEDRAL" {
                meshopt::decode_filter_oct(&mut q);
            } else {
                meshopt::decode_filter_color(&mut q);
            }
            Ok(bytes_of(&q, |x: i16| x.to_ne_bytes().to_vec()))
        }
        (other, _) => Err(MeshoptError::Filter {
            filter: other.to_string(),
            stride: 4 * N,
        }),
    }
}

/// Decodes a view's data: `count` elements of `stride` bytes in `mode`, then the filter.
fn decode(
    encoded: &[u8],
    (mode, filter): (&str, &str),
    count: usize,
    stride: usize,
) -> Result<Vec<u8>, MeshoptError> {
    let e = decode_error;
    match (mode, stride) {
        ("TRIANGLES", 2) => meshopt::decode_index_buffer::<u16>(encoded, count)
            .map(|v| v.iter().flat_map(|x| x.to_ne_bytes()).collect())
            .map_err(e),
        ("TRIANGLES", 4) => meshopt::decode_index_buffer::<u32>(encoded, count)
            .map(|v| v.iter().flat_map(|x| x.to_ne_bytes()).collect())
            .map_err(e),
        ("INDICES", 2) => meshopt::decode_index_sequence::<u16>(encoded, count)
            .map(|v| v.iter().flat_map(|x| x.to_ne_bytes()).collect())
            .map_err(e),
        ("INDICES", 4) => meshopt::decode_index_sequence::<u32>(encoded, count)
            .map(|v| v.iter().flat_map(|x| x.to_ne_bytes()).collect())
            .map_err(e),
        ("ATTRIBUTES", 4) => words::<1>(encoded, count, filter),
        ("ATTRIBUTES", 8) => words::<2>(encoded, count, filter),
        ("ATTRIBUTES", 12) => words::<3>(encoded, count, filter),
        ("ATTRIBUTES", 16) => words::<4>(encoded, count, filter),
        ("ATTRIBUTES", 20) => words::<5>(encoded, count, filter),
        ("ATTRIBUTES", 24) => words::<6>(encoded, count, filter),
        ("ATTRIBUTES", 32) => words::<8>(encoded, count, filter),
        ("ATTRIBUTES", 48) => words::<12>(encoded, count, filter),
        ("ATTRIBUTES", 64) => words::<16>(encoded, count, filter),
        (m, s) => Err(MeshoptError::Mode {
            mode: m.to_string(),
            stride: s,
        }),
    }
}

/// Decodes one compressed view into new bytes of buffer 0 and points the view at them.
fn decode_view(doc: &mut Document, i: usize) -> Result<(), MeshoptError> {
    let ext = doc.array("bufferViews")[i]["extensions"][EXT].clone();
    let get = |k: &'static str| index(&ext[k]).ok_or(MeshoptError::Missing(k));
    let mode = ext["mode"].as_str().unwrap_or("");
    if index(&ext["buffer"]).unwrap_or(0) != 0 {
        return Err(MeshoptError::OtherBuffer);
    }
    let (offset, length) = (index(&ext["byteOffset"]).unwrap_or(0), get("byteLength")?);
    let (stride, count) = (get("byteStride")?, get("count")?);
    // The extension says the decoded data fills the view: `count * byteStride` bytes. That,
    // and a ceiling, bound what is allocated before a byte is decoded.
    let decoded = count
        .checked_mul(stride)
        .filter(|&n| n <= MAX_DECODED)
        .ok_or(MeshoptError::TooLarge { count, stride })?;
    let view_length = index(&doc.array("bufferViews")[i]["byteLength"]).unwrap_or(0);
    if decoded != view_length {
        return Err(MeshoptError::Length {
            decoded,
            view: view_length,
        });
    }
    let encoded = offset
        .checked_add(length)
        .and_then(|end| doc.bin.get(offset..end))
        .ok_or(MeshoptError::Outside)?
        .to_vec();
    let filter = ext["filter"].as_str().unwrap_or("NONE");
    let bytes = decode(&encoded, (mode, filter), count, stride)?;
    while !doc.bin.len().is_multiple_of(4) {
        doc.bin.push(0);
    }
    let at = doc.bin.len();
    doc.bin.extend_from_slice(&bytes);
    let view = &mut doc.array_mut("bufferViews")[i];
    view["buffer"] = json!(0);
    view["byteOffset"] = json!(at);
    view["byteLength"] = json!(bytes.len());
    if let Some(e) = view.get_mut("extensions").and_then(Value::as_object_mut) {
        e.remove(EXT);
        if e.is_empty() {
            view.as_object_mut().map(|o| o.remove("extensions"));
        }
    }
    Ok(())
}

/// Removes the extension's names and fallback buffers where no view is compressed any more.
fn drop_extension(doc: &mut Document) {
    let compressed = doc
        .array("bufferViews")
        .iter()
        .any(|v| v.pointer(&format!("/extensions/{EXT}")).is_some());
    if compressed {
        return;
    }
    for key in ["extensionsUsed", "extensionsRequired"] {
        if let Some(list) = doc.json.get_mut(key).and_then(Value::as_array_mut) {
            list.retain(|e| e.as_str() != Some(EXT));
            if list.is_empty() {
                doc.json.remove(key);
            }
        }
    }
    // Buffers after the first are fallbacks; once no view reads them they go.
    let used_beyond = doc
        .array("bufferViews")
        .iter()
        .any(|v| index(&v["buffer"]).unwrap_or(0) > 0);
    if !used_beyond && let Some(b) = doc.json.get_mut("buffers").and_then(Value::as_array_mut) {
        b.truncate(1);
    }
}

/// Whether any view is compressed.
pub fn compressed(doc: &Document) -> bool {
    doc.array("bufferViews")
        .iter()
        .any(|v| v.pointer(&format!("/extensions/{EXT}")).is_some())
}

/// Decodes every compressed view that animation data reads; returns how many, or the first
/// view that cannot be decoded.
pub fn decode_animation_views(doc: &mut Document) -> Result<usize, ViewDecodeError> {
    let views = animation_views(doc);
    decode_views(doc, &views, true)
}

/// Decodes every compressed view it can (a copy to read geometry from: positions, joints,
/// weights and inverse bind matrices that the bounds need); views it cannot stay as they are.
pub fn decode_all_views(doc: &mut Document) -> usize {
    let views: BTreeSet<usize> = (0..doc.array("bufferViews").len()).collect();
    decode_views(doc, &views, false).unwrap_or(0)
}

fn decode_views(
    doc: &mut Document,
    views: &BTreeSet<usize>,
    strict: bool,
) -> Result<usize, ViewDecodeError> {
    let mut n = 0;
    for &i in views {
        let has = doc
            .array("bufferViews")
            .get(i)
            .is_some_and(|v| v.pointer(&format!("/extensions/{EXT}")).is_some());
        if !has {
            continue;
        }
        match decode_view(doc, i) {
            Ok(()) => n += 1,
            Err(source) if strict => return Err(ViewDecodeError { view: i, source }),
            Err(_) => {}
        }
    }
    if n > 0 {
        drop_extension(doc);
        // The compressed bytes no view reads any more go.
        super::compact::drop_views(doc);
        doc.finish_buffers(None);
    }
    Ok(n)
}
