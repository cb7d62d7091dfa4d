//! Re-keying existing animations (`reduce`): each animated node's translation and rotation, as
//! the input's own keys play them by the glTF rules, become the reference of the same key
//! placement that `bake` uses, with the certified bound; the new keys replace the old ones.
//!
//! What moves: per node, the box of everything below it in its own frame (animated nodes
//! below swept conservatively, [`geometry`]), under its scale (its scale channel's range).
//! Errors add up along a chain of re-keyed nodes: each of a chain of `k` gets `T / k`,
//! divided by the largest stretch of the nodes above it, so the sum stays within `T` in scene
//! units. A node that draws nothing (a camera, a light, an empty) is measured at the corners of
//! a unit box around its origin. Within a node, channels that hold still become two keys, a
//! moving LINEAR scale keeps a subset of its keys, and a moving translation and rotation get
//! new keys ([`node`]). STEP channels, moving CUBICSPLINE scales and morph weights are kept as
//! they are.

pub mod geometry;
mod node;
pub mod scale;
pub mod still;

use glam::{DQuat, DVec3};
use rayon::prelude::*;
use serde::Serialize;
use serde_json::{json, Value};

use crate::bake::{Interpolation, OptionsError, Player, Rotations};
use crate::bound::channels::{channel_path, LinearRotation, Sampling, Track};
use crate::bound::PlayedPath;
use crate::io::{ChannelError, ChannelValues, Document, GltfView};
use crate::scene::{Aabb, Local, SceneGraph};
use geometry::Animated;

/// What to re-key and how.
#[derive(Clone, Debug)]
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

/// How far from 1 a rotation key's length may be (the glTF validator's threshold).
const UNIT_OFF: f64 = 0.00769;

/// Why a re-keying failed.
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
    /// The re-keyed file could not be compared as Blender plays it (a fault of this tool).
    #[error("the re-keyed file could not be compared as Blender plays it: {0}")]
    Blender(String),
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
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NodeReport {
    /// Node index.
    pub node: usize,
    /// Its name.
    pub name: Option<String>,
    /// Keys over the channels re-keyed, before.
    pub keys_before: usize,
    /// Keys over those channels, after.
    pub keys_after: usize,
    /// The largest deviation of the placed keys sampled, plus the exact deviations of the
    /// channels held still or thinned, in scene units.
    pub max_error: f64,
    /// The certified bound, in scene units.
    pub certified_error: f64,
}

/// One animation.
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
    /// The certified bound on any vertex at any time (added along chains), in scene units.
    pub certified_error: f64,
    /// The nodes re-keyed.
    pub nodes: Vec<NodeReport>,
    /// Channels kept as they were (`node.path (why)`).
    pub kept: Vec<String>,
}

/// What a re-keying did.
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

/// A node's translation, rotation and scale channels in one animation: (channel index,
/// sampling, times, values).
pub(crate) struct NodeChannels {
    pub(crate) translation: Option<(usize, Sampling, Vec<f64>, Vec<DVec3>)>,
    pub(crate) rotation: Option<(usize, Sampling, Vec<f64>, Vec<DQuat>)>,
    pub(crate) scale: Option<(usize, Sampling, Vec<f64>, Vec<DVec3>)>,
}

impl NodeChannels {
    /// The channels as tracks.
    pub(crate) fn tracks(&self) -> (Option<Track<'_, DVec3>>, Option<Track<'_, DQuat>>) {
        (
            self.translation.as_ref().map(|(_, s, t, v)| Track {
                sampling: *s,
                times: t,
                values: v,
            }),
            self.rotation.as_ref().map(|(_, s, t, v)| Track {
                sampling: *s,
                times: t,
                values: v,
            }),
        )
    }

    /// The key times of each channel.
    pub(crate) fn times(&self) -> Vec<&[f64]> {
        [
            self.translation.as_ref().map(|x| x.2.as_slice()),
            self.rotation.as_ref().map(|x| x.2.as_slice()),
        ]
        .into_iter()
        .flatten()
        .collect()
    }

