//! One check of a file's animations against the glTF rules, before anything plays them.
//!
//! Two passes. [`check_targets`] runs in the loader, before the gltf crate sees the JSON (it
//! reads a channel's target unchecked): every target is a node and one of the four paths, or
//! a `KHR_animation_pointer` pointer that moves no geometry. [`problems`] runs on the loaded
//! view and reads the data: per animation, at least one channel and one channel per target;
//! per channel, a node animated by TRS (not a matrix), morph targets where weights are
//! animated, accessors of the types and counts glTF requires and without `byteStride`, key
//! times finite, `>= 0`, strictly increasing and declared by exact f32 `min`/`max`, at least
//! two keys for CUBICSPLINE (one key is valid for LINEAR and STEP), values finite and rotations
//! unit within the validator's 0.00769. Each problem names its animation, channel and key.
//! An empty sampler (both accessors of count 0, which some tools leave, though the schema
//! asks for at least one element) plays nothing and passes.
//!
//! Commands that play a file's animations (reduce, verify, fit, bake of an animated input)
//! refuse the first problem; `info` lists them all.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use super::pointer::{self, PointerChannel};
use super::{
    ChannelInfo, ChannelPath, ChannelValues, ComponentType, ElementType, GltfView, InputError,
    SamplerInterpolation,
};

/// How far from 1 a rotation key's length may be (the Khronos validator's allowance).
pub const UNIT_TOLERANCE: f64 = 0.00769;

/// Where in a file's animations a problem is.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct AnimationPlace {
    /// The animation's index.
    pub animation: usize,
    /// Its name, if it has one.
    pub name: Option<String>,
    /// The channel's index in the animation, for a problem of one channel.
    pub channel: Option<usize>,
    /// The field of the channel, for a problem of its JSON (`target.path`).
    pub field: Option<&'static str>,
    /// What the channel animates, in words (`node `Head` rotation`, `pointer /materials/0/…`).
    pub target: Option<String>,
}

impl std::fmt::Display for AnimationPlace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "animations[{}]", self.animation)?;
        if let Some(c) = self.channel {
            write!(f, ".channels[{c}]")?;
        }
        if let Some(field) = self.field {
            write!(f, ".{field}")?;
        }
        Ok(())
    }
}

impl AnimationPlace {
    /// The animation's name and the channel's target, in brackets after a message.
    fn context(&self) -> String {
        let parts: Vec<String> = self
            .name
            .iter()
            .map(|n| format!("animation `{n}`"))
            .chain(self.target.clone())
            .collect();
        if parts.is_empty() {
            String::new()
        } else {
            format!(" [{}]", parts.join(", "))
        }
    }
}

