//! Re-import a baked file and compare it against the exact motion.
//!
//! The file is read back through the gltf crate and every channel of the bake's animation is
//! played by the glTF rules with code of its own (glam's slerp for LINEAR rotations, Bézier
//! control points and de Casteljau for CUBICSPLINE, Blender's nlerp for `--player blender`),
//! sharing nothing with the baker's playback. The world transform of every mesh node is
//! compared with the analytic one at dense times, at every key and at every midpoint between
//! keys; the deviation is measured at the 8 corners of each mesh's box, in scene units.

use std::collections::BTreeSet;

use glam::{DMat4, DQuat, DVec3, DVec4};
use serde::Serialize;

use crate::bake::player::Player;
use crate::bake::targets::{resolve, Driven, Target};
use crate::io::Document;
use crate::motion::Motion;
use crate::scene::SceneGraph;
use crate::spec::SpecFile;

/// Uniform sample times over the whole animation, besides keys and midpoints.
pub const DENSE_SAMPLES: usize = 2000;

#[derive(Clone, Debug)]
enum Values {
    Translation(Vec<DVec3>),
    Rotation(Vec<DQuat>),
    Scale(Vec<DVec3>),
}

#[derive(Clone, Debug)]
struct Channel {
    node: usize,
    interpolation: gltf::animation::Interpolation,
    times: Vec<f64>,
    values: Values,
}

/// What the verification found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VerifyReport {
    /// The animation checked.
    pub animation: String,
    /// The tolerance, in scene units.
    pub tolerance: f64,
    /// The largest deviation, in scene units.
    pub max_error: f64,
    /// The mesh node where it was found.
    pub max_error_node: Option<String>,
    /// The time where it was found.
    pub max_error_time: f64,
    /// Times compared.
    pub samples: usize,
    /// Keys per channel: (node name, path, interpolation, keys).
    pub channels: Vec<(String, String, String, usize)>,
    /// Structural problems found (validator rules on animation data).
    pub problems: Vec<String>,
}

impl VerifyReport {
    /// Within tolerance and without problems.
    pub fn passed(&self) -> bool {
        self.max_error <= self.tolerance && self.problems.is_empty()
    }
}

