//! `fit`: an animated node's translation and rotation, as a glTF player plays them, as an
//! exact rational B-spline motion. The node's played poses, as unit dual quaternions with
//! continuous signs, are fitted in the least-squares sense by a B-spline of dual quaternions
//! (uniform clamped knots, the normal equations banded); each control dual quaternion is a
//! control pose with a dual weight (`w + eps w0`, MATH.md), so the fit is a motion spec. The
//! number of controls grows until the certified bound ([`crate::bound`]) between the fitted
//! motion and the animation, at the corners of what the node moves, is within the tolerance.

use glam::DVec3;
use serde::Serialize;
use serde_json::{json, Value};

use crate::bound::{certify, ExactPath, RigidPath};
use crate::io::GltfView;
use crate::math::banded::BandMatrix;
use crate::math::bspline::{basis_funs, find_span};
use crate::math::dual_quat::DualQuat;
use crate::measure::geometry;
use crate::motion::{BSplineMotion, Side};
use crate::scene::SceneGraph;

/// What to fit.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// The node, by name.
    pub node: String,
    /// The animation, by name; `None`: the first that animates the node.
    pub animation: Option<String>,
    /// Tolerance in scene units; `None`: as `bake`'s default for a motion on the node (1e-4
    /// of the diagonal of what the node moves, at the animation's first key).
    pub tolerance: Option<f64>,
    /// The B-spline degree (in dual-quaternion space).
    pub degree: usize,
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// No node of that name.
    #[error("no node is named `{name}`; the nodes are: {available}")]
    NoNode {
        /// The name.
        name: String,
        /// The names there are.
        available: String,
    },
    /// No animation of that name.
    #[error("no animation is named `{0}`")]
    NoAnimation(String),
    /// The node is not animated there.
    #[error("{0}")]
    NotAnimated(String),
    /// Scale is animated: a rigid motion cannot follow it.
    #[error(
        "animation `{animation}` animates the scale of node `{node}`: a rigid motion has no \
         scale, so it cannot be fitted (a scale held at the rest value can)"
    )]
    Scale {
        /// The animation.
        animation: String,
        /// The node.
        node: String,
    },
    /// STEP keys that jump: a motion is continuous.
    #[error(
        "animation `{animation}` moves node `{node}` by STEP keys, which jump from one value to \
         the next: a rational motion is continuous, so it cannot follow them (`ratmotion \
         reduce` re-keys the animation itself)"
    )]
    Step {
        /// The animation.
        animation: String,
        /// The node.
        node: String,
    },
    /// A degree out of range.
    #[error("the degree must be 1 to 7, found {0}")]
    Degree(usize),
    /// The animation cannot be read (its channels' data, key times).
    #[error(transparent)]
    Read(#[from] crate::reduce::ReduceError),
    /// No fit within the tolerance.
    #[error(
        "no B-spline of up to {controls} controls stays within the tolerance {tolerance:.3e} \
         (the best found is {best:.3e} off); a larger tolerance is needed"
    )]
    NoFit {
        /// Controls tried at most.
        controls: usize,
        /// The tolerance.
        tolerance: f64,
        /// The best certified bound found.
        best: f64,
    },
}

/// What a fit found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    /// The node.
    pub node: String,
    /// The animation.
    pub animation: String,
    /// The tolerance, in scene units.
    pub tolerance: f64,
    /// Where it comes from: `given`, `diagonal` (1e-4 of the diagonal of what the node moves,
    /// as `bake` takes it) or `absolute` (1e-4: the node moves nothing that draws).
    pub tolerance_basis: &'static str,
    /// Control poses of the spec.
    pub controls: usize,
    /// The node's key times in the animation (its translation's and rotation's, each once).
    pub keys: usize,
    /// Where the knots are: `"uniform"`, or `"keys"` (at every key time, `degree` times each).
    pub knots: &'static str,
    /// The degree.
    pub degree: usize,
    /// The certified bound between the fitted motion and the animation, in scene units.
    pub certified_error: f64,
    /// The largest deviation sampled.
    pub max_error: f64,
    /// The animation's first key time: the spec's `start`.
    pub start: f64,
    /// Its duration.
    pub duration: f64,
}

