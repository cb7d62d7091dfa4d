//! What a glTF player draws with each node's transform, as boxes in the node's own frame:
//! the geometry half of the error bound (docs/bound.md derives each case).
//!
//! - A mesh: the box of its positions, read from the data (floats, or integers dequantized
//!   as `KHR_mesh_quantization` says), else its accessors' declared `min`/`max` (Draco and
//!   meshopt compressed data is never decoded).
//! - Morph targets: a vertex is `p + sum_k w_k t_k`; over the weights the file can reach
//!   (defaults, and the hull of every weights animation's values and Bézier control points),
//!   the box grows by `sum_k [min(w t), max(w t)]` per component, from the targets' boxes.
//! - `EXT_mesh_gpu_instancing`: a vertex is drawn at `node * instance_k * p`, so the node's
//!   box is the box of the mesh box under every instance transform.
//! - Skins: a skinned vertex is `sum_i w_i J_i IBM_i p`, a convex combination, so its
//!   deviation is at most the largest of `|(J_i - J'_i) IBM_i p|` over its joints. Each joint
//!   therefore carries the box of `IBM_j p` over the vertices it influences (weight > 0); the
//!   skinned mesh's own node, whose transform players ignore, carries none.

use glam::{DMat4, DQuat, DVec3};

use super::view::{ChannelValues, ComponentType, GltfView, Path, SamplerInterpolation};
use crate::scene::{Aabb, Bound};

/// What one node's transform moves.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct NodeGeometry {
    pub mesh_box: Option<Aabb>,
    pub skinned_mesh: bool,
    pub skeleton_root: Option<usize>,
    pub bound: Bound,
}

fn dequantize(c: ComponentType, normalized: bool, v: f64) -> f64 {
    if !normalized {
        return v;
    }
    match c {
        ComponentType::I8 => (v / 127.0).max(-1.0),
        ComponentType::U8 => v / 255.0,
        ComponentType::I16 => (v / 32767.0).max(-1.0),
        ComponentType::U16 => v / 65535.0,
        ComponentType::U32 => v / 4_294_967_295.0,
        ComponentType::F32 => v,
    }
}

fn union(a: Option<Aabb>, b: Option<Aabb>) -> Option<Aabb> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.union(&b)),
        (a, b) => a.or(b),
    }
}

impl GltfView {
    /// An accessor's components as f64, element after element (integers dequantized when
    /// normalized); `None` when its data cannot be read (compressed, or not in buffer 0).
    pub(crate) fn read_f64(&self, bin: &[u8], index: usize) -> Option<Vec<f64>> {
        // Infinite or NaN data (invalid glTF) is taken as unreadable: the bound falls back to
        // declared or conservative boxes rather than carry it.
        self.read_f64_as_stored(bin, index)
            .filter(|v| v.iter().all(|x| x.is_finite()))
    }

    /// The components of accessor `index`, dequantized, as stored (NaN and infinities too);
    /// `None` where they cannot be read.
    pub(crate) fn read_f64_as_stored(&self, bin: &[u8], index: usize) -> Option<Vec<f64>> {
        use gltf::accessor::Iter;
        let acc = self.gltf.accessors().nth(index)?;
        let info = self.accessors.get(index)?;
        if info.count == 0 {
            return Some(Vec::new());
        }
        if acc.sparse().is_some_and(|s| s.count() == 0) {
            return None;
        }
        // A stride shorter than one element overlaps elements: invalid glTF, which the gltf
        // crate's reader panics on (found by fuzzing reduce).
        let element = info.element.width() * info.component.size();
        if info.byte_stride.is_some_and(|s| s < element) {
            return None;
        }
        let get = |b: gltf::Buffer| (b.index() == 0).then_some(bin);
        let (c, n) = (info.component, info.normalized);
        macro_rules! read {
            ($t:ty) => {
                match info.element.width() {
                    1 => Iter::<$t>::new(acc, get)
                        .map(|it| it.map(|x| dequantize(c, n, f64::from(x))).collect()),
                    2 => Iter::<[$t; 2]>::new(acc, get).map(|it| {
                        it.flat_map(|x| x.map(|y| dequantize(c, n, f64::from(y))))
                            .collect()
                    }),
                    3 => Iter::<[$t; 3]>::new(acc, get).map(|it| {
                        it.flat_map(|x| x.map(|y| dequantize(c, n, f64::from(y))))
                            .collect()
                    }),
                    4 => Iter::<[$t; 4]>::new(acc, get).map(|it| {
                        it.flat_map(|x| x.map(|y| dequantize(c, n, f64::from(y))))
                            .collect()
                    }),
                    // Only MAT4 of floats is read (inverse bind matrices); its columns have
                    // no padding.
                    16 => Iter::<[[$t; 4]; 4]>::new(acc, get).map(|it| {
                        it.flat_map(|m| m.into_iter().flatten())
                            .map(|y| dequantize(c, n, f64::from(y)))
                            .collect()
                    }),
                    _ => None,
                }
            };
        }
        match c {
            ComponentType::I8 => read!(i8),
            ComponentType::U8 => read!(u8),
            ComponentType::I16 => read!(i16),
            ComponentType::U16 => read!(u16),
            ComponentType::U32 => read!(u32),
            ComponentType::F32 => read!(f32),
        }
    }

