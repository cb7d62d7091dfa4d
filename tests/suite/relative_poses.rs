//! Poses relative to a node's rest pose (issue #25) on Blender's rig
//! (`fixtures/animations/rig.glb`, by `blender_make.py`: `Spine` -> `Neck` -> `Head`, a column
//! skinned to them): `{"node": "Head", "translate": T, "rotate": R}` is `N . T . R`, the
//! bone's rest pose moved and turned in its own frame, as Blender's pose mode turns a bone.
//! The bake of such a spec is compared with the pose computed here from the file's own numbers
//! by hand with 4x4 matrices and quaternion products (not the crate's glam), and with the bake
//! of the same poses written out as
//! absolute ones; then the warning for mixed poses, the refusals at their lines, and `fit`
//! then `bake` at the animation's own times.

#![allow(clippy::cast_possible_truncation)]

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::{json, Value};

/// A vector, and a quaternion `[x, y, z, w]`, as plain arrays: the pose is computed here by
/// hand, not with the crate's glam.
type V3 = [f64; 3];
type Q = [f64; 4];
type M4 = [[f64; 4]; 4];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: V3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// The Hamilton product `a b`.
fn qmul(a: Q, b: Q) -> Q {
    let ([ax, ay, az, aw], [bx, by, bz, bw]) = (a, b);
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn qdot(a: Q, b: Q) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The angle between two rotations.
fn angle_between(a: Q, b: Q) -> f64 {
    let n = qdot(a, a).sqrt() * qdot(b, b).sqrt();
    2.0 * (qdot(a, b).abs() / n).min(1.0).acos()
}

/// The matrix of the translation `t` after the rotation `q` (unit).
fn matrix(t: V3, q: Q) -> M4 {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
            t[0],
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
            t[1],
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
            t[2],
        ],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

fn mmul(a: &M4, b: &M4) -> M4 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|k| a[i][k] * b[k][j]).sum()))
}

fn apply(m: &M4, p: V3) -> V3 {
    std::array::from_fn(|i| m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3])
}

/// Slerp from `a` to `b` (unit, on the short arc) at `u`.
fn slerp(a: Q, mut b: Q, u: f64) -> Q {
    if qdot(a, b) < 0.0 {
        b = b.map(|x| -x);
    }
    let c = qdot(a, b).min(1.0);
    let th = c.acos();
    if th < 1e-12 {
        return a;
    }
    let (wa, wb) = (((1.0 - u) * th).sin() / th.sin(), (u * th).sin() / th.sin());
    std::array::from_fn(|i| wa * a[i] + wb * b[i])
}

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
fn rest(json: &Value, name: &str) -> (V3, Q) {
    let n = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["name"] == name)
        .unwrap();
    let t = nums(&n["translation"]);
    let q = nums(&n["rotation"]);
    let n = qdot([q[0], q[1], q[2], q[3]], [q[0], q[1], q[2], q[3]]).sqrt();
    ([t[0], t[1], t[2]], [q[0] / n, q[1] / n, q[2] / n, q[3] / n])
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
    // N . T(translate) . R(rotate), by hand: the bone moved 5 cm along its own y, then
    // turned 40 degrees about its own x. The pose's rotation is the product of the rest's and
    // the turn's; its translation the rest's plus the turned move; the matrices say the same.
    let half = 20f64.to_radians();
    let turn = [half.sin(), 0.0, 0.0, half.cos()];
    let moved = [0.0, 0.05, 0.0];
    let n = matrix(t, q);
    let moved_n = mmul(&n, &matrix(moved, [0.0, 0.0, 0.0, 1.0]));
    let p = mmul(&moved_n, &matrix([0.0; 3], turn));
    let pq = qmul(q, turn);
    let pt = apply(&n, moved);
    let by_product = matrix(pt, pq);
    for i in 0..4 {
        for j in 0..4 {
            assert!(
                (by_product[i][j] - p[i][j]).abs() < 1e-12,
                "{by_product:?} {p:?}"
            );
        }
    }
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
    let quat = |q: &Q| json!({"quaternion": q});
    let absolute = dir.path().join("absolute.json");
    std::fs::write(
        &absolute,
        json!({"target": "Head", "duration": 1, "poses": [
            {"translation": t, "rotation": quat(&q)},
            {"translation": pt, "rotation": quat(&pq)}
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
    assert!(norm(sub([last_t[0], last_t[1], last_t[2]], pt)) < 1e-6);
    let r = rs.last().unwrap();
    let played = [r[0], r[1], r[2], r[3]];
    let off = angle_between(played, pq);
    assert!(off < 1e-6, "{off}");
    let r0 = &rs[0];
    assert!(angle_between([r0[0], r0[1], r0[2], r0[3]], q) < 1e-6);
    // The turn is about the bone's own origin: the head's tip (0.3 m up its y) swings by the
    // chord of 40 degrees, from wherever the translate put it.
    let tip = [0.0, 0.3, 0.0];
    let swing = norm(sub(apply(&p, tip), apply(&moved_n, tip)));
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
/// (lerp, and slerp by hand), each channel held outside its keys.
fn played(keys: &(Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>), t: f64, p: V3) -> V3 {
    let (times, ts, rs) = keys;
    let k = times
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(times.len() - 2);
    let u = ((t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0);
    let tr: V3 = std::array::from_fn(|i| ts[k][i] + u * (ts[k + 1][i] - ts[k][i]));
    let q = |a: &[f64]| {
        let n = (a.iter().map(|x| x * x).sum::<f64>()).sqrt();
        [a[0] / n, a[1] / n, a[2] / n, a[3] / n]
    };
    apply(&matrix(tr, slerp(q(&rs[k]), q(&rs[k + 1]), u)), p)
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
        for p in [[0.0; 3], [0.0, 0.3, 0.0]] {
            worst = worst.max(norm(sub(played(&original, t, p), played(&rebaked, t, p))));
        }
    }
    assert!(worst <= tf + tb, "{worst} > {tf} + {tb}");
    assert!(worst > 0.0);
}
