//! Dropping animation data that nothing uses any more (after re-keying): accessors that only
//! animation samplers referred to, the buffer views only they read, and their bytes, and of a
//! view that several accessors share (as glTF-Transform and gltfpack pack animation data) the
//! bytes that no accessor reads any more. Every other accessor and view is kept, renumbered,
//! with the bytes it reads unchanged.

use std::collections::BTreeSet;

use serde_json::Value;

use super::Document;

fn index(v: &Value) -> Option<usize> {
    v.as_u64().and_then(|x| usize::try_from(x).ok())
}

/// Visits every accessor reference of the document that is not an animation sampler's:
/// primitives (attributes, indices, morph targets), skins, and `EXT_mesh_gpu_instancing`.
fn other_accessor_refs(json: &mut serde_json::Map<String, Value>, f: &mut dyn FnMut(&mut Value)) {
    if let Some(meshes) = json.get_mut("meshes").and_then(Value::as_array_mut) {
        for m in meshes {
            for p in m["primitives"].as_array_mut().into_iter().flatten() {
                if let Some(attrs) = p.get_mut("attributes").and_then(Value::as_object_mut) {
                    attrs.values_mut().for_each(&mut *f);
                }
                if let Some(i) = p.get_mut("indices") {
                    f(i);
                }
                for t in p
                    .get_mut("targets")
                    .and_then(Value::as_array_mut)
                    .into_iter()
                    .flatten()
                {
                    if let Some(t) = t.as_object_mut() {
                        t.values_mut().for_each(&mut *f);
                    }
                }
            }
        }
    }
    if let Some(skins) = json.get_mut("skins").and_then(Value::as_array_mut) {
        for s in skins {
            if let Some(i) = s.get_mut("inverseBindMatrices") {
                f(i);
            }
        }
    }
    if let Some(nodes) = json.get_mut("nodes").and_then(Value::as_array_mut) {
        for n in nodes {
            let attrs = n
                .get_mut("extensions")
                .and_then(|e| e.get_mut("EXT_mesh_gpu_instancing"))
                .and_then(|e| e.get_mut("attributes"))
                .and_then(Value::as_object_mut);
            if let Some(attrs) = attrs {
                attrs.values_mut().for_each(&mut *f);
            }
        }
    }
}

fn sampler_refs(json: &mut serde_json::Map<String, Value>, f: &mut dyn FnMut(&mut Value)) {
    if let Some(anims) = json.get_mut("animations").and_then(Value::as_array_mut) {
        for a in anims {
            for s in a["samplers"].as_array_mut().into_iter().flatten() {
                for key in ["input", "output"] {
                    if let Some(v) = s.get_mut(key) {
                        f(v);
                    }
                }
            }
        }
    }
}

/// Removes accessors that no reference holds, of those that only samplers can hold (accessors
/// that nothing refers to at all are left alone: an extension may use them), then the buffer
/// views only they read and the bytes of views that no accessor reads any more, and repacks
/// the buffer's bytes.
pub fn compact(doc: &mut Document) {
    let n = doc.array("accessors").len();
    let mut used = vec![false; n];
    let mut other = vec![false; n];
    other_accessor_refs(&mut doc.json, &mut |v| {
        if let Some(i) = index(v).filter(|&i| i < n) {
            used[i] = true;
            other[i] = true;
        }
    });
    sampler_refs(&mut doc.json, &mut |v| {
        if let Some(i) = index(v).filter(|&i| i < n) {
            used[i] = true;
        }
    });
    // Candidates: accessors whose data is animation data (no primitive, skin or instancing
    // refers to them) and that are SCALAR times or VEC3/VEC4 values, as sampler data is.
    let unused: BTreeSet<usize> = (0..n)
        .filter(|&i| !used[i] && !other[i] && was_sampler_data(doc, i))
        .collect();
    if unused.is_empty() {
        drop_views(doc);
        return;
    }
    let mut map = vec![usize::MAX; n];
    let mut kept = Vec::new();
    for (i, a) in doc.array("accessors").iter().enumerate() {
        if !unused.contains(&i) {
            map[i] = kept.len();
            kept.push(a.clone());
        }
    }
    doc.json.insert("accessors".into(), Value::Array(kept));
    let remap = |v: &mut Value| {
        if let Some(i) = index(v).filter(|&i| i < n) {
            *v = Value::from(map[i]);
        }
    };
    let mut r1 = remap;
    other_accessor_refs(&mut doc.json, &mut r1);
    let mut r2 = remap;
    sampler_refs(&mut doc.json, &mut r2);
    drop_views(doc);
}

