//! Re-import a baked file and compare it against the exact motion.
//!
//! The file is read back through the gltf crate and every channel of the bake's animation is
//! played by the glTF rules with code of its own (glam's slerp for LINEAR rotations, Bézier
//! control points and de Casteljau for CUBICSPLINE, Blender's nlerp for `--player blender`),
//! sharing nothing with the baker's playback. The world transform of every mesh node is
//! compared with the analytic one at dense times, at every key and at every midpoint between
//! keys; the deviation is measured at the 8 corners of each mesh's box, in scene units.
//!
//! Beside that sampled maximum, the certified bound over every time ([`crate::bound`]) of the
//! file's keys against the exact motions; the file passes on the certified bound.

mod against;
mod certified;

pub use against::verify_against;
pub(crate) use certified::{rest as rest_of, rest_scale as rest_scale_of, sampling as sampling_of};

use std::collections::BTreeSet;

use glam::{DMat4, DQuat, DVec3, DVec4};
use serde::Serialize;

use crate::bake::placement::{
    default_tolerance, resolve, Driven, Place, Placement, Target, TargetError,
};
use crate::bake::{Player, Tolerance};
use crate::io::{
    AccessorInfo, ChannelError, ChannelInfo, ChannelValues, GltfView, SamplerInterpolation,
};
use crate::scene::{SceneError, SceneGraph};

/// Uniform sample times over the whole animation, besides keys and midpoints.
pub const DENSE_SAMPLES: usize = 2000;

/// The rounding of a position computed in f64 through a chain of transforms, as a fraction of
/// its distance from the origin: 8 units in the last place.
const ROUNDING: f64 = 8.0 * f64::EPSILON;

/// Why a file cannot be verified (as opposed to a verification that fails).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VerifyError {
    /// The baked file's hierarchy.
    #[error("{0}")]
    Scene(#[from] SceneError),
    /// The motions do not fit the input.
    #[error(transparent)]
    Target(#[from] TargetError),
    /// The baked file does not hold the input's nodes.
    #[error(
        "this is not a bake of that input: {what} (compare it with the file it was baked from)"
    )]
    OtherInput {
        /// What differs.
        what: String,
    },
    /// No animation of that name.
    #[error("the file has no animation named `{0}`")]
    NoAnimation(String),
    /// The file compared with has no animation of that name.
    #[error("the file it is compared with has no animation named `{name}`; its animations are: {available}")]
    AgainstNoAnimation {
        /// The name.
        name: String,
        /// The names there are.
        available: String,
    },
    /// The animation has no channels to compare.
    #[error("animation `{0}` has no channels")]
    NoChannels(String),
    /// A channel whose data cannot be read.
    #[error(transparent)]
    Channel(#[from] ChannelError),
    /// `--against`: the two files do not hold the same node tree.
    #[error(
        "the files hold other nodes: {what}; `verify --against` compares two files of one scene \
         node by node (re-keyed, resampled or otherwise changed in their keys only)"
    )]
    OtherTree {
        /// What differs.
        what: String,
    },
    /// `--against`: the file compared with has no animations.
    #[error("the file it is compared with has no animations: nothing to compare")]
    AgainstNothing,
    /// `--against`: a channel of the file compared with cannot be played as the reference.
    #[error("animation `{animation}`: {problem}: it cannot be played as the reference")]
    AgainstUnplayable {
        /// The animation's name.
        animation: String,
        /// Why.
        problem: String,
    },
    /// `--against`: an error in the file compared with, not in the one verified.
    #[error(transparent)]
    Against(Box<VerifyError>),
}

#[derive(Clone, Debug)]
struct Channel {
    node: usize,
    interpolation: SamplerInterpolation,
    times: Vec<f64>,
    values: ChannelValues,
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
    /// Keys per channel: (node name, path, interpolation as glTF writes it, keys).
    pub channels: Vec<(String, String, String, usize)>,
    /// Structural problems found (validator rules on animation data).
    pub problems: Vec<String>,
    /// What the comparison covers, as in the bake's report: `mesh`, `skinned`, `instanced`,
    /// `morph`, ...
    pub bound: Vec<&'static str>,
    /// The certified bound on the deviation over every time, in scene units (docs/bound.md).
    pub certified_error: f64,
    /// Near where the bound is largest.
    pub certified_error_time: f64,
    /// `within` (certified within the tolerance), `beyond` (sampled beyond it, or a
    /// problem) or `unproven` (sampled within, certified bound beyond: the bound may be loose
    /// on keys that other tools wrote).
    pub outcome: Outcome,
}

/// What a verification concluded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// The certified bound is within the tolerance and there is no problem.
    Within,
    /// The sampled deviation exceeds the tolerance, or there is a problem.
    Beyond,
    /// The sampled deviation is within the tolerance but the certified bound is not.
    Unproven,
}

