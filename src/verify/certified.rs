//! The certified bound of a file's keys against the exact motions: each driven node's
//! channels as a [`crate::bound::PlayedPath`] (by the glTF rules), bounded against the motion
//! by [`crate::bound::certify`] at the target's corners, then scaled by the parent's stretch
//! and added up along chains of nested targets.

use glam::DVec3;

use crate::bake::placement::{chain_sum, Driven, Placement, Target};
use crate::bake::Player;
use crate::bound::channels::channel_path;
use crate::bound::{certify_deciding, Certified, ExactPath, PlayedPath, RigidPath, TIGHT};
use crate::io::ChannelValues;
use crate::measure::channels::{linear_rotation, rest, tracks, Channel};
use crate::scene::SceneGraph;

/// The certified error in scene units and near where it is largest; `+inf` where a target's
/// channels cannot be bounded (a scale channel that changes the kept scale). Each target is
/// bounded key segment by key segment ([`by_segment`]), as `bake` certifies its keys.
pub(super) fn certified_error(
    input: &SceneGraph,
    output: &SceneGraph,
    targets: &[Target],
    placements: &[Placement],
    played: &[Channel],
    player: Player,
    (floor, tolerance): (f64, f64),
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
            let c = by_segment(
                &ExactPath::new(motion),
                &path,
                (a, b),
                &t.corners,
                (floor, tolerance / t.stretch),
            );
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

/// The certified bound between `exact` and `played` over `[a, b]`, each piece of the played
/// path (a key segment) on its own and refined until it decides against `decide` where
/// halving can: the same bound, segment by segment, that `bake`'s final check puts on its
/// keys. Over the whole interval at once, each segment would be refined only to within 10% of
/// the largest deviation sampled anywhere, which does not decide for LINEAR keys placed off
/// the curve (they deviate near the tolerance along whole segments) where a segment's
/// 16-bit keys' departure from unit norm adds to it.
fn by_segment(
    exact: &dyn RigidPath,
    played: &PlayedPath,
    (a, b): (f64, f64),
    corners: &[DVec3],
    (floor, decide): (f64, f64),
) -> Certified {
    let mut ends = vec![a];
    ends.extend(played.breaks(a, b));
    ends.push(b);
    ends.windows(2)
        .map(|w| certify_deciding(exact, played, (w[0], w[1]), corners, (floor, TIGHT), decide))
        .reduce(Certified::max)
        .expect("at least one segment")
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
