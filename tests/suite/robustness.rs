//! Numerical robustness, determinism and failure safety.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DQuat, DVec3};
use ratmotion::job::{run_bake, run_verify, BakeJob, VerifyJob};
use ratmotion::point_trajectory;
use ratmotion::Container;
use ratmotion::FrameRate;
use ratmotion::{BakeOptions, Interpolation, Player};
use ratmotion::{BezierMotion, Dual, Motion, MotionError, Pose, Side};
use serde_json::{json, Value};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

fn options(interpolation: Interpolation, dense: Option<f64>) -> BakeOptions {
    BakeOptions {
        rotations: ratmotion::Rotations::Float,
        interpolation,
        player: Player::Gltf,
        tolerance: None,
        dense_fps: dense.map(|f| FrameRate::new(f).unwrap()),
    }
}

fn bake_verify(
    input: &Path,
    spec: &Path,
    out: &Path,
    opts: BakeOptions,
) -> ratmotion::VerifyReport {
    let job = BakeJob {
        input: input.to_path_buf(),
        spec: spec.to_path_buf(),
        output: out.to_path_buf(),
        container: Container::Glb,
        options: opts,
    };
    run_bake(&job, &mut |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
    run_verify(&VerifyJob {
        output: out.to_path_buf(),
        spec: spec.to_path_buf(),
        input: input.to_path_buf(),
        tolerance: None,
        player: Player::Gltf,
    })
    .unwrap()
}

/// The teapot and the Fig. 5 motion scaled by `s` (mesh and translations).
fn scaled(dir: &Path, s: f64) -> (PathBuf, PathBuf) {
    let obj = std::fs::read_to_string(fixture("teapot.obj")).unwrap();
    let scaled: String = obj
        .lines()
        .map(|l| {
            if let Some(rest) = l.strip_prefix("v ") {
                let v: Vec<f64> = rest
                    .split_whitespace()
                    .map(|x| x.parse().unwrap())
                    .collect();
                format!("v {:e} {:e} {:e}\n", v[0] * s, v[1] * s, v[2] * s)
            } else if l.starts_with("mtllib") {
                String::new()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let obj_path = dir.join(format!("teapot_{s:e}.obj"));
    std::fs::write(&obj_path, scaled).unwrap();
    let mut spec: Value =
        serde_json::from_slice(&std::fs::read(fixture("paper/fig5.json")).unwrap()).unwrap();
    for p in spec["poses"].as_array_mut().unwrap() {
        if let Some(t) = p.get_mut("translation") {
            *t = json!(t
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() * s)
                .collect::<Vec<_>>());
        }
        // The translation a dual weight adds is w0/w times a unit-free factor: a length too.
        if let Some(Value::Object(w)) = p.get_mut("weight")
            && let Some(d) = w.get_mut("dual")
        {
            *d = json!(d.as_f64().unwrap() * s);
        }
    }
    let spec_path = dir.join(format!("fig5_{s:e}.json"));
    std::fs::write(&spec_path, spec.to_string()).unwrap();
    (obj_path, spec_path)
}

#[test]
fn huge_and_tiny_model_units() {
    let dir = tempfile::tempdir().unwrap();
    for s in [1e6, 1e-6] {
        let (obj, spec) = scaled(dir.path(), s);
        for i in [Interpolation::Linear, Interpolation::Cubic] {
            let r = bake_verify(&obj, &spec, &dir.path().join("o.glb"), options(i, None));
            assert!(r.passed(), "scale {s}: {} > {}", r.max_error, r.tolerance);
            assert!(
                (r.tolerance / s - 8.2e-4).abs() < 1e-5,
                "tolerance scales: {}",
                r.tolerance
            );
        }
    }
}

#[test]
fn an_hour_long_motion_with_dense_keys_and_f32_time_collisions() {
    let dir = tempfile::tempdir().unwrap();
    let hour = dir.path().join("hour.json");
    std::fs::write(
        &hour,
        r#"{"kind": "interpolate", "poses": [
            {"time": 0, "translation": [0, 0, 0]},
            {"time": 1200, "translation": [5, 1, 0], "rotation": {"axis": [0, 1, 0], "angle_deg": 90}},
            {"time": 2400, "translation": [10, 0, 2], "rotation": {"axis": [0, 1, 0], "angle_deg": 180}},
            {"time": 3600, "translation": [15, 1, 0], "rotation": {"axis": [0, 1, 0], "angle_deg": 270}}]}"#,
    )
    .unwrap();
    let r = bake_verify(
        &fixture("teapot.obj"),
        &hour,
        &dir.path().join("h.glb"),
        options(Interpolation::Linear, None),
    );
    assert!(r.passed(), "{} > {}", r.max_error, r.tolerance);
    let r = bake_verify(
        &fixture("teapot.obj"),
        &hour,
        &dir.path().join("d.glb"),
        options(Interpolation::Linear, Some(10.0)),
    );
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    // Near 3600 s, f32 times are 2.4e-4 s apart: frames 2e-4 s apart collide and are merged.
    let late = dir.path().join("late.json");
    std::fs::write(
        &late,
        r#"{"kind": "interpolate", "poses": [
            {"time": 3598, "translation": [0, 0, 0]},
            {"time": 3600, "translation": [1, 0, 0], "rotation": {"axis": [0, 1, 0], "angle_deg": 20}}]}"#,
    )
    .unwrap();
    let out = dir.path().join("late.glb");
    let r = bake_verify(
        &fixture("teapot.obj"),
        &late,
        &out,
        options(Interpolation::Linear, Some(5000.0)),
    );
    assert!(
        r.problems.is_empty(),
        "strictly increasing after rounding: {:?}",
        r.problems
    );
    let keys = r.channels[0].3;
    assert!(
        keys < 10_001 && keys > 8_000,
        "{keys} keys from 10001 frames"
    );
}