    /// The declared `min`/`max` of a VEC3 accessor, dequantized.
    fn declared_box(&self, index: usize) -> Option<Aabb> {
        let info = self.accessors.get(index)?;
        let d = |v: &Option<Vec<f64>>| -> Option<DVec3> {
            match v.as_deref()? {
                &[x, y, z] => Some(
                    DVec3::new(x, y, z).map(|v| dequantize(info.component, info.normalized, v)),
                ),
                _ => None,
            }
        };
        Some(Aabb {
            min: d(&info.min)?,
            max: d(&info.max)?,
        })
        .filter(|b| b.min.is_finite() && b.max.is_finite())
    }

    /// The points of a VEC3 accessor, when they can be read.
    fn points(&self, bin: &[u8], index: usize) -> Option<Vec<DVec3>> {
        let v = self.read_f64(bin, index)?;
        (self.accessors[index].element.width() == 3)
            .then(|| v.chunks_exact(3).map(DVec3::from_slice).collect())
    }

    /// The box of a VEC3 accessor: from its data, else declared (`true`).
    fn points_box(&self, bin: &[u8], index: usize) -> (Option<Aabb>, bool) {
        match self.points(bin, index) {
            Some(p) => (Aabb::around(p), false),
            None => (self.declared_box(index), true),
        }
    }

    /// The range of each morph weight of a node: its default (the node's `weights`, else the
    /// mesh's, else 0) and the hull of every weights animation of the node.
    fn weight_ranges(&self, bin: &[u8], node: &gltf::Node, targets: usize) -> Vec<(f64, f64)> {
        let defaults = node
            .weights()
            .or_else(|| node.mesh().and_then(|m| m.weights()))
            .unwrap_or(&[]);
        let mut ranges: Vec<(f64, f64)> = (0..targets)
            .map(|k| {
                let w = defaults.get(k).copied().map_or(0.0, f64::from);
                (w, w)
            })
            .collect();
        let mut grow = |k: usize, w: f64| {
            if let Some(r) = ranges.get_mut(k) {
                *r = (r.0.min(w), r.1.max(w));
            }
        };
        for (a, anim) in self.animations.iter().enumerate() {
            for (c, ch) in anim.channels.iter().enumerate() {
                if ch.node != node.index() || ch.path != Path::Weights || targets == 0 {
                    continue;
                }
                let Ok(data) = self.channel_data(bin, a, c) else {
                    // Unreadable (compressed) weights: taken to reach 0 to 1.
                    for k in 0..targets {
                        grow(k, 0.0);
                        grow(k, 1.0);
                    }
                    continue;
                };
                let ChannelValues::Weights(v) = data.values else {
                    continue;
                };
                let keys: Vec<&[f64]> = v.chunks(targets).collect();
                if ch.interpolation != SamplerInterpolation::CubicSpline {
                    for key in &keys {
                        key.iter().enumerate().for_each(|(k, &w)| grow(k, w));
                    }
                    continue;
                }
                // Triples (in-tangent, value, out-tangent): the Bézier control points bound
                // the Hermite segment between two keys.
                for (i, w) in data.times.windows(2).enumerate() {
                    let td = w[1] - w[0];
                    let (Some(v0), Some(b0), Some(a1), Some(v1)) = (
                        keys.get(3 * i + 1),
                        keys.get(3 * i + 2),
                        keys.get(3 * i + 3),
                        keys.get(3 * i + 4),
                    ) else {
                        continue;
                    };
                    for k in 0..targets {
                        for p in [
                            v0[k],
                            v0[k] + b0[k] * td / 3.0,
                            v1[k] - a1[k] * td / 3.0,
                            v1[k],
                        ] {
                            grow(k, p);
                        }
                    }
                }
                if let Some(v) = keys.get(1) {
                    v.iter().enumerate().for_each(|(k, &w)| grow(k, w));
                }
            }
        }
        ranges
    }

