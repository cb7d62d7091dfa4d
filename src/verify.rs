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

use glam::DMat4;
use serde::Serialize;

use crate::bake::placement::{
    default_tolerance, resolve, Driven, Place, Placement, Target, TargetError,
};
use crate::bake::{Player, Tolerance};
use crate::io::{ChannelError, GltfView};
use crate::measure::playback::{mesh_nodes, played_worlds, sample_times, Worst};
use crate::scene::{SceneError, SceneGraph};

/// Why a file cannot be verified (as opposed to a verification that fails).
///
/// # Examples
///
/// An animation the baked file does not have:
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// # let opts = BakeOptions::default();
/// # let (doc, _) = bake(teapot.document, &graph, &fig5, "fig5", &opts, &mut |_| {})?;
/// # let view = GltfView::new(&doc)?;
/// # let baked = Baked { view: &view, bin: &doc.bin };
/// let e = verify(baked, &graph, &fig5, "spin", None, Player::Gltf).unwrap_err();
/// assert_eq!(e, VerifyError::NoAnimation("spin".into()));
/// assert_eq!(e.to_string(), "the file has no animation named `spin`");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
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
    #[error(
        "the file it is compared with has no animation named `{name}`; its animations are: {available}"
    )]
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

/// What the verification found.
///
/// It serializes as the `--json` report of `ratmotion verify`.
///
/// # Examples
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// # let opts = BakeOptions::default();
/// # let (doc, _) = bake(teapot.document, &graph, &fig5, "fig5", &opts, &mut |_| {})?;
/// # let view = GltfView::new(&doc)?;
/// # let baked = Baked { view: &view, bin: &doc.bin };
/// let r = verify(baked, &graph, &fig5, "fig5", None, Player::Gltf)?;
/// assert!(r.max_error <= r.certified_error && r.certified_error <= r.tolerance);
/// assert!(r.samples > 100 && r.problems.is_empty());
/// let paths: Vec<&str> = r.channels.iter().map(|c| c.1.as_str()).collect();
/// assert_eq!(paths, ["translation", "rotation"]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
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
///
/// # Examples
///
/// The same keys are within the default tolerance and beyond a tolerance of 1e-9:
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// # let opts = BakeOptions::default();
/// # let (doc, _) = bake(teapot.document, &graph, &fig5, "fig5", &opts, &mut |_| {})?;
/// # let view = GltfView::new(&doc)?;
/// # let baked = Baked { view: &view, bin: &doc.bin };
/// let within = verify(baked, &graph, &fig5, "fig5", None, Player::Gltf)?;
/// assert_eq!(within.outcome, Outcome::Within);
/// let tiny = Some(Tolerance::new(1e-9)?);
/// let beyond = verify(baked, &graph, &fig5, "fig5", tiny, Player::Gltf)?;
/// assert_eq!(beyond.outcome, Outcome::Beyond);
/// assert!(!beyond.passed());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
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
///
/// # Examples
///
/// A file on disk, as loaded:
///
/// ```
/// use ratmotion::{load, verify_against, Baked, Player};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// let rig = load(path.as_ref())?;
/// let baked = Baked { view: &rig.view, bin: &rig.document.bin };
/// let same = verify_against(baked, baked, &[], None, Player::Gltf)?;
/// assert_eq!(same.certified_error, 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Baked<'a> {
    /// The view of the document.
    pub view: &'a GltfView,
    /// Its buffer.
    pub bin: &'a [u8],
}

/// Compares the baked file with the exact motions placed in the input (whose hierarchy at
/// rest is `input`).
///
/// `tolerance` `None` is the bake's default (1e-4 of the diagonal of what the motions move);
/// `player` is whose playback to check.
///
/// # Errors
///
/// [`VerifyError::Scene`] for a baked file whose nodes do not form a forest;
/// [`VerifyError::Target`] for placements that do not fit `input`;
/// [`VerifyError::OtherInput`] when the baked file does not hold the input's nodes;
/// [`VerifyError::NoAnimation`] when it has no animation `animation_name`;
/// [`VerifyError::NoChannels`] when that animation has no channels;
/// [`VerifyError::Channel`] for a channel whose data cannot be read. A file that is read but
/// is off the motion is not an error: its report's [`Outcome`] says so.
///
/// # Examples
///
/// A bake checked against the other input it could have been made from is refused:
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// # let opts = BakeOptions::default();
/// # let (doc, _) = bake(teapot.document, &graph, &fig5, "fig5", &opts, &mut |_| {})?;
/// # let view = GltfView::new(&doc)?;
/// # let baked = Baked { view: &view, bin: &doc.bin };
/// assert!(verify(baked, &graph, &fig5, "fig5", None, Player::Gltf)?.passed());
/// let other = load(format!("{dir}/fixtures/hierarchy.glb").as_ref())?;
/// let other = other.view.scene_graph(&other.document.bin)?;
/// let e = verify(baked, &other, &fig5, "fig5", None, Player::Gltf).unwrap_err();
/// assert!(matches!(e, VerifyError::OtherInput { .. }), "{e}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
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
    let (animation, _) = output
        .view
        .animations
        .iter()
        .enumerate()
        .rfind(|(_, a)| a.name.as_deref() == Some(animation_name))
        .ok_or_else(|| VerifyError::NoAnimation(animation_name.to_string()))?;
    let mut problems = Vec::new();
    let played = crate::measure::channels::read(output.view, output.bin, animation, &mut problems)?;
    let problems: Vec<String> = problems.iter().map(ToString::to_string).collect();
    let channels = played
        .iter()
        .map(|c| {
            (
                out_graph.nodes[c.node].name.clone().unwrap_or_default(),
                c.values.path_name().to_string(),
                c.interpolation.name().to_string(),
                c.times.len(),
            )
        })
        .collect();
    if played.is_empty() {
        return Err(VerifyError::NoChannels(animation_name.to_string()));
    }
    let times = sample_times(&played);
    let meshes = mesh_nodes(input);
    let mut worst = Worst::default();
    for &t in &times {
        let expected = expected_worlds(input, &targets, placements, t);
        let actual = played_worlds(&out_graph, &played, t, player);
        worst.compare((input, None), &meshes, (&expected, &actual), t, None);
    }
    let (certified_error, certified_error_time) = certified::certified_error(
        input,
        &out_graph,
        &targets,
        placements,
        &played,
        player,
        (1e-3 * tolerance, tolerance),
    );
    let outcome = Outcome::of(&problems, worst.0, certified_error, tolerance);
    Ok(VerifyReport {
        animation: animation_name.to_string(),
        tolerance,
        max_error: worst.0,
        max_error_node: worst.1.map(|n| input.label(n)),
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
