//! A glTF document held as its JSON value (so that everything in it, known to us or not, is
//! kept as it was) and one binary buffer holding all of its buffer data.

use serde_json::{json, Map, Value};

/// A glTF document: the JSON root object and the bytes of its buffer 0.
///
/// Loading consolidates every buffer of the input that holds data into this one (buffer
/// views are re-pointed, their data kept byte for byte) and moves images stored in files into
/// it, so that the document can be written as GLB or as `.gltf` with one `.bin` or a data
/// URI. The only other buffers are `EXT_meshopt_compression` fallbacks, which hold no data.
///
/// # Examples
///
/// A document made by hand (one node, no mesh), validated and read as a scene:
///
/// ```
/// use ratmotion::{Document, GltfView};
/// use serde_json::json;
///
/// let mut doc = Document::new("an example");
/// let node = doc.push("nodes", json!({"name": "Empty", "translation": [1.0, 2.0, 3.0]}));
/// doc.push("scenes", json!({"nodes": [node]}));
/// doc.json.insert("scene".into(), json!(0));
/// let graph = GltfView::new(&doc)?.scene_graph(&doc.bin)?;
/// assert_eq!(graph.roots, [0]);
/// assert_eq!(graph.world(0).w_axis.truncate(), glam::DVec3::new(1.0, 2.0, 3.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    /// The JSON root object.
    pub json: Map<String, Value>,
    /// The bytes of buffer 0.
    pub bin: Vec<u8>,
}

impl Document {
    /// An empty glTF 2.0 document.
    pub fn new(generator: &str) -> Self {
        let mut json = Map::new();
        json.insert(
            "asset".into(),
            json!({"version": "2.0", "generator": generator}),
        );
        Document {
            json,
            bin: Vec::new(),
        }
    }

    /// The array stored under `key`, created empty when absent.
    pub fn array_mut(&mut self, key: &str) -> &mut Vec<Value> {
        let v = self
            .json
            .entry(key.to_string())
            .or_insert_with(|| Value::Array(Vec::new()));
        if !v.is_array() {
            *v = Value::Array(Vec::new());
        }
        v.as_array_mut().expect("just made an array")
    }

    /// The array stored under `key`, or an empty slice.
    pub fn array(&self, key: &str) -> &[Value] {
        self.json
            .get(key)
            .and_then(Value::as_array)
            .map_or(&[], Vec::as_slice)
    }

    /// Appends `value` to the array `key`, returning its index.
    pub fn push(&mut self, key: &str, value: Value) -> usize {
        let a = self.array_mut(key);
        a.push(value);
        a.len() - 1
    }

    /// Appends bytes to the buffer (4-byte aligned) as a new buffer view without `byteStride`.
    pub fn push_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut view = json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.push("bufferViews", view)
    }

    /// Appends `f32` data as an accessor of `count` elements of type `kind` (`"SCALAR"`,
    /// `"VEC3"`, `"VEC4"`), with `min`/`max` when given.
    pub fn push_f32_accessor(
        &mut self,
        data: &[f32],
        kind: &str,
        min_max: Option<(Vec<f32>, Vec<f32>)>,
        target: Option<u32>,
    ) -> usize {
        let width = match kind {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            _ => unreachable!("accessor type {kind}"),
        };
        let view = self.push_view(bytemuck::cast_slice(data), target);
        let mut acc = json!({
            "bufferView": view,
            "componentType": 5126,
            "count": data.len() / width,
            "type": kind,
        });
        if let Some((min, max)) = min_max {
            acc["min"] = json!(min);
            acc["max"] = json!(max);
        }
        self.push("accessors", acc)
    }

    /// Appends normalized signed 16-bit components (each `round(x * 32767)`) as an accessor.
    pub fn push_i16_normalized_accessor(&mut self, data: &[f64], kind: &str) -> usize {
        let width = match kind {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            _ => 4,
        };
        #[allow(clippy::cast_possible_truncation)]
        let ints: Vec<i16> = data
            .iter()
            .map(|&x| (x * 32767.0).round().clamp(-32767.0, 32767.0) as i16)
            .collect();
        let view = self.push_view(bytemuck::cast_slice(&ints), None);
        let acc = json!({
            "bufferView": view,
            "componentType": 5122,
            "normalized": true,
            "count": data.len() / width,
            "type": kind,
        });
        self.push("accessors", acc)
    }

    /// Sets `buffers` to the one buffer, with `uri` when given.
    pub fn finish_buffers(&mut self, uri: Option<String>) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut buffer = match self.array("buffers").first() {
            Some(Value::Object(b)) => b.clone(),
            _ => Map::new(),
        };
        // Buffers after the first are meshopt fallbacks, which hold no data: kept as they are.
        let fallbacks: Vec<Value> = self.array("buffers").iter().skip(1).cloned().collect();
        buffer.remove("uri");
        buffer.insert("byteLength".into(), json!(self.bin.len()));
        if let Some(uri) = uri {
            buffer.insert("uri".into(), json!(uri));
        }
        if self.bin.is_empty() && buffer.len() == 1 && fallbacks.is_empty() {
            self.json.remove("buffers");
            return;
        }
        let mut list = vec![Value::Object(buffer)];
        list.extend(fallbacks);
        *self.array_mut("buffers") = list;
    }

    /// The document's JSON text.
    pub fn json_bytes(&self) -> Vec<u8> {
        serde_json::to_vec(&self.json).expect("a JSON map always serializes")
    }
}

/// Component-wise minimum and maximum of `f32` data of the given width.
pub fn min_max(data: &[f32], width: usize) -> (Vec<f32>, Vec<f32>) {
    let mut min = vec![f32::INFINITY; width];
    let mut max = vec![f32::NEG_INFINITY; width];
    for chunk in data.chunks(width) {
        for (i, &v) in chunk.iter().enumerate() {
            min[i] = min[i].min(v);
            max[i] = max[i].max(v);
        }
    }
    (min, max)
}
