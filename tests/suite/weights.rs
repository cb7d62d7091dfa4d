//! The claims of MATH.md, "What the weights do", each as a test on several motions.

use crate::common;

use std::path::PathBuf;

use common::pose_distance;
use glam::{DQuat, DVec3};
use ratmotion::{control_matrices, point_trajectory};
use ratmotion::{AnyMotion, SpecFile};
use ratmotion::{BezierMotion, Dual, Motion, MotionError, Pose};

fn fixture(name: &str) -> AnyMotion {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/paper")
        .join(format!("{name}.json"));
    SpecFile::load(&path).unwrap().motions.remove(0).motion
}

fn bezier(name: &str) -> BezierMotion {
    match fixture(name) {
        AnyMotion::Bezier(b) => b,
        other => panic!("{name} is not a bezier: {other:?}"),
    }
}

/// A degree-5 motion with mixed dual weights, beyond the paper's figures.
fn quintic() -> BezierMotion {
    let poses = (0..6)
        .map(|i| {
            let f = f64::from(i);
            Pose::new(
                DQuat::from_axis_angle(DVec3::new(1.0, f, 2.0 - f).normalize(), 0.5 * f),
                DVec3::new(3.0 * f, (f * 1.3).sin() * 4.0, f * f * 0.4),
            )
        })
        .collect();
    let weights = vec![
        Dual::new(1.0, 0.0),
        Dual::new(2.0, 1.0),
        Dual::new(0.7, -2.0),
        Dual::new(1.5, 0.5),
        Dual::new(3.0, 0.0),
        Dual::new(1.0, 1.0),
    ];
    BezierMotion::try_new(poses, weights, 4.0).unwrap()
}

fn motions() -> Vec<(String, BezierMotion)> {
    let mut v: Vec<(String, BezierMotion)> =
        ["fig1a", "fig1b", "fig2a", "fig2b", "fig3a", "fig4", "fig5"]
            .iter()
            .map(|n| (n.to_string(), bezier(n)))
            .collect();
    v.push(("quintic".into(), quintic()));
    v
}

fn times(m: &impl Motion, count: u32) -> Vec<f64> {
    let (a, b) = m.domain();
    (0..=count)
        .map(|j| a + (b - a) * f64::from(j) / f64::from(count))
        .collect()
}

/// Claim 1: `w_i -> lambda^(n-i) w_i` gives `pose_new(t) = pose_old(s)`, `s = t/(lambda(1-t)+t)`
/// in the normalized parameter, and (Eq. 28) `H_k -> lambda^(2n-k) H_k`.
#[test]
fn reparameterization_keeps_the_path_and_follows_the_exact_identity() {
    let mut worst: f64 = 0.0;
    for (name, m) in motions() {
        let d = m.duration();
        let n = m.degree();
        for lambda in [0.25, 0.5, 2.0, 5.0] {
            let r = m.reparameterize(lambda).unwrap();
            for t in times(&r, 200) {
                let u = t / d;
                let s = u / (lambda * (1.0 - u) + u);
                let err = pose_distance(&r.pose(t), &m.pose(s * d));
                worst = worst.max(err);
                assert!(err < 1e-9, "{name}, lambda {lambda}, t {t}: {err}");
            }
            let h_old = control_matrices(&m.curve().pieces()[0].controls);
            let h_new = control_matrices(&r.curve().pieces()[0].controls);
            for (k, (a, b)) in h_old.iter().zip(&h_new).enumerate() {
                let expected = *a * lambda.powi(i32::try_from(2 * n - k).unwrap());
                let diff = (expected - *b)
                    .to_cols_array()
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                let scale = expected
                    .to_cols_array()
                    .iter()
                    .fold(1.0f64, |m, v| m.max(v.abs()));
                assert!(diff < 1e-12 * scale, "{name}: H_{k} off by {diff}");
            }
        }
    }
    eprintln!("reparameterization identity: largest residual {worst:.3e}");
}

