//! Two plays of one animation compared: the certified bound between their channels, node by
//! node at the corners that re-keying measures ([`super::geometry`]) and added up along chains
//! of animated nodes, and the largest deviation sampled at the corners of every mesh's box.
//! `reduce` certifies what it writes with this, and `verify --against` presents it: one
//! certificate.
//!
//! Channels that are the same in both plays (the same interpolation, times and values, or one
//! value held at every time by both however many keys hold it, played by the same rules) add
//! nothing: a node whose channels are all the same is bounded by 0, and
//! a node with one channel the same is bounded on the other alone (the same translation, or
//! the same rotation, cancels from the deviation `(R_a - R_b) p + (d_a - d_b)` exactly, keys
//! off unit length included).

use std::collections::BTreeSet;

use rayon::prelude::*;

use super::channels::{linear_rotation, ranges, rest, rest_scale, scale_track, tracks, Channel};
use super::geometry::{
    chain_others, chain_total_over_time, measured_corners, rotation_points, stretch,
    unscaled_reach, Animated, NodeProfile,
};
use super::playback::{
    played_magnitudes, played_worlds, sample_times, term_bounds, Magnitudes, Worst,
};
use super::scale_gap::gap;
use super::world::world_bound;
use crate::bake::Player;
use crate::bound::channels::{alike, channel_path, LinearRotation, Sampling};
use crate::bound::{certify_profile, Profile};
use crate::io::ChannelValues;
use crate::scene::SceneGraph;

/// How close to the samples the bound is refined at first, and where that does not decide.
const TIGHT: f64 = 1.1;
const CLOSE: f64 = 1.002;
/// Bounds below this fraction of the tolerance are not refined further.
const FLOOR: f64 = 1e-3;

/// The certified bound between two plays of one animation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairBound {
    /// The certified bound of the whole animation, in scene units: the largest sum along a
    /// chain of the nodes' bounds at one time (at most the sum of their largest bounds,
    /// `nodes`), or where smaller, the largest bound of a drawn node's world positions along
    /// its chain ([`super::world`]).
    pub total: f64,
    /// Near when the largest sum along a chain is.
    pub time: f64,
    /// Each animated node's bound (what it moves a point below it by, in scene units).
    pub nodes: Vec<(usize, f64)>,
    /// Each animated node's largest deviation at the bound's samples (with its scale's gap),
    /// in scene units: at most its bound.
    pub sampled: Vec<(usize, f64)>,
}

/// The certified bound between `a` (played by the glTF rules) and `b` (played as `player`
/// plays it) within `tolerance`: refined within 10% of the samples, and where the chains'
/// sum is beyond the tolerance, within 0.2% and further wherever a node's bound is beyond
/// what the others' first bounds leave it along its chains while its samples are within.
pub fn certify_pair(
    graph: &SceneGraph,
    (a, b): (&[Channel], &[Channel]),
    player: Player,
    tolerance: f64,
) -> PairBound {
    let floor = FLOOR * tolerance;
    let none = |_: usize| f64::INFINITY;
    let (ranges, span) = (ranges(graph, &[a, b]), span(a, b));
    let known = (&ranges[..], span);
    let first = certified(graph, (a, b), player, (floor, TIGHT), &none, known);
    // Along chains of nodes that play differently, the world positions bounded as such
    // (errors added as vectors): the total is the smaller of the two bounds.
    let world = world_bound(
        graph,
        (a, b),
        player,
        (floor, tolerance),
        span,
        (&ranges, &first.nodes),
    );
    let least = |mut p: PairBound| {
        if let Some((w, time)) = world.filter(|w| w.0 < p.total) {
            p.total = w;
            p.time = time;
        }
        p
    };
    if first.total <= tolerance || world.is_some_and(|w| w.0 <= tolerance) {
        return least(first);
    }
    let room = |n: usize| tolerance - chain_others(graph, &first.nodes, n);
    least(certified(
        graph,
        (a, b),
        player,
        (floor, CLOSE),
        &room,
        known,
    ))
}

/// The nodes whose translation, rotation or scale either play animates.
pub(super) fn animated_nodes(graph: &SceneGraph, a: &[Channel], b: &[Channel]) -> Vec<usize> {
    let nodes: BTreeSet<usize> = a
        .iter()
        .chain(b)
        .filter(|c| !matches!(c.values, ChannelValues::Weights(_)))
        .map(|c| c.node)
        .filter(|&n| n < graph.nodes.len())
        .collect();
    nodes.into_iter().collect()
}

/// Whether node `n`'s translation, and its rotation, play alike in `a` (by the glTF rules) and
/// `b` (as `player` plays it): the same channel, or one value held at every time by both (a
/// channel absent holds the node's rest). LINEAR rotations play alike only under one player.
pub(super) fn plays_alike(
    graph: &SceneGraph,
    (a, b): (&[Channel], &[Channel]),
    n: usize,
    player: Player,
) -> (bool, bool) {
    let (ta, ra) = tracks(a, n);
    let (tb, rb) = tracks(b, n);
    let rest = rest(graph, n);
    let rotation_alike =
        player == Player::Gltf || ra.as_ref().is_none_or(|r| r.sampling != Sampling::Linear);
    (
        alike(ta.as_ref(), tb.as_ref(), rest.0),
        rotation_alike && alike(ra.as_ref(), rb.as_ref(), rest.1),
    )
}

