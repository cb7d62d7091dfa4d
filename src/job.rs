//! The `bake`, `verify` and `info` jobs: files in, files and reports out. The binary only
//! parses flags and prints.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::{json, Value};

use crate::bake::{bake, BakeError, BakeOptions, BakeReport};
use crate::io::gltf_write::{bin_path, write, Container};
use crate::io::{self, InputError};
use crate::output::OutputError;
use crate::spec::{SpecError, SpecFile};
use crate::verify::{verify, VerifyReport};

/// Why a job failed (all exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The spec.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The input mesh file.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The bake, with the spec file it concerns.
    #[error("{}: {source}", spec.display())]
    Bake {
        /// The spec file.
        spec: PathBuf,
        /// Why.
        source: BakeError,
    },
    /// Writing the output.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Anything else, with its file.
    #[error("{}: {message}", file.display())]
    Other {
        /// The file concerned.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A checked bake job.
#[derive(Clone, Debug)]
pub struct BakeJob {
    /// The mesh file.
    pub input: PathBuf,
    /// The motion spec.
    pub spec: PathBuf,
    /// The output file.
    pub output: PathBuf,
    /// The container, from the output's extension and `--embed`.
    pub container: Container,
    /// How to bake.
    pub options: BakeOptions,
}

/// What a bake wrote.
#[derive(Clone, Debug, Serialize)]
pub struct BakeOutcome {
    /// The report of the key placement.
    #[serde(flatten)]
    pub report: BakeReport,
    /// The files written and their sizes in bytes.
    pub files: Vec<(PathBuf, u64)>,
    /// Warnings met while loading.
    pub warnings: Vec<String>,
}

/// The container for an output path.
pub fn container_for(output: &Path, embed: bool) -> Result<Container, String> {
    match output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("glb") if embed => {
            Err("--embed applies to .gltf outputs; a .glb holds its buffer".into())
        }
        Some("glb") => Ok(Container::Glb),
        Some("gltf") if embed => Ok(Container::GltfEmbedded),
        Some("gltf") => Ok(Container::Gltf),
        _ => Err(format!(
            "{}: the output must end in .glb or .gltf",
            output.display()
        )),
    }
}

/// The animation name: the spec file's stem.
pub fn animation_name(spec: &Path) -> String {
    spec.file_stem().map_or_else(
        || "motion".to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// Loads, bakes and writes. `progress(done, total)` is called as motions are placed.
pub fn run_bake(
    job: &BakeJob,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<BakeOutcome, JobError> {
    let spec = SpecFile::load(&job.spec)?;
    let loaded = io::load(&job.input)?;
    let total = spec.motions.len();
    let (doc, report) = bake(
        loaded.document,
        loaded.from_obj,
        &spec,
        &animation_name(&job.spec),
        &job.options,
        &mut |done| progress(done, total),
    )
    .map_err(|source| JobError::Bake {
        spec: job.spec.clone(),
        source,
    })?;
    let mut inputs: Vec<PathBuf> = vec![job.input.clone(), job.spec.clone()];
    inputs.extend(loaded.resources);
    if job.container == Container::Gltf && same_path(&bin_path(&job.output), &inputs) {
        return Err(JobError::Output(OutputError::SameAsInput {
            path: bin_path(&job.output),
        }));
    }
    let refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let written = write(doc, &job.output, job.container, &refs)?;
    Ok(BakeOutcome {
        report,
        files: written.files,
        warnings: loaded.warnings,
    })
}

fn same_path(p: &Path, list: &[PathBuf]) -> bool {
    let Ok(a) = std::fs::canonicalize(p) else {
        return false;
    };
    list.iter()
        .any(|q| std::fs::canonicalize(q).is_ok_and(|b| a == b))
}

/// Re-imports `output` and compares it with the exact motions of `spec` applied to `input`.
pub fn run_verify(
    output: &Path,
    spec_path: &Path,
    input: &Path,
    tolerance: Option<f64>,
    player: crate::bake::player::Player,
) -> Result<VerifyReport, JobError> {
    let spec = SpecFile::load(spec_path)?;
    let original = io::load(input)?;
    let baked = io::load(output)?;
    if let Some(t) = tolerance {
        if !(t > 0.0 && t.is_finite()) {
            return Err(JobError::Other {
                file: output.to_path_buf(),
                message: format!("--tolerance must be a positive number, found {t}"),
            });
        }
    }
    verify(
        &baked.document,
        &original.document,
        original.from_obj,
        &spec,
        &animation_name(spec_path),
        tolerance,
        player,
    )
    .map_err(|message| JobError::Other {
        file: output.to_path_buf(),
        message,
    })
}

/// Nodes, animations, channels, key counts, interpolation and duration of a glTF file.
pub fn info(path: &Path) -> Result<Value, JobError> {
    let loaded = io::load(path)?;
    let doc = &loaded.document;
    let root = gltf::json::Root::from_slice(&doc.json_bytes()).map_err(|e| JobError::Other {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let gdoc = gltf::Document::from_json_without_validation(root);
    let nodes: Vec<Value> = gdoc
        .nodes()
        .map(|n| {
            json!({
                "index": n.index(),
                "name": n.name(),
                "mesh": n.mesh().map(|m| m.index()),
                "children": n.children().map(|c| c.index()).collect::<Vec<_>>(),
            })
        })
        .collect();
    let bin = doc.bin.as_slice();
    let animations: Vec<Value> = gdoc
        .animations()
        .map(|a| {
            let channels: Vec<Value> = a
                .channels()
                .map(|c| {
                    let times: Vec<f32> = c
                        .reader(|_| Some(bin))
                        .read_inputs()
                        .map(Iterator::collect)
                        .unwrap_or_default();
                    json!({
                        "node": c.target().node().index(),
                        "node_name": c.target().node().name(),
                        "path": format!("{:?}", c.target().property()).to_lowercase(),
                        "interpolation": format!("{:?}", c.sampler().interpolation()).to_uppercase(),
                        "keys": times.len(),
                        "start": times.first(),
                        "end": times.last(),
                    })
                })
                .collect();
            let end = channels
                .iter()
                .filter_map(|c| c["end"].as_f64())
                .fold(0.0f64, f64::max);
            json!({"name": a.name(), "duration": end, "channels": channels})
        })
        .collect();
    Ok(json!({"file": path, "nodes": nodes, "animations": animations}))
}
