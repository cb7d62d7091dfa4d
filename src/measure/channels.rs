//! A file's animation channels as both `reduce` and `verify` measure them: each channel's
//! node, interpolation, key times and values, and the tracks, rest values and ranges of a
//! node's channels that the certified bound plays.

use glam::{DQuat, DVec3};

use super::geometry::{hull, Animated};
use crate::bake::Player;
use crate::bound::channels::{LinearRotation, Sampling, Track};
use crate::io::{
    AccessorInfo, ChannelData, ChannelError, ChannelInfo, ChannelValues, GltfView,
    SamplerInterpolation,
};
use crate::scene::{Aabb, Local, SceneGraph};

/// One channel of an animation, as played.
#[derive(Clone, Debug)]
pub struct Channel {
    /// The node it targets.
    pub node: usize,
    /// Its sampler's interpolation.
    pub interpolation: SamplerInterpolation,
    /// Key times, increasing.
    pub times: Vec<f64>,
    /// Values (three per key for CUBICSPLINE).
    pub values: ChannelValues,
}

/// A node's translation and rotation channels as tracks.
pub fn tracks(
    set: &[Channel],
    node: usize,
) -> (Option<Track<'_, DVec3>>, Option<Track<'_, DQuat>>) {
    let mut t = None;
    let mut r = None;
    for c in set.iter().filter(|c| c.node == node) {
        match &c.values {
            ChannelValues::Translation(v) => {
                t = Some(Track {
                    sampling: sampling(c.interpolation),
                    times: &c.times,
                    values: v,
                });
            }
            ChannelValues::Rotation(v) => {
                r = Some(Track {
                    sampling: sampling(c.interpolation),
                    times: &c.times,
                    values: v,
                });
            }
            _ => {}
        }
    }
    (t, r)
}

/// The node's rest translation and rotation in a graph.
pub fn rest(graph: &SceneGraph, node: usize) -> (DVec3, DQuat) {
    match graph.nodes.get(node).map(|n| n.local) {
        Some(Local::Trs { t, r, .. }) => (t, r),
        Some(Local::Matrix(m)) => {
            let (_, r, t) = m.to_scale_rotation_translation();
            (t, r)
        }
        None => (DVec3::ZERO, DQuat::IDENTITY),
    }
}

/// A node's scale at rest.
pub fn rest_scale(graph: &SceneGraph, node: usize) -> DVec3 {
    match graph.nodes.get(node).map(|n| n.local) {
        Some(Local::Trs { s, .. }) => s,
        Some(Local::Matrix(m)) => m.to_scale_rotation_translation().0,
        None => DVec3::ONE,
    }
}

/// A sampler's interpolation as the bound plays it.
pub fn sampling(i: SamplerInterpolation) -> Sampling {
    match i {
        SamplerInterpolation::Step => Sampling::Step,
        SamplerInterpolation::Linear => Sampling::Linear,
        SamplerInterpolation::CubicSpline => Sampling::Cubic,
    }
}

/// How `player` plays LINEAR rotations.
pub fn linear_rotation(player: Player) -> LinearRotation {
    match player {
        Player::Gltf => LinearRotation::Slerp,
        Player::Blender => LinearRotation::Nlerp,
    }
}

/// The range of every node's animated values over the channel sets `sets`: the hull of every
/// value a channel plays (CUBICSPLINE: the Bézier controls too).
pub fn ranges(graph: &SceneGraph, sets: &[&[Channel]]) -> Vec<Animated> {
    let mut a = vec![Animated::default(); graph.nodes.len()];
    let grow = |r: &mut Option<Aabb>, c: &Channel, v: &[DVec3]| {
        if let Some(b) = hull(sampling(c.interpolation), &c.times, v) {
            *r = Some(r.map_or(b, |x| x.union(&b)));
        }
    };
    for set in sets {
        for c in *set {
            let Some(n) = a.get_mut(c.node) else { continue };
            match &c.values {
                ChannelValues::Translation(v) => grow(&mut n.translation, c, v),
                ChannelValues::Rotation(_) => n.rotation = true,
                ChannelValues::Scale(v) => grow(&mut n.scale, c, v),
                ChannelValues::Weights(_) => {}
            }
        }
    }
    a
}

/// A node's scale channel as a track.
pub fn scale_track(set: &[Channel], node: usize) -> Option<Track<'_, DVec3>> {
    set.iter()
        .filter(|c| c.node == node)
        .find_map(|c| match &c.values {
            ChannelValues::Scale(v) => Some(Track {
                sampling: sampling(c.interpolation),
                times: &c.times,
                values: v,
            }),
            _ => None,
        })
}

