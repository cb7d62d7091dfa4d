//! The certified bound against the deviation sampled 10,000 times per
//! segment with a playback written here from the glTF specification (glam's slerp, a
//! component-wise nlerp, the Hermite basis): on random motions of every kind, with dual
//! weights, signs kept as given, C0 knots, and every player and interpolation, the bound is
//! never below the dense maximum and at most 1.5 times it.

use glam::{DQuat, DVec3, DVec4};
use proptest::prelude::*;

use super::{certify, ExactPath, PlayedPath, RotationSegment, TranslationSegment};
use crate::strategies::{bezier, bspline, interpolating, pose, probe_points, weight};
use crate::{BezierMotion, Motion, Side};

#[derive(Clone, Copy, Debug)]
enum Play {
    Slerp,
    Nlerp,
    Cubic,
}

/// A key as a file stores it: the pose at `t`, its rotation's sign continuing `prev`, and the
/// one-sided derivatives as tangents.
struct Key {
    t: f64,
    p: DVec3,
    q: DVec4,
    in_t: (DVec3, DVec4),
    out_t: (DVec3, DVec4),
}

fn key(m: &dyn Motion, t: f64, prev: Option<DVec4>) -> Key {
    let (pose, before) = m.pose_deriv(t, Side::Before);
    let (_, after) = m.pose_deriv(t, Side::After);
    let mut q = DVec4::from(pose.rotation);
    let mut s = 1.0;
    if prev.is_some_and(|p| p.dot(q) < 0.0) {
        q = -q;
        s = -1.0;
    }
    Key {
        t,
        p: pose.translation,
        q,
        in_t: (before.translation, before.rotation * s),
        out_t: (after.translation, after.rotation * s),
    }
}

/// The played pose at `t` in `[k0.t, k1.t]`, from the specification's formulas.
fn play(k0: &Key, k1: &Key, t: f64, how: Play) -> (DVec3, DQuat) {
    let td = k1.t - k0.t;
    let u = (t - k0.t) / td;
    match how {
        Play::Slerp => (
            k0.p.lerp(k1.p, u),
            DQuat::from_vec4(k0.q).slerp(DQuat::from_vec4(k1.q), u),
        ),
        Play::Nlerp => {
            let b = if k0.q.dot(k1.q) < 0.0 { -k1.q } else { k1.q };
            (
                k0.p.lerp(k1.p, u),
                DQuat::from_vec4(k0.q.lerp(b, u).normalize()),
            )
        }
        Play::Cubic => {
            let (u2, u3) = (u * u, u * u * u);
            let h = [
                2.0 * u3 - 3.0 * u2 + 1.0,
                u3 - 2.0 * u2 + u,
                -2.0 * u3 + 3.0 * u2,
                u3 - u2,
            ];
            let p = k0.p * h[0] + k0.out_t.0 * (td * h[1]) + k1.p * h[2] + k1.in_t.0 * (td * h[3]);
            let q = k0.q * h[0] + k0.out_t.1 * (td * h[1]) + k1.q * h[2] + k1.in_t.1 * (td * h[3]);
            (p, DQuat::from_vec4(q.normalize()))
        }
    }
}

fn played_path(k0: &Key, k1: &Key, how: Play) -> PlayedPath {
    let (t0, t1) = (k0.t, k1.t);
    let (q0, q1) = (DQuat::from_vec4(k0.q), DQuat::from_vec4(k1.q));
    let td = t1 - t0;
    let (tr, rot) = match how {
        Play::Slerp | Play::Nlerp => (
            TranslationSegment::Linear {
                t0,
                t1,
                p0: k0.p,
                p1: k1.p,
            },
            if matches!(how, Play::Slerp) {
                RotationSegment::Slerp { t0, t1, q0, q1 }
            } else {
                RotationSegment::Nlerp { t0, t1, q0, q1 }
            },
        ),
        Play::Cubic => (
            TranslationSegment::Cubic {
                t0,
                t1,
                controls: [
                    k0.p,
                    k0.p + k0.out_t.0 * (td / 3.0),
                    k1.p - k1.in_t.0 * (td / 3.0),
                    k1.p,
                ],
            },
            RotationSegment::Cubic {
                t0,
                t1,
                controls: [
                    k0.q,
                    k0.q + k0.out_t.1 * (td / 3.0),
                    k1.q - k1.in_t.1 * (td / 3.0),
                    k1.q,
                ],
            },
        ),
    };
    PlayedPath::new(vec![(t0, tr, rot)], t1)
}

