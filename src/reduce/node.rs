//! Re-keying one node: each of its channels is kept (STEP, or a CUBICSPLINE scale), held
//! still (every value it plays within a hundredth of the node's tolerance of its first one:
//! two keys), thinned (a moving LINEAR scale: a subset of its own keys, with its exact error),
//! or placed anew (a moving translation and rotation, together on one set of key times, by
//! the key placement of `bake` with the certified bound). A point below the node moves by the
//! sum of what each channel's change moves it, so the node's tolerance is shared: the still
//! channels' errors first, a quarter of the rest at most for a thinned scale, the remainder
//! for the placed keys. Each group of channels is re-keyed only for a real gain.

use glam::{DQuat, DVec3};
use serde_json::{json, Value};

use super::geometry::{self, Animated};
use super::{bytes_of, label, scale, still, NodeChannels, NodeReport, ReduceOptions};
use crate::bake::keys::{
    keys_at_closer, place_keys, short_rounding, KeyError, KeyJob, Reference, Tangents, MAX_KEYS,
};
use crate::bake::{
    write_rotations, write_times, write_translations, Interpolation, Rotations, StoredKey,
};
use crate::bound::channels::{channel_path, LinearRotation, Sampling, Track};
use crate::bound::PlayedPath;
use crate::io::{Document, GltfView};
use crate::scene::SceneGraph;

/// A channel held still within this fraction of the node's tolerance goes, or becomes two keys.
const STILL: f64 = 0.01;
/// A thinned scale takes at most this fraction of what the still channels leave.
const SCALE_SHARE: f64 = 0.25;
/// Where one of a moving translation and rotation is placed alone, the other is placed alone
/// too only where more than this fraction of the budget is left for it.
const ALONE_REST: f64 = 0.25;

/// New keys offered for a node's moving translation and rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Offer {
    /// Both on one set of key times.
    Joint,
    /// The rotation's own keys rounded to 16-bit.
    Rounded,
    /// One of them placed alone, the other's keys kept.
    Alone(Path),
}

impl Offer {
    /// Which is taken first where they save as much.
    fn rank(self) -> u8 {
        match self {
            Offer::Rounded => 2,
            Offer::Joint => 1,
            Offer::Alone(_) => 0,
        }
    }
}

/// What re-keying one node needs to know of its animation.
pub(super) struct NodeJob<'a> {
    pub(super) view: &'a GltfView,
    pub(super) graph: &'a SceneGraph,
    pub(super) animated: &'a [Animated],
    pub(super) tolerance: f64,
    pub(super) depth: usize,
    pub(super) opts: &'a ReduceOptions,
    pub(super) animation: usize,
    /// The node's name, for messages.
    pub(super) label: String,
    /// Each node's rest values, where its channels may go.
    pub(super) rests: &'a [Option<Rest>],
}

impl NodeJob<'_> {
    fn rest(&self, node: usize) -> Option<&Rest> {
        self.rests.get(node).and_then(Option::as_ref)
    }
}

/// One of a node's channels, by path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    Translation,
    Rotation,
    Scale,
}

impl Path {
    fn name(self) -> &'static str {
        match self {
            Path::Translation => "translation",
            Path::Rotation => "rotation",
            Path::Scale => "scale",
        }
    }
}

