//! Baking motions into glTF animation channels: where each motion goes ([`placement`],
//! shared with `verify`), and keys placed so that, as glTF consumers play them ([`Player`]),
//! the motion stays within a tolerance.

pub(crate) mod keys;
mod offcurve;
pub mod placement;
mod player;

use serde::Serialize;
use serde_json::{json, Value};

use crate::bound::ExactPath;
use crate::frames::{frame_times, FrameRate};
use crate::io::{min_max, Document};
use crate::motion::Motion;
use crate::scene::{Bound, SceneGraph};
use keys::{keys_at, place_keys, KeyJob, Keys, Reference, Tangents};
pub use keys::{KeyError, MAX_KEYS};
use placement::{default_tolerance, resolve, Driven, Target};
pub use placement::{Place, Placement, TargetError, ToleranceBasis};
pub(crate) use player::StoredKey;
pub use player::{Interpolation, Player, Rotations};

/// A tolerance: a positive finite length in scene units.
///
/// # Examples
///
/// ```
/// use ratmotion::Tolerance;
///
/// assert_eq!(Tolerance::new(1e-3)?.get(), 1e-3);
/// assert!(Tolerance::new(f64::NAN).is_err());
/// # Ok::<(), ratmotion::ToleranceError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Tolerance(f64);

/// A tolerance that is not a positive finite number.
///
/// # Examples
///
/// ```
/// let e = ratmotion::Tolerance::new(-0.5).unwrap_err();
/// assert_eq!(e.0, -0.5);
/// assert_eq!(e.to_string(), "the tolerance must be a positive number of scene units, found -0.5");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the tolerance must be a positive number of scene units, found {0}")]
pub struct ToleranceError(pub f64);

impl Tolerance {
    /// A tolerance of `t` scene units.
    ///
    /// # Errors
    ///
    /// A [`ToleranceError`] for `t` zero, negative, infinite or NaN.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{Tolerance, ToleranceError};
    ///
    /// assert!(Tolerance::new(0.01)? > Tolerance::new(0.001)?);
    /// assert_eq!(Tolerance::new(0.0), Err(ToleranceError(0.0)));
    /// # Ok::<(), ToleranceError>(())
    /// ```
    pub fn new(t: f64) -> Result<Tolerance, ToleranceError> {
        if t > 0.0 && t.is_finite() {
            Ok(Tolerance(t))
        } else {
            Err(ToleranceError(t))
        }
    }

    /// The length in scene units.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// How to bake. The default is the command line's: LINEAR keys for glTF's playback, float
/// rotations, the default tolerance, keys placed (not one per frame).
///
/// # Examples
///
/// A tighter tolerance takes more keys:
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// let coarse = BakeOptions { tolerance: Some(Tolerance::new(1e-2)?), ..Default::default() };
/// let fine = BakeOptions { tolerance: Some(Tolerance::new(1e-4)?), ..coarse };
/// let keys = |opts: &BakeOptions| -> Result<usize, BakeError> {
///     let (_, report) = bake(teapot.document.clone(), &graph, &fig5, "fig5", opts, &mut |_| {})?;
///     Ok(report.channels[0].keys)
/// };
/// assert!(keys(&fine)? > keys(&coarse)?);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BakeOptions {
    /// LINEAR or CUBICSPLINE samplers.
    pub interpolation: Interpolation,
    /// Whose playback the tolerance holds for.
    pub player: Player,
    /// How rotation keys are stored.
    pub rotations: Rotations,
    /// Absolute tolerance in scene units; `None`: the default.
    pub tolerance: Option<Tolerance>,
    /// `Some(fps)`: one LINEAR key per frame at the `frames` times, no reduction.
    pub dense_fps: Option<FrameRate>,
}