/// The bake and the loaders mark nothing, so sampler data is recognized by its shape: float
/// SCALAR, VEC3 or VEC4 with no `sparse`, read by a view without `byteStride` or `target`.
fn was_sampler_data(doc: &Document, i: usize) -> bool {
    let a = &doc.array("accessors")[i];
    let shape = matches!(a["type"].as_str(), Some("SCALAR" | "VEC3" | "VEC4"));
    let view = index(&a["bufferView"]).and_then(|v| doc.array("bufferViews").get(v));
    shape
        && a.get("sparse").is_none()
        && view.is_some_and(|v| v.get("byteStride").is_none() && v.get("target").is_none())
}

/// How a view of buffer 0 is kept: dropped (nothing reads it), whole (an image, an extension
/// or a view of another buffer), or as the byte ranges its accessors read, merged.
#[derive(Clone, Debug, PartialEq)]
enum Keep {
    Drop,
    Whole,
    Ranges(Vec<(usize, usize)>),
}

/// The bytes of one element of an accessor (matrix columns of 1- and 2-byte components are
/// padded to 4 bytes, as the specification lays them out).
fn element_bytes(a: &Value) -> Option<usize> {
    let c = match a["componentType"].as_u64()? {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    };
    Some(match a["type"].as_str()? {
        "SCALAR" => c,
        "VEC2" => 2 * c,
        "VEC3" => 3 * c,
        "VEC4" => 4 * c,
        "MAT2" => 2 * (2 * c).next_multiple_of(4),
        "MAT3" => 3 * (3 * c).next_multiple_of(4),
        "MAT4" => 16 * c,
        _ => return None,
    })
}

/// A view's byte ranges that `(view, offset, count, element size)` reads, with `stride`.
fn extent(offset: usize, count: usize, element: usize, stride: Option<usize>) -> (usize, usize) {
    let step = stride.unwrap_or(element);
    let len = if count == 0 {
        0
    } else {
        (count - 1) * step + element
    };
    (offset, offset + len)
}

/// Every range of a view that an accessor (or a sparse accessor's indices or values) reads:
/// `(view, start, end)`; `None` where an accessor's layout cannot be told (then its view
/// is kept whole).
fn accessor_ranges(doc: &Document) -> Vec<(usize, Option<(usize, usize)>)> {
    let views = doc.array("bufferViews");
    let stride = |v: usize| views.get(v).and_then(|x| index(&x["byteStride"]));
    let mut out = Vec::new();
    for a in doc.array("accessors") {
        let count = index(&a["count"]).unwrap_or(0);
        if let Some(v) = index(&a["bufferView"]) {
            let off = index(&a["byteOffset"]).unwrap_or(0);
            out.push((
                v,
                element_bytes(a).map(|e| extent(off, count, e, stride(v))),
            ));
        }
        let Some(s) = a.get("sparse") else { continue };
        let n = index(&s["count"]).unwrap_or(0);
        let parts = [
            (
                &s["indices"],
                s["indices"]["componentType"].as_u64().map(|c| match c {
                    5121 => 1,
                    5123 => 2,
                    _ => 4,
                }),
            ),
            (&s["values"], element_bytes(a)),
        ];
        for (part, size) in parts {
            if let Some(v) = index(&part["bufferView"]) {
                let off = index(&part["byteOffset"]).unwrap_or(0);
                out.push((v, size.map(|e| extent(off, n, e, None))));
            }
        }
    }
    out
}