/// Compares `output` (the baked file) with `input` (the file baked from) under `spec`.
pub fn verify(
    output: &Document,
    input: &Document,
    from_obj: bool,
    spec: &SpecFile,
    animation_name: &str,
    tolerance: Option<f64>,
    player: Player,
) -> Result<VerifyReport, String> {
    let in_graph = SceneGraph::of(input)?;
    let out_graph = SceneGraph::of(output)?;
    let targets = resolve(&in_graph, spec, from_obj).map_err(|e| e.to_string())?;
    let tolerance =
        tolerance.unwrap_or_else(|| crate::bake::targets::default_tolerance(&targets, spec));
    let root = gltf::json::Root::from_slice(&output.json_bytes()).map_err(|e| e.to_string())?;
    let gdoc = gltf::Document::from_json_without_validation(root);
    let anim = gdoc
        .animations()
        .filter(|a| a.name() == Some(animation_name))
        .last()
        .ok_or_else(|| format!("the file has no animation named `{animation_name}`"))?;
    let bin = output.bin.as_slice();
    let mut problems = Vec::new();
    let mut channels = Vec::new();
    let mut played = Vec::new();
    for ch in anim.channels() {
        let reader = ch.reader(|_| Some(bin));
        let sampler = ch.sampler();
        let times: Vec<f64> = reader
            .read_inputs()
            .ok_or("a sampler has no input data")?
            .map(f64::from)
            .collect();
        check_input(&sampler, &times, &mut problems);
        let values = match reader
            .read_outputs()
            .ok_or("a sampler has no output data")?
        {
            gltf::animation::util::ReadOutputs::Translations(it) => {
                Values::Translation(it.map(|v| DVec3::from_array(v.map(f64::from))).collect())
            }
            gltf::animation::util::ReadOutputs::Rotations(r) => Values::Rotation(
                r.into_f32()
                    .map(|v| DQuat::from_array(v.map(f64::from)))
                    .collect(),
            ),
            gltf::animation::util::ReadOutputs::Scales(it) => {
                Values::Scale(it.map(|v| DVec3::from_array(v.map(f64::from))).collect())
            }
            gltf::animation::util::ReadOutputs::MorphTargetWeights(_) => continue,
        };
        let interpolation = sampler.interpolation();
        let per_key = if interpolation == gltf::animation::Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let count = match &values {
            Values::Translation(v) | Values::Scale(v) => v.len(),
            Values::Rotation(v) => v.len(),
        };
        if count != times.len() * per_key {
            problems.push(format!(
                "a sampler has {count} outputs for {} keys",
                times.len()
            ));
            continue;
        }
        if let Values::Rotation(v) = &values {
            let step = per_key;
            let offset = usize::from(per_key == 3);
            for (k, q) in v.iter().skip(offset).step_by(step).enumerate() {
                if (q.length() - 1.0).abs() > 0.00769 {
                    problems.push(format!(
                        "rotation key {k} is not unit length ({})",
                        q.length()
                    ));
                    break;
                }
            }
        }
        let node = ch.target().node();
        let path = match ch.target().property() {
            gltf::animation::Property::Translation => "translation",
            gltf::animation::Property::Rotation => "rotation",
            gltf::animation::Property::Scale => "scale",
            gltf::animation::Property::MorphTargetWeights => "weights",
        };
        channels.push((
            node.name().unwrap_or("").to_string(),
            path.to_string(),
            format!("{interpolation:?}"),
            times.len(),
        ));
        played.push(Channel {
            node: node.index(),
            interpolation,
            times,
            values,
        });
    }
    if played.is_empty() {
        return Err(format!("animation `{animation_name}` has no channels"));
    }
    // Sample times: dense, every key, every midpoint.
    let mut times: BTreeSet<u64> = BTreeSet::new();
    let end = played
        .iter()
        .filter_map(|c| c.times.last().copied())
        .fold(0.0f64, f64::max);
    for j in 0..=DENSE_SAMPLES {
        times.insert((end * j as f64 / DENSE_SAMPLES as f64).to_bits());
    }
    for c in &played {
        for w in c.times.windows(2) {
            times.insert(w[0].to_bits());
            times.insert((0.5 * (w[0] + w[1])).to_bits());
        }
        if let Some(&last) = c.times.last() {
            times.insert(last.to_bits());
        }
    }
    let mesh_nodes: Vec<usize> = in_graph
        .scene_nodes()
        .into_iter()
        .filter(|&n| in_graph.nodes[n].mesh_box.is_some())
        .collect();
    let mut worst = (0.0f64, None, 0.0);
    for &bits in &times {
        let t = f64::from_bits(bits);
        let expected = expected_worlds(&in_graph, &targets, spec, t);
        let actual = played_worlds(&out_graph, &played, t, player);
        for &n in &mesh_nodes {
            let bx = in_graph.nodes[n].mesh_box.expect("filtered");
            for c in bx.corners() {
                let e = expected[n]
                    .transform_point3(c)
                    .distance(actual[n].transform_point3(c));
                if e > worst.0 || e.is_nan() {
                    worst = (if e.is_nan() { f64::INFINITY } else { e }, Some(n), t);
                }
            }
        }
    }
    Ok(VerifyReport {
        animation: animation_name.to_string(),
        tolerance,
        max_error: worst.0,
        max_error_node: worst.1.map(|n| {
            in_graph.nodes[n]
                .name
                .clone()
                .unwrap_or_else(|| format!("nodes[{n}]"))
        }),
        max_error_time: worst.2,
        samples: times.len(),
        channels,
        problems,
    })
}

/// Validator rules on a sampler's input: strictly increasing, `>= 0`, exact f32 `min`/`max`.
fn check_input(sampler: &gltf::animation::Sampler, times: &[f64], problems: &mut Vec<String>) {
    if times.len() < 2 {
        problems.push("a sampler has fewer than 2 keys".into());
    }
    if times.first().is_some_and(|&t| t < 0.0) {
        problems.push("a sampler input is negative".into());
    }
    if times.windows(2).any(|w| w[1] <= w[0]) {
        problems.push("a sampler input does not increase strictly".into());
    }
    let input = sampler.input();
    let min = input
        .min()
        .and_then(|v| v.as_array().and_then(|a| a.first()?.as_f64()));
    let max = input
        .max()
        .and_then(|v| v.as_array().and_then(|a| a.first()?.as_f64()));
    match (min, max, times.first(), times.last()) {
        (Some(a), Some(b), Some(&f), Some(&l)) if a == f && b == l => {}
        _ => problems.push(format!(
            "accessors[{}] (a sampler input) lacks exact min/max",
            input.index()
        )),
    }
    if input.view().and_then(|v| v.stride()).is_some() {
        problems.push(format!("accessors[{}] has a byteStride", input.index()));
    }
}

/// World transforms of every input node under the exact motions at time `t`.
fn expected_worlds(graph: &SceneGraph, targets: &[Target], spec: &SpecFile, t: f64) -> Vec<DMat4> {
    let mut locals: Vec<DMat4> = graph.nodes.iter().map(|n| n.local.matrix()).collect();
    let mut top = DMat4::IDENTITY;
    for tg in targets {
        let p = spec.motions[tg.motion].motion.pose(t);
        match tg.driven {
            Driven::NewRoot => top = p.matrix(),
            Driven::Node(n) => {
                locals[n] =
                    DMat4::from_scale_rotation_translation(tg.scale, p.rotation, p.translation)
            }
        }
    }
    worlds(graph, &locals, top)
}