/// What is wrong with an animation or one of its channels.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Problem {
    /// An animation without channels (the schema requires at least one).
    #[error("the animation has no channels (glTF requires at least one)")]
    NoChannels,
    /// Two channels of one animation with one target.
    #[error(
        "the same target as channels[{first}]; glTF allows one channel per target in an animation"
    )]
    DuplicateTarget {
        /// The channel that has it first.
        first: usize,
    },
    /// A target path that is none of the core four.
    #[error("{} is not one of \"translation\", \"rotation\", \"scale\", \"weights\" (or \"pointer\" with KHR_animation_pointer)", found.as_ref().map_or("missing".to_string(), Value::to_string))]
    Path {
        /// What is written (`None`: nothing).
        found: Option<Value>,
    },
    /// A target node that is not a node of the file.
    #[error("{} is not a node index (the file has {nodes} nodes)", found.as_ref().map_or("missing".to_string(), Value::to_string))]
    Node {
        /// What is written (`None`: nothing).
        found: Option<Value>,
        /// How many nodes the file has.
        nodes: usize,
    },
    /// A pointer target without its pointer.
    #[error(
        "\"pointer\" (KHR_animation_pointer) needs the JSON pointer it animates in extensions.KHR_animation_pointer.pointer, which is missing"
    )]
    PointerMissing,
    /// A pointer target with a node.
    #[error(
        "a KHR_animation_pointer target has no node (the extension requires target.node undefined)"
    )]
    PointerWithNode,
    /// A pointer that moves vertices.
    #[error(
        "{pointer}: this KHR_animation_pointer channel moves geometry (a node's transform or \
         weights, a mesh's weights), which ratmotion's error bound would not see; write it as \
         a node channel (target.node and target.path)"
    )]
    PointerMovesGeometry {
        /// The pointer.
        pointer: String,
    },
    /// A sampler index out of range.
    #[error("{sampler} is not a sampler of the animation (it has {samplers})")]
    Sampler {
        /// The index written.
        sampler: usize,
        /// How many samplers the animation has.
        samplers: usize,
    },
    /// A node given by a matrix is animated.
    #[error(
        "the node is given by a matrix; glTF animates only nodes given by translation, rotation and scale"
    )]
    MatrixNode,
    /// Weights animated on a node without morph targets.
    #[error(
        "the channel animates morph target weights, but the node has no mesh with morph targets"
    )]
    NoMorphTargets,
    /// Accessors of the wrong types.
    #[error("the sampler's accessors do not have the types glTF requires for this path")]
    Types,
    /// An output count that does not fit the input.
    #[error(
        "the sampler output has {outputs} values for {times} key times ({interpolation} needs {needs})"
    )]
    Count {
        /// Values in the output.
        outputs: usize,
        /// Key times.
        times: usize,
        /// The interpolation.
        interpolation: &'static str,
        /// What it needs.
        needs: usize,
    },
    /// Too few keys for the interpolation.
    #[error("{keys} key(s); {interpolation} needs at least {needs}")]
    TooFewKeys {
        /// Keys there are.
        keys: usize,
        /// The interpolation.
        interpolation: &'static str,
        /// Keys it needs.
        needs: usize,
    },
    /// A sampler accessor in a buffer view with a stride.
    #[error(
        "accessors[{accessor}] is in a buffer view with a byteStride, which glTF forbids for animation data"
    )]
    Stride {
        /// The accessor.
        accessor: usize,
    },
    /// A key time that is NaN or infinite.
    #[error("key {key}: the time is {time}, not a finite number")]
    TimeNotFinite {
        /// The key.
        key: usize,
        /// Its time.
        time: f64,
    },
    /// A negative key time.
    #[error("key {key}: the time {time} s is negative (glTF key times are >= 0)")]
    TimeNegative {
        /// The key.
        key: usize,
        /// Its time.
        time: f64,
    },
    /// A key time that does not follow the one before.
    #[error("the key times do not increase strictly: key {key} at {time} s follows {previous} s")]
    TimeNotIncreasing {
        /// The key.
        key: usize,
        /// Its time.
        time: f64,
        /// The time before.
        previous: f64,
    },
    /// A sampler input without min/max.
    #[error(
        "accessors[{accessor}] (the key times) has no min and max, which glTF requires of a sampler input"
    )]
    NoBounds {
        /// The accessor.
        accessor: usize,
    },
    /// A sampler input whose min/max are not its first and last times.
    #[error(
        "accessors[{accessor}] (the key times) declares min {min} and max {max}, but the times run from {first} to {last} s"
    )]
    Bounds {
        /// The accessor.
        accessor: usize,
        /// Declared.
        min: f64,
        /// Declared.
        max: f64,
        /// The first time.
        first: f64,
        /// The last time.
        last: f64,
    },
    /// A value that is NaN or infinite.
    #[error("key {key}: a value is {value}, not a finite number")]
    ValueNotFinite {
        /// The key.
        key: usize,
        /// The value.
        value: f64,
    },
    /// A rotation key that is not unit.
    #[error(
        "rotation key {key} is not a unit quaternion (length {length:.6}; glTF allows {UNIT_TOLERANCE} off)"
    )]
    NotUnit {
        /// The key.
        key: usize,
        /// Its length.
        length: f64,
    },
}

impl Problem {
    /// Whether the channel's keys cannot even be counted (wrong types or counts): `info`
    /// refuses those too.
    pub fn unreadable(&self) -> bool {
        matches!(self, Problem::Types | Problem::Count { .. })
    }
}

/// A problem and its place.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{place}: {problem}{}", place.context())]
pub struct AnimationProblem {
    /// Where.
    pub place: AnimationPlace,
    /// What.
    pub problem: Problem,
}

