//! The exact rational motion as a [`RigidPath`]: its states from the motion itself, its
//! acceleration bounds from the Bernstein coefficients of each point's trajectory (the control
//! matrices `H_k` applied to the point give a rational Bézier curve of degree `2n`, restricted
//! to the interval by de Casteljau's algorithm).

use glam::{DQuat, DVec3, DVec4};

use super::{RigidPath, RigidState};
use crate::math::bernstein;
use crate::motion::{control_matrices, Motion, Side};

/// How often an interval is halved when the weight's coefficients are not all positive.
const MAX_SPLITS: u32 = 8;

/// A motion as a [`RigidPath`].
pub struct ExactPath<'a> {
    motion: &'a (dyn Motion + Sync),
    /// The control matrices of each piece, `(start, end, H_k)`.
    pieces: Vec<(f64, f64, Vec<glam::DMat4>)>,
}

impl<'a> ExactPath<'a> {
    /// The path of `motion`.
    pub fn new(motion: &'a (dyn Motion + Sync)) -> ExactPath<'a> {
        let pieces = motion
            .curve()
            .pieces()
            .iter()
            .map(|p| (p.start, p.end, control_matrices(&p.controls)))
            .collect();
        ExactPath { motion, pieces }
    }
}

impl RigidPath for ExactPath<'_> {
    fn state(&self, t: f64, side: Side) -> RigidState {
        let (pose, d) = self.motion.pose_deriv(t, side);
        let dq = DQuat::from_vec4(d.rotation);
        let w = dq * pose.rotation.conjugate();
        RigidState {
            rotation: pose.rotation,
            translation: pose.translation,
            angular_velocity: 2.0 * DVec3::new(w.x, w.y, w.z),
            velocity: d.translation,
        }
    }

    /// The pose alone, from the piece's value (no derivative): what key placement samples.
    fn pose(&self, t: f64, side: Side) -> (DQuat, DVec3) {
        let curve = self.motion.curve();
        let piece = &curve.pieces()[curve.piece_index(t, side)];
        let pose = piece.value(t).to_pose_unchecked();
        (pose.rotation, pose.translation)
    }

    fn domain(&self) -> (f64, f64) {
        self.motion.curve().domain()
    }

    fn breaks(&self, a: f64, b: f64) -> Vec<f64> {
        // The pieces are in time order: the starts strictly inside `(a, b)` by bisection (a
        // spline of 10,000 spans is certified at some 60,000 segments).
        let lo = self.pieces.partition_point(|p| p.0 <= a);
        let hi = self.pieces.partition_point(|p| p.0 < b).max(lo);
        super::starts_inside(self.pieces[lo..hi].iter().map(|p| p.0), a, b)
    }

    fn accel_bound(&self, a: f64, b: f64, y: DVec3) -> f64 {
        let mid = 0.5 * (a + b);
        // The first piece holding `mid` (pieces meet end to end), else the last.
        let i = self.pieces.partition_point(|p| p.1 < mid);
        let Some((start, end, mats)) = self
            .pieces
            .get(i)
            .filter(|p| mid >= p.0)
            .or(self.pieces.last())
        else {
            return f64::INFINITY;
        };
        let len = end - start;
        let (ua, ub) = (
            ((a - start) / len).clamp(0.0, 1.0),
            ((b - start) / len).clamp(0.0, 1.0),
        );
        let points: Vec<DVec4> = mats.iter().map(|h| *h * y.extend(1.0)).collect();
        let sub = restrict(&points, ua, ub);
        let dt = b - a;
        if dt <= 0.0 {
            return 0.0;
        }
        second_derivative_bound(&sub, MAX_SPLITS) / (dt * dt)
    }
}

/// The Bézier form of `p` on `[ua, ub]`, reparameterized to `[0, 1]`.
pub(super) fn restrict<T: bernstein::Vector>(p: &[T], ua: f64, ub: f64) -> Vec<T> {
    if ub <= 0.0 {
        return vec![p[0]; p.len()];
    }
    let (left, _) = bernstein::subdivide(p, ub);
    let (_, right) = bernstein::subdivide(&left, ua / ub);
    right
}

fn max_norm(v: impl Iterator<Item = DVec3>) -> f64 {
    v.map(DVec3::length).fold(0.0, f64::max)
}

/// An upper bound on `|x''(v)|`, `v` in `[0, 1]`, for the rational curve `x = P / w` with
/// homogeneous control points `c_k = (P_k, w_k)`. With the origin moved to the curve's middle
/// (so that `|x|` is small), `x' = (P' - w' x) / w` and `x'' = (P'' - 2 w' x' - w'' x) / w`,
/// each term bounded by the convex hull of its Bernstein coefficients and `w >= min_k w_k`.
fn second_derivative_bound(c: &[DVec4], splits: u32) -> f64 {
    let m = c.len() - 1;
    if m < 1 {
        return 0.0;
    }
    let w_min = c.iter().map(|p| p.w).fold(f64::INFINITY, f64::min);
    if w_min <= 0.0 || !w_min.is_finite() {
        if splits == 0 {
            return f64::INFINITY;
        }
        // On each half, `v = v' / 2`: derivatives in `v` are twice those in `v'`.
        let (l, r) = bernstein::subdivide(c, 0.5);
        return 4.0
            * second_derivative_bound(&l, splits - 1).max(second_derivative_bound(&r, splits - 1));
    }
    let centre = bernstein::eval(c, 0.5);
    let x0 = centre.truncate() / centre.w;
    let p: Vec<DVec3> = c.iter().map(|q| q.truncate() - x0 * q.w).collect();
    let w: Vec<f64> = c.iter().map(|q| q.w).collect();
    let mf = m as f64;
    let p0 = max_norm(p.iter().copied());
    let p1 = mf * max_norm(p.windows(2).map(|s| s[1] - s[0]));
    let w1 = mf
        * w.windows(2)
            .map(|s| (s[1] - s[0]).abs())
            .fold(0.0, f64::max);
    let (p2, w2) = if m >= 2 {
        let k = mf * (mf - 1.0);
        (
            k * max_norm(p.windows(3).map(|s| s[2] - 2.0 * s[1] + s[0])),
            k * w
                .windows(3)
                .map(|s| (s[2] - 2.0 * s[1] + s[0]).abs())
                .fold(0.0, f64::max),
        )
    } else {
        (0.0, 0.0)
    };
    let x = p0 / w_min;
    let x1 = (p1 + w1 * x) / w_min;
    (p2 + 2.0 * w1 * x1 + w2 * x) / w_min
}