/// The paper's Fig. 3: fig3b's weights are lambda^i (1 + eps) with lambda = 2, which is fig3a
/// reparameterized by 1/2 (up to the common factor 8).
#[test]
fn fig3b_is_fig3a_reparameterized() {
    let a = bezier("fig3a");
    let b = bezier("fig3b");
    let r = a.reparameterize(0.5).unwrap();
    for t in times(&b, 100) {
        assert!(pose_distance(&b.pose(t), &r.pose(t)) < 1e-9);
    }
    // And the speed differs: halfway in time, fig3b is further along.
    let mid = 0.5 * a.duration();
    assert!(pose_distance(&a.pose(mid), &b.pose(mid)) > 0.5);
}

/// Claim 2, n = 1: real weights only reparameterize a screw motion (Fig. 1). Weights (1, 2)
/// are (1, 1) with lambda = 1/2: same path, slower near the second pose.
#[test]
fn screw_motion_real_weights_only_change_the_speed() {
    let a = bezier("fig1a");
    let b = bezier("fig1b");
    let d = a.duration();
    let lambda = 0.5;
    for t in times(&b, 200) {
        let u = t / d;
        let s = u / (lambda * (1.0 - u) + u);
        assert!(pose_distance(&b.pose(t), &a.pose(s * d)) < 1e-9, "t = {t}");
    }
    // Slowing down when approaching the second position: the speed of a point near the end.
    let p = DVec3::new(1.0, 1.0, 1.0);
    let speed = |m: &BezierMotion, t: f64| {
        let h = 1e-5;
        (m.pose(t + h).transform_point(p) - m.pose(t - h).transform_point(p)).length() / (2.0 * h)
    };
    assert!(speed(&b, 0.95 * d) < speed(&a, 0.95 * d));
    assert!(speed(&b, 0.05 * d) > speed(&a, 0.05 * d));
}

/// Claim 2, n > 1: real weights change the path in general (Fig. 2). The trajectory of a point
/// under fig2b leaves the one under fig2a: its farthest sample is well away from every sample
/// of the other.
#[test]
fn real_weights_change_the_path_of_a_cubic_motion() {
    let a = bezier("fig2a");
    let b = bezier("fig2b");
    let p = DVec3::new(0.5, 0.5, 0.5);
    let path_a: Vec<DVec3> = times(&a, 2000)
        .into_iter()
        .map(|t| a.pose(t).transform_point(p))
        .collect();
    let farthest = farthest_from(&path_a, &b, p);
    assert!(
        farthest > 0.5,
        "fig2b stays within {farthest} of fig2a's path"
    );
    // While a reparameterization stays on the path (to the sampling resolution).
    let r = a.reparameterize(3.0).unwrap();
    let farthest_r = farthest_from(&path_a, &r, p);
    assert!(
        farthest_r < 0.05,
        "reparameterized path strays by {farthest_r}"
    );
}

