//! What each animated node moves, for re-keying: boxes in each node's frame that hold every
//! vertex below it at every time of an animation, where the animated nodes below are swept
//! conservatively (any rotation, the hull of their translations and scales), and the bound on
//! how much the nodes above stretch an error; the default tolerance of a scene.

use glam::{DMat4, DVec3};

use crate::bound::channels::Sampling;
use crate::scene::{max_stretch, Aabb, Local, SceneGraph};

/// The range of a node's animated values in one animation: the hull of every value a player
/// can reach (for CUBICSPLINE, of the Bézier control points).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Animated {
    /// The translation's range, if translation is animated.
    pub translation: Option<Aabb>,
    /// Whether rotation is animated.
    pub rotation: bool,
    /// The scale's range, if scale is animated.
    pub scale: Option<Aabb>,
}

/// The box of `{s * y}` for `s` in `scale` and `y` in `b`, component by component.
pub fn scaled(b: &Aabb, scale: &Aabb) -> Aabb {
    let mut lo = DVec3::ZERO;
    let mut hi = DVec3::ZERO;
    for k in 0..3 {
        let products = [
            b.min[k] * scale.min[k],
            b.min[k] * scale.max[k],
            b.max[k] * scale.min[k],
            b.max[k] * scale.max[k],
        ];
        lo[k] = products.iter().copied().fold(f64::INFINITY, f64::min);
        hi[k] = products.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    }
    Aabb { min: lo, max: hi }
}

fn rest_trs(local: Local) -> (DVec3, glam::DQuat, DVec3) {
    match local {
        Local::Trs { t, r, s } => (t, r, s),
        Local::Matrix(m) => {
            let (s, r, t) = m.to_scale_rotation_translation();
            (t, r, s)
        }
    }
}

/// What a node's subtree draws, in the node's frame: a box around it and a radius about the
/// node's origin within which it all lies (the radius is what a rotation sweeps: a box swept
/// by every rotation is the cube around the ball of that radius, so boxes do not grow by
/// `sqrt 3` at every animated level of a chain).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Content {
    /// A box around it.
    pub bx: Aabb,
    /// Every point of it lies within this distance of the origin.
    pub radius: f64,
}

impl Content {
    fn of_box(bx: Aabb) -> Content {
        Content {
            bx,
            radius: farthest(&bx),
        }
    }

    fn union(&self, other: &Content) -> Content {
        Content {
            bx: self.bx.union(&other.bx),
            radius: self.radius.max(other.radius),
        }
    }
}

/// The farthest corner of a box from the origin.
fn farthest(b: &Aabb) -> f64 {
    b.corners().iter().map(|c| c.length()).fold(0.0, f64::max)
}

/// The farthest point of a translation's range from the origin.
fn farthest_of(t: &Aabb) -> f64 {
    farthest(t)
}

/// `content` (in `node`'s frame) under `node`'s transform at every time, in the parent's
/// frame: the rest transform where nothing is animated, else any rotation, the scale's range
/// and the translation's range.
fn placed(graph: &SceneGraph, node: usize, content: &Content, anim: &Animated) -> Content {
    let local = graph.nodes[node].local;
    if anim.translation.is_none() && !anim.rotation && anim.scale.is_none() {
        let m = local.matrix();
        let bx = content.bx.transformed(&m);
        let (t, _, _) = rest_trs(local);
        let radius = farthest(&bx).min(t.length() + max_stretch(&m) * content.radius);
        return Content { bx, radius };
    }
    let (t, r, s) = rest_trs(local);
    let s_range = anim.scale.unwrap_or(Aabb { min: s, max: s });
    let b = scaled(&content.bx, &s_range);
    let s_max = s_range.min.abs().max(s_range.max.abs()).max_element();
    let scaled_radius = (s_max * content.radius).min(farthest(&b));
    let t_range = anim.translation.unwrap_or(Aabb { min: t, max: t });
    let b = if anim.rotation {
        Aabb {
            min: DVec3::splat(-scaled_radius),
            max: DVec3::splat(scaled_radius),
        }
    } else {
        b.transformed(&DMat4::from_quat(r))
    };
    let bx = Aabb {
        min: b.min + t_range.min,
        max: b.max + t_range.max,
    };
    let radius = farthest(&bx).min(scaled_radius + farthest_of(&t_range));
    Content { bx, radius }
}

