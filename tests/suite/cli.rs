//! The command-line tool run as a real process in a fresh temporary folder per test.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::{DMat4, DQuat, DVec3, DVec4};
use serde_json::Value;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ratmotion"))
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/paper")
        .join(format!("{name}.json"))
}

fn run(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).output().unwrap()
}

fn ok(dir: &Path, args: &[&str]) -> Output {
    let out = run(dir, args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn read_json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The point at time `t` of a trajectory JSON (rational Bézier pieces), evaluated here by
/// de Casteljau on the homogeneous control points: a route independent of the library.
fn trajectory_point(doc: &Value, t: f64) -> DVec3 {
    let pieces = doc["motions"][0]["pieces"].as_array().unwrap();
    let piece = pieces
        .iter()
        .find(|p| t >= p["start"].as_f64().unwrap() && t <= p["end"].as_f64().unwrap())
        .unwrap();
    let (a, b) = (
        piece["start"].as_f64().unwrap(),
        piece["end"].as_f64().unwrap(),
    );
    let u = (t - a) / (b - a);
    let mut pts: Vec<DVec4> = piece["control_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| DVec4::from_slice(&nums(c)))
        .collect();
    while pts.len() > 1 {
        pts = pts
            .windows(2)
            .map(|w| w[0] * (1.0 - u) + w[1] * u)
            .collect();
    }
    pts[0].truncate() / pts[0].w
}

#[test]
fn frames_json_agrees_with_the_exact_trajectory_and_with_csv() {
    let dir = tempfile::tempdir().unwrap();
    let spec = fixture("fig5");
    let spec = spec.to_str().unwrap();
    ok(
        dir.path(),
        &["frames", "--motion", spec, "--fps", "30", "-o", "f.json"],
    );
    ok(
        dir.path(),
        &["frames", "--motion", spec, "--fps", "30", "-o", "f.csv"],
    );
    ok(
        dir.path(),
        &[
            "trajectory",
            "--motion",
            spec,
            "--point",
            "1",
            "-2",
            "0.5",
            "-o",
            "t.json",
        ],
    );
    let frames = read_json(&dir.path().join("f.json"));
    let traj = read_json(&dir.path().join("t.json"));
    assert_eq!(frames["fps"], 30.0);
    assert_eq!(traj["motions"][0]["pieces"][0]["degree"], 6);
    let list = frames["motions"][0]["frames"].as_array().unwrap();
    assert_eq!(list.len(), 91, "3 s at 30 fps");
    assert_eq!(frames["motions"][0]["name"], "fig5");
    assert_eq!(frames["motions"][0]["target"], Value::Null);
    let p = DVec3::new(1.0, -2.0, 0.5);
    let mut prev: Option<DQuat> = None;
    let mut worst: f64 = 0.0;
    for (k, f) in list.iter().enumerate() {
        let t = f["time"].as_f64().unwrap();
        assert!((t - k as f64 / 30.0).abs() < 1e-12);
        let tr = DVec3::from_slice(&nums(&f["translation"]));
        let q = nums(&f["rotation"]);
        let q = DQuat::from_xyzw(q[0], q[1], q[2], q[3]);
        assert!((q.length() - 1.0).abs() < 1e-14);
        if let Some(prev) = prev {
            assert!(prev.dot(q) > 0.0, "sign flip at frame {k}");
        }
        prev = Some(q);
        let m = DMat4::from_cols_slice(&nums(&f["matrix"]));
        let via_matrix = m.transform_point3(p);
        let via_quat = q * p + tr;
        assert!(via_matrix.distance(via_quat) < 1e-12);
        let exact = trajectory_point(&traj, t);
        worst = worst.max(exact.distance(via_quat));
    }
    assert!(worst < 1e-9, "frames depart from the trajectory by {worst}");
    // CSV carries the same numbers.
    let csv = std::fs::read_to_string(dir.path().join("f.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("motion,time,tx,ty,tz,qx,qy,qz,qw"));
    for (line, f) in lines.zip(list) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v[0], 0.0);
        assert_eq!(v[1], f["time"].as_f64().unwrap());
        assert_eq!(&v[2..5], nums(&f["translation"]).as_slice());
        assert_eq!(&v[5..9], nums(&f["rotation"]).as_slice());
    }
}

#[test]
fn frames_add_the_end_when_off_the_grid_and_write_to_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let spec = fixture("fig6");
    let out = ok(
        dir.path(),
        &[
            "frames",
            "--motion",
            spec.to_str().unwrap(),
            "--fps",
            "3",
            "--format",
            "csv",
            "-o",
            "-",
        ],
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let times: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    // fig6 runs from 0 to 5 s: 0, 1/3, ..., 5 is on the grid (16 frames).
    assert_eq!(times.len(), 16);
    assert_eq!(times[15], 5.0);
    let out = ok(
        dir.path(),
        &[
            "frames",
            "--motion",
            fixture("fig1a").to_str().unwrap(),
            "--fps",
            "2.4",
            "-o",
            "-",
        ],
    );
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let times: Vec<f64> = doc["motions"][0]["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["time"].as_f64().unwrap())
        .collect();
    // 2 s at 2.4 fps: k/2.4 for k = 0..4, then the end.
    assert_eq!(times.len(), 6);
    assert!((times[4] - 4.0 / 2.4).abs() < 1e-15);
    assert_eq!(times[5], 2.0);
    assert!(
        dir.path().read_dir().unwrap().next().is_none(),
        "stdout only"
    );
}

#[test]
fn several_motions_in_one_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("two.json"),
        r#"{"motions": [
            {"name": "a", "target": "Arm", "poses": [{}, {"translation": [1, 0, 0]}]},
            {"kind": "interpolate", "poses": [{"time": 1}, {"time": 2, "translation": [0, 2, 0]}]}
        ]}"#,
    )
    .unwrap();
    ok(
        dir.path(),
        &[
            "frames", "--motion", "two.json", "--fps", "4", "-o", "out.csv",
        ],
    );
    let csv = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 10);
    assert!(rows[..5].iter().all(|r| r.starts_with("0,")));
    assert!(rows[5..].iter().all(|r| r.starts_with("1,")));
    assert!(
        rows[5].starts_with("1,1,"),
        "second motion starts at its first key: {}",
        rows[5]
    );
    ok(
        dir.path(),
        &[
            "frames", "--motion", "two.json", "--fps", "4", "-o", "out.json",
        ],
    );
    let doc = read_json(&dir.path().join("out.json"));
    assert_eq!(doc["motions"][0]["target"], "Arm");
    assert_eq!(doc["motions"][1]["name"], Value::Null);
}

