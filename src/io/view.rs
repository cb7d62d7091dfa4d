//! The one typed view of a glTF document that the rest of the crate reads.
//!
//! A [`GltfView`] is made once per document, after the loader's checks, by the gltf crate's
//! validation; it hands out the scene graph ([`GltfView::scene_graph`]), mesh triangles,
//! animation channels and accessors as types of this crate. gltf and gltf-json types stay in
//! this module.

use glam::{DMat4, DQuat, DVec3};

use super::pointer::{self, PointerChannel};
use super::Document;
use crate::scene::{Local, Node, SceneError, SceneGraph};

/// Why a document cannot be viewed: the gltf crate's validation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ViewError(String);

/// How an accessor's components are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComponentType {
    /// `BYTE` (5120).
    I8,
    /// `UNSIGNED_BYTE` (5121).
    U8,
    /// `SHORT` (5122).
    I16,
    /// `UNSIGNED_SHORT` (5123).
    U16,
    /// `UNSIGNED_INT` (5125).
    U32,
    /// `FLOAT` (5126).
    F32,
}

impl ComponentType {
    /// Bytes per component.
    pub fn size(self) -> usize {
        match self {
            ComponentType::I8 | ComponentType::U8 => 1,
            ComponentType::I16 | ComponentType::U16 => 2,
            ComponentType::U32 | ComponentType::F32 => 4,
        }
    }
}

/// How many components an accessor's elements have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementType {
    /// `SCALAR`.
    Scalar,
    /// `VEC2`.
    Vec2,
    /// `VEC3`.
    Vec3,
    /// `VEC4`.
    Vec4,
    /// `MAT2`.
    Mat2,
    /// `MAT3`.
    Mat3,
    /// `MAT4`.
    Mat4,
}

impl ElementType {
    /// Components per element.
    pub fn width(self) -> usize {
        match self {
            ElementType::Scalar => 1,
            ElementType::Vec2 => 2,
            ElementType::Vec3 => 3,
            ElementType::Vec4 | ElementType::Mat2 => 4,
            ElementType::Mat3 => 9,
            ElementType::Mat4 => 16,
        }
    }
}

/// One accessor, as declared.
#[derive(Clone, Debug, PartialEq)]
pub struct AccessorInfo {
    /// Its index.
    pub index: usize,
    /// The component type.
    pub component: ComponentType,
    /// The element type.
    pub element: ElementType,
    /// Number of elements.
    pub count: usize,
    /// Whether integer components are normalized.
    pub normalized: bool,
    /// The declared `min`, when every entry is a number.
    pub min: Option<Vec<f64>>,
    /// The declared `max`, when every entry is a number.
    pub max: Option<Vec<f64>>,
    /// The `byteStride` of its buffer view, if any.
    pub byte_stride: Option<usize>,
    /// Whether it is sparse with no sparse entries (which the gltf crate cannot read).
    pub sparse_empty: bool,
}

/// An animated property.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// `translation`.
    Translation,
    /// `rotation`.
    Rotation,
    /// `scale`.
    Scale,
    /// `weights`.
    Weights,
}

impl Path {
    /// The name glTF writes.
    pub fn name(self) -> &'static str {
        match self {
            Path::Translation => "translation",
            Path::Rotation => "rotation",
            Path::Scale => "scale",
            Path::Weights => "weights",
        }
    }
}

/// A sampler's interpolation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerInterpolation {
    /// `STEP`.
    Step,
    /// `LINEAR`.
    Linear,
    /// `CUBICSPLINE`.
    CubicSpline,
}

impl SamplerInterpolation {
    /// The name glTF writes.
    pub fn name(self) -> &'static str {
        match self {
            SamplerInterpolation::Step => "STEP",
            SamplerInterpolation::Linear => "LINEAR",
            SamplerInterpolation::CubicSpline => "CUBICSPLINE",
        }
    }
}

/// One animation channel with its sampler.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelInfo {
    /// The node it drives.
    pub node: usize,
    /// The property.
    pub path: Path,
    /// The sampler's interpolation.
    pub interpolation: SamplerInterpolation,
    /// The sampler's input accessor (times).
    pub input: usize,
    /// The sampler's output accessor (values).
    pub output: usize,
}