/// Options that do not go together.
///
/// # Examples
///
/// ```
/// use ratmotion::{BakeOptions, FrameRate, Interpolation, OptionsError};
///
/// let dense_cubic = BakeOptions {
///     interpolation: Interpolation::Cubic,
///     dense_fps: Some(FrameRate::new(30.0)?),
///     ..Default::default()
/// };
/// assert_eq!(dense_cubic.check(), Err(OptionsError::DenseCubic));
/// assert!(OptionsError::DenseCubic.to_string().contains("one LINEAR key per frame"));
/// # Ok::<(), ratmotion::FrameRateError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum OptionsError {
    /// Blender's playback with CUBICSPLINE keys.
    #[error(
        "Blender's playback refuses CUBICSPLINE keys: its importer discards their tangents \
         (it makes Bezier keys with automatic handles), so no tolerance could hold; use LINEAR \
         keys for Blender (`--interpolation linear`)"
    )]
    BlenderCubic,
    /// Dense keys with CUBICSPLINE.
    #[error("dense keys are one LINEAR key per frame; they do not go with CUBICSPLINE keys")]
    DenseCubic,
    /// 16-bit rotations with CUBICSPLINE.
    #[error(
        "16-bit rotations hold values in [-1, 1]; CUBICSPLINE tangents (per second) do not fit them: store LINEAR keys as shorts, or CUBICSPLINE keys as floats"
    )]
    ShortCubic,
}

impl BakeOptions {
    /// Refuses options that do not go together.
    ///
    /// # Errors
    ///
    /// With CUBICSPLINE keys: [`OptionsError::BlenderCubic`] for Blender's playback,
    /// [`OptionsError::DenseCubic`] for dense keys, [`OptionsError::ShortCubic`] for 16-bit
    /// rotations.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{BakeOptions, Interpolation, OptionsError, Player};
    ///
    /// let cubic = BakeOptions { interpolation: Interpolation::Cubic, ..Default::default() };
    /// assert_eq!(cubic.check(), Ok(()));
    /// let for_blender = BakeOptions { player: Player::Blender, ..cubic };
    /// assert_eq!(for_blender.check(), Err(OptionsError::BlenderCubic));
    /// ```
    pub fn check(&self) -> Result<(), OptionsError> {
        if self.interpolation == Interpolation::Cubic {
            if self.player == Player::Blender {
                return Err(OptionsError::BlenderCubic);
            }
            if self.dense_fps.is_some() {
                return Err(OptionsError::DenseCubic);
            }
            if self.rotations == Rotations::Short {
                return Err(OptionsError::ShortCubic);
            }
        }
        Ok(())
    }
}

/// Why a bake failed.
///
/// # Examples
///
/// A target that no node has is named, with the nodes there are:
///
/// ```
/// use ratmotion::*;
///
/// let dir = env!("CARGO_MANIFEST_DIR");
/// let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// let file = load(format!("{dir}/fixtures/hierarchy.glb").as_ref())?;
/// let graph = file.view.scene_graph(&file.document.bin)?;
/// let place = Place::Named("Elbow".into());
/// let placements = [Placement { place, motion: &spec.motions[0].motion, name: None }];
/// let opts = BakeOptions::default();
/// let e = bake(file.document, &graph, &placements, "a", &opts, &mut |_| {}).unwrap_err();
/// assert!(matches!(e, BakeError::Target(_)));
/// assert!(e.to_string().starts_with("motions[0].target: no node is named `Elbow`"), "{e}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, thiserror::Error)]
pub enum BakeError {
    /// Options that do not go together.
    #[error(transparent)]
    Options(#[from] OptionsError),
    /// The motions do not fit the document.
    #[error(transparent)]
    Target(#[from] TargetError),
    /// Keys could not meet the tolerance.
    #[error("motions[{motion}]: {source}")]
    Keys {
        /// Motion index.
        motion: usize,
        /// Why.
        source: KeyError,
    },
    /// Dense keys beyond the limit.
    #[error(
        "motions[{motion}]: {count:.0} frames at {fps} frames per second; the limit is {}",
        MAX_KEYS
    )]
    TooManyFrames {
        /// Motion index.
        motion: usize,
        /// Frames asked for.
        count: f64,
        /// The frame rate.
        fps: f64,
    },
    /// A node that is not a JSON object.
    #[error("nodes[{0}] is not an object")]
    NotAnObject(usize),
}

