//! What each animated node moves, for re-keying: boxes in each node's frame that hold every
//! vertex below it at every time of an animation, where the animated nodes below are swept
//! conservatively (any rotation, the hull of their translations and scales), and the bound on
//! how much the nodes above stretch an error.

use glam::{DMat4, DVec3};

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

/// The box, in the parent's frame, of `content` (a box in `node`'s frame) under `node`'s
/// transform at every time: the rest transform where nothing is animated, else any rotation,
/// the scale's range and the translation's range.
fn placed(graph: &SceneGraph, node: usize, content: &Aabb, anim: &Animated) -> Aabb {
    let local = graph.nodes[node].local;
    if anim.translation.is_none() && !anim.rotation && anim.scale.is_none() {
        return content.transformed(&local.matrix());
    }
    let (t, r, s) = rest_trs(local);
    let s_range = anim.scale.unwrap_or(Aabb { min: s, max: s });
    let b = scaled(content, &s_range);
    let b = if anim.rotation {
        let radius = b.corners().iter().map(|c| c.length()).fold(0.0, f64::max);
        Aabb {
            min: DVec3::splat(-radius),
            max: DVec3::splat(radius),
        }
    } else {
        b.transformed(&DMat4::from_quat(r))
    };
    let t_range = anim.translation.unwrap_or(Aabb { min: t, max: t });
    Aabb {
        min: b.min + t_range.min,
        max: b.max + t_range.max,
    }
}

/// The box in `node`'s own frame (below its transform) of everything drawn below it, at every
/// time of the animation described by `animated` (one entry per node).
pub fn content(graph: &SceneGraph, node: usize, animated: &[Animated]) -> Option<Aabb> {
    let mut out = graph.nodes[node].mesh_box;
    for &c in &graph.nodes[node].children {
        if let Some(b) = content(graph, c, animated) {
            let p = placed(graph, c, &b, &animated[c]);
            out = Some(out.map_or(p, |o| o.union(&p)));
        }
    }
    out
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
    content(graph, node, animated).map_or(3.0f64.sqrt(), |b| {
        b.corners().iter().map(|p| p.length()).fold(0.0, f64::max)
    })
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

/// The largest sum of per-node errors `(node, error)` along a chain: a vertex below several
/// animated nodes carries all their errors.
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