impl Outcome {
    /// Beyond with a problem or a sampled deviation over the tolerance; else within when the
    /// certified bound is, else unproven.
    fn of(problems: &[String], sampled: f64, certified: f64, tolerance: f64) -> Outcome {
        if !problems.is_empty() || sampled.is_nan() || sampled > tolerance {
            Outcome::Beyond
        } else if certified <= tolerance {
            Outcome::Within
        } else {
            Outcome::Unproven
        }
    }
}

impl VerifyReport {
    /// Certified within the tolerance and without problems.
    pub fn passed(&self) -> bool {
        self.outcome == Outcome::Within
    }
}

/// A baked file as `verify` reads it: its typed view and its buffer.
#[derive(Clone, Copy, Debug)]
pub struct Baked<'a> {
    /// The view of the document.
    pub view: &'a GltfView,
    /// Its buffer.
    pub bin: &'a [u8],
}

/// Compares the baked file with the exact motions placed in the input (whose hierarchy at
/// rest is `input`).
pub fn verify(
    output: Baked,
    input: &SceneGraph,
    placements: &[Placement],
    animation_name: &str,
    tolerance: Option<Tolerance>,
    player: Player,
) -> Result<VerifyReport, VerifyError> {
    let out_graph = output.view.scene_graph(output.bin)?;
    let targets = resolve(input, placements)?;
    let new_root = targets.iter().any(|t| t.driven == Driven::NewRoot);
    // A node placed by index (an OBJ's root, named after the file) may bear another name.
    let by_index: Vec<usize> = placements
        .iter()
        .filter_map(|p| match p.place {
            Place::Node(n) => Some(n),
            _ => None,
        })
        .collect();
    check_same_nodes(input, &out_graph, new_root, &by_index)?;
    let tolerance =
        tolerance.map_or_else(|| default_tolerance(&targets, placements).0, Tolerance::get);
    let bound = targets
        .iter()
        .fold(crate::scene::Bound::default(), |b, t| b.union(t.bound))
        .names();
    let (animation, anim) = output
        .view
        .animations
        .iter()
        .enumerate()
        .rfind(|(_, a)| a.name.as_deref() == Some(animation_name))
        .ok_or_else(|| VerifyError::NoAnimation(animation_name.to_string()))?;
    let mut problems = Vec::new();
    let mut channels = Vec::new();
    let mut played = Vec::new();
    for (index, info) in anim.channels.iter().enumerate() {
        let data = output.view.channel_data(output.bin, animation, index)?;
        check_input(
            &output.view.accessors[info.input],
            &data.times,
            &mut problems,
        );
        if let Some(ch) = checked_channel(info, data, &mut problems) {
            channels.push((
                out_graph.nodes[info.node].name.clone().unwrap_or_default(),
                info.path.name().to_string(),
                info.interpolation.name().to_string(),
                ch.times.len(),
            ));
            played.push(ch);
        }
    }
    if played.is_empty() {
        return Err(VerifyError::NoChannels(animation_name.to_string()));
    }
    let times = sample_times(&played);
    let meshes = mesh_nodes(input);
    let mut worst = Worst::default();
    for &t in &times {
        let expected = expected_worlds(input, &targets, placements, t);
        let actual = played_worlds(&out_graph, &played, t, player);
        worst.compare((input, None), &meshes, &expected, &actual, t);
    }
    let (certified_error, certified_error_time) = certified::certified_error(
        input,
        &out_graph,
        &targets,
        placements,
        &played,
        player,
        1e-3 * tolerance,
    );
    let outcome = Outcome::of(&problems, worst.0, certified_error, tolerance);
    Ok(VerifyReport {
        animation: animation_name.to_string(),
        tolerance,
        max_error: worst.0,
        max_error_node: worst.1.map(|n| {
            input.nodes[n]
                .name
                .clone()
                .unwrap_or_else(|| format!("nodes[{n}]"))
        }),
        max_error_time: worst.2,
        samples: times.len(),
        channels,
        problems,
        bound,
        certified_error,
        certified_error_time,
        outcome,
    })
}

/// The nodes of a graph's scenes that draw.
fn mesh_nodes(graph: &SceneGraph) -> Vec<usize> {
    graph
        .scene_nodes()
        .into_iter()
        .filter(|&n| graph.nodes[n].mesh_box.is_some())
        .collect()
}

/// The largest deviation found so far: its size, the node and the time, and whether it is a
/// NaN (counted as infinite; a later NaN takes its place).
#[derive(Clone, Copy, Debug, Default)]
struct Worst(f64, Option<usize>, f64, bool);