/// What one motion's channels hold.
///
/// # Examples
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// let opts = BakeOptions::default();
/// let (_, report) = bake(teapot.document, &graph, &fig5, "fig5", &opts, &mut |_| {})?;
/// let c = &report.channels[0];
/// assert_eq!((c.motion, c.node_name.as_deref()), (0, Some("motion")));
/// assert!(c.max_error <= c.certified_error && c.certified_error <= report.tolerance);
/// assert!(c.keys >= 2 && (0.0..=3.0).contains(&c.certified_error_time));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChannelReport {
    /// Index of the motion in the list baked (the spec's order).
    pub motion: usize,
    /// The motion's name.
    pub name: Option<String>,
    /// Index of the driven node in the output.
    pub node: usize,
    /// Its name.
    pub node_name: Option<String>,
    /// Keys in each of its channels (translation and rotation share them).
    pub keys: usize,
    /// The largest deviation sampled at the corners, in scene units (the error in the node's
    /// frame times the parent's largest stretch).
    pub max_error: f64,
    /// Where it was sampled, in seconds.
    pub max_error_time: f64,
    /// The certified bound over every time, in scene units (docs/bound.md).
    pub certified_error: f64,
    /// Near where the bound is largest, in seconds.
    pub certified_error_time: f64,
}

/// What a bake did.
///
/// It serializes as the `--json` report of `ratmotion bake`.
///
/// # Examples
///
/// The default tolerance is 1e-4 of the diagonal of what the motion moves:
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// let opts = BakeOptions::default();
/// let (_, report) = bake(teapot.document, &graph, &fig5, "fig5", &opts, &mut |_| {})?;
/// assert_eq!((report.interpolation, report.player), ("LINEAR", "gltf"));
/// assert_eq!(report.bound, ["mesh"]);
/// assert!(report.within_tolerance() && report.within_tolerance);
/// let json = serde_json::to_value(&report)?;
/// assert_eq!(json["tolerance_basis"], "diagonal");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BakeReport {
    /// The animation's name.
    pub animation: String,
    /// The tolerance in scene units.
    pub tolerance: f64,
    /// `"LINEAR"` or `"CUBICSPLINE"`.
    pub interpolation: &'static str,
    /// `"gltf"` or `"blender"`.
    pub player: &'static str,
    /// Whether the keys are one per frame.
    pub dense: bool,
    /// Where the tolerance comes from: `given`, `diagonal` (1e-4 of the diagonal of what the
    /// motions move) or `absolute` (1e-4 scene units: nothing driven draws a vertex).
    pub tolerance_basis: ToleranceBasis,
    /// What the error bound covers: `mesh`, `skinned`, `skinned (conservative)`,
    /// `instanced`, `morph`, `declared bounds` (empty: nothing driven draws a vertex).
    pub bound: Vec<&'static str>,
    /// Whether the certified error is within the tolerance (always, unless dense).
    pub within_tolerance: bool,
    /// The largest sampled deviation over all channels, in scene units.
    pub max_error: f64,
    /// The certified bound on the error of any vertex at any time, in scene units: the
    /// channels' bounds added along each chain of nested targets, the largest chain.
    pub certified_error: f64,
    /// One entry per motion.
    pub channels: Vec<ChannelReport>,
}

impl BakeReport {
    /// Whether the certified error is within the tolerance.
    pub fn within_tolerance(&self) -> bool {
        self.certified_error <= self.tolerance
    }
}