/// A file whose animations break a glTF rule.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}: {problem}", file.display())]
pub struct AnimationError {
    /// The file.
    pub file: PathBuf,
    /// The (first) problem.
    pub problem: AnimationProblem,
}

fn index(v: Option<&Value>) -> Option<usize> {
    v.and_then(Value::as_u64)
        .and_then(|x| usize::try_from(x).ok())
}

/// Every channel's target names a node of the file and one of the four core paths, or is a
/// `KHR_animation_pointer` pointer (no node, a pointer that moves no geometry, a sampler of the
/// animation). gltf-json 1.4.1 validates neither, and its reader unwraps both.
pub(crate) fn check_targets(root: &Map<String, Value>, file: &Path) -> Result<(), InputError> {
    let nodes = root
        .get("nodes")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let animations = root.get("animations").and_then(Value::as_array);
    for (a, animation) in animations.into_iter().flatten().enumerate() {
        let samplers = animation
            .get("samplers")
            .and_then(Value::as_array)
            .map_or(0, Vec::len);
        let channels = animation.get("channels").and_then(Value::as_array);
        for (c, channel) in channels.into_iter().flatten().enumerate() {
            let Some(target) = channel.get("target") else {
                continue; // a missing target is the gltf crate's to report
            };
            let fail = |field: &'static str, problem: Problem| {
                let place = AnimationPlace {
                    animation: a,
                    name: animation
                        .get("name")
                        .and_then(Value::as_str)
                        .map(str::to_string),
                    channel: Some(c),
                    field: Some(field),
                    target: None,
                };
                Err(InputError::Animation(Box::new(AnimationError {
                    file: file.to_path_buf(),
                    problem: AnimationProblem { place, problem },
                })))
            };
            let path = target.get("path");
            match path.and_then(Value::as_str) {
                Some("translation" | "rotation" | "scale" | "weights") => {}
                Some("pointer") => {
                    let Some(p) = pointer::pointer_of(channel) else {
                        return fail("target.path", Problem::PointerMissing);
                    };
                    if target.get("node").is_some() {
                        return fail("target.node", Problem::PointerWithNode);
                    }
                    if pointer::moves_geometry(p) {
                        let pointer = p.to_string();
                        return fail(
                            "target.extensions.KHR_animation_pointer.pointer",
                            Problem::PointerMovesGeometry { pointer },
                        );
                    }
                    match index(channel.get("sampler")) {
                        Some(s) if s < samplers => continue,
                        s => {
                            return fail(
                                "sampler",
                                Problem::Sampler {
                                    sampler: s.unwrap_or(usize::MAX),
                                    samplers,
                                },
                            );
                        }
                    }
                }
                _ => {
                    return fail(
                        "target.path",
                        Problem::Path {
                            found: path.cloned(),
                        },
                    );
                }
            }
            if index(target.get("node")).is_none_or(|n| n >= nodes) {
                return fail(
                    "target.node",
                    Problem::Node {
                        found: target.get("node").cloned(),
                        nodes,
                    },
                );
            }
        }
    }
    Ok(())
}

/// Every problem of the loaded file's animations (at most one per channel: the first found),
/// each channel named by its index as the file writes it (`written`, per animation: the
/// loader's order, see [`super::pointer`]).
pub fn problems(
    view: &GltfView,
    json: &Map<String, Value>,
    bin: &[u8],
    written: &[Vec<usize>],
) -> Vec<AnimationProblem> {
    let mut out = Vec::new();
    let names = node_names(json);
    for (a, anim) in view.animations.iter().enumerate() {
        let was = |c: usize| written.get(a).and_then(|w| w.get(c)).copied().unwrap_or(c);
        let place = |channel: Option<usize>, target: Option<String>| AnimationPlace {
            animation: a,
            name: anim.name.clone(),
            channel: channel.map(was),
            field: None,
            target,
        };
        if anim.channels.is_empty() && anim.pointers.is_empty() {
            out.push(AnimationProblem {
                place: place(None, None),
                problem: Problem::NoChannels,
            });
            continue;
        }
        let mut first: HashMap<String, usize> = HashMap::new();
        for (c, info) in anim.channels.iter().enumerate() {
            let target = format!("{} {}", names.label(info.node), info.path.name());
            let key = format!("{}/{}", info.node, info.path.name());
            let problem = match first.get(&key) {
                Some(&f) => Some(Problem::DuplicateTarget { first: was(f) }),
                None => {
                    first.insert(key, c);
                    node_channel(view, json, bin, (a, c), info).err()
                }
            };
            if let Some(problem) = problem {
                out.push(AnimationProblem {
                    place: place(Some(c), Some(target)),
                    problem,
                });
            }
        }
        for p in &anim.pointers {
            let problem = match first.get(&p.pointer) {
                Some(&f) => Some(Problem::DuplicateTarget { first: was(f) }),
                None => {
                    first.insert(p.pointer.clone(), p.channel);
                    pointer_channel(view, bin, p).err()
                }
            };
            if let Some(problem) = problem {
                let target = Some(format!("pointer {}", p.pointer));
                out.push(AnimationProblem {
                    place: place(Some(p.channel), target),
                    problem,
                });
            }
        }
    }
    out
}