impl Worst {
    /// The worst of `self` and of a later run of times, as one pass over both would find it.
    fn then(self, later: Worst) -> Worst {
        if later.3 || later.0 > self.0 {
            later
        } else {
            self
        }
    }
}

impl Worst {
    /// Compares two sets of world transforms at the corners of each mesh box.
    /// Compares the corners of each mesh node's box under the expected and the actual world
    /// transforms; with `other`, the actual side uses that graph's own box of the node, corner
    /// for corner (a tool that quantized the mesh into a new node transform draws the same
    /// vertices from other numbers).
    fn compare(
        &mut self,
        (graph, other): (&SceneGraph, Option<&SceneGraph>),
        meshes: &[usize],
        expected: &[DMat4],
        actual: &[DMat4],
        t: f64,
    ) {
        for &n in meshes {
            let Some(bx) = graph.nodes[n].mesh_box else {
                continue;
            };
            let ox = other
                .and_then(|o| o.nodes.get(n))
                .and_then(|x| x.mesh_box)
                .unwrap_or(bx);
            for (c, d) in bx.corners().into_iter().zip(ox.corners()) {
                let (x, y) = (
                    expected[n].transform_point3(c),
                    actual[n].transform_point3(d),
                );
                // What f64 rounding cannot tell apart at positions this far from the origin
                // (a few units in the last place of each) counts as no deviation.
                let far = ROUNDING * (x.length() + y.length());
                let e = x.distance(y);
                let e = if e.is_finite() && far.is_finite() {
                    (e - far).max(0.0)
                } else {
                    e
                };
                if e > self.0 || e.is_nan() {
                    *self = if e.is_nan() {
                        Worst(f64::INFINITY, Some(n), t, true)
                    } else {
                        Worst(e, Some(n), t, false)
                    };
                }
            }
        }
    }
}

/// The output holds the input's nodes, in order, with their names and children (and the new
/// root after them when a motion moves the whole model).
fn check_same_nodes(
    input: &SceneGraph,
    output: &SceneGraph,
    new_root: bool,
    by_index: &[usize],
) -> Result<(), VerifyError> {
    let (n_in, n_out) = (input.nodes.len(), output.nodes.len());
    let expected = n_in + usize::from(new_root);
    if n_out != expected {
        return Err(VerifyError::OtherInput {
            what: if new_root {
                format!(
                    "the input has {n_in} nodes, so its bake has {expected}, but the file has \
                     {n_out}"
                )
            } else {
                format!("the input has {n_in} nodes, the file {n_out}")
            },
        });
    }
    for (i, (a, b)) in input.nodes.iter().zip(&output.nodes).enumerate() {
        let label = |n: &Option<String>| {
            n.as_deref()
                .map_or("(unnamed)".to_string(), |s| format!("`{s}`"))
        };
        if a.name != b.name && !by_index.contains(&i) {
            return Err(VerifyError::OtherInput {
                what: format!(
                    "nodes[{i}] is {} in the input and {} in the file",
                    label(&a.name),
                    label(&b.name)
                ),
            });
        }
        if a.children != b.children || a.mesh_box.is_some() != b.mesh_box.is_some() {
            return Err(VerifyError::OtherInput {
                what: format!(
                    "nodes[{i}] {} has other children or another mesh in the file",
                    label(&a.name)
                ),
            });
        }
    }
    Ok(())
}

/// The channel to play, after the validator's rules on its outputs; `None` for a channel
/// that cannot be played (morph weights, a wrong count).
fn checked_channel(
    info: &ChannelInfo,
    data: crate::io::ChannelData,
    problems: &mut Vec<String>,
) -> Option<Channel> {
    if matches!(data.values, ChannelValues::Weights(_)) {
        return None;
    }
    let per_key = if info.interpolation == SamplerInterpolation::CubicSpline {
        3
    } else {
        1
    };
    let count = data.values.len();
    if count != data.times.len() * per_key || data.times.is_empty() {
        problems.push(format!(
            "a sampler has {count} outputs for {} keys",
            data.times.len()
        ));
        return None;
    }
    if let ChannelValues::Rotation(v) = &data.values {
        let offset = usize::from(per_key == 3);
        for (k, q) in v.iter().skip(offset).step_by(per_key).enumerate() {
            if (q.length() - 1.0).abs() > 0.00769 {
                problems.push(format!(
                    "rotation key {k} is not unit length ({})",
                    q.length()
                ));
                break;
            }
        }
    }
    Some(Channel {
        node: info.node,
        interpolation: info.interpolation,
        times: data.times,
        values: data.values,
    })
}