/// Places keys for every motion in `doc` (whose hierarchy at rest is `graph`) and adds the
/// animation. `progress` is called with the number of motions done.
///
/// The document's own animations are kept; the new one is added after them.
///
/// # Errors
///
/// [`BakeError::Options`] for options that do not go together ([`BakeOptions::check`]);
/// [`BakeError::Target`] for a placement that does not fit the document (no such node, a
/// name two nodes share, two motions on one node, a skinned mesh's node, a node matrix with
/// shear, a start before time 0, a whole-model motion without a scene);
/// [`BakeError::Keys`] when keys cannot meet the tolerance (f32 resolution, too many keys,
/// 16-bit rotations too coarse); [`BakeError::TooManyFrames`] for dense keys beyond the
/// limit; [`BakeError::NotAnObject`] for a node that is not a JSON object.
///
/// # Examples
///
/// The paper's Fig. 5 motion on the teapot, written as GLB and loaded back:
///
/// ```
/// use ratmotion::*;
///
/// let dir = env!("CARGO_MANIFEST_DIR");
/// let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// let motion = &spec.motions[0].motion;
/// let placements = [Placement { place: Place::NewRoot, motion, name: Some("fig5") }];
/// let (opts, mut done) = (BakeOptions::default(), 0);
/// let mut progress = |n: usize| done = n;
/// let (doc, report) = bake(teapot.document, &graph, &placements, "fig5", &opts, &mut progress)?;
/// assert_eq!(done, 1);
/// let tmp = tempfile::tempdir()?;
/// let out = tmp.path().join("teapot.glb");
/// write(doc, &out, Container::Glb, &[])?;
/// let back = load(&out)?;
/// assert_eq!(back.view.animations[0].name.as_deref(), Some(report.animation.as_str()));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn bake(
    mut doc: Document,
    graph: &SceneGraph,
    placements: &[Placement],
    animation_name: &str,
    opts: &BakeOptions,
    progress: &mut dyn FnMut(usize),
) -> Result<(Document, BakeReport), BakeError> {
    opts.check()?;
    let targets = resolve(graph, placements)?;
    let (tolerance, tolerance_basis) = match opts.tolerance {
        Some(t) => (t.get(), ToleranceBasis::Given),
        None => default_tolerance(&targets, placements),
    };
    let bound = targets
        .iter()
        .fold(Bound::default(), |b, t| b.union(t.bound))
        .names();
    let mut placed: Vec<Keys> = Vec::new();
    for (done, t) in targets.iter().enumerate() {
        placed.push(keys_for(placements[t.motion].motion, t, tolerance, opts)?);
        progress(done + 1);
    }
    let channels = write_animation(
        &mut doc,
        graph,
        placements,
        &targets,
        &placed,
        animation_name,
        opts,
    )?;
    let mut report = BakeReport {
        animation: animation_name.to_string(),
        tolerance,
        interpolation: interpolation_name(opts.interpolation),
        player: match opts.player {
            Player::Gltf => "gltf",
            Player::Blender => "blender",
        },
        dense: opts.dense_fps.is_some(),
        tolerance_basis,
        bound,
        within_tolerance: true,
        max_error: channels.iter().map(|c| c.max_error).fold(0.0, f64::max),
        certified_error: placement::chain_sum(
            graph,
            &targets,
            &channels
                .iter()
                .map(|c| c.certified_error)
                .collect::<Vec<_>>(),
        ),
        channels,
    };
    report.within_tolerance = report.within_tolerance();
    Ok((doc, report))
}

/// The keys of one motion: adaptive, or one per frame.
fn keys_for(
    m: &(dyn Motion + Sync),
    t: &Target,
    tolerance: f64,
    opts: &BakeOptions,
) -> Result<Keys, BakeError> {
    let job = KeyJob {
        corners: &t.corners,
        tolerance: tolerance / (t.stretch.max(1e-300) * t.depth as f64),
        interpolation: opts.interpolation,
        player: opts.player,
        rotations: opts.rotations,
        most: MAX_KEYS,
        nearest: false,
        off_curve: true,
        writes_translation: true,
    };
    match opts.dense_fps {
        Some(fps) => {
            let (a, b) = m.domain();
            let count = (b - a) * fps.get();
            if count > MAX_KEYS as f64 {
                return Err(BakeError::TooManyFrames {
                    motion: t.motion,
                    count,
                    fps: fps.get(),
                });
            }
            let exact = ExactPath::new(m);
            let r = Reference {
                path: &exact,
                domain: (a, b),
                tangents: Tangents::Derivative,
                candidates: &[],
            };
            Ok(keys_at(&r, &job, &frame_times(a, b, fps.get())))
        }
        None => {
            let order = match opts.interpolation {
                Interpolation::Linear => 0,
                Interpolation::Cubic => 1,
            };
            let exact = ExactPath::new(m);
            let r = Reference {
                path: &exact,
                domain: m.domain(),
                tangents: Tangents::Derivative,
                candidates: &[],
            };
            place_keys(&r, &job, &m.breaks(order)).map_err(|source| BakeError::Keys {
                motion: t.motion,
                source,
            })
        }
    }
}