/// The most controls tried.
const MAX_CONTROLS: usize = 4096;

/// What a node's scale channel, if any, moves a point below it away from the rest scale, in
/// scene units: `None` when that is more than a hundredth of the tolerance (a motion whose
/// scale moves cannot be fitted as a rigid one). Exporters that sample every channel write
/// scales held at the rest value: those are fitted, their deviation counted in the bound.
fn held_scale(
    graph: &SceneGraph,
    node: usize,
    ch: Option<&crate::reduce::NodeChannels>,
    animated: &[geometry::Animated],
    tolerance: f64,
) -> Option<f64> {
    let Some((_, s, times, values)) = ch.and_then(|c| c.scale.as_ref()) else {
        return Some(0.0);
    };
    let rest = crate::measure::channels::rest_scale(graph, node);
    let (first, e) = crate::reduce::still::scale(*s, times, values, None);
    let reach = geometry::unscaled_reach(graph, node, animated);
    let e =
        (e + (first - rest).abs().max_element()) * reach * geometry::stretch(graph, node, animated);
    (e <= 0.01 * tolerance).then_some(e)
}

/// Fits the node's animation; returns the spec (JSON) and the report.
pub fn fit(
    view: &GltfView,
    bin: &[u8],
    graph: &SceneGraph,
    opts: &FitOptions,
) -> Result<(Value, FitReport), FitError> {
    if !(1..=7).contains(&opts.degree) {
        return Err(FitError::Degree(opts.degree));
    }
    let (node, a) = node_and_animation(view, graph, opts)?;
    let anim_name = view.animations[a]
        .name
        .clone()
        .unwrap_or_else(|| format!("animations[{a}]"));
    let (mut per, animated) = crate::reduce::node_channels(view, bin, a, &mut Vec::new(), graph)?;
    let stretch = geometry::stretch(graph, node, &animated);
    let Chosen {
        channels: ch,
        tolerance,
        tolerance_basis,
        scale_error,
    } = chosen(graph, node, per[node].take(), &animated, (opts, &anim_name))?;
    let times = ch.times();
    let (start, end) = ch.domain();
    let reference = ch.reference(graph, node);
    let corners = geometry::measured_corners(graph, node, &animated);
    let local_tol = (tolerance - scale_error) / stretch.max(1e-300);
    // The node's key times, sorted, each once.
    let mut keys: Vec<f64> = times.iter().flat_map(|t| t.iter().copied()).collect();
    keys.sort_by(f64::total_cmp);
    keys.dedup();
    let sampled_at = sample_times(start, end, &keys);
    let samples = samples_at(&reference, &sampled_at);
    let duration = end - start;
    let mut best = f64::INFINITY;
    // The fitted motion, certified against the animation: the spec and its report where it
    // is within the tolerance.
    let mut accept = |m: &BSplineMotion, knots: &'static str| {
        // The fitted motion runs from 0; the reference from `start`.
        let shifted = Shifted {
            path: &reference,
            start,
        };
        let exact = ExactPath::new(m);
        let c = certify(&exact, &shifted, 0.0, duration, &corners, 0.25 * local_tol);
        best = best.min(c.bound * stretch + scale_error);
        (c.bound <= local_tol).then(|| {
            (
                spec_json(&m.clone().delayed(start), &opts.node),
                FitReport {
                    node: opts.node.clone(),
                    animation: anim_name.clone(),
                    tolerance,
                    tolerance_basis,
                    controls: m.controls().len(),
                    keys: keys.len(),
                    knots,
                    degree: opts.degree,
                    certified_error: c.bound * stretch + scale_error,
                    max_error: c.sampled * stretch + scale_error,
                    start,
                    duration,
                },
            )
        })
    };
    // Knots at the key times (each `degree` times: a corner may stay), for when uniform knots
    // would need more control poses than that: keys played linearly are only C0 there.
    let key_controls = opts.degree * keys.len().saturating_sub(1) + 1;
    let mut tried_keys = keys.len() < 2 || duration <= 0.0;
    let mut controls = opts.degree + 1;
    loop {
        if !tried_keys && controls >= key_controls {
            tried_keys = true;
            if let Some(m) = fit_at_keys(&reference, &keys, opts.degree, &sampled_at)
                && let Some(ok) = accept(&m, "keys")
            {
                return Ok(ok);
            }
        }
        if let Some(m) = least_squares(&samples, start, duration, opts.degree, controls)
            && let Some(ok) = accept(&m, "uniform")
        {
            return Ok(ok);
        }
        if controls >= MAX_CONTROLS {
            return Err(FitError::NoFit {
                controls,
                tolerance,
                best,
            });
        }
        controls = (controls * 3 / 2 + 1).min(MAX_CONTROLS);
    }
}

