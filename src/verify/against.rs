//! `verify OUTPUT --against INPUT`: two files of one scene, each animation played from both
//! with this module's own playback and compared at the corners of every node's box, and the
//! certified bound between their channels ([`crate::bound::channels`]) at the corners that
//! re-keying measures ([`crate::reduce::geometry`]), added up along chains of animated nodes.

use std::collections::BTreeSet;

use glam::DVec3;
use rayon::prelude::*;

use super::certified::{linear_rotation, rest, sampling, tracks};
use super::{
    check_input, check_same_nodes, checked_channel, mesh_nodes, played_worlds, sample_times,
    unplayable, Baked, Channel, Outcome, VerifyError, VerifyReport, Worst,
};
use crate::bake::Player;
use crate::bound::certify_deciding;
use crate::bound::channels::{channel_path, LinearRotation, Track};
use crate::io::ChannelValues;
use crate::reduce::geometry::{self, Animated};
use crate::reduce::hull;
use crate::scene::{Aabb, SceneGraph};

/// The channels of one animation of a file, as verify plays them.
fn channels(
    file: Baked,
    animation: usize,
    problems: &mut Vec<String>,
) -> Result<Vec<Channel>, VerifyError> {
    let mut out = Vec::new();
    for (index, info) in file.view.animations[animation].channels.iter().enumerate() {
        let data = file.view.channel_data(file.bin, animation, index)?;
        check_input(&file.view.accessors[info.input], &data.times, problems);
        if let Some(ch) = checked_channel(info, data, problems) {
            out.push(ch);
        }
    }
    Ok(out)
}

