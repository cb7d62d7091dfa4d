//! Re-keying existing animations (`reduce`): each animated node's translation and rotation, as
//! the input's own keys play them by the glTF rules, become the reference of the same key
//! placement that `bake` uses, with the certified bound; the new keys replace the old ones.
//!
//! What moves: per node, the box of everything below it in its own frame (animated nodes
//! below swept conservatively, [`crate::measure::geometry`]), under its scale (its scale
//! channel's range). A node that draws nothing (a camera, a light, an empty) is measured at
//! the corners of a unit box around its origin. Errors add up along a chain of re-keyed nodes;
//! [`allocate`] shares the tolerance among them where it saves most bytes. Within a node,
//! channels that hold still become two keys, a moving LINEAR scale keeps a subset of its keys,
//! and a moving translation and rotation get new keys ([`node`], [`plan`]). STEP channels,
//! moving CUBICSPLINE scales and morph weights are kept as they are ([`kept`] says why).
//!
//! The file is then written ([`write`]: new accessors packed in one buffer view, shared key
//! times written once, and every byte that nothing reads any more dropped) and certified
//! against the input by the code `verify --against` runs ([`crate::measure::compare`]): the
//! bound reported is that one. Where it is beyond the tolerance (the file's f32 rounding, or
//! corners measured from both files' ranges), the nodes' bounds as certified replace the
//! planned ones and the allocation is made again, until the file is within.

mod allocate;
mod channels;
pub mod kept;
mod node;
mod off_curve;
mod plan;
mod polish;
pub mod scale;
pub mod still;
mod write;

use serde::Serialize;

use crate::bake::{Interpolation, OptionsError, Player, Rotations};
use crate::io::{ChannelError, Document, GltfView};
use crate::measure::channels::Channel;
use crate::measure::geometry::chain_others;
pub use crate::measure::geometry::scene_tolerance;
use crate::measure::{certify_pair, sample_pair, PairBound};
use crate::scene::SceneGraph;
use allocate::{allocate, menus, Menu};
pub(crate) use channels::{node_channels, NodeChannels};
pub use kept::{Kept, KeptReason};

/// What to re-key and how. The default is the command line's: every animation, LINEAR keys
/// for glTF's playback, float rotations, the default tolerance.
///
/// # Examples
///
/// A looser tolerance than the default, for one animation by name:
///
/// ```
/// # use ratmotion::*;
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// # let rig = load(path.as_ref())?;
/// # let graph = rig.view.scene_graph(&rig.document.bin)?;
/// let opts = ReduceOptions {
///     tolerance: Some(1e-3),
///     animations: vec!["Nod".into()],
///     ..Default::default()
/// };
/// let (_, report) = reduce(rig.document, &rig.view, &graph, &opts)?;
/// assert_eq!((report.tolerance, report.tolerance_basis), (1e-3, "given"));
/// assert!(report.animations[0].certified_error <= 1e-3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, Default)]
pub struct ReduceOptions {
    /// Tolerance in scene units; `None`: 1e-4 of the scene's diagonal.
    pub tolerance: Option<f64>,
    /// The interpolation of the new keys.
    pub interpolation: Interpolation,
    /// Whose playback the new keys are placed for.
    pub player: Player,
    /// How rotation keys are stored.
    pub rotations: Rotations,
    /// The animations to re-key (by name); empty: all.
    pub animations: Vec<String>,
}

/// Why a re-keying failed.
///
/// # Examples
///
/// ```
/// use ratmotion::{load, reduce, ReduceError, ReduceOptions};
///
/// let dir = env!("CARGO_MANIFEST_DIR");
/// let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// let e = reduce(teapot.document, &teapot.view, &graph, &ReduceOptions::default()).unwrap_err();
/// assert_eq!(e, ReduceError::NoAnimations);
///
/// let rig = load(format!("{dir}/fixtures/animations/rig.glb").as_ref())?;
/// let graph = rig.view.scene_graph(&rig.document.bin)?;
/// let opts = ReduceOptions { animations: vec!["Walk".into()], ..Default::default() };
/// let e = reduce(rig.document, &rig.view, &graph, &opts).unwrap_err();
/// assert_eq!(e.to_string(), "no animation is named `Walk`; the animations are: `Nod`");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReduceError {
    /// Options that do not go together.
    #[error(transparent)]
    Options(#[from] OptionsError),
    /// The input has no animation.
    #[error("the file has no animations to re-key")]
    NoAnimations,
    /// A name given that no animation has.
    #[error("no animation is named `{name}`; the animations are: {available}")]
    NoSuchAnimation {
        /// The name.
        name: String,
        /// The names there are.
        available: String,
    },
    /// A channel whose data cannot be read.
    #[error(transparent)]
    Channel(#[from] ChannelError),
    /// The re-keyed file could not be read back to certify it (a fault of this tool).
    #[error("the re-keyed file could not be read back to certify it: {0}")]
    Written(String),
    /// Key times that do not increase.
    #[error(
        "animations[{animation}].channels[{channel}]: the key times do not increase strictly \
         (glTF requires it), so the animation has no one playback to keep"
    )]
    Times {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
    },
    /// A rotation key that is not a unit quaternion.
    #[error(
        "animations[{animation}].channels[{channel}]: rotation key {key} is not a unit \
         quaternion (its length is {length:e}; glTF requires unit rotations, the validator \
         allows 0.00769 off), so the animation has no one playback to keep"
    )]
    Rotation {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
        /// The key.
        key: usize,
        /// Its length.
        length: f64,
    },
}

