//! Baking motions into glTF animation channels, and dense per-frame transforms.

pub mod frames;
pub mod keys;
pub mod player;
pub mod targets;

use serde::Serialize;
use serde_json::{json, Value};

use crate::io::document::min_max;
use crate::io::Document;
use crate::motion::Motion;
use crate::scene::SceneGraph;
use crate::spec::{AnyMotion, SpecFile};
use keys::{keys_at, place_keys, KeyError, KeyJob, Keys};
use player::{Interpolation, Player, StoredKey};
use targets::{default_tolerance, resolve, Driven, Target, TargetError};

/// How to bake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeOptions {
    /// LINEAR or CUBICSPLINE samplers.
    pub interpolation: Interpolation,
    /// Whose playback the tolerance holds for.
    pub player: Player,
    /// Absolute tolerance in scene units; `None`: the default.
    pub tolerance: Option<f64>,
    /// `Some(fps)`: one LINEAR key per frame at the `frames` times, no reduction.
    pub dense_fps: Option<f64>,
}

/// Why a bake failed.
#[derive(Debug, thiserror::Error)]
pub enum BakeError {
    /// The spec does not fit the document.
    #[error(transparent)]
    Target(#[from] TargetError),
    /// Keys could not meet the tolerance.
    #[error("motions[{motion}]: {source}")]
    Keys {
        /// Motion index.
        motion: usize,
        /// Why.
        source: KeyError,
    },
    /// Options that do not go together, or out of range.
    #[error("{0}")]
    Options(String),
    /// The document's hierarchy cannot be used.
    #[error("{0}")]
    Scene(String),
}

/// What one motion's channels hold.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChannelReport {
    /// Index of the motion in the spec.
    pub motion: usize,
    /// The motion's name.
    pub name: Option<String>,
    /// Index of the driven node in the output.
    pub node: usize,
    /// Its name.
    pub node_name: Option<String>,
    /// Keys in each of its channels (translation and rotation share them).
    pub keys: usize,
    /// The largest deviation measured at the corners, in scene units (an upper bound: the
    /// error in the node's frame times the parent's largest stretch).
    pub max_error: f64,
    /// Where it was measured, in seconds.
    pub max_error_time: f64,
}

/// What a bake did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BakeReport {
    /// The animation's name.
    pub animation: String,
    /// The tolerance in scene units.
    pub tolerance: f64,
    /// `"LINEAR"` or `"CUBICSPLINE"`.
    pub interpolation: &'static str,
    /// `"gltf"` or `"blender"`.
    pub player: &'static str,
    /// Whether the keys are one per frame.
    pub dense: bool,
    /// One entry per motion.
    pub channels: Vec<ChannelReport>,
}

impl BakeReport {
    /// Whether every channel is within the tolerance.
    pub fn within_tolerance(&self) -> bool {
        self.channels.iter().all(|c| c.max_error <= self.tolerance)
    }
}

/// Places keys for every motion of `spec` in `doc` and adds the animation. `progress` is
/// called with the number of motions done.
pub fn bake(
    mut doc: Document,
    from_obj: bool,
    spec: &SpecFile,
    animation_name: &str,
    opts: &BakeOptions,
    progress: &mut dyn FnMut(usize),
) -> Result<(Document, BakeReport), BakeError> {
    if opts.player == Player::Blender && opts.interpolation == Interpolation::Cubic {
        return Err(BakeError::Options(
            "--player blender refuses --interpolation cubic: Blender's importer discards \
             CUBICSPLINE tangents (it makes Bezier keys with automatic handles), so no \
             tolerance could hold; use linear"
                .into(),
        ));
    }
    if opts.dense_fps.is_some() && opts.interpolation == Interpolation::Cubic {
        return Err(BakeError::Options(
            "--dense writes one LINEAR key per frame; it does not go with --interpolation cubic"
                .into(),
        ));
    }
    if let Some(t) = opts.tolerance {
        if !(t > 0.0 && t.is_finite()) {
            return Err(BakeError::Options(format!(
                "--tolerance must be a positive number, found {t}"
            )));
        }
    }
    if let Some(fps) = opts.dense_fps {
        if !(fps > 0.0 && fps.is_finite()) {
            return Err(BakeError::Options(format!(
                "--fps must be a positive number, found {fps}"
            )));
        }
    }
    let graph = SceneGraph::of(&doc).map_err(BakeError::Scene)?;
    let targets = resolve(&graph, spec, from_obj)?;
    let tolerance = opts
        .tolerance
        .unwrap_or_else(|| default_tolerance(&targets, spec));
    let mut placed: Vec<Keys> = Vec::new();
    for (done, t) in targets.iter().enumerate() {
        let m = &spec.motions[t.motion].motion;
        let job = KeyJob {
            corners: &t.corners,
            tolerance: tolerance / (t.stretch.max(1e-300) * t.depth as f64),
            interpolation: opts.interpolation,
            player: opts.player,
        };
        let keys = match opts.dense_fps {
            Some(fps) => {
                let (a, b) = m.domain();
                let count = (b - a) * fps;
                if count > keys::MAX_KEYS as f64 {
                    return Err(BakeError::Options(format!(
                        "motions[{}]: {count:.0} frames at --fps {fps}; the limit is {}",
                        t.motion,
                        keys::MAX_KEYS
                    )));
                }
                keys_at(m, &job, &frames::frame_times(a, b, fps))
            }
            None => place_keys(m, &job, &breaks(m, opts.interpolation)).map_err(|source| {
                BakeError::Keys {
                    motion: t.motion,
                    source,
                }
            })?,
        };
        placed.push(keys);
        progress(done + 1);
    }
    let mut channels = Vec::new();
    let mut anim_samplers = Vec::new();
    let mut anim_channels = Vec::new();
    for (t, keys) in targets.iter().zip(&placed) {
        let node = apply_node(&mut doc, &graph, t, spec, &keys.keys[0])?;
        let (input, t_out, r_out) = write_keys(&mut doc, &keys.keys, opts.interpolation);
        let interp = interpolation_name(opts.interpolation);
        for (path, output) in [("translation", t_out), ("rotation", r_out)] {
            anim_samplers.push(json!({"input": input, "output": output, "interpolation": interp}));
            anim_channels.push(json!({
                "sampler": anim_samplers.len() - 1,
                "target": {"node": node, "path": path},
            }));
        }
        let m = &spec.motions[t.motion];
        channels.push(ChannelReport {
            motion: t.motion,
            name: m.name.clone(),
            node,
            node_name: doc.array("nodes")[node]
                .get("name")
                .and_then(Value::as_str)
                .map(str::to_string),
            keys: keys.keys.len(),
            max_error: keys.max_error * t.stretch,
            max_error_time: keys.max_error_time,
        });
    }
    doc.push(
        "animations",
        json!({"name": animation_name, "channels": anim_channels, "samplers": anim_samplers}),
    );
    doc.finish_buffers(None);
    let report = BakeReport {
        animation: animation_name.to_string(),
        tolerance,
        interpolation: interpolation_name(opts.interpolation),
        player: match opts.player {
            Player::Gltf => "gltf",
            Player::Blender => "blender",
        },
        dense: opts.dense_fps.is_some(),
        channels,
    };
    Ok((doc, report))
}