fn worlds(graph: &SceneGraph, locals: &[DMat4], top: DMat4) -> Vec<DMat4> {
    (0..graph.nodes.len())
        .map(|i| {
            let mut m = locals[i];
            let mut p = graph.nodes[i].parent;
            while let Some(q) = p {
                m = locals[q] * m;
                p = graph.nodes[q].parent;
            }
            top * m
        })
        .collect()
}

/// The value of a channel at `t` by the glTF rules (clamped outside the keys).
fn sample_vec3(c: &Channel, v: &[DVec3], t: f64) -> DVec3 {
    let (k, u, td) = locate(&c.times, t);
    match c.interpolation {
        gltf::animation::Interpolation::Step => v[k],
        gltf::animation::Interpolation::Linear => {
            let next = (k + 1).min(c.times.len() - 1);
            v[k] * (1.0 - u) + v[next] * u
        }
        gltf::animation::Interpolation::CubicSpline => {
            let next = (k + 1).min(c.times.len() - 1);
            let p = bezier_from_hermite(
                v[3 * k + 1].extend(0.0),
                v[3 * k + 2].extend(0.0),
                v[3 * next].extend(0.0),
                v[3 * next + 1].extend(0.0),
                td,
            );
            de_casteljau(p, u).truncate()
        }
    }
}

fn sample_rotation(c: &Channel, v: &[DQuat], t: f64, player: Player) -> DQuat {
    let (k, u, td) = locate(&c.times, t);
    let next = (k + 1).min(c.times.len() - 1);
    match c.interpolation {
        gltf::animation::Interpolation::Step => v[k].normalize(),
        gltf::animation::Interpolation::Linear => {
            let (a, b) = (v[k].normalize(), v[next].normalize());
            match player {
                Player::Gltf => a.slerp(b, u),
                Player::Blender => {
                    let b = if a.dot(b) < 0.0 { -b } else { b };
                    DQuat::from_vec4(DVec4::from(a).lerp(DVec4::from(b), u)).normalize()
                }
            }
        }
        gltf::animation::Interpolation::CubicSpline => {
            let p = bezier_from_hermite(
                DVec4::from(v[3 * k + 1]),
                DVec4::from(v[3 * k + 2]),
                DVec4::from(v[3 * next]),
                DVec4::from(v[3 * next + 1]),
                td,
            );
            DQuat::from_vec4(de_casteljau(p, u)).normalize()
        }
    }
}

/// The Hermite segment (value, out-tangent; in-tangent, value) as cubic Bézier controls.
fn bezier_from_hermite(v0: DVec4, b0: DVec4, a1: DVec4, v1: DVec4, td: f64) -> [DVec4; 4] {
    [v0, v0 + b0 * (td / 3.0), v1 - a1 * (td / 3.0), v1]
}

fn de_casteljau(p: [DVec4; 4], u: f64) -> DVec4 {
    let l1 = [p[0].lerp(p[1], u), p[1].lerp(p[2], u), p[2].lerp(p[3], u)];
    let l2 = [l1[0].lerp(l1[1], u), l1[1].lerp(l1[2], u)];
    l2[0].lerp(l2[1], u)
}

/// The segment index, local parameter and segment duration at `t`.
fn locate(times: &[f64], t: f64) -> (usize, f64, f64) {
    let n = times.len();
    if t <= times[0] || n == 1 {
        return (0, 0.0, if n > 1 { times[1] - times[0] } else { 1.0 });
    }
    if t >= times[n - 1] {
        return (n - 1, 0.0, 1.0);
    }
    let k = times.partition_point(|&x| x <= t) - 1;
    let td = times[k + 1] - times[k];
    (k, (t - times[k]) / td, td)
}

/// World transforms of every output node with the channels played at `t`.
fn played_worlds(graph: &SceneGraph, channels: &[Channel], t: f64, player: Player) -> Vec<DMat4> {
    let mut trs: Vec<(DVec3, DQuat, DVec3, Option<DMat4>)> = graph
        .nodes
        .iter()
        .map(|n| match n.local {
            crate::scene::Local::Trs { t, r, s } => (t, r, s, None),
            crate::scene::Local::Matrix(m) => (DVec3::ZERO, DQuat::IDENTITY, DVec3::ONE, Some(m)),
        })
        .collect();
    for c in channels {
        let e = &mut trs[c.node];
        e.3 = None;
        match &c.values {
            Values::Translation(v) => e.0 = sample_vec3(c, v, t),
            Values::Scale(v) => e.2 = sample_vec3(c, v, t),
            Values::Rotation(v) => e.1 = sample_rotation(c, v, t, player),
        }
    }
    let locals: Vec<DMat4> = trs
        .iter()
        .map(|&(t, r, s, m)| m.unwrap_or_else(|| DMat4::from_scale_rotation_translation(s, r, t)))
        .collect();
    worlds(graph, &locals, DMat4::IDENTITY)
}
