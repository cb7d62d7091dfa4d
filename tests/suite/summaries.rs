//! Summaries and flags (issue #25), run as the real binary: one name for an unnamed
//! animation (`animations[i]`) in every command, key counts over all channels, durations to a
//! millisecond, at most about ten lines per file unless `--verbose`, `--interpolation` in any
//! case, a negative `--tolerance` that reaches the library's message, and extension errors that
//! name what each command takes.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::{json, Value};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    common::bin().args(args).output().unwrap()
}

fn text(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn refused(o: &Output) -> String {
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    e
}

#[test]
fn an_unnamed_animation_is_animations_i_in_every_command() {
    let far = fixture("animations/far_from_origin.gltf");
    let dir = tempfile::tempdir().unwrap();
    let info = text(&run(&["info".as_ref(), far.as_os_str()]));
    assert!(
        info.contains("animation `animations[0]`: 4.000 s"),
        "{info}"
    );
    let spec = dir.path().join("s.json");
    let fit = text(&run(&[
        "fit".as_ref(),
        far.as_os_str(),
        "--node".as_ref(),
        "Box".as_ref(),
        "--animation".as_ref(),
        "animations[0]".as_ref(),
        "-o".as_ref(),
        spec.as_os_str(),
    ]));
    assert!(fit.contains("of animation `animations[0]`"), "{fit}");
    let out = dir.path().join("r.glb");
    text(&run(&[
        "reduce".as_ref(),
        far.as_os_str(),
        "--animation".as_ref(),
        "animations[0]".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ]));
    let v = run(&[
        "verify".as_ref(),
        out.as_os_str(),
        "--against".as_ref(),
        far.as_os_str(),
        "--animation".as_ref(),
        "animations[0]".as_ref(),
        "--json".as_ref(),
    ]);
    let report: Value = serde_json::from_slice(text(&v).as_bytes()).unwrap();
    assert_eq!(report["animation"], "animations[0]");
    // A bake onto the node the unnamed animation drives warns by that name.
    let b = run(&[
        "bake".as_ref(),
        far.as_os_str(),
        "--motion".as_ref(),
        spec.as_os_str(),
        "-o".as_ref(),
        dir.path().join("b.glb").as_os_str(),
    ]);
    let e = String::from_utf8_lossy(&b.stderr);
    assert!(b.status.success(), "{e}");
    assert!(
        e.contains("the input's animation `animations[0]` also drives"),
        "{e}"
    );
}

#[test]
fn info_counts_keys_over_all_channels_and_rounds_durations_to_a_millisecond() {
    let rig = fixture("animations/rig.glb");
    let t = text(&run(&["info".as_ref(), rig.as_os_str()]));
    // 9 channels of 24 keys each (Blender samples every channel of every bone).
    assert!(
        t.contains("animation `Nod`: 1.000 s, 9 channels, 216 keys"),
        "{t}"
    );
    let j: Value = serde_json::from_str(&text(&run(&[
        "info".as_ref(),
        rig.as_os_str(),
        "--json".as_ref(),
    ])))
    .unwrap();
    let a = &j["animations"][0];
    let sum: u64 = a["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["keys"].as_u64().unwrap())
        .sum();
    assert_eq!(a["keys"].as_u64().unwrap(), sum);
    // The JSON keeps every field it had: nodes, channels with their start and end.
    assert_eq!(j["nodes"].as_array().unwrap().len(), 5);
    assert_eq!(a["duration"], 1.0);
    assert!((a["channels"][0]["start"].as_f64().unwrap() - 1.0 / 24.0).abs() < 1e-7);
}

#[test]
fn summaries_fit_in_ten_lines_and_verbose_gives_every_line() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("four.json");
    let motion = |target: &str, x: f64| {
        json!({"name": target, "target": target, "duration": 1, "poses": [
            {"translation": [0, 0.5, 0]},
            {"translation": [x, 0.5, 0], "rotation": {"axis": [0, 0, 1], "angle_deg": 30}}]})
    };
    std::fs::write(
        &spec,
        json!({"motions": [motion("Base", 0.2), motion("Arm", 0.3), motion("Hand", 0.1), motion("Finger", 0.1)]})
            .to_string(),
    )
    .unwrap();
    let out = dir.path().join("out.glb");
    let hierarchy = fixture("hierarchy.glb");
    let bake = |extra: &[&str]| {
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "bake".as_ref(),
            hierarchy.as_os_str(),
            "--motion".as_ref(),
            spec.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        text(&run(&args))
    };
    let short = bake(&[]);
    assert!(short.lines().count() <= 10, "{short}");
    assert!(
        short.contains("4 motions (nodes `Base`, `Arm`, `Hand`, 1 more; --verbose lists them)"),
        "{short}"
    );
    let long = bake(&["--verbose"]);
    for (i, node) in ["Base", "Arm", "Hand", "Finger"].iter().enumerate() {
        assert!(
            long.contains(&format!("motions[{i}] `{node}` -> node `{node}`")),
            "{long}"
        );
    }
    // info: the nodes and channels are --verbose's.
    let info = text(&run(&["info".as_ref(), out.as_os_str()]));
    assert!(info.lines().count() <= 10, "{info}");
    assert!(!info.contains("node [0]"), "{info}");
    let all = text(&run(&[
        "info".as_ref(),
        out.as_os_str(),
        "--verbose".as_ref(),
    ]));
    assert!(
        all.contains("node [0] Base (mesh)") && all.contains("`Finger` rotation"),
        "{all}"
    );
    // verify: the channels are --verbose's.
    let v = text(&run(&[
        "verify".as_ref(),
        out.as_os_str(),
        "--motion".as_ref(),
        spec.as_os_str(),
        "--input".as_ref(),
        fixture("hierarchy.glb").as_os_str(),
    ]));
    assert!(v.lines().count() <= 10, "{v}");
    assert!(v.contains("animation `four`: 8 channels"), "{v}");
    let vv = text(&run(&[
        "verify".as_ref(),
        out.as_os_str(),
        "--motion".as_ref(),
        spec.as_os_str(),
        "--input".as_ref(),
        fixture("hierarchy.glb").as_os_str(),
        "-v".as_ref(),
    ]));
    assert!(vv.contains("channel Finger.rotation:"), "{vv}");
}

#[test]
fn interpolation_is_taken_in_any_case_and_cubicspline_too() {
    let dir = tempfile::tempdir().unwrap();
    let step = fixture("animations/scale.glb");
    for (value, written) in [
        ("linear", "LINEAR"),
        ("LINEAR", "LINEAR"),
        ("cubic", "CUBICSPLINE"),
        ("CUBIC", "CUBICSPLINE"),
        ("cubicspline", "CUBICSPLINE"),
        ("CUBICSPLINE", "CUBICSPLINE"),
        ("CubicSpline", "CUBICSPLINE"),
    ] {
        let out = dir.path().join(format!("{value}.glb"));
        let o = run(&[
            "bake".as_ref(),
            fixture("teapot.obj").as_os_str(),
            "--motion".as_ref(),
            fixture("paper/fig1a.json").as_os_str(),
            "--interpolation".as_ref(),
            value.as_ref(),
            "-o".as_ref(),
            out.as_os_str(),
            "--json".as_ref(),
        ]);
        let report: Value = serde_json::from_str(&text(&o)).unwrap();
        assert_eq!(report["interpolation"], written, "{value}");
        let r = run(&[
            "reduce".as_ref(),
            step.as_os_str(),
            "--interpolation".as_ref(),
            value.as_ref(),
            "-o".as_ref(),
            out.as_os_str(),
            "--json".as_ref(),
        ]);
        let report: Value = serde_json::from_str(&text(&r)).unwrap();
        assert_eq!(report["interpolation"], written, "{value}");
    }
}

#[test]
fn a_negative_tolerance_reaches_the_real_message_in_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let rig = fixture("animations/rig.glb");
    let fig = fixture("paper/fig1a.json");
    let out = dir.path().join("o.glb");
    let spec = dir.path().join("o.json");
    let o = |s: &'static str| std::ffi::OsStr::new(s);
    let runs: Vec<Vec<&std::ffi::OsStr>> = vec![
        vec![
            o("bake"),
            rig.as_os_str(),
            o("--motion"),
            fig.as_os_str(),
            o("-o"),
            out.as_os_str(),
        ],
        vec![o("reduce"), rig.as_os_str(), o("-o"), out.as_os_str()],
        vec![
            o("fit"),
            rig.as_os_str(),
            o("--node"),
            o("Head"),
            o("-o"),
            spec.as_os_str(),
        ],
        vec![
            o("verify"),
            rig.as_os_str(),
            o("--against"),
            rig.as_os_str(),
        ],
    ];
    for mut args in runs {
        args.extend([o("--tolerance"), o("-1e-3")]);
        let e = refused(&run(&args));
        assert!(
            e.contains(
                "--tolerance: the tolerance must be a positive number of scene units, found -0.001"
            ),
            "{args:?}: {e}"
        );
        assert!(!out.exists() && !spec.exists());
    }
}

