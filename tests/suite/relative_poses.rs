//! Poses relative to a node's rest pose (issue #25) on Blender's rig
//! (`fixtures/animations/rig.glb`, by `blender_make.py`: `Spine` -> `Neck` -> `Head`, a column
//! skinned to them): `{"node": "Head", "translate": T, "rotate": R}` is `N . T . R`, the
//! bone's rest pose moved and turned in its own frame, as Blender's pose mode turns a bone.
//! The bake of such a spec is compared with the pose computed here from the file's own numbers
//! with nalgebra (not the crate's glam), and with the bake of the same poses written out as
//! absolute ones; then the warning for mixed poses, the refusals at their lines, and `fit`
//! then `bake` at the animation's own times.

#![allow(clippy::cast_possible_truncation)]

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Output;

use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use serde_json::{json, Value};

fn rig() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/animations/rig.glb")
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    common::bin().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A node's rest translation and rotation, as the rig's JSON writes them.
fn rest(json: &Value, name: &str) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let n = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["name"] == name)
        .unwrap();
    let t = nums(&n["translation"]);
    let q = nums(&n["rotation"]);
    (
        Vector3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2])),
    )
}

/// The f32 keys (times, translations, rotations) that animation `name` of a file sets on
/// node `node`.
fn keys(path: &Path, name: &str, node: &str) -> (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (json, bin) = common::gltf_parts(path);
    let node = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .position(|n| n["name"] == node)
        .unwrap();
    let a = json["animations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == name)
        .unwrap();
    let floats = |acc: usize| -> Vec<f64> {
        common::accessor_bytes(&json, &bin, acc)
            .chunks_exact(4)
            .map(|b| f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])))
            .collect()
    };
    let (mut times, mut ts, mut rs) = (Vec::new(), Vec::new(), Vec::new());
    for c in a["channels"].as_array().unwrap() {
        if common::index(&c["target"]["node"]) != node {
            continue;
        }
        let s = &a["samplers"][common::index(&c["sampler"])];
        times = floats(common::index(&s["input"]));
        let v = floats(common::index(&s["output"]));
        match c["target"]["path"].as_str().unwrap() {
            "translation" => ts = v.chunks(3).map(<[f64]>::to_vec).collect(),
            "rotation" => rs = v.chunks(4).map(<[f64]>::to_vec).collect(),
            _ => {}
        }
    }
    (times, ts, rs)
}

fn bake(spec: &Path, out: &Path) -> Output {
    run(&[
        "bake".as_ref(),
        rig().as_os_str(),
        "--motion".as_ref(),
        spec.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ])
}