fn ranges(graph: &SceneGraph, sets: &[&[Channel]]) -> Vec<Animated> {
    let mut a = vec![Animated::default(); graph.nodes.len()];
    // The hull of every value a channel plays (CUBICSPLINE: the Bézier controls too).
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
fn scale_track(set: &[Channel], node: usize) -> Option<Track<'_, DVec3>> {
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

/// How close to the samples the bound is refined at first, and where that does not decide.
const TIGHT: f64 = 1.1;
const CLOSE: f64 = 1.002;

/// The certified bound between two plays of one animation, in scene units (refined until
/// within `tight` of the samples, or at most `floor`, and where a node's part is beyond
/// `room(node)` while its samples are within, further), the time near where it is largest,
/// and each node's part (what it moves a point below it by, as chains add it up).
fn certified(
    graph: &SceneGraph,
    (a, b): (&[Channel], &[Channel]),
    player: Player,
    (floor, tight): (f64, f64),
    room: &(dyn Fn(usize) -> f64 + Sync),
) -> (f64, f64, Vec<(usize, f64)>) {
    let animated = ranges(graph, &[a, b]);
    let nodes: BTreeSet<usize> = a
        .iter()
        .chain(b)
        .filter(|c| {
            matches!(
                c.values,
                ChannelValues::Translation(_)
                    | ChannelValues::Rotation(_)
                    | ChannelValues::Scale(_)
            )
        })
        .map(|c| c.node)
        .filter(|&n| n < graph.nodes.len())
        .collect();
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
    // Each node's bound on its own, on all cores.
    let nodes: Vec<usize> = nodes.into_iter().collect();
    let bounds: Vec<(usize, f64, f64)> = nodes
        .par_iter()
        .map(|&n| {
            let corners = geometry::measured_corners(graph, n, &animated);
            let rest = rest(graph, n);
            let (ta, ra) = tracks(a, n);
            let (tb, rb) = tracks(b, n);
            // The input plays by the glTF rules; the output as `player` plays it.
            let pa = channel_path(
                ta.as_ref(),
                ra.as_ref(),
                rest,
                LinearRotation::Slerp,
                (start, end),
            );
            let pb = channel_path(
                tb.as_ref(),
                rb.as_ref(),
                rest,
                linear_rotation(player),
                (start, end),
            );
            // A point p below the node moves by its scale's change times |p| as well.
            let gap = crate::reduce::scale::gap(
                scale_track(a, n).as_ref(),
                scale_track(b, n).as_ref(),
                super::certified::rest_scale(graph, n),
            );
            let reach = geometry::unscaled_reach(graph, n, &animated);
            let stretch = geometry::stretch(graph, n, &animated);
            // What `room` leaves the node's own bound.
            let decide = room(n) / stretch - gap * reach;
            let c = certify_deciding(&pa, &pb, (start, end), &corners, (floor, tight), decide);
            (n, (c.bound + gap * reach) * stretch, c.bound_time)
        })
        .collect();
    let mut worst = (0.0f64, start);
    for &(_, v, time) in &bounds {
        if v > worst.0 {
            worst = (v, time);
        }
    }
    let values: Vec<(usize, f64)> = bounds.iter().map(|&(n, v, _)| (n, v)).collect();
    let total = geometry::chain_total(graph, &values);
    (total, worst.1, values)
}

/// Compares every animation of `output` (or those named) with the same animation of `input`.
pub fn verify_against(
    output: Baked,
    input: Baked,
    animations: &[String],
    tolerance: Option<f64>,
    player: Player,
) -> Result<VerifyReport, VerifyError> {
    let against = |e: VerifyError| VerifyError::Against(Box::new(e));
    let in_graph = input
        .view
        .scene_graph(input.bin)
        .map_err(|e| against(e.into()))?;
    if input.view.animations.is_empty() {
        return Err(against(VerifyError::AgainstNothing));
    }
    let out_graph = output.view.scene_graph(output.bin)?;
    check_same_nodes(&in_graph, &out_graph, false, &[]).map_err(|e| match e {
        VerifyError::OtherInput { what } => VerifyError::OtherTree { what },
        e => e,
    })?;
    let tolerance =
        tolerance.unwrap_or_else(|| crate::reduce::scene_tolerance(&in_graph).unwrap_or(1e-4));
    let name_of = |v: &crate::io::GltfView, i: usize| {
        v.animations[i]
            .name
            .clone()
            .unwrap_or_else(|| format!("animations[{i}]"))
    };
    for want in animations {
        if !(0..input.view.animations.len()).any(|i| &name_of(input.view, i) == want) {
            return Err(against(VerifyError::AgainstNoAnimation {
                name: want.clone(),
                available: (0..input.view.animations.len())
                    .map(|i| format!("`{}`", name_of(input.view, i)))
                    .collect::<Vec<_>>()
                    .join(", "),
            }));
        }
    }
    let mut problems = Vec::new();
    let mut report_channels = Vec::new();
    let mut worst = Worst::default();
    let mut cert = (0.0f64, 0.0);
    let mut samples = 0;
    let meshes = mesh_nodes(&in_graph);
    for i in 0..input.view.animations.len() {
        let name = name_of(input.view, i);
        if !animations.is_empty() && !animations.contains(&name) {
            continue;
        }
        let j = (0..output.view.animations.len())
            .find(|&j| name_of(output.view, j) == name)
            .ok_or_else(|| VerifyError::NoAnimation(name.clone()))?;
        // The reference must play: its inputs' bounds and strides are the validator's to
        // report, but keys that do not increase have no playback.
        let mut problems_of_a = Vec::new();
        let a = channels(input, i, &mut problems_of_a).map_err(against)?;
        if let Some(p) = problems_of_a.into_iter().find(|p| unplayable(p)) {
            return Err(against(VerifyError::AgainstUnplayable {
                animation: name,
                problem: p,
            }));
        }
        let b = channels(output, j, &mut problems)?;
        for c in &b {
            report_channels.push((
                out_graph.nodes[c.node].name.clone().unwrap_or_default(),
                format!("{}:{}", name, c.values.path_name()),
                c.interpolation.name().to_string(),
                c.times.len(),
            ));
        }
        let mut all: Vec<Channel> = a.clone();
        all.extend(b.iter().cloned());
        let times = sample_times(&all);
        samples += times.len();
        // On all cores, in runs of times whose worst are taken in order (as one pass would).
        let runs: Vec<Worst> = times
            .par_chunks(256)
            .map(|run| {
                let mut w = Worst::default();
                for &t in run {
                    let expected = played_worlds(&in_graph, &a, t, Player::Gltf);
                    let actual = played_worlds(&out_graph, &b, t, player);
                    w.compare(
                        (&in_graph, Some(&out_graph)),
                        &meshes,
                        &expected,
                        &actual,
                        t,
                    );
                }
                w
            })
            .collect();
        worst = runs.into_iter().fold(worst, Worst::then);
        let floor = 1e-3 * tolerance;
        let none = |_: usize| f64::INFINITY;
        let mut c = certified(&in_graph, (&a, &b), player, (floor, TIGHT), &none);
        // A bound within 10% of the samples that does not decide (a chain's sum just beyond
        // the tolerance, its samples within): refined closer, and each node's further where
        // it is beyond what the others' first bounds leave it along its chains while its
        // samples are not.
        if c.0 > tolerance {
            let first = c.2.clone();
            let room = |n: usize| tolerance - geometry::chain_others(&in_graph, &first, n);
            c = certified(&in_graph, (&a, &b), player, (floor, CLOSE), &room);
        }
        if c.0 > cert.0 {
            cert = (c.0, c.1);
        }
    }
    let outcome = Outcome::of(&problems, worst.0, cert.0, tolerance);
    let bound = in_graph
        .nodes
        .iter()
        .fold(crate::scene::Bound::default(), |b, n| b.union(n.bound))
        .names();
    Ok(VerifyReport {
        animation: if animations.is_empty() {
            "(all)".to_string()
        } else {
            animations.join(", ")
        },
        tolerance,
        max_error: worst.0,
        max_error_node: worst.1.map(|n| {
            in_graph.nodes[n]
                .name
                .clone()
                .unwrap_or_else(|| format!("nodes[{n}]"))
        }),
        max_error_time: worst.2,
        samples,
        channels: report_channels,
        problems,
        bound,
        certified_error: cert.0,
        certified_error_time: cert.1,
        outcome,
    })
}
