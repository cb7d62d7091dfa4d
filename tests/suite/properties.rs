//! Property tests over random motions: each compares two independent routes to one number.

use crate::common;

use common::{bezier, bspline, interpolating, pose_distance, probe_points};
use glam::{DVec3, DVec4};
use proptest::prelude::*;
use ratmotion::point_trajectory;
use ratmotion::{BSplineMotion, BezierMotion, Motion, MotionError, Side};

fn assert_trajectory_matches_pose(motion: &impl Motion) -> Result<(), TestCaseError> {
    let (a, b) = motion.domain();
    for point in probe_points().into_iter().take(3) {
        let pieces = point_trajectory(motion.curve(), point);
        for piece in &pieces {
            for j in 0..=10 {
                let t = piece.start + (piece.end - piece.start) * f64::from(j) / 10.0;
                let exact = motion.pose(t.clamp(a, b)).transform_point(point);
                let via_h = piece.eval(t);
                let scale = 1.0 + exact.length();
                prop_assert!(
                    via_h.distance(exact) < 1e-9 * scale,
                    "t = {t}: H_k gives {via_h}, pose gives {exact}"
                );
            }
        }
    }
    Ok(())
}

fn assert_derivative_matches_fd(motion: &impl Motion, t: f64) -> Result<(), TestCaseError> {
    let (a, b) = motion.domain();
    let h = 1e-6 * (b - a);
    let t = t.clamp(a + 2.0 * h, b - 2.0 * h);
    // Keep clear of breakpoints, where one-sided derivatives may differ.
    if motion
        .curve()
        .breakpoints()
        .any(|k| (k - t).abs() < 4.0 * h)
    {
        return Ok(());
    }
    let (_, d) = motion.pose_deriv(t, Side::After);
    let rot = |t: f64| {
        let q = motion.eval(t).real;
        q / q.length()
    };
    // Five-point central differences (error of order h^4): knots close together make the
    // third derivative large enough for the three-point one's h^2 error to show.
    let fd_rot: DVec4 =
        (rot(t - 2.0 * h) - rot(t - h) * 8.0 + rot(t + h) * 8.0 - rot(t + 2.0 * h)) / (12.0 * h);
    let tr = |t: f64| motion.pose(t).translation;
    let fd_tr: DVec3 =
        (tr(t - 2.0 * h) - tr(t - h) * 8.0 + tr(t + h) * 8.0 - tr(t + 2.0 * h)) / (12.0 * h);
    let tol_r = 1e-5 * (1.0 + fd_rot.length());
    let tol_t = 1e-5 * (1.0 + fd_tr.length());
    prop_assert!(
        (d.rotation - fd_rot).length() < tol_r,
        "rotation' {} vs {}",
        d.rotation,
        fd_rot
    );
    prop_assert!(
        (d.translation - fd_tr).length() < tol_t,
        "translation' {} vs {}",
        d.translation,
        fd_tr
    );
    // And the homogeneous derivative itself.
    let (_, dq) = motion.eval_deriv(t, Side::After);
    let q = |t: f64| motion.eval(t);
    let fd_q =
        (q(t - 2.0 * h) - q(t - h) * 8.0 + q(t + h) * 8.0 - q(t + 2.0 * h)) * (1.0 / (12.0 * h));
    let diff = (dq - fd_q).max_abs();
    prop_assert!(diff < 1e-5 * (1.0 + dq.max_abs()), "dQ/dt off by {diff}");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn bezier_interpolates_its_end_poses(m in bezier()) {
        let (a, b) = m.domain();
        prop_assert!(pose_distance(&m.pose(a), &m.poses()[0]) < 1e-9);
        prop_assert!(pose_distance(&m.pose(b), m.poses().last().unwrap()) < 1e-9);
    }

    #[test]
    fn bspline_interpolates_its_end_poses((m, _k, _d) in bspline()) {
        let (a, b) = m.domain();
        let first = m.controls()[0].to_pose().unwrap();
        let last = m.controls().last().unwrap().to_pose().unwrap();
        prop_assert!(pose_distance(&m.pose(a), &first) < 1e-9);
        prop_assert!(pose_distance(&m.pose(b), &last) < 1e-9);
    }

    #[test]
    fn interpolation_passes_every_key(m in interpolating()) {
        for k in m.keys() {
            let d = pose_distance(&m.pose(k.time), &k.pose);
            prop_assert!(d < 1e-8, "key at {}: off by {d}", k.time);
        }
    }

    #[test]
    fn control_matrix_trajectory_equals_the_pose_on_bezier(m in bezier()) {
        assert_trajectory_matches_pose(&m)?;
    }

    #[test]
    fn control_matrix_trajectory_equals_the_pose_on_bspline((m, _k, _d) in bspline()) {
        assert_trajectory_matches_pose(&m)?;
    }

    #[test]
    fn derivative_equals_a_central_difference(m in bezier(), s in 0.0..1.0f64) {
        let (a, b) = m.domain();
        assert_derivative_matches_fd(&m, a + s * (b - a))?;
    }

    #[test]
    fn derivative_equals_a_central_difference_on_splines(
        (m, _k, _d) in bspline(),
        i in interpolating(),
        s in 0.0..1.0f64,
    ) {
        let (a, b) = m.domain();
        assert_derivative_matches_fd(&m, a + s * (b - a))?;
        let (a, b) = i.domain();
        assert_derivative_matches_fd(&i, a + s * (b - a))?;
    }

    /// The batch path (power form, Horner, unchecked extraction) against the single-pose path
    /// (Bernstein form, checked extraction); the parallel batch equals the serial one exactly.
    #[test]
    fn batch_poses_equal_single_poses(m in bezier(), (b, _k, _d) in bspline()) {
        for motion in [&m as &dyn Motion, &b as &dyn Motion] {
            let (a, e) = motion.domain();
            let times: Vec<f64> = (0..40_000).map(|j| a + (e - a) * f64::from(j) / 39_999.0).collect();
            let mut out = vec![ratmotion::Pose::IDENTITY; times.len()];
            motion.poses_into(&times, &mut out);
            for (k, &t) in times.iter().enumerate().step_by(97) {
                let p = motion.pose(t);
                prop_assert!(pose_distance(&p, &out[k]) < 1e-9 * (1.0 + p.translation.length()), "t {t}");
            }
        }
        let (a, e) = m.domain();
        let times: Vec<f64> = (0..40_000).map(|j| a + (e - a) * f64::from(j) / 39_999.0).collect();
        let mut serial = vec![ratmotion::Pose::IDENTITY; times.len()];
        let mut parallel = serial.clone();
        m.poses_into(&times, &mut serial);
        m.poses_into_par(&times, &mut parallel);
        prop_assert!(serial == parallel);
    }
}

