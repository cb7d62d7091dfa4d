//! The certified bound of two plays of an animation along chains of nodes: for every node
//! that draws (a mesh, or a joint's skinned vertices, [`crate::scene::Node::mesh_box`]), the
//! deviation of its world transform at the corners of its box, the chain from its root played
//! as one motion ([`crate::bound::chain::ChainPath`]). Where several nodes of a chain deviate,
//! their errors add up as the vectors they are, not as their lengths: the per-node bounds of
//! [`super::compare`], added along chains, take every error at its largest and all of them
//! pointing one way, and measure each node at a box around everything below it.
//!
//! A skinned vertex is a weighted mean of its joints' world transforms applied to it (the
//! weights add up to 1), so its deviation is at most its joints' largest: the joints' boxes
//! hold it. A node that draws nothing at or below it (a camera, a light, an empty) is measured
//! at the corners of a unit box around its origin, as [`super::geometry::measured_corners`]
//! measures it.

use glam::{DVec3, DVec4};
use rayon::prelude::*;

use super::channels::{linear_rotation, rest, rest_scale, scale_track, tracks, Channel};
use super::compare::animated_nodes;
use super::geometry::{content_of, Animated};
use crate::bake::Player;
use crate::bound::chain::{ChainPath, Link, Scale};
use crate::bound::channels::{alike, channel_path, LinearRotation};
use crate::bound::{certify_frames, slerp_excess, TIGHT};
use crate::io::{ChannelValues, SamplerInterpolation};
use crate::scene::{Aabb, Local, SceneGraph};

/// The channels of `set` that move a node's transform (not morph weights).
fn moves(c: &Channel) -> bool {
    !matches!(c.values, ChannelValues::Weights(_))
}

/// Whether node `n` plays alike in `a` and `b` (translation, rotation and scale).
fn plays_alike(
    graph: &SceneGraph,
    (a, b): (&[Channel], &[Channel]),
    n: usize,
    player: Player,
) -> bool {
    let (same_t, same_r) = super::compare::plays_alike(graph, (a, b), n, player);
    same_t
        && same_r
        && alike(
            scale_track(a, n).as_ref(),
            scale_track(b, n).as_ref(),
            rest_scale(graph, n),
        )
}

/// The chain from a root down to `node` as `set` plays it (`linear`: its LINEAR rotations).
fn chain(
    graph: &SceneGraph,
    set: &[Channel],
    (node, animated): (usize, &[bool]),
    linear: LinearRotation,
    span: (f64, f64),
) -> ChainPath {
    let mut nodes: Vec<usize> = graph.ancestors(node).collect();
    nodes.reverse();
    nodes.push(node);
    let links = nodes
        .into_iter()
        .map(|k| {
            if !animated[k] {
                let local = graph.nodes[k].local;
                let excess = match local {
                    Local::Trs { r, s, .. } => {
                        slerp_excess(DVec4::from(r), DVec4::from(r)) * s.abs().max_element()
                    }
                    Local::Matrix(_) => 0.0,
                };
                return Link::Fixed(local.matrix(), excess);
            }
            let (t, r) = tracks(set, k);
            let path = channel_path(t.as_ref(), r.as_ref(), rest(graph, k), linear, span);
            let scale = match scale_track(set, k) {
                Some(s) => Scale::Played(channel_path(
                    Some(&s),
                    None,
                    (rest_scale(graph, k), glam::DQuat::IDENTITY),
                    LinearRotation::Slerp,
                    span,
                )),
                None => Scale::Rest(rest_scale(graph, k)),
            };
            Link::Moving { path, scale }
        })
        .collect();
    ChainPath::new(links)
}