/// One re-keyed node.
///
/// # Examples
///
/// ```
/// # use ratmotion::*;
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// # let rig = load(path.as_ref())?;
/// # let graph = rig.view.scene_graph(&rig.document.bin)?;
/// let (_, report) = reduce(rig.document, &rig.view, &graph, &ReduceOptions::default())?;
/// let nodes = &report.animations[0].nodes;
/// let names: Vec<_> = nodes.iter().map(|n| n.name.as_deref().unwrap()).collect();
/// assert_eq!(names, ["Head", "Neck", "Spine"]);
/// assert!(nodes.iter().all(|n| n.keys_after < n.keys_before));
/// assert!(nodes.iter().all(|n| n.max_error <= n.certified_error));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NodeReport {
    /// Node index.
    pub node: usize,
    /// Its name.
    pub name: Option<String>,
    /// Keys over all of the node's channels, before.
    pub keys_before: usize,
    /// Keys over all of its channels, after.
    pub keys_after: usize,
    /// The largest deviation at the certified bound's samples, of the file as written against
    /// the input (plus its scale's gap), in scene units: at most `certified_error`.
    pub max_error: f64,
    /// The certified bound, in scene units: what the node's change alone moves any point below
    /// it by. Where the animation's bound is that of the world positions along chains, a node's
    /// own can exceed it (measured at the farthest points the node moves, its errors pointing
    /// every way at once).
    pub certified_error: f64,
}

/// One animation.
///
/// # Examples
///
/// ```
/// # use ratmotion::*;
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// # let rig = load(path.as_ref())?;
/// # let graph = rig.view.scene_graph(&rig.document.bin)?;
/// let (_, report) = reduce(rig.document, &rig.view, &graph, &ReduceOptions::default())?;
/// let nod = &report.animations[0];
/// assert_eq!((nod.index, nod.name.as_deref()), (0, Some("Nod")));
/// assert!(nod.keys_after < nod.keys_before && nod.bytes_after < nod.bytes_before);
/// assert_eq!(nod.kept.len(), 1); // the head's rotation: new keys would not be smaller
/// let head: &Kept = &nod.kept[0];
/// assert_eq!((head.node.as_str(), head.paths.as_slice()), ("Head", &[ChannelPath::Rotation][..]));
/// assert!(matches!(head.reason, KeptReason::NotSmaller));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnimationReport {
    /// Index.
    pub index: usize,
    /// Name.
    pub name: Option<String>,
    /// Keys over all channels, before.
    pub keys_before: usize,
    /// Keys over all channels, after.
    pub keys_after: usize,
    /// Bytes of sampler data (inputs and outputs), before.
    pub bytes_before: usize,
    /// Bytes of sampler data, after.
    pub bytes_after: usize,
    /// The largest sampled deviation of any vertex, in scene units.
    pub max_error: f64,
    /// The certified bound on any vertex at any time, in scene units: the nodes' bounds added
    /// along chains, or where smaller, the bound of the world positions along them.
    pub certified_error: f64,
    /// The nodes re-keyed.
    pub nodes: Vec<NodeReport>,
    /// Samplers by what became of them: written anew as CUBICSPLINE or LINEAR, or kept.
    pub samplers: SamplerCounts,
    /// Channels removed: each stayed within its node's share of the tolerance of the value
    /// the node has without it, which the node now keeps; their nodes count among those
    /// re-keyed.
    pub channels_removed: usize,
    /// Channels kept as they were (`node.path (why)`).
    pub kept: Vec<Kept>,
}

/// An animation's samplers in the output, by what became of them.
///
/// # Examples
///
/// ```
/// # use ratmotion::*;
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// # let rig = load(path.as_ref())?;
/// # let graph = rig.view.scene_graph(&rig.document.bin)?;
/// let (_, report) = reduce(rig.document, &rig.view, &graph, &ReduceOptions::default())?;
/// let s = report.animations[0].samplers;
/// assert_eq!(s, SamplerCounts { cubicspline: 0, linear: s.linear, kept: 1 });
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct SamplerCounts {
    /// Written anew as CUBICSPLINE.
    pub cubicspline: usize,
    /// Written anew as LINEAR.
    pub linear: usize,
    /// Kept as the input has them.
    pub kept: usize,
}

/// What a re-keying did.
///
/// It serializes as the `--json` report of `ratmotion reduce` (less the files written).
///
/// # Examples
///
/// ```
/// # use ratmotion::*;
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// # let rig = load(path.as_ref())?;
/// # let graph = rig.view.scene_graph(&rig.document.bin)?;
/// let (_, report) = reduce(rig.document, &rig.view, &graph, &ReduceOptions::default())?;
/// assert_eq!(report.tolerance_basis, "diagonal");
/// assert_eq!((report.interpolation, report.player), ("LINEAR", "gltf"));
/// assert!(report.within_tolerance && report.notes.is_empty());
/// let json = serde_json::to_value(&report)?;
/// assert_eq!(json["animations"][0]["name"], "Nod");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReduceReport {
    /// The tolerance, in scene units.
    pub tolerance: f64,
    /// `given`, `diagonal` or `absolute`.
    pub tolerance_basis: &'static str,
    /// `"LINEAR"` or `"CUBICSPLINE"`.
    pub interpolation: &'static str,
    /// `"gltf"` or `"blender"`.
    pub player: &'static str,
    /// Per animation re-keyed.
    pub animations: Vec<AnimationReport>,
    /// Whether every certified bound is within the tolerance.
    pub within_tolerance: bool,
    /// What the numbers mean for this input, where it is not the plain case.
    pub notes: Vec<String>,
}