    /// The box of a primitive's positions grown by its morph targets at the weight ranges;
    /// with whether declared bounds were used, and whether it has targets.
    fn primitive_box(
        &self,
        bin: &[u8],
        prim: &gltf::Primitive,
        ranges: &[(f64, f64)],
    ) -> (Option<Aabb>, bool, bool) {
        let Some(pos) = prim.get(&gltf::Semantic::Positions) else {
            return (None, false, false);
        };
        let (b, mut declared) = self.points_box(bin, pos.index());
        let Some(mut b) = b else {
            return (None, declared, false);
        };
        let mut morph = false;
        for (k, target) in prim.morph_targets().enumerate() {
            let Some(t) = target.positions() else {
                continue;
            };
            let (tb, d) = self.points_box(bin, t.index());
            declared |= d;
            let (lo, hi) = ranges.get(k).copied().unwrap_or((0.0, 0.0));
            let Some(tb) = tb else { continue };
            let ext = [lo * tb.min, lo * tb.max, hi * tb.min, hi * tb.max];
            let min = ext
                .iter()
                .fold(DVec3::splat(f64::INFINITY), |a, v| a.min(*v));
            let max = ext
                .iter()
                .fold(DVec3::splat(f64::NEG_INFINITY), |a, v| a.max(*v));
            b = Aabb {
                min: b.min + min,
                max: b.max + max,
            };
            morph |= lo != 0.0 || hi != 0.0;
        }
        (Some(b), declared, morph)
    }

    /// The instance transforms of `EXT_mesh_gpu_instancing`, or, when they cannot be read, a
    /// box that holds `b` under every instance (declared translations, any rotation, the
    /// largest declared scale).
    fn instanced_box(&self, bin: &[u8], node: usize, b: Aabb) -> Option<(Aabb, bool)> {
        let [t, r, s] = self.instancing.get(node).copied().flatten()?;
        let read3 = |i: Option<usize>| i.map(|i| self.points(bin, i));
        let rot = r.map(|i| {
            self.read_f64(bin, i).map(|v| {
                v.chunks_exact(4)
                    .map(|q| DQuat::from_xyzw(q[0], q[1], q[2], q[3]).normalize())
                    .collect::<Vec<_>>()
            })
        });
        let count = [t, r, s]
            .iter()
            .flatten()
            .map(|&i| self.accessors[i].count)
            .max()
            .unwrap_or(0);
        match (read3(t), rot, read3(s)) {
            (Some(None), _, _) | (_, Some(None), _) | (_, _, Some(None)) => {
                // Conservative: a sphere around the origin holds the box under any rotation.
                let radius = b.corners().iter().map(|c| c.length()).fold(0.0, f64::max);
                let smax = s
                    .and_then(|i| self.declared_box(i))
                    .map_or(1.0, |sb| sb.min.abs().max(sb.max.abs()).max_element());
                let tb = t.and_then(|i| self.declared_box(i)).unwrap_or(Aabb {
                    min: DVec3::ZERO,
                    max: DVec3::ZERO,
                });
                let r = DVec3::splat(radius * smax);
                Some((
                    Aabb {
                        min: tb.min - r,
                        max: tb.max + r,
                    },
                    true,
                ))
            }
            (tv, rv, sv) => {
                let (tv, rv, sv) = (tv.flatten(), rv.flatten(), sv.flatten());
                let boxes = (0..count).map(|k| {
                    let m = DMat4::from_scale_rotation_translation(
                        sv.as_ref()
                            .and_then(|v| v.get(k))
                            .copied()
                            .unwrap_or(DVec3::ONE),
                        rv.as_ref()
                            .and_then(|v| v.get(k))
                            .copied()
                            .unwrap_or(DQuat::IDENTITY),
                        tv.as_ref()
                            .and_then(|v| v.get(k))
                            .copied()
                            .unwrap_or(DVec3::ZERO),
                    );
                    b.transformed(&m)
                });
                Some((boxes.reduce(|a, c| a.union(&c))?, false))
            }
        }
    }

