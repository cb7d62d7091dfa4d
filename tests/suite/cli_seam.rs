//! The user-visible fixes that came with the seam between the command line and the library,
//! each run as a real process in a fresh temporary folder.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use serde_json::Value;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ratmotion"))
}

fn fixture(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
        .to_str()
        .unwrap()
        .to_string()
}

fn run(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2, one line on standard error, no panic.
fn refused(o: &Output) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// A bake of Fig. 5 on the teapot in `dir`, as `name`.
fn baked(dir: &Path, name: &str, extra: &[&str]) -> Output {
    let teapot = fixture("teapot.obj");
    let fig5 = fixture("paper/fig5.json");
    let mut args = vec!["bake", &teapot, "--motion", &fig5, "-o", name];
    args.extend(extra);
    let o = run(dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

#[test]
fn standard_output_that_cannot_be_written_is_an_io_error_for_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    baked(d, "t.glb", &[]);
    let (teapot, fig5) = (fixture("teapot.obj"), fixture("paper/fig5.json"));
    let hierarchy = fixture("hierarchy.gltf");
    let commands: Vec<Vec<&str>> = vec![
        vec!["info", &hierarchy],
        vec!["info", &hierarchy, "--json"],
        vec!["bake", &teapot, "--motion", &fig5, "-o", "u.glb"],
        vec!["bake", &teapot, "--motion", &fig5, "-o", "u.glb", "--json"],
        vec!["verify", "t.glb", "--motion", &fig5, "--input", &teapot],
        vec![
            "verify", "t.glb", "--motion", &fig5, "--input", &teapot, "--json",
        ],
        vec!["frames", "--motion", &fig5, "--fps", "30", "-o", "-"],
        vec![
            "frames", "--motion", &fig5, "--fps", "30", "-o", "-", "--format", "csv",
        ],
        vec![
            "trajectory",
            "--motion",
            &fig5,
            "--point",
            "1",
            "2",
            "3",
            "-o",
            "-",
        ],
        vec!["reparam", "--motion", &fig5, "--lambda", "2", "-o", "-"],
    ];
    for args in &commands {
        let full = File::create("/dev/full").unwrap();
        let o = bin()
            .current_dir(d)
            .args(args)
            .stdout(Stdio::from(full))
            .output()
            .unwrap();
        let err = refused(&o);
        assert!(err.contains("standard output"), "{args:?}: {err}");
    }
    // A pipe whose reader has gone (`| head`): the same, once the pipe's buffer is full.
    let mut child = bin()
        .current_dir(d)
        .args(["frames", "--motion", &fig5, "--fps", "5000", "-o", "-"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = refused(&o);
    assert!(err.contains("standard output"), "{err}");
}

#[test]
fn trajectory_needs_a_point_and_gives_every_point() {
    let dir = tempfile::tempdir().unwrap();
    let fig5 = fixture("paper/fig5.json");
    let o = run(
        dir.path(),
        &["trajectory", "--motion", &fig5, "-o", "t.json"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--point"), "{}", stderr(&o));
    assert!(!dir.path().join("t.json").exists());
    let o = run(
        dir.path(),
        &[
            "trajectory",
            "--motion",
            &fig5,
            "--point",
            "1",
            "-2",
            "0.5",
            "--point",
            "0",
            "0",
            "0",
            "-o",
            "t.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("t.json")).unwrap()).unwrap();
    let points: Vec<Value> = doc["points"].as_array().unwrap().clone();
    assert_eq!(points.len(), 2);
    assert_eq!(points[0]["point"], serde_json::json!([1.0, -2.0, 0.5]));
    assert_eq!(points[1]["point"], serde_json::json!([0.0, 0.0, 0.0]));
    // The original fields hold the first point, as before.
    assert_eq!(doc["point"], points[0]["point"]);
    assert_eq!(doc["motions"], points[0]["motions"]);
    assert_ne!(points[0]["motions"], points[1]["motions"]);
}

#[test]
fn verify_against_another_input_says_so() {
    let dir = tempfile::tempdir().unwrap();
    baked(dir.path(), "t.glb", &[]);
    let o = run(
        dir.path(),
        &[
            "verify",
            "t.glb",
            "--motion",
            &fixture("paper/fig5.json"),
            "--input",
            &fixture("hierarchy.gltf"),
        ],
    );
    let err = refused(&o);
    assert!(
        err.contains("t.glb") && err.contains("not a bake of that input"),
        "{err}"
    );
}

#[test]
fn a_dense_bake_beyond_the_tolerance_says_so_and_still_writes() {
    let dir = tempfile::tempdir().unwrap();
    let o = baked(dir.path(), "d.glb", &["--dense", "--fps", "30"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("beyond the tolerance"), "{out}");
    let err = stderr(&o);
    assert!(
        err.lines().count() == 1 && err.starts_with("ratmotion: warning:"),
        "{err}"
    );
    assert!(dir.path().join("d.glb").exists());
    let o = baked(dir.path(), "d.glb", &["--dense", "--fps", "30", "--json"]);
    let report: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["within_tolerance"], Value::Bool(false));
    let o = baked(dir.path(), "a.glb", &["--json"]);
    let report: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["within_tolerance"], Value::Bool(true));
}

#[test]
fn messages_name_what_the_user_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (teapot, fig5, fig6) = (
        fixture("teapot.obj"),
        fixture("paper/fig5.json"),
        fixture("paper/fig6.json"),
    );
    // The motion kind as the spec writes it.
    let err = refused(&run(
        d,
        &[
            "reparam", "--motion", &fig6, "--lambda", "2", "-o", "r.json",
        ],
    ));
    assert!(err.contains("this one is an interpolate motion"), "{err}");
    // --lambda 0 has its own message, and it is not a negative lambda's.
    let zero = refused(&run(
        d,
        &[
            "reparam", "--motion", &fig5, "--lambda", "0", "-o", "r.json",
        ],
    ));
    let neg = refused(&run(
        d,
        &[
            "reparam", "--motion", &fig5, "--lambda", "-1", "-o", "r.json",
        ],
    ));
    assert!(
        zero.contains("--lambda") && zero.contains("must not be 0"),
        "{zero}"
    );
    assert!(
        !neg.contains("must not be 0") && neg.contains("negative"),
        "{neg}"
    );
    // A missing output folder, as written, never the temporary file.
    for args in [
        vec![
            "frames",
            "--motion",
            &fig5,
            "--fps",
            "30",
            "-o",
            "no/such/f.json",
        ],
        vec!["bake", &teapot, "--motion", &fig5, "-o", "no/such/t.glb"],
        vec!["bake", &teapot, "--motion", &fig5, "-o", "no/such/t.gltf"],
        vec!["preview", "--motion", &fig5, "-o", "no/such/p.svg"],
    ] {
        let err = refused(&run(d, &args));
        assert!(err.contains("no/such"), "{args:?}: {err}");
        assert!(
            !err.contains(".ratmotion-") && !err.contains(".tmp"),
            "{err}"
        );
    }
    // A bad tolerance is the flag's fault, not the spec's.
    for cmd in [
        vec![
            "bake",
            &teapot,
            "--motion",
            &fig5,
            "-o",
            "t.glb",
            "--tolerance",
            "-1",
        ],
        vec![
            "verify",
            "t.glb",
            "--motion",
            &fig5,
            "--input",
            &teapot,
            "--tolerance",
            "-1",
        ],
    ] {
        let err = refused(&run(d, &cmd));
        assert!(
            err.contains("--tolerance") && !err.contains("fig5.json"),
            "{err}"
        );
    }
    // frames names both ways of giving times.
    let o = run(d, &["frames", "--motion", &fig5, "-o", "f.json"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("--fps") && err.contains("--at"), "{err}");
    // verify names interpolations as glTF writes them, as info does (its channel lines are
    // --verbose's).
    for (mode, name) in [("linear", "LINEAR"), ("cubic", "CUBICSPLINE")] {
        baked(d, "v.glb", &["--interpolation", mode]);
        let o = run(
            d,
            &[
                "verify",
                "v.glb",
                "--motion",
                &fig5,
                "--input",
                &teapot,
                "--verbose",
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains(&format!("keys, {name}\n")), "{text}");
        let o = run(
            d,
            &[
                "verify", "v.glb", "--motion", &fig5, "--input", &teapot, "--json",
            ],
        );
        let report: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(report["channels"][0][2], Value::String(name.into()));
        let info = run(d, &["info", "v.glb", "--json"]);
        let info: Value = serde_json::from_slice(&info.stdout).unwrap();
        let last = info["animations"]
            .as_array()
            .unwrap()
            .last()
            .unwrap()
            .clone();
        assert_eq!(
            last["channels"][0]["interpolation"],
            Value::String(name.into())
        );
    }
    assert!(!d.join("r.json").exists() && !d.join("f.json").exists());
}

#[test]
fn plots_are_pictures_too_and_can_be_png() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (fixture("paper/fig3a.json"), fixture("paper/fig3b.json"));
    let o = run(
        dir.path(),
        &["plot", "--motion", &a, "--compare", &b, "-o", "p.PNG"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let decoder = png::Decoder::new(std::io::BufReader::new(
        File::open(dir.path().join("p.PNG")).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (800, 560));
    // Both series are drawn in their colours (dark blue, red).
    let px: Vec<&[u8]> = buf[..info.buffer_size()]
        .chunks(info.color_type.samples())
        .collect();
    for rgb in [[30u8, 60, 140], [170, 40, 40]] {
        let n = px.iter().filter(|p| p[..3] == rgb).count();
        assert!(n > 200, "{rgb:?}: {n} pixels");
    }
    // Anything else is refused, naming the output.
    let err = refused(&run(dir.path(), &["plot", "--motion", &a, "-o", "p.pdf"]));
    assert!(
        err.contains("p.pdf") && err.contains(".svg or .png"),
        "{err}"
    );
}

#[test]
fn verify_says_when_the_sampled_deviation_passes_but_the_bound_does_not() {
    let dir = std::env::temp_dir().join(format!("ratmotion-unproven-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("fig5.glb");
    let spec = fixture("paper/fig5.json");
    let teapot = fixture("teapot.obj");
    let o = run(
        &dir,
        &[
            "bake",
            &teapot,
            "--motion",
            &spec,
            "-o",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json = |args: &[&str]| {
        let o = run(&dir, args);
        (
            o.status.code(),
            serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap(),
        )
    };
    let base = [
        "verify",
        out.to_str().unwrap(),
        "--motion",
        &spec,
        "--input",
        &teapot,
    ];
    let (code, r) = json(&[&base[..], &["--json"]].concat());
    assert_eq!(code, Some(0));
    let (sampled, certified) = (
        r["max_error"].as_f64().unwrap(),
        r["certified_error"].as_f64().unwrap(),
    );
    assert!(sampled < certified, "{r}");
    // A tolerance between the two: the samples pass, the bound does not. verify refines its
    // bound until it decides against the tolerance it is given, as far as halving can, so the
    // tolerance is just above the samples' largest deviation, where no refinement decides.
    let between = format!("{}", sampled * (1.0 + 1e-9));
    let (code, r) = json(&[&base[..], &["--json", "--tolerance", &between]].concat());
    assert_eq!(code, Some(1));
    assert_eq!(r["outcome"], "unproven", "{r}");
    let o = run(&dir, &[&base[..], &["--tolerance", &between]].concat());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("NOT PROVEN"), "{text}");
    // Below the samples: beyond.
    let below = format!("{}", 0.5 * sampled);
    let (code, r) = json(&[&base[..], &["--json", "--tolerance", &below]].concat());
    assert_eq!(code, Some(1));
    assert_eq!(r["outcome"], "beyond", "{r}");
}