/// The node's channels to fit, the tolerance and where it comes from, and what a scale held
/// at its rest value adds.
struct Chosen {
    channels: crate::reduce::NodeChannels,
    tolerance: f64,
    tolerance_basis: &'static str,
    scale_error: f64,
}

/// What [`fit`] fits: the node's translation and rotation channels (a scale that moves, STEP
/// keys that jump and a node that does not move are refused), with `bake`'s default tolerance
/// for a motion on the node unless one is given.
fn chosen(
    graph: &SceneGraph,
    node: usize,
    ch: Option<crate::reduce::NodeChannels>,
    animated: &[geometry::Animated],
    (opts, anim_name): (&FitOptions, &str),
) -> Result<Chosen, FitError> {
    let moves = |c: &&crate::reduce::NodeChannels| c.translation.is_some() || c.rotation.is_some();
    let (tolerance, tolerance_basis) = match (opts.tolerance, ch.as_ref().filter(moves)) {
        (Some(t), _) => (t, "given"),
        (None, Some(c)) => bake_tolerance(graph, node, &c.reference(graph, node), c.domain().0),
        (None, None) => (1e-4, "absolute"),
    };
    let Some(scale_error) = held_scale(graph, node, ch.as_ref(), animated, tolerance) else {
        return Err(FitError::Scale {
            animation: anim_name.to_string(),
            node: opts.node.clone(),
        });
    };
    let Some(channels) = ch.filter(|c| moves(&c)) else {
        return Err(FitError::NotAnimated(format!(
            "animation `{anim_name}` does not move node `{}`",
            opts.node
        )));
    };
    if jumps(&channels) {
        return Err(FitError::Step {
            animation: anim_name.to_string(),
            node: opts.node.clone(),
        });
    }
    Ok(Chosen {
        channels,
        tolerance,
        tolerance_basis,
        scale_error,
    })
}

/// Whether a STEP translation or rotation of the node changes its value at a key.
fn jumps(ch: &crate::reduce::NodeChannels) -> bool {
    use crate::bound::channels::Sampling;
    let t = ch
        .translation
        .as_ref()
        .is_some_and(|(_, s, _, v)| *s == Sampling::Step && v.windows(2).any(|w| w[0] != w[1]));
    let r = ch.rotation.as_ref().is_some_and(|(_, s, _, v)| {
        *s == Sampling::Step && v.windows(2).any(|w| w[0] != w[1] && w[0] != -w[1])
    });
    t || r
}