/// A rule of the glTF specification (and the validator) that an animation's data breaks.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// A sampler without keys.
    NoKeys,
    /// Key times that do not increase strictly.
    NotIncreasing,
    /// A first key time below 0.
    Negative,
    /// A sampler input without the exact f32 `min` and `max` of its times.
    MinMax(usize),
    /// A sampler input read with a `byteStride`.
    Stride(usize),
    /// A sampler whose output count does not fit its keys.
    Outputs {
        /// Outputs.
        count: usize,
        /// Keys.
        keys: usize,
    },
    /// A rotation key off unit length.
    NotUnit {
        /// The key.
        key: usize,
        /// Its length.
        length: f64,
    },
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::NoKeys => write!(f, "a sampler has no keys"),
            Problem::NotIncreasing => write!(f, "a sampler input does not increase strictly"),
            Problem::Negative => write!(f, "a sampler input is negative"),
            Problem::MinMax(a) => write!(f, "accessors[{a}] (a sampler input) lacks exact min/max"),
            Problem::Stride(a) => write!(f, "accessors[{a}] has a byteStride"),
            Problem::Outputs { count, keys } => {
                write!(f, "a sampler has {count} outputs for {keys} keys")
            }
            Problem::NotUnit { key, length } => {
                write!(f, "rotation key {key} is not unit length ({length})")
            }
        }
    }
}

impl Problem {
    /// Whether the problem leaves its channel without playback.
    pub fn unplayable(&self) -> bool {
        matches!(self, Problem::NoKeys | Problem::NotIncreasing)
    }
}

/// The channels of animation `animation` of a file that can be played (not morph weights, the
/// right count of outputs), with the problems its data has.
pub fn read(
    view: &GltfView,
    bin: &[u8],
    animation: usize,
    problems: &mut Vec<Problem>,
) -> Result<Vec<Channel>, ChannelError> {
    let mut out = Vec::new();
    for (index, info) in view.animations[animation].channels.iter().enumerate() {
        let data = view.channel_data(bin, animation, index)?;
        check_input(&view.accessors[info.input], &data.times, problems);
        if let Some(ch) = checked_channel(info, data, problems) {
            out.push(ch);
        }
    }
    Ok(out)
}

/// The channel to play, after the validator's rules on its outputs; `None` for a channel
/// that cannot be played (morph weights, a wrong count).
fn checked_channel(
    info: &ChannelInfo,
    data: ChannelData,
    problems: &mut Vec<Problem>,
) -> Option<Channel> {
    if matches!(data.values, ChannelValues::Weights(_)) {
        return None;
    }
    let per_key = if info.interpolation == SamplerInterpolation::CubicSpline {
        3
    } else {
        1
    };
    let count = data.values.len();
    if count != data.times.len() * per_key || data.times.is_empty() {
        problems.push(Problem::Outputs {
            count,
            keys: data.times.len(),
        });
        return None;
    }
    if let ChannelValues::Rotation(v) = &data.values {
        let offset = usize::from(per_key == 3);
        let off = v
            .iter()
            .skip(offset)
            .step_by(per_key)
            .position(|q| (q.length() - 1.0).abs() > UNIT_OFF);
        if let Some(key) = off {
            problems.push(Problem::NotUnit {
                key,
                length: v[offset + key * per_key].length(),
            });
        }
    }
    Some(Channel {
        node: info.node,
        interpolation: info.interpolation,
        times: data.times,
        values: data.values,
    })
}

/// How far from 1 a rotation key's length may be (the glTF validator's threshold).
pub const UNIT_OFF: f64 = 0.00769;

/// Validator rules on a sampler's input: strictly increasing, `>= 0`, exact f32 `min`/`max`.
fn check_input(input: &AccessorInfo, times: &[f64], problems: &mut Vec<Problem>) {
    if times.is_empty() {
        problems.push(Problem::NoKeys);
    }
    if times.first().is_some_and(|&t| t < 0.0) {
        problems.push(Problem::Negative);
    }
    if times
        .windows(2)
        .any(|w| w[1] <= w[0] || w[1].is_nan() || w[0].is_nan())
    {
        problems.push(Problem::NotIncreasing);
    }
    let min = input.min.as_ref().and_then(|v| v.first().copied());
    let max = input.max.as_ref().and_then(|v| v.first().copied());
    match (min, max, times.first(), times.last()) {
        // The declared bounds are the f32 values, whatever digits wrote them.
        #[allow(clippy::cast_possible_truncation)]
        (Some(a), Some(b), Some(&f), Some(&l)) if a as f32 == f as f32 && b as f32 == l as f32 => {}
        _ => problems.push(Problem::MinMax(input.index)),
    }
    if input.byte_stride.is_some() {
        problems.push(Problem::Stride(input.index));
    }
}

/// An animation's name, or `animations[i]` where it has none.
pub fn animation_name(view: &GltfView, i: usize) -> String {
    view.animations[i]
        .name
        .clone()
        .unwrap_or_else(|| format!("animations[{i}]"))
}