#[test]
fn reparam_writes_a_spec_with_the_same_path_at_another_speed() {
    let dir = tempfile::tempdir().unwrap();
    let spec = fixture("fig2b");
    ok(
        dir.path(),
        &[
            "reparam",
            "--motion",
            spec.to_str().unwrap(),
            "--lambda",
            "2",
            "-o",
            "r.json",
        ],
    );
    let written = read_json(&dir.path().join("r.json"));
    let w: Vec<Vec<f64>> = written["poses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| nums(&p["weight"]))
        .collect();
    assert_eq!(
        w,
        vec![vec![8., 0.], vec![16., 0.], vec![8., 0.], vec![1., 0.]]
    );
    // The identity pose_new(t) = pose_old(s), through the exact trajectories of both specs.
    let point = ["--point", "0.5", "1", "-1"];
    let mut args = vec!["trajectory", "--motion", "r.json", "-o", "new.json"];
    args.extend(point);
    ok(dir.path(), &args);
    let mut args = vec![
        "trajectory",
        "--motion",
        spec.to_str().unwrap(),
        "-o",
        "old.json",
    ];
    args.extend(point);
    ok(dir.path(), &args);
    let (new, old) = (
        read_json(&dir.path().join("new.json")),
        read_json(&dir.path().join("old.json")),
    );
    let (d, lambda) = (3.0, 2.0);
    let mut worst: f64 = 0.0;
    for j in 0..=60 {
        let t = d * f64::from(j) / 60.0;
        let u = t / d;
        let s = u / (lambda * (1.0 - u) + u) * d;
        worst = worst.max(trajectory_point(&new, t).distance(trajectory_point(&old, s)));
    }
    assert!(
        worst < 1e-9,
        "reparameterized trajectory departs by {worst}"
    );
    // Negative or zero lambda: refused, nothing written.
    let out = run(
        dir.path(),
        &[
            "reparam",
            "--motion",
            spec.to_str().unwrap(),
            "--lambda",
            "-1",
            "-o",
            "bad.json",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("positive"));
    assert!(!dir.path().join("bad.json").exists());
}

#[test]
fn bad_specs_exit_2_with_file_and_place_and_leave_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str)] = &[
        ("{\"poses\": [{},\n {\"weight\": 0}]}", "bad.json:2:"),
        (
            "{\"poses\": [{}, {\"rotation\": {\"quaternion\": [0, 0, 0, 0]}}]}",
            "poses[1].rotation",
        ),
        (
            "{\"poses\": [{}, {}], \"colour\": 3}",
            "unknown field `colour`",
        ),
        (
            "{\"kind\": \"interpolate\", \"poses\": [{\"time\": 2}, {\"time\": 1}]}",
            "poses[1].time",
        ),
        (
            "{\"poses\": [{}, {\"weight\": -1}]}",
            "undefined near t = 0.500000 s",
        ),
        ("not json", "bad.json:1:"),
    ];
    for (text, needle) in cases {
        std::fs::write(dir.path().join("bad.json"), text).unwrap();
        for cmd in [
            vec![
                "frames", "--motion", "bad.json", "--fps", "30", "-o", "out.json",
            ],
            vec![
                "trajectory",
                "--motion",
                "bad.json",
                "--point",
                "0",
                "0",
                "0",
                "-o",
                "out.json",
            ],
            vec![
                "reparam", "--motion", "bad.json", "--lambda", "2", "-o", "out.json",
            ],
        ] {
            let out = run(dir.path(), &cmd);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{cmd:?} on {text}: {stderr}");
            assert!(stderr.contains("bad.json"), "{stderr}");
            assert!(stderr.contains(needle), "{text}: {stderr} lacks {needle}");
            assert!(!stderr.contains("panicked"), "{stderr}");
            assert!(!dir.path().join("out.json").exists());
        }
    }
    // A missing spec file.
    let out = run(
        dir.path(),
        &[
            "frames",
            "--motion",
            "nope.json",
            "--fps",
            "30",
            "-o",
            "out.json",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.json"));
    // Reparam of a B-spline: written back as a bspline (an interpolating motion is what is
    // refused: tests/suite/cli_seam.rs).
    std::fs::write(
        dir.path().join("bs.json"),
        r#"{"motions": [{"kind": "bspline", "poses": [{}, {"translation": [1, 0, 0]}, {}]}]}"#,
    )
    .unwrap();
    let out = run(
        dir.path(),
        &[
            "reparam", "--motion", "bs.json", "--lambda", "2", "-o", "bs2.json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let back: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("bs2.json")).unwrap()).unwrap();
    assert_eq!(back["motions"][0]["kind"], "bspline");
    assert!(!dir.path().join("out.json").exists());
}

#[test]
fn bad_flags_and_outputs_are_refused_without_touching_files() {
    let dir = tempfile::tempdir().unwrap();
    let spec_text = std::fs::read(fixture("fig1a")).unwrap();
    std::fs::write(dir.path().join("m.json"), &spec_text).unwrap();
    // The output would overwrite the input.
    let out = run(
        dir.path(),
        &[
            "frames", "--motion", "m.json", "--fps", "30", "-o", "./m.json",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("overwrite an input"));
    assert_eq!(std::fs::read(dir.path().join("m.json")).unwrap(), spec_text);
    // Unknown extension, bad fps, too many frames.
    for (args, needle) in [
        (
            vec![
                "frames", "--motion", "m.json", "--fps", "30", "-o", "out.txt",
            ],
            "extension",
        ),
        (
            vec![
                "frames", "--motion", "m.json", "--fps", "0", "-o", "out.json",
            ],
            "--fps",
        ),
        (
            vec![
                "frames", "--motion", "m.json", "--fps", "-3", "-o", "out.json",
            ],
            "--fps",
        ),
        (
            vec![
                "frames", "--motion", "m.json", "--fps", "1e9", "-o", "out.json",
            ],
            "limit",
        ),
        (
            vec![
                "trajectory",
                "--motion",
                "m.json",
                "--point",
                "1",
                "2",
                "-o",
                "out.json",
            ],
            "--point",
        ),
    ] {
        let out = run(dir.path(), &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!dir.path().join("out.json").exists() && !dir.path().join("out.txt").exists());
    }
    // An existing output is replaced whole, and no temporary file is left behind.
    std::fs::write(dir.path().join("out.json"), "old").unwrap();
    ok(
        dir.path(),
        &[
            "frames", "--motion", "m.json", "--fps", "5", "-o", "out.json",
        ],
    );
    let doc = read_json(&dir.path().join("out.json"));
    assert_eq!(doc["motions"][0]["frames"].as_array().unwrap().len(), 11);
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn frames_at_listed_times() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.txt"), "0.5, 1.25\n-1 9\n").unwrap();
    let spec = fixture("fig1a");
    let out = ok(
        dir.path(),
        &[
            "frames",
            "--motion",
            spec.to_str().unwrap(),
            "--at",
            "t.txt",
            "-o",
            "-",
        ],
    );
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["fps"], Value::Null);
    let frames = doc["motions"][0]["frames"].as_array().unwrap();
    let times: Vec<f64> = frames.iter().map(|f| f["time"].as_f64().unwrap()).collect();
    assert_eq!(times, vec![0.5, 1.25, -1.0, 9.0]);
    // Outside the domain the motion holds its end poses.
    let grid = ok(
        dir.path(),
        &[
            "frames",
            "--motion",
            spec.to_str().unwrap(),
            "--fps",
            "4",
            "-o",
            "-",
        ],
    );
    let grid: Value = serde_json::from_slice(&grid.stdout).unwrap();
    let g = grid["motions"][0]["frames"].as_array().unwrap();
    assert_eq!(frames[0]["translation"], g[2]["translation"]);
    assert_eq!(frames[2]["translation"], g[0]["translation"]);
    assert_eq!(frames[3]["translation"], g[8]["translation"]);
    std::fs::write(dir.path().join("bad.txt"), "0.5 x").unwrap();
    let r = run(
        dir.path(),
        &[
            "frames",
            "--motion",
            spec.to_str().unwrap(),
            "--at",
            "bad.txt",
            "-o",
            "o.json",
        ],
    );
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("bad.txt: time 2 (`x`)"));
    assert!(!dir.path().join("o.json").exists());
}