/// `bake`'s default tolerance for a motion on `node` that starts where the node's animation
/// does (`reference` at `start`): 1e-4 of the diagonal of what the node moves there, from the
/// same placement and rule the bake takes ([`crate::bake::placement`]); the scene's diagonal
/// where the node cannot be a bake's target.
fn bake_tolerance(
    graph: &SceneGraph,
    node: usize,
    reference: &dyn RigidPath,
    start: f64,
) -> (f64, &'static str) {
    use crate::bake::placement::{default_tolerance, resolve, Place, Placement, ToleranceBasis};
    let s = reference.state(start, Side::After);
    let pose = crate::math::pose::Pose::new(s.rotation, s.translation);
    let one = crate::math::dual::Dual::ONE;
    let Ok(held) = crate::motion::BezierMotion::try_new(vec![pose, pose], vec![one, one], 1.0)
    else {
        return (1e-4, "absolute");
    };
    let placements = [Placement {
        place: Place::Node(node),
        motion: &held,
        name: None,
    }];
    match resolve(graph, &placements) {
        Ok(targets) => match default_tolerance(&targets, &placements) {
            (t, ToleranceBasis::Absolute) => (t, "absolute"),
            (t, _) => (t, "diagonal"),
        },
        Err(_) => {
            crate::reduce::scene_tolerance(graph).map_or((1e-4, "absolute"), |t| (t, "diagonal"))
        }
    }
}

/// The least-squares B-spline with a knot of multiplicity `degree` at every key time (`keys`,
/// sorted, at least two): each piece between two keys its own polynomial, fitted to the
/// reference at `times` and at `degree + 1` more times inside each piece.
fn fit_at_keys(
    reference: &dyn RigidPath,
    keys: &[f64],
    degree: usize,
    times: &[f64],
) -> Option<BSplineMotion> {
    let (start, end) = (keys[0], keys[keys.len() - 1]);
    let mut knots = vec![0.0; degree + 1];
    for &k in &keys[1..keys.len() - 1] {
        knots.extend(std::iter::repeat_n(k - start, degree));
    }
    knots.extend(std::iter::repeat_n(end - start, degree + 1));
    let inside = keys.windows(2).flat_map(|w| {
        (1..=degree + 1).map(move |j| w[0] + (w[1] - w[0]) * j as f64 / (degree + 2) as f64)
    });
    let mut all: Vec<f64> = times.iter().copied().chain(inside).collect();
    all.sort_by(f64::total_cmp);
    least_squares_on(
        &samples_at(reference, &all),
        start,
        end - start,
        degree,
        knots,
    )
}

/// The node named by the options and the animation to fit: the one named, else the first
/// that moves the node.
fn node_and_animation(
    view: &GltfView,
    graph: &SceneGraph,
    opts: &FitOptions,
) -> Result<(usize, usize), FitError> {
    let node = graph
        .nodes
        .iter()
        .position(|n| n.name.as_deref() == Some(opts.node.as_str()))
        .ok_or_else(|| FitError::NoNode {
            name: opts.node.clone(),
            available: graph
                .nodes
                .iter()
                .filter_map(|n| n.name.as_deref().map(|s| format!("`{s}`")))
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    let name_of = |i: usize| {
        view.animations[i]
            .name
            .clone()
            .unwrap_or_else(|| format!("animations[{i}]"))
    };
    let animates = |i: usize| view.animations[i].channels.iter().any(|c| c.node == node);
    let a = match &opts.animation {
        Some(want) => (0..view.animations.len())
            .find(|&i| &name_of(i) == want)
            .ok_or_else(|| FitError::NoAnimation(want.clone()))?,
        None => (0..view.animations.len())
            .find(|&i| animates(i))
            .ok_or_else(|| {
                FitError::NotAnimated(format!("no animation moves node `{}`", opts.node))
            })?,
    };
    Ok((node, a))
}

/// A path delayed to start at 0.
struct Shifted<'a> {
    path: &'a dyn RigidPath,
    start: f64,
}

impl RigidPath for Shifted<'_> {
    fn state(&self, t: f64, side: Side) -> crate::bound::RigidState {
        self.path.state(t + self.start, side)
    }
    fn domain(&self) -> (f64, f64) {
        let (a, b) = self.path.domain();
        (a - self.start, b - self.start)
    }
    fn breaks(&self, a: f64, b: f64) -> Vec<f64> {
        self.path
            .breaks(a + self.start, b + self.start)
            .into_iter()
            .map(|t| t - self.start)
            .collect()
    }
    fn accel_bound(&self, a: f64, b: f64, y: DVec3) -> f64 {
        self.path.accel_bound(a + self.start, b + self.start, y)
    }
    // No `norm_excess`: what is fitted is the node's poses as unit rotations (the keys
    // normalized), not what a player that slerps off-unit keys as stored draws.
}