#[test]
fn bezier_of_degree_30() {
    let poses: Vec<Pose> = (0..=30)
        .map(|i| {
            let f = f64::from(i) / 30.0;
            Pose::new(
                DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 2.5 * f),
                DVec3::new(10.0 * f, 3.0 * (5.0 * f).sin(), 2.0 * (3.0 * f).cos()),
            )
        })
        .collect();
    let weights: Vec<Dual> = (0..=30)
        .map(|i| Dual::new(1.0 + 0.3 * f64::from(i % 3), 0.2 * f64::from(i % 2)))
        .collect();
    let m = BezierMotion::try_new(poses.clone(), weights, 2.0).unwrap();
    let p = DVec3::new(0.5, -1.0, 2.0);
    let traj = point_trajectory(m.curve(), p);
    assert_eq!(traj[0].degree(), 60);
    for j in 0..=50 {
        let t = 2.0 * f64::from(j) / 50.0;
        let exact = m.pose(t).transform_point(p);
        assert!(traj[0].eval(t).distance(exact) < 1e-8, "t {t}");
    }
    assert!(m.pose(0.0).translation.distance(poses[0].translation) < 1e-12);
    assert!(m.pose(2.0).translation.distance(poses[30].translation) < 1e-12);
    let h = 1e-6;
    let (_, d) = m.pose_deriv(0.7, Side::After);
    let fd = (m.pose(0.7 + h).translation - m.pose(0.7 - h).translation) / (2.0 * h);
    assert!((d.translation - fd).length() < 1e-5 * (1.0 + fd.length()));
    // Baked and verified.
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("deg30.json");
    let doc = ratmotion::SpecFile {
        motions: vec![ratmotion::MotionSpec {
            name: None,
            target: None,
            motion: ratmotion::AnyMotion::Bezier(m),
        }],
        single: true,
        warnings: Vec::new(),
    };
    std::fs::write(&spec, doc.to_json().unwrap().to_string()).unwrap();
    for i in [Interpolation::Linear, Interpolation::Cubic] {
        let r = bake_verify(
            &fixture("teapot.obj"),
            &spec,
            &dir.path().join("o.glb"),
            options(i, None),
        );
        assert!(r.passed(), "{} > {}", r.max_error, r.tolerance);
    }
}

#[test]
fn half_turns_between_control_poses() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("half.json");
    // Consecutive controls 180 degrees apart: dot products of exactly 0.
    std::fs::write(
        &spec,
        r#"{"duration": 2, "poses": [
            {"rotation": {"quaternion": [0, 0, 0, 1]}},
            {"translation": [3, 0, 0], "rotation": {"quaternion": [0, 0, 1, 0]}},
            {"translation": [6, 1, 0], "rotation": {"quaternion": [0, 0, 0, -1]}}]}"#,
    )
    .unwrap();
    for i in [Interpolation::Linear, Interpolation::Cubic] {
        let r = bake_verify(
            &fixture("teapot.obj"),
            &spec,
            &dir.path().join("o.glb"),
            options(i, None),
        );
        assert!(r.passed(), "{} > {}", r.max_error, r.tolerance);
        assert!(r.problems.is_empty());
    }
}

