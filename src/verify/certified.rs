//! The certified bound of a file's keys against the exact motions: each driven node's
//! channels as a [`crate::bound::PlayedPath`] (by the glTF rules), bounded against the motion
//! by [`crate::bound::certify`] at the target's corners, then scaled by the parent's stretch
//! and added up along chains of nested targets.

use glam::DVec3;

use crate::bake::placement::{chain_sum, Driven, Placement, Target};
use crate::bake::Player;
use crate::bound::channels::channel_path;
use crate::bound::{certify, ExactPath, PlayedPath};
use crate::io::ChannelValues;
use crate::measure::channels::{linear_rotation, rest, tracks, Channel};
use crate::scene::SceneGraph;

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
