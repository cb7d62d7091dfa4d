//! Pose evaluation throughput: ratmotion's batch API against nalgebra's screw-linear
//! interpolation (`UnitDualQuaternion::try_sclerp`) chained through the same control poses,
//! which is what a user would reach for without rational motions. Measured in one run.
#![allow(missing_docs, clippy::cast_possible_truncation)]

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::{DQuat, DVec3};
use nalgebra::{Isometry3, Translation3, UnitDualQuaternion, UnitQuaternion};
use ratmotion::{BSplineMotion, BezierMotion, Dual, InterpolatingMotion, Key, Motion, Pose};

const BATCH: usize = 100_000;

fn control_poses(n: usize) -> Vec<Pose> {
    (0..n)
        .map(|i| {
            let f = i as f64;
            Pose::new(
                DQuat::from_axis_angle(DVec3::new(0.3, 1.0, 0.2 * f.sin()).normalize(), 0.35 * f),
                DVec3::new(2.0 * f, (0.7 * f).sin() * 3.0, 0.1 * f * f),
            )
        })
        .collect()
}

fn weights(n: usize) -> Vec<Dual> {
    (0..n)
        .map(|i| {
            Dual::new(
                1.0 + 0.5 * ((i as f64) * 1.3).sin().abs(),
                0.4 * ((i as f64) * 0.9).cos(),
            )
        })
        .collect()
}

fn sclerp_chain(poses: &[Pose]) -> Vec<UnitDualQuaternion<f64>> {
    poses
        .iter()
        .map(|p| {
            let q = p.rotation;
            let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
            let t = Translation3::new(p.translation.x, p.translation.y, p.translation.z);
            UnitDualQuaternion::from_isometry(&Isometry3::from_parts(t, r))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let times: Vec<f64> = (0..BATCH).map(|i| i as f64 / (BATCH - 1) as f64).collect();
    let mut out = vec![Pose::IDENTITY; BATCH];
    let mut group = c.benchmark_group("poses");
    group.throughput(Throughput::Elements(BATCH as u64));
    group.sample_size(20);

    let cubic = BezierMotion::try_new(control_poses(4), weights(4), 1.0).unwrap();
    let deg7 = BezierMotion::try_new(control_poses(8), weights(8), 1.0).unwrap();
    let spans = 1000;
    let bs_poses = control_poses(spans + 3);
    let bs_w = weights(spans + 3);
    let knots = ratmotion::uniform_knots(3, spans + 3);
    let bspline = BSplineMotion::try_new(&bs_poses, &bs_w, 3, &knots, 1.0).unwrap();
    let keys: Vec<Key> = control_poses(100)
        .into_iter()
        .zip(weights(100))
        .enumerate()
        .map(|(i, (pose, weight))| Key {
            time: i as f64 / 99.0,
            pose,
            weight,
        })
        .collect();
    let interp = InterpolatingMotion::try_new(keys, 3).unwrap();

    group.bench_function(BenchmarkId::new("ratmotion", "cubic_bezier"), |b| {
        b.iter(|| cubic.poses_into(black_box(&times), &mut out))
    });
    group.bench_function(BenchmarkId::new("ratmotion", "degree7_bezier"), |b| {
        b.iter(|| deg7.poses_into(black_box(&times), &mut out))
    });
    group.bench_function(BenchmarkId::new("ratmotion", "bspline_1000_spans"), |b| {
        b.iter(|| bspline.poses_into(black_box(&times), &mut out))
    });
    group.bench_function(BenchmarkId::new("ratmotion", "interpolate_100_keys"), |b| {
        b.iter(|| interp.poses_into(black_box(&times), &mut out))
    });
    group.bench_function(
        BenchmarkId::new("ratmotion_parallel", "cubic_bezier"),
        |b| b.iter(|| cubic.poses_into_par(black_box(&times), &mut out)),
    );
    // The peer: sclerp between consecutive control poses of the cubic's controls.
    let chain = sclerp_chain(cubic.poses());
    let mut iso = vec![Isometry3::identity(); BATCH];
    group.bench_function(BenchmarkId::new("nalgebra_sclerp", "cubic_bezier"), |b| {
        b.iter(|| {
            let segs = (chain.len() - 1) as f64;
            for (&t, o) in black_box(&times).iter().zip(iso.iter_mut()) {
                let s = (t * segs).min(segs - 1e-12);
                let i = s as usize;
                let q = chain[i]
                    .try_sclerp(&chain[i + 1], s - i as f64, 1e-9)
                    .unwrap_or(chain[i]);
                *o = q.to_isometry();
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