/// Sample times: dense, every key, every midpoint.
fn sample_times(played: &[Channel]) -> Vec<f64> {
    let mut times: BTreeSet<u64> = BTreeSet::new();
    let end = played
        .iter()
        .filter_map(|c| c.times.last().copied())
        .fold(0.0f64, f64::max);
    for j in 0..=DENSE_SAMPLES {
        times.insert((end * j as f64 / DENSE_SAMPLES as f64).to_bits());
    }
    for c in played {
        for w in c.times.windows(2) {
            times.insert(w[0].to_bits());
            times.insert((0.5 * (w[0] + w[1])).to_bits());
        }
        if let Some(&last) = c.times.last() {
            times.insert(last.to_bits());
        }
    }
    times.into_iter().map(f64::from_bits).collect()
}

/// [`check_input`]'s problems that leave a channel without playback.
const NO_KEYS: &str = "a sampler has no keys";
const NOT_INCREASING: &str = "a sampler input does not increase strictly";

/// Whether a problem of [`check_input`] leaves its channel without playback.
fn unplayable(problem: &str) -> bool {
    problem == NO_KEYS || problem == NOT_INCREASING
}

/// Validator rules on a sampler's input: strictly increasing, `>= 0`, exact f32 `min`/`max`.
fn check_input(input: &AccessorInfo, times: &[f64], problems: &mut Vec<String>) {
    if times.is_empty() {
        problems.push(NO_KEYS.into());
    }
    if times.first().is_some_and(|&t| t < 0.0) {
        problems.push("a sampler input is negative".into());
    }
    if times
        .windows(2)
        .any(|w| w[1] <= w[0] || w[1].is_nan() || w[0].is_nan())
    {
        problems.push(NOT_INCREASING.into());
    }
    let min = input.min.as_ref().and_then(|v| v.first().copied());
    let max = input.max.as_ref().and_then(|v| v.first().copied());
    match (min, max, times.first(), times.last()) {
        // The declared bounds are the f32 values, whatever digits wrote them.
        #[allow(clippy::cast_possible_truncation)]
        (Some(a), Some(b), Some(&f), Some(&l)) if a as f32 == f as f32 && b as f32 == l as f32 => {}
        _ => problems.push(format!(
            "accessors[{}] (a sampler input) lacks exact min/max",
            input.index
        )),
    }
    if input.byte_stride.is_some() {
        problems.push(format!("accessors[{}] has a byteStride", input.index));
    }
}

/// World transforms of every input node under the exact motions at time `t`.
fn expected_worlds(
    graph: &SceneGraph,
    targets: &[Target],
    placements: &[Placement],
    t: f64,
) -> Vec<DMat4> {
    let mut locals: Vec<DMat4> = graph.nodes.iter().map(|n| n.local.matrix()).collect();
    let mut top = DMat4::IDENTITY;
    for tg in targets {
        let p = placements[tg.motion].motion.pose(t);
        match tg.driven {
            Driven::NewRoot => top = p.matrix(),
            Driven::Node(n) => {
                locals[n] =
                    DMat4::from_scale_rotation_translation(tg.scale, p.rotation, p.translation)
            }
        }
    }
    graph.worlds(&locals, top)
}

/// The value of a channel at `t` by the glTF rules (clamped outside the keys).
fn sample_vec3(c: &Channel, v: &[DVec3], t: f64) -> DVec3 {
    let (k, u, td) = locate(&c.times, t);
    match c.interpolation {
        SamplerInterpolation::Step => v[k],
        SamplerInterpolation::Linear => {
            let next = (k + 1).min(c.times.len() - 1);
            v[k] * (1.0 - u) + v[next] * u
        }
        SamplerInterpolation::CubicSpline => {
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
        SamplerInterpolation::Step => v[k].normalize(),
        SamplerInterpolation::Linear => {
            let (a, b) = (v[k].normalize(), v[next].normalize());
            match player {
                Player::Gltf => a.slerp(b, u),
                Player::Blender => {
                    let b = if a.dot(b) < 0.0 { -b } else { b };
                    DQuat::from_vec4(DVec4::from(a).lerp(DVec4::from(b), u)).normalize()
                }
            }
        }
        SamplerInterpolation::CubicSpline => {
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
    // Times that do not increase (a problem said) play from a segment all the same.
    let k = times
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(n - 2);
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
            ChannelValues::Translation(v) => e.0 = sample_vec3(c, v, t),
            ChannelValues::Scale(v) => e.2 = sample_vec3(c, v, t),
            ChannelValues::Rotation(v) => e.1 = sample_rotation(c, v, t, player),
            ChannelValues::Weights(_) => {}
        }
    }
    let locals: Vec<DMat4> = trs
        .iter()
        .map(|&(t, r, s, m)| m.unwrap_or_else(|| DMat4::from_scale_rotation_translation(s, r, t)))
        .collect();
    graph.worlds(&locals, DMat4::IDENTITY)
}
