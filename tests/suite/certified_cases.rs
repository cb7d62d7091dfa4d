//! Narrow turns that sampled checks miss (issue #12): a cubic B-spline motion whose poses are
//! all the identity but one, turned 40 degrees, with knots clustered around it at several
//! positions and widths down to 1e-5 of the duration. The certified bake must meet the
//! tolerance, measured here by playing the written keys (read back with the gltf crate,
//! interpolated with glam's slerp) densely around the turn; `verify` must fail a 30 fps dense
//! bake of the same motion, which its uniform samples alone can miss.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DQuat, DVec3};
use serde_json::{json, Value};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ratmotion"))
}

fn teapot() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/teapot.obj")
}

fn turn_spec(dir: &Path, c: f64, d: f64, axis: [f64; 3], shift: [f64; 3]) -> PathBuf {
    let mut poses = vec![json!({"translation": shift}); 9];
    poses[4] = json!({
        "translation": [shift[0] + 0.5, shift[1], shift[2]],
        "rotation": {"axis": axis, "angle_deg": 40}
    });
    let spec = json!({
        "name": "turn", "kind": "bspline", "duration": 1.0, "degree": 3,
        "knots": [0, 0, 0, 0, c - d, c - d / 2.0, c, c + d / 2.0, c + d, 1, 1, 1, 1],
        "poses": poses,
    });
    let p = dir.join(format!("turn_{c}_{d}.json"));
    std::fs::write(&p, spec.to_string()).unwrap();
    p
}

/// Keys of the one LINEAR translation and rotation channel pair, and the meshes' box.
fn read_back(path: &Path) -> (Vec<f64>, Vec<DVec3>, Vec<DQuat>, [DVec3; 2]) {
    let doc = gltf::Gltf::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let blob = doc.blob.clone().unwrap();
    let anim = doc.animations().next().unwrap();
    let (mut times, mut tr, mut rot) = (Vec::new(), Vec::new(), Vec::new());
    for ch in anim.channels() {
        let r = ch.reader(|b| (b.index() == 0).then_some(blob.as_slice()));
        times = r.read_inputs().unwrap().map(f64::from).collect();
        match r.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::Translations(v) => {
                tr = v.map(|x| DVec3::from(x.map(f64::from))).collect();
            }
            gltf::animation::util::ReadOutputs::Rotations(v) => {
                rot = v
                    .into_f32()
                    .map(|x| DQuat::from_array(x.map(f64::from)))
                    .collect();
            }
            _ => {}
        }
    }
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for m in doc.meshes() {
        for p in m.primitives() {
            let b = p.bounding_box();
            lo = lo.min(DVec3::from(b.min.map(f64::from)));
            hi = hi.max(DVec3::from(b.max.map(f64::from)));
        }
    }
    (times, tr, rot, [lo, hi])
}

/// The largest distance, at the box corners, between the exact poses (`ratmotion frames --at`)
/// and the keys played by glam's slerp, at `times`.
fn played_error(spec: &Path, glb: &Path, times: &[f64]) -> f64 {
    let (keys, tr, rot, [lo, hi]) = read_back(glb);
    let list = glb.with_extension("times.json");
    std::fs::write(&list, serde_json::to_string(times).unwrap()).unwrap();
    let out = bin()
        .arg("frames")
        .arg("--motion")
        .arg(spec)
        .arg("--at")
        .arg(&list)
        .args(["-o", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let frames: Value = serde_json::from_slice(&out.stdout).unwrap();
    let frames = frames["motions"][0]["frames"].as_array().unwrap().clone();
    let corners: Vec<DVec3> = (0..8)
        .map(|i| {
            DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let mut worst = 0.0f64;
    for (t, f) in times.iter().zip(&frames) {
        let v = |k: &str| -> Vec<f64> {
            f[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let (et, er) = (v("translation"), v("rotation"));
        let exact_t = DVec3::new(et[0], et[1], et[2]);
        let exact_r = DQuat::from_xyzw(er[0], er[1], er[2], er[3]);
        let k = keys.partition_point(|&x| x <= *t).clamp(1, keys.len() - 1) - 1;
        let u = ((t - keys[k]) / (keys[k + 1] - keys[k])).clamp(0.0, 1.0);
        let pt = tr[k].lerp(tr[k + 1], u);
        let pr = rot[k].normalize().slerp(rot[k + 1].normalize(), u);
        for &c in &corners {
            worst = worst.max((exact_r * c + exact_t - (pr * c + pt)).length());
        }
    }
    worst
}

#[test]
fn narrow_turns_are_baked_within_the_tolerance_and_dense_bakes_fail_verify() {
    let dir = std::env::temp_dir().join(format!("ratmotion-narrow-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (0.4637, 5e-4, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]),
        (0.1, 1e-5, [0.0, 0.0, 1.0], [3.0, -2.0, 1.0]),
        (0.9, 1e-4, [1.0, 1.0, 0.0], [0.0, 0.0, 0.0]),
        (0.5123, 2e-5, [0.0, 1.0, 0.0], [-4.0, 0.0, 2.0]),
        (0.3, 3e-3, [1.0, 0.0, 0.0], [0.0, 5.0, 0.0]),
    ];
    for (c, d, axis, shift) in cases {
        let spec = turn_spec(&dir, c, d, axis, shift);
        let glb = dir.join(format!("turn_{c}_{d}.glb"));
        let o = bin()
            .arg("bake")
            .arg(teapot())
            .arg("--motion")
            .arg(&spec)
            .arg("-o")
            .arg(&glb)
            .arg("--json")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let report: Value = serde_json::from_slice(&o.stdout).unwrap();
        let tol = report["tolerance"].as_f64().unwrap();
        let certified = report["certified_error"].as_f64().unwrap();
        assert!(certified <= tol, "c = {c}, d = {d}: {report}");
        // Dense times across the turn and uniform ones elsewhere.
        let mut times: Vec<f64> = (0..=2000)
            .map(|j| (c - 3.0 * d) + 6.0 * d * f64::from(j) / 2000.0)
            .chain((0..=500).map(|j| f64::from(j) / 500.0))
            .filter(|t| (0.0..=1.0).contains(t))
            .collect();
        times.sort_by(f64::total_cmp);
        let e = played_error(&spec, &glb, &times);
        assert!(
            e <= tol * (1.0 + 1e-6),
            "c = {c}, d = {d}: played {e} beyond the tolerance {tol}"
        );
        assert!(
            e <= certified * (1.0 + 1e-6),
            "c = {c}, d = {d}: {e} > {certified}"
        );

        // The same motion baked densely at 30 fps: verify must fail it.
        let dense = dir.join(format!("dense_{c}_{d}.glb"));
        let o = bin()
            .arg("bake")
            .arg(teapot())
            .arg("--motion")
            .arg(&spec)
            .arg("-o")
            .arg(&dense)
            .args(["--dense", "--fps", "30"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v = bin()
            .arg("verify")
            .arg(&dense)
            .arg("--motion")
            .arg(&spec)
            .arg("--input")
            .arg(teapot())
            .arg("--json")
            .output()
            .unwrap();
        assert_eq!(
            v.status.code(),
            Some(1),
            "c = {c}, d = {d}: verify passed a dense bake"
        );
        let r: Value = serde_json::from_slice(&v.stdout).unwrap();
        assert!(r["certified_error"].as_f64().unwrap() > tol, "{r}");
    }
}