/// The nodes' names, for labels.
struct Names(Vec<Option<String>>);

impl Names {
    fn label(&self, n: usize) -> String {
        match self.0.get(n).cloned().flatten() {
            Some(name) => format!("node `{name}`"),
            None => format!("nodes[{n}]"),
        }
    }
}

fn node_names(json: &Map<String, Value>) -> Names {
    let nodes = json.get("nodes").and_then(Value::as_array);
    Names(
        nodes
            .into_iter()
            .flatten()
            .map(|n| n.get("name").and_then(Value::as_str).map(str::to_string))
            .collect(),
    )
}

/// How many morph targets node `n`'s mesh has (its first primitive's).
fn morph_targets(json: &Map<String, Value>, n: usize) -> usize {
    let node = json
        .get("nodes")
        .and_then(Value::as_array)
        .and_then(|l| l.get(n));
    let mesh = index(node.and_then(|n| n.get("mesh")))
        .and_then(|m| json.get("meshes")?.as_array()?.get(m).cloned());
    mesh.as_ref()
        .and_then(|m| m.pointer("/primitives/0/targets"))
        .and_then(Value::as_array)
        .map_or(0, Vec::len)
}

/// Values per key of a sampler.
fn per_key(interpolation: SamplerInterpolation) -> usize {
    if interpolation == SamplerInterpolation::CubicSpline {
        3
    } else {
        1
    }
}

/// The first problem of node channel `c` of animation `a`.
fn node_channel(
    view: &GltfView,
    json: &Map<String, Value>,
    bin: &[u8],
    (a, c): (usize, usize),
    info: &ChannelInfo,
) -> Result<(), Problem> {
    let node = json
        .get("nodes")
        .and_then(Value::as_array)
        .and_then(|l| l.get(info.node));
    if info.path != ChannelPath::Weights && node.is_some_and(|n| n.get("matrix").is_some()) {
        return Err(Problem::MatrixNode);
    }
    let targets = morph_targets(json, info.node);
    if info.path == ChannelPath::Weights && targets == 0 {
        return Err(Problem::NoMorphTargets);
    }
    let width = if info.path == ChannelPath::Weights {
        targets
    } else {
        1
    };
    if empty(view, info.input, info.output) {
        return Ok(());
    }
    declared(view, info.input, info.output, info.interpolation, width)?;
    if view.check_channel(a, c).is_err() {
        return Err(Problem::Types);
    }
    let data = match view.channel_data(bin, a, c) {
        Ok(d) => d,
        // Compressed keys pass through unread (bake); the commands that play them decode
        // them first.
        Err(super::ChannelError::Compressed { .. }) => return Ok(()),
        Err(_) => return Err(Problem::Types),
    };
    times(view, info.input, &data.times)?;
    let per = per_key(info.interpolation);
    let finite = |values: &mut dyn Iterator<Item = f64>, width: usize| -> Result<(), Problem> {
        match values.enumerate().find(|(_, v)| !v.is_finite()) {
            Some((i, value)) => Err(Problem::ValueNotFinite {
                key: i / (width * per),
                value,
            }),
            None => Ok(()),
        }
    };
    match &data.values {
        ChannelValues::Translation(v) | ChannelValues::Scale(v) => {
            finite(&mut v.iter().flat_map(|x| x.to_array()), 3)
        }
        ChannelValues::Weights(v) => finite(&mut v.iter().copied(), width),
        ChannelValues::Rotation(v) => {
            finite(&mut v.iter().flat_map(|q| q.to_array()), 4)?;
            let values = v.iter().skip(usize::from(per == 3)).step_by(per);
            match values
                .enumerate()
                .find(|(_, q)| (q.length() - 1.0).abs() > UNIT_TOLERANCE)
            {
                Some((key, q)) => Err(Problem::NotUnit {
                    key,
                    length: q.length(),
                }),
                None => Ok(()),
            }
        }
    }
}

