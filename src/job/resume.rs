//! What lets `batch` skip a job already done: a record beside its output,
//! `OUTPUT.ratmotion.json`, holding a SHA-256 of everything the output is made from and the
//! job's report.
//!
//! The hash covers ratmotion's version, the command and its arguments as the manifest writes
//! them (keys in order, `json` and `quiet` left out), and the bytes of every file the job reads:
//! its path arguments, the buffers and images a `.gltf` names, the material libraries of an
//! `.obj`. A job is skipped when its output and the files the record lists are there with the
//! recorded sizes and the hash matches. The record is removed before a job runs and written,
//! atomically, after it succeeds, so one that is there describes the output beside it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use sha2::{Digest, Sha256};

use crate::io::{write_atomic, Destination, OutputError};

/// The record beside an output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The ratmotion that wrote it.
    pub ratmotion: String,
    /// The hash of the job's inputs and options, in hex.
    pub hash: String,
    /// The files written (names in the output's folder) and their sizes in bytes.
    pub files: Vec<(String, u64)>,
    /// The job's report (its `--json`).
    pub summary: Value,
}

/// The record's path: `OUTPUT.ratmotion.json`.
pub fn record_path(output: &Path) -> PathBuf {
    let mut name = output.as_os_str().to_owned();
    name.push(".ratmotion.json");
    PathBuf::from(name)
}

/// The hash of a job: ratmotion's version, the command, its arguments and the bytes of every
/// file it reads (`inputs`, and what they name).
pub fn fingerprint(command: &str, keys: &Map<String, Value>, inputs: &[PathBuf]) -> String {
    let mut h = Sha256::new();
    let mut part = |bytes: &[u8]| {
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(bytes);
    };
    part(env!("CARGO_PKG_VERSION").as_bytes());
    part(command.as_bytes());
    let options: Map<String, Value> = keys
        .iter()
        .filter(|(k, _)| !matches!(k.as_str(), "json" | "quiet"))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    part(Value::Object(options).to_string().as_bytes());
    let mut files: Vec<PathBuf> = Vec::new();
    for input in inputs {
        files.push(input.clone());
        files.extend(companions(input));
    }
    // The paths as written are in the options; the files' places on this machine (the
    // manifest's folder as reached from here) are not hashed, so that a manifest named from
    // another folder, or by an absolute path as the Dask runner names it, finds its records.
    for file in files {
        match std::fs::read(&file) {
            Ok(bytes) => part(Sha256::digest(&bytes).as_slice()),
            Err(_) => part(b"(missing)"),
        }
    }
    h.finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<String>()
}

/// The files that a `.gltf` names (buffers and images outside data URIs) and the material
/// libraries of an `.obj`, as paths beside it. Unreadable files name nothing.
fn companions(file: &Path) -> Vec<PathBuf> {
    let dir = file.parent().unwrap_or(Path::new(""));
    let ext = file
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("gltf") => {
            let Ok(doc) = std::fs::read(file)
                .map_err(|_| ())
                .and_then(|b| serde_json::from_slice::<Value>(&b).map_err(|_| ()))
            else {
                return Vec::new();
            };
            ["buffers", "images"]
                .iter()
                .filter_map(|k| doc.get(*k).and_then(Value::as_array))
                .flatten()
                .filter_map(|v| v.get("uri").and_then(Value::as_str))
                .filter(|u| !u.starts_with("data:"))
                .map(|u| dir.join(percent_decoded(u)))
                .collect()
        }
        Some("obj") => std::fs::read_to_string(file)
            .map(|text| {
                text.lines()
                    .filter_map(|l| l.trim().strip_prefix("mtllib "))
                    .flat_map(str::split_whitespace)
                    .map(|m| dir.join(m))
                    .collect()
            })
            .unwrap_or_default(),
        _ => Vec::new(),
    }
}

/// `%XX` escapes decoded (a URI's file name).
fn percent_decoded(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The record of an output, when it describes what is there now: the output and every file
/// it lists at the recorded sizes, and the same hash.
pub fn up_to_date(output: &Path, hash: &str) -> Option<Record> {
    let bytes = std::fs::read(record_path(output)).ok()?;
    let record: Record = serde_json::from_slice(&bytes).ok()?;
    let dir = output.parent().unwrap_or(Path::new(""));
    let present = output.is_file()
        && record.files.iter().all(|(name, size)| {
            std::fs::metadata(dir.join(name)).is_ok_and(|m| m.is_file() && m.len() == *size)
        });
    (present && record.hash == hash).then_some(record)
}

/// Removes an output's record (before its job runs again); a missing one is fine.
pub fn forget(output: &Path) -> Result<(), OutputError> {
    match std::fs::remove_file(record_path(output)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(OutputError::Io {
            path: record_path(output),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Writes an output's record, atomically. `files` are the files the job wrote, as its report
/// lists them.
pub fn remember(output: &Path, hash: &str, summary: &Value) -> Result<(), OutputError> {
    let files = summary
        .get("files")
        .and_then(Value::as_array)
        .map(|list| {
            list.iter()
                .filter_map(|f| {
                    let name = Path::new(f.get(0)?.as_str()?).file_name()?;
                    Some((name.to_string_lossy().into_owned(), f.get(1)?.as_u64()?))
                })
                .collect()
        })
        .unwrap_or_default();
    let record = Record {
        ratmotion: env!("CARGO_PKG_VERSION").to_string(),
        hash: hash.to_string(),
        files,
        summary: summary.clone(),
    };
    let path = record_path(output);
    write_atomic(&Destination::File(path), &[], |w| {
        serde_json::to_writer(&mut *w, &record)?;
        w.write_all(b"\n")
    })
}