/// What `node` draws and everything below it, in its own frame (below its transform), at
/// every time of the animation described by `animated` (one entry per node).
pub fn content_of(graph: &SceneGraph, node: usize, animated: &[Animated]) -> Option<Content> {
    let mut out = graph.nodes[node].mesh_box.map(Content::of_box);
    for &c in &graph.nodes[node].children {
        if let Some(b) = content_of(graph, c, animated) {
            let p = placed(graph, c, &b, &animated[c]);
            out = Some(out.map_or(p, |o| o.union(&p)));
        }
    }
    out
}

/// The box in `node`'s own frame (below its transform) of everything drawn below it, at every
/// time of the animation described by `animated` (one entry per node).
pub fn content(graph: &SceneGraph, node: usize, animated: &[Animated]) -> Option<Aabb> {
    content_of(graph, node, animated).map(|c| c.bx)
}

/// The corners, in the frame `node`'s translation and rotation act on, of a box around every
/// vertex that `node` moves: its content under its (possibly animated) scale.
pub fn corners(graph: &SceneGraph, node: usize, animated: &[Animated]) -> Option<Vec<DVec3>> {
    let b = content(graph, node, animated)?;
    let (_, _, s) = rest_trs(graph.nodes[node].local);
    let s_range = animated[node].scale.unwrap_or(Aabb { min: s, max: s });
    Some(scaled(&b, &s_range).corners().to_vec())
}

/// How far from `node`'s origin, in its own frame before its scale, anything it moves reaches
/// (for a node that draws nothing, the unit box's corner: `sqrt 3`): what a change of its
/// scale by `ds` (component-wise) moves a point by at most `ds` times.
pub fn unscaled_reach(graph: &SceneGraph, node: usize, animated: &[Animated]) -> f64 {
    content_of(graph, node, animated).map_or(3.0f64.sqrt(), |c| c.radius)
}

/// The corners at which `node`'s motion is measured: those of [`corners`], or for a node that
/// draws nothing (a camera, a light, an empty) the corners of a unit box around its origin, so
/// that its turn is bounded as well as its path.
pub fn measured_corners(graph: &SceneGraph, node: usize, animated: &[Animated]) -> Vec<DVec3> {
    corners(graph, node, animated).unwrap_or_else(|| {
        Aabb {
            min: DVec3::splat(-1.0),
            max: DVec3::splat(1.0),
        }
        .corners()
        .to_vec()
    })
}

/// Of points symmetric about the origin, one of each pair `p`, `-p`: a rotation alone (the
/// translation the same on both paths) moves them by `(R_a - R_b) p` and its opposite, as far.
pub fn symmetric_half(points: &[DVec3]) -> Vec<DVec3> {
    let mut out: Vec<DVec3> = Vec::with_capacity(points.len());
    for &p in points {
        if !out.iter().any(|&q| q == -p) {
            out.push(p);
        }
    }
    out
}

/// The points at which `node`'s rotation alone is measured (its translation the same on both
/// paths): one of each symmetric pair of [`measured_corners`], or, where nearer, the three
/// axis points at `sqrt(3/2) r` for the radius `r` that everything it moves lies within. A
/// difference of rotations moves `p` by `2 sin(a/2) |p_perp|`, `p_perp` its part across the
/// relative rotation's axis; of the three axes one is at least `sqrt(2/3)` across any axis, so
/// the largest deviation at those points bounds it over the whole ball of radius `r`.
pub fn rotation_points(graph: &SceneGraph, node: usize, animated: &[Animated]) -> Vec<DVec3> {
    let half = symmetric_half(&measured_corners(graph, node, animated));
    let Some(c) = content_of(graph, node, animated) else {
        return half;
    };
    let (_, _, s) = rest_trs(graph.nodes[node].local);
    let s_range = animated[node].scale.unwrap_or(Aabb { min: s, max: s });
    let s_max = s_range.min.abs().max(s_range.max.abs()).max_element();
    let axis = 1.5f64.sqrt() * s_max * c.radius;
    let far = half.iter().map(|p| p.length()).fold(0.0, f64::max);
    if axis < far {
        vec![DVec3::X * axis, DVec3::Y * axis, DVec3::Z * axis]
    } else {
        half
    }
}