/// The tolerance and what it was taken from.
fn tolerance_of(opts: &ReduceOptions, graph: &SceneGraph) -> (f64, &'static str) {
    match opts.tolerance {
        Some(t) => (t, "given"),
        None => match scene_tolerance(graph) {
            Some(t) => (t, "diagonal"),
            None => (1e-4, "absolute"),
        },
    }
}

/// The animations to re-key: all, or those named (each of which must exist).
fn selected(view: &GltfView, opts: &ReduceOptions) -> Result<Vec<usize>, ReduceError> {
    let names: Vec<String> = (0..view.animations.len())
        .map(|i| crate::measure::channels::animation_name(view, i))
        .collect();
    for want in &opts.animations {
        if !names.contains(want) {
            return Err(ReduceError::NoSuchAnimation {
                name: want.clone(),
                available: names
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
    }
    Ok((0..names.len())
        .filter(|&a| opts.animations.is_empty() || opts.animations.contains(&names[a]))
        .collect())
}

/// One animation's re-keying: what it keeps as it is, each re-keyed node's menu and the
/// choice taken from it, its totals before, and its channels as the input plays them.
struct AnimationPlan {
    index: usize,
    kept: Vec<Kept>,
    menus: Vec<Menu>,
    chosen: Vec<usize>,
    keys_before: usize,
    bytes_before: usize,
    /// Keys over each node's channels, before.
    node_keys: std::collections::BTreeMap<usize, usize>,
    input: Vec<Channel>,
    /// Whether the animation is left as it is (not smaller as a whole).
    left: bool,
    /// What re-keying a node again needs: its channels, what moves, the rests and the views.
    per: Vec<Option<NodeChannels>>,
    animated: Vec<crate::measure::geometry::Animated>,
    rests: Vec<Option<node::Rest>>,
    own_view: Vec<bool>,
}

/// Plans animation `a`: reads it, makes every re-keyed node's menu and allocates; the shares
/// taken (and those beside them) are placed off the curve as well and the allocation made
/// again, a few rounds ([`off_curve`]).
fn plan_animation(
    doc: &Document,
    (view, graph): (&GltfView, &SceneGraph),
    a: usize,
    tolerance: f64,
    opts: &ReduceOptions,
) -> Result<AnimationPlan, ReduceError> {
    let mut kept = Vec::new();
    let (per, animated) = node_channels(view, &doc.bin, a, &mut kept, graph)?;
    let rekey = channels::nodes_to_rekey(&per, graph, &mut kept);
    // Counted as the output's are, KHR_animation_pointer channels on both sides.
    let (keys_before, bytes_before) = write::sampler_totals(doc, a);
    let rests = channels::rests(view, doc, graph, a);
    let own_view = channels::own_views(doc);
    let input = crate::measure::channels::read(view, &doc.bin, a, &mut Vec::new())?;
    let mut plan = AnimationPlan {
        index: a,
        kept,
        menus: Vec::new(),
        chosen: Vec::new(),
        keys_before,
        bytes_before,
        node_keys: write::keys_by_node(doc, a),
        input,
        left: false,
        per,
        animated,
        rests,
        own_view,
    };
    plan.menus = menus(plan.job((view, graph), opts), &rekey, &plan.per, tolerance);
    plan.chosen = allocate(graph, &plan.menus, tolerance);
    // The shares taken, placed again with LINEAR keys off the curve as well (the menus and
    // choices are taken out of the plan while its job, which borrows it, places them).
    let mut menus = std::mem::take(&mut plan.menus);
    let mut chosen = std::mem::take(&mut plan.chosen);
    let job = plan.job((view, graph), opts);
    for _ in 0..off_curve::ROUNDS {
        if !off_curve::add_choices(job, &plan.per, (&mut menus, &chosen)) {
            break;
        }
        chosen = allocate(graph, &menus, tolerance);
    }
    plan.menus = menus;
    plan.chosen = chosen;
    Ok(plan)
}

impl AnimationPlan {
    /// What re-keying one of its nodes needs.
    fn job<'a>(
        &'a self,
        (view, graph): (&'a GltfView, &'a SceneGraph),
        opts: &'a ReduceOptions,
    ) -> node::NodeJob<'a> {
        node::NodeJob {
            rests: &self.rests,
            own_view: &self.own_view,
            view,
            graph,
            animated: &self.animated,
            opts,
            animation: self.index,
            off_curve: false,
        }
    }

    /// Whether any node is re-keyed.
    fn rekeyed(&self) -> bool {
        !self.left
            && self
                .menus
                .iter()
                .zip(&self.chosen)
                .any(|(m, &c)| m.choices[c].rekeyed.is_some())
    }

    /// Whether a chosen re-keying was taken whatever the bytes.
    fn forced(&self) -> bool {
        !self.left
            && self
                .menus
                .iter()
                .zip(&self.chosen)
                .any(|(m, &c)| m.choices[c].rekeyed.as_ref().is_some_and(|r| r.forced))
    }
}

/// What writing one animation's choices did: its samplers by what became of them, and how
/// many of its channels went.
struct Written {
    samplers: SamplerCounts,
    channels_removed: usize,
}

/// The input with every plan's choices written, and what each wrote.
fn write_plans(
    mut doc: Document,
    view: &GltfView,
    plans: &[AnimationPlan],
) -> (Document, Vec<Written>) {
    let mut writer = write::Writer::new(&mut doc, view);
    let mut dropped_all = Vec::new();
    let mut written = Vec::new();
    for p in plans {
        let old = doc.array("animations")[p.index]["samplers"]
            .as_array()
            .map_or(0, Vec::len);
        let mut new_samplers = Vec::new();
        if !p.left {
            for (m, &c) in p.menus.iter().zip(&p.chosen) {
                for d in m.choices[c].rekeyed.iter().flat_map(|r| r.samplers.clone()) {
                    new_samplers.extend(writer.write(&mut doc, d));
                }
            }
        }
        let (dropped, channels_removed) = write::point_channels(&mut doc, p.index, new_samplers);
        let samplers = write::sampler_counts(&doc, p.index, old);
        dropped_all.push((p.index, dropped));
        written.push(Written {
            samplers,
            channels_removed,
        });
    }
    writer.finish(&mut doc);
    write::drop_samplers(&mut doc, &dropped_all);
    crate::io::compact(&mut doc);
    (doc, written)
}

/// How many times a file is written and certified before its plans stop being settled: in
/// the rounds before the last, the nodes' bounds as certified replace the planned ones and the
/// plans are settled. From the last on, the nodes of chains still beyond keep their own keys
/// ([`allocate::keep_beyond`], under the glTF rules) and an animation that is not smaller is
/// left as it is, the file written again while either changes something.
const ROUNDS: usize = 6;

/// Writes the plans' choices and certifies the file against the input within `tolerance`,
/// the plans settled ([`settle`], [`smaller`]) until the file is within `planned`, the
/// tolerance they were made for (or [`ROUNDS`] times): the file and each animation's report
/// (in the order of `plans`; its sampled deviation is left to [`sampled`]).
fn settled(
    doc: &Document,
    (view, graph): (&GltfView, &SceneGraph),
    plans: &mut [AnimationPlan],
    (planned, tolerance): (f64, f64),
    opts: &ReduceOptions,
) -> Result<(Document, Vec<AnimationReport>), ReduceError> {
    let mut round = 0;
    loop {
        let (out, written) = write_plans(doc.clone(), view, plans);
        let out_view = GltfView::new(&out).map_err(|e| ReduceError::Written(e.to_string()))?;
        let mut bounds = Vec::new();
        for p in plans.iter() {
            let b = crate::measure::channels::read(&out_view, &out.bin, p.index, &mut Vec::new())?;
            bounds.push(certify_pair(graph, (&p.input, &b), opts.player, tolerance));
        }
        round += 1;
        let mut changed = false;
        // From the last round on the plans are settled no more (the reports below say what
        // the file holds): under the glTF rules, the nodes on chains still beyond keep their
        // own keys, which certify 0, and the file is written again, until no chain is beyond
        // or no node is left to keep (each time at least one more keeps its keys); an
        // animation that is not smaller is still left as it is, and written.
        for (p, b) in plans.iter_mut().zip(&bounds) {
            if round < ROUNDS {
                changed |= settle(p, b, (view, graph), opts, planned);
            } else if opts.player == Player::Gltf && !p.left && b.total > planned {
                changed |=
                    allocate::keep_beyond(graph, &mut p.menus, &mut p.chosen, &b.nodes, planned);
            }
            changed |= smaller(p, &out);
        }
        if !changed {
            let files = Files {
                view,
                graph,
                out: &out,
            };
            let reports = plans
                .iter()
                .zip(written)
                .zip(&bounds)
                .map(|((p, w), b)| report(p, w, b, &files))
                .collect::<Vec<_>>();
            return Ok((out, reports));
        }
    }
}

/// Re-keys the animations of `doc` (its view `view`, hierarchy `graph`).
///
/// # Errors
///
/// [`ReduceError::Options`] for Blender's playback with CUBICSPLINE keys;
/// [`ReduceError::NoAnimations`] for a document without animations;
/// [`ReduceError::NoSuchAnimation`] for a name in `opts.animations` that no animation has;
/// [`ReduceError::Channel`] for a channel whose data cannot be read (compressed keys not yet
/// decoded: see [`crate::Loaded::decode_animations`]); [`ReduceError::Times`] and
/// [`ReduceError::Rotation`] for key times that do not increase or rotations off unit length,
/// which have no one playback to keep; [`ReduceError::Written`] if the output cannot be read
/// back to certify it.
///
/// # Examples
///
/// Fewer keys, written to a file and certified against the input by `verify --against`'s
/// code:
///
/// ```
/// use ratmotion::*;
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// let rig = load(path.as_ref())?;
/// let graph = rig.view.scene_graph(&rig.document.bin)?;
/// let (doc, report) = reduce(rig.document.clone(), &rig.view, &graph, &ReduceOptions::default())?;
/// let nod = &report.animations[0];
/// assert!(nod.keys_after < nod.keys_before, "{} -> {}", nod.keys_before, nod.keys_after);
/// let dir = tempfile::tempdir()?;
/// let out = dir.path().join("rig.glb");
/// write(doc, &out, Container::Glb, &[path.as_ref()])?;
/// let back = load(&out)?;
/// let input = Baked { view: &rig.view, bin: &rig.document.bin };
/// let output = Baked { view: &back.view, bin: &back.document.bin };
/// let check = verify_against(output, input, &[], Some(report.tolerance), Player::Gltf)?;
/// assert!(check.passed());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn reduce(
    doc: Document,
    view: &GltfView,
    graph: &SceneGraph,
    opts: &ReduceOptions,
) -> Result<(Document, ReduceReport), ReduceError> {
    if opts.player == Player::Blender && opts.interpolation == Interpolation::Cubic {
        return Err(OptionsError::BlenderCubic.into());
    }
    if view.animations.is_empty() {
        return Err(ReduceError::NoAnimations);
    }
    let animations = selected(view, opts)?;
    let (tolerance, basis) = tolerance_of(opts, graph);
    let Run {
        mut plans,
        mut out,
        mut reports,
    } = planned_run(&doc, (view, graph), &animations, tolerance, opts)?;
    let mut notes = Vec::new();
    let forced = plans.iter().any(AnimationPlan::forced);
    let rekeyed = plans.iter().any(AnimationPlan::rekeyed);
    let (written, before) = (file_size(&out), file_size(&doc));
    if written >= before && rekeyed && !forced {
        // Smaller keys whose accessors' JSON outweighs them: the animations stay as they are.
        for p in &mut plans {
            p.left = true;
        }
        (out, reports) = settled(
            &doc,
            (view, graph),
            &mut plans,
            (tolerance, tolerance),
            opts,
        )?;
        notes.push(format!(
            "re-keying would not make the file smaller (the JSON of the new accessors outweighs \
             the bytes of keys it saves: {written} bytes of JSON and buffer against {before}): \
             the animations are kept as they are"
        ));
    }
    let out_view = GltfView::new(&out).map_err(|e| ReduceError::Written(e.to_string()))?;
    sampled((&out, &out_view), graph, &plans, &mut reports, opts.player)?;
    let within = reports.iter().all(|r| r.certified_error <= tolerance);
    notes.extend(beyond_notes(&reports, tolerance, opts.player));
    notes.extend(all_linear_note(&reports, opts));
    notes.extend(integer_rotations_note(view, &animations, opts));
    Ok((
        out,
        ReduceReport {
            tolerance,
            tolerance_basis: basis,
            interpolation: match opts.interpolation {
                Interpolation::Linear => "LINEAR",
                Interpolation::Cubic => "CUBICSPLINE",
            },
            player: match opts.player {
                Player::Gltf => "gltf",
                Player::Blender => "blender",
            },
            animations: reports,
            within_tolerance: within,
            notes,
        },
    ))
}

