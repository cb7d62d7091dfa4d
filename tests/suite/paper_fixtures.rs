//! The configurations of the paper's figures (fixtures/paper/), each loaded and evaluated.

use crate::common;

use std::path::PathBuf;

use common::pose_distance;
use glam::DVec3;
use ratmotion::point_trajectory;
use ratmotion::{AnyMotion, SpecFile};
use ratmotion::{Dual, InterpolatingMotion, Key, Motion};

const FIGURES: [&str; 9] = [
    "fig1a", "fig1b", "fig2a", "fig2b", "fig3a", "fig3b", "fig4", "fig5", "fig6",
];

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/paper")
        .join(format!("{name}.json"))
}

#[test]
fn every_figure_loads_and_evaluates() {
    for name in FIGURES {
        let spec = SpecFile::load(&path(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(spec.motions.len(), 1, "{name}");
        let m = &spec.motions[0];
        assert_eq!(m.name.as_deref(), Some(name));
        let (a, b) = m.motion.domain();
        assert!(b > a);
        let mut prev = m.motion.pose(a).rotation;
        for j in 0..=400 {
            let t = a + (b - a) * f64::from(j) / 400.0;
            let pose = m.motion.pose(t);
            assert!(
                pose.translation.is_finite() && pose.rotation.is_finite(),
                "{name} t {t}"
            );
            assert!((pose.rotation.length() - 1.0).abs() < 1e-14);
            // Q/|Q| is continuous: consecutive samples never flip sign.
            assert!(pose.rotation.dot(prev) > 0.0, "{name}: sign flip at {t}");
            prev = pose.rotation;
            // The trajectory route agrees with the pose route for the box corner (1, 1, 1).
            let p = DVec3::ONE;
            let traj = point_trajectory(m.motion.curve(), p);
            let piece = traj
                .iter()
                .find(|piece| t >= piece.start && t <= piece.end)
                .unwrap();
            assert!(piece.eval(t).distance(pose.transform_point(p)) < 1e-9);
        }
        match &m.motion {
            AnyMotion::Bezier(bz) => {
                assert!(pose_distance(&m.motion.pose(a), &bz.poses()[0]) < 1e-12);
                assert!(pose_distance(&m.motion.pose(b), bz.poses().last().unwrap()) < 1e-12);
            }
            AnyMotion::Interpolate(im) => {
                assert_eq!(im.keys().len(), 5);
                for k in im.keys() {
                    assert!(pose_distance(&m.motion.pose(k.time), &k.pose) < 1e-10);
                }
            }
            AnyMotion::BSpline(_) => unreachable!("no bspline figure"),
        }
    }
}

/// Fig. 6(b): dual weights on the middle keys move the path between the keys, not at them.
#[test]
fn fig6_dual_weights_move_the_path_between_keys_only() {
    let spec = SpecFile::load(&path("fig6")).unwrap();
    let AnyMotion::Interpolate(b) = &spec.motions[0].motion else {
        panic!()
    };
    let keys: Vec<Key> = b
        .keys()
        .iter()
        .map(|k| Key {
            weight: Dual::real(k.weight.re),
            ..*k
        })
        .collect();
    let a = InterpolatingMotion::try_new(keys, 3).unwrap();
    let mut largest: f64 = 0.0;
    for k in b.keys() {
        assert!(pose_distance(&a.pose(k.time), &b.pose(k.time)) < 1e-10);
    }
    let (t0, t1) = b.domain();
    for j in 0..=500 {
        let t = t0 + (t1 - t0) * f64::from(j) / 500.0;
        largest = largest.max(pose_distance(&a.pose(t), &b.pose(t)));
    }
    assert!(largest > 0.2, "paths A and B differ by at most {largest}");
    assert_eq!(b.spline().degree(), 3);
    // C2 at the interior knots: the solved spline has simple interior knots.
    for &k in &b.spline().knots()[4..b.spline().knots().len() - 4] {
        assert_eq!(b.spline().continuity_at(k), Some(2));
    }
}