/// Writes the keys and the animation into the document; returns the channel reports.
fn write_animation(
    doc: &mut Document,
    graph: &SceneGraph,
    placements: &[Placement],
    targets: &[Target],
    placed: &[Keys],
    animation_name: &str,
    opts: &BakeOptions,
) -> Result<Vec<ChannelReport>, BakeError> {
    let mut channels = Vec::new();
    let mut anim_samplers = Vec::new();
    let mut anim_channels = Vec::new();
    for (t, keys) in targets.iter().zip(placed) {
        let name = placements[t.motion].name;
        let node = apply_node(doc, graph, t, name, &keys.keys[0])?;
        let (input, t_out, r_out) = write_keys(doc, &keys.keys, opts.interpolation, opts.rotations);
        let interp = interpolation_name(opts.interpolation);
        for (path, output) in [("translation", t_out), ("rotation", r_out)] {
            anim_samplers.push(json!({"input": input, "output": output, "interpolation": interp}));
            anim_channels.push(json!({
                "sampler": anim_samplers.len() - 1,
                "target": {"node": node, "path": path},
            }));
        }
        channels.push(ChannelReport {
            motion: t.motion,
            name: name.map(str::to_string),
            node,
            node_name: doc.array("nodes")[node]
                .get("name")
                .and_then(Value::as_str)
                .map(str::to_string),
            keys: keys.keys.len(),
            max_error: keys.max_error * t.stretch,
            max_error_time: keys.max_error_time,
            certified_error: keys.certified_error * t.stretch,
            certified_error_time: keys.certified_error_time,
        });
    }
    doc.push(
        "animations",
        json!({"name": animation_name, "channels": anim_channels, "samplers": anim_samplers}),
    );
    doc.finish_buffers(None);
    Ok(channels)
}

fn interpolation_name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Linear => "LINEAR",
        Interpolation::Cubic => "CUBICSPLINE",
    }
}

fn f32s(v: &[f64]) -> Vec<f32> {
    #[allow(clippy::cast_possible_truncation)]
    v.iter().map(|&x| x as f32).collect()
}

/// Writes the key accessors; returns (input, translation output, rotation output).
fn write_keys(
    doc: &mut Document,
    keys: &[StoredKey],
    interp: Interpolation,
    rotations: Rotations,
) -> (usize, usize, usize) {
    (
        write_times(doc, keys),
        write_translations(doc, keys, interp),
        write_rotations(doc, keys, interp, rotations),
    )
}

/// The keys' times as a sampler input accessor (with its `min` and `max`).
pub(crate) fn write_times(doc: &mut Document, keys: &[StoredKey]) -> usize {
    let times = f32s(&keys.iter().map(|k| k.time).collect::<Vec<_>>());
    let (tmin, tmax) = min_max(&times, 1);
    doc.push_f32_accessor(&times, "SCALAR", Some((tmin, tmax)), None)
}

/// The values of a sampler output: per key the value, or for CUBICSPLINE the in-tangent, the
/// value and the out-tangent (the first in-tangent and the last out-tangent zero, as the
/// specification says they SHOULD be: they are never used).
fn outputs<const N: usize>(
    keys: &[StoredKey],
    interp: Interpolation,
    part: impl Fn(&StoredKey) -> ([f64; N], [f64; N], [f64; N]),
) -> Vec<f32> {
    let n = keys.len();
    let mut out: Vec<f64> = Vec::new();
    for (i, k) in keys.iter().enumerate() {
        let (value, a, b) = part(k);
        match interp {
            Interpolation::Linear => out.extend(value),
            Interpolation::Cubic => {
                out.extend(if i == 0 { [0.0; N] } else { a });
                out.extend(value);
                out.extend(if i + 1 == n { [0.0; N] } else { b });
            }
        }
    }
    f32s(&out)
}

