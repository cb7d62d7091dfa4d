//! `bake`, `verify` and `info` run as real processes in a fresh temporary folder per test.
#![allow(clippy::cast_possible_truncation)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixture(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ratmotion"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn bake_verify_and_info_with_a_json_summary() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = run(
        d,
        &[
            "bake",
            &fixture("teapot.obj"),
            "--motion",
            &fixture("paper/fig6.json"),
            "-o",
            "t.glb",
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["animation"], "fig6");
    assert_eq!(summary["interpolation"], "LINEAR");
    let keys = summary["channels"][0]["keys"].as_u64().unwrap();
    let tol = summary["tolerance"].as_f64().unwrap();
    assert!(summary["channels"][0]["max_error"].as_f64().unwrap() <= tol);
    let size = std::fs::metadata(d.join("t.glb")).unwrap().len();
    assert_eq!(summary["files"][0][1].as_u64().unwrap(), size);
    // verify: exit 0 within tolerance, 1 beyond a tighter one.
    let v = run(
        d,
        &[
            "verify",
            "t.glb",
            "--motion",
            &fixture("paper/fig6.json"),
            "--input",
            &fixture("teapot.obj"),
            "--json",
        ],
    );
    assert_eq!(v.status.code(), Some(0), "{}", stderr(&v));
    let report: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
    assert!(report["max_error"].as_f64().unwrap() <= tol);
    let v = run(
        d,
        &[
            "verify",
            "t.glb",
            "--motion",
            &fixture("paper/fig6.json"),
            "--input",
            &fixture("teapot.obj"),
            "--tolerance",
            "1e-6",
        ],
    );
    assert_eq!(v.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&v.stdout).contains("FAILED"));
    // info.
    let i = run(d, &["info", "t.glb", "--json"]);
    assert!(i.status.success());
    let info: serde_json::Value = serde_json::from_slice(&i.stdout).unwrap();
    let anim = &info["animations"][0];
    assert_eq!(anim["name"], "fig6");
    assert_eq!(anim["duration"], 5.0);
    assert_eq!(anim["channels"][0]["keys"].as_u64().unwrap(), keys);
    assert_eq!(anim["channels"][1]["interpolation"], "LINEAR");
    let text = run(d, &["info", "t.glb"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("animation `fig6`: 5"));
    // --quiet prints nothing; --embed gives a single .gltf.
    let q = run(
        d,
        &[
            "bake",
            &fixture("hierarchy.glb"),
            "--motion",
            &fixture("paper/fig1a.json"),
            "-o",
            "e.gltf",
            "--embed",
            "--quiet",
        ],
    );
    assert!(q.status.success() && q.stdout.is_empty() && q.stderr.is_empty());
    assert!(!d.join("e.bin").exists());
    let e: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("e.gltf")).unwrap()).unwrap();
    assert!(e["buffers"][0]["uri"]
        .as_str()
        .unwrap()
        .starts_with("data:application/octet-stream;base64,"));
    let v = run(
        d,
        &[
            "verify",
            "e.gltf",
            "--motion",
            &fixture("paper/fig1a.json"),
            "--input",
            &fixture("hierarchy.glb"),
        ],
    );
    assert_eq!(
        v.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&v.stdout)
    );
}

