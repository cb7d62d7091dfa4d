//! `ratmotion batch` as a process (issue #26): each report line against the same job run by
//! the command line on its own, the line's exact shape, malformed manifests named by line,
//! resuming, `--force`, `--shard` and `--report`.

use crate::common;
use common::{bin, fixture};

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::{json, Value};

/// The keys of a report line, in the contract's order.
const KEYS: [&str; 9] = [
    "line", "command", "input", "output", "status", "exit", "seconds", "summary", "error",
];

fn dir(name: &str) -> PathBuf {
    common::temp_dir("batch", name)
}

fn run(cwd: &Path, args: &[&str]) -> Output {
    bin().current_dir(cwd).args(args).output().unwrap()
}

fn text(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn write_manifest(path: &Path, jobs: &[Value]) {
    let lines: Vec<String> = jobs.iter().map(Value::to_string).collect();
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

/// The report lines on standard output, each checked for the contract's keys in order.
fn report(out: &Output) -> Vec<Value> {
    let stdout = String::from_utf8(out.stdout.clone()).unwrap();
    stdout
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
            let mut sorted = KEYS.to_vec();
            sorted.sort_unstable();
            assert_eq!(keys, sorted, "{l}");
            // In the contract's order: each key's first place at the top level.
            let places: Vec<usize> = KEYS
                .iter()
                .map(|k| top_level_place(l, k).unwrap_or_else(|| panic!("{k} in {l}")))
                .collect();
            assert!(places.windows(2).all(|w| w[0] < w[1]), "{l}");
            v
        })
        .collect()
}

/// Where `"key":` stands at depth 1 of a one-line JSON object.
fn top_level_place(line: &str, key: &str) -> Option<usize> {
    let (mut depth, mut in_string, mut escaped) = (0, false, false);
    let needle = format!("\"{key}\":");
    for (i, c) in line.char_indices() {
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
            continue;
        }
        match c {
            '{' | '[' => depth += 1,
            '}' | ']' => depth -= 1,
            '"' if depth == 1 && line[i..].starts_with(&needle) => return Some(i),
            '"' => in_string = true,
            _ => {}
        }
    }
    None
}