const DENSE: usize = 10_000;

/// Per segment between `keys` (fractions of the domain): the certified bound and the dense
/// maximum.
fn compare(m: &(dyn Motion + Sync), cuts: &[f64], how: Play) -> Vec<(f64, f64)> {
    let (a, b) = m.domain();
    let mut times: Vec<f64> = vec![a, b];
    times.extend(cuts.iter().map(|c| a + (b - a) * c));
    times.sort_by(f64::total_cmp);
    times.dedup_by(|x, y| (*x - *y).abs() < 1e-3 * (b - a));
    let mut keys: Vec<Key> = Vec::new();
    for &t in &times {
        let prev = keys.last().map(|k| k.q);
        keys.push(key(m, t, prev));
    }
    let exact = ExactPath::new(m);
    let corners = probe_points();
    keys.windows(2)
        .map(|w| {
            let c = certify(
                &exact,
                &played_path(&w[0], &w[1], how),
                w[0].t,
                w[1].t,
                &corners,
                0.0,
            );
            let mut dense = 0.0f64;
            for j in 0..=DENSE {
                let t = w[0].t + (w[1].t - w[0].t) * j as f64 / DENSE as f64;
                let side = if j == 0 { Side::After } else { Side::Before };
                let e = m.pose_deriv(t, side).0;
                let (d, r) = play(&w[0], &w[1], t, how);
                for &y in &corners {
                    dense = dense.max((e.transform_point(y) - (r * y + d)).length());
                }
            }
            (c.bound, dense)
        })
        .collect()
}

fn check(m: &(dyn Motion + Sync), cuts: &[f64]) -> Result<(), TestCaseError> {
    for how in [Play::Slerp, Play::Nlerp, Play::Cubic] {
        for (i, (bound, dense)) in compare(m, cuts, how).into_iter().enumerate() {
            // Rounding of the playback (f64) is not part of the bound.
            let slack = 1e-9 * (1.0 + dense);
            prop_assert!(
                bound + slack >= dense,
                "{how:?}, segment {i}: bound {bound} below the dense maximum {dense}"
            );
            if dense > 1e-6 {
                prop_assert!(
                    bound <= 1.5 * dense,
                    "{how:?}, segment {i}: bound {bound} is {} times the dense maximum {dense}",
                    bound / dense
                );
            }
        }
    }
    Ok(())
}

fn cuts() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.02..0.98f64, 1..6)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn certified_on_bezier_motions(m in bezier(), c in cuts()) {
        check(&m, &c)?;
    }

    #[test]
    fn certified_on_bspline_motions_with_repeated_knots((m, _k, _d) in bspline(), c in cuts()) {
        check(&m, &c)?;
    }

    #[test]
    fn certified_on_interpolating_motions(m in interpolating(), c in cuts()) {
        check(&m, &c)?;
    }

    #[test]
    fn certified_with_signs_kept_as_given(
        poses in prop::collection::vec(pose(), 2..5),
        weights in prop::collection::vec(weight(), 5),
        c in cuts(),
    ) {
        // No short-way flips: consecutive controls may be on opposite hemispheres.
        let n = poses.len();
        if let Ok(m) = BezierMotion::try_new(poses, weights[..n].to_vec(), 2.0) {
            check(&m, &c)?;
        }
    }
}