/// The bytes of a document as written: its JSON and its buffer.
fn file_size(d: &Document) -> usize {
    d.json_bytes().len() + d.bin.len()
}

/// The animations planned, written and certified within `tolerance`, the plans made again
/// for larger tolerances where that pays ([`inflated`]); with `--interpolation cubic`, LINEAR
/// keys alone where their file is smaller (planned for larger tolerances, they may be).
fn planned_run(
    doc: &Document,
    (view, graph): (&GltfView, &SceneGraph),
    animations: &[usize],
    tolerance: f64,
    opts: &ReduceOptions,
) -> Result<Run, ReduceError> {
    let plan = |opts: &ReduceOptions, planned: f64| {
        let mut plans = animations
            .iter()
            .map(|&a| plan_animation(doc, (view, graph), a, planned, opts))
            .collect::<Result<Vec<_>, _>>()?;
        let (out, reports) = settled(doc, (view, graph), &mut plans, (planned, tolerance), opts)?;
        Ok(Run {
            plans,
            out,
            reports,
        })
    };
    let made = |opts: &ReduceOptions| {
        let run = inflated(|planned| plan(opts, planned), tolerance)?;
        polished(doc, (view, graph), run, tolerance, opts)
    };
    if opts.interpolation != Interpolation::Cubic {
        return made(opts);
    }
    let linear = ReduceOptions {
        interpolation: Interpolation::Linear,
        ..opts.clone()
    };
    // The two runs are independent: one per core where both are free (each is as it would be
    // alone, so the file taken is too).
    let (run, other) = rayon::join(|| made(opts), || made(&linear));
    let (run, other) = (run?, other?);
    let size = |r: &Run| (file_size(&r.out), r.bytes());
    let (a, b) = (size(&run), size(&other));
    Ok(
        if (a.0 > b.0 || a.1 > b.1) && other.certified() <= tolerance.max(run.certified()) {
            other
        } else {
            run
        },
    )
}