/// One animation.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationInfo {
    /// Its name.
    pub name: Option<String>,
    /// Its node channels: channel `c` here is channel `c` of the document.
    pub channels: Vec<ChannelInfo>,
    /// Its `KHR_animation_pointer` channels, which follow the node channels in the document
    /// (see [`super::pointer`]).
    pub pointers: Vec<PointerChannel>,
}

/// A channel's values, widened to f64 (integer rotations dequantized).
///
/// # Examples
///
/// 8-bit rotations, read back as unit quaternions:
///
/// ```
/// use ratmotion::{load, ChannelValues};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/int8_rotation.gltf");
/// let file = load(path.as_ref())?;
/// let anim = &file.view.animations[0];
/// let c = anim.channels.iter().position(|c| c.path.name() == "rotation").unwrap();
/// let data = file.view.channel_data(&file.document.bin, 0, c)?;
/// let ChannelValues::Rotation(q) = &data.values else { panic!("a rotation") };
/// assert_eq!(data.values.path_name(), "rotation");
/// assert!(q.iter().all(|q| (q.length() - 1.0).abs() < 0.02));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub enum ChannelValues {
    /// Translations.
    Translation(Vec<DVec3>),
    /// Rotations `(x, y, z, w)`.
    Rotation(Vec<DQuat>),
    /// Scales.
    Scale(Vec<DVec3>),
    /// Morph target weights (flattened).
    Weights(Vec<f64>),
}

impl ChannelValues {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            ChannelValues::Translation(v) | ChannelValues::Scale(v) => v.len(),
            ChannelValues::Rotation(v) => v.len(),
            ChannelValues::Weights(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The channel path, as glTF names it.
    pub fn path_name(&self) -> &'static str {
        match self {
            ChannelValues::Translation(_) => "translation",
            ChannelValues::Rotation(_) => "rotation",
            ChannelValues::Scale(_) => "scale",
            ChannelValues::Weights(_) => "weights",
        }
    }
}

/// A channel's key times and values.
///
/// # Examples
///
/// ```
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/hierarchy.gltf");
/// let file = ratmotion::load(path.as_ref())?;
/// let slide = file.view.channel_data(&file.document.bin, 0, 0)?;
/// assert_eq!(slide.times.len(), 3);
/// assert_eq!(slide.values.len(), 3); // LINEAR: one value per key
/// assert!(slide.times.windows(2).all(|w| w[0] < w[1]));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelData {
    /// Key times in seconds, as stored (f32, widened).
    pub times: Vec<f64>,
    /// The values (three per key for CUBICSPLINE: in-tangent, value, out-tangent).
    pub values: ChannelValues,
}

/// Why a channel's data cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChannelError {
    /// The input accessor has no data to read.
    #[error("animations[{animation}].channels[{channel}]: the sampler input has no data")]
    Input {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
    },
    /// An input or output accessor whose type does not fit the channel.
    #[error(
        "animations[{animation}].channels[{channel}]: the sampler's accessors do not have the \
         types glTF requires for this path"
    )]
    Kind {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
    },
    /// A sampler accessor whose view's `byteStride` is shorter than one element (elements
    /// would overlap).
    #[error(
        "animations[{animation}].channels[{channel}]: a sampler accessor's buffer view has a \
         byteStride shorter than its elements"
    )]
    Stride {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
    },
    /// The output accessor has no data to read.
    #[error("animations[{animation}].channels[{channel}]: the sampler output has no data")]
    Output {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
    },
    /// An output accessor whose count does not fit the input's (glTF: as many values as key
    /// times, three times as many for CUBICSPLINE; times the morph target count for weights).
    #[error(
        "animations[{animation}].channels[{channel}]: the sampler output has {outputs} values \
         for {times} key times ({interpolation} needs {needs})"
    )]
    Count {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
        /// Values in the output accessor.
        outputs: usize,
        /// Key times in the input accessor.
        times: usize,
        /// The sampler's interpolation.
        interpolation: &'static str,
        /// What it needs, in words.
        needs: String,
    },
    /// Animation data compressed with `EXT_meshopt_compression`, not yet decoded
    /// ([`crate::Loaded::decode_animations`] decodes it; the commands do so themselves).
    #[error(
        "animations[{animation}].channels[{channel}]: EXT_meshopt_compression: the keys are \
         compressed and not decoded: `Loaded::decode_animations` decodes them (every command \
         that reads keys does so itself)"
    )]
    Compressed {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
    },
}