/// How far the trajectory of `p` under `m` (200 samples) strays from a sampled path.
fn farthest_from(path: &[DVec3], m: &BezierMotion, p: DVec3) -> f64 {
    times(m, 200)
        .into_iter()
        .map(|t| {
            let q = m.pose(t).transform_point(p);
            path.iter()
                .map(|x| x.distance(q))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

fn without_dual_parts(m: &BezierMotion) -> BezierMotion {
    let weights = m.weights().iter().map(|w| Dual::real(w.re)).collect();
    BezierMotion::try_new(m.poses().to_vec(), weights, m.duration()).unwrap()
}

/// Claim 3: dual parts leave the rotation unchanged at every t and add exactly
/// `Delta d(t)` (Eqs. 36-37), which vanishes at both ends.
#[test]
fn dual_weights_add_a_translation_that_vanishes_at_the_ends() {
    let mut worst: f64 = 0.0;
    for (name, m) in motions() {
        let real_only = without_dual_parts(&m);
        // A common ratio w0/w is a common dual factor: the same pose (homogeneous coordinates).
        let ratio = |w: &Dual| w.du / w.re;
        let r0 = ratio(&m.weights()[0]);
        let has_dual = m.weights().iter().any(|w| (ratio(w) - r0).abs() > 1e-12);
        let mut largest_offset: f64 = 0.0;
        for t in times(&m, 200) {
            let with = m.pose(t);
            let without = real_only.pose(t);
            let rot_diff = with.rotation.dot(without.rotation).abs();
            assert!(
                (1.0 - rot_diff).abs() < 1e-14,
                "{name}: rotation changed at t {t}"
            );
            let offset = m.dual_weight_offset(t);
            let err = (with.translation - without.translation - offset).length();
            worst = worst.max(err);
            assert!(err < 1e-10, "{name}: Delta d off by {err} at t {t}");
            largest_offset = largest_offset.max(offset.length());
        }
        let (a, b) = m.domain();
        assert!(m.dual_weight_offset(a).length() < 1e-14);
        assert!(m.dual_weight_offset(b).length() < 1e-14);
        if has_dual {
            assert!(
                largest_offset > 0.1,
                "{name}: dual weights had no visible effect"
            );
        }
    }
    eprintln!("dual-weight offset identity: largest residual {worst:.3e}");
}

/// Fig. 4: on a screw motion, the dual part of the second weight changes only the middle
/// control matrix, and only in its translation column.
#[test]
fn dual_weight_on_a_screw_moves_only_the_middle_control_matrix() {
    let a = bezier("fig1a");
    let b = bezier("fig4");
    let ha = control_matrices(&a.curve().pieces()[0].controls);
    let hb = control_matrices(&b.curve().pieces()[0].controls);
    let max_abs = |m: glam::DMat4| m.to_cols_array().iter().fold(0.0f64, |x, v| x.max(v.abs()));
    assert!(max_abs(ha[0] - hb[0]) < 1e-14);
    assert!(max_abs(ha[2] - hb[2]) < 1e-14);
    let d1 = hb[1] - ha[1];
    assert!(d1.x_axis.length() + d1.y_axis.length() + d1.z_axis.length() < 1e-14);
    assert!(d1.w_axis.truncate().length() > 0.1);
    assert!(d1.w_axis.w.abs() < 1e-14, "the weight row is unchanged");
    // The trajectories differ in the middle and agree at the ends.
    let p = DVec3::new(1.0, 0.0, 0.0);
    let (ta, tb) = (
        point_trajectory(a.curve(), p),
        point_trajectory(b.curve(), p),
    );
    assert!(ta[0].eval(0.0).distance(tb[0].eval(0.0)) < 1e-14);
    assert!(ta[0].eval(2.0).distance(tb[0].eval(2.0)) < 1e-12);
    assert!(ta[0].eval(1.0).distance(tb[0].eval(1.0)) > 0.1);
}

/// Claim 4: `Q(t) = 0` (negative weights, opposite rotations) is refused with the time.
#[test]
fn vanishing_q_is_an_error_naming_the_time() {
    let c0 = Pose::new(DQuat::from_rotation_z(0.3), DVec3::ZERO);
    let c1 = Pose::new(DQuat::from_rotation_z(0.3), DVec3::new(5.0, 0.0, 0.0));
    // Opposite weights on the same rotation: Q(t) = (1 - 2t) q vanishes at t = 1/2, i.e. 1.5 s.
    let err = BezierMotion::try_new(vec![c0, c1], vec![Dual::real(1.0), Dual::real(-1.0)], 3.0)
        .unwrap_err();
    let MotionError::Degenerate { time, .. } = err else {
        panic!("{err:?}")
    };
    assert!((time - 1.5).abs() < 1e-6, "named time {time}");
    assert!(err.to_string().contains("t = 1.500000 s"), "{err}");
    // A cubic whose middle weights are negative enough to pass through zero.
    let poses = vec![c0, c0, c0, c0];
    let w = [1.0, -2.0, -2.0, 1.0].map(Dual::real).to_vec();
    // Q(t) = q (1 - 3t + 3t^2 ... ) = q ((1-t)^3 - 6t(1-t) + t^3) has roots in (0, 1).
    let err = BezierMotion::try_new(poses, w, 1.0).unwrap_err();
    let MotionError::Degenerate { time, .. } = err else {
        panic!("{err:?}")
    };
    let f = |t: f64| (1.0 - t).powi(3) - 6.0 * t * (1.0 - t) + t.powi(3);
    assert!(f(time).abs() < 1e-5, "f({time}) = {}", f(time));
    // lambda must be positive: a negative one runs through s = infinity, another path.
    let m = bezier("fig2a");
    assert!(matches!(
        m.reparameterize(-1.0),
        Err(MotionError::Lambda(_))
    ));
    assert!(matches!(m.reparameterize(0.0), Err(MotionError::Lambda(_))));
    assert!(m.reparameterize(1e-3).is_ok());
}