#[test]
fn degenerate_random_search_finds_the_zero_it_was_given() {
    // Q(t) = (1 - t) q + t (-q) vanishes at t = 1/2; with weights 1 and 3 at t = 1/4.
    let p0 = ratmotion::Pose::new(glam::DQuat::from_rotation_y(0.4), DVec3::new(1.0, 2.0, 3.0));
    let mut p1 = p0;
    p1.rotation = -p1.rotation;
    p1.translation = DVec3::new(-4.0, 0.0, 1.0);
    for (w1, expected) in [(1.0, 0.5), (3.0, 0.25)] {
        let err = BezierMotion::try_new(vec![p0, p1], vec![1.0.into_dual(), w1.into_dual()], 2.0)
            .unwrap_err();
        match err {
            MotionError::Degenerate { time, ratio } => {
                assert!((time - 2.0 * expected).abs() < 1e-6, "time {time}");
                assert!(ratio < 1e-6);
            }
            other => panic!("expected a degenerate motion, got {other:?}"),
        }
    }
}

trait IntoDual {
    fn into_dual(self) -> ratmotion::Dual;
}

impl IntoDual for f64 {
    fn into_dual(self) -> ratmotion::Dual {
        ratmotion::Dual::real(self)
    }
}

/// At a knot of multiplicity p (C0), the left and right derivatives differ, and each matches
/// its one-sided difference quotient.
#[test]
fn one_sided_derivatives_at_a_c0_knot() {
    use ratmotion::Pose;
    let poses: Vec<Pose> = (0..5)
        .map(|i| {
            let f = f64::from(i);
            Pose::new(
                glam::DQuat::from_rotation_z(0.4 * f) * glam::DQuat::from_rotation_x(0.1 * f * f),
                DVec3::new(f, (2.0 * f).sin(), 0.3 * f * f),
            )
        })
        .collect();
    let weights = vec![ratmotion::Dual::new(1.0, 0.5); 5];
    let knots = [0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0, 1.0];
    let m = BSplineMotion::try_new(&poses, &weights, 2, &knots, 2.0).unwrap();
    assert_eq!(m.continuity_at(1.0), Some(0));
    let t = 1.0;
    let h = 1e-7;
    let (_, left) = m.pose_deriv(t, Side::Before);
    let (_, right) = m.pose_deriv(t, Side::After);
    let at = m.pose(t).translation;
    let fd_left = (at - m.pose(t - h).translation) / h;
    let fd_right = (m.pose(t + h).translation - at) / h;
    assert!((left.translation - fd_left).length() < 1e-5 * (1.0 + fd_left.length()));
    assert!((right.translation - fd_right).length() < 1e-5 * (1.0 + fd_right.length()));
    assert!(
        (left.translation - right.translation).length() > 0.1,
        "a C0 corner"
    );
    // The pose itself is continuous there.
    assert!(m.pose(t - 1e-12).translation.distance(at) < 1e-9);
}
