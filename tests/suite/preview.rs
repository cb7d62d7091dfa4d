//! Pictures made by the real binary: `preview` and `plot` on every fixture spec, as SVG and
//! PNG (what the pictures hold is checked by the unit tests of `src/preview/tests.rs`).

use std::path::PathBuf;
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

#[test]
fn preview_and_plot_work_on_every_fixture_spec() {
    let dir = tempfile::tempdir().unwrap();
    let mut specs: Vec<PathBuf> = std::fs::read_dir(fixture("paper"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    specs.push(fixture("hierarchy_targets.json"));
    specs.sort();
    for spec in &specs {
        for (ext, extra) in [
            ("svg", vec!["--view", "top"]),
            (
                "png",
                vec!["--instants", "3", "--view", "0,1,1", "--size", "320x240"],
            ),
        ] {
            let out = dir.path().join(format!("p.{ext}"));
            let mut args = vec![
                "preview",
                "--motion",
                spec.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ];
            args.extend(extra);
            let o = Command::new(env!("CARGO_BIN_EXE_ratmotion"))
                .args(&args)
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{args:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            assert!(std::fs::metadata(&out).unwrap().len() > 1000);
        }
        let out = dir.path().join("plot.svg");
        let o = Command::new(env!("CARGO_BIN_EXE_ratmotion"))
            .args([
                "plot",
                "--motion",
                spec.to_str().unwrap(),
                "--point",
                "0",
                "1",
                "0",
                "-o",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // The hierarchy as the mesh, and bad flags.
    let out = dir.path().join("h.png");
    let ok = Command::new(env!("CARGO_BIN_EXE_ratmotion"))
        .args([
            "preview",
            "--motion",
            fixture("paper/fig4.json").to_str().unwrap(),
            "--mesh",
            fixture("hierarchy.glb").to_str().unwrap(),
            "--compare",
            fixture("paper/fig1a.json").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(ok.success());
    for (args, needle) in [
        (vec!["--view", "sideways"], "--view"),
        (vec!["--size", "10x10"], "--size"),
        (vec!["--instants", "0"], "--instants"),
    ] {
        let out = dir.path().join("bad.png");
        let mut a = vec![
            "preview",
            "--motion",
            specs[0].to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        a.extend(args);
        let o = Command::new(env!("CARGO_BIN_EXE_ratmotion"))
            .args(&a)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains(needle));
        assert!(!out.exists());
    }
}
