//! The certified bound of a file's keys against the exact motions: each driven node's
//! channels as a [`crate::bound::PlayedPath`] (by the glTF rules), bounded against the motion
//! by [`crate::bound::certify`] at the target's corners, then scaled by the parent's stretch
//! and added up along chains of nested targets.

use glam::{DQuat, DVec3};

use super::Channel;
use crate::bake::placement::{chain_sum, Driven, Placement, Target};
use crate::bake::Player;
use crate::bound::channels::{channel_path, LinearRotation, Sampling, Track};
use crate::bound::{certify, ExactPath, PlayedPath};
use crate::io::{ChannelValues, SamplerInterpolation};
use crate::scene::{Local, SceneGraph};

/// The certified error in scene units and near where it is largest; `+inf` where a target's
/// channels cannot be bounded (a scale channel that changes the kept scale).
pub(super) fn certified_error(
    input: &SceneGraph,
    output: &SceneGraph,
    targets: &[Target],
    placements: &[Placement],
    played: &[Channel],
    player: Player,
    floor: f64,
) -> (f64, f64) {
    let mut worst_time = 0.0;
    let mut worst = 0.0f64;
    let values: Vec<f64> = targets
        .iter()
        .map(|t| {
            let node = match t.driven {
                Driven::Node(n) => n,
                Driven::NewRoot => input.nodes.len(),
            };
            let motion = placements[t.motion].motion;
            let Some(path) = played_path(output, node, t.scale, played, player, motion.domain())
            else {
                return f64::INFINITY;
            };
            let (a, b) = motion.domain();
            let c = certify(&ExactPath::new(motion), &path, a, b, &t.corners, floor);
            let v = c.bound * t.stretch;
            if v > worst {
                worst = v;
                worst_time = c.bound_time;
            }
            v
        })
        .collect();
    (chain_sum(input, targets, &values), worst_time)
}

/// A node's translation and rotation channels as tracks.
pub(super) fn tracks(
    set: &[Channel],
    node: usize,
) -> (Option<Track<'_, DVec3>>, Option<Track<'_, glam::DQuat>>) {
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
pub(crate) fn rest(graph: &SceneGraph, node: usize) -> (DVec3, DQuat) {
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
pub(crate) fn rest_scale(graph: &SceneGraph, node: usize) -> DVec3 {
    match graph.nodes.get(node).map(|n| n.local) {
        Some(Local::Trs { s, .. }) => s,
        Some(Local::Matrix(m)) => m.to_scale_rotation_translation().0,
        None => DVec3::ONE,
    }
}

pub(crate) fn sampling(i: SamplerInterpolation) -> Sampling {
    match i {
        SamplerInterpolation::Step => Sampling::Step,
        SamplerInterpolation::Linear => Sampling::Linear,
        SamplerInterpolation::CubicSpline => Sampling::Cubic,
    }
}

pub(crate) fn linear_rotation(player: Player) -> LinearRotation {
    match player {
        Player::Gltf => LinearRotation::Slerp,
        Player::Blender => LinearRotation::Nlerp,
    }
}

/// The node's played translation and rotation over `domain`; `None` when a channel would
/// change what the bound assumes (a scale other than the kept one).
fn played_path(
    output: &SceneGraph,
    node: usize,
    scale: DVec3,
    played: &[Channel],
    player: Player,
    domain: (f64, f64),
) -> Option<PlayedPath> {
    for c in played.iter().filter(|c| c.node == node) {
        if let ChannelValues::Scale(v) = &c.values {
            let same =
                |x: DVec3| (x - scale).abs().max_element() <= 1e-6 * scale.abs().max_element();
            if !v.iter().all(|&x| same(x)) {
                return None;
            }
        }
    }
    let (tr, rot) = tracks(played, node);
    Some(channel_path(
        tr.as_ref(),
        rot.as_ref(),
        rest(output, node),
        linear_rotation(player),
        domain,
    ))
}