    /// From the first key to the last of either channel.
    pub(crate) fn domain(&self) -> (f64, f64) {
        let times = self.times();
        let start = times.iter().map(|t| t[0]).fold(f64::INFINITY, f64::min);
        let end = times
            .iter()
            .map(|t| t[t.len() - 1])
            .fold(f64::NEG_INFINITY, f64::max);
        (start, end)
    }

    /// The node's translation and rotation as the input plays them by the glTF rules, over
    /// [`NodeChannels::domain`].
    pub(crate) fn reference(&self, graph: &SceneGraph, node: usize) -> PlayedPath {
        let (tr, rot) = self.tracks();
        channel_path(
            tr.as_ref(),
            rot.as_ref(),
            crate::verify::rest_of(graph, node),
            LinearRotation::Slerp,
            self.domain(),
        )
    }
}

fn sampling(i: crate::io::SamplerInterpolation) -> Sampling {
    crate::verify::sampling_of(i)
}

/// The values a player can reach on a translation or scale channel: the keys, and for
/// CUBICSPLINE the Bézier control points of each segment (which hold it).
pub(crate) fn reachable(sampling: Sampling, times: &[f64], v: &[DVec3]) -> Vec<DVec3> {
    match sampling {
        Sampling::Step | Sampling::Linear => v.to_vec(),
        Sampling::Cubic => {
            let n = times.len();
            let mut pts = Vec::with_capacity(3 * n);
            for k in 0..n {
                pts.push(v[3 * k + 1]);
                if k + 1 < n {
                    let td = times[k + 1] - times[k];
                    pts.push(v[3 * k + 1] + v[3 * k + 2] * (td / 3.0));
                    pts.push(v[3 * k + 4] - v[3 * k + 3] * (td / 3.0));
                }
            }
            pts
        }
    }
}

/// The hull of a channel's reachable values ([`reachable`]).
pub(crate) fn hull(sampling: Sampling, times: &[f64], v: &[DVec3]) -> Option<Aabb> {
    Aabb::around(reachable(sampling, times, v))
}

/// A JSON index.
fn idx(v: &Value) -> Option<usize> {
    v.as_u64().and_then(|x| usize::try_from(x).ok())
}

fn bytes_of(view: &GltfView, accessor: usize) -> usize {
    view.accessors
        .get(accessor)
        .map_or(0, |a| a.count * a.element.width() * a.component.size())
}

/// The default tolerance: 1e-4 of the diagonal of the scene's box at rest.
pub fn scene_tolerance(graph: &SceneGraph) -> Option<f64> {
    let locals: Vec<_> = graph.nodes.iter().map(|n| n.local.matrix()).collect();
    let worlds = graph.worlds(&locals, glam::DMat4::IDENTITY);
    let mut bx: Option<Aabb> = None;
    for n in graph.scene_nodes() {
        if let Some(b) = graph.nodes[n].mesh_box {
            let w = b.transformed(&worlds[n]);
            bx = Some(bx.map_or(w, |x| x.union(&w)));
        }
    }
    bx.map(|b| 1e-4 * b.diagonal()).filter(|&t| t > 0.0)
}

