//! The corpus of bad inputs under `tests/bad/` (cases in `tests/bad/cases.json`), each run as a
//! real process: exit 2, a message naming the file and the place, no panic, no output file.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn check(args: &[String], expect: &[String], out_dir: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_ratmotion"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for e in expect {
        assert!(err.contains(e.as_str()), "{args:?}: {err:?} lacks {e:?}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    let left: Vec<_> = std::fs::read_dir(out_dir).unwrap().collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

#[test]
fn every_bad_input_is_refused_with_its_place() {
    let cases: serde_json::Value =
        serde_json::from_slice(&std::fs::read(root().join("tests/bad/cases.json")).unwrap())
            .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let bad = root().join("tests/bad");
    let fixtures = root().join("fixtures");
    let mut count = 0;
    for case in cases.as_array().unwrap() {
        let sub = |s: &str| {
            s.replace("{bad}", bad.to_str().unwrap())
                .replace("{fixtures}", fixtures.to_str().unwrap())
                .replace("{out}", dir.path().to_str().unwrap())
        };
        let args: Vec<String> = case["args"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| sub(a.as_str().unwrap()))
            .collect();
        let expect: Vec<String> = case["expect"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_str().unwrap().to_string())
            .collect();
        check(&args, &expect, dir.path());
        count += 1;
    }
    assert_eq!(count, 36);
}

#[test]
fn ten_million_poses_are_refused_at_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("huge.json");
    let mut text = String::with_capacity(30_000_020);
    text.push_str("{\"poses\": [");
    for i in 0..10_000_000 {
        if i > 0 {
            text.push(',');
        }
        text.push_str("{}");
    }
    text.push_str("]}");
    std::fs::write(&spec, text).unwrap();
    let out = tempfile::tempdir().unwrap();
    let args: Vec<String> = [
        "frames",
        "--motion",
        spec.to_str().unwrap(),
        "--fps",
        "30",
        "-o",
        out.path().join("o.json").to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    check(
        &args,
        &[
            "huge.json:1:".into(),
            "poses".into(),
            "the limit is 1000000".into(),
        ],
        out.path(),
    );
}