/// The typed view of a validated document.
///
/// # Examples
///
/// The accessors and animations as declared:
///
/// ```
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// let rig = ratmotion::load(path.as_ref())?;
/// let nod = &rig.view.animations[0];
/// assert_eq!((nod.name.as_deref(), nod.channels.len()), (Some("Nod"), 9));
/// let times = &rig.view.accessors[nod.channels[0].input];
/// assert_eq!(times.count, 24);
/// assert_eq!(rig.view.key_times(&rig.document.bin, times.index).len(), 24);
/// # Ok::<(), ratmotion::InputError>(())
/// ```
#[derive(Clone, Debug)]
pub struct GltfView {
    pub(super) gltf: gltf::Document,
    /// Per node, the `EXT_mesh_gpu_instancing` TRANSLATION, ROTATION and SCALE accessors.
    pub(super) instancing: Vec<Option<[Option<usize>; 3]>>,
    /// Per buffer view, whether `EXT_meshopt_compression` compresses it.
    pub(super) compressed_views: Vec<bool>,
    /// The accessors.
    pub accessors: Vec<AccessorInfo>,
    /// The animations.
    pub animations: Vec<AnimationInfo>,
}

impl GltfView {
    /// Validates the document's JSON with the gltf crate and makes the view.
    ///
    /// # Errors
    ///
    /// A `ViewError` (its message names the JSON path) for JSON that is not a valid glTF
    /// document, or an animation whose `KHR_animation_pointer` channel comes before a node
    /// channel (the loader puts them after).
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{Document, GltfView};
    ///
    /// let mut doc = Document::new("an example");
    /// assert!(GltfView::new(&doc)?.animations.is_empty());
    /// doc.push("nodes", serde_json::json!({"mesh": 3}));
    /// let e = GltfView::new(&doc).unwrap_err();
    /// assert!(e.to_string().contains("nodes[0].mesh"), "{e}");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(doc: &Document) -> Result<GltfView, ViewError> {
        Self::check(&doc.json)?;
        Self::from_checked(doc)
    }

    /// Validates glTF JSON (a value, not text) with the gltf crate, less what this crate
    /// handles itself (see [`validate`]).
    pub(crate) fn check(
        json: &serde_json::Map<String, serde_json::Value>,
    ) -> Result<(), ViewError> {
        let root = deserialize(json)?;
        validate(&root, json)
    }

    /// The view of a document whose JSON passed [`GltfView::check`] before the loader
    /// consolidated its buffers.
    pub(crate) fn from_checked(doc: &Document) -> Result<GltfView, ViewError> {
        let root = deserialize(&doc.json)?;
        let gltf = gltf::Document::from_json_without_validation(root);
        let accessors: Vec<AccessorInfo> = gltf.accessors().map(accessor_info).collect();
        let accessors_len = accessors.len();
        let json_animations = doc.array("animations");
        let mut animations = Vec::new();
        for (i, a) in gltf.animations().enumerate() {
            let (pointers, ordered) = json_animations
                .get(i)
                .map_or((Vec::new(), true), pointer::pointer_channels);
            if !ordered {
                return Err(ViewError(format!(
                    "animations[{i}]: a {} channel comes before a node channel; \
                     the loader puts them after (io::load)",
                    pointer::EXTENSION
                )));
            }
            animations.push(AnimationInfo {
                name: a.name().map(str::to_string),
                channels: a.channels().map(channel_info).collect(),
                pointers,
            });
        }
        let instancing = doc
            .array("nodes")
            .iter()
            .map(|n| {
                let a = n.pointer("/extensions/EXT_mesh_gpu_instancing/attributes")?;
                let index = |k: &str| {
                    a.get(k)
                        .and_then(serde_json::Value::as_u64)
                        .and_then(|i| usize::try_from(i).ok())
                        .filter(|&i| i < accessors_len)
                };
                Some([index("TRANSLATION"), index("ROTATION"), index("SCALE")])
            })
            .collect();
        let compressed_views = doc
            .array("bufferViews")
            .iter()
            .map(|v| v.pointer("/extensions/EXT_meshopt_compression").is_some())
            .collect();
        Ok(GltfView {
            gltf,
            instancing,
            compressed_views,
            accessors,
            animations,
        })
    }

    /// The node hierarchy at rest with the boxes of the meshes (from the vertex positions in
    /// `bin`, else from the accessors' `min`/`max`).
    ///
    /// # Errors
    ///
    /// A `SceneError` for nodes that do not form a forest: a node with two parents, a node
    /// that is its own ancestor, a scene that lists a child node or a node twice.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{Document, GltfView};
    /// use serde_json::json;
    ///
    /// let mut doc = Document::new("an example");
    /// doc.push("nodes", json!({"children": [1]}));
    /// doc.push("nodes", json!({}));
    /// doc.push("scenes", json!({"nodes": [0, 1]}));
    /// let e = GltfView::new(&doc)?.scene_graph(&doc.bin).unwrap_err();
    /// assert!(e.to_string().starts_with("scenes[0] lists nodes[1], which is a child"), "{e}");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn scene_graph(&self, bin: &[u8]) -> Result<SceneGraph, SceneError> {
        let geometry = self.geometry(bin);
        let nodes: Vec<Node> = self
            .gltf
            .nodes()
            .zip(geometry)
            .map(|(n, g)| Node {
                name: n.name().map(str::to_string),
                parent: None,
                children: n.children().map(|c| c.index()).collect(),
                local: local_of(n.transform()),
                mesh_box: g.mesh_box,
                skinned_mesh: g.skinned_mesh,
                skeleton_root: g.skeleton_root,
                bound: g.bound,
            })
            .collect();
        let scene = self
            .gltf
            .default_scene()
            .map(|s| s.index())
            .or_else(|| self.gltf.scenes().next().map(|s| s.index()));
        let scenes = self
            .gltf
            .scenes()
            .map(|s| s.nodes().map(|n| n.index()).collect())
            .collect();
        SceneGraph::new(nodes, scene, scenes)
    }

    /// Every node's name and children as written, whatever the hierarchy (for `info`, which
    /// lists even a document whose nodes do not form a forest).
    pub fn node_names_children(&self) -> Vec<(Option<String>, Vec<usize>)> {
        self.gltf
            .nodes()
            .map(|n| {
                (
                    n.name().map(str::to_string),
                    n.children().map(|c| c.index()).collect(),
                )
            })
            .collect()
    }

    /// The index of a node's mesh.
    pub fn node_mesh(&self, node: usize) -> Option<usize> {
        self.gltf.nodes().nth(node)?.mesh().map(|m| m.index())
    }

    /// The triangles of a node's mesh in the node's frame (none when it has no mesh).
    pub fn triangles(&self, bin: &[u8], node: usize) -> Vec<[DVec3; 3]> {
        let Some(mesh) = self.gltf.nodes().nth(node).and_then(|n| n.mesh()) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for prim in mesh.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let Some(pos) = prim
                .get(&gltf::Semantic::Positions)
                .and_then(|a| self.read_f64(bin, a.index()))
            else {
                continue;
            };
            let pos: Vec<DVec3> = pos.chunks_exact(3).map(DVec3::from_slice).collect();
            let idx: Vec<f64> = match prim.indices() {
                Some(a) => match self.read_f64(bin, a.index()) {
                    Some(i) => i,
                    None => continue,
                },
                None => (0..pos.len()).map(|i| i as f64).collect(),
            };
            for t in idx.chunks_exact(3) {
                // Indices are non-negative integers read exactly.
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                let g = |i: f64| pos.get(i as usize).copied();
                if let (Some(a), Some(b), Some(c)) = (g(t[0]), g(t[1]), g(t[2])) {
                    out.push([a, b, c]);
                }
            }
        }
        out
    }

    /// Whether a channel's accessors have the types glTF requires (the gltf crate's readers
    /// assume them).
    fn readable(&self, info: &ChannelInfo) -> bool {
        use ComponentType as C;
        let (i, o) = (&self.accessors[info.input], &self.accessors[info.output]);
        let input = i.element == ElementType::Scalar && i.component == C::F32;
        let int = |a: &AccessorInfo| {
            a.normalized && matches!(a.component, C::I8 | C::U8 | C::I16 | C::U16)
        };
        let output = match info.path {
            Path::Translation | Path::Scale => {
                o.element == ElementType::Vec3 && o.component == C::F32
            }
            Path::Rotation => o.element == ElementType::Vec4 && (o.component == C::F32 || int(o)),
            Path::Weights => o.element == ElementType::Scalar && (o.component == C::F32 || int(o)),
        };
        input && output
    }

    /// Whether channel `channel` of animation `animation` has the accessor types and counts
    /// glTF requires (`ChannelError::Kind`, `ChannelError::Count`), from the accessors'
    /// declarations alone; an empty accessor is read as no keys, and passes.
    ///
    /// # Errors
    ///
    /// `ChannelError::Kind` for accessor types that do not fit the path,
    /// `ChannelError::Stride` for a view whose `byteStride` is shorter than one element,
    /// `ChannelError::Count` for an output count that does not fit the input's.
    ///
    /// # Panics
    /// When the indices are out of range.
    ///
    /// # Examples
    ///
    /// A translation sampler whose output is its own key times (scalars):
    ///
    /// ```
    /// use ratmotion::GltfView;
    ///
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/hierarchy.gltf");
    /// let mut doc = ratmotion::load(path.as_ref())?.document;
    /// GltfView::new(&doc)?.check_channel(0, 0)?;
    /// let sampler = &mut doc.json["animations"][0]["samplers"][0];
    /// sampler["output"] = sampler["input"].clone();
    /// let e = GltfView::new(&doc)?.check_channel(0, 0).unwrap_err();
    /// assert!(e.to_string().starts_with("animations[0].channels[0]: the sampler's accessors"));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn check_channel(&self, animation: usize, channel: usize) -> Result<(), ChannelError> {
        let info = &self.animations[animation].channels[channel];
        if self.empty(info) {
            return Ok(());
        }
        if !self.readable(info) {
            return Err(ChannelError::Kind { animation, channel });
        }
        // The gltf crate's readers panic on a stride shorter than an element.
        let overlaps = |i: usize| {
            let a = &self.accessors[i];
            a.byte_stride
                .is_some_and(|s| s < a.element.width() * a.component.size())
        };
        if overlaps(info.input) || overlaps(info.output) {
            return Err(ChannelError::Stride { animation, channel });
        }
        let (times, outputs) = (
            self.accessors[info.input].count,
            self.accessors[info.output].count,
        );
        check_count(info, times, outputs, (animation, channel))
    }

    /// Whether either of a channel's accessors has nothing to read (the gltf crate's readers
    /// subtract one from the count).
    fn empty(&self, info: &ChannelInfo) -> bool {
        let empty = |i: usize| self.accessors[i].count == 0 || self.accessors[i].sparse_empty;
        empty(info.input) || empty(info.output)
    }

    /// The key times of a sampler input accessor as stored (none where they cannot be read):
    /// for `KHR_animation_pointer` channels, which [`GltfView::channel_data`] does not read.
    pub fn key_times(&self, bin: &[u8], input: usize) -> Vec<f64> {
        self.read_f64_as_stored(bin, input).unwrap_or_default()
    }

    /// The key times and values of channel `channel` of animation `animation`.
    ///
    /// # Errors
    ///
    /// The errors of [`GltfView::check_channel`]; `ChannelError::Compressed` for keys
    /// compressed with `EXT_meshopt_compression` (see [`crate::Loaded::decode_animations`]);
    /// `ChannelError::Input` or `ChannelError::Output` for an accessor with no data to read.
    ///
    /// # Panics
    /// When the indices are out of range.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::ChannelValues;
    ///
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
    /// let rig = ratmotion::load(path.as_ref())?;
    /// let data = rig.view.channel_data(&rig.document.bin, 0, 0)?;
    /// assert_eq!(data.times.len(), data.values.len());
    /// assert!(matches!(data.values, ChannelValues::Translation(_)));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn channel_data(
        &self,
        bin: &[u8],
        animation: usize,
        channel: usize,
    ) -> Result<ChannelData, ChannelError> {
        use gltf::animation::util::ReadOutputs;
        let anim = self.gltf.animations().nth(animation).expect("an animation");
        let ch = anim.channels().nth(channel).expect("a channel");
        let info = &self.animations[animation].channels[channel];
        if self.empty(info) {
            // The gltf crate's readers subtract one from the count: an empty accessor is read
            // here as no keys (which verify reports), never handed to them.
            let values = match info.path {
                Path::Translation => ChannelValues::Translation(Vec::new()),
                Path::Rotation => ChannelValues::Rotation(Vec::new()),
                Path::Scale => ChannelValues::Scale(Vec::new()),
                Path::Weights => ChannelValues::Weights(Vec::new()),
            };
            return Ok(ChannelData {
                times: Vec::new(),
                values,
            });
        }
        self.check_channel(animation, channel)?;
        let compressed = |i: usize| {
            self.gltf
                .accessors()
                .nth(i)
                .and_then(|a| a.view())
                .is_some_and(|v| {
                    self.compressed_views
                        .get(v.index())
                        .copied()
                        .unwrap_or(false)
                })
        };
        if compressed(info.input) || compressed(info.output) {
            return Err(ChannelError::Compressed { animation, channel });
        }
        let reader = ch.reader(|b| (b.index() == 0).then_some(bin));
        let times: Vec<f64> = reader
            .read_inputs()
            .ok_or(ChannelError::Input { animation, channel })?
            .map(f64::from)
            .collect();
        let widen3 = |v: [f32; 3]| DVec3::from_array(v.map(f64::from));
        let values = match reader
            .read_outputs()
            .ok_or(ChannelError::Output { animation, channel })?
        {
            ReadOutputs::Translations(it) => ChannelValues::Translation(it.map(widen3).collect()),
            ReadOutputs::Rotations(r) => {
                use gltf::animation::util::Rotations;
                // Normalized integers dequantized in f64, as the specification writes them.
                let q = |v: [f64; 4]| DQuat::from_array(v);
                ChannelValues::Rotation(match r {
                    Rotations::F32(it) => it.map(|v| q(v.map(f64::from))).collect(),
                    Rotations::I8(it) => it
                        .map(|v| q(v.map(|c| (f64::from(c) / 127.0).max(-1.0))))
                        .collect(),
                    Rotations::U8(it) => it.map(|v| q(v.map(|c| f64::from(c) / 255.0))).collect(),
                    Rotations::I16(it) => it
                        .map(|v| q(v.map(|c| (f64::from(c) / 32767.0).max(-1.0))))
                        .collect(),
                    Rotations::U16(it) => {
                        it.map(|v| q(v.map(|c| f64::from(c) / 65535.0))).collect()
                    }
                })
            }
            ReadOutputs::Scales(it) => ChannelValues::Scale(it.map(widen3).collect()),
            ReadOutputs::MorphTargetWeights(w) => {
                ChannelValues::Weights(w.into_f32().map(f64::from).collect())
            }
        };
        Ok(ChannelData { times, values })
    }
}