#[test]
fn bad_bakes_exit_2_with_a_clear_message_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("missing_target.json"),
        r#"{"target": "Elbow", "poses": [{}, {}]}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("two.json"),
        r#"{"motions": [{"poses": [{}, {}]}, {"poses": [{}, {}]}]}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("targeted.json"),
        r#"{"target": "Body", "poses": [{}, {}]}"#,
    )
    .unwrap();
    std::fs::write(d.join("twice.json"), r#"{"motions": [{"target": "Arm", "poses": [{}, {}]}, {"target": "Arm", "poses": [{}, {}]}]}"#).unwrap();
    std::fs::write(d.join("junk.glb"), b"glTF\x02\x00\x00\x00\x08\x00\x00\x00").unwrap();
    std::fs::copy(fixture("hierarchy.glb"), d.join("h.glb")).unwrap();
    let fig1 = fixture("paper/fig1a.json");
    let teapot = fixture("teapot.obj");
    let hier = fixture("hierarchy.gltf");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "bake",
                &hier,
                "--motion",
                "missing_target.json",
                "-o",
                "out.glb",
            ],
            "no node is named `Elbow`; the nodes are: `Arm`, `Base`, `Eye`, `Finger`, `Hand`",
        ),
        (
            vec!["bake", &teapot, "--motion", "two.json", "-o", "out.glb"],
            "exactly one motion",
        ),
        (
            vec![
                "bake",
                &teapot,
                "--motion",
                "targeted.json",
                "-o",
                "out.glb",
            ],
            "no `target`",
        ),
        (
            vec!["bake", &hier, "--motion", "twice.json", "-o", "out.glb"],
            "drive the same node",
        ),
        (
            vec!["bake", "h.glb", "--motion", &fig1, "-o", "h.glb"],
            "overwrite an input",
        ),
        (
            vec!["bake", "nothere.obj", "--motion", &fig1, "-o", "out.glb"],
            "nothere.obj: cannot read",
        ),
        (
            vec!["bake", "junk.glb", "--motion", &fig1, "-o", "out.glb"],
            "junk.glb: byte 8",
        ),
        (
            vec![
                "bake",
                &teapot,
                "--motion",
                &fig1,
                "-o",
                "out.glb",
                "--player",
                "blender",
                "--interpolation",
                "cubic",
            ],
            "discards",
        ),
        (
            vec![
                "bake",
                &teapot,
                "--motion",
                &fig1,
                "-o",
                "out.glb",
                "--interpolation",
                "cubic",
                "--dense",
                "--fps",
                "30",
            ],
            "LINEAR",
        ),
        (
            vec![
                "bake",
                &teapot,
                "--motion",
                &fig1,
                "-o",
                "out.glb",
                "--tolerance",
                "-1",
            ],
            "--tolerance",
        ),
        (
            vec![
                "bake",
                &teapot,
                "--motion",
                &fig1,
                "-o",
                "out.glb",
                "--tolerance",
                "1e-12",
            ],
            "f32",
        ),
        (
            vec!["bake", &teapot, "--motion", &fig1, "-o", "out.fbx"],
            ".glb or .gltf",
        ),
        (
            vec![
                "bake", &teapot, "--motion", &fig1, "-o", "out.glb", "--embed",
            ],
            "--embed",
        ),
        (
            vec!["bake", &teapot, "--motion", "nope.json", "-o", "out.glb"],
            "nope.json",
        ),
    ];
    let before = std::fs::read(d.join("h.glb")).unwrap();
    for (args, needle) in cases {
        let o = run(d, &args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
        assert!(!err.contains("panicked"), "{err}");
        for f in ["out.glb", "out.fbx", "out.bin"] {
            assert!(!d.join(f).exists(), "{args:?} left {f}");
        }
    }
    assert_eq!(
        std::fs::read(d.join("h.glb")).unwrap(),
        before,
        "the input is untouched"
    );
    let leftovers: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn off_curve_linear_bakes_verify_within_with_the_bake_s_certified_bound() {
    // LINEAR keys placed off the curve deviate near the tolerance along whole segments; with
    // 16-bit rotations their norm adds to it. verify certifies each file within, by the same
    // bound that bake reports, for the glTF player and Blender's.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for motion in ["paper/fig2b.json", "paper/fig4.json", "paper/fig6.json"] {
        for extra in [&[][..], &["--rotations", "short"], &["--player", "blender"]] {
            let mut args = vec![
                "bake",
                "--motion",
                "-o",
                "o.glb",
                "--interpolation",
                "linear",
                "--json",
            ];
            let (teapot, spec) = (fixture("teapot.obj"), fixture(motion));
            args.insert(1, &teapot);
            args.insert(3, &spec);
            args.extend_from_slice(extra);
            let out = run(d, &args);
            assert!(out.status.success(), "{motion} {extra:?}: {}", stderr(&out));
            let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            let baked = summary["channels"][0]["certified_error"].as_f64().unwrap();
            let tol = summary["tolerance"].as_f64().unwrap();
            assert!(baked <= tol, "{motion} {extra:?}: {baked:e} beyond {tol:e}");
            let mut args = vec!["verify", "o.glb", "--motion", &spec, "--input", &teapot];
            args.push("--json");
            if extra.first() == Some(&"--player") {
                args.extend_from_slice(extra);
            }
            let v = run(d, &args);
            assert_eq!(
                v.status.code(),
                Some(0),
                "{motion} {extra:?}: {}",
                stderr(&v)
            );
            let report: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
            assert_eq!(report["outcome"], "within", "{motion} {extra:?}");
            let verified = report["certified_error"].as_f64().unwrap();
            assert!(
                (verified - baked).abs() <= 1e-3 * tol,
                "{motion} {extra:?}: verify {verified:e}, bake {baked:e}"
            );
        }
    }
}
