//! A file's animation played by the glTF rules (or Blender's) with code of its own, sharing
//! nothing with the baker's playback: every node's world transform at a time, the times to
//! compare at, and the largest deviation found at the corners of each mesh's box.

use std::collections::BTreeSet;

use glam::{DMat4, DQuat, DVec3, DVec4};

use super::channels::Channel;
use crate::bake::Player;
use crate::io::{ChannelValues, SamplerInterpolation};
use crate::scene::SceneGraph;

/// Uniform sample times over the whole animation, besides keys and midpoints.
pub const DENSE_SAMPLES: usize = 2000;

/// The rounding of a position computed in f64 through a chain of transforms, as a fraction of
/// its distance from the origin: 8 units in the last place.
const ROUNDING: f64 = 8.0 * f64::EPSILON;

/// The nodes of a graph's scenes that draw.
pub fn mesh_nodes(graph: &SceneGraph) -> Vec<usize> {
    graph
        .scene_nodes()
        .into_iter()
        .filter(|&n| graph.nodes[n].mesh_box.is_some())
        .collect()
}

/// The largest deviation found so far: its size, the node and the time, and whether it is a
/// NaN (counted as infinite; a later NaN takes its place).
#[derive(Clone, Copy, Debug, Default)]
pub struct Worst(pub f64, pub Option<usize>, pub f64, pub bool);

impl Worst {
    /// The worst of `self` and of a later run of times, as one pass over both would find it.
    pub fn then(self, later: Worst) -> Worst {
        if later.3 || later.0 > self.0 {
            later
        } else {
            self
        }
    }
}

impl Worst {
    /// Compares two sets of world transforms at the corners of each mesh box.
    /// Compares the corners of each mesh node's box under the expected and the actual world
    /// transforms; with `other`, the actual side uses that graph's own box of the node, corner
    /// for corner (a tool that quantized the mesh into a new node transform draws the same
    /// vertices from other numbers).
    pub fn compare(
        &mut self,
        (graph, other): (&SceneGraph, Option<&SceneGraph>),
        meshes: &[usize],
        expected: &[DMat4],
        actual: &[DMat4],
        t: f64,
    ) {
        for &n in meshes {
            let Some(bx) = graph.nodes[n].mesh_box else {
                continue;
            };
            let ox = other
                .and_then(|o| o.nodes.get(n))
                .and_then(|x| x.mesh_box)
                .unwrap_or(bx);
            for (c, d) in bx.corners().into_iter().zip(ox.corners()) {
                let (x, y) = (
                    expected[n].transform_point3(c),
                    actual[n].transform_point3(d),
                );
                // What f64 rounding cannot tell apart at positions this far from the origin
                // (a few units in the last place of each) counts as no deviation.
                let far = ROUNDING * (x.length() + y.length());
                let e = x.distance(y);
                let e = if e.is_finite() && far.is_finite() {
                    (e - far).max(0.0)
                } else {
                    e
                };
                if e > self.0 || e.is_nan() {
                    *self = if e.is_nan() {
                        Worst(f64::INFINITY, Some(n), t, true)
                    } else {
                        Worst(e, Some(n), t, false)
                    };
                }
            }
        }
    }
}

/// Sample times: dense, every key, every midpoint.
pub fn sample_times(played: &[Channel]) -> Vec<f64> {
    let mut times: BTreeSet<u64> = BTreeSet::new();
    let end = played
        .iter()
        .filter_map(|c| c.times.last().copied())
        .fold(0.0f64, f64::max);
    for j in 0..=DENSE_SAMPLES {
        times.insert((end * j as f64 / DENSE_SAMPLES as f64).to_bits());
    }
    for c in played {
        for w in c.times.windows(2) {
            times.insert(w[0].to_bits());
            times.insert((0.5 * (w[0] + w[1])).to_bits());
        }
        if let Some(&last) = c.times.last() {
            times.insert(last.to_bits());
        }
    }
    times.into_iter().map(f64::from_bits).collect()
}

