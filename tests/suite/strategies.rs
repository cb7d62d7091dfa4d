//! Random motions for property tests, and pose comparisons that do not depend on the
//! quaternion sign. Shared by the suite (through `common`) and by the crate's unit tests
//! (`src/lib.rs` includes this file, naming the crate `ratmotion` to itself), so it uses only
//! the crate's public surface.
#![allow(dead_code)]

use glam::{DQuat, DVec3};
use proptest::prelude::*;
use ratmotion::{BSplineMotion, BezierMotion, Dual, InterpolatingMotion, Key, Pose};

/// Corners of a box of half-size 2 around (1, -0.5, 0.25): points at which poses are compared.
pub fn probe_points() -> Vec<DVec3> {
    let mut v = Vec::new();
    for &x in &[-1.0, 3.0] {
        for &y in &[-2.5, 1.5] {
            for &z in &[-1.75, 2.25] {
                v.push(DVec3::new(x, y, z));
            }
        }
    }
    v
}

/// The largest distance between the images of the probe points under two poses.
pub fn pose_distance(a: &Pose, b: &Pose) -> f64 {
    probe_points()
        .into_iter()
        .map(|p| a.transform_point(p).distance(b.transform_point(p)))
        .fold(0.0, f64::max)
}

/// A random unit quaternion from an axis and an angle (up to a full turn).
pub fn rotation() -> impl Strategy<Value = DQuat> {
    (
        -1.0..1.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        -std::f64::consts::PI..std::f64::consts::PI,
    )
        .prop_filter("axis away from zero", |(x, y, z, _)| {
            x * x + y * y + z * z > 0.01
        })
        .prop_map(|(x, y, z, a)| DQuat::from_axis_angle(DVec3::new(x, y, z).normalize(), a))
}

/// A random pose with translations in [-10, 10]^3.
pub fn pose() -> impl Strategy<Value = Pose> {
    (rotation(), -10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64)
        .prop_map(|(r, x, y, z)| Pose::new(r, DVec3::new(x, y, z)))
}

/// A random dual weight: positive real part in [0.3, 3], dual part in [-3, 3].
pub fn weight() -> impl Strategy<Value = Dual> {
    (0.3..3.0f64, -3.0..3.0f64).prop_map(|(w, w0)| Dual::new(w, w0))
}

/// Poses with consecutive rotations on the short way round (as the spec's default rule).
pub fn short_way(mut poses: Vec<Pose>) -> Vec<Pose> {
    for i in 1..poses.len() {
        if poses[i].rotation.dot(poses[i - 1].rotation) < 0.0 {
            poses[i].rotation = -poses[i].rotation;
        }
    }
    poses
}

/// A random clamped knot vector on [a, b] for `controls` controls of degree `p`, with interior
/// knots drawn from a small grid so that repeats (up to multiplicity `p`) occur.
pub fn knots(p: usize, controls: usize, a: f64, b: f64, picks: &[u32]) -> Vec<f64> {
    let interior = controls - p - 1;
    let mut inner: Vec<f64> = (0..interior)
        .map(|i| a + (b - a) * f64::from(1 + picks[i % picks.len()] % 7) / 8.0)
        .collect();
    inner.sort_by(f64::total_cmp);
    // Cap multiplicity at p.
    let mut capped: Vec<f64> = Vec::new();
    for k in inner {
        let mult = capped.iter().filter(|&&c| c == k).count();
        if mult < p {
            capped.push(k);
        }
    }
    // Refill to the needed count with distinct midpoints.
    let mut extra = 0;
    while capped.len() < interior {
        extra += 1;
        let k = a + (b - a) * (extra as f64 * 0.123_456_7).fract().clamp(0.01, 0.99);
        if capped.iter().filter(|&&c| c == k).count() < p {
            capped.push(k);
        }
        capped.sort_by(f64::total_cmp);
    }
    let mut v = vec![a; p + 1];
    v.extend(capped);
    v.extend(std::iter::repeat_n(b, p + 1));
    v
}

/// A random Bézier motion of degree 1 to 6 with dual weights.
pub fn bezier() -> impl Strategy<Value = BezierMotion> {
    (1usize..=6)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(pose(), n + 1),
                prop::collection::vec(weight(), n + 1),
                0.5..5.0f64,
            )
        })
        .prop_filter_map("non-degenerate", |(poses, weights, d)| {
            BezierMotion::try_new(short_way(poses), weights, d).ok()
        })
}

/// A B-spline motion together with the knot vector and duration it was built from.
pub fn bspline() -> impl Strategy<Value = (BSplineMotion, Vec<f64>, f64)> {
    (1usize..=4, 0usize..=5)
        .prop_flat_map(|(p, extra)| {
            let m = p + 1 + extra;
            (
                Just(p),
                prop::collection::vec(pose(), m),
                prop::collection::vec(weight(), m),
                prop::collection::vec(any::<u32>(), 1..6),
                -2.0..2.0f64,
                0.5..4.0f64,
                0.5..5.0f64,
            )
        })
        .prop_filter_map(
            "non-degenerate",
            |(p, poses, weights, picks, a, len, duration)| {
                let k = knots(p, poses.len(), a, a + len, &picks);
                let poses = short_way(poses);
                BSplineMotion::try_new(&poses, &weights, p, &k, duration)
                    .ok()
                    .map(|m| (m, k, duration))
            },
        )
}

pub fn interpolating() -> impl Strategy<Value = InterpolatingMotion> {
    (2usize..=8, 1usize..=4)
        .prop_flat_map(|(m, p)| {
            (
                prop::collection::vec(pose(), m),
                prop::collection::vec(weight(), m),
                prop::collection::vec(0.2..2.0f64, m),
                -3.0..3.0f64,
                Just(p),
            )
        })
        .prop_filter_map("non-degenerate", |(poses, weights, gaps, t0, p)| {
            let mut t = t0;
            let keys = short_way(poses)
                .into_iter()
                .zip(weights)
                .zip(gaps)
                .map(|((pose, weight), gap)| {
                    let key = Key {
                        time: t,
                        pose,
                        weight,
                    };
                    t += gap;
                    key
                })
                .collect();
            InterpolatingMotion::try_new(keys, p).ok()
        })
}