/// The largest sum of per-node errors `(node, error)` along a chain: a vertex below several
/// animated nodes carries all their errors.
#[cfg(test)]
pub fn chain_total(graph: &SceneGraph, errors: &[(usize, f64)]) -> f64 {
    errors
        .iter()
        .map(|&(n, _)| {
            errors
                .iter()
                .filter(|&&(o, _)| graph.is_ancestor_or_self(o, n))
                .map(|&(_, v)| v)
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// A node and its bounds over time: intervals `(start, end, bound)` in order.
pub type NodeProfile<'a> = (usize, &'a [(f64, f64, f64)]);

/// The largest sum along a chain of the nodes' bounds over time `(node, profile)`, and near
/// when: at each time a vertex below several animated nodes carries what each moves it by
/// then, so the sum is taken time by time (at most [`chain_total`] of the profiles' largest
/// bounds). Each profile covers the same interval in order; its bounds hold over closed
/// intervals of a deviation continuous in time, so the bound over each interval between any
/// profile's ends holds at those ends too.
pub fn chain_total_over_time(graph: &SceneGraph, profiles: &[NodeProfile]) -> (f64, f64) {
    let mut worst = (
        0.0f64,
        profiles
            .first()
            .and_then(|p| p.1.first())
            .map_or(0.0, |x| x.0),
    );
    for &(n, _) in profiles {
        // Only a chain's lowest node need be summed: a sum of bounds grows down the chain.
        if profiles
            .iter()
            .any(|&(m, _)| m != n && graph.is_ancestor_or_self(n, m))
        {
            continue;
        }
        let chain: Vec<&[(f64, f64, f64)]> = profiles
            .iter()
            .filter(|&&(o, _)| graph.is_ancestor_or_self(o, n))
            .map(|&(_, p)| p)
            .filter(|p| !p.is_empty())
            .collect();
        let mut ends: Vec<f64> = chain.iter().flat_map(|p| p.iter().map(|x| x.1)).collect();
        ends.sort_by(f64::total_cmp);
        ends.dedup();
        let mut at = vec![0usize; chain.len()];
        let mut start = chain.iter().map(|p| p[0].0).fold(f64::INFINITY, f64::min);
        for &end in &ends {
            let mid = 0.5 * (start + end);
            let mut sum = 0.0;
            for (p, i) in chain.iter().zip(at.iter_mut()) {
                while *i + 1 < p.len() && p[*i].1 < mid {
                    *i += 1;
                }
                sum += p[*i].2;
            }
            if sum > worst.0 || sum.is_nan() {
                worst = (sum, mid);
            }
            start = end;
        }
    }
    worst
}

/// The largest sum of the errors `(node, error)` of the nodes other than `node` along a chain
/// through `node` (from a root down to a node of `errors` at or below it): what the others
/// leave `node` of a tolerance shared along chains.
pub fn chain_others(graph: &SceneGraph, errors: &[(usize, f64)], node: usize) -> f64 {
    errors
        .iter()
        .filter(|&&(m, _)| graph.is_ancestor_or_self(node, m))
        .map(|&(m, _)| {
            errors
                .iter()
                .filter(|&&(o, _)| o != node && graph.is_ancestor_or_self(o, m))
                .map(|&(_, v)| v)
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// An upper bound on how much the transforms above `node` stretch a length at any time: the
/// product of each ancestor's own stretch (rest scale, or the largest animated scale).
pub fn stretch(graph: &SceneGraph, node: usize, animated: &[Animated]) -> f64 {
    let mut product = 1.0;
    let mut p = graph.nodes[node].parent;
    while let Some(q) = p {
        product *= match animated[q].scale {
            Some(s) => s.min.abs().max(s.max.abs()).max_element(),
            None => max_stretch(&graph.nodes[q].local.matrix()),
        };
        p = graph.nodes[q].parent;
    }
    product
}

/// The values a player can reach on a translation or scale channel: the keys, and for
/// CUBICSPLINE the Bézier control points of each segment (which hold it).
pub fn reachable(sampling: Sampling, times: &[f64], v: &[DVec3]) -> Vec<DVec3> {
    match sampling {
        Sampling::Step | Sampling::Linear => v.to_vec(),
        Sampling::Cubic => {
            let n = times.len();
            let mut pts = Vec::with_capacity(3 * n);
            for k in 0..n {
                pts.push(v[3 * k + 1]);
                if k + 1 < n {
                    let td = times[k + 1] - times[k];
                    pts.push(v[3 * k + 1] + v[3 * k + 2] * (td / 3.0));
                    pts.push(v[3 * k + 4] - v[3 * k + 3] * (td / 3.0));
                }
            }
            pts
        }
    }
}

/// The hull of a channel's reachable values ([`reachable`]).
pub fn hull(sampling: Sampling, times: &[f64], v: &[DVec3]) -> Option<Aabb> {
    Aabb::around(reachable(sampling, times, v))
}

/// The default tolerance: 1e-4 of the diagonal of the scene's box at rest.
pub fn scene_tolerance(graph: &SceneGraph) -> Option<f64> {
    let locals: Vec<_> = graph.nodes.iter().map(|n| n.local.matrix()).collect();
    let worlds = graph.worlds(&locals, glam::DMat4::IDENTITY);
    let mut bx: Option<Aabb> = None;
    for n in graph.scene_nodes() {
        if let Some(b) = graph.nodes[n].mesh_box {
            let w = b.transformed(&worlds[n]);
            bx = Some(bx.map_or(w, |x| x.union(&w)));
        }
    }
    bx.map(|b| 1e-4 * b.diagonal()).filter(|&t| t > 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::forest;
    use proptest::prelude::*;

    /// A profile over `[0, 1]`: interval ends from `cuts` (in `(0, 1)`), a bound on each.
    fn profile(mut cuts: Vec<f64>, bounds: &[f64]) -> Vec<(f64, f64, f64)> {
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let mut ends = vec![0.0];
        ends.extend(cuts);
        ends.push(1.0);
        ends.windows(2)
            .zip(bounds.iter().cycle())
            .map(|(w, &b)| (w[0], w[1], b))
            .collect()
    }

    /// A profile's bound at `t`, inside one of its intervals, by a search of them all.
    fn at(p: &[(f64, f64, f64)], t: f64) -> f64 {
        p.iter().find(|x| x.0 < t && t < x.1).map_or(0.0, |x| x.2)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

        /// Summed time by time, as a search of every node's intervals at times inside every
        /// interval of the union of their ends finds, and at most the sum of the largest.
        #[test]
        fn chain_sums_over_time_are_the_sums_at_each_time(
            parents in prop::collection::vec(0.0..1.0f64, 1..9),
            cuts in prop::collection::vec(prop::collection::vec(0.01..0.99f64, 0..12), 9),
            bounds in prop::collection::vec(prop::collection::vec(0.0..1.0f64, 1..6), 9),
            inside in prop::collection::vec(0.05..0.95f64, 3),
        ) {
            // Node i's parent is one of the nodes before it, or none.
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let parents: Vec<Option<usize>> = parents
                .iter()
                .enumerate()
                .map(|(i, &u)| (i > 0 && u < 0.8).then(|| ((u / 0.8) * i as f64) as usize))
                .collect();
            let graph = forest(&parents);
            let profiles: Vec<Vec<(f64, f64, f64)>> = (0..parents.len())
                .map(|i| profile(cuts[i].clone(), &bounds[i]))
                .collect();
            let of: Vec<NodeProfile> =
                profiles.iter().enumerate().map(|(i, p)| (i, &p[..])).collect();
            let (total, time) = chain_total_over_time(&graph, &of);
            let mut ends: Vec<f64> = profiles.iter().flatten().flat_map(|x| [x.0, x.1]).collect();
            ends.sort_by(f64::total_cmp);
            ends.dedup();
            let mut searched = 0.0f64;
            for w in ends.windows(2) {
                for &u in &inside {
                    let t = w[0] + u * (w[1] - w[0]);
                    for n in 0..parents.len() {
                        let sum: f64 = (0..parents.len())
                            .filter(|&o| graph.is_ancestor_or_self(o, n))
                            .map(|o| at(&profiles[o], t))
                            .sum();
                        searched = searched.max(sum);
                    }
                }
            }
            prop_assert!((total - searched).abs() <= 1e-12 * total.max(1.0), "{total} {searched}");
            prop_assert!((0.0..=1.0).contains(&time));
            let largest: Vec<(usize, f64)> = profiles
                .iter()
                .enumerate()
                .map(|(i, p)| (i, p.iter().map(|x| x.2).fold(0.0, f64::max)))
                .collect();
            prop_assert!(total <= chain_total(&graph, &largest) * (1.0 + 1e-12));
        }
    }
}
