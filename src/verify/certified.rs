//! The certified bound of a file's keys against the exact motions: each driven node's
//! channels as a [`PlayedPath`] (on the union of their key times, by the glTF rules), bounded
//! against the motion by [`crate::bound::certify`] at the target's corners, then scaled by the
//! parent's stretch and added up along chains of nested targets.

use glam::{DQuat, DVec3, DVec4};

use super::Channel;
use crate::bake::placement::{chain_sum, Driven, Placement, Target};
use crate::bake::Player;
use crate::bound::{certify, ExactPath, PlayedPath, RotationSegment, TranslationSegment};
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
            let c = certify(&ExactPath::new(motion), &path, a, b, &t.corners, 0.0);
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

/// The node's rest translation and rotation in the output.
fn rest(output: &SceneGraph, node: usize) -> (DVec3, DQuat) {
    match output.nodes.get(node).map(|n| n.local) {
        Some(Local::Trs { t, r, .. }) => (t, r),
        Some(Local::Matrix(m)) => {
            let (_, r, t) = m.to_scale_rotation_translation();
            (t, r)
        }
        None => (DVec3::ZERO, DQuat::IDENTITY),
    }
}

/// The key interval of `times` that holds `[a, b]`: `(k, k + 1)`, or `None` outside.
fn interval(times: &[f64], a: f64, b: f64) -> Option<usize> {
    if times.len() < 2 || a < times[0] || b > times[times.len() - 1] {
        return None;
    }
    let k = times.partition_point(|&x| x <= a).saturating_sub(1);
    (k + 1 < times.len() && b <= times[k + 1]).then_some(k)
}

fn translation_segment(c: Option<&Channel>, rest: DVec3, a: f64, b: f64) -> TranslationSegment {
    let Some(c) = c else {
        return TranslationSegment::Constant(rest);
    };
    let ChannelValues::Translation(v) = &c.values else {
        return TranslationSegment::Constant(rest);
    };
    let cubic = c.interpolation == SamplerInterpolation::CubicSpline;
    let value = |k: usize| if cubic { v[3 * k + 1] } else { v[k] };
    let Some(k) = interval(&c.times, a, b) else {
        // Before the first key or after the last: held.
        let k = if a < c.times[0] { 0 } else { c.times.len() - 1 };
        return TranslationSegment::Constant(value(k));
    };
    let (t0, t1) = (c.times[k], c.times[k + 1]);
    match c.interpolation {
        SamplerInterpolation::Step => TranslationSegment::Constant(v[k]),
        SamplerInterpolation::Linear => TranslationSegment::Linear {
            t0,
            t1,
            p0: v[k],
            p1: v[k + 1],
        },
        SamplerInterpolation::CubicSpline => {
            let td = t1 - t0;
            TranslationSegment::Cubic {
                t0,
                t1,
                controls: [
                    v[3 * k + 1],
                    v[3 * k + 1] + v[3 * k + 2] * (td / 3.0),
                    v[3 * k + 4] - v[3 * k + 3] * (td / 3.0),
                    v[3 * k + 4],
                ],
            }
        }
    }
}

fn rotation_segment(
    c: Option<&Channel>,
    rest: DQuat,
    a: f64,
    b: f64,
    player: Player,
) -> RotationSegment {
    let Some(c) = c else {
        return RotationSegment::Constant(rest);
    };
    let ChannelValues::Rotation(v) = &c.values else {
        return RotationSegment::Constant(rest);
    };
    let cubic = c.interpolation == SamplerInterpolation::CubicSpline;
    let value = |k: usize| if cubic { v[3 * k + 1] } else { v[k] };
    let Some(k) = interval(&c.times, a, b) else {
        let k = if a < c.times[0] { 0 } else { c.times.len() - 1 };
        return RotationSegment::Constant(value(k));
    };
    let (t0, t1) = (c.times[k], c.times[k + 1]);
    match c.interpolation {
        SamplerInterpolation::Step => RotationSegment::Constant(v[k]),
        SamplerInterpolation::Linear => match player {
            Player::Gltf => RotationSegment::Slerp {
                t0,
                t1,
                q0: v[k],
                q1: v[k + 1],
            },
            Player::Blender => RotationSegment::Nlerp {
                t0,
                t1,
                q0: v[k],
                q1: v[k + 1],
            },
        },
        SamplerInterpolation::CubicSpline => {
            let td = t1 - t0;
            let q = |i: usize| DVec4::from(v[i]);
            RotationSegment::Cubic {
                t0,
                t1,
                controls: [
                    q(3 * k + 1),
                    q(3 * k + 1) + q(3 * k + 2) * (td / 3.0),
                    q(3 * k + 4) - q(3 * k + 3) * (td / 3.0),
                    q(3 * k + 4),
                ],
            }
        }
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
    let on: Vec<&Channel> = played.iter().filter(|c| c.node == node).collect();
    let find = |want: fn(&ChannelValues) -> bool| on.iter().copied().find(|c| want(&c.values));
    let tr = find(|v| matches!(v, ChannelValues::Translation(_)));
    let rot = find(|v| matches!(v, ChannelValues::Rotation(_)));
    if let Some(s) = find(|v| matches!(v, ChannelValues::Scale(_))) {
        let ChannelValues::Scale(v) = &s.values else {
            return None;
        };
        let same = |x: DVec3| (x - scale).abs().max_element() <= 1e-6 * scale.abs().max_element();
        if !v.iter().all(|&x| same(x)) {
            return None;
        }
    }
    let (rest_t, rest_r) = rest(output, node);
    let (a, b) = domain;
    let mut times: Vec<f64> = vec![a, b];
    for c in [tr, rot].into_iter().flatten() {
        times.extend(c.times.iter().copied().filter(|&t| t > a && t < b));
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    let pieces = times
        .windows(2)
        .map(|w| {
            (
                w[0],
                translation_segment(tr, rest_t, w[0], w[1]),
                rotation_segment(rot, rest_r, w[0], w[1], player),
            )
        })
        .collect();
    Some(PlayedPath { pieces, end: b })
}