/// Dense times of `[start, end]` (2000 even steps) and the `keys` within it, sorted, each once.
fn sample_times(start: f64, end: f64, keys: &[f64]) -> Vec<f64> {
    let n = 2000;
    let mut times: Vec<f64> = (0..=n)
        .map(|i| start + (end - start) * i as f64 / n as f64)
        .chain(keys.iter().copied())
        .filter(|t| (start..=end).contains(t))
        .collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
}

/// The reference's unit dual quaternions at `times` (sorted), signs continuous.
fn samples_at(path: &dyn RigidPath, times: &[f64]) -> Vec<(f64, DualQuat)> {
    let mut out: Vec<(f64, DualQuat)> = Vec::with_capacity(times.len());
    for &t in times {
        let s = path.state(t, Side::After);
        let pose = crate::math::pose::Pose::new(s.rotation, s.translation);
        let mut q = DualQuat::from_pose(&pose);
        if let Some((_, p)) = out.last()
            && p.real.dot(q.real) < 0.0
        {
            q = q * -1.0;
        }
        out.push((t, q));
    }
    out
}

/// The least-squares B-spline of `controls` dual quaternions through the samples (times
/// shifted by `start`, knots uniform on `[0, duration]`); `None` when it is not a motion.
fn least_squares(
    samples: &[(f64, DualQuat)],
    start: f64,
    duration: f64,
    degree: usize,
    controls: usize,
) -> Option<BSplineMotion> {
    let knots: Vec<f64> = crate::math::bspline::uniform_knots(degree, controls)
        .into_iter()
        .map(|k| k * duration)
        .collect();
    least_squares_on(samples, start, duration, degree, knots)
}

/// The least-squares B-spline of dual quaternions on `knots` (clamped on `[0, duration]`)
/// through the samples (times shifted by `start`); `None` when it is not a motion.
fn least_squares_on(
    samples: &[(f64, DualQuat)],
    start: f64,
    duration: f64,
    degree: usize,
    knots: Vec<f64>,
) -> Option<BSplineMotion> {
    let controls = knots.len() - degree - 1;
    let w = 2 * degree + 1;
    let mut ata = vec![vec![0.0f64; w]; controls];
    let mut atb = vec![DualQuat::ZERO; controls];
    for &(t, q) in samples {
        let u = (t - start).clamp(0.0, duration);
        let span = find_span(&knots, degree, controls, u);
        let basis = basis_funs(&knots, degree, span, u);
        let first = span - degree;
        for (i, &bi) in basis.iter().enumerate() {
            let r = first + i;
            atb[r] += q * bi;
            for (j, &bj) in basis.iter().enumerate() {
                let c = first + j;
                ata[r][c + degree - r] += bi * bj;
            }
        }
    }
    let mut m = BandMatrix::new(controls, degree, degree);
    for (r, row) in ata.iter().enumerate() {
        for (k, &v) in row.iter().enumerate() {
            let Some(c) = (r + k).checked_sub(degree) else {
                continue;
            };
            if c < controls && v != 0.0 {
                m.set(r, c, v);
            }
        }
    }
    m.solve(&mut atb).ok()?;
    BSplineMotion::from_controls(degree, knots, atb).ok()
}

/// The fitted motion as a `bspline` spec driving `node`.
fn spec_json(m: &BSplineMotion, node: &str) -> Value {
    let mut obj = serde_json::Map::new();
    obj.insert("name".into(), json!(node));
    obj.insert("target".into(), json!(node));
    obj.extend(crate::spec::bspline_json(m));
    Value::Object(obj)
}