/// The first problem of a pointer channel: as a node channel's, its values read as stored.
fn pointer_channel(view: &GltfView, bin: &[u8], p: &PointerChannel) -> Result<(), Problem> {
    if empty(view, p.input, p.output) {
        return Ok(());
    }
    declared(view, p.input, p.output, p.interpolation, 1)?;
    let input = &view.accessors[p.input];
    if input.element != ElementType::Scalar || input.component != ComponentType::F32 {
        return Err(Problem::Types);
    }
    let t = view
        .read_f64_as_stored(bin, p.input)
        .ok_or(Problem::Types)?;
    times(view, p.input, &t)?;
    let width = view.accessors[p.output].element.width() * per_key(p.interpolation);
    let values = view
        .read_f64_as_stored(bin, p.output)
        .ok_or(Problem::Types)?;
    match values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((i, &value)) => Err(Problem::ValueNotFinite {
            key: i / width,
            value,
        }),
        None => Ok(()),
    }
}

/// Whether a sampler's accessors both have no elements.
fn empty(view: &GltfView, input: usize, output: usize) -> bool {
    view.accessors[input].count == 0 && view.accessors[output].count == 0
}

/// What the accessors declare: keys, the output count (`width` values per key and element:
/// the morph target count for weights), no stride.
fn declared(
    view: &GltfView,
    input: usize,
    output: usize,
    interpolation: SamplerInterpolation,
    width: usize,
) -> Result<(), Problem> {
    let (i, o) = (&view.accessors[input], &view.accessors[output]);
    let per = per_key(interpolation);
    let needs_keys = if per == 3 { 2 } else { 1 };
    if i.count < needs_keys {
        return Err(Problem::TooFewKeys {
            keys: i.count,
            interpolation: interpolation.name(),
            needs: needs_keys,
        });
    }
    let needs = i.count * per * width;
    if o.count != needs {
        return Err(Problem::Count {
            outputs: o.count,
            times: i.count,
            interpolation: interpolation.name(),
            needs,
        });
    }
    for acc in [i, o] {
        if acc.byte_stride.is_some() {
            return Err(Problem::Stride {
                accessor: acc.index,
            });
        }
    }
    Ok(())
}

/// Key times: finite, `>= 0`, strictly increasing, declared by exact f32 min/max.
fn times(view: &GltfView, input: usize, t: &[f64]) -> Result<(), Problem> {
    if let Some((key, &time)) = t.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(Problem::TimeNotFinite { key, time });
    }
    if let Some((key, &time)) = t.iter().enumerate().find(|&(_, &x)| x < 0.0) {
        return Err(Problem::TimeNegative { key, time });
    }
    if let Some(k) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Problem::TimeNotIncreasing {
            key: k + 1,
            time: t[k + 1],
            previous: t[k],
        });
    }
    let acc = &view.accessors[input];
    let bound = |v: &Option<Vec<f64>>| v.as_ref().and_then(|v| v.first().copied());
    let (Some(min), Some(max)) = (bound(&acc.min), bound(&acc.max)) else {
        return Err(Problem::NoBounds { accessor: input });
    };
    let (first, last) = (t[0], t[t.len() - 1]);
    // The declared bounds are the f32 values, whatever digits wrote them.
    #[allow(clippy::cast_possible_truncation)]
    let same = |a: f64, b: f64| a as f32 == b as f32;
    if !same(min, first) || !same(max, last) {
        return Err(Problem::Bounds {
            accessor: input,
            min,
            max,
            first,
            last,
        });
    }
    Ok(())
}
