//! The `info` job: nodes, animations, channels (node channels and `KHR_animation_pointer`
//! ones), key counts, interpolation and duration, and what breaks the glTF rules.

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

/// Animation lines the text summary shows before it counts the rest.
const ANIMATION_LINES: usize = 6;

/// The name of animation `i` in every summary: its own, else `animations[i]`.
pub fn animation_label(name: Option<&str>, i: usize) -> String {
    name.map_or_else(|| format!("animations[{i}]"), str::to_string)
}

/// Nodes, animations, channels, key counts, interpolation and duration of a glTF file, and
/// the problems of its animations (listed: a channel whose keys cannot be counted is an
/// error).
pub fn info(path: &Path) -> Result<Value, JobError> {
    let mut loaded = io::load(path)?;
    // Keys compressed with EXT_meshopt_compression are counted as decoded.
    loaded.decode_animations(path)?;
    let problems = loaded.animation_problems();
    if let Some(p) = problems.iter().find(|p| p.problem.unreadable()) {
        return Err(io::InputError::Animation(Box::new(io::AnimationError {
            file: path.to_path_buf(),
            problem: p.clone(),
        }))
        .into());
    }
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
        let pointers: Vec<Value> = anim
            .pointers
            .iter()
            .map(|p| {
                let times = view.key_times(bin, p.input);
                json!({
                    "channel": p.channel,
                    "pointer": p.pointer,
                    "interpolation": p.interpolation.name(),
                    "keys": times.len(),
                    "start": times.first(),
                    "end": times.last(),
                })
            })
            .collect();
        let all = || channels.iter().chain(&pointers);
        let end = all()
            .filter_map(|c| c["end"].as_f64())
            .fold(0.0f64, f64::max);
        let keys: u64 = all().filter_map(|c| c["keys"].as_u64()).sum();
        animations.push(json!({
            "name": anim.name,
            "duration": end,
            "keys": keys,
            "channels": channels,
            "pointers": pointers,
        }));
    }
    let problems: Vec<String> = problems.iter().map(ToString::to_string).collect();
    Ok(json!({"file": path, "nodes": nodes, "animations": animations, "problems": problems}))
}

/// The summary as text: a line for the file, one per animation (the first few unless
/// `verbose`), the first problem; with `verbose`, every node, channel and problem.
pub(super) fn print_summary(
    out: &mut dyn Write,
    doc: &Value,
    verbose: bool,
) -> std::io::Result<()> {
    let list = |v: &Value| v.as_array().map_or(&[][..], Vec::as_slice).to_vec();
    let nodes = list(&doc["nodes"]);
    let animations = list(&doc["animations"]);
    let meshes = nodes.iter().filter(|n| !n["mesh"].is_null()).count();
    writeln!(
        out,
        "{}: {} ({meshes} with a mesh), {}",
        doc["file"].as_str().unwrap_or(""),
        super::counted(nodes.len(), "node"),
        super::counted(animations.len(), "animation")
    )?;
    if verbose {
        for n in &nodes {
            writeln!(
                out,
                "  node [{}] {}{}",
                n["index"],
                n["name"].as_str().unwrap_or("(unnamed)"),
                if n["mesh"].is_null() { "" } else { " (mesh)" }
            )?;
        }
    }
    let shown = if verbose {
        animations.len()
    } else {
        ANIMATION_LINES
    };
    for (i, a) in animations.iter().enumerate().take(shown) {
        print_animation(out, a, i, verbose)?;
    }
    if animations.len() > shown {
        writeln!(
            out,
            "  and {} more animations (--verbose lists them)",
            animations.len() - shown
        )?;
    }
    let problems = list(&doc["problems"]);
    let shown = if verbose { problems.len() } else { 1 };
    for p in problems.iter().take(shown) {
        writeln!(out, "  problem: {}", p.as_str().unwrap_or(""))?;
    }
    if problems.len() > shown {
        writeln!(
            out,
            "  and {} more problems (--verbose lists them)",
            problems.len() - shown
        )?;
    }
    Ok(())
}

/// One animation's line, and with `verbose` a line per channel.
fn print_animation(out: &mut dyn Write, a: &Value, i: usize, verbose: bool) -> std::io::Result<()> {
    let channels = a["channels"].as_array().map_or(&[][..], Vec::as_slice);
    let pointers = a["pointers"].as_array().map_or(&[][..], Vec::as_slice);
    writeln!(
        out,
        "  animation `{}`: {:.3} s, {}{}, {} keys",
        animation_label(a["name"].as_str(), i),
        a["duration"].as_f64().unwrap_or(0.0),
        super::counted(channels.len() + pointers.len(), "channel"),
        if pointers.is_empty() {
            String::new()
        } else {
            format!(" ({} KHR_animation_pointer)", pointers.len())
        },
        a["keys"]
    )?;
    if !verbose {
        return Ok(());
    }
    for c in channels {
        writeln!(
            out,
            "    node {} `{}` {}: {} keys, {}",
            c["node"],
            c["node_name"].as_str().unwrap_or(""),
            c["path"].as_str().unwrap_or(""),
            c["keys"],
            c["interpolation"].as_str().unwrap_or("")
        )?;
    }
    for p in pointers {
        writeln!(
            out,
            "    pointer {}: {} keys, {} (kept as it is)",
            p["pointer"].as_str().unwrap_or(""),
            p["keys"],
            p["interpolation"].as_str().unwrap_or("")
        )?;
    }
    Ok(())
}
