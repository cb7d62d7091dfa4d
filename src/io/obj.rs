//! OBJ input through tobj: one glTF node per OBJ object (named after it, one primitive per
//! material), all children of one root node named after the file's stem. MTL materials become
//! metallic-roughness materials: `Kd` the base color factor, `map_Kd` a base color texture
//! whose image bytes are carried into the output, `d` (or `1 - Tr`) the alpha.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::document::min_max;
use super::{image_mime, Document, GltfView, InputError, Loaded, Source};

/// Loads an OBJ file (and its MTL files and texture images).
pub fn load(path: &Path) -> Result<Loaded, InputError> {
    let text = std::fs::read(path).map_err(|source| InputError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    from_bytes(text, path)
}

/// Parses OBJ text; `path` names it in messages and is the base of its MTL and image paths.
pub fn from_bytes(text: Vec<u8>, path: &Path) -> Result<Loaded, InputError> {
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let warnings = RefCell::new(Vec::new());
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (mut models, materials) = tobj::load_obj_buf(&mut text.as_slice(), &options, |mtl| {
        let full = base.join(mtl);
        match std::fs::read(&full) {
            Ok(bytes) => tobj::load_mtl_buf(&mut bytes.as_slice()),
            Err(e) => {
                warnings.borrow_mut().push(format!(
                    "{}: material library {} cannot be read ({e}); materials are left out",
                    path.display(),
                    full.display()
                ));
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    })
    .map_err(|e| InputError::Obj {
        file: path.to_path_buf(),
        message: locate_error(&text).unwrap_or_else(|| format!("cannot parse the OBJ: {e}")),
    })?;
    drop(text);
    let mut warnings = warnings.into_inner();
    let materials = match materials {
        Ok(m) => m,
        Err(tobj::LoadError::OpenFileFailed) => Vec::new(),
        Err(e) => {
            warnings.push(format!(
                "{}: the material library does not parse ({e}); materials are left out",
                path.display()
            ));
            Vec::new()
        }
    };
    let stem = path
        .file_stem()
        .map_or_else(|| "obj".to_string(), |s| s.to_string_lossy().into_owned());
    let mut doc = Document::new(concat!("ratmotion ", env!("CARGO_PKG_VERSION")));
    let material_index = add_materials(&mut doc, &materials, &base, path, &mut warnings);
    let mut children: Vec<usize> = Vec::new();
    let mut i = 0;
    while i < models.len() {
        // tobj splits an object at each material change: regroup consecutive models by name.
        let name = models[i].name.clone();
        let mut primitives = Vec::new();
        while i < models.len() && models[i].name == name {
            // Each mesh's arrays are freed once they are in the buffer.
            let m = std::mem::take(&mut models[i].mesh);
            i += 1;
            if m.indices.is_empty() {
                continue;
            }
            check_finite(&m.positions, path)?;
            primitives.push(add_primitive(&mut doc, &m, &material_index));
        }
        if primitives.is_empty() {
            continue;
        }
        let mesh = doc.push("meshes", json!({"name": name, "primitives": primitives}));
        children.push(doc.push("nodes", json!({"name": name, "mesh": mesh})));
    }
    if children.is_empty() {
        return Err(InputError::Obj {
            file: path.to_path_buf(),
            message: "the OBJ has no faces".into(),
        });
    }
    let root = doc.push("nodes", json!({"name": stem, "children": children}));
    doc.push("scenes", json!({"nodes": [root]}));
    doc.json.insert("scene".into(), json!(0));
    doc.finish_buffers(None);
    let view = GltfView::new(&doc).map_err(|e| InputError::Gltf {
        file: path.to_path_buf(),
        message: format!("the document made from the OBJ is not valid: {e}"),
    })?;
    Ok(Loaded {
        document: doc,
        view,
        warnings,
        source: Source::Obj { root },
        resources: Vec::new(),
        written_order: Vec::new(),
    })
}

/// Finds the line of the first bad number or out-of-range face index (tobj's errors carry no
/// line): `line N: ...`.
fn locate_error(text: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(text);
    let (mut v, mut vt, mut vn) = (0i64, 0i64, 0i64);
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => v += 1,
            Some("vt") => vt += 1,
            Some("vn") => vn += 1,
            _ => {}
        }
    }
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let (Some(key), rest) = (words.next(), words) else {
            continue;
        };
        match key {
            "v" | "vt" | "vn" => {
                for w in rest {
                    if !w.parse::<f64>().is_ok_and(f64::is_finite) {
                        return Some(format!(
                            "line {}: `{key}` has `{w}` where a finite number belongs",
                            n + 1
                        ));
                    }
                }
            }
            "f" => {
                for w in rest {
                    for (k, (part, count, what)) in w
                        .split('/')
                        .zip([
                            (v, "vertices"),
                            (vt, "texture coordinates"),
                            (vn, "normals"),
                        ])
                        .map(|(p, (c, what))| (p, c, what))
                        .enumerate()
                    {
                        if part.is_empty() && k > 0 {
                            continue;
                        }
                        let Ok(i) = part.parse::<i64>() else {
                            return Some(format!(
                                "line {}: face index `{w}` is not a whole number",
                                n + 1
                            ));
                        };
                        let ok = if i > 0 {
                            i <= count
                        } else {
                            i < 0 && -i <= count
                        };
                        if !ok {
                            return Some(format!(
                                "line {}: face `{w}` refers to {what} {i}, but the file has {count}",
                                n + 1
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

fn check_finite(values: &[f32], path: &Path) -> Result<(), InputError> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(InputError::Obj {
            file: path.to_path_buf(),
            message: format!(
                "vertex {} has a coordinate that is not a finite number",
                i / 3 + 1
            ),
        });
    }
    Ok(())
}

fn add_primitive(doc: &mut Document, m: &tobj::Mesh, materials: &[Option<usize>]) -> Value {
    const ARRAY_BUFFER: u32 = 34962;
    const ELEMENT_ARRAY_BUFFER: u32 = 34963;
    let mut attributes = serde_json::Map::new();
    let pos = doc.push_f32_accessor(
        &m.positions,
        "VEC3",
        Some(min_max(&m.positions, 3)),
        Some(ARRAY_BUFFER),
    );
    attributes.insert("POSITION".into(), json!(pos));
    if m.normals.len() == m.positions.len() {
        let n = doc.push_f32_accessor(&m.normals, "VEC3", None, Some(ARRAY_BUFFER));
        attributes.insert("NORMAL".into(), json!(n));
    }
    if m.texcoords.len() * 3 == m.positions.len() * 2 {
        // OBJ puts v = 0 at the bottom of the image, glTF at the top.
        let uv: Vec<f32> = m
            .texcoords
            .chunks(2)
            .flat_map(|c| [c[0], 1.0 - c[1]])
            .collect();
        let t = doc.push_f32_accessor(&uv, "VEC2", None, Some(ARRAY_BUFFER));
        attributes.insert("TEXCOORD_0".into(), json!(t));
    }
    let view = doc.push_view(bytemuck::cast_slice(&m.indices), Some(ELEMENT_ARRAY_BUFFER));
    let indices = doc.push(
        "accessors",
        json!({"bufferView": view, "componentType": 5125, "count": m.indices.len(), "type": "SCALAR"}),
    );
    let mut prim = json!({"attributes": attributes, "indices": indices, "mode": 4});
    if let Some(Some(mat)) = m.material_id.and_then(|id| materials.get(id)) {
        prim["material"] = json!(mat);
    }
    prim
}

fn add_materials(
    doc: &mut Document,
    materials: &[tobj::Material],
    base: &Path,
    obj: &Path,
    warnings: &mut Vec<String>,
) -> Vec<Option<usize>> {
    materials
        .iter()
        .map(|m| {
            let kd = m.diffuse.unwrap_or([0.8, 0.8, 0.8]);
            let alpha = m.dissolve.or_else(|| {
                m.unknown_param
                    .get("Tr")
                    .and_then(|t| t.trim().parse::<f32>().ok())
                    .map(|tr| 1.0 - tr)
            });
            let alpha = alpha.unwrap_or(1.0).clamp(0.0, 1.0);
            let mut pbr = json!({
                "baseColorFactor": [kd[0], kd[1], kd[2], alpha],
                "metallicFactor": 0.0,
                "roughnessFactor": 1.0,
            });
            if let Some(tex) = &m.diffuse_texture {
                let file: PathBuf = base.join(tex);
                match std::fs::read(&file) {
                    Ok(bytes) => {
                        let mime = image_mime(&bytes, tex);
                        let view = doc.push_view(&bytes, None);
                        let image = doc.push(
                            "images",
                            json!({"name": tex, "bufferView": view, "mimeType": mime}),
                        );
                        if doc.array("samplers").is_empty() {
                            doc.push(
                                "samplers",
                                json!({"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}),
                            );
                        }
                        let texture = doc.push("textures", json!({"source": image, "sampler": 0}));
                        pbr["baseColorTexture"] = json!({"index": texture});
                    }
                    Err(e) => warnings.push(format!(
                        "{}: material `{}`: texture image {} cannot be read ({e}); left out",
                        obj.display(),
                        m.name,
                        file.display()
                    )),
                }
            }
            let mut mat = json!({"name": m.name, "pbrMetallicRoughness": pbr});
            if alpha < 1.0 {
                mat["alphaMode"] = json!("BLEND");
            }
            Some(doc.push("materials", mat))
        })
        .collect()
}