/// The keys' translations as a sampler output's values.
pub(crate) fn translation_values(keys: &[StoredKey], interp: Interpolation) -> Vec<f32> {
    outputs(keys, interp, |k| {
        (
            k.translation.to_array(),
            k.in_tangent.0.to_array(),
            k.out_tangent.0.to_array(),
        )
    })
}

/// The keys' float rotations as a sampler output's values.
pub(crate) fn rotation_values(keys: &[StoredKey], interp: Interpolation) -> Vec<f32> {
    outputs(keys, interp, |k| {
        (
            k.rotation.to_array(),
            k.in_tangent.1.to_array(),
            k.out_tangent.1.to_array(),
        )
    })
}

/// The keys' translations as a sampler output accessor.
pub(crate) fn write_translations(
    doc: &mut Document,
    keys: &[StoredKey],
    interp: Interpolation,
) -> usize {
    doc.push_f32_accessor(&translation_values(keys, interp), "VEC3", None, None)
}

/// The keys' rotations as a sampler output accessor.
pub(crate) fn write_rotations(
    doc: &mut Document,
    keys: &[StoredKey],
    interp: Interpolation,
    rotations: Rotations,
) -> usize {
    if rotations == Rotations::Short {
        let v: Vec<f64> = keys.iter().flat_map(|k| k.rotation.to_array()).collect();
        return doc.push_i16_normalized_accessor(&v, "VEC4");
    }
    doc.push_f32_accessor(&rotation_values(keys, interp), "VEC4", None, None)
}

/// `name`, or `name.1`, `name.2`, ... when a node already has it.
fn unique_name(doc: &Document, name: &str) -> String {
    let taken = |n: &str| {
        doc.array("nodes")
            .iter()
            .any(|x| x.get("name").and_then(Value::as_str) == Some(n))
    };
    if !taken(name) {
        return name.to_string();
    }
    (1..)
        .map(|k| format!("{name}.{k}"))
        .find(|n| !taken(n))
        .unwrap_or_else(|| name.to_string())
}

/// Sets the driven node up for animation (TRS, rest pose = the first key) and returns its
/// index; a new root is created for [`Driven::NewRoot`].
fn apply_node(
    doc: &mut Document,
    graph: &SceneGraph,
    t: &Target,
    name: Option<&str>,
    first: &StoredKey,
) -> Result<usize, BakeError> {
    match t.driven {
        Driven::NewRoot => {
            let wrapped = placement::wrapped_roots(graph);
            let name = unique_name(doc, name.unwrap_or("motion"));
            // At rest (not playing), the new root holds the motion's start pose.
            let node = doc.push(
                "nodes",
                json!({
                    "name": name,
                    "children": wrapped,
                    "translation": first.translation.to_array(),
                    "rotation": first.rotation.to_array(),
                }),
            );
            let default = graph.scene.unwrap_or(0);
            for (s, roots) in graph.scenes.iter().enumerate() {
                if s != default && !roots.iter().any(|r| wrapped.contains(r)) {
                    continue;
                }
                // The wrapped roots give way to the new root; the others (skinned meshes'
                // nodes, and a scene's own roots) stay.
                let mut list = vec![node];
                list.extend(roots.iter().copied().filter(|r| !wrapped.contains(r)));
                doc.array_mut("scenes")[s]["nodes"] = json!(list);
            }
            Ok(node)
        }
        Driven::Node(n) => {
            let node = &mut doc.array_mut("nodes")[n];
            let Value::Object(obj) = node else {
                return Err(BakeError::NotAnObject(n));
            };
            // The node keeps its rest pose (the animation sets it while it plays); a matrix
            // becomes the TRS that glTF animates.
            if obj.remove("matrix").is_some()
                && let crate::scene::Local::Matrix(m) = graph.nodes[n].local
            {
                let (s, r, tr) = m.to_scale_rotation_translation();
                obj.insert("translation".into(), json!(tr.to_array()));
                obj.insert("rotation".into(), json!(r.to_array()));
                if t.scale != glam::DVec3::ONE {
                    obj.insert("scale".into(), json!(s.to_array()));
                }
            }
            Ok(n)
        }
    }
}