/// How each view of the document is kept.
fn keeps(doc: &Document) -> Vec<Keep> {
    let views = doc.array("bufferViews").to_vec();
    let mut keep = vec![Keep::Drop; views.len()];
    let mut whole = vec![false; views.len()];
    for img in doc.array("images") {
        if let Some(i) = index(&img["bufferView"]).filter(|&i| i < views.len()) {
            whole[i] = true;
        }
    }
    // Views named anywhere else (compression extensions) stay: any "bufferView" key outside
    // accessors and images counts.
    scan(&Value::Object(doc.json.clone()), &mut whole, true);
    // Views of other buffers, or with extensions, are kept whatever reads them, and so are
    // vertex and index views (with a `byteStride` or a `target`): players read a strided view
    // whole (three.js makes its interleaved array of `count * byteStride` bytes, more than the
    // last element's end).
    for (i, v) in views.iter().enumerate() {
        let gpu = v.get("byteStride").is_some() || v.get("target").is_some();
        if index(&v["buffer"]) != Some(0) || v.get("extensions").is_some() || gpu {
            whole[i] = true;
        }
    }
    for (v, range) in accessor_ranges(doc) {
        let Some(k) = keep.get_mut(v) else { continue };
        match (range, &mut *k) {
            (None, _) => whole[v] = true,
            (Some(r), Keep::Ranges(list)) => list.push(r),
            (Some(r), _) => *k = Keep::Ranges(vec![r]),
        }
    }
    for (i, k) in keep.iter_mut().enumerate() {
        let len = index(&views[i]["byteLength"]).unwrap_or(0);
        if whole[i] {
            *k = Keep::Whole;
        } else if let Keep::Ranges(list) = k {
            let merged = merge(list, len);
            // A view read whole stays as it is.
            *k = if merged == [(0, len)] {
                Keep::Whole
            } else {
                Keep::Ranges(merged)
            };
        }
    }
    keep
}

/// Ranges sorted and merged (overlapping or touching), clamped to `len`.
fn merge(list: &mut [(usize, usize)], len: usize) -> Vec<(usize, usize)> {
    list.sort_unstable();
    let mut out: Vec<(usize, usize)> = Vec::new();
    for &(s, e) in list.iter() {
        let (s, e) = (s.min(len), e.min(len));
        match out.last_mut() {
            Some(last) if s <= last.1 => last.1 = last.1.max(e),
            _ if e > s => out.push((s, e)),
            _ => {}
        }
    }
    out
}

/// Removes the buffer views of buffer 0 that no accessor, image or extension reads any more,
/// drops the bytes of the views read only by accessors that no accessor reads (keeping each
/// accessor's alignment), and repacks buffer 0 around what is kept: no byte of it stays that
/// nothing reads, but for the padding alignment needs.
pub(super) fn drop_views(doc: &mut Document) {
    let keep = keeps(doc);
    if keep.iter().all(|k| *k == Keep::Whole) && doc.bin.len() == live_length(doc) {
        return;
    }
    repack(doc, &keep);
}

/// The length buffer 0 has where its views lie one after the other from its start (with
/// padding to 4 bytes), in order: a buffer that holds nothing else.
fn live_length(doc: &Document) -> usize {
    let mut at = 0usize;
    for v in doc.array("bufferViews") {
        if index(&v["buffer"]) != Some(0) {
            continue;
        }
        let off = index(&v["byteOffset"]).unwrap_or(0);
        if off != at.next_multiple_of(4) {
            return usize::MAX;
        }
        at = off + index(&v["byteLength"]).unwrap_or(0);
    }
    at.next_multiple_of(4)
}

/// Every "bufferView" key outside the top-level accessors, images and views marks its view.
fn scan(v: &Value, used: &mut Vec<bool>, top: bool) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if top && (k == "accessors" || k == "images" || k == "bufferViews") {
                    continue;
                }
                if k == "bufferView"
                    && let Some(i) = index(x).filter(|&i| i < used.len())
                {
                    used[i] = true;
                }
                scan(x, used, false);
            }
        }
        Value::Array(a) => a.iter().for_each(|x| scan(x, used, false)),
        _ => {}
    }
}