/// New keys to write.
#[derive(Clone)]
pub(super) enum Data {
    /// A LINEAR sampler for channel `channel`: `values` (`kind` wide) at `times`.
    Linear {
        channel: usize,
        times: Vec<f64>,
        values: Vec<f64>,
        kind: &'static str,
    },
    /// No channel: channel `channel` goes, the node resting at its own value; `rest` is two
    /// keys of that value at the channel's ends (`times`, `values`, `kind`, as for
    /// [`Data::Linear`]), written in its place where the animation needs it (its first or last
    /// time, or a channel at all).
    Dropped {
        channel: usize,
        rest: (Vec<f64>, Vec<f64>, &'static str),
    },
    /// Placed keys for the translation and rotation channels given, on one times accessor
    /// (`times`, an accessor of the input that holds the keys' times, or a new one), the
    /// rotations stored as `rotations`.
    Placed {
        keys: Vec<StoredKey>,
        times: Option<usize>,
        translation: Option<usize>,
        rotation: Option<usize>,
        rotations: Rotations,
    },
}

impl Data {
    /// Writes the accessors; returns each channel's new sampler (channel index, sampler).
    pub(super) fn write(
        self,
        doc: &mut Document,
        interpolation: Interpolation,
    ) -> Vec<(usize, Sampler)> {
        match self {
            Data::Dropped {
                channel,
                rest: (times, values, kind),
            } => vec![(channel, Sampler::Goes(linear(doc, &times, &values, kind)))],
            Data::Linear {
                channel,
                times,
                values,
                kind,
            } => vec![(channel, Sampler::To(linear(doc, &times, &values, kind)))],
            Data::Placed {
                keys,
                times,
                translation,
                rotation,
                rotations,
            } => {
                let interp = match interpolation {
                    Interpolation::Linear => "LINEAR",
                    Interpolation::Cubic => "CUBICSPLINE",
                };
                let input = times.unwrap_or_else(|| write_times(doc, &keys));
                let mut out = Vec::new();
                if let Some(c) = translation {
                    let o = write_translations(doc, &keys, interpolation);
                    out.push((
                        c,
                        Sampler::To(json!({"input": input, "output": o, "interpolation": interp})),
                    ));
                }
                if let Some(c) = rotation {
                    let o = write_rotations(doc, &keys, interpolation, rotations);
                    out.push((
                        c,
                        Sampler::To(json!({"input": input, "output": o, "interpolation": interp})),
                    ));
                }
                out
            }
        }
    }
}

/// A LINEAR sampler of `values` (`kind` wide) at `times`, its accessors written.
fn linear(doc: &mut Document, times: &[f64], values: &[f64], kind: &str) -> Value {
    let t = f32s(times);
    let range = (vec![t[0]], vec![t[t.len() - 1]]);
    let input = doc.push_f32_accessor(&t, "SCALAR", Some(range), None);
    let output = doc.push_f32_accessor(&f32s(values), kind, None, None);
    json!({"input": input, "output": output, "interpolation": "LINEAR"})
}

/// What becomes of a channel.
pub(super) enum Sampler {
    /// It plays this sampler.
    To(Value),
    /// It goes; where it cannot, it plays this one (two keys of the node's own value).
    Goes(Value),
}

/// Channels re-keyed together: their new keys, their number and bytes, and the error they
/// add (in the frame the node's transform maps into).
struct Group {
    paths: Vec<Path>,
    /// An accessor of the input that the new keys read (it stays).
    reuses: Option<usize>,
    samplers: Vec<Data>,
    keys_after: usize,
    bytes_after: usize,
    sampled: f64,
    certified: f64,
}

impl NodeChannels {
    fn channel(&self, p: Path) -> Option<(usize, Sampling, &[f64])> {
        match p {
            Path::Translation => self.translation.as_ref().map(|x| (x.0, x.1, &x.2[..])),
            Path::Rotation => self.rotation.as_ref().map(|x| (x.0, x.1, &x.2[..])),
            Path::Scale => self.scale.as_ref().map(|x| (x.0, x.1, &x.2[..])),
        }
    }
}

/// The farthest of `points` from the origin.
fn reach(points: &[DVec3]) -> f64 {
    points.iter().map(|c| c.length()).fold(0.0, f64::max)
}

fn f32s(v: &[f64]) -> Vec<f32> {
    #[allow(clippy::cast_possible_truncation)]
    v.iter().map(|&x| x as f32).collect()
}

/// What a node rests at where none of its animations moves it: its own translation, rotation
/// and scale, and whether each path (translation, rotation, scale) is moved by this animation
/// alone (a channel of it can then go, the node resting at its own value).
#[derive(Clone, Debug)]
pub(super) struct Rest {
    pub(super) translation: DVec3,
    pub(super) rotation: DQuat,
    /// `|n^2 - 1|` of the rotation as the file writes it (a player draws that: twice it at
    /// most, times the distance, [`crate::bound::slerp_excess`]).
    pub(super) rotation_norm: f64,
    pub(super) scale: DVec3,
    pub(super) sole: [bool; 3],
}

/// A player reads the node's own values as f32 or f64: their relative difference.
const REST_ROUNDING: f64 = f32::EPSILON as f64;

/// The channels held still: each its error, and as no channel at all where it holds the
/// node's own value (`rest`) within `limit`, else as two keys of its first value at its own
/// first and last time.
fn still_groups(
    ch: &NodeChannels,
    limit: f64,
    (reach_moved, reach_unscaled): (f64, f64),
    rest: Option<&Rest>,
) -> Vec<Group> {
    let mut out = Vec::new();
    let sole = |k: usize| rest.filter(|r| r.sole[k]);
    if let Some((c, s, times, v)) = ch.translation.as_ref().filter(|x| x.1 != Sampling::Step) {
        let at_rest = sole(0).map(|r| {
            let (_, e) = still::translation(*s, times, v, Some(r.translation));
            let e = e + REST_ROUNDING * r.translation.length();
            (e, r.translation.to_array().to_vec())
        });
        let (value, e) = still::translation(*s, times, v, None);
        let first = (e, value.to_array().to_vec());
        out.extend(held((Path::Translation, *c), times, limit, at_rest, first));
    }
    if let Some((c, s, times, v)) = ch.rotation.as_ref().filter(|x| x.1 != Sampling::Step) {
        let at_rest = sole(1).and_then(|r| {
            still::rotation(*s, v, Some(r.rotation)).map(|(_, a)| {
                let e = still::turn_distance(a + 2.0 * REST_ROUNDING, reach_moved)
                    + 2.0 * r.rotation_norm * reach_moved;
                (e, r.rotation.to_array().to_vec())
            })
        });
        if let Some((value, angle)) = still::rotation(*s, v, None) {
            let first = (
                still::turn_distance(angle, reach_moved),
                value.to_array().to_vec(),
            );
            out.extend(held((Path::Rotation, *c), times, limit, at_rest, first));
        }
    }
    if let Some((c, s, times, v)) = ch.scale.as_ref().filter(|x| x.1 != Sampling::Step) {
        let at_rest = sole(2).map(|r| {
            let (_, e) = still::scale(*s, times, v, Some(r.scale));
            let e = (e + REST_ROUNDING * r.scale.abs().max_element()) * reach_unscaled;
            (e, r.scale.to_array().to_vec())
        });
        let (value, e) = still::scale(*s, times, v, None);
        let first = (e * reach_unscaled, value.to_array().to_vec());
        out.extend(held((Path::Scale, *c), times, limit, at_rest, first));
    }
    out
}

/// A channel held still over `times`: dropped where it holds the node's own value within
/// `limit` (`at_rest`: its error and that value), else two keys of its first value at its
/// first and last time where that is within `limit` (`first`: its error and that value).
fn held(
    (path, channel): (Path, usize),
    times: &[f64],
    limit: f64,
    at_rest: Option<(f64, Vec<f64>)>,
    first: (f64, Vec<f64>),
) -> Option<Group> {
    let group = |samplers, keys_after, bytes_after, e| Group {
        reuses: None,
        paths: vec![path],
        samplers,
        keys_after,
        bytes_after,
        sampled: e,
        certified: e,
    };
    let ends = vec![times[0], times[times.len() - 1]];
    let kind = if path == Path::Rotation {
        "VEC4"
    } else {
        "VEC3"
    };
    if let Some((e, value)) = at_rest.filter(|x| x.0 <= limit) {
        let rest = (ends, [value.clone(), value].concat(), kind);
        return Some(group(vec![Data::Dropped { channel, rest }], 0, 0, e));
    }
    let (e, value) = first;
    if e > limit {
        return None;
    }
    let bytes = 8 + 2 * if path == Path::Rotation { 16 } else { 12 };
    let data = Data::Linear {
        channel,
        times: ends,
        values: [value.clone(), value].concat(),
        kind,
    };
    Some(group(vec![data], 2, bytes, e))
}

/// A moving LINEAR scale as a subset of its keys within `limit` (in the parent's frame).
fn thinned_scale(ch: &NodeChannels, limit: f64, reach_unscaled: f64) -> Option<Group> {
    let (c, s, times, v) = ch.scale.as_ref()?;
    if *s != Sampling::Linear {
        return None;
    }
    let (kept, err) = scale::simplify_linear(times, v, limit / reach_unscaled.max(1e-300));
    let t: Vec<f64> = kept.iter().map(|&k| times[k]).collect();
    let vals: Vec<f64> = kept.iter().flat_map(|&k| v[k].to_array()).collect();
    let e = err * reach_unscaled;
    Some(Group {
        paths: vec![Path::Scale],
        reuses: None,
        samplers: vec![Data::Linear {
            channel: *c,
            times: t,
            values: vals,
            kind: "VEC3",
        }],
        keys_after: kept.len(),
        bytes_after: 16 * kept.len(),
        sampled: e,
        certified: e,
    })
}

/// The reference of the moving channels `paths`: their playback by the glTF rules over their
/// domain, the candidates for LINEAR keys (the input's own key times, where LINEAR keys meet
/// LINEAR input exactly) and how cubic tangents are taken. LINEAR input is only C0 at its keys:
/// cubic tangents are fitted to it (secants over half the input's typical key spacing), not
/// taken as derivatives.
struct Moving {
    path: PlayedPath,
    domain: (f64, f64),
    candidates: Vec<f64>,
    tangents: Tangents,
}

fn moving(job: &NodeJob, node: usize, ch: &NodeChannels, paths: &[Path]) -> Moving {
    let (tr, rot) = ch.tracks();
    let tr = tr.filter(|_| paths.contains(&Path::Translation));
    let rot = rot.filter(|_| paths.contains(&Path::Rotation));
    let times: Vec<&[f64]> = [tr.map(|x| x.times), rot.map(|x| x.times)]
        .into_iter()
        .flatten()
        .collect();
    let start = times.iter().map(|t| t[0]).fold(f64::INFINITY, f64::min);
    let end = times
        .iter()
        .map(|t| t[t.len() - 1])
        .fold(f64::NEG_INFINITY, f64::max);
    let path = channel_path(
        tr.as_ref(),
        rot.as_ref(),
        crate::verify::rest_of(job.graph, node),
        LinearRotation::Slerp,
        (start, end),
    );
    let samplings: Vec<Sampling> = [tr.map(|x| x.sampling), rot.map(|x: Track<_>| x.sampling)]
        .into_iter()
        .flatten()
        .collect();
    let spacing = times
        .iter()
        .map(|t| (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64)
        .fold(f64::INFINITY, f64::min);
    let mut candidates = Vec::new();
    if job.opts.interpolation == Interpolation::Linear
        && samplings.iter().all(|&s| s == Sampling::Linear)
    {
        candidates = times.concat();
        candidates.sort_by(f64::total_cmp);
        candidates.dedup();
    }
    Moving {
        path,
        domain: (start, end),
        candidates,
        tangents: if samplings.contains(&Sampling::Linear) {
            Tangents::Secant(0.5 * spacing)
        } else {
            Tangents::Derivative
        },
    }
}

/// How rotations are stored for a placement: floats where the worst case of 16-bit rounding
/// is more than twice `tolerance` at the corners (said in `kept`). Below that, the rounding
/// each key gets (the best of 16, mostly far below the worst case) may fit: placement tries,
/// and falls back to floats where it does not.
fn rotations_for(
    job: &NodeJob,
    corners: &[DVec3],
    tolerance: f64,
    kept: &mut Vec<String>,
) -> Rotations {
    let rounding = short_rounding(reach(corners));
    if job.opts.rotations == Rotations::Short && rounding > 2.0 * tolerance {
        kept.push(format!(
            "{}.rotation as floats (16-bit rotations turn points up to {:.3e} from the origin by \
             up to {rounding:.1e} through their rounding alone, more than twice the \
             tolerance {tolerance:.3e} here)",
            job.label,
            reach(corners)
        ));
        return Rotations::Float;
    }
    job.opts.rotations
}

/// Of points symmetric about the origin, one of each pair `p`, `-p`: a rotation alone (the
/// translation the same on both paths) moves them by `(R_a - R_b) p` and its opposite, as far.
fn symmetric_half(points: &[DVec3]) -> Vec<DVec3> {
    let mut out: Vec<DVec3> = Vec::with_capacity(points.len());
    for &p in points {
        if !out.iter().any(|&q| q == -p) {
            out.push(p);
        }
    }
    out
}

/// Keys placed anew for the moving translation and rotation (`paths`) within `tolerance`;
/// `None` when they cannot free a tenth of the bytes `freed` (said in `kept`).
fn placed(
    job: &NodeJob,
    node: usize,
    ch: &NodeChannels,
    paths: &[Path],
    (tolerance, freed): (f64, usize),
    corners: &[DVec3],
    kept: &mut Vec<String>,
) -> Result<Option<Group>, KeyError> {
    if paths.is_empty() {
        return Ok(None);
    }
    let m = moving(job, node, ch, paths);
    let r = Reference {
        candidates: &m.candidates,
        path: &m.path,
        domain: m.domain,
        tangents: m.tangents,
    };
    let per = if job.opts.interpolation == Interpolation::Cubic {
        3
    } else {
        1
    };
    let has_t = paths.contains(&Path::Translation);
    let has_r = paths.contains(&Path::Rotation);
    let halved;
    let corners = if has_t {
        corners
    } else {
        halved = symmetric_half(corners);
        &halved[..]
    };
    // What `kept` said before: a fall back to float rotations is not said where the input's
    // own keys stay after all.
    let mark = kept.len();
    // Without a rotation written, its keys' rotations are the input's as they play.
    let mut rotations = if has_r {
        rotations_for(job, corners, tolerance, kept)
    } else {
        Rotations::Float
    };
    let rotation_bytes = |r: Rotations| if r == Rotations::Short { 8 } else { 16 };
    let keys = loop {
        let per_key = 4
            + usize::from(has_t) * per * 12
            + usize::from(has_r) * per * rotation_bytes(rotations);
        // Keys that cannot free a tenth of the bytes cannot gain: placement stops there.
        let most = 9 * freed / (10 * per_key);
        let key_job = KeyJob {
            corners,
            tolerance,
            interpolation: job.opts.interpolation,
            player: job.opts.player,
            rotations,
            most,
            nearest: false,
            writes_translation: has_t,
        };
        match place_keys(&r, &key_job, &[]) {
            Ok(k) => break k,
            Err(KeyError::TooMany(m)) if m == most && rotations == Rotations::Short => {
                kept.push(format!(
                    "{}.rotation as floats (16-bit rotations would not be smaller here: their \
                     rounding needs more keys)",
                    job.label
                ));
                rotations = Rotations::Float;
            }
            Err(KeyError::TooMany(m)) if m == most => {
                kept.truncate(mark);
                kept.push(not_smaller(job, paths));
                return Ok(None);
            }
            Err(e @ KeyError::ShortRotations { .. }) if rotations == Rotations::Short => {
                kept.push(format!("{}.rotation as floats ({e})", job.label));
                rotations = Rotations::Float;
            }
            Err(e) => {
                kept.truncate(mark);
                return Err(e);
            }
        }
    };
    let n = keys.keys.len();
    let translation = ch.translation.as_ref().filter(|_| has_t).map(|x| x.0);
    let rotation = ch.rotation.as_ref().filter(|_| has_r).map(|x| x.0);
    let bytes = 4 * n
        + translation.map_or(0, |_| per * 12 * n)
        + rotation.map_or(0, |_| per * rotation_bytes(rotations) * n);
    Ok(Some(Group {
        paths: paths.to_vec(),
        reuses: None,
        samplers: vec![Data::Placed {
            keys: keys.keys,
            times: None,
            translation,
            rotation,
            rotations,
        }],
        keys_after: n * paths.len(),
        bytes_after: bytes,
        sampled: keys.max_error,
        certified: keys.certified_error,
    }))
}

/// With 16-bit rotations, a LINEAR rotation at its own key times, rounded to 16-bit where the
/// rounding fits `tolerance` (the best of 16 roundings per key, or the nearest, whichever
/// bounds the keys closer): the input's keys, certified as placed keys are, on the input's
/// own times accessor (which then stays, and is counted in the bytes where re-keying would
/// free it). `None` where the rounding does not fit.
fn requantized(
    job: &NodeJob,
    node: usize,
    ch: &NodeChannels,
    tolerance: f64,
    corners: &[DVec3],
) -> Option<Group> {
    let (c, sampling, times, _) = ch.rotation.as_ref()?;
    if *sampling != Sampling::Linear || job.opts.interpolation != Interpolation::Linear {
        return None;
    }
    let m = moving(job, node, ch, &[Path::Rotation]);
    let corners = &symmetric_half(corners)[..];
    let r = Reference {
        candidates: &m.candidates,
        path: &m.path,
        domain: m.domain,
        tangents: m.tangents,
    };
    let key_job = KeyJob {
        corners,
        tolerance,
        interpolation: Interpolation::Linear,
        player: job.opts.player,
        rotations: Rotations::Short,
        most: times.len(),
        nearest: false,
        writes_translation: false,
    };
    let keys = keys_at_closer(&r, &key_job, times);
    // NaN (nothing certified) fails as well as a bound beyond.
    if keys.certified_error.is_nan() || keys.certified_error > tolerance {
        return None;
    }
    let n = keys.keys.len();
    let info = &job.view.animations[job.animation].channels[*c];
    // The input's times, where the keys kept every one of them (as f32, as both are).
    let same = n == times.len() && keys.keys.iter().zip(times).all(|(k, &t)| k.time == t);
    let reuses = same.then_some(info.input);
    Some(Group {
        paths: vec![Path::Rotation],
        reuses,
        samplers: vec![Data::Placed {
            keys: keys.keys,
            times: reuses,
            translation: None,
            rotation: Some(*c),
            rotations: Rotations::Short,
        }],
        keys_after: n,
        // The times only where they are new (an accessor reused stays, and is not freed).
        bytes_after: 8 * n + if same { 0 } else { 4 * n },
        sampled: keys.max_error,
        certified: keys.certified_error,
    })
}

/// Bytes that re-keying a node's channels `paths` frees: those of their accessors that no
/// other channel (of any animation) also reads, each once, and that new keys do not read
/// (`keep`).
fn old_bytes(
    view: &GltfView,
    a: usize,
    ch: &NodeChannels,
    paths: &[Path],
    keep: &[usize],
) -> usize {
    let mine: Vec<usize> = paths
        .iter()
        .filter_map(|&p| ch.channel(p).map(|x| x.0))
        .collect();
    let shared = |acc: usize| {
        view.animations.iter().enumerate().any(|(ai, anim)| {
            anim.channels.iter().enumerate().any(|(ci, c)| {
                !(ai == a && mine.contains(&ci)) && (c.input == acc || c.output == acc)
            })
        })
    };
    let mut seen = std::collections::BTreeSet::new();
    mine.iter()
        .flat_map(|&c| {
            let info = &view.animations[a].channels[c];
            [info.input, info.output]
        })
        .filter(|&acc| seen.insert(acc) && !shared(acc) && !keep.contains(&acc))
        .map(|acc| bytes_of(view, acc))
        .sum()
}

/// A re-keyed node's report, its channels' new keys, and the bytes they save.
/// A node's report, its new keys, the bytes they save, and whether they were taken whatever
/// the bytes (a rotation re-keyed for Blender).
pub(super) type Rekeyed = (NodeReport, Vec<Data>, usize, bool);

/// The groups taken so far for one node, and what they add up to.
#[derive(Clone, Default)]
struct Taken {
    paths: Vec<Path>,
    keys_before: usize,
    keys_after: usize,
    sampled: f64,
    certified: f64,
    samplers: Vec<Data>,
    /// Bytes freed less bytes written.
    saved: usize,
    /// Accessors of the input that new keys read.
    reused: Vec<usize>,
    /// Whether keys were taken whatever the bytes.
    forced: bool,
}

/// The input's keys over the node's channels `paths`.
fn keys_of_paths(ch: &NodeChannels, paths: &[Path]) -> usize {
    paths
        .iter()
        .filter_map(|&p| ch.channel(p).map(|x| x.2.len()))
        .sum()
}

/// What is said of channels whose new keys cannot be placed.
fn kept_exactly(job: &NodeJob, paths: &[Path], why: &KeyError) -> String {
    format!(
        "{}.{} (its own keys kept, exactly: {why})",
        job.label,
        paths.iter().map(|p| p.name()).collect::<Vec<_>>().join("+")
    )
}

/// What `kept` says of channels whose own keys stay.
fn not_smaller(job: &NodeJob, paths: &[Path]) -> String {
    format!(
        "{}.{} (new keys would not be smaller: its own are kept, exactly)",
        job.label,
        paths.iter().map(|p| p.name()).collect::<Vec<_>>().join("+")
    )
}

impl Taken {
    /// The bytes re-keying `paths` frees beyond what the groups taken so far free (accessors
    /// shared with them count once, accessors new keys read, and `also`, not at all).
    fn freed(
        &self,
        job: &NodeJob,
        ch: &NodeChannels,
        paths: &[Path],
        also: Option<usize>,
    ) -> usize {
        let keep: Vec<usize> = self.reused.iter().copied().chain(also).collect();
        let with: Vec<Path> = self.paths.iter().chain(paths).copied().collect();
        old_bytes(job.view, job.animation, ch, &with, &keep).saturating_sub(old_bytes(
            job.view,
            job.animation,
            ch,
            &self.paths,
            &keep,
        ))
    }

    /// What taking `g` would save: the bytes it frees less those it writes.
    fn gain(&self, g: &Group, job: &NodeJob, ch: &NodeChannels) -> i128 {
        let freed = self.freed(job, ch, &g.paths, g.reuses);
        i128::try_from(freed).unwrap_or(i128::MAX)
            - i128::try_from(g.bytes_after).unwrap_or(i128::MAX)
    }

    /// Takes `g` if it gains: at least a tenth fewer bytes written than it frees (counting
    /// the accessors it shares with the groups taken before it). Keys that are already as
    /// good stay exactly as they are, so passes over a re-keyed file do not add errors up.
    fn offer(&mut self, g: Group, job: &NodeJob, ch: &NodeChannels, kept: &mut Vec<String>) {
        let before = keys_of_paths(ch, &g.paths);
        let freed = self.freed(job, ch, &g.paths, g.reuses);
        if 10 * g.bytes_after > 9 * freed {
            kept.push(not_smaller(job, &g.paths));
            return;
        }
        self.saved += freed - g.bytes_after;
        self.take(g, before);
    }

    /// Adds `g` (replacing `before` keys of the input) to what is taken.
    fn take(&mut self, g: Group, before: usize) {
        self.reused.extend(g.reuses);
        self.paths.extend(&g.paths);
        self.keys_before += before;
        self.keys_after += g.keys_after;
        self.sampled += g.sampled;
        self.certified += g.certified;
        self.samplers.extend(g.samplers);
    }
}

/// Re-keys one node: returns its report and the new keys of its channels; `None` when no
/// group of its channels would gain (the input's own keys are then kept: they play exactly
/// as they do). What stays goes into `kept` with the reason.
pub(super) fn rekey_node(
    job: &NodeJob,
    node: usize,
    ch: &NodeChannels,
    kept: &mut Vec<String>,
) -> Option<Rekeyed> {
    let graph = job.graph;
    let job = &NodeJob {
        label: label(graph, node),
        ..*job
    };
    let corners = geometry::measured_corners(graph, node, job.animated);
    let reach_unscaled = geometry::unscaled_reach(graph, node, job.animated);
    let stretch = geometry::stretch(graph, node, job.animated);
    let tolerance = job.tolerance / (stretch.max(1e-300) * job.depth as f64);
    let mut taken = Taken::default();
    let limit = STILL * tolerance;
    for g in still_groups(ch, limit, (reach(&corners), reach_unscaled), job.rest(node)) {
        taken.offer(g, job, ch, kept);
    }
    let is_taken = |p: Path, t: &Taken| t.paths.contains(&p);
    if !is_taken(Path::Scale, &taken) {
        match ch.scale.as_ref().map(|x| x.1) {
            Some(Sampling::Cubic) => kept.push(format!(
                "{}.scale (a moving CUBICSPLINE scale: kept as it is)",
                job.label
            )),
            Some(Sampling::Linear) => {
                let share = SCALE_SHARE * (tolerance - taken.certified);
                if let Some(g) = thinned_scale(ch, share, reach_unscaled) {
                    taken.offer(g, job, ch, kept);
                }
            }
            _ => {}
        }
    }
    let moving: Vec<Path> = [Path::Translation, Path::Rotation]
        .into_iter()
        .filter(|&p| {
            ch.channel(p)
                .is_some_and(|(_, s, _)| s != Sampling::Step && !is_taken(p, &taken))
        })
        .collect();
    // Blender plays a LINEAR rotation's own keys by nlerp: keeping them costs what that departs
    // from the input's slerp. Beyond half of what is left, they are re-keyed whatever the bytes;
    // else every plan is placed within what is left beside it.
    let nlerped = if moving.contains(&Path::Rotation) {
        nlerp_departure(job, node, ch, &corners, tolerance - taken.certified)
    } else {
        0.0
    };
    if nlerped > 0.5 * (tolerance - taken.certified) {
        if let Some(g) = for_blender(
            job,
            node,
            ch,
            &moving,
            tolerance - taken.certified,
            &corners,
        ) {
            kept.push(format!(
                "{}.rotation re-keyed whatever the bytes (Blender plays its own keys by nlerp, \
                 up to {:.3e} from the input's slerp: beyond half the tolerance {:.3e} left)",
                job.label,
                nlerped,
                tolerance - taken.certified
            ));
            taken.force(g, ch);
            // A translation left as it is, placed alone within what the rotation leaves.
            if moving.contains(&Path::Translation) && !taken.paths.contains(&Path::Translation) {
                let paths = [Path::Translation];
                let (left, freed) = (
                    tolerance - taken.certified,
                    taken.freed(job, ch, &paths, None),
                );
                match placed(job, node, ch, &paths, (left, freed), &corners, kept) {
                    Ok(Some(g)) => taken.offer(g, job, ch, kept),
                    Ok(None) => {}
                    Err(e) => kept.push(kept_exactly(job, &paths, &e)),
                }
            }
            return taken.report(graph, node, stretch);
        }
    }
    let budget = tolerance - taken.certified - nlerped;
    let freed = taken.freed(job, ch, &moving, None);
    let mark = kept.len();
    // With 16-bit rotations, the rotation's own keys rounded where that frees more.
    let rounded = (job.opts.rotations == Rotations::Short && moving.contains(&Path::Rotation))
        .then(|| requantized(job, node, ch, budget, &corners))
        .flatten();
    // What a group would save where it is taken (it frees a tenth more than it writes).
    let saves = |g: &Group, taken: &Taken| {
        let gain = taken.gain(g, job, ch);
        let takes = 10 * g.bytes_after <= 9 * taken.freed(job, ch, &g.paths, g.reuses);
        if takes {
            usize::try_from(gain).unwrap_or(0)
        } else {
            0
        }
    };
    // New keys that would free `freed` are worth placing only while they can save more than
    // `beat`: placement stops beyond.
    let worth =
        |freed: usize, beat: usize| (freed.saturating_sub(beat).saturating_mul(10) / 9).min(freed);
    let beat = rounded.as_ref().map_or(0, |q| saves(q, &taken));
    // Keys that cannot meet the budget (f32 keys too coarse there) leave the channels as they
    // are, exactly, said so unless another offer is taken.
    let mut unplaceable = None;
    let new_keys = match worth(freed, beat) {
        0 => None,
        _ => placed(
            job,
            node,
            ch,
            &moving,
            (budget, worth(freed, beat)),
            &corners,
            kept,
        )
        .unwrap_or_else(|e| {
            let why = kept_exactly(job, &moving, &e);
            kept.push(why.clone());
            unplaceable = Some((why, e));
            None
        }),
    };
    // Each with what its placement said, where that is said only if it is taken.
    let mut offers: Vec<(Group, Offer, Vec<String>)> = Vec::new();
    offers.extend(new_keys.map(|g| (g, Offer::Joint, Vec::new())));
    offers.extend(rounded.map(|g| (g, Offer::Rounded, Vec::new())));
    // Where both move, one of them alone within the whole budget, the other's own keys kept
    // exactly (a fast rotation beside a translation that cannot be thinned, or the reverse:
    // one set of key times for both would need every key of the faster).
    if moving.len() == 2 {
        for p in [Path::Rotation, Path::Translation] {
            let beat = offers
                .iter()
                .map(|o| saves(&o.0, &taken))
                .max()
                .unwrap_or(0);
            let paths = [p];
            let w = worth(taken.freed(job, ch, &paths, None), beat);
            if w == 0 {
                continue;
            }
            let mut said = Vec::new();
            // A channel that cannot be placed alone keeps its keys: the others' stand.
            if let Ok(Some(g)) = placed(job, node, ch, &paths, (budget, w), &corners, &mut said) {
                if saves(&g, &taken) > beat {
                    offers.push((g, Offer::Alone(p), said));
                }
            }
        }
    }
    // Each offer with what follows it (the other channel alone within what the offer leaves,
    // or with 16-bit rotations the rotation rounded), in the order of what the offer alone
    // saves (on a tie, the rounded rotation, which keeps the translation exactly, then the
    // joint keys, on one times accessor); the plan that saves most in all is taken. A plan is
    // worked out only where it could save more than the best so far.
    offers.sort_by_key(|(g, o, _)| std::cmp::Reverse((taken.gain(g, job, ch), o.rank())));
    let other_of = |o: Offer| match o {
        Offer::Joint => None,
        Offer::Rounded | Offer::Alone(Path::Rotation) => Some(Path::Translation),
        Offer::Alone(_) => Some(Path::Rotation),
    };
    let joint_offered = offers.iter().any(|o| o.1 == Offer::Joint);
    let mut best: Option<(Taken, Vec<String>)> = None;
    for (g, offer, own) in offers {
        let other = other_of(offer).filter(|o| moving.contains(o));
        // At most what the offer and the other channel free together (a times accessor they
        // share is freed only with both), less what the offer writes.
        let both: Vec<Path> = g.paths.iter().copied().chain(other).collect();
        let most = i128::try_from(taken.freed(job, ch, &both, g.reuses)).unwrap_or(i128::MAX)
            - i128::try_from(g.bytes_after).unwrap_or(i128::MAX);
        let saved = |t: &Taken| i128::try_from(t.saved).unwrap_or(i128::MAX);
        if best
            .as_ref()
            .is_some_and(|b| saved(&b.0) >= saved(&taken) + most)
        {
            continue;
        }
        let (mut t, mut k) = (taken.clone(), kept.clone());
        let before = t.paths.len();
        t.offer(g, job, ch, &mut Vec::new());
        if t.paths.len() == before {
            continue;
        }
        if offer != Offer::Joint {
            // What was said of the channels staying as they were no longer holds.
            let floats = format!("{}.rotation as floats", job.label);
            let whole = not_smaller(job, &moving);
            let said = k.split_off(mark);
            k.extend(
                said.into_iter()
                    .filter(|x| {
                        *x != whole
                            && !x.starts_with(&floats)
                            && Some(x) != unplaceable.as_ref().map(|u| &u.0)
                    })
                    .chain(own),
            );
        }
        if let Some(other) = other {
            // The other alone within what is left, where that is not too little to thin it
            // (a placement that fails leaves the channel's own keys).
            let left = tolerance - t.certified;
            // Each follow-up with what its placement said, said only where it is taken.
            let mut follow: Vec<(Group, Vec<String>)> = Vec::new();
            let mut failed = None;
            let tried = offer == Offer::Rounded || left > ALONE_REST * budget;
            if tried {
                let paths = [other];
                let freed = t.freed(job, ch, &paths, None);
                let mut said = Vec::new();
                match placed(job, node, ch, &paths, (left, freed), &corners, &mut said) {
                    Ok(Some(f)) => follow.push((f, said)),
                    Ok(None) => {}
                    Err(e) => failed = Some(kept_exactly(job, &[other], &e)),
                }
            }
            if other == Path::Rotation && job.opts.rotations == Rotations::Short {
                follow.extend(requantized(job, node, ch, left, &corners).map(|q| (q, Vec::new())));
            }
            follow.sort_by_key(|f| std::cmp::Reverse(t.gain(&f.0, job, ch)));
            let mut followed = false;
            for (f, said) in follow {
                let before = t.paths.len();
                t.offer(f, job, ch, &mut Vec::new());
                if t.paths.len() > before {
                    k.extend(said);
                    followed = true;
                    break;
                }
            }
            if !followed {
                k.push(if let Some(why) = failed {
                    why
                } else if tried {
                    not_smaller(job, &[other])
                } else if let Some((_, e)) = &unplaceable {
                    // Why keys for both could not be placed holds for this one.
                    kept_exactly(job, &[other], e)
                } else {
                    format!(
                        "{}.{} (its own keys kept, exactly: the {} alone took the tolerance)",
                        job.label,
                        other.name(),
                        t.paths.last().map_or("other", |p| p.name()),
                    )
                });
            }
        }
        if best.as_ref().is_none_or(|b| t.saved > b.0.saved) {
            best = Some((t, k));
        }
    }
    match best {
        Some((t, k)) => {
            taken = t;
            *kept = k;
        }
        None if joint_offered => kept.push(not_smaller(job, &moving)),
        None => {}
    }
    if !taken.paths.contains(&Path::Rotation) {
        taken.certified += nlerped;
        taken.sampled += nlerped;
    }
    taken.report(graph, node, stretch)
}

/// How far Blender's nlerp of the node's own LINEAR rotation keys departs from their slerp at
/// the corners (0 for other players or rotations), certified, refined down to a hundredth of
/// `room`.
fn nlerp_departure(
    job: &NodeJob,
    node: usize,
    ch: &NodeChannels,
    corners: &[DVec3],
    room: f64,
) -> f64 {
    let (_, Some(rot)) = ch.tracks() else {
        return 0.0;
    };
    if job.opts.player != crate::bake::Player::Blender || rot.sampling != Sampling::Linear {
        return 0.0;
    }
    let (start, end) = (rot.times[0], rot.times[rot.times.len() - 1]);
    let rest = crate::verify::rest_of(job.graph, node);
    let path = |l| channel_path(None, Some(&rot), rest, l, (start, end));
    let (slerp, nlerp) = (path(LinearRotation::Slerp), path(LinearRotation::Nlerp));
    crate::bound::certify(
        &slerp,
        &nlerp,
        start,
        end,
        &symmetric_half(corners),
        0.01 * room,
    )
    .bound
}

/// New keys for a rotation whose own keys Blender plays too far off: for it and a moving
/// translation together, or for it alone (the translation's keys kept), whichever writes
/// fewer bytes; any number of keys.
fn for_blender(
    job: &NodeJob,
    node: usize,
    ch: &NodeChannels,
    moving: &[Path],
    budget: f64,
    corners: &[DVec3],
) -> Option<Group> {
    let mut said = Vec::new();
    // Bytes enough that placement stops only at the most keys a channel may have.
    let any = 100 * MAX_KEYS;
    let mut place =
        |paths: &[Path]| placed(job, node, ch, paths, (budget, any), corners, &mut said);
    let mut tries = vec![place(moving)];
    if moving.len() == 2 {
        tries.push(place(&[Path::Rotation]));
    }
    tries
        .into_iter()
        .filter_map(|t| t.ok().flatten())
        .min_by_key(|g| g.bytes_after)
}

impl Taken {
    /// Takes `g` whatever it saves.
    fn force(&mut self, g: Group, ch: &NodeChannels) {
        let before = keys_of_paths(ch, &g.paths);
        self.take(g, before);
        self.forced = true;
    }

    /// The node's report, `None` where nothing is re-keyed.
    fn report(self, graph: &SceneGraph, node: usize, stretch: f64) -> Option<Rekeyed> {
        if self.samplers.is_empty() {
            return None;
        }
        Some((
            NodeReport {
                node,
                name: graph.nodes[node].name.clone(),
                keys_before: self.keys_before,
                keys_after: self.keys_after,
                max_error: self.sampled * stretch,
                certified_error: self.certified * stretch,
            },
            self.samplers,
            self.saved,
            self.forced,
        ))
    }
}