/// `run` with the choices [`polish::polish`] finds within `tolerance` on the file as written,
/// where that makes it smaller.
fn polished(
    doc: &Document,
    (view, graph): (&GltfView, &SceneGraph),
    run: Run,
    tolerance: f64,
    opts: &ReduceOptions,
) -> Result<Run, ReduceError> {
    if run.certified() > tolerance {
        return Ok(run);
    }
    let Run {
        mut plans,
        out,
        reports,
    } = run;
    let before: Vec<(Vec<usize>, bool)> =
        plans.iter().map(|p| (p.chosen.clone(), p.left)).collect();
    let bytes: Vec<usize> = reports.iter().map(|r| r.bytes_after).collect();
    if polish::polish(doc, (view, graph), (&mut plans, &bytes), tolerance, opts)? {
        let (new_out, new_reports) =
            settled(doc, (view, graph), &mut plans, (tolerance, tolerance), opts)?;
        let better = Run {
            plans,
            out: new_out,
            reports: new_reports,
        };
        if better.certified() <= tolerance
            && better.bytes() < reports.iter().map(|r| r.bytes_after).sum()
            && file_size(&better.out) <= file_size(&out)
        {
            return Ok(better);
        }
        // Not smaller as a whole after all: the plans as they were, with their file.
        plans = better.plans;
        for (p, (chosen, left)) in plans.iter_mut().zip(before) {
            p.chosen = chosen;
            p.left = left;
        }
    }
    Ok(Run {
        plans,
        out,
        reports,
    })
}

