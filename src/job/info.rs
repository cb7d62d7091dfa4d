//! The `info` job: nodes, animations, channels, key counts, interpolation and duration.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::JobError;
use crate::io;

/// A checked info job.
#[derive(Clone, Debug)]
pub struct InfoJob {
    /// A `.gltf`, `.glb` (or `.obj`) file.
    pub file: PathBuf,
}

/// Nodes, animations, channels, key counts, interpolation and duration of a glTF file.
pub fn info(path: &Path) -> Result<Value, JobError> {
    let mut loaded = io::load(path)?;
    // Keys compressed with EXT_meshopt_compression are counted as decoded.
    loaded.decode_animations(path)?;
    let view = &loaded.view;
    let listed = view.node_names_children();
    let nodes: Vec<Value> = listed
        .iter()
        .enumerate()
        .map(|(i, (name, children))| {
            json!({
                "index": i,
                "name": name,
                "mesh": view.node_mesh(i),
                "children": children,
            })
        })
        .collect();
    let bin = loaded.document.bin.as_slice();
    let mut animations = Vec::new();
    for (a, anim) in view.animations.iter().enumerate() {
        let mut channels = Vec::new();
        for (c, ch) in anim.channels.iter().enumerate() {
            let times = view
                .channel_data(bin, a, c)
                .map_err(|source| JobError::Verify {
                    file: path.to_path_buf(),
                    source: source.into(),
                })?
                .times;
            channels.push(json!({
                "node": ch.node,
                "node_name": listed.get(ch.node).and_then(|n| n.0.as_deref()),
                "path": ch.path.name(),
                "interpolation": ch.interpolation.name(),
                "keys": times.len(),
                "start": times.first(),
                "end": times.last(),
            }));
        }
        let end = channels
            .iter()
            .filter_map(|c| c["end"].as_f64())
            .fold(0.0f64, f64::max);
        animations.push(json!({"name": anim.name, "duration": end, "channels": channels}));
    }
    Ok(json!({"file": path, "nodes": nodes, "animations": animations}))
}

/// The summary as text.
pub(super) fn print_summary(out: &mut dyn Write, doc: &Value) -> std::io::Result<()> {
    let nodes = doc["nodes"].as_array().map_or(&[][..], Vec::as_slice);
    writeln!(out, "{} nodes", nodes.len())?;
    for n in nodes {
        writeln!(
            out,
            "  [{}] {}{}",
            n["index"],
            n["name"].as_str().unwrap_or("(unnamed)"),
            if n["mesh"].is_null() { "" } else { " (mesh)" }
        )?;
    }
    for a in doc["animations"].as_array().map_or(&[][..], Vec::as_slice) {
        writeln!(
            out,
            "animation `{}`: {} s",
            a["name"].as_str().unwrap_or(""),
            a["duration"]
        )?;
        for c in a["channels"].as_array().map_or(&[][..], Vec::as_slice) {
            writeln!(
                out,
                "  node {} `{}` {}: {} keys, {}",
                c["node"],
                c["node_name"].as_str().unwrap_or(""),
                c["path"].as_str().unwrap_or(""),
                c["keys"],
                c["interpolation"].as_str().unwrap_or("")
            )?;
        }
    }
    Ok(())
}