/// Applies `f` to every "bufferView" value of the document but the views themselves.
fn walk(v: &mut Value, f: &dyn Fn(&mut Value), top: bool) {
    match v {
        Value::Object(m) => {
            for (k, x) in m.iter_mut() {
                if top && k == "bufferViews" {
                    continue;
                }
                if k == "bufferView" {
                    f(x);
                } else {
                    walk(x, f, false);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| walk(x, f, false)),
        _ => {}
    }
}

/// Where each kept range of a view moved: `(old start, old end, new start)` within the view.
type Moves = Vec<(usize, usize, usize)>;

/// A view's kept ranges laid end to end, each at the same offset modulo 4 as it had (so that
/// every accessor keeps its alignment): the bytes and where each range went.
fn pack_ranges(bytes: &[u8], ranges: &[(usize, usize)]) -> (Vec<u8>, Moves) {
    let mut out = Vec::new();
    let mut moves = Vec::new();
    for &(s, e) in ranges {
        while out.len() % 4 != s % 4 {
            out.push(0);
        }
        moves.push((s, e, out.len()));
        out.extend_from_slice(bytes.get(s..e).unwrap_or(&[]));
    }
    (out, moves)
}

/// The new offset within its view of what started at `off` in it.
fn moved(moves: &Moves, off: usize) -> usize {
    moves
        .iter()
        .find(|&&(s, e, _)| off >= s && off < e.max(s + 1))
        .map_or(off, |&(s, _, to)| to + (off - s))
}

/// Accessors (and sparse parts) on views whose ranges moved get their new offsets.
fn move_accessors(doc: &mut Document, moves: &[Option<Moves>]) {
    let fix = |part: &mut Value| {
        let Some(v) = index(&part["bufferView"]) else {
            return;
        };
        if let Some(Some(m)) = moves.get(v) {
            let off = index(&part["byteOffset"]).unwrap_or(0);
            part["byteOffset"] = Value::from(moved(m, off));
        }
    };
    for a in doc.array_mut("accessors") {
        fix(a);
        if let Some(s) = a.get_mut("sparse") {
            fix(&mut s["indices"]);
            fix(&mut s["values"]);
        }
    }
}

/// Keeps the views as `keep` says, repacks buffer 0 around them and renumbers references.
fn repack(doc: &mut Document, keep: &[Keep]) {
    let views = doc.array("bufferViews").to_vec();
    let mut moves: Vec<Option<Moves>> = vec![None; views.len()];
    let mut map = vec![usize::MAX; views.len()];
    let mut kept = Vec::new();
    let mut bin = Vec::new();
    let old = std::mem::take(&mut doc.bin);
    for (i, mut v) in views.into_iter().enumerate() {
        if keep[i] == Keep::Drop {
            continue;
        }
        map[i] = kept.len();
        if index(&v["buffer"]) == Some(0) {
            let off = index(&v["byteOffset"]).unwrap_or(0);
            let len = index(&v["byteLength"]).unwrap_or(0);
            let bytes = old.get(off..off + len).unwrap_or(&[]);
            while bin.len() % 4 != 0 {
                bin.push(0);
            }
            v["byteOffset"] = Value::from(bin.len());
            match &keep[i] {
                Keep::Ranges(r) => {
                    let (packed, m) = pack_ranges(bytes, r);
                    v["byteLength"] = Value::from(packed.len());
                    bin.extend_from_slice(&packed);
                    moves[i] = Some(m);
                }
                _ => bin.extend_from_slice(bytes),
            }
        }
        kept.push(v);
    }
    move_accessors(doc, &moves);
    // Meshopt's compressed bytes live in buffer 0 outside the views' own ranges: keep them.
    let mut tail: Vec<(usize, usize, usize)> = Vec::new();
    for (i, v) in kept.iter().enumerate() {
        if let Some(e) = v
            .get("extensions")
            .and_then(|e| e.get("EXT_meshopt_compression"))
            && index(&e["buffer"]) == Some(0)
        {
            tail.push((
                i,
                index(&e["byteOffset"]).unwrap_or(0),
                index(&e["byteLength"]).unwrap_or(0),
            ));
        }
    }
    for (i, off, len) in tail {
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let at = bin.len();
        bin.extend_from_slice(old.get(off..off + len).unwrap_or(&[]));
        kept[i]["extensions"]["EXT_meshopt_compression"]["byteOffset"] = Value::from(at);
    }
    doc.bin = bin;
    doc.json.insert("bufferViews".into(), Value::Array(kept));
    let remap = |v: &mut Value| {
        if let Some(i) = index(v).filter(|&i| i < map.len()) {
            *v = Value::from(map[i]);
        }
    };
    let mut root = Value::Object(std::mem::take(&mut doc.json));
    walk(&mut root, &remap, true);
    if let Value::Object(m) = root {
        doc.json = m;
    }
    doc.finish_buffers(None);
}