/// Where CUBICSPLINE keys were asked for and the file has none, why.
fn all_linear_note(reports: &[AnimationReport], opts: &ReduceOptions) -> Option<String> {
    let written = |f: fn(&SamplerCounts) -> usize| reports.iter().map(|r| f(&r.samplers)).sum();
    let (cubic, linear): (usize, usize) = (written(|s| s.cubicspline), written(|s| s.linear));
    if opts.interpolation != Interpolation::Cubic || cubic > 0 {
        return None;
    }
    Some(if linear > 0 {
        "no CUBICSPLINE sampler is written: LINEAR keys are fewer bytes for every channel \
         re-keyed here (CUBICSPLINE keys are taken only where they make the file smaller)"
            .into()
    } else {
        let removed: usize = reports.iter().map(|r| r.channels_removed).sum();
        let why = "--verbose says why each channel left is kept as it was";
        match removed {
            0 => format!("no CUBICSPLINE sampler is written: no channel is given new keys ({why})"),
            r => format!(
                "no CUBICSPLINE sampler is written: no channel is given new keys ({r} still \
                 {} removed; {why})",
                if r == 1 { "channel is" } else { "channels are" }
            ),
        }
    })
}

/// How many times the plans are made again for a larger tolerance, at most.
const INFLATIONS: usize = 3;
/// Plans are made again where their file certifies below this fraction of the tolerance.
const SLACK: f64 = 0.99;

/// The plans made by `plan` for the tolerance, and again for larger ones while their file
/// certifies well below it: the node bounds that plans add up along chains are each a node's
/// largest over the whole animation, and the certificate adds them time by time, which is
/// less. Each is made for `tolerance / certified` times the last one's tolerance, until one
/// certifies beyond the tolerance; of those within, the one of fewest bytes is taken.
fn inflated<P>(
    plan: impl Fn(f64) -> Result<P, ReduceError>,
    tolerance: f64,
) -> Result<P, ReduceError>
where
    P: Attempt,
{
    let mut best = plan(tolerance)?;
    if !best.rekeyed() {
        return Ok(best);
    }
    let (mut planned, mut last) = (tolerance, best.certified());
    for _ in 0..INFLATIONS {
        if last <= 0.0 || last > SLACK * tolerance {
            break;
        }
        planned *= tolerance / last;
        let next = plan(planned)?;
        last = next.certified();
        if last > tolerance {
            break;
        }
        if next.bytes() < best.bytes() {
            best = next;
        }
    }
    Ok(best)
}

/// What [`inflated`] compares of one attempt at re-keying.
trait Attempt {
    /// The largest certified bound of its animations.
    fn certified(&self) -> f64;
    /// Its animations' bytes.
    fn bytes(&self) -> usize;
    /// Whether any node is re-keyed.
    fn rekeyed(&self) -> bool;
}

/// The plans for one tolerance, their file and its reports.
struct Run {
    plans: Vec<AnimationPlan>,
    out: Document,
    reports: Vec<AnimationReport>,
}

impl Attempt for Run {
    fn certified(&self) -> f64 {
        self.reports
            .iter()
            .map(|r| r.certified_error)
            .fold(0.0, f64::max)
    }
    fn bytes(&self) -> usize {
        self.reports.iter().map(|r| r.bytes_after).sum()
    }
    fn rekeyed(&self) -> bool {
        self.plans.iter().any(AnimationPlan::rekeyed)
    }
}

/// After a file is certified (`bound`): where its chains are beyond the tolerance, the
/// chosen bounds of the nodes become the certified ones, each node on a chain beyond is
/// re-keyed again within a share smaller by what its certificate exceeds (the plan's bound
/// and the file's can differ a little), and the allocation is made again; where that changes
/// nothing, the node beyond most keeps its own keys. Returns whether the plan changed.
fn settle(
    p: &mut AnimationPlan,
    bound: &PairBound,
    (view, graph): (&GltfView, &SceneGraph),
    opts: &ReduceOptions,
    tolerance: f64,
) -> bool {
    if bound.total <= tolerance || p.left {
        return false;
    }
    for (m, &c) in p.menus.iter_mut().zip(&p.chosen) {
        if let Some(&(_, b)) = bound.nodes.iter().find(|(n, _)| *n == m.node) {
            m.certified(c, b, tolerance);
        }
    }
    let over = |n: usize| {
        bound.nodes.iter().find(|x| x.0 == n).map_or(0.0, |x| x.1)
            + chain_others(graph, &bound.nodes, n)
            - tolerance
    };
    tighter(p, (view, graph), opts, &over);
    // Keys made again that a file has certified beyond the tolerance take that bound.
    for m in &mut p.menus {
        m.carry();
    }
    let chosen = allocate(graph, &p.menus, tolerance);
    if chosen != p.chosen {
        p.chosen = chosen;
        return true;
    }
    // The node whose chains are beyond most keeps its own keys, where it may.
    let worst = (0..p.menus.len())
        .filter(|&i| p.chosen[i] != 0 && p.menus[i].choices[0].rekeyed.is_none())
        .filter(|&i| over(p.menus[i].node) > 0.0)
        .max_by(|&i, &j| {
            p.menus[i].choices[p.chosen[i]]
                .error
                .total_cmp(&p.menus[j].choices[p.chosen[j]].error)
        });
    match worst {
        Some(i) => {
            p.chosen[i] = 0;
            true
        }
        None => false,
    }
}

