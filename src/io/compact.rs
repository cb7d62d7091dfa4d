//! Dropping animation data that nothing uses any more (after re-keying): accessors that only
//! animation samplers referred to, the buffer views only they read, and their bytes. Every
//! other accessor and view is kept, renumbered, with its bytes unchanged.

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
/// views only they read, and repacks the buffer's bytes.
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

/// Removes the buffer views of buffer 0 that no accessor, image or extension reads any more,
/// and repacks buffer 0 around the ones kept.
pub(super) fn drop_views(doc: &mut Document) {
    let views = doc.array("bufferViews").to_vec();
    let mut used = vec![false; views.len()];
    let mark = |v: &Value, used: &mut Vec<bool>| {
        if let Some(i) = index(v).filter(|&i| i < used.len()) {
            used[i] = true;
        }
    };
    for a in doc.array("accessors") {
        mark(&a["bufferView"], &mut used);
        if let Some(s) = a.get("sparse") {
            mark(&s["indices"]["bufferView"], &mut used);
            mark(&s["values"]["bufferView"], &mut used);
        }
    }
    for img in doc.array("images") {
        mark(&img["bufferView"], &mut used);
    }
    // Views named anywhere else (compression extensions) stay: any "bufferView" key outside
    // accessors and images counts.
    scan(&Value::Object(doc.json.clone()), &mut used, true);
    // Views of other buffers, or with extensions, are kept whatever reads them.
    for (i, v) in views.iter().enumerate() {
        if index(&v["buffer"]) != Some(0) || v.get("extensions").is_some() {
            used[i] = true;
        }
    }
    if used.iter().all(|&u| u) {
        return;
    }
    repack(doc, views, &used);
}

/// Every "bufferView" key outside the top-level accessors, images and views marks its view.
fn scan(v: &Value, used: &mut Vec<bool>, top: bool) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if top && (k == "accessors" || k == "images" || k == "bufferViews") {
                    continue;
                }
                if k == "bufferView" {
                    if let Some(i) = index(x).filter(|&i| i < used.len()) {
                        used[i] = true;
                    }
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

/// Keeps the views marked `used`, repacks buffer 0 around them and renumbers references.
fn repack(doc: &mut Document, views: Vec<Value>, used: &[bool]) {
    let mut map = vec![usize::MAX; views.len()];
    let mut kept = Vec::new();
    let mut bin = Vec::new();
    let old = std::mem::take(&mut doc.bin);
    for (i, mut v) in views.into_iter().enumerate() {
        if !used[i] {
            continue;
        }
        map[i] = kept.len();
        if index(&v["buffer"]) == Some(0) {
            let off = index(&v["byteOffset"]).unwrap_or(0);
            let len = index(&v["byteLength"]).unwrap_or(0);
            while bin.len() % 4 != 0 {
                bin.push(0);
            }
            v["byteOffset"] = Value::from(bin.len());
            bin.extend_from_slice(old.get(off..off + len).unwrap_or(&[]));
        }
        kept.push(v);
    }
    // Meshopt's compressed bytes live in buffer 0 outside the views' own ranges: keep them.
    let mut tail: Vec<(usize, usize, usize)> = Vec::new();
    for (i, v) in kept.iter().enumerate() {
        if let Some(e) = v
            .get("extensions")
            .and_then(|e| e.get("EXT_meshopt_compression"))
        {
            if index(&e["buffer"]) == Some(0) {
                tail.push((
                    i,
                    index(&e["byteOffset"]).unwrap_or(0),
                    index(&e["byteLength"]).unwrap_or(0),
                ));
            }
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