#[test]
fn near_zero_q_is_refused_beyond_the_threshold_only() {
    let q0 = DQuat::IDENTITY;
    for (eps, refused) in [(1e-3, false), (1e-8, true)] {
        // -q rotated by eps: Q(1/2) = (q0 + q1)/2 has |Q| about eps/4 of its terms.
        let q1 = -(DQuat::from_rotation_z(eps));
        let r = BezierMotion::try_new(
            vec![Pose::new(q0, DVec3::ZERO), Pose::new(q1, DVec3::X)],
            vec![Dual::ONE, Dual::ONE],
            1.0,
        );
        match (r, refused) {
            (Err(MotionError::Degenerate { time, ratio }), true) => {
                assert!((time - 0.5).abs() < 1e-6 && ratio < 1e-6);
            }
            (Ok(m), false) => {
                // A fast flip through the near-zero, but a valid motion with unit rotations.
                let p = m.pose(0.5);
                assert!((p.rotation.length() - 1.0).abs() < 1e-12);
            }
            (other, _) => panic!("eps {eps}: {other:?}"),
        }
    }
}

#[test]
fn same_inputs_give_byte_identical_outputs_across_runs_and_threads() {
    // Every command that writes a file, each run in a folder of its own (a `.gltf` names its
    // `.bin`), on one thread, on two, and on one again: every file the same, byte for byte.
    let dir = tempfile::tempdir().unwrap();
    let rig = fixture("animations/rig.glb");
    let rig = rig.to_str().unwrap();
    let fig5 = fixture("paper/fig5.json");
    let fig5 = fig5.to_str().unwrap();
    let mut runs: Vec<Vec<(String, Vec<u8>)>> = Vec::new();
    for (k, threads) in ["1", "2", "1"].iter().enumerate() {
        let d = dir.path().join(format!("run{k}"));
        std::fs::create_dir_all(&d).unwrap();
        let hierarchy = fixture("hierarchy.glb");
        let targets = fixture("hierarchy_targets.json");
        let fig6 = fixture("paper/fig6.json");
        let teapot = fixture("teapot.obj");
        let jobs: Vec<Vec<&str>> = vec![
            vec![
                "bake",
                hierarchy.to_str().unwrap(),
                "--motion",
                targets.to_str().unwrap(),
            ],
            vec![
                "bake",
                teapot.to_str().unwrap(),
                "--motion",
                fig5,
                "--interpolation",
                "cubic",
            ],
            vec!["frames", "--motion", fig6.to_str().unwrap(), "--fps", "60"],
            vec!["reduce", rig, "--interpolation", "cubic"],
            vec!["reduce", rig, "--rotations", "short"],
            vec!["fit", rig, "--node", "Head"],
            vec!["preview", "--motion", fig5, "--compare", fig5],
            vec!["plot", "--motion", fig5, "--point", "1", "1", "1"],
        ];
        let names = [
            "hierarchy.glb",
            "teapot.gltf",
            "frames.json",
            "cubic.glb",
            "short.glb",
            "head.json",
            "preview.svg",
            "speed.svg",
        ];
        for (args, name) in jobs.iter().zip(names) {
            let s = Command::new(env!("CARGO_BIN_EXE_ratmotion"))
                .args(args)
                .arg("-o")
                .arg(d.join(name))
                .env("RAYON_NUM_THREADS", threads)
                .output()
                .unwrap();
            assert!(
                s.status.success(),
                "{args:?}: {}",
                String::from_utf8_lossy(&s.stderr)
            );
        }
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        files.sort();
        // The eight outputs and the cubic teapot's `.bin`.
        assert_eq!(
            files.len(),
            9,
            "{:?}",
            files.iter().map(|f| &f.0).collect::<Vec<_>>()
        );
        runs.push(files);
    }
    for w in runs.windows(2) {
        for (a, b) in w[0].iter().zip(&w[1]) {
            assert_eq!(a.0, b.0);
            assert!(a.1 == b.1, "{} differs between runs", a.0);
        }
    }
}