#[test]
fn each_command_names_the_inputs_it_takes() {
    let dir = tempfile::tempdir().unwrap();
    let fbx = dir.path().join("model.fbx");
    std::fs::write(&fbx, b"Kaydara FBX Binary").unwrap();
    let out = dir.path().join("o.glb");
    let spec = dir.path().join("o.json");
    let fig = fixture("paper/fig1a.json");
    let o = |s: &'static str| std::ffi::OsStr::new(s);
    let gltf = "model.fbx: unknown input type; expected a glTF file, .gltf or .glb";
    let any = "model.fbx: unknown input type; expected .obj, .gltf or .glb";
    let cases: Vec<(Vec<&std::ffi::OsStr>, &str)> = vec![
        (
            vec![o("reduce"), fbx.as_os_str(), o("-o"), out.as_os_str()],
            gltf,
        ),
        (
            vec![
                o("fit"),
                fbx.as_os_str(),
                o("--node"),
                o("A"),
                o("-o"),
                spec.as_os_str(),
            ],
            gltf,
        ),
        (
            vec![
                o("verify"),
                fbx.as_os_str(),
                o("--against"),
                fbx.as_os_str(),
            ],
            gltf,
        ),
        (vec![o("info"), fbx.as_os_str()], any),
        (
            vec![
                o("bake"),
                fbx.as_os_str(),
                o("--motion"),
                fig.as_os_str(),
                o("-o"),
                out.as_os_str(),
            ],
            any,
        ),
        (
            vec![
                o("frames"),
                o("--motion"),
                fig.as_os_str(),
                o("--fps"),
                o("10"),
                o("--scene"),
                fbx.as_os_str(),
                o("-o"),
                spec.as_os_str(),
            ],
            gltf,
        ),
    ];
    for (args, says) in cases {
        let e = refused(&run(&args));
        assert!(e.contains(says), "{args:?}: {e}");
        assert!(!out.exists() && !spec.exists());
    }
    // And --help says so.
    let help = text(&run(&[o("reduce"), o("--help")]));
    assert!(
        help.contains("A `.gltf` or `.glb` file with animations"),
        "{help}"
    );
}

#[test]
fn verify_without_a_reference_names_both_it_takes() {
    // Found by a new-user trial: `verify FILE` alone asked for --motion only, with no word of
    // --against.
    let o = run(&["verify".as_ref(), fixture("hierarchy.glb").as_os_str()]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--motion <MOTION>|--against <AGAINST>"), "{e}");
}