/// Each re-keyed node on a chain beyond the tolerance by `over` re-keyed again within a share
/// smaller in the ratio its certified bound must shrink, on all cores; the new choices join
/// the menus. Returns whether any did.
fn tighter(
    p: &mut AnimationPlan,
    (view, graph): (&GltfView, &SceneGraph),
    opts: &ReduceOptions,
    over: &(dyn Fn(usize) -> f64 + Sync),
) -> bool {
    use rayon::prelude::*;
    let todo: Vec<(usize, usize, f64)> = p
        .menus
        .iter()
        .zip(&p.chosen)
        .enumerate()
        .filter_map(|(i, (m, &c))| {
            let choice = &m.choices[c];
            let o = over(m.node);
            if o <= 0.0 || choice.rekeyed.is_none() || choice.share <= 0.0 || choice.error <= o {
                return None;
            }
            // 1% beyond the ratio, so that the next certificate lands within.
            let share = choice.share * (1.0 - o / choice.error) * 0.99;
            Some((i, m.node, share))
        })
        .collect();
    // Off the curve as well: these are the shares the file is settled at.
    let job = node::NodeJob {
        off_curve: true,
        ..p.job((view, graph), opts)
    };
    let per = &p.per;
    let tried: Vec<(usize, allocate::Choice)> = todo
        .par_iter()
        .map(|&(i, node, share)| (i, allocate::choice_at(job, node, per, share, false)))
        .collect();
    let mut any = false;
    for (i, c) in tried {
        if c.rekeyed.as_ref().is_some_and(|r| r.saved > 0 || r.forced) {
            p.menus[i].choices.push(c);
            any = true;
        }
    }
    any
}

/// Leaves an animation as it is where its re-keying is not smaller as a whole (keys shared
/// with channels that stay), unless keys were needed whatever the bytes; returns whether it
/// did.
fn smaller(p: &mut AnimationPlan, out: &Document) -> bool {
    if !p.rekeyed() || p.forced() {
        return false;
    }
    let (_, bytes_after) = write::sampler_totals(out, p.index);
    if bytes_after < p.bytes_before {
        return false;
    }
    p.left = true;
    true
}

/// The input and the output, as the reports read them (the output's nodes and meshes are the
/// input's: its hierarchy is the input's).
struct Files<'a> {
    view: &'a GltfView,
    graph: &'a SceneGraph,
    out: &'a Document,
}

/// An animation's report from its plan, what writing it did and its certificate (`bound`);
/// its largest deviation sampled as `verify --against` samples it is left to [`sampled`],
/// made once for the file returned.
fn report(p: &AnimationPlan, w: Written, bound: &PairBound, files: &Files) -> AnimationReport {
    let graph = files.graph;
    let mut kept = p.kept.clone();
    let mut nodes = Vec::new();
    let after = write::keys_by_node(files.out, p.index);
    for (m, &c) in p.menus.iter().zip(&p.chosen) {
        let choice = &m.choices[c];
        if p.left {
            match &choice.rekeyed {
                Some(r) => kept.push(Kept::new(
                    &graph.label(r.report.node),
                    &[],
                    KeptReason::AnimationNotSmaller,
                )),
                None => kept.extend(choice.kept.iter().cloned()),
            }
            continue;
        }
        kept.extend(choice.kept.iter().cloned());
        if let Some(r) = &choice.rekeyed {
            let mut n = r.report.clone();
            // The bound and the deviation at its samples of the file as written.
            if let Some(&(_, b)) = bound.nodes.iter().find(|(x, _)| *x == n.node) {
                n.certified_error = b;
            }
            if let Some(&(_, d)) = bound.sampled.iter().find(|(x, _)| *x == n.node) {
                n.max_error = d;
            }
            // Keys over all of the node's channels.
            n.keys_before = p.node_keys.get(&n.node).copied().unwrap_or(0);
            n.keys_after = after.get(&n.node).copied().unwrap_or(0);
            nodes.push(n);
        }
    }
    let (keys_after, bytes_after) = write::sampler_totals(files.out, p.index);
    AnimationReport {
        index: p.index,
        name: files.view.animations[p.index].name.clone(),
        keys_before: p.keys_before,
        keys_after,
        bytes_before: p.bytes_before,
        bytes_after,
        // Sampled once, on the file returned ([`sampled`]).
        max_error: 0.0,
        certified_error: bound.total,
        nodes,
        samplers: w.samplers,
        channels_removed: w.channels_removed,
        kept,
    }
}

/// Each report's largest deviation sampled between the input and `out`, the file `reduce`
/// returns, at the corners of every mesh's box (`max_error`): made once, for that file (the
/// plans made on the way compare their certified bounds and bytes alone).
fn sampled(
    (out, view): (&Document, &GltfView),
    graph: &SceneGraph,
    plans: &[AnimationPlan],
    reports: &mut [AnimationReport],
    player: Player,
) -> Result<(), ReduceError> {
    for (p, r) in plans.iter().zip(reports) {
        let b = crate::measure::channels::read(view, &out.bin, p.index, &mut Vec::new())?;
        r.max_error = sample_pair((graph, graph), (&p.input, &b), player).0 .0;
    }
    Ok(())
}