#[test]
fn a_head_turned_forty_degrees_from_rest_bakes_as_the_pose_computed_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let (json, _) = common::glb_parts(&rig());
    let (t, q) = rest(&json, "Head");
    // N . T(translate) . R(rotate), by nalgebra: the bone moved 5 cm along its own y, then
    // turned 40 degrees about its own x.
    let turn = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 40f64.to_radians());
    let moved = Vector3::new(0.0, 0.05, 0.0);
    let n = Translation3::from(t) * q;
    let p = n * Translation3::from(moved) * turn;
    let (pt, pq) = (p.translation.vector, p.rotation);
    let relative = dir.path().join("relative.json");
    std::fs::write(
        &relative,
        json!({"target": "Head", "duration": 1, "poses": [
            {"node": "Head"},
            {"node": "Head", "translate": [0, 0.05, 0], "rotate": {"axis": [1, 0, 0], "angle_deg": 40}}
        ]})
        .to_string(),
    )
    .unwrap();
    let quat = |q: &UnitQuaternion<f64>| json!({"quaternion": [q.i, q.j, q.k, q.w]});
    let absolute = dir.path().join("absolute.json");
    std::fs::write(
        &absolute,
        json!({"target": "Head", "duration": 1, "poses": [
            {"translation": [t.x, t.y, t.z], "rotation": quat(&q)},
            {"translation": [pt.x, pt.y, pt.z], "rotation": quat(&pq)}
        ]})
        .to_string(),
    )
    .unwrap();
    let (rel_out, abs_out) = (dir.path().join("rel.glb"), dir.path().join("abs.glb"));
    for (spec, out) in [(&relative, &rel_out), (&absolute, &abs_out)] {
        let o = bake(spec, out);
        assert!(o.status.success(), "{}", stderr(&o));
        let v = run(&[
            "verify".as_ref(),
            out.as_os_str(),
            "--motion".as_ref(),
            spec.as_os_str(),
            "--input".as_ref(),
            rig().as_os_str(),
        ]);
        assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    }
    let (times, ts, rs) = keys(&rel_out, "relative", "Head");
    assert_eq!((times[0], *times.last().unwrap()), (0.0, 1.0));
    // The last key is the pose computed by hand (to f32), the first the rest pose.
    let last_t = ts.last().unwrap();
    assert!((Vector3::new(last_t[0], last_t[1], last_t[2]) - pt).norm() < 1e-6);
    let r = rs.last().unwrap();
    let played = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
    assert!(played.angle_to(&pq) < 1e-6, "{}", played.angle_to(&pq));
    let r0 = &rs[0];
    let first = UnitQuaternion::from_quaternion(Quaternion::new(r0[3], r0[0], r0[1], r0[2]));
    assert!(first.angle_to(&q) < 1e-6);
    // The turn is about the bone's own origin: the head's tip (0.3 m up its y) swings by the
    // chord of 40 degrees, from wherever the translate put it.
    let tip = Vector3::new(0.0, 0.3, 0.0);
    let swing = (p * nalgebra::Point3::from(tip)
        - (n * Translation3::from(moved)) * nalgebra::Point3::from(tip))
    .norm();
    assert!(
        (swing - 2.0 * 0.3 * 20f64.to_radians().sin()).abs() < 1e-12,
        "{swing}"
    );
    // The same keys as the poses written out absolutely.
    let (times_a, ts_a, rs_a) = keys(&abs_out, "absolute", "Head");
    assert_eq!(times, times_a);
    let off = |a: &[Vec<f64>], b: &[Vec<f64>]| {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| x.iter().zip(y).map(|(u, v)| (u - v).abs()))
            .fold(0.0f64, f64::max)
    };
    assert!(off(&ts, &ts_a) < 1e-6 && off(&rs, &rs_a) < 1e-6);
}

#[test]
fn a_motion_mixing_node_and_absolute_poses_is_baked_with_a_warning_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("mixed.json");
    std::fs::write(
        &spec,
        r#"{"target": "Head", "poses": [{"node": "Neck"}, {"rotation": {"axis": [1, 0, 0], "angle_deg": 40}}]}"#,
    )
    .unwrap();
    let out = dir.path().join("out.glb");
    let o = bake(&spec, &out);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    let warning = e
        .lines()
        .find(|l| l.contains("absolute beside the node poses"))
        .unwrap_or_else(|| panic!("no warning in {e}"));
    assert!(warning.starts_with("ratmotion: warning: "), "{warning}");
    assert!(
        warning.contains("mixed.json")
            && warning.contains("poses[1] is absolute")
            && warning.contains("poses[0] (`Neck`)"),
        "{warning}"
    );
    assert!(
        warning.contains(r#"{"node": "Neck", "rotate": ...}"#),
        "{warning}"
    );
    // Quiet is quiet.
    let q = run(&[
        "bake".as_ref(),
        rig().as_os_str(),
        "--motion".as_ref(),
        spec.as_os_str(),
        "-o".as_ref(),
        dir.path().join("q.glb").as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(q.status.success() && q.stderr.is_empty(), "{}", stderr(&q));
}

#[test]
fn an_error_in_a_pose_points_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "{\n \"target\": \"Head\",\n \"poses\": [\n  {\"node\": \"Head\"},\n  {\"node\": \"Head\", \"rotation\": {\"axis\": [1, 0, 0], \"angle_deg\": 40}}\n ]\n}\n",
            ":5:",
            "poses[1].node: a pose has `node` or an absolute `translation`/`rotation`, never both",
        ),
        (
            "{\n \"target\": \"Head\",\n \"poses\": [\n  {\"node\": \"Head\"},\n\n  {\"rotate\": {\"axis\": [1, 0, 0], \"angle_deg\": 40}}\n ]\n}\n",
            ":6:",
            "poses[1].rotate: `rotate` is relative to a node's rest pose",
        ),
        (
            "{\"motions\": [\n {\"target\": \"Head\", \"poses\": [{\"node\": \"Head\"}, {\"node\": \"Head\"}]},\n {\"target\": \"Neck\", \"poses\": [\n   {\"node\": \"Neck\"},\n   {\"node\": \"Nek\"}]}\n]}\n",
            ":5:",
            "motions[1].poses[1].node: ",
        ),
        (
            "{\n \"target\": \"Head\",\n \"start\": -1,\n \"poses\": [{\"node\": \"Head\"}, {\"node\": \"Head\"}]\n}\n",
            ":3:",
            "start: expected a time of at least 0 seconds",
        ),
    ];
    for (k, (text, line, says)) in cases.iter().enumerate() {
        let spec = dir.path().join(format!("bad{k}.json"));
        std::fs::write(&spec, text).unwrap();
        let out = dir.path().join(format!("out{k}.glb"));
        let o = bake(&spec, &out);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains(&format!("bad{k}.json{line}")) && e.contains(says),
            "{k}: {e}"
        );
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(!out.exists());
    }
}