/// Re-keys the animations of `doc` (its view `view`, hierarchy `graph`).
pub fn reduce(
    mut doc: Document,
    view: &GltfView,
    graph: &SceneGraph,
    opts: &ReduceOptions,
) -> Result<(Document, ReduceReport), ReduceError> {
    if opts.player == Player::Blender && opts.interpolation == Interpolation::Cubic {
        return Err(OptionsError::BlenderCubic.into());
    }
    if opts.rotations == Rotations::Short && opts.interpolation == Interpolation::Cubic {
        return Err(OptionsError::ShortCubic.into());
    }
    if view.animations.is_empty() {
        return Err(ReduceError::NoAnimations);
    }
    // Blender plays the input's own LINEAR rotation keys by nlerp: what stays as it is then
    // moves points too, so the output is certified against the input as `verify --against`
    // does, with the input's data as it was.
    let input_bin = (opts.player == Player::Blender).then(|| doc.bin.clone());
    let names: Vec<String> = view
        .animations
        .iter()
        .enumerate()
        .map(|(i, a)| a.name.clone().unwrap_or_else(|| format!("animations[{i}]")))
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
    let (tolerance, basis) = match opts.tolerance {
        Some(t) => (t, "given"),
        None => match scene_tolerance(graph) {
            Some(t) => (t, "diagonal"),
            None => (1e-4, "absolute"),
        },
    };
    let mut reports = Vec::new();
    let mut removed_samplers: Vec<(usize, Vec<usize>)> = Vec::new();
    for (a, name) in names.iter().enumerate() {
        if !opts.animations.is_empty() && !opts.animations.contains(name) {
            continue;
        }
        let snapshot = doc.clone();
        let (mut report, mut dropped, forced) =
            reduce_animation(&mut doc, view, graph, a, tolerance, opts)?;
        if !report.nodes.is_empty() && report.bytes_after >= report.bytes_before && !forced {
            // Not smaller as a whole (keys shared with channels that stay): kept as it was,
            // unless keys were needed whatever the bytes.
            doc = snapshot;
            dropped.clear();
            for n in report.nodes.drain(..) {
                report.kept.push(format!(
                    "{} (the animation would not be smaller: kept as it is)",
                    n.name.unwrap_or_else(|| format!("nodes[{}]", n.node))
                ));
            }
            report.keys_after = report.keys_before;
            report.bytes_after = report.bytes_before;
            report.max_error = 0.0;
            report.certified_error = 0.0;
        }
        removed_samplers.push((a, dropped));
        reports.push(report);
    }
    drop_samplers(&mut doc, &removed_samplers);
    crate::io::compact(&mut doc);
    let mut notes = Vec::new();
    if let Some(bin) = input_bin {
        played_by_blender(&doc, (view, &bin), tolerance, &mut reports, &mut notes)?;
    }
    let within = reports.iter().all(|r| r.certified_error <= tolerance);
    Ok((
        doc,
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

/// Each re-keyed animation of `doc` as Blender plays it against `input` by the glTF rules,
/// certified as `verify --against --player blender` certifies it: its bound and sampled
/// maximum where they are larger than the re-keying's own (the keys that stay, played by
/// nlerp, add to them), with a note for each beyond the tolerance.
fn played_by_blender(
    doc: &Document,
    (view, bin): (&GltfView, &[u8]),
    tolerance: f64,
    reports: &mut [AnimationReport],
    notes: &mut Vec<String>,
) -> Result<(), ReduceError> {
    let out = GltfView::new(doc).map_err(|e| ReduceError::Blender(e.to_string()))?;
    for r in reports {
        let name = r
            .name
            .clone()
            .unwrap_or_else(|| format!("animations[{}]", r.index));
        let v = crate::verify::verify_against(
            crate::verify::Baked {
                view: &out,
                bin: &doc.bin,
            },
            crate::verify::Baked { view, bin },
            std::slice::from_ref(&name),
            Some(tolerance),
            Player::Blender,
        )
        .map_err(|e| ReduceError::Blender(e.to_string()))?;
        r.certified_error = r.certified_error.max(v.certified_error);
        r.max_error = r.max_error.max(v.max_error);
        if r.certified_error > tolerance {
            notes.push(format!(
                "animation `{name}`: Blender plays the rotation keys that stay as they are by \
                 nlerp, up to {:.3e} from the input's slerp (certified; {:.3e} sampled), beyond \
                 the tolerance {tolerance:.3e}: the file is written, not within it",
                r.certified_error, r.max_error
            ));
        }
    }
    Ok(())
}

/// Reads an animation's channels per node (those with at least two keys), with the ranges of
/// every node's animated values; what is kept as it is goes into `kept`.
pub(crate) fn node_channels(
    view: &GltfView,
    bin: &[u8],
    a: usize,
    kept: &mut Vec<String>,
    graph: &SceneGraph,
) -> Result<(Vec<Option<NodeChannels>>, Vec<Animated>), ReduceError> {
    let n = graph.nodes.len();
    let mut per: Vec<Option<NodeChannels>> = (0..n).map(|_| None).collect();
    let mut animated = vec![Animated::default(); n];
    let label = |node: usize| {
        graph.nodes[node]
            .name
            .clone()
            .unwrap_or_else(|| format!("nodes[{node}]"))
    };
    for (c, info) in view.animations[a].channels.iter().enumerate() {
        let data = view.channel_data(bin, a, c)?;
        if data
            .times
            .windows(2)
            .any(|w| w[1] <= w[0] || w[1].is_nan() || w[0].is_nan())
        {
            return Err(ReduceError::Times {
                animation: a,
                channel: c,
            });
        }
        let s = sampling(info.interpolation);
        if let ChannelValues::Rotation(v) = &data.values {
            // The values (CUBICSPLINE: between their tangents), as the validator checks them.
            let (offset, per) = if s == Sampling::Cubic { (1, 3) } else { (0, 1) };
            let off = v
                .iter()
                .skip(offset)
                .step_by(per)
                .enumerate()
                .find(|(_, q)| (q.length() - 1.0).abs() > UNIT_OFF || q.length().is_nan());
            if let Some((key, q)) = off {
                return Err(ReduceError::Rotation {
                    animation: a,
                    channel: c,
                    key,
                    length: q.length(),
                });
            }
        }
        let node = info.node;
        if node >= n || data.times.is_empty() {
            continue;
        }
        if data.times.len() < 2 {
            // One key holds its value over the whole animation: nothing to re-key, but what
            // the node draws moves by it (the rest value is not what plays).
            match &data.values {
                ChannelValues::Translation(v) => {
                    animated[node].translation = hull(s, &data.times, v);
                }
                ChannelValues::Rotation(_) => animated[node].rotation = true,
                ChannelValues::Scale(v) => animated[node].scale = hull(s, &data.times, v),
                ChannelValues::Weights(_) => {}
            }
            continue;
        }
        let entry = per[node].get_or_insert(NodeChannels {
            translation: None,
            rotation: None,
            scale: None,
        });
        match data.values {
            ChannelValues::Translation(v) => {
                animated[node].translation = hull(s, &data.times, &v);
                entry.translation = Some((c, s, data.times, v));
            }
            ChannelValues::Rotation(v) => {
                animated[node].rotation = true;
                entry.rotation = Some((c, s, data.times, v));
            }
            ChannelValues::Scale(v) => {
                animated[node].scale = hull(s, &data.times, &v);
                entry.scale = Some((c, s, data.times, v));
            }
            ChannelValues::Weights(_) => {
                kept.push(format!("{}.weights (morph weights are kept)", label(node)));
            }
        }
    }
    Ok((per, animated))
}

fn label(graph: &SceneGraph, node: usize) -> String {
    graph.nodes[node]
        .name
        .clone()
        .unwrap_or_else(|| format!("nodes[{node}]"))
}

/// The nodes to re-key: those with a channel that is not STEP (STEP channels go into
/// `kept`).
fn nodes_to_rekey(
    per: &[Option<NodeChannels>],
    graph: &SceneGraph,
    kept: &mut Vec<String>,
) -> Vec<usize> {
    let mut rekey = Vec::new();
    for (node, ch) in per.iter().enumerate() {
        let Some(ch) = ch else { continue };
        let paths = [
            ("translation", ch.translation.as_ref().map(|t| t.1)),
            ("rotation", ch.rotation.as_ref().map(|r| r.1)),
            ("scale", ch.scale.as_ref().map(|r| r.1)),
        ];
        let mut moving = false;
        for (path, s) in paths {
            match s {
                Some(Sampling::Step) => kept.push(format!(
                    "{}.{path} (a STEP channel: kept as it is)",
                    label(graph, node)
                )),
                Some(_) => moving = true,
                None => {}
            }
        }
        if moving {
            rekey.push(node);
        }
    }
    rekey
}

/// Keys over all channels and bytes of sampler data of animation `a` as the input has it.
fn totals_before(view: &GltfView, doc: &Document, a: usize) -> (usize, usize) {
    let anim_json = &doc.array("animations")[a];
    let mut seen = std::collections::BTreeSet::new();
    let mut accessors = std::collections::BTreeSet::new();
    let (mut keys, mut bytes) = (0, 0);
    for (c, info) in view.animations[a].channels.iter().enumerate() {
        let sampler = idx(&anim_json["channels"][c]["sampler"]).unwrap_or(0);
        if seen.insert(sampler) {
            for acc in [info.input, info.output] {
                if accessors.insert(acc) {
                    bytes += bytes_of(view, acc);
                }
            }
        }
        keys += view.accessors.get(info.input).map_or(0, |x| x.count);
    }
    (keys, bytes)
}

/// f32's relative precision.
const REST_NORM: f64 = f32::EPSILON as f64;

/// Each node's rest values for animation `a` ([`node::Rest`]): `None` for a node given by a
/// matrix, and none at all where a channel of any animation targets a JSON pointer
/// (`KHR_animation_pointer`), which may move anything.
fn rests(view: &GltfView, doc: &Document, graph: &SceneGraph, a: usize) -> Vec<Option<node::Rest>> {
    let pointer = doc.array("animations").iter().any(|an| {
        an["channels"]
            .as_array()
            .is_some_and(|cs| cs.iter().any(|c| c["target"]["path"] == "pointer"))
    });
    if pointer {
        return vec![None; graph.nodes.len()];
    }
    let elsewhere: std::collections::BTreeSet<(usize, &str)> = view
        .animations
        .iter()
        .enumerate()
        .filter(|&(b, _)| b != a)
        .flat_map(|(_, an)| an.channels.iter().map(|c| (c.node, c.path.name())))
        .collect();
    let sole = |n: usize, p: &str| !elsewhere.contains(&(n, p));
    // A player uses the node's rotation as the file writes it, which is read normalized here:
    // a rotation channel goes only where that is unit to f32's precision.
    let norm = |n: usize| {
        doc.array("nodes")
            .get(n)
            .and_then(|j| j["rotation"].as_array())
            .map_or(0.0, |q| {
                let n2: f64 = q.iter().filter_map(Value::as_f64).map(|x| x * x).sum();
                (n2 - 1.0).abs()
            })
    };
    let unit = |n: usize| norm(n) <= 4.0 * REST_NORM;
    (0..graph.nodes.len())
        .map(|n| match graph.nodes[n].local {
            Local::Trs { t, r, s } => Some(node::Rest {
                translation: t,
                rotation: r,
                rotation_norm: norm(n),
                scale: s,
                sole: [
                    sole(n, "translation"),
                    sole(n, "rotation") && unit(n),
                    sole(n, "scale"),
                ],
            }),
            Local::Matrix(_) => None,
        })
        .collect()
}

/// The first and last time of a sampler's input (its accessor's `min` and `max`, which the
/// specification requires).
fn input_range(doc: &Document, sampler: &Value) -> Option<(f64, f64)> {
    let acc = idx(&sampler["input"]).and_then(|i| doc.array("accessors").get(i))?;
    Some((acc["min"][0].as_f64()?, acc["max"][0].as_f64()?))
}

/// Which of the channels that may go (`goes`, with their two-key stand-ins) must stay as
/// those, so that the animation keeps a channel and its first and last time (a player such
/// as three.js takes an animation's duration from its channels): `stay` is what the other
/// channels will play. Without every range known, all of them stay.
fn must_stay(doc: &Document, stay: &[Value], goes: &[(usize, Value)]) -> Vec<usize> {
    let ranges: Option<Vec<(f64, f64)>> = stay.iter().map(|s| input_range(doc, s)).collect();
    let going: Option<Vec<(f64, f64)>> = goes.iter().map(|g| input_range(doc, &g.1)).collect();
    let (Some(ranges), Some(going)) = (ranges, going) else {
        return goes.iter().map(|g| g.0).collect();
    };
    let all = ranges.iter().chain(&going);
    let lo = all.clone().map(|r| r.0).fold(f64::INFINITY, f64::min);
    let hi = all.map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
    let mut kept = Vec::new();
    let reaches = |r: &(f64, f64), end: bool| if end { r.1 >= hi } else { r.0 <= lo };
    let open = |end: bool| !ranges.iter().any(|r| reaches(r, end));
    if open(false) && open(true) {
        // One channel for both ends where one reaches them.
        kept.extend(
            (0..going.len()).find(|&k| reaches(&going[k], false) && reaches(&going[k], true)),
        );
    }
    for end in [false, true] {
        let covered = ranges.iter().any(|r| reaches(r, end))
            || kept.iter().any(|&k: &usize| reaches(&going[k], end));
        if !covered {
            if let Some(k) = (0..going.len()).find(|&k| reaches(&going[k], end)) {
                kept.push(k);
            }
        }
    }
    if ranges.is_empty() && kept.is_empty() && !goes.is_empty() {
        kept.push(0);
    }
    kept.into_iter().map(|k| goes[k].0).collect()
}

/// Points the re-keyed channels of animation `a` at their new samplers and removes those that
/// go, but for those [`must_stay`] names, which play their two keys; returns the old samplers'
/// indices and the nodes of the channels that stayed so.
fn point_channels(
    doc: &mut Document,
    a: usize,
    new_samplers: Vec<(usize, node::Sampler)>,
) -> (Vec<usize>, Vec<usize>) {
    let anim = &doc.array("animations")[a];
    let samplers = anim["samplers"].as_array().cloned().unwrap_or_default();
    let channels = anim["channels"].as_array().cloned().unwrap_or_default();
    let mut to: Vec<Option<Value>> = vec![None; channels.len()];
    let mut goes: Vec<(usize, Value)> = Vec::new();
    for (c, s) in new_samplers {
        match s {
            node::Sampler::To(v) => to[c] = Some(v),
            node::Sampler::Goes(v) => goes.push((c, v)),
        }
    }
    let stay: Vec<Value> = (0..channels.len())
        .filter(|&c| !goes.iter().any(|g| g.0 == c))
        .filter_map(|c| {
            to[c]
                .clone()
                .or_else(|| idx(&channels[c]["sampler"]).and_then(|s| samplers.get(s).cloned()))
        })
        .collect();
    let mut stood_in = Vec::new();
    for c in must_stay(doc, &stay, &goes) {
        let k = goes
            .iter()
            .position(|g| g.0 == c)
            .expect("a channel that may go");
        to[c] = Some(goes.remove(k).1);
        stood_in.extend(idx(&channels[c]["target"]["node"]));
    }
    let mut dropped = Vec::new();
    let anims = doc.array_mut("animations");
    let anim = anims[a].as_object_mut().expect("an animation object");
    let mut next = samplers.len();
    for (c, sampler) in to.into_iter().enumerate() {
        let Some(sampler) = sampler else { continue };
        dropped.extend(idx(&anim["channels"][c]["sampler"]));
        anim["channels"][c]["sampler"] = json!(next);
        next += 1;
        anim.get_mut("samplers")
            .and_then(Value::as_array_mut)
            .expect("samplers")
            .push(sampler);
    }
    let mut going: Vec<usize> = goes.iter().map(|g| g.0).collect();
    for &c in &going {
        dropped.extend(idx(&anim["channels"][c]["sampler"]));
    }
    going.sort_unstable();
    if let Some(cs) = anim.get_mut("channels").and_then(Value::as_array_mut) {
        for &c in going.iter().rev() {
            cs.remove(c);
        }
    }
    (dropped, stood_in)
}

/// Re-keys one animation in `doc`; returns its report, the samplers it no longer uses, and
/// whether any node's keys were taken whatever the bytes.
fn reduce_animation(
    doc: &mut Document,
    view: &GltfView,
    graph: &SceneGraph,
    a: usize,
    tolerance: f64,
    opts: &ReduceOptions,
) -> Result<(AnimationReport, Vec<usize>, bool), ReduceError> {
    let bin = doc.bin.clone();
    let mut kept = Vec::new();
    let (per, animated) = node_channels(view, &bin, a, &mut kept, graph)?;
    let rekey = nodes_to_rekey(&per, graph, &mut kept);
    // Errors add up along chains of re-keyed nodes.
    let above = |node: usize| {
        rekey
            .iter()
            .filter(|&&o| o != node && graph.is_ancestor_or_self(o, node))
            .count()
    };
    let depth = rekey.iter().map(|&n| above(n) + 1).max().unwrap_or(1);
    let (keys_before, bytes_before) = totals_before(view, doc, a);
    let rests = rests(view, doc, graph, a);
    let job = node::NodeJob {
        rests: &rests,
        view,
        graph,
        animated: &animated,
        tolerance,
        depth,
        opts,
        animation: a,
        label: String::new(),
    };
    // Nodes are re-keyed on all cores, then written in order.
    let done: Vec<Done> = rekey
        .par_iter()
        .map(|&node| {
            let ch = per[node].as_ref().expect("re-keyed nodes have channels");
            let mut why = Vec::new();
            (node::rekey_node(&job, node, ch, &mut why), why)
        })
        .collect();
    let done = use_slack(&job, &rekey, &per, done);
    let forced = done.iter().any(|d| d.0.as_ref().is_some_and(|r| r.3));
    let mut nodes = Vec::new();
    let mut new_samplers = Vec::new();
    for (rekeyed, why) in done {
        kept.extend(why);
        if let Some((report, data, _, _)) = rekeyed {
            nodes.push(report);
            for d in data {
                new_samplers.extend(d.write(doc, opts.interpolation));
            }
        }
    }
    let (dropped, stood_in) = point_channels(doc, a, new_samplers);
    for n in stood_in {
        // Its two keys, counted as the node's.
        if let Some(r) = nodes.iter_mut().find(|r| r.node == n) {
            r.keys_after += 2;
        }
    }
    let (keys_after, bytes_after) = sampler_totals(doc, a, &dropped);
    Ok((
        AnimationReport {
            index: a,
            name: view.animations[a].name.clone(),
            keys_before,
            keys_after,
            bytes_before,
            bytes_after,
            max_error: nodes.iter().map(|n| n.max_error).fold(0.0, f64::max),
            certified_error: geometry::chain_total(
                graph,
                &nodes
                    .iter()
                    .map(|n| (n.node, n.certified_error))
                    .collect::<Vec<_>>(),
            ),
            nodes,
            kept,
        },
        dropped,
        forced,
    ))
}

/// Where chains of re-keyed nodes share the tolerance (each node `1 / depth` of it), what a
/// node's chains leave unused goes to it: every node whose chains' other nodes leave it more
/// than its share (kept keys add nothing, rounded ones little) is re-keyed again within all
/// that is left, and the new keys are taken in the order of the bytes they save, each where
/// it still fits what the nodes taken before it leave (else re-keyed again within that).
/// Every chain's errors still add up to the tolerance at most.
fn use_slack(
    job: &node::NodeJob,
    rekey: &[usize],
    per: &[Option<NodeChannels>],
    mut done: Vec<Done>,
) -> Vec<Done> {
    if job.depth < 2 {
        return done;
    }
    let graph = job.graph;
    let error = |d: &Done| d.0.as_ref().map_or(0.0, |r| r.0.certified_error);
    let saved = |d: &Done| d.0.as_ref().map_or(0, |r| r.2);
    let share = job.tolerance / job.depth as f64;
    // What the chains through node `i` leave it, the nodes' errors as `errors`: a little
    // below, so that sums rounded stay within.
    let left = |i: usize, errors: &[f64]| {
        let pairs: Vec<(usize, f64)> = rekey.iter().copied().zip(errors.iter().copied()).collect();
        (job.tolerance - geometry::chain_others(graph, &pairs, rekey[i])) * (1.0 - 1e-9)
    };
    let again = |i: usize, tolerance: f64| -> Done {
        let wider = node::NodeJob {
            tolerance,
            depth: 1,
            label: String::new(),
            ..*job
        };
        let node = rekey[i];
        let ch = per[node].as_ref().expect("re-keyed nodes have channels");
        let mut why = Vec::new();
        (node::rekey_node(&wider, node, ch, &mut why), why)
    };
    let mut errors: Vec<f64> = done.iter().map(error).collect();
    let wider: Vec<usize> = (0..rekey.len())
        .filter(|&i| left(i, &errors) > 1.05 * share)
        .collect();
    // A node re-keyed again keeps what it has unless that saves more.
    let tries: Vec<(usize, Done)> = wider
        .par_iter()
        .map(|&i| (i, again(i, left(i, &errors))))
        .collect();
    let mut tries: Vec<(usize, Done)> = tries
        .into_iter()
        .filter(|(i, d)| saved(d) > saved(&done[*i]))
        .collect();
    tries.sort_by_key(|(i, d)| std::cmp::Reverse(saved(d) - saved(&done[*i])));
    for (i, d) in tries {
        let room = left(i, &errors);
        let d = if error(&d) <= room {
            d
        } else if room > 1.05 * share {
            again(i, room)
        } else {
            continue;
        };
        if saved(&d) > saved(&done[i]) && error(&d) <= room {
            errors[i] = error(&d);
            done[i] = d;
        }
    }
    done
}

/// A node re-keyed (or not), and what was said of what it kept.
type Done = (Option<node::Rekeyed>, Vec<String>);

/// Keys over all channels and bytes of sampler data of animation `a` in `doc`, the samplers
/// `dropped` not counted.
fn sampler_totals(doc: &Document, a: usize, dropped: &[usize]) -> (usize, usize) {
    let anim = &doc.array("animations")[a];
    let accessors = doc.array("accessors");
    let size = |i: &Value| -> (usize, usize) {
        let Some(acc) = idx(i).and_then(|i| accessors.get(i)) else {
            return (0, 0);
        };
        let count = idx(&acc["count"]).unwrap_or(0);
        let width = match acc["type"].as_str() {
            Some("SCALAR") => 1,
            Some("VEC2") => 2,
            Some("VEC3") => 3,
            Some("VEC4") | Some("MAT2") => 4,
            Some("MAT3") => 9,
            _ => 16,
        };
        let comp = match acc["componentType"].as_u64() {
            Some(5120 | 5121) => 1,
            Some(5122 | 5123) => 2,
            _ => 4,
        };
        (count, count * width * comp)
    };
    let samplers = anim["samplers"].as_array().cloned().unwrap_or_default();
    let mut keys = 0;
    for ch in anim["channels"].as_array().cloned().unwrap_or_default() {
        if let Some(s) = idx(&ch["sampler"]).and_then(|s| samplers.get(s)) {
            keys += size(&s["input"]).0;
        }
    }
    let mut bytes = 0;
    let mut seen = std::collections::BTreeSet::new();
    for (i, s) in samplers.iter().enumerate() {
        if dropped.contains(&i) {
            continue;
        }
        for k in ["input", "output"] {
            if seen.insert(idx(&s[k])) {
                bytes += size(&s[k]).1;
            }
        }
    }
    (keys, bytes)
}

/// Removes the samplers no channel uses any more and renumbers the channels' references.
fn drop_samplers(doc: &mut Document, dropped: &[(usize, Vec<usize>)]) {
    for (a, list) in dropped {
        let anims = doc.array_mut("animations");
        let Some(anim) = anims.get_mut(*a).and_then(Value::as_object_mut) else {
            continue;
        };
        let used: std::collections::BTreeSet<usize> = anim
            .get("channels")
            .and_then(Value::as_array)
            .map(|cs| cs.iter().filter_map(|c| idx(&c["sampler"])).collect())
            .unwrap_or_default();
        let samplers = anim
            .get("samplers")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let mut map = vec![usize::MAX; samplers.len()];
        let mut kept = Vec::new();
        for (i, s) in samplers.into_iter().enumerate() {
            if list.contains(&i) && !used.contains(&i) {
                continue;
            }
            map[i] = kept.len();
            kept.push(s);
        }
        anim.insert("samplers".into(), Value::Array(kept));
        if let Some(cs) = anim.get_mut("channels").and_then(Value::as_array_mut) {
            for c in cs {
                if let Some(s) = idx(&c["sampler"]) {
                    c["sampler"] = json!(map[s]);
                }
            }
        }
    }
}