/// Where the input stores rotation keys as normalized integers (gltfpack's and
/// glTF-Transform's quantized files) and float rotations are asked for: that `--rotations
/// short` writes new ones 16-bit.
fn integer_rotations_note(
    input: &GltfView,
    animations: &[usize],
    opts: &ReduceOptions,
) -> Option<String> {
    use crate::io::{ChannelPath as Path, ComponentType};
    if opts.rotations != Rotations::Float {
        return None;
    }
    let integers = animations
        .iter()
        .filter_map(|&a| input.animations.get(a))
        .flat_map(|a| &a.channels)
        .filter(|c| c.path == Path::Rotation)
        .any(|c| {
            input
                .accessors
                .get(c.output)
                .is_some_and(|x| matches!(x.component, ComponentType::I8 | ComponentType::I16))
        });
    integers.then(|| {
        "the input stores rotation keys as normalized integers; new rotation keys are floats \
         here (4 bytes a component), so those channels are re-keyed only where that still \
         saves bytes: `--rotations short` writes them as 16-bit integers (their rounding \
         within the tolerance)"
            .into()
    })
}

/// Notes for the animations certified beyond the tolerance.
fn beyond_notes(reports: &[AnimationReport], tolerance: f64, player: Player) -> Vec<String> {
    reports
        .iter()
        .filter(|r| r.certified_error > tolerance)
        .map(|r| {
            let name = r
                .name
                .clone()
                .unwrap_or_else(|| format!("animations[{}]", r.index));
            if player == Player::Blender {
                format!(
                    "animation `{name}`: Blender plays the rotation keys that stay as they are by \
                     nlerp, up to {:.3e} from the input's slerp (certified; {:.3e} sampled), \
                     beyond the tolerance {tolerance:.3e}: the file is written, not within it",
                    r.certified_error, r.max_error
                )
            } else {
                format!(
                    "animation `{name}`: certified {:.3e} from the input ({:.3e} sampled), beyond \
                     the tolerance {tolerance:.3e}: the file is written, not within it",
                    r.certified_error, r.max_error
                )
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An attempt whose bound and bytes are given for each tolerance planned.
    #[derive(Debug, PartialEq)]
    struct Made {
        planned: f64,
        certified: f64,
        bytes: usize,
    }

    impl Attempt for Made {
        fn certified(&self) -> f64 {
            self.certified
        }
        fn bytes(&self) -> usize {
            self.bytes
        }
        fn rekeyed(&self) -> bool {
            true
        }
    }

    /// Plans whose certificate is `ratio` times the tolerance planned (to the power `power`),
    /// their bytes `table` by how often the plan was made; every tolerance planned is kept in
    /// `asked`.
    fn planner<'a>(
        (ratio, power): (f64, i32),
        table: &'a [usize],
        asked: &'a std::cell::RefCell<Vec<f64>>,
    ) -> impl Fn(f64) -> Result<Made, ReduceError> + 'a {
        move |planned| {
            let mut a = asked.borrow_mut();
            a.push(planned);
            Ok(Made {
                planned,
                certified: ratio * planned.powi(power),
                bytes: table[(a.len() - 1).min(table.len() - 1)],
            })
        }
    }

    #[test]
    fn plans_for_larger_tolerances_while_within_and_takes_the_fewest_bytes() {
        // Certified at 0.9 of what was planned: 1, 1/0.9, 1/0.81, ... of the tolerance 1,
        // each certifying 0.9, 1.0, 1.11: the third is beyond, so the second is the last.
        let asked = std::cell::RefCell::new(Vec::new());
        let best = inflated(planner((0.9, 1), &[100, 90, 80, 70], &asked), 1.0).unwrap();
        let asked = asked.into_inner();
        assert_eq!(asked.len(), 2, "{asked:?}");
        assert!((asked[1] - 1.0 / 0.9).abs() < 1e-12);
        assert_eq!(best.bytes, 90);
        assert!(best.certified <= 1.0);
    }

    #[test]
    fn keeps_the_first_plan_where_later_ones_are_larger_or_beyond() {
        let asked = std::cell::RefCell::new(Vec::new());
        // 0.5 of what was planned: 1, 2 (certified 1.0), then 2 again; bytes grow.
        let best = inflated(planner((0.5, 1), &[100, 120, 130], &asked), 1.0).unwrap();
        assert_eq!((best.planned, best.bytes), (1.0, 100));
        // A plan beyond the tolerance is never taken, though it has fewer bytes: 0.95, then
        // 0.95 / 0.95^2 = 1.05.
        let asked = std::cell::RefCell::new(Vec::new());
        let best = inflated(planner((0.95, 2), &[100, 10], &asked), 1.0).unwrap();
        assert_eq!(asked.borrow().len(), 2);
        assert_eq!((best.planned, best.bytes), (1.0, 100));
        // Within SLACK of the tolerance: planned once.
        let asked = std::cell::RefCell::new(Vec::new());
        let best = inflated(planner((0.995, 1), &[100, 10], &asked), 1.0).unwrap();
        assert_eq!((asked.borrow().len(), best.bytes), (1, 100));
    }
}