/// The `--json` report of a command line run, which must succeed.
fn cli_json(args: &[&str]) -> Value {
    let out = bin().args(args).arg("--json").output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn without_files(v: &Value) -> Value {
    let mut v = v.clone();
    v.as_object_mut().unwrap().remove("files");
    v
}

/// A small animated file, baked by the command line: the hierarchy fixture with its targets.
fn animated(dir: &Path) -> PathBuf {
    let path = dir.join("in/h.glb");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let out = bin()
        .args(["bake", text(&fixture("hierarchy.glb")), "--motion"])
        .arg(fixture("hierarchy_targets.json"))
        .arg("-o")
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    path
}

#[test]
fn every_line_is_the_commands_own_report_and_failures_do_not_stop_the_others() {
    let d = dir("lines");
    let h = animated(&d);
    let teapot = fixture("teapot.obj");
    let fig1a = fixture("paper/fig1a.json");
    let targets = fixture("hierarchy_targets.json");
    let hier = fixture("hierarchy.glb");
    let nan = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad/nan.json");
    let manifest = d.join("jobs.jsonl");
    write_manifest(
        &manifest,
        &[
            json!({"command": "bake", "input": teapot, "motion": fig1a, "output": "out/teapot.glb", "tolerance": 1e-3}),
            json!({"command": "reduce", "input": "in/h.glb", "output": "out/h.gltf", "tolerance": 1e-4, "interpolation": "cubic"}),
            json!({"command": "verify", "output": "in/h.glb", "motion": targets, "input": hier}),
            json!({"command": "info", "file": "in/h.glb"}),
            json!({"command": "bake", "input": "missing.obj", "motion": fig1a, "output": "out/missing.glb"}),
            json!({"command": "bake", "input": teapot, "motion": nan, "output": "out/nan.glb"}),
            json!({"command": "verify", "output": "in/h.glb", "motion": targets, "input": hier, "tolerance": 1e-12}),
        ],
    );
    let out = run(&d, &["batch", text(&manifest), "--jobs", "3"]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = report(&out);
    let lines_seen: Vec<u64> = lines.iter().map(|l| l["line"].as_u64().unwrap()).collect();
    assert_eq!(
        lines_seen,
        (0..7).collect::<Vec<_>>(),
        "every job once, in line order"
    );
    let status: Vec<(&str, u64)> = lines
        .iter()
        .map(|l| (l["status"].as_str().unwrap(), l["exit"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        status,
        [
            ("ok", 0),
            ("ok", 0),
            ("ok", 0),
            ("ok", 0),
            ("failed", 2),
            ("failed", 2),
            ("failed", 1)
        ]
    );
    assert_eq!(lines[0]["input"], json!(teapot));
    assert_eq!(lines[1]["output"], "out/h.gltf");
    assert_eq!(lines[2]["input"], "in/h.glb", "verify: the file it checks");
    assert_eq!(lines[2]["output"], Value::Null);
    assert!(lines.iter().all(|l| l["seconds"].as_f64().unwrap() >= 0.0));

    // The same jobs by the command line, each on its own.
    let cli = d.join("cli");
    std::fs::create_dir_all(&cli).unwrap();
    let bake = cli_json(&[
        "bake",
        text(&teapot),
        "--motion",
        text(&fig1a),
        "-o",
        text(&cli.join("teapot.glb")),
        "--tolerance",
        "1e-3",
    ]);
    assert_eq!(without_files(&lines[0]["summary"]), without_files(&bake));
    let reduce = cli_json(&[
        "reduce",
        text(&h),
        "-o",
        text(&cli.join("h.gltf")),
        "--tolerance",
        "1e-4",
        "--interpolation",
        "cubic",
    ]);
    assert_eq!(without_files(&lines[1]["summary"]), without_files(&reduce));
    for name in ["teapot.glb", "h.gltf", "h.bin"] {
        assert_eq!(
            std::fs::read(d.join("out").join(name)).unwrap(),
            std::fs::read(cli.join(name)).unwrap(),
            "{name}: byte-identical"
        );
    }
    let verify = cli_json(&[
        "verify",
        text(&h),
        "--motion",
        text(&targets),
        "--input",
        text(&hier),
    ]);
    assert_eq!(lines[2]["summary"], verify);
    assert_eq!(lines[3]["summary"], cli_json(&["info", text(&h)]));
    assert!(lines[0..4].iter().all(|l| l["error"].is_null()));

    // Failures: the command line's message, no output, and no record.
    let missing = run(
        &d,
        &[
            "bake",
            text(&d.join("missing.obj")),
            "--motion",
            text(&fig1a),
            "-o",
            text(&cli.join("m.glb")),
        ],
    );
    let message = String::from_utf8(missing.stderr).unwrap();
    assert_eq!(
        lines[4]["error"].as_str().unwrap(),
        message
            .trim_end()
            .strip_prefix("ratmotion: error: ")
            .unwrap()
    );
    assert!(
        lines[5]["error"].as_str().unwrap().starts_with(text(&nan)),
        "{}",
        lines[5]
    );
    for l in &lines[4..6] {
        assert_eq!(l["summary"], Value::Null);
    }
    assert!(!d.join("out/missing.glb").exists() && !d.join("out/nan.glb").exists());
    assert!(!d.join("out/nan.glb.ratmotion.json").exists());

    // A verification beyond the tolerance: its report, and the verdict the text report ends in.
    let strict = run(
        &d,
        &[
            "verify",
            text(&h),
            "--motion",
            text(&targets),
            "--input",
            text(&hier),
            "--tolerance",
            "1e-12",
        ],
    );
    assert_eq!(strict.status.code(), Some(1));
    let last = String::from_utf8(strict.stdout)
        .unwrap()
        .lines()
        .last()
        .unwrap()
        .to_string();
    assert_eq!(lines[6]["error"].as_str().unwrap(), last);
    assert_ne!(lines[6]["summary"]["outcome"], "within");
}

#[test]
fn a_malformed_manifest_exits_2_naming_the_line_and_runs_nothing() {
    let d = dir("malformed");
    let good = json!({"command": "bake", "input": fixture("teapot.obj"), "motion": fixture("paper/fig5.json"), "output": "out/a.glb"}).to_string();
    let cases: [(&str, &str); 10] = [
        (
            "{\"command\": \"info\", \"file\": ",
            "jobs.jsonl:2:28: not JSON: EOF while parsing a value",
        ),
        ("[1, 2]", "jobs.jsonl:2: expected a JSON object"),
        ("{\"file\": \"a.glb\"}", "jobs.jsonl:2: no \"command\""),
        (
            "{\"command\": \"preview\", \"motion\": \"a.json\"}",
            "jobs.jsonl:2: unknown command `preview`",
        ),
        (
            "{\"command\": \"reduce\", \"input\": \"a.glb\", \"output\": \"b.glb\", \"tolerence\": 1}",
            "jobs.jsonl:2: reduce: unexpected argument '--tolerence' found",
        ),
        (
            "{\"command\": \"reduce\", \"output\": \"b.glb\"}",
            "jobs.jsonl:2: reduce: the following required arguments were not provided: <INPUT>",
        ),
        (
            "{\"command\": \"reduce\", \"input\": \"a.glb\", \"output\": \"b.glb\", \"tolerance\": -1}",
            "jobs.jsonl:2: reduce: --tolerance",
        ),
        (
            "{\"command\": \"reduce\", \"input\": \"a.glb\", \"output\": \"b.glb\", \"animation\": {\"a\": 1}}",
            "jobs.jsonl:2: `animation`: expected a string",
        ),
        (
            "{\"command\": \"reduce\", \"input\": \"x.glb\", \"output\": \"./out/a.glb\"}",
            "jobs.jsonl:2: ./out/a.glb: line 1 writes this output too",
        ),
        (
            "{\"command\": \"info\", \"file\": \"out/../out/a.glb\"}",
            "jobs.jsonl:2: out/../out/a.glb: line 1 writes this file",
        ),
    ];
    for (line, expected) in cases {
        std::fs::write(d.join("jobs.jsonl"), format!("{good}\n{line}\n")).unwrap();
        let out = run(&d, &["batch", "jobs.jsonl"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{line}: {stderr}");
        assert!(
            stderr.starts_with(&format!("ratmotion: error: {expected}")),
            "{line}: {stderr}"
        );
        assert!(
            out.stdout.is_empty() && !d.join("out").exists(),
            "{line}: nothing ran"
        );
    }
    let out = run(&d, &["batch", "nothing.jsonl"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("nothing.jsonl: cannot read the manifest")
    );
}

/// A manifest of `n` info jobs on the fixture, relative to its folder.
fn info_manifest(d: &Path, n: usize) -> PathBuf {
    std::fs::copy(fixture("hierarchy.glb"), d.join("h.glb")).unwrap();
    let jobs: Vec<Value> = (0..n)
        .map(|_| json!({"command": "info", "file": "h.glb"}))
        .collect();
    let path = d.join("jobs.jsonl");
    write_manifest(&path, &jobs);
    path
}

#[test]
fn shards_partition_the_manifest_by_line() {
    let d = dir("shards");
    let manifest = info_manifest(&d, 7);
    let elsewhere = dir("shards-cwd");
    let mut seen = Vec::new();
    for k in 0..3 {
        let shard = format!("{k}/3");
        let out = run(
            &elsewhere,
            &["batch", text(&manifest), "--shard", &shard, "--jobs", "2"],
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let lines: Vec<u64> = report(&out)
            .iter()
            .map(|l| l["line"].as_u64().unwrap())
            .collect();
        assert!(lines.iter().all(|i| i % 3 == k), "{shard}: {lines:?}");
        seen.extend(lines);
    }
    seen.sort_unstable();
    assert_eq!(
        seen,
        (0..7).collect::<Vec<_>>(),
        "the shards cover every line once"
    );
    for bad in ["3/3", "1", "a/2", "0/0"] {
        let out = run(&d, &["batch", "jobs.jsonl", "--shard", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("--shard: expected K/N with 0 <= K < N"),
            "{bad}: {stderr}"
        );
    }
    let out = run(&d, &["batch", "jobs.jsonl", "--jobs", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_report_goes_to_a_file_with_report() {
    let d = dir("report");
    info_manifest(&d, 3);
    let out = run(&d, &["batch", "jobs.jsonl", "--report", "r.jsonl"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stdout.is_empty());
    let file = std::fs::read(d.join("r.jsonl")).unwrap();
    let lines = report(&Output {
        stdout: file,
        ..out
    });
    assert_eq!(lines.len(), 3);
    let info = run(&d, &["info", "h.glb", "--json"]);
    assert_eq!(
        lines[2]["summary"],
        serde_json::from_slice::<Value>(&info.stdout).unwrap()
    );
}

fn statuses(out: &Output) -> Vec<String> {
    report(out)
        .iter()
        .map(|l| l["status"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_job_whose_output_is_up_to_date_is_skipped_until_its_inputs_or_options_change() {
    let d = dir("resume");
    std::fs::copy(fixture("paper/fig5.json"), d.join("fig5.json")).unwrap();
    std::fs::copy(fixture("paper/fig1a.json"), d.join("fig1a.json")).unwrap();
    let teapot = fixture("teapot.obj");
    let jobs = |tolerance: f64| {
        [
            json!({"command": "bake", "input": teapot, "motion": "fig5.json", "output": "out/a.glb", "tolerance": tolerance}),
            json!({"command": "bake", "input": teapot, "motion": "fig1a.json", "output": "out/b.gltf"}),
            json!({"command": "info", "file": teapot}),
        ]
    };
    write_manifest(&d.join("jobs.jsonl"), &jobs(1e-3));
    let first = run(&d, &["batch", "jobs.jsonl"]);
    assert_eq!(statuses(&first), ["ok", "ok", "ok"]);
    let a = std::fs::read(d.join("out/a.glb")).unwrap();
    let record: Value =
        serde_json::from_slice(&std::fs::read(d.join("out/a.glb.ratmotion.json")).unwrap())
            .unwrap();
    assert_eq!(record["summary"], report(&first)[0]["summary"]);

    let second = run(&d, &["batch", "jobs.jsonl"]);
    assert_eq!(second.status.code(), Some(0));
    assert_eq!(
        statuses(&second),
        ["skipped", "skipped", "ok"],
        "info has no output: it runs"
    );
    for (x, y) in report(&first).iter().zip(report(&second).iter()) {
        assert_eq!(
            x["summary"], y["summary"],
            "a skipped job reports the recorded summary"
        );
    }

    // Another option, another input's bytes, a missing buffer: run again.
    write_manifest(&d.join("jobs.jsonl"), &jobs(2e-3));
    assert_eq!(
        statuses(&run(&d, &["batch", "jobs.jsonl"])),
        ["ok", "skipped", "ok"]
    );
    let spec = std::fs::read_to_string(d.join("fig1a.json")).unwrap();
    std::fs::write(d.join("fig1a.json"), format!("{spec}\n")).unwrap();
    assert_eq!(
        statuses(&run(&d, &["batch", "jobs.jsonl"])),
        ["skipped", "ok", "ok"]
    );
    std::fs::remove_file(d.join("out/b.bin")).unwrap();
    assert_eq!(
        statuses(&run(&d, &["batch", "jobs.jsonl"])),
        ["skipped", "ok", "ok"]
    );

    // The same manifest named from another folder finds its records.
    let parent = d.parent().unwrap();
    let named = format!("{}/jobs.jsonl", d.file_name().unwrap().to_str().unwrap());
    assert_eq!(
        statuses(&run(parent, &["batch", &named])),
        ["skipped", "skipped", "ok"]
    );

    // --force redoes everything, to the same bytes.
    write_manifest(&d.join("jobs.jsonl"), &jobs(1e-3));
    assert_eq!(
        statuses(&run(&d, &["batch", "jobs.jsonl"])),
        ["ok", "skipped", "ok"]
    );
    assert_eq!(
        statuses(&run(&d, &["batch", "jobs.jsonl", "--force"])),
        ["ok", "ok", "ok"]
    );
    assert_eq!(std::fs::read(d.join("out/a.glb")).unwrap(), a);
}

#[test]
fn named_arguments_become_the_command_lines_argument_vector() {
    let keys = json!({
        "input": "in/a.glb", "output": "out/a.glb", "tolerance": 1e-4, "quiet": true,
        "json": false, "player": null, "animation": ["Walk", "-Run"], "rotations": "short",
    });
    let base = Path::new("/lib");
    let args = ratmotion::job::argv("reduce", keys.as_object().unwrap(), Some(base)).unwrap();
    // serde_json keeps keys in order of their names: animation, input, json, output, ...
    let expected = [
        "ratmotion",
        "reduce",
        "--animation=Walk",
        "--animation=-Run",
        "--output=/lib/out/a.glb",
        "--quiet",
        "--rotations=short",
        "--tolerance=0.0001",
        "--",
        "/lib/in/a.glb",
    ];
    assert_eq!(args, expected.map(std::ffi::OsString::from));
    let keys = json!({"motion": "/abs/s.json", "point": [[1, -2, 0.5], [0, 0, 1]], "output": "-"});
    let args = ratmotion::job::argv("trajectory", keys.as_object().unwrap(), Some(base)).unwrap();
    let expected = [
        "ratmotion",
        "trajectory",
        "--motion=/abs/s.json",
        "--output=-",
        "--point",
        "1",
        "-2",
        "0.5",
        "--point",
        "0",
        "0",
        "1",
    ];
    assert_eq!(args, expected.map(std::ffi::OsString::from));
    let bad = json!({"input": {"a": 1}});
    assert!(ratmotion::job::argv("info", bad.as_object().unwrap(), None).is_err());
}

#[test]
fn an_in_process_run_prints_what_the_binary_prints_with_json() {
    let d = dir("in-process");
    let h = animated(&d);
    for (args, file) in [
        (vec!["info", text(&h)], None),
        (
            vec!["reduce", text(&h), "-o", "", "--interpolation", "cubic"],
            Some("r.glb"),
        ),
        (
            vec!["fit", text(&h), "--node", "Arm", "-o", ""],
            Some("arm.json"),
        ),
    ] {
        let mut by_binary: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        let mut in_process = by_binary.clone();
        if let Some(file) = file {
            let o = by_binary.iter().position(|a| a.is_empty()).unwrap();
            by_binary[o] = text(&d.join("binary").join(file)).to_string();
            in_process[o] = text(&d.join("process").join(file)).to_string();
        }
        std::fs::create_dir_all(d.join("binary")).unwrap();
        std::fs::create_dir_all(d.join("process")).unwrap();
        let out = bin().args(&by_binary).arg("--json").output().unwrap();
        assert!(out.status.success());
        let argv: Vec<std::ffi::OsString> = std::iter::once("ratmotion".to_string())
            .chain(in_process)
            .map(Into::into)
            .collect();
        let run = ratmotion::job::run_to_json(&argv).unwrap();
        let stdout = String::from_utf8(out.stdout).unwrap();
        let binary_dir = text(&d.join("binary")).to_string();
        let process_dir = text(&d.join("process")).to_string();
        assert_eq!(
            run.json,
            stdout.replace(&binary_dir, &process_dir),
            "{args:?}"
        );
        assert_eq!(run.exit, 0);
        if let Some(file) = file {
            assert_eq!(
                std::fs::read(d.join("binary").join(file)).unwrap(),
                std::fs::read(d.join("process").join(file)).unwrap()
            );
        }
    }
    let err = ratmotion::job::run_to_json(&["ratmotion", "info", "missing.glb"].map(Into::into))
        .unwrap_err();
    let out = bin().args(["info", "missing.glb"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(format!("ratmotion: error: {}\n", err.message()), stderr);
    assert!(!err.is_usage());
}
