//! A chain of a scene's nodes as one motion of the points drawn with its last node: the
//! product of the nodes' local transforms, root first, each a fixed matrix or a played
//! translation, rotation and scale, so that the certificate bounds the world positions
//! themselves rather than adding up what each node alone moves them by (docs/bound.md, "Along
//! chains"). Errors of several nodes that point different ways then add up as vectors do.
//!
//! The point `y` of the last node's frame is at `y_{k-1} = L_k y_k + t_k` in the frame of
//! node `k`'s parent, with `L_k = R_k S_k` (rotation times scale). Over an interval where every
//! node is smooth, with `|L_k| <= n0`, `|L_k'| <= n1`, `|L_k''| <= n2` (operator norms: `|R'|`
//! is the angular velocity's length, `|S|` the largest scale component) and bounds `r`, `v`,
//! `a` of `|y_k|`, `|y_k'|`, `|y_k''|`:
//!
//! ```text
//! |y_{k-1}|   <= n0 r + |t_k|
//! |y_{k-1}'|  <= n1 r + n0 v + |t_k'|
//! |y_{k-1}''| <= n2 r + 2 n1 v + n0 a + |t_k''|
//! ```
//!
//! from the last node up (`r = |y|`, `v = a = 0` there): [`ChainPath`]'s acceleration bound.
//! Keys off unit norm (and a rotation held off it, as a node's own may be written) move a
//! point by at most a fraction of `|S_k y_k|` at node `k` ([`super::slerp_excess`]), carried
//! up the same way. A node no channel moves is its matrix as players make it from what is
//! written.

use glam::{DMat3, DMat4, DVec3};

use super::{cross_matrix, slerp_excess, Frame, MovingFrame, PlayedPath, RigidPath};
use crate::motion::Side;
use crate::scene::max_stretch;

/// How often an interval of a chain is halved at most. Its intervals lie between the breaks of
/// every node on it, and its acceleration bound adds both plays' whole accelerations: where two
/// plays deviate far less than they move, halving on toward the samples would go on and on
/// (a fuzzed rig took 4 times as long as with the per-node bounds alone), for a bound that the
/// per-node one, already far below the tolerance there, does not need.
const CHAIN_HALVINGS: u32 = 4;

/// One node of a chain.
pub(crate) enum Link {
    /// A node no channel moves: its local matrix, and the fraction of a point's distance (in
    /// the node's frame) that a player may put it elsewhere where its rotation is written off
    /// unit length ([`super::slerp_excess`] of it times its largest scale; 0 for a matrix).
    Fixed(DMat4, f64),
    /// A node played: its translation and rotation, and its scale.
    Moving { path: PlayedPath, scale: Scale },
}

/// A moving node's scale.
pub(crate) enum Scale {
    /// Its rest value.
    Rest(DVec3),
    /// Played: the translation of this path is the scale (its rotation is not used).
    Played(PlayedPath),
}

/// The chain's links, root first; the points are in the last one's frame.
pub(crate) struct ChainPath {
    links: Vec<Link>,
    domain: (f64, f64),
}

/// `m` times the diagonal matrix of `s`.
fn scaled(m: DMat3, s: DVec3) -> DMat3 {
    DMat3::from_cols(m.x_axis * s.x, m.y_axis * s.y, m.z_axis * s.z)
}

/// Bounds over an interval of a link's `|L|`, `|L'|`, `|L''|`, `|t|`, `|t'|`, `|t''|`, and the
/// fraction of `|y|` (the point in its frame) its rotation's norm may move the point by: of
/// `|S y|`, times the largest scale.
struct LinkBounds {
    n: [f64; 3],
    t: [f64; 3],
    excess: f64,
}