/// The output count glTF requires of a channel with `times` key times: as many values
/// (three per key for CUBICSPLINE), a multiple of that for morph weights.
fn check_count(
    info: &ChannelInfo,
    times: usize,
    outputs: usize,
    (animation, channel): (usize, usize),
) -> Result<(), ChannelError> {
    let per = if info.interpolation == SamplerInterpolation::CubicSpline {
        3
    } else {
        1
    };
    let (ok, needs) = if info.path == Path::Weights {
        (
            times > 0 && outputs.is_multiple_of(per * times) && outputs > 0,
            format!("a positive multiple of {}", per * times),
        )
    } else {
        (outputs == per * times, format!("{}", per * times))
    };
    if ok {
        return Ok(());
    }
    Err(ChannelError::Count {
        animation,
        channel,
        outputs,
        times,
        interpolation: info.interpolation.name(),
        needs,
    })
}

fn deserialize(
    json: &serde_json::Map<String, serde_json::Value>,
) -> Result<gltf::json::Root, ViewError> {
    // The field a wrong type is at, as a JSON path; pointer channels are not the gltf
    // crate's to read.
    let json = pointer::without_pointers(json);
    serde_path_to_error::deserialize(json.as_ref()).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if path.is_empty() || path == "." {
            ViewError(format!("not a valid glTF 2.0 document: {inner}"))
        } else {
            ViewError(format!("not a valid glTF 2.0 document: {path}: {inner}"))
        }
    })
}