/// The largest certified deviation, over every drawn node, between the world positions `a`
/// (played by the glTF rules) and `b` (as `player` plays it) draw, and near when; refined
/// within 10% of the samples and, where the bound is beyond `tolerance` while the samples are
/// within, further (`floor`: bounds below it are not refined). `None` where it is not made:
/// no chain with two nodes that play differently (the per-node bounds are as tight there), or
/// STEP channels (their jumps are left to the per-node bounds). `nodes`: each animated node's
/// own bound ([`super::compare::PairBound::nodes`]), which orders the work.
pub fn world_bound(
    graph: &SceneGraph,
    (a, b): (&[Channel], &[Channel]),
    player: Player,
    (floor, tolerance): (f64, f64),
    span: (f64, f64),
    (ranges, nodes): (&[Animated], &[(usize, f64)]),
) -> Option<(f64, f64)> {
    let all = || a.iter().chain(b).filter(|c| moves(c));
    if all().any(|c| c.interpolation == SamplerInterpolation::Step) {
        return None;
    }
    let mut animated = vec![false; graph.nodes.len()];
    for n in animated_nodes(graph, a, b) {
        animated[n] = true;
    }
    let differs: Vec<bool> = (0..graph.nodes.len())
        .map(|n| animated[n] && !plays_alike(graph, (a, b), n, player))
        .collect();
    let on_chain = |m: usize| std::iter::once(m).chain(graph.ancestors(m));
    let unit = Aabb {
        min: DVec3::splat(-1.0),
        max: DVec3::ONE,
    };
    let measured: Vec<(usize, [DVec3; 8])> = (0..graph.nodes.len())
        .filter(|&m| on_chain(m).any(|k| animated[k]))
        .filter_map(|m| match graph.nodes[m].mesh_box {
            Some(bx) => Some((m, bx.corners())),
            None if animated[m] && content_of(graph, m, ranges).is_none() => {
                Some((m, unit.corners()))
            }
            None => None,
        })
        .collect();
    let deviating = |m: usize| on_chain(m).filter(|&k| differs[k]).count();
    if !measured.iter().any(|&(m, _)| deviating(m) >= 2) {
        return None;
    }
    // Keys off unit norm are bounded relative to the points' distance: a box at the origin
    // alone gives no distance (left to the per-node bounds).
    if measured
        .iter()
        .any(|(m, p)| deviating(*m) > 0 && p.iter().all(|x| *x == DVec3::ZERO))
    {
        return None;
    }
    let certify = |(m, points): &(usize, [DVec3; 8]), floor: f64| {
        if deviating(*m) == 0 {
            return (0.0, span.0);
        }
        let ca = chain(graph, a, (*m, &animated), LinearRotation::Slerp, span);
        let cb = chain(graph, b, (*m, &animated), linear_rotation(player), span);
        let (c, _) = certify_frames(&ca, &cb, span, points, (floor, TIGHT), tolerance);
        (c.bound, c.bound_time)
    };
    // Only the largest bound matters. The nodes' own bounds added along a chain bound what it
    // draws too: a node whose sum is at most the largest world bound found so far cannot raise
    // it. So the nodes are taken by their sums, largest first, two at a time (one per core),
    // and the rest are refined only while above the largest so far.
    let own = |k: usize| nodes.iter().find(|x| x.0 == k).map_or(0.0, |x| x.1);
    let sum = |m: usize| on_chain(m).filter(|&k| differs[k]).map(own).sum::<f64>();
    // (A node measured at the unit box around its origin lies in no content its chain's own
    // bounds were measured at: it is never skipped.)
    let mut order: Vec<(f64, (usize, [DVec3; 8]))> = measured
        .into_iter()
        .map(|x| {
            let drawn = graph.nodes[x.0].mesh_box.is_some();
            (if drawn { sum(x.0) } else { f64::INFINITY }, x)
        })
        .collect();
    order.sort_by(|x, y| y.0.total_cmp(&x.0));
    let mut worst = (0.0f64, span.0);
    for run in order.chunks(2) {
        if run[0].0 <= worst.0 {
            break;
        }
        let found: Vec<(f64, f64)> = run
            .par_iter()
            .filter(|x| x.0 > worst.0)
            .map(|x| certify(&x.1, floor.max(worst.0)))
            .collect();
        for x in found {
            if x.0 > worst.0 || x.0.is_nan() {
                worst = x;
            }
        }
    }
    Some(worst)
}

#[cfg(test)]
mod tests {
    use glam::{DMat4, DQuat, DVec3};

    use super::super::channels::Channel;
    use super::super::compare::certify_pair;
    use crate::bake::Player;
    use crate::io::{ChannelValues, SamplerInterpolation};
    use crate::scene::{forest, Aabb, Local};

    #[test]
    fn errors_along_a_chain_that_cancel_are_bounded_as_they_add_up() {
        // Node 0 turns about z from 0 to 0.8 rad over a second, node 1 (at x = 1 below it)
        // from 0 to -0.8, so that node 1's box keeps its world orientation; the second play
        // turns both 0.01 rad farther, each its own way. Node 1's box turns alike in both:
        // only its origin moves apart, by the chord of 0.01 rad at radius 1. Each node's own
        // bound is a turn of 0.01 rad at the farthest point it moves.
        let mut graph = forest(&[None, Some(0)]);
        graph.nodes[1].local = Local::Trs {
            t: DVec3::X,
            r: DQuat::IDENTITY,
            s: DVec3::ONE,
        };
        let bx = Aabb {
            min: DVec3::new(0.5, -0.5, -0.5),
            max: DVec3::new(1.5, 0.5, 0.5),
        };
        graph.nodes[1].mesh_box = Some(bx);
        let turn = |node: usize, angle: f64| Channel {
            node,
            interpolation: SamplerInterpolation::Linear,
            times: vec![0.0, 1.0],
            values: ChannelValues::Rotation(vec![DQuat::IDENTITY, DQuat::from_rotation_z(angle)]),
        };
        let a = vec![turn(0, 0.8), turn(1, -0.8)];
        let b = vec![turn(0, 0.81), turn(1, -0.81)];
        let bound = certify_pair(&graph, (&a, &b), Player::Gltf, 1.0);
        // The world positions at dense times, by matrices made here (slerp from the identity
        // about one axis turns by the fraction of the angle).
        let world = |angle: f64, t: f64| {
            DMat4::from_quat(DQuat::from_rotation_z(angle * t))
                * DMat4::from_translation(DVec3::X)
                * DMat4::from_quat(DQuat::from_rotation_z(-angle * t))
        };
        let dense = (0..=10_000)
            .flat_map(|i| {
                let t = f64::from(i) / 10_000.0;
                let (wa, wb) = (world(0.8, t), world(0.81, t));
                bx.corners()
                    .map(|p| wa.transform_point3(p).distance(wb.transform_point3(p)))
            })
            .fold(0.0, f64::max);
        assert!((dense - 2.0 * 0.005f64.sin()).abs() < 1e-9, "{dense}");
        assert!(bound.total >= dense, "{} < {dense}", bound.total);
        assert!(
            bound.total <= 1.2 * dense,
            "{} against {dense}",
            bound.total
        );
        // The nodes' own bounds added up are far more.
        let sum: f64 = bound.nodes.iter().map(|x| x.1).sum();
        assert!(bound.total < 0.4 * sum, "{} against {sum}", bound.total);
    }
}
