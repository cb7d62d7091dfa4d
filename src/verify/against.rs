//! `verify OUTPUT --against INPUT`: two files of one scene, each animation played from both
//! and compared at the corners of every node's box, with the certified bound between their
//! channels ([`crate::measure::compare`]: the same code with which `reduce` certifies what it
//! writes), added up along chains of animated nodes.

use super::{check_same_nodes, Baked, Outcome, VerifyError, VerifyReport};
use crate::bake::Player;
use crate::io::GltfView;
use crate::measure::channels::{animation_name, read, Channel, Problem};
use crate::measure::playback::Worst;
use crate::measure::{certify_pair, sample_pair, scene_tolerance};
use crate::scene::SceneGraph;

/// The files' hierarchies, checked to be one node tree.
fn graphs(output: Baked, input: Baked) -> Result<(SceneGraph, SceneGraph), VerifyError> {
    let against = |e: VerifyError| VerifyError::Against(Box::new(e));
    let in_graph = input
        .view
        .scene_graph(input.bin)
        .map_err(|e| against(e.into()))?;
    if input.view.animations.is_empty() {
        return Err(against(VerifyError::AgainstNothing));
    }
    let out_graph = output.view.scene_graph(output.bin)?;
    check_same_nodes(&in_graph, &out_graph, false, &[]).map_err(|e| match e {
        VerifyError::OtherInput { what } => VerifyError::OtherTree { what },
        e => e,
    })?;
    Ok((in_graph, out_graph))
}

/// Every name asked for is an animation of the input.
fn check_names(input: &GltfView, animations: &[String]) -> Result<(), VerifyError> {
    let count = input.animations.len();
    for want in animations {
        if !(0..count).any(|i| &animation_name(input, i) == want) {
            return Err(VerifyError::Against(Box::new(
                VerifyError::AgainstNoAnimation {
                    name: want.clone(),
                    available: (0..count)
                        .map(|i| format!("`{}`", animation_name(input, i)))
                        .collect::<Vec<_>>()
                        .join(", "),
                },
            )));
        }
    }
    Ok(())
}

/// Animation `i` of the input (which must play) and the output's animation of that name, as
/// channels; the output's problems go into `problems`.
fn pair(
    (output, input): (Baked, Baked),
    i: usize,
    problems: &mut Vec<Problem>,
) -> Result<(Vec<Channel>, Vec<Channel>), VerifyError> {
    let against = |e: VerifyError| VerifyError::Against(Box::new(e));
    let name = animation_name(input.view, i);
    let j = (0..output.view.animations.len())
        .find(|&j| animation_name(output.view, j) == name)
        .ok_or_else(|| VerifyError::NoAnimation(name.clone()))?;
    // The reference must play: its inputs' bounds and strides are the validator's to report,
    // but keys that do not increase have no playback.
    let mut of_input = Vec::new();
    let a = read(input.view, input.bin, i, &mut of_input).map_err(|e| against(e.into()))?;
    if let Some(p) = of_input.into_iter().find(Problem::unplayable) {
        return Err(against(VerifyError::AgainstUnplayable {
            animation: name,
            problem: p.to_string(),
        }));
    }
    let b = read(output.view, output.bin, j, problems)?;
    Ok((a, b))
}

/// What the animations compared add up to.
#[derive(Default)]
struct Found {
    worst: Worst,
    certified: (f64, f64),
    samples: usize,
    channels: Vec<(String, String, String, usize)>,
}

/// Compares every animation of `output` (or those named) with the same animation of `input`.
///
/// Both files must hold the same node tree; `tolerance` `None` is 1e-4 of the diagonal of the
/// input's scene.
///
/// # Errors
///
/// [`VerifyError::Against`] wrapping the problem when it is `input`'s: nodes that do not
/// form a forest, no animations ([`VerifyError::AgainstNothing`]), a name in `animations`
/// it does not have ([`VerifyError::AgainstNoAnimation`]), or a channel that cannot be
/// played ([`VerifyError::AgainstUnplayable`]); for `output`: [`VerifyError::Scene`],
/// [`VerifyError::OtherTree`] when the node trees differ, [`VerifyError::NoAnimation`] for
/// an animation of `input` it lacks, [`VerifyError::Channel`] for a channel that cannot be
/// read.
///
/// # Examples
///
/// Two files of different scenes cannot be compared:
///
/// ```
/// use ratmotion::{load, verify_against, Baked, Player, VerifyError};
///
/// let dir = env!("CARGO_MANIFEST_DIR");
/// let rig = load(format!("{dir}/fixtures/animations/rig.glb").as_ref())?;
/// let arm = load(format!("{dir}/fixtures/hierarchy.glb").as_ref())?;
/// let rig = Baked { view: &rig.view, bin: &rig.document.bin };
/// let arm = Baked { view: &arm.view, bin: &arm.document.bin };
/// let e = verify_against(arm, rig, &[], None, Player::Gltf).unwrap_err();
/// assert!(matches!(e, VerifyError::OtherTree { .. }), "{e}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn verify_against(
    output: Baked,
    input: Baked,
    animations: &[String],
    tolerance: Option<f64>,
    player: Player,
) -> Result<VerifyReport, VerifyError> {
    let (in_graph, out_graph) = graphs(output, input)?;
    let tolerance = tolerance.unwrap_or_else(|| scene_tolerance(&in_graph).unwrap_or(1e-4));
    check_names(input.view, animations)?;
    let mut problems = Vec::new();
    let mut found = Found::default();
    for i in 0..input.view.animations.len() {
        let name = animation_name(input.view, i);
        if !animations.is_empty() && !animations.contains(&name) {
            continue;
        }
        let (a, b) = pair((output, input), i, &mut problems)?;
        for c in &b {
            found.channels.push((
                out_graph.nodes[c.node].name.clone().unwrap_or_default(),
                format!("{}:{}", name, c.values.path_name()),
                c.interpolation.name().to_string(),
                c.times.len(),
            ));
        }
        let (worst, samples) = sample_pair((&in_graph, &out_graph), (&a, &b), player);
        found.worst = found.worst.then(worst);
        found.samples += samples;
        let c = certify_pair(&in_graph, (&a, &b), player, tolerance);
        if c.total > found.certified.0 {
            found.certified = (c.total, c.time);
        }
    }
    let problems: Vec<String> = problems.iter().map(Problem::to_string).collect();
    let outcome = Outcome::of(&problems, found.worst.0, found.certified.0, tolerance);
    let bound = in_graph
        .nodes
        .iter()
        .fold(crate::scene::Bound::default(), |b, n| b.union(n.bound))
        .names();
    Ok(VerifyReport {
        animation: if animations.is_empty() {
            "(all)".to_string()
        } else {
            animations.join(", ")
        },
        tolerance,
        max_error: found.worst.0,
        max_error_node: found.worst.1.map(|n| in_graph.label(n)),
        max_error_time: found.worst.2,
        samples: found.samples,
        channels: found.channels,
        problems,
        bound,
        certified_error: found.certified.0,
        certified_error_time: found.certified.1,
        outcome,
    })
}