impl Link {
    /// `(L, t, L', t')` at `t`.
    fn local(&self, time: f64, side: Side) -> (DMat3, DVec3, DMat3, DVec3) {
        match self {
            Link::Fixed(m, _) => (
                DMat3::from_mat4(*m),
                m.w_axis.truncate(),
                DMat3::ZERO,
                DVec3::ZERO,
            ),
            Link::Moving { path, scale } => {
                let x = path.state(time, side);
                let r = DMat3::from_quat(x.rotation);
                let (s, ds) = match scale {
                    Scale::Rest(s) => (*s, DVec3::ZERO),
                    Scale::Played(p) => {
                        let y = p.state(time, side);
                        (y.translation, y.velocity)
                    }
                };
                let l = scaled(r, s);
                let dl = cross_matrix(x.angular_velocity) * l + scaled(r, ds);
                (l, x.translation, dl, x.velocity)
            }
        }
    }

    /// `(L, t)` at `t`.
    fn placement(&self, time: f64, side: Side) -> (DMat3, DVec3) {
        match self {
            Link::Fixed(m, _) => (DMat3::from_mat4(*m), m.w_axis.truncate()),
            Link::Moving { path, scale } => {
                let (q, t) = path.pose(time, side);
                let s = match scale {
                    Scale::Rest(s) => *s,
                    Scale::Played(p) => p.pose(time, side).1,
                };
                (scaled(DMat3::from_quat(q), s), t)
            }
        }
    }

    fn bounds(&self, a: f64, b: f64) -> LinkBounds {
        match self {
            Link::Fixed(m, excess) => LinkBounds {
                n: [max_stretch(m), 0.0, 0.0],
                t: [m.w_axis.truncate().length(), 0.0, 0.0],
                excess: *excess,
            },
            Link::Moving { path, scale } => {
                let p = path.piece_bounds(a, b);
                let (s0, s1, s2) = match scale {
                    Scale::Rest(s) => (s.abs().max_element(), 0.0, 0.0),
                    Scale::Played(q) => {
                        let c = q.piece_bounds(a, b).translation;
                        (
                            c.value.max_element(),
                            c.rate.max_element(),
                            c.accel.max_element(),
                        )
                    }
                };
                let (w, q) = (p.turn_rate, p.turn_accel);
                let t = p.translation;
                LinkBounds {
                    n: [s0, w * s0 + s1, q * s0 + 2.0 * w * s1 + s2],
                    t: [t.value.length(), t.rate.length(), t.accel.length()],
                    // A rotation held off unit length is drawn as written, too.
                    excess: s0
                        * (path.norm_excess(a, b)
                            + path.held_rotation(a, b).map_or(0.0, |q| {
                                let q = glam::DVec4::from(q);
                                slerp_excess(q, q)
                            })),
                }
            }
        }
    }

    fn breaks(&self, a: f64, b: f64) -> Vec<f64> {
        match self {
            Link::Fixed(..) => Vec::new(),
            Link::Moving { path, scale } => {
                let mut out = path.breaks(a, b);
                if let Scale::Played(p) = scale {
                    out.extend(p.breaks(a, b));
                }
                out
            }
        }
    }
}

impl ChainPath {
    /// The chain of `links`, root first, at least one of them moving, all played over one span
    /// (their domains are intersected: a link that stopped early would hold the whole chain).
    pub(crate) fn new(links: Vec<Link>) -> ChainPath {
        let domain = links
            .iter()
            .filter_map(|l| match l {
                Link::Fixed(..) => None,
                Link::Moving { path, .. } => Some(path.domain()),
            })
            .fold((f64::NEG_INFINITY, f64::INFINITY), |d, x| {
                (d.0.max(x.0), d.1.min(x.1))
            });
        ChainPath { links, domain }
    }
}

impl MovingFrame for ChainPath {
    fn frame(&self, t: f64, side: Side) -> Frame {
        let mut f = Frame {
            m: DMat3::IDENTITY,
            d: DVec3::ZERO,
            n: DMat3::ZERO,
            v: DVec3::ZERO,
        };
        for link in &self.links {
            let (l, tr, dl, dt) = link.local(t, side);
            f = Frame {
                m: f.m * l,
                d: f.m * tr + f.d,
                n: f.n * l + f.m * dl,
                v: f.n * tr + f.m * dt + f.v,
            };
        }
        f
    }