#[test]
fn bake_help_shows_the_relative_pose() {
    let o = run(&["bake".as_ref(), "--help".as_ref()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    assert!(text.contains(r#"{"node": "Head", "rotate": {"axis": [1, 0, 0], "angle_deg": 40}, "translate": [0, 0.1, 0]}"#), "{text}");
    assert!(text.contains("N . T(translate) . R(rotate)"), "{text}");
}

/// The point `p` of a node's frame in its parent's frame, under LINEAR keys played at `t`
/// (lerp, and nalgebra's slerp), each channel held outside its keys.
fn played(
    keys: &(Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>),
    t: f64,
    p: Vector3<f64>,
) -> Vector3<f64> {
    let (times, ts, rs) = keys;
    let k = times
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(times.len() - 2);
    let u = ((t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0);
    let v = |a: &[f64]| Vector3::new(a[0], a[1], a[2]);
    let q = |a: &[f64]| UnitQuaternion::from_quaternion(Quaternion::new(a[3], a[0], a[1], a[2]));
    let tr = v(&ts[k]).lerp(&v(&ts[k + 1]), u);
    let (a, mut b) = (q(&rs[k]), q(&rs[k + 1]));
    if a.coords.dot(&b.coords) < 0.0 {
        b = UnitQuaternion::new_unchecked(-b.into_inner());
    }
    tr + a.slerp(&b, u) * p
}

#[test]
fn fit_then_bake_plays_at_the_animations_own_times_within_its_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("nod.json");
    let f = run(&[
        "fit".as_ref(),
        rig().as_os_str(),
        "--node".as_ref(),
        "Head".as_ref(),
        "-o".as_ref(),
        spec.as_os_str(),
        "--json".as_ref(),
    ]);
    assert!(f.status.success(), "{}", stderr(&f));
    let report: Value = serde_json::from_slice(&f.stdout).unwrap();
    let written: Value = serde_json::from_slice(&std::fs::read(&spec).unwrap()).unwrap();
    // The spec starts where the animation does: Blender's frame 1 at 24 fps.
    let start = written["start"].as_f64().unwrap();
    assert!((start - 1.0 / 24.0).abs() < 1e-7, "{written}");
    let out = dir.path().join("baked.glb");
    let b = run(&[
        "bake".as_ref(),
        rig().as_os_str(),
        "--motion".as_ref(),
        spec.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--json".as_ref(),
    ]);
    assert!(b.status.success(), "{}", stderr(&b));
    let baked: Value = serde_json::from_slice(&b.stdout).unwrap();
    // One default tolerance for the node, whichever command takes it.
    let (tf, tb) = (
        report["tolerance"].as_f64().unwrap(),
        baked["tolerance"].as_f64().unwrap(),
    );
    assert!((tf - tb).abs() <= 1e-6 * tb, "fit {tf}, bake {tb}");
    assert_eq!(report["tolerance_basis"], "diagonal");
    // The bake runs over the animation's own key times.
    let original = keys(&rig(), "Nod", "Head");
    let rebaked = keys(&out, "nod", "Head");
    let f32s = |x: f64| f64::from(x as f32);
    assert_eq!(f32s(rebaked.0[0]), original.0[0]);
    assert_eq!(
        f32s(*rebaked.0.last().unwrap()),
        *original.0.last().unwrap()
    );
    // Played at the input's key times, the two agree within the fit's and the bake's
    // tolerances at the head's tip and at its origin.
    let mut worst = 0.0f64;
    for &t in &original.0 {
        for p in [Vector3::zeros(), Vector3::new(0.0, 0.3, 0.0)] {
            worst = worst.max((played(&original, t, p) - played(&rebaked, t, p)).norm());
        }
    }
    assert!(worst <= tf + tb, "{worst} > {tf} + {tb}");
    assert!(worst > 0.0);
}
