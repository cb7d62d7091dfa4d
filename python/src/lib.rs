//! The extension module `ratmotion._ratmotion`: the command line's in-process route
//! (`ratmotion::job::run_to_json`) and `batch`'s manifest and job runner, for the pure-Python
//! package around it (`ratmotion/__init__.py`, `ratmotion/dask.py`), which turns the results
//! into dicts, numpy arrays and exceptions.
//!
//! Every function releases the GIL while the work runs. Errors come back as values (a kind
//! and a message) rather than exceptions, so that the exception classes live in Python.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use ratmotion::job::{self, ManifestJob};
use serde_json::{json, Map, Value};

/// What `run` gives: `(kind, exit, json, message, warnings)`. `kind` is `"ok"` (exit 0, or
/// 1 for a verification that did not pass, with its verdict as the message), `"usage"`
/// (arguments that clap or the job refused) or `"error"` (the job failed); both of these last
/// exit 2.
type Run = (&'static str, u8, String, Option<String>, Vec<String>);

/// Runs `command` with its arguments by name (a JSON object, as a manifest line writes them)
/// through the command line's own parsing and checks, as `ratmotion COMMAND ... --json` would.
#[pyfunction]
fn run(py: Python<'_>, command: String, keys: String) -> Run {
    py.detach(move || {
        let keys: Map<String, Value> = match serde_json::from_str(&keys) {
            Ok(k) => k,
            Err(e) => return ("usage", 2, String::new(), Some(e.to_string()), Vec::new()),
        };
        let args = match job::argv(&command, &keys, None) {
            Ok(a) => a,
            Err(e) => return ("usage", 2, String::new(), Some(e.to_string()), Vec::new()),
        };
        match job::run_to_json(&args) {
            Ok(r) => ("ok", r.exit, r.json, r.verdict, r.warnings),
            Err(e) if e.is_usage() => ("usage", 2, String::new(), Some(e.message()), Vec::new()),
            Err(e) => ("error", 2, String::new(), Some(e.message()), Vec::new()),
        }
    })
}

/// The jobs of a manifest as `batch` checks them, as a JSON list of `{"line", "command",
/// "input", "output", "text"}` (`text`: the line itself), the shard's only when `shard` is
/// `(K, N)`; or `(false, message)` with the command line's message.
#[pyfunction]
#[pyo3(signature = (path, shard=None))]
fn manifest_jobs(py: Python<'_>, path: PathBuf, shard: Option<(usize, usize)>) -> (bool, String) {
    py.detach(move || {
        let shard = match shard.map(|(k, n)| job::Shard::parse(&format!("{k}/{n}"))) {
            Some(Err(e)) => return (false, job::error_message(&e)),
            s => s.and_then(Result::ok),
        };
        let manifest = match job::Manifest::load(&path) {
            Ok(m) => m,
            Err(e) => return (false, job::error_message(&e)),
        };
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        let jobs: Vec<Value> = manifest
            .jobs
            .iter()
            .filter(|j| shard.is_none_or(|s| s.takes(j.line)))
            .map(|j| {
                json!({
                    "line": j.line,
                    "command": j.command,
                    "input": j.input,
                    "output": j.output,
                    "text": lines.get(j.line).copied().unwrap_or_default(),
                })
            })
            .collect();
        (true, Value::Array(jobs).to_string())
    })
}

/// Runs the job of line `line` (from 0) of the manifest at `path`, whose text is `text`, as
/// `batch` does (skipped when up to date unless `force`), and gives its report line as JSON.
#[pyfunction]
#[pyo3(signature = (path, line, text, force=false))]
fn run_manifest_line(
    py: Python<'_>,
    path: PathBuf,
    line: usize,
    text: String,
    force: bool,
) -> (bool, String) {
    py.detach(move || {
        let base = path.parent().filter(|p| !p.as_os_str().is_empty());
        match job::parse_line(line, &text, base) {
            Ok(j) => (true, report_json(&j, force)),
            Err(e) => (
                false,
                job::error_message(&job::ManifestError::Line {
                    file: path.clone(),
                    line: line + 1,
                    why: e,
                }),
            ),
        }
    })
}

fn report_json(j: &ManifestJob, force: bool) -> String {
    serde_json::to_string(&job::run_line(j, force)).unwrap_or_default()
}

/// The sidecar record `batch` keeps beside an output (`OUTPUT.ratmotion.json`).
#[pyfunction]
fn record_path(output: PathBuf) -> PathBuf {
    job::record_path(Path::new(&output))
}

/// The extension module of the `ratmotion` package.
#[pymodule]
fn _ratmotion(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(manifest_jobs, m)?)?;
    m.add_function(wrap_pyfunction!(run_manifest_line, m)?)?;
    m.add_function(wrap_pyfunction!(record_path, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