/// The value of a channel at `t` by the glTF rules (clamped outside the keys).
fn sample_vec3(c: &Channel, v: &[DVec3], t: f64) -> DVec3 {
    let (k, u, td) = locate(&c.times, t);
    match c.interpolation {
        SamplerInterpolation::Step => v[k],
        SamplerInterpolation::Linear => {
            let next = (k + 1).min(c.times.len() - 1);
            v[k] * (1.0 - u) + v[next] * u
        }
        SamplerInterpolation::CubicSpline => {
            let next = (k + 1).min(c.times.len() - 1);
            let p = bezier_from_hermite(
                v[3 * k + 1].extend(0.0),
                v[3 * k + 2].extend(0.0),
                v[3 * next].extend(0.0),
                v[3 * next + 1].extend(0.0),
                td,
            );
            de_casteljau(p, u).truncate()
        }
    }
}

fn sample_rotation(c: &Channel, v: &[DQuat], t: f64, player: Player) -> DQuat {
    let (k, u, td) = locate(&c.times, t);
    let next = (k + 1).min(c.times.len() - 1);
    match c.interpolation {
        SamplerInterpolation::Step => v[k].normalize(),
        SamplerInterpolation::Linear => {
            let (a, b) = (v[k].normalize(), v[next].normalize());
            match player {
                Player::Gltf => a.slerp(b, u),
                Player::Blender => {
                    let b = if a.dot(b) < 0.0 { -b } else { b };
                    DQuat::from_vec4(DVec4::from(a).lerp(DVec4::from(b), u)).normalize()
                }
            }
        }
        SamplerInterpolation::CubicSpline => {
            let p = bezier_from_hermite(
                DVec4::from(v[3 * k + 1]),
                DVec4::from(v[3 * k + 2]),
                DVec4::from(v[3 * next]),
                DVec4::from(v[3 * next + 1]),
                td,
            );
            DQuat::from_vec4(de_casteljau(p, u)).normalize()
        }
    }
}

/// The Hermite segment (value, out-tangent; in-tangent, value) as cubic Bézier controls.
fn bezier_from_hermite(v0: DVec4, b0: DVec4, a1: DVec4, v1: DVec4, td: f64) -> [DVec4; 4] {
    [v0, v0 + b0 * (td / 3.0), v1 - a1 * (td / 3.0), v1]
}

fn de_casteljau(p: [DVec4; 4], u: f64) -> DVec4 {
    let l1 = [p[0].lerp(p[1], u), p[1].lerp(p[2], u), p[2].lerp(p[3], u)];
    let l2 = [l1[0].lerp(l1[1], u), l1[1].lerp(l1[2], u)];
    l2[0].lerp(l2[1], u)
}

/// The segment index, local parameter and segment duration at `t`.
fn locate(times: &[f64], t: f64) -> (usize, f64, f64) {
    let n = times.len();
    if t <= times[0] || n == 1 {
        return (0, 0.0, if n > 1 { times[1] - times[0] } else { 1.0 });
    }
    if t >= times[n - 1] {
        return (n - 1, 0.0, 1.0);
    }
    // Times that do not increase (a problem said) play from a segment all the same.
    let k = times
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(n - 2);
    let td = times[k + 1] - times[k];
    (k, (t - times[k]) / td, td)
}

/// World transforms of every output node with the channels played at `t`.
pub fn played_worlds(
    graph: &SceneGraph,
    channels: &[Channel],
    t: f64,
    player: Player,
) -> Vec<DMat4> {
    let mut trs: Vec<(DVec3, DQuat, DVec3, Option<DMat4>)> = graph
        .nodes
        .iter()
        .map(|n| match n.local {
            crate::scene::Local::Trs { t, r, s } => (t, r, s, None),
            crate::scene::Local::Matrix(m) => (DVec3::ZERO, DQuat::IDENTITY, DVec3::ONE, Some(m)),
        })
        .collect();
    for c in channels {
        let e = &mut trs[c.node];
        e.3 = None;
        match &c.values {
            ChannelValues::Translation(v) => e.0 = sample_vec3(c, v, t),
            ChannelValues::Scale(v) => e.2 = sample_vec3(c, v, t),
            ChannelValues::Rotation(v) => e.1 = sample_rotation(c, v, t, player),
            ChannelValues::Weights(_) => {}
        }
    }
    let locals: Vec<DMat4> = trs
        .iter()
        .map(|&(t, r, s, m)| m.unwrap_or_else(|| DMat4::from_scale_rotation_translation(s, r, t)))
        .collect();
    graph.worlds(&locals, DMat4::IDENTITY)
}
