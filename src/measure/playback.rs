//! A file's animation played by the glTF rules (or Blender's) with code of its own, sharing
//! nothing with the baker's playback: every node's world transform at a time, the times to
//! compare at, and the largest deviation found at the corners of each mesh's box.

use std::collections::BTreeSet;

use glam::{DMat4, DQuat, DVec3, DVec4};

use super::channels::Channel;
use crate::bake::Player;
use crate::io::{ChannelValues, SamplerInterpolation};
use crate::math::search;
use crate::scene::SceneGraph;

/// Uniform sample times over the whole animation, besides keys and midpoints.
pub const DENSE_SAMPLES: usize = 2000;

/// The rounding of a position computed in f64 through a chain of transforms, as a fraction of
/// its distance from the origin: 8 units in the last place.
const ROUNDING: f64 = 8.0 * f64::EPSILON;

/// The rounding of a position computed in f64 through a chain of `depth` transforms below the
/// node's own, as a fraction of the sizes of the terms that add up to it (the transforms'
/// entries taken as their magnitudes, [`played_magnitudes`], times the point's): where they
/// cancel, the position is far smaller than they are, and so is [`ROUNDING`] of it.
fn term_rounding(depth: usize) -> f64 {
    (8.0 + 4.0 * depth as f64) * f64::EPSILON
}

/// `|m| |p|`, entry by entry (the point homogeneous): the sizes of the terms of `m p` added up.
fn magnitude(m: &DMat4, p: DVec3) -> f64 {
    let p = p.abs();
    let c = |i: usize| m.col(i).abs();
    (c(0) * p.x + c(1) * p.y + c(2) * p.z + c(3))
        .truncate()
        .length()
}

/// The largest of `|p|`'s components and 1 (the point homogeneous).
fn norm_inf(p: DVec3) -> f64 {
    p.abs().max_element().max(1.0)
}

/// What [`Worst::compare`] measures f64 rounding against where a position's terms cancel: per
/// node of each side, an upper bound at every time on the largest row sum of its world
/// transform's entries as magnitudes (`bounds`, [`term_bounds`]), and those magnitudes at the
/// time compared (`exact`, [`played_magnitudes`] of both sides), made only where a deviation
/// is within what the bounds allow.
pub struct Magnitudes<'a> {
    /// Per node, the expected side's and the actual side's bound.
    pub bounds: (&'a [f64], &'a [f64]),
    /// The magnitudes of both sides at the time compared.
    pub exact: &'a dyn Fn() -> (Vec<DMat4>, Vec<DMat4>),
}

