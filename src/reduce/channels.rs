//! An animation's channels as re-keying reads them: per node its translation, rotation and
//! scale (two keys or more; the data checked to have one playback), the ranges every node's
//! values take, which nodes to re-key, and each node's rest values where a channel may go.

use glam::{DQuat, DVec3};
use serde_json::Value;

use super::kept::{Kept, KeptReason, Path};
use super::node::Rest;
use super::ReduceError;
use crate::bound::channels::{channel_path, LinearRotation, Sampling, Track};
use crate::bound::PlayedPath;
use crate::io::{ChannelValues, Document, GltfView};
use crate::measure::channels::UNIT_OFF;
use crate::measure::geometry::{hull, Animated};
use crate::scene::{Local, SceneGraph};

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
            crate::measure::channels::rest(graph, node),
            LinearRotation::Slerp,
            self.domain(),
        )
    }
}

pub(super) fn sampling(i: crate::io::SamplerInterpolation) -> Sampling {
    crate::measure::channels::sampling(i)
}

/// A JSON index.
pub(super) fn idx(v: &Value) -> Option<usize> {
    v.as_u64().and_then(|x| usize::try_from(x).ok())
}

pub(super) fn bytes_of(view: &GltfView, accessor: usize) -> usize {
    view.accessors
        .get(accessor)
        .map_or(0, |a| a.count * a.element.width() * a.component.size())
}

/// Reads an animation's channels per node (those with at least two keys), with the ranges of
/// every node's animated values; what is kept as it is goes into `kept`.
pub(crate) fn node_channels(
    view: &GltfView,
    bin: &[u8],
    a: usize,
    kept: &mut Vec<Kept>,
    graph: &SceneGraph,
) -> Result<(Vec<Option<NodeChannels>>, Vec<Animated>), ReduceError> {
    let n = graph.nodes.len();
    let mut per: Vec<Option<NodeChannels>> = (0..n).map(|_| None).collect();
    let mut animated = vec![Animated::default(); n];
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
                kept.push(Kept::new(
                    &graph.label(node),
                    &[Path::Weights],
                    KeptReason::MorphWeights,
                ));
            }
        }
    }
    Ok((per, animated))
}

/// The nodes to re-key: those with a channel that is not STEP (STEP channels go into
/// `kept`).
pub(super) fn nodes_to_rekey(
    per: &[Option<NodeChannels>],
    graph: &SceneGraph,
    kept: &mut Vec<Kept>,
) -> Vec<usize> {
    let mut rekey = Vec::new();
    for (node, ch) in per.iter().enumerate() {
        let Some(ch) = ch else { continue };
        let paths = [
            (Path::Translation, ch.translation.as_ref().map(|t| t.1)),
            (Path::Rotation, ch.rotation.as_ref().map(|r| r.1)),
            (Path::Scale, ch.scale.as_ref().map(|r| r.1)),
        ];
        let mut moving = false;
        for (path, s) in paths {
            match s {
                Some(Sampling::Step) => {
                    kept.push(Kept::new(&graph.label(node), &[path], KeptReason::Step));
                }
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

/// f32's relative precision.
const REST_NORM: f64 = f32::EPSILON as f64;

/// Each node's rest values for animation `a` ([`Rest`]): `None` for a node given by a matrix.
/// (`KHR_animation_pointer` channels that would move a node or a mesh's weights are refused
/// when the file is read: the others leave the rest values as they are.)
pub(super) fn rests(
    view: &GltfView,
    doc: &Document,
    graph: &SceneGraph,
    a: usize,
) -> Vec<Option<Rest>> {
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
            Local::Trs { t, r, s } => Some(Rest {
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

/// Per accessor, whether no other accessor reads its buffer view.
pub(super) fn own_views(doc: &Document) -> Vec<bool> {
    let accessors = doc.array("accessors");
    let view = |a: &Value| idx(&a["bufferView"]);
    let mut readers = std::collections::HashMap::new();
    for a in accessors {
        if let Some(v) = view(a) {
            *readers.entry(v).or_insert(0usize) += 1;
        }
    }
    accessors
        .iter()
        .map(|a| view(a).is_some_and(|v| readers.get(&v) == Some(&1)))
        .collect()
}