fn interpolation_name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Linear => "LINEAR",
        Interpolation::Cubic => "CUBICSPLINE",
    }
}

/// Times that must carry a key: where the motion is only C0 (a corner) for LINEAR, and also
/// C1 for CUBICSPLINE (where in- and out-tangents differ or the curvature jumps).
fn breaks(m: &AnyMotion, interpolation: Interpolation) -> Vec<f64> {
    let AnyMotion::BSpline(b) = m else {
        return Vec::new();
    };
    let needed = match interpolation {
        Interpolation::Linear => 0,
        Interpolation::Cubic => 1,
    };
    let mut out: Vec<f64> = m
        .curve()
        .breakpoints()
        .filter(|&t| b.continuity_at(t).is_some_and(|c| c <= needed))
        .collect();
    out.dedup();
    out
}

fn f32s(v: &[f64]) -> Vec<f32> {
    #[allow(clippy::cast_possible_truncation)]
    v.iter().map(|&x| x as f32).collect()
}

/// Writes the key accessors; returns (input, translation output, rotation output).
fn write_keys(
    doc: &mut Document,
    keys: &[StoredKey],
    interp: Interpolation,
) -> (usize, usize, usize) {
    let times = f32s(&keys.iter().map(|k| k.time).collect::<Vec<_>>());
    let (tmin, tmax) = min_max(&times, 1);
    let input = doc.push_f32_accessor(&times, "SCALAR", Some((tmin, tmax)), None);
    let n = keys.len();
    let mut tr: Vec<f64> = Vec::new();
    let mut rot: Vec<f64> = Vec::new();
    for (i, k) in keys.iter().enumerate() {
        match interp {
            Interpolation::Linear => {
                tr.extend(k.translation.to_array());
                rot.extend(k.rotation.to_array());
            }
            Interpolation::Cubic => {
                // a_1 and b_n SHOULD be zero (never used in playback).
                let (ti, ri) = if i == 0 {
                    (glam::DVec3::ZERO, glam::DVec4::ZERO)
                } else {
                    k.in_tangent
                };
                let (to, ro) = if i + 1 == n {
                    (glam::DVec3::ZERO, glam::DVec4::ZERO)
                } else {
                    k.out_tangent
                };
                tr.extend(ti.to_array());
                tr.extend(k.translation.to_array());
                tr.extend(to.to_array());
                rot.extend(ri.to_array());
                rot.extend(k.rotation.to_array());
                rot.extend(ro.to_array());
            }
        }
    }
    let t_out = doc.push_f32_accessor(&f32s(&tr), "VEC3", None, None);
    let r_out = doc.push_f32_accessor(&f32s(&rot), "VEC4", None, None);
    (input, t_out, r_out)
}

/// Sets the driven node up for animation (TRS, rest pose = the first key) and returns its
/// index; a new root is created for [`Driven::NewRoot`].
fn apply_node(
    doc: &mut Document,
    graph: &SceneGraph,
    t: &Target,
    spec: &SpecFile,
    first: &StoredKey,
) -> Result<usize, BakeError> {
    let translation = first.translation.to_array();
    let rotation = first.rotation.to_array();
    match t.driven {
        Driven::NewRoot => {
            let name = spec.motions[t.motion]
                .name
                .clone()
                .unwrap_or_else(|| "motion".to_string());
            let node = doc.push(
                "nodes",
                json!({"name": name, "children": graph.roots, "translation": translation, "rotation": rotation}),
            );
            let scene = graph.scene.unwrap_or(0);
            if doc.array("scenes").is_empty() {
                doc.push("scenes", json!({"nodes": []}));
            }
            doc.array_mut("scenes")[scene]["nodes"] = json!([node]);
            Ok(node)
        }
        Driven::Node(n) => {
            let node = &mut doc.array_mut("nodes")[n];
            let Value::Object(obj) = node else {
                return Err(BakeError::Scene(format!("nodes[{n}] is not an object")));
            };
            if obj.remove("matrix").is_some() && t.scale != glam::DVec3::ONE {
                obj.insert("scale".into(), json!(t.scale.to_array()));
            }
            obj.insert("translation".into(), json!(translation));
            obj.insert("rotation".into(), json!(rotation));
            Ok(n)
        }
    }
}