/// The first and last key time of either play.
fn span(a: &[Channel], b: &[Channel]) -> (f64, f64) {
    let end = a
        .iter()
        .chain(b)
        .filter_map(|c| c.times.last().copied())
        .fold(0.0f64, f64::max);
    let start = a
        .iter()
        .chain(b)
        .filter_map(|c| c.times.first().copied())
        .fold(end, f64::min);
    (start, end)
}

/// [`certify_pair`]'s pass at one closeness, with the animated ranges and the span of both
/// plays (`known`).
fn certified(
    graph: &SceneGraph,
    (a, b): (&[Channel], &[Channel]),
    player: Player,
    (floor, tight): (f64, f64),
    room: &(dyn Fn(usize) -> f64 + Sync),
    (animated, (start, end)): (&[Animated], (f64, f64)),
) -> PairBound {
    // Each node's bound on its own and over time, on all cores.
    let bounds: Vec<(usize, f64, f64, Profile, f64)> = animated_nodes(graph, a, b)
        .par_iter()
        .map(|&n| {
            let (ta, ra) = tracks(a, n);
            let (tb, rb) = tracks(b, n);
            // Channels that play alike cancel: left out of both paths.
            let rest = rest(graph, n);
            let (same_t, same_r) = plays_alike(graph, (a, b), n, player);
            // A point p below the node moves by its scale's change times |p| as well.
            let reach = unscaled_reach(graph, n, animated);
            let scale = gap(
                scale_track(a, n).as_ref(),
                scale_track(b, n).as_ref(),
                rest_scale(graph, n),
            ) * reach;
            let stretch = stretch(graph, n, animated);
            if same_t && same_r {
                let v = scale * stretch;
                return (n, v, start, vec![(start, end, v)], v);
            }
            // A STEP channel jumps: its deviation is bounded by its largest bound at every time
            // (the jumps of two nodes need not be played on the same side).
            let step = |s: Option<Sampling>| s == Some(Sampling::Step);
            let steps = (!same_t
                && (step(ta.as_ref().map(|t| t.sampling))
                    || step(tb.as_ref().map(|t| t.sampling))))
                || (!same_r
                    && (step(ra.as_ref().map(|r| r.sampling))
                        || step(rb.as_ref().map(|r| r.sampling))));
            let pa = channel_path(
                ta.filter(|_| !same_t).as_ref(),
                ra.filter(|_| !same_r).as_ref(),
                rest,
                LinearRotation::Slerp,
                (start, end),
            );
            let pb = channel_path(
                tb.filter(|_| !same_t).as_ref(),
                rb.filter(|_| !same_r).as_ref(),
                rest,
                linear_rotation(player),
                (start, end),
            );
            // A rotation alone (the translations alike) is measured where it is tighter.
            let corners = if same_t {
                rotation_points(graph, n, animated)
            } else {
                measured_corners(graph, n, animated)
            };
            // What `room` leaves the node's own bound.
            let decide = room(n) / stretch - scale;
            let (c, profile) =
                certify_profile(&pa, &pb, (start, end), &corners, (floor, tight), decide);
            let v = (c.bound + scale) * stretch;
            let sampled = ((c.sampled + scale) * stretch).min(v);
            let profile = if steps {
                vec![(start, end, v)]
            } else {
                profile
                    .into_iter()
                    .map(|(s, e, b)| (s, e, (b + scale) * stretch))
                    .collect()
            };
            (n, v, c.bound_time, profile, sampled)
        })
        .collect();
    let profiles: Vec<NodeProfile> = bounds.iter().map(|(n, _, _, p, _)| (*n, &p[..])).collect();
    let (total, time) = chain_total_over_time(graph, &profiles);
    let nodes: Vec<(usize, f64)> = bounds.iter().map(|&(n, v, _, _, _)| (n, v)).collect();
    let sampled: Vec<(usize, f64)> = bounds.iter().map(|&(n, _, _, _, s)| (n, s)).collect();
    PairBound {
        total,
        time,
        nodes,
        sampled,
    }
}

/// The largest deviation between `a` played in `graph_a` (by the glTF rules) and `b` played in
/// `graph_b` (as `player` plays it) at the corners of every mesh of `graph_a`'s scenes (each
/// file's own box of the node, corner for corner), and the number of times compared: dense
/// times, every key and every midpoint of either.
pub fn sample_pair(
    (graph_a, graph_b): (&SceneGraph, &SceneGraph),
    (a, b): (&[Channel], &[Channel]),
    player: Player,
) -> (Worst, usize) {
    let mut all: Vec<Channel> = a.to_vec();
    all.extend(b.iter().cloned());
    let times = sample_times(&all);
    let meshes = super::playback::mesh_nodes(graph_a);
    let bounds = (term_bounds(graph_a, a), term_bounds(graph_b, b));
    // On all cores, in runs of times whose worst are taken in order (as one pass would).
    let runs: Vec<Worst> = times
        .par_chunks(256)
        .map(|run| {
            let mut w = Worst::default();
            for &t in run {
                let expected = played_worlds(graph_a, a, t, Player::Gltf);
                let actual = played_worlds(graph_b, b, t, player);
                let exact = || {
                    (
                        played_magnitudes(graph_a, a, t, Player::Gltf),
                        played_magnitudes(graph_b, b, t, player),
                    )
                };
                let magnitudes = Magnitudes {
                    bounds: (&bounds.0, &bounds.1),
                    exact: &exact,
                };
                w.compare(
                    (graph_a, Some(graph_b)),
                    &meshes,
                    (&expected, &actual),
                    t,
                    Some(&magnitudes),
                );
            }
            w
        })
        .collect();
    let worst = runs.into_iter().fold(Worst::default(), Worst::then);
    (worst, times.len())
}