/// The gltf crate's validation, less what this crate handles itself: required extensions
/// (the loader accepts or refuses them by its own list) and the missing buffer views of
/// accessors whose data `KHR_draco_mesh_compression` holds.
fn validate(
    root: &gltf::json::Root,
    json: &serde_json::Map<String, serde_json::Value>,
) -> Result<(), ViewError> {
    use gltf::json::validation::{Error, Validate};
    let mut draco: Vec<String> = Vec::new();
    let meshes = json.get("meshes").and_then(serde_json::Value::as_array);
    for mesh in meshes.into_iter().flatten() {
        let prims = mesh.get("primitives").and_then(serde_json::Value::as_array);
        for prim in prims.into_iter().flatten() {
            if prim
                .pointer("/extensions/KHR_draco_mesh_compression")
                .is_none()
            {
                continue;
            }
            let attributes = prim
                .get("attributes")
                .and_then(serde_json::Value::as_object);
            let indices = prim.get("indices").into_iter();
            for a in attributes
                .into_iter()
                .flat_map(|m| m.values())
                .chain(indices)
            {
                if let Some(i) = a.as_u64() {
                    draco.push(format!("accessors[{i}].bufferView"));
                }
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, err| {
        let path = path().as_str().to_string();
        let handled = match err {
            Error::Unsupported => path.starts_with("extensionsRequired"),
            Error::Missing => draco.contains(&path),
            _ => false,
        };
        if !handled {
            errors.push(format!("{path}: {err}"));
        }
    });
    if errors.is_empty() {
        Ok(())
    } else {
        errors.truncate(10);
        Err(ViewError(format!("invalid glTF: {}", errors.join("; "))))
    }
}

fn accessor_info(a: gltf::Accessor) -> AccessorInfo {
    use gltf::accessor::{DataType, Dimensions};
    let numbers = |v: Option<serde_json::Value>| -> Option<Vec<f64>> {
        v?.as_array()?
            .iter()
            .map(serde_json::Value::as_f64)
            .collect()
    };
    AccessorInfo {
        index: a.index(),
        component: match a.data_type() {
            DataType::I8 => ComponentType::I8,
            DataType::U8 => ComponentType::U8,
            DataType::I16 => ComponentType::I16,
            DataType::U16 => ComponentType::U16,
            DataType::U32 => ComponentType::U32,
            DataType::F32 => ComponentType::F32,
        },
        element: match a.dimensions() {
            Dimensions::Scalar => ElementType::Scalar,
            Dimensions::Vec2 => ElementType::Vec2,
            Dimensions::Vec3 => ElementType::Vec3,
            Dimensions::Vec4 => ElementType::Vec4,
            Dimensions::Mat2 => ElementType::Mat2,
            Dimensions::Mat3 => ElementType::Mat3,
            Dimensions::Mat4 => ElementType::Mat4,
        },
        count: a.count(),
        normalized: a.normalized(),
        min: numbers(a.min()),
        max: numbers(a.max()),
        byte_stride: a.view().and_then(|v| v.stride()),
        sparse_empty: a.sparse().is_some_and(|s| s.count() == 0),
    }
}

fn channel_info(c: gltf::animation::Channel) -> ChannelInfo {
    use gltf::animation::{Interpolation, Property};
    let sampler = c.sampler();
    ChannelInfo {
        node: c.target().node().index(),
        path: match c.target().property() {
            Property::Translation => Path::Translation,
            Property::Rotation => Path::Rotation,
            Property::Scale => Path::Scale,
            Property::MorphTargetWeights => Path::Weights,
        },
        interpolation: match sampler.interpolation() {
            Interpolation::Step => SamplerInterpolation::Step,
            Interpolation::Linear => SamplerInterpolation::Linear,
            Interpolation::CubicSpline => SamplerInterpolation::CubicSpline,
        },
        input: sampler.input().index(),
        output: sampler.output().index(),
    }
}

fn local_of(t: gltf::scene::Transform) -> Local {
    match t {
        gltf::scene::Transform::Matrix { matrix } => {
            Local::Matrix(DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from))))
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => Local::Trs {
            t: DVec3::from_array(translation.map(f64::from)),
            r: DQuat::from_array(rotation.map(f64::from)).normalize(),
            s: DVec3::from_array(scale.map(f64::from)),
        },
    }
}