    fn placement(&self, t: f64, side: Side) -> (DMat3, DVec3) {
        let (mut m, mut d) = (DMat3::IDENTITY, DVec3::ZERO);
        for link in &self.links {
            let (l, tr) = link.placement(t, side);
            d = m * tr + d;
            m *= l;
        }
        (m, d)
    }

    fn breaks(&self, a: f64, b: f64) -> Vec<f64> {
        let mut out: Vec<f64> = self.links.iter().flat_map(|l| l.breaks(a, b)).collect();
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    fn domain(&self) -> (f64, f64) {
        self.domain
    }

    fn accel_bound(&self, a: f64, b: f64, y: DVec3) -> f64 {
        self.accel_bounds(a, b, &[y])[0]
    }

    fn accel_bounds(&self, a: f64, b: f64, points: &[DVec3]) -> Vec<f64> {
        let links: Vec<LinkBounds> = self.links.iter().rev().map(|l| l.bounds(a, b)).collect();
        points
            .iter()
            .map(|y| {
                let (mut r, mut v, mut acc) = (y.length(), 0.0, 0.0);
                for LinkBounds { n, t, .. } in &links {
                    acc = n[2] * r + 2.0 * n[1] * v + n[0] * acc + t[2];
                    v = n[1] * r + n[0] * v + t[1];
                    r = n[0] * r + t[0];
                }
                acc
            })
            .collect()
    }

    fn halvings(&self) -> u32 {
        CHAIN_HALVINGS
    }

    fn norm_excess(&self, a: f64, b: f64, far: f64) -> f64 {
        let (mut r, mut e) = (far, 0.0);
        for link in self.links.iter().rev() {
            // The player's matrix stretches by up to `|L|` and the excess more.
            let LinkBounds { n, t, excess } = link.bounds(a, b);
            e = (n[0] + excess) * e + excess * r;
            r = n[0] * r + t[0];
        }
        if e == 0.0 {
            0.0
        } else if far > 0.0 {
            e / far
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    //! The chain's frame against the product of its nodes' matrices made by glam from their
    //! translation, rotation and scale, its rate against a finite difference of that product,
    //! and its acceleration bound against a second difference; its certified bound against
    //! the world positions at dense times.

    use glam::{DMat4, DQuat, DVec3};
    use proptest::prelude::*;

    use super::{ChainPath, Link, Scale};
    use crate::bound::channels::{channel_path, LinearRotation, Sampling, Track};
    use crate::bound::{certify_frames, MovingFrame, PlayedPath, TIGHT};
    use crate::motion::Side;

    /// A node's keys: times, translations, rotations, scales (LINEAR, or CUBICSPLINE without
    /// tangents' freedom: the tests' tangents are zero).
    #[derive(Clone, Debug)]
    struct Keys {
        times: Vec<f64>,
        t: Vec<DVec3>,
        r: Vec<DQuat>,
        s: Option<Vec<DVec3>>,
    }

    fn path(k: &Keys, span: (f64, f64)) -> PlayedPath {
        let t = Track {
            sampling: Sampling::Linear,
            times: &k.times,
            values: &k.t,
        };
        let r = Track {
            sampling: Sampling::Linear,
            times: &k.times,
            values: &k.r,
        };
        channel_path(
            Some(&t),
            Some(&r),
            (DVec3::ZERO, DQuat::IDENTITY),
            LinearRotation::Slerp,
            span,
        )
    }

    fn chain(keys: &[Keys], fixed: &DMat4, span: (f64, f64)) -> ChainPath {
        let mut links = vec![Link::Fixed(*fixed, 0.0)];
        for k in keys {
            let scale = match &k.s {
                None => Scale::Rest(DVec3::ONE),
                Some(s) => {
                    let track = Track {
                        sampling: Sampling::Linear,
                        times: &k.times,
                        values: s,
                    };
                    Scale::Played(channel_path(
                        Some(&track),
                        None,
                        (DVec3::ONE, DQuat::IDENTITY),
                        LinearRotation::Slerp,
                        span,
                    ))
                }
            };
            links.push(Link::Moving {
                path: path(k, span),
                scale,
            });
        }
        ChainPath::new(links)
    }

    /// The glTF specification's slerp on the short arc, written here.
    fn slerp(q0: DQuat, q1: DQuat, u: f64) -> DQuat {
        let d = q0.dot(q1);
        let (q1, d) = if d < 0.0 { (-q1, -d) } else { (q1, d) };
        let a = d.min(1.0).acos();
        if a < 1e-9 {
            return q0;
        }
        let (w0, w1) = ((a * (1.0 - u)).sin() / a.sin(), (a * u).sin() / a.sin());
        DQuat::from_vec4(glam::DVec4::from(q0) * w0 + glam::DVec4::from(q1) * w1)
    }

    /// The world matrix at `t`: each node's keys played by the specification's rules (lerp,
    /// slerp), its matrix made by glam, and the matrices multiplied.
    fn world(keys: &[Keys], fixed: &DMat4, _span: (f64, f64), t: f64) -> DMat4 {
        let mut m = *fixed;
        for k in keys {
            let i = k
                .times
                .partition_point(|&x| x <= t)
                .clamp(1, k.times.len() - 1)
                - 1;
            let u = ((t - k.times[i]) / (k.times[i + 1] - k.times[i])).clamp(0.0, 1.0);
            let s = k.s.as_ref().map_or(DVec3::ONE, |s| s[i].lerp(s[i + 1], u));
            let (q, d) = (slerp(k.r[i], k.r[i + 1], u), k.t[i].lerp(k.t[i + 1], u));
            m *= DMat4::from_scale_rotation_translation(s, q, d);
        }
        m
    }

    fn rotation() -> impl Strategy<Value = DQuat> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.5..1.5f64)
            .prop_filter("an axis", |(x, y, z, _)| x * x + y * y + z * z > 0.01)
            .prop_map(|(x, y, z, a)| DQuat::from_axis_angle(DVec3::new(x, y, z).normalize(), a))
    }

    fn vec3(r: f64) -> impl Strategy<Value = DVec3> {
        (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// A node keyed at 4 times over [0, 1]: translations within 1, rotations, and sometimes
    /// scales in [0.5, 1.5].
    fn node() -> impl Strategy<Value = Keys> {
        (
            prop::collection::vec(vec3(1.0), 4),
            prop::collection::vec(rotation(), 4),
            prop::option::of(prop::collection::vec(
                vec3(0.5).prop_map(|v| v + DVec3::ONE),
                4,
            )),
            (0.1..0.4f64, 0.1..0.4f64),
        )
            .prop_map(|(t, r, s, (g1, g2))| Keys {
                times: vec![0.0, g1, g1 + g2, 1.0],
                t,
                r,
                s,
            })
    }

    fn fixed() -> impl Strategy<Value = DMat4> {
        (rotation(), vec3(2.0), 0.5..2.0f64)
            .prop_map(|(q, t, s)| DMat4::from_scale_rotation_translation(DVec3::splat(s), q, t))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        #[test]
        fn a_chain_moves_points_as_the_product_of_its_nodes_matrices(
            keys in prop::collection::vec(node(), 1..=4),
            fixed in fixed(),
            y in vec3(1.0),
            t in 0.01..0.99f64,
        ) {
            let span = (0.0, 1.0);
            let c = chain(&keys, &fixed, span);
            let f = c.frame(t, Side::After);
            let at = |t: f64| world(&keys, &fixed, span, t).transform_point3(y);
            let x = f.m * y + f.d;
            prop_assert!(x.distance(at(t)) <= 1e-9 * (1.0 + x.length()), "{x} {}", at(t));
            let (m, d) = c.placement(t, Side::After);
            prop_assert!((m * y + d).distance(x) <= 1e-9 * (1.0 + x.length()));
            // The rate against a central difference, away from the keys (where it jumps).
            let h = 1e-6;
            let near_key = keys.iter().any(|k| k.times.iter().any(|&s| (s - t).abs() < 2.0 * h));
            if !near_key {
                let fd = (at(t + h) - at(t - h)) / (2.0 * h);
                let v = f.n * y + f.v;
                prop_assert!(v.distance(fd) <= 1e-4 * (1.0 + v.length()), "{v} {fd}");
            }
        }

        #[test]
        fn a_chain_s_acceleration_is_within_its_bound(
            keys in prop::collection::vec(node(), 1..=4),
            fixed in fixed(),
            y in vec3(1.0),
            piece in 0usize..3,
            u in 0.1..0.9f64,
        ) {
            let span = (0.0, 1.0);
            let c = chain(&keys, &fixed, span);
            // An interval inside one piece of every node: between two consecutive breaks.
            let mut cuts = vec![0.0];
            cuts.extend(c.breaks(0.0, 1.0));
            cuts.push(1.0);
            let i = piece.min(cuts.len() - 2);
            let (a, b) = (cuts[i], cuts[i + 1]);
            let bound = c.accel_bound(a, b, y);
            // A second difference over a step far below the interval's rounding is noise: the
            // breaks of two nodes can be a hair apart.
            prop_assume!(b - a > 1e-3);
            let h = 1e-5;
            let t = a + (b - a) * u;
            let at = |t: f64| world(&keys, &fixed, span, t).transform_point3(y);
            let second = (at(t + h) - 2.0 * at(t) + at(t - h)) / (h * h);
            prop_assert!(second.length() <= bound * (1.0 + 1e-3) + 1e-3, "{} > {bound}", second.length());
        }

        #[test]
        fn a_chain_s_certified_bound_holds_at_dense_times(
            a_keys in prop::collection::vec(node(), 2..=4),
            nudge in prop::collection::vec(vec3(0.02), 16),
            turn in prop::collection::vec(rotation(), 16),
            fixed in fixed(),
        ) {
            // The second play: the first one's keys each moved a little (translations by up
            // to 0.02, rotations by a hundredth of a random turn).
            let span = (0.0, 1.0);
            let b_keys: Vec<Keys> = a_keys
                .iter()
                .enumerate()
                .map(|(i, k)| Keys {
                    t: k.t.iter().enumerate().map(|(j, &t)| t + nudge[(4 * i + j) % 16]).collect(),
                    r: k.r.iter().enumerate().map(|(j, &r)| {
                        DQuat::IDENTITY.slerp(turn[(4 * i + j) % 16], 0.01) * r
                    }).collect(),
                    ..k.clone()
                })
                .collect();
            let (ca, cb) = (chain(&a_keys, &fixed, span), chain(&b_keys, &fixed, span));
            let corners: Vec<DVec3> = (0..8)
                .map(|i| {
                    let s = |bit: usize| if i & bit == 0 { -0.3 } else { 0.4 };
                    DVec3::new(s(1), s(2), s(4))
                })
                .collect();
            let (c, _) = certify_frames(&ca, &cb, span, &corners, (0.0, TIGHT), f64::INFINITY);
            for j in 0..=4000 {
                let t = j as f64 / 4000.0;
                let (wa, wb) = (world(&a_keys, &fixed, span, t), world(&b_keys, &fixed, span, t));
                for &p in &corners {
                    let e = wa.transform_point3(p).distance(wb.transform_point3(p));
                    prop_assert!(e <= c.bound * (1.0 + 1e-9) + 1e-12, "at {t}: {e} > {}", c.bound);
                }
            }
            prop_assert!(c.bound <= 1.5 * c.sampled.max(1e-9), "{} against {}", c.bound, c.sampled);
        }
    }
}