    /// A node's world transform at rest, from the document's hierarchy.
    fn rest_world(&self, node: usize) -> DMat4 {
        let local = |n: &gltf::Node| {
            DMat4::from_cols_array_2d(&n.transform().matrix().map(|c| c.map(f64::from)))
        };
        let Some(mut n) = self.gltf.nodes().nth(node) else {
            return DMat4::IDENTITY;
        };
        let mut m = local(&n);
        for _ in 0..self.gltf.nodes().len() {
            let Some(p) = self
                .gltf
                .nodes()
                .find(|p| p.children().any(|c| c.index() == n.index()))
            else {
                break;
            };
            m = local(&p) * m;
            n = p;
        }
        m
    }

    /// The geometry of every node (see the module's documentation).
    pub(super) fn geometry(&self, bin: &[u8]) -> Vec<NodeGeometry> {
        let mut out: Vec<NodeGeometry> = vec![NodeGeometry::default(); self.gltf.nodes().len()];
        for node in self.gltf.nodes() {
            let Some(mesh) = node.mesh() else { continue };
            let targets = mesh
                .primitives()
                .map(|p| p.morph_targets().len())
                .max()
                .unwrap_or(0);
            let ranges = self.weight_ranges(bin, &node, targets);
            let mut b: Option<Aabb> = None;
            let mut bound = Bound {
                mesh: true,
                ..Bound::default()
            };
            for prim in mesh.primitives() {
                let (pb, declared, morph) = self.primitive_box(bin, &prim, &ranges);
                b = union(b, pb);
                bound.declared |= declared;
                bound.morph |= morph;
            }
            let i = node.index();
            if let Some(skin) = node.skin() {
                out[i].skinned_mesh = true;
                out[i].skeleton_root = skeleton_root(&skin);
                self.skin_boxes(bin, &node, &skin, &ranges, &mut out);
                continue;
            }
            if let (Some(mb), true) = (b, self.instancing.get(i).is_some_and(Option::is_some))
                && let Some((ib, declared)) = self.instanced_box(bin, i, mb)
            {
                b = Some(ib);
                bound.instanced = true;
                bound.declared |= declared;
            }
            out[i].mesh_box = union(out[i].mesh_box, b);
            out[i].bound = out[i].bound.union(bound);
        }
        out
    }