/// Per node, an upper bound at every time on the largest row sum of the entries, as
/// magnitudes, of its world transform with `channels` played: the product along its chain of
/// each local transform's (its rotation's entries at most 1 times the scale, plus the
/// translation and the homogeneous 1), from the largest values its channels reach
/// (CUBICSPLINE: its Bézier control points).
pub fn term_bounds(graph: &SceneGraph, channels: &[Channel]) -> Vec<f64> {
    let row = |m: &DMat4| {
        (0..4)
            .map(|i| (0..4).map(|j| m.col(j)[i].abs()).sum::<f64>())
            .fold(0.0f64, f64::max)
    };
    let mut locals: Vec<(f64, f64, Option<f64>)> = graph
        .nodes
        .iter()
        .map(|n| match n.local {
            crate::scene::Local::Trs { t, s, .. } => {
                (t.abs().max_element(), s.abs().max_element(), None)
            }
            crate::scene::Local::Matrix(m) => (0.0, 0.0, Some(row(&m))),
        })
        .collect();
    for c in channels {
        let Some(e) = locals.get_mut(c.node) else {
            continue;
        };
        let extent = |v: &[DVec3]| {
            let most = |k: usize| v.get(k).map_or(0.0, |x| x.abs().max_element());
            match c.interpolation {
                SamplerInterpolation::CubicSpline => {
                    let span = c.times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
                    let values = (0..v.len())
                        .filter(|k| k % 3 == 1)
                        .map(most)
                        .fold(0.0, f64::max);
                    let tangents = (0..v.len())
                        .filter(|k| k % 3 != 1)
                        .map(most)
                        .fold(0.0, f64::max);
                    values + tangents * span / 3.0
                }
                _ => (0..v.len()).map(most).fold(0.0, f64::max),
            }
        };
        match &c.values {
            ChannelValues::Translation(v) => {
                e.0 = e.0.max(extent(v));
                e.2 = None;
            }
            ChannelValues::Scale(v) => {
                e.1 = e.1.max(extent(v));
                e.2 = None;
            }
            ChannelValues::Rotation(_) => e.2 = None,
            ChannelValues::Weights(_) => {}
        }
    }
    let own: Vec<f64> = locals
        .iter()
        .map(|&(t, s, m)| m.unwrap_or(3.0 * s + 3.0 * t + 1.0))
        .collect();
    (0..graph.nodes.len())
        .map(|n| own[n] * graph.ancestors(n).map(|q| own[q]).product::<f64>())
        .collect()
}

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
    ///
    /// A difference within what f64 rounding of either position can make counts as none: a
    /// few units in the last place of each position, or, where that is exceeded, of the sizes
    /// of the terms that add up to it (`magnitudes` gives the transforms' entries as
    /// magnitudes, [`played_magnitudes`], of the expected and the actual side; without it, the
    /// world transforms' own entries are taken).
    pub fn compare(
        &mut self,
        (graph, other): (&SceneGraph, Option<&SceneGraph>),
        meshes: &[usize],
        (expected, actual): (&[DMat4], &[DMat4]),
        t: f64,
        magnitudes: Option<&Magnitudes>,
    ) {
        let mut sizes: Option<(Vec<DMat4>, Vec<DMat4>)> = None;
        for &n in meshes {
            let Some(bx) = graph.nodes[n].mesh_box else {
                continue;
            };
            let ox = other
                .and_then(|o| o.nodes.get(n))
                .and_then(|x| x.mesh_box)
                .unwrap_or(bx);
            let rounding = term_rounding(graph.ancestors(n).count());
            for (c, d) in bx.corners().into_iter().zip(ox.corners()) {
                let (x, y) = (
                    expected[n].transform_point3(c),
                    actual[n].transform_point3(d),
                );
                // What f64 rounding cannot tell apart at positions this far from the origin
                // (a few units in the last place of each) counts as no deviation.
                let mut far = ROUNDING * (x.length() + y.length());
                let e = x.distance(y);
                // At most what the terms' rounding can be at any time (their sizes bounded
                // by the channels' largest values): beyond it, a deviation is one.
                let possible = |rounding: f64| {
                    magnitudes.is_none_or(|m| {
                        let most = m.bounds.0[n] * norm_inf(c) + m.bounds.1[n] * norm_inf(d);
                        e <= rounding * 2.0 * most
                    })
                };
                if e > far && e.is_finite() && possible(rounding) {
                    // Nor what it cannot tell apart of the terms that add up to them.
                    let (ma, mb) = match magnitudes {
                        Some(m) => {
                            let s = sizes.get_or_insert_with(|| (m.exact)());
                            (s.0[n], s.1[n])
                        }
                        None => (expected[n], actual[n]),
                    };
                    let terms = magnitude(&ma, c) + magnitude(&mb, d);
                    far = far.max(rounding * terms);
                }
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
    // Looked for first where `t` would be if the keys were evenly spaced (sampled animations,
    // sampled at many times: a bisection is a large share of the comparison's time). Times
    // that do not increase (a problem said) play from a segment all the same.
    let guess = search::even_guess(t, times[0], times[n - 1] - times[0], n - 1) + 1;
    let k = search::prefix_len(times, |x| x <= t, guess)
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
    graph.worlds(&played_locals(graph, channels, t, player), DMat4::IDENTITY)
}

/// [`played_worlds`] with every local transform's entries taken as their magnitudes: each
/// world entry the sum of the sizes of the terms whose sum it is in [`played_worlds`] (what
/// f64's rounding of it is relative to).
pub fn played_magnitudes(
    graph: &SceneGraph,
    channels: &[Channel],
    t: f64,
    player: Player,
) -> Vec<DMat4> {
    let abs: Vec<DMat4> = played_locals(graph, channels, t, player)
        .iter()
        .map(|m| {
            DMat4::from_cols(
                m.x_axis.abs(),
                m.y_axis.abs(),
                m.z_axis.abs(),
                m.w_axis.abs(),
            )
        })
        .collect();
    graph.worlds(&abs, DMat4::IDENTITY)
}

/// Local transforms of every node with the channels played at `t`.
fn played_locals(graph: &SceneGraph, channels: &[Channel], t: f64, player: Player) -> Vec<DMat4> {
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
    trs.iter()
        .map(|&(t, r, s, m)| m.unwrap_or_else(|| DMat4::from_scale_rotation_translation(s, r, t)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{forest, Aabb};
    use glam::DVec4;

    #[test]
    fn the_segment_located_is_the_last_key_at_or_before_the_time() {
        // Even keys (the guess holds), uneven keys and a repeated time (it does not).
        let even: Vec<f64> = (0..=24).map(|k| f64::from(k) / 24.0).collect();
        let uneven = vec![0.0, 0.01, 0.3, 0.3, 0.31, 0.9, 1.0];
        for times in [even, uneven] {
            let n = times.len();
            for j in 0..=1000 {
                let t = -0.1 + 1.2 * f64::from(j) / 1000.0;
                let (k, u, td) = locate(&times, t);
                // Counted over every key: the last at or before `t`, within the first and
                // last segments.
                let at_or_before = times.iter().filter(|&&x| x <= t).count();
                let want = at_or_before.saturating_sub(1).min(n - 2);
                if t <= times[0] {
                    assert_eq!((k, u), (0, 0.0), "t = {t}");
                } else if t >= times[n - 1] {
                    assert_eq!((k, u), (n - 1, 0.0), "t = {t}");
                } else {
                    assert_eq!(k, want, "t = {t}");
                    assert_eq!(td, times[k + 1] - times[k]);
                    assert!((times[k] + u * td - t).abs() < 1e-12, "t = {t}");
                }
            }
        }
    }

    #[test]
    fn rounding_of_terms_that_cancel_is_no_deviation_and_a_real_one_is() {
        // One mesh node whose world transform adds a column of 1e30 to a translation of
        // -1e30: at the corners with x = 1 the position is near the origin, its terms 1e30.
        let mut graph = forest(&[None]);
        graph.nodes[0].mesh_box = Some(Aabb {
            min: DVec3::splat(-1.0),
            max: DVec3::ONE,
        });
        let world = |shift: f64| {
            DMat4::from_cols(
                DVec4::new(1e30, 0.0, 0.0, 0.0),
                DVec4::Y,
                DVec4::Z,
                DVec4::new(-1e30 + shift, 0.0, 0.0, 1.0),
            )
        };
        let ulp = 1.4e14; // one unit in the last place of 1e30, nearly
        let compare = |shift: f64| {
            let mut w = Worst::default();
            let (a, b) = ([world(0.0)], [world(shift)]);
            w.compare((&graph, None), &[0], (&a, &b), 0.0, None);
            w.0
        };
        // Rounding of the terms: the position's own few units in the last place (near the
        // origin, a fraction of 1) would call it a deviation of 1.4e14.
        assert_eq!(compare(ulp), 0.0);
        // A deviation well above the terms' rounding (8e-16 of 2e30, some 2e15) is one.
        let e = compare(1e20);
        assert!(e > 0.99e20 && e <= 1e20, "{e:e}");
        // Without cancelling terms nothing changes: 1 unit near 1 apart.
        let unit = |shift: f64| DMat4::from_translation(DVec3::new(shift, 0.0, 0.0));
        let mut w = Worst::default();
        w.compare(
            (&graph, None),
            &[0],
            (&[unit(0.0)], &[unit(1e-3)]),
            0.0,
            None,
        );
        assert!((w.0 - 1e-3).abs() < 1e-12, "{}", w.0);
    }
}