    /// Adds, to each joint of `skin`, the box of `IBM_j p` over the vertices of `node`'s mesh
    /// that it influences.
    fn skin_boxes(
        &self,
        bin: &[u8],
        node: &gltf::Node,
        skin: &gltf::Skin,
        ranges: &[(f64, f64)],
        out: &mut [NodeGeometry],
    ) {
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        let ibms: Vec<DMat4> = match skin.inverse_bind_matrices() {
            None => vec![DMat4::IDENTITY; joints.len()],
            Some(a) => match self.read_f64(bin, a.index()) {
                Some(v) if v.len() >= 16 * joints.len() => v
                    .chunks_exact(16)
                    .map(|m| DMat4::from_cols_slice(m))
                    .collect(),
                // Unreadable inverse bind matrices: the rest pose is taken as the bind pose
                // (each matrix the inverse of its joint's world transform at rest), and the
                // bound is marked as conservative.
                _ => {
                    out_conservative(out, &joints);
                    joints
                        .iter()
                        .map(|&j| self.rest_world(j).inverse())
                        .collect()
                }
            },
        };
        let Some(mesh) = node.mesh() else { return };
        let mut per_joint: Vec<Option<Aabb>> = vec![None; joints.len()];
        let mut conservative = false;
        for prim in mesh.primitives() {
            let (pb, _, _) = self.primitive_box(bin, &prim, ranges);
            let Some(pb) = pb else { continue };
            // The morph growth of this primitive, added to every vertex.
            let pos = prim.get(&gltf::Semantic::Positions).map(|a| a.index());
            let data = pos.and_then(|p| self.points(bin, p));
            let grow = match (
                data.as_deref()
                    .and_then(|d| Aabb::around(d.iter().copied())),
                pb,
            ) {
                (Some(raw), pb) => (pb.min - raw.min, pb.max - raw.max),
                (None, _) => (DVec3::ZERO, DVec3::ZERO),
            };
            let influences =
                data.and_then(|d| self.influences(bin, &prim, d.len()).map(|i| (d, i)));
            match influences {
                Some((points, inf)) => {
                    for (p, list) in points.iter().zip(&inf) {
                        let vb = Aabb {
                            min: *p + grow.0,
                            max: *p + grow.1,
                        };
                        for &j in list {
                            if let Some(slot) = per_joint.get_mut(j) {
                                *slot = union(*slot, Some(vb));
                            }
                        }
                    }
                }
                None => {
                    conservative = true;
                    for slot in per_joint.iter_mut() {
                        *slot = union(*slot, Some(pb));
                    }
                }
            }
        }
        for (j, b) in per_joint.into_iter().enumerate() {
            let (Some(b), Some(&joint), Some(ibm)) = (b, joints.get(j), ibms.get(j)) else {
                continue;
            };
            let jb = b.transformed(ibm);
            let g = &mut out[joint];
            g.mesh_box = union(g.mesh_box, Some(jb));
            g.bound = g.bound.union(Bound {
                skinned: !conservative,
                skinned_conservative: conservative,
                ..Bound::default()
            });
        }
    }

    /// For each vertex, the joint slots with a positive weight (every `JOINTS_n` and
    /// `WEIGHTS_n` set); `None` when a set cannot be read.
    fn influences(
        &self,
        bin: &[u8],
        prim: &gltf::Primitive,
        count: usize,
    ) -> Option<Vec<Vec<usize>>> {
        let mut out = vec![Vec::new(); count];
        for set in 0.. {
            let (Some(j), Some(w)) = (
                prim.get(&gltf::Semantic::Joints(set)),
                prim.get(&gltf::Semantic::Weights(set)),
            ) else {
                break;
            };
            let jv = self.read_f64(bin, j.index())?;
            let wv = self.read_f64(bin, w.index())?;
            if jv.len() < 4 * count || wv.len() < 4 * count {
                return None;
            }
            for (v, list) in out.iter_mut().enumerate() {
                for k in 0..4 {
                    if wv[4 * v + k] > 0.0 {
                        // Joint indices are non-negative integers read exactly from u8/u16.
                        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                        list.push(jv[4 * v + k] as usize);
                    }
                }
            }
        }
        Some(out)
    }
}

/// Marks the joints' boxes as conservative.
fn out_conservative(out: &mut [NodeGeometry], joints: &[usize]) {
    for &j in joints {
        if let Some(g) = out.get_mut(j) {
            g.bound.skinned_conservative = true;
        }
    }
}

/// The root joint of a skeleton: the skin's `skeleton`, else the first joint that no other
/// joint of the skin is an ancestor of.
fn skeleton_root(skin: &gltf::Skin) -> Option<usize> {
    if let Some(s) = skin.skeleton() {
        return Some(s.index());
    }
    let joints: Vec<gltf::Node> = skin.joints().collect();
    let is_child = |n: usize| joints.iter().any(|j| j.children().any(|c| c.index() == n));
    joints.iter().map(|j| j.index()).find(|&j| !is_child(j))
}
