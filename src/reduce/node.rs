//! Re-keying one node within its share of the tolerance: each of its channels is kept (STEP,
//! or a CUBICSPLINE scale), held still (every value it plays within a hundredth of the node's
//! tolerance of its first one: two keys, or none where it holds the node's own value), thinned
//! (a moving LINEAR scale: a subset of its own keys, with its exact error), or placed anew (a
//! moving translation and rotation, by the key placement of `bake` with the certified bound).
//! A point below the node moves by the sum of what each channel's change moves it, so the
//! node's tolerance is shared: the still channels' errors first, a quarter of the rest at most
//! for a thinned scale, the remainder for the moving channels ([`super::plan`]). Each group of
//! channels is re-keyed only for a real gain.

use glam::{DQuat, DVec3};

use super::channels::{bytes_of, NodeChannels};
use super::kept::{Kept, KeptReason, Path};
use super::plan::take_moving;
use super::write::Data;
use super::{scale, still, NodeReport, ReduceOptions};
use crate::bake::keys::{
    keys_at_closer, place_keys, short_rounding, KeyError, KeyJob, Reference, Tangents, MAX_KEYS,
};
use crate::bake::{Interpolation, Player, Rotations};
use crate::bound::channels::{channel_path, LinearRotation, Sampling, Track};
use crate::bound::PlayedPath;
use crate::io::GltfView;
use crate::measure::geometry::{self, Animated};
use crate::scene::SceneGraph;

/// A channel held still within this fraction of the node's tolerance goes, or becomes two keys.
const STILL: f64 = 0.01;
/// A thinned scale takes at most this fraction of what the still channels leave.
const SCALE_SHARE: f64 = 0.25;

/// What re-keying one node needs to know of its animation.
#[derive(Clone, Copy)]
pub(super) struct NodeJob<'a> {
    pub(super) view: &'a GltfView,
    pub(super) graph: &'a SceneGraph,
    pub(super) animated: &'a [Animated],
    pub(super) opts: &'a ReduceOptions,
    pub(super) animation: usize,
    /// Each node's rest values, where its channels may go.
    pub(super) rests: &'a [Option<Rest>],
    /// Per accessor, whether it is the only one that reads its buffer view.
    pub(super) own_view: &'a [bool],
    /// Whether LINEAR keys are placed off the curve as well ([`KeyJob::off_curve`]): for the
    /// shares the allocation takes and those beside them, a node's single share, and the
    /// shares settling and polish try ([`super::off_curve`]); not for the rest of a menu.
    pub(super) off_curve: bool,
}

/// One node's re-keying: the job, the node, its share of the tolerance and what it moves.
pub(super) struct Node<'a> {
    pub(super) job: NodeJob<'a>,
    pub(super) node: usize,
    pub(super) ch: &'a NodeChannels,
    /// How messages name it.
    pub(super) label: String,
    /// The corners its translation and rotation are measured at.
    pub(super) corners: Vec<DVec3>,
    /// The points its rotation alone is measured at.
    pub(super) rotation_points: Vec<DVec3>,
    /// How far what it moves reaches before its scale.
    pub(super) reach_unscaled: f64,
    /// How much the nodes above stretch its errors.
    pub(super) stretch: f64,
    /// Its tolerance, in the frame its transform maps into.
    pub(super) tolerance: f64,
}

impl Node<'_> {
    fn rest(&self) -> Option<&Rest> {
        self.job.rests.get(self.node).and_then(Option::as_ref)
    }

    /// What is said of `paths` kept for `reason`.
    pub(super) fn kept(&self, paths: &[Path], reason: KeptReason) -> Kept {
        Kept::new(&self.label, paths, reason)
    }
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

/// What an accessor costs in the file's JSON, about (its entry, written compactly), counted
/// with the bytes it holds: re-keying that writes more accessors than it frees must save their
/// text too. New accessors share one buffer view; an accessor freed frees its view's entry too
/// where no other accessor reads that view.
pub(super) const ACCESSOR_JSON: usize = 80;
/// What a buffer view's entry costs in the JSON, about.
const VIEW_JSON: usize = 50;

/// A player reads the node's own values as f32 or f64: their relative difference.
const REST_ROUNDING: f64 = f32::EPSILON as f64;

/// Channels re-keyed together: their new keys, their number and bytes, and the error they
/// add (in the frame the node's transform maps into).
pub(super) struct Group {
    pub(super) paths: Vec<Path>,
    /// An accessor of the input that the new keys read (it stays).
    pub(super) reuses: Option<usize>,
    pub(super) samplers: Vec<Data>,
    pub(super) keys_after: usize,
    pub(super) bytes_after: usize,
    pub(super) sampled: f64,
    pub(super) certified: f64,
}

impl NodeChannels {
    pub(super) fn channel(&self, p: Path) -> Option<(usize, Sampling, &[f64])> {
        match p {
            Path::Translation => self.translation.as_ref().map(|x| (x.0, x.1, &x.2[..])),
            Path::Rotation => self.rotation.as_ref().map(|x| (x.0, x.1, &x.2[..])),
            Path::Scale => self.scale.as_ref().map(|x| (x.0, x.1, &x.2[..])),
            Path::Weights => None,
        }
    }
}

/// The farthest of `points` from the origin.
pub(super) fn reach(points: &[DVec3]) -> f64 {
    points.iter().map(|c| c.length()).fold(0.0, f64::max)
}

/// The channels held still: each its error, and as no channel at all where it holds the
/// node's own value (`rest`) within `limit`, else as two keys of its first value at its own
/// first and last time.
fn still_groups(n: &Node, limit: f64) -> Vec<Group> {
    let (ch, rest) = (n.ch, n.rest());
    let (reach_moved, reach_unscaled) = (reach(&n.corners), n.reach_unscaled);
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
    let bytes = 8 + 2 * if path == Path::Rotation { 16 } else { 12 } + 2 * ACCESSOR_JSON;
    let data = Data::Linear {
        channel,
        times: ends,
        values: [value.clone(), value].concat(),
        kind,
    };
    Some(group(vec![data], 2, bytes, e))
}

/// A moving LINEAR scale as a subset of its keys within `limit` (in the parent's frame).
fn thinned_scale(n: &Node, limit: f64) -> Option<Group> {
    let (c, s, times, v) = n.ch.scale.as_ref()?;
    if *s != Sampling::Linear {
        return None;
    }
    let reach_unscaled = n.reach_unscaled;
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
        bytes_after: 16 * kept.len() + 2 * ACCESSOR_JSON,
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

fn moving(n: &Node, paths: &[Path], interpolation: Interpolation) -> Moving {
    let (tr, rot) = n.ch.tracks();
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
        crate::measure::channels::rest(n.job.graph, n.node),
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
    if interpolation == Interpolation::Linear && samplings.iter().all(|&s| s == Sampling::Linear) {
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
/// and falls back to floats where it does not (or where CUBICSPLINE tangents leave `[-1, 1]`).
fn rotations_for(n: &Node, corners: &[DVec3], tolerance: f64, kept: &mut Vec<Kept>) -> Rotations {
    if n.job.opts.rotations != Rotations::Short {
        return Rotations::Float;
    }
    let rounding = short_rounding(reach(corners));
    if rounding > 2.0 * tolerance {
        kept.push(n.kept(
            &[Path::Rotation],
            KeptReason::FloatsRoundTooFar {
                reach: reach(corners),
                rounding,
                tolerance,
            },
        ));
        return Rotations::Float;
    }
    Rotations::Short
}

/// Bytes per key of placed keys for `paths`.
fn per_key(paths: &[Path], interpolation: Interpolation, rotations: Rotations) -> usize {
    let per = if interpolation == Interpolation::Cubic {
        3
    } else {
        1
    };
    let rotation = if rotations == Rotations::Short { 8 } else { 16 };
    4 + usize::from(paths.contains(&Path::Translation)) * per * 12
        + usize::from(paths.contains(&Path::Rotation)) * per * rotation
}

/// Keys placed for `paths` within `tolerance`, worth at most `most` keys, the rotations
/// stored as `rotations` where that fits (else as floats, said in `kept`).
fn place(
    n: &Node,
    (r, paths): (&Reference, &[Path]),
    (tolerance, freed, interpolation): (f64, usize, Interpolation),
    corners: &[DVec3],
    mut rotations: Rotations,
    kept: &mut Vec<Kept>,
) -> Result<Option<(crate::bake::keys::Keys, Rotations)>, KeyError> {
    loop {
        // Keys that cannot free a tenth of the bytes cannot gain: placement stops there.
        let most = 9 * freed / (10 * per_key(paths, interpolation, rotations));
        let key_job = KeyJob {
            corners,
            tolerance,
            interpolation,
            player: n.job.opts.player,
            rotations,
            most,
            nearest: false,
            off_curve: n.job.off_curve,
            writes_translation: paths.contains(&Path::Translation),
        };
        match place_keys(r, &key_job, &[]) {
            Ok(k) => return Ok(Some((k, rotations))),
            Err(KeyError::TooMany(m)) if m == most && rotations == Rotations::Short => {
                kept.push(n.kept(&[Path::Rotation], KeptReason::FloatsMoreKeys));
                rotations = Rotations::Float;
            }
            Err(KeyError::TooMany(m)) if m == most => return Ok(None),
            Err(e @ (KeyError::ShortRotations { .. } | KeyError::ShortTangents { .. }))
                if rotations == Rotations::Short =>
            {
                kept.push(n.kept(&[Path::Rotation], KeptReason::FloatsUnplaceable(e)));
                rotations = Rotations::Float;
            }
            Err(e) => return Err(e),
        }
    }
}

/// Keys placed anew for the moving translation and rotation (`paths`) within `tolerance`,
/// played by `interpolation`; `None` when they cannot free a tenth of the bytes `freed`
/// (said in `kept`).
pub(super) fn placed(
    n: &Node,
    paths: &[Path],
    (tolerance, freed, interpolation): (f64, usize, Interpolation),
    kept: &mut Vec<Kept>,
) -> Result<Option<Group>, KeyError> {
    if paths.is_empty() {
        return Ok(None);
    }
    let m = moving(n, paths, interpolation);
    let r = Reference {
        candidates: &m.candidates,
        path: &m.path,
        domain: m.domain,
        tangents: m.tangents,
    };
    let (has_t, has_r) = (
        paths.contains(&Path::Translation),
        paths.contains(&Path::Rotation),
    );
    let corners = if has_t {
        &n.corners[..]
    } else {
        &n.rotation_points[..]
    };
    // What `kept` said before: a fall back to float rotations is not said where the input's
    // own keys stay after all.
    let mark = kept.len();
    // Without a rotation written, its keys' rotations are the input's as they play.
    let rotations = if has_r {
        rotations_for(n, corners, tolerance, kept)
    } else {
        Rotations::Float
    };
    let placed = place(
        n,
        (&r, paths),
        (tolerance, freed, interpolation),
        corners,
        rotations,
        kept,
    );
    let (keys, rotations) = match placed {
        Ok(Some(k)) => k,
        Ok(None) => {
            kept.truncate(mark);
            kept.push(n.kept(paths, KeptReason::NotSmaller));
            return Ok(None);
        }
        Err(e) => {
            kept.truncate(mark);
            return Err(e);
        }
    };
    let count = keys.keys.len();
    let translation = n.ch.translation.as_ref().filter(|_| has_t).map(|x| x.0);
    let rotation = n.ch.rotation.as_ref().filter(|_| has_r).map(|x| x.0);
    Ok(Some(Group {
        paths: paths.to_vec(),
        reuses: None,
        samplers: vec![Data::Placed {
            keys: keys.keys,
            times: None,
            translation,
            rotation,
            rotations,
            interpolation,
        }],
        keys_after: count * paths.len(),
        bytes_after: count * per_key(paths, interpolation, rotations)
            + (1 + paths.len()) * ACCESSOR_JSON,
        sampled: keys.max_error,
        certified: keys.certified_error,
    }))
}

/// With 16-bit rotations, a LINEAR rotation at its own key times, rounded to 16-bit where the
/// rounding fits `tolerance` (the best of 16 roundings per key, or the nearest, whichever
/// bounds the keys closer): the input's keys, certified as placed keys are, on the input's
/// own times accessor (which then stays, and is counted in the bytes where re-keying would
/// free it). `None` where the rounding does not fit.
pub(super) fn requantized(n: &Node, tolerance: f64) -> Option<Group> {
    let (c, sampling, times, _) = n.ch.rotation.as_ref()?;
    if n.job.opts.rotations != Rotations::Short || *sampling != Sampling::Linear {
        return None;
    }
    let m = moving(n, &[Path::Rotation], Interpolation::Linear);
    let corners = &n.rotation_points[..];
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
        player: n.job.opts.player,
        rotations: Rotations::Short,
        most: times.len(),
        nearest: false,
        off_curve: false,
        writes_translation: false,
    };
    let keys = keys_at_closer(&r, &key_job, times);
    // NaN (nothing certified) fails as well as a bound beyond.
    if keys.certified_error.is_nan() || keys.certified_error > tolerance {
        return None;
    }
    let count = keys.keys.len();
    let info = &n.job.view.animations[n.job.animation].channels[*c];
    // The input's times, where the keys kept every one of them (as f32, as both are).
    let same = count == times.len() && keys.keys.iter().zip(times).all(|(k, &t)| k.time == t);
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
            interpolation: Interpolation::Linear,
        }],
        keys_after: count,
        // The times only where they are new (an accessor reused stays, and is not freed).
        bytes_after: 8 * count + ACCESSOR_JSON + if same { 0 } else { 4 * count + ACCESSOR_JSON },
        sampled: keys.max_error,
        certified: keys.certified_error,
    })
}

/// Bytes that re-keying a node's channels `paths` frees: those of their accessors that no
/// other channel (of any animation) also reads, each once, and that new keys do not read
/// (`keep`).
fn old_bytes(n: &Node, paths: &[Path], keep: &[usize]) -> usize {
    let (view, a) = (n.job.view, n.job.animation);
    let mine: Vec<usize> = paths
        .iter()
        .filter_map(|&p| n.ch.channel(p).map(|x| x.0))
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
        .map(|acc| {
            let own = n.job.own_view.get(acc).copied().unwrap_or(false);
            bytes_of(view, acc) + ACCESSOR_JSON + if own { VIEW_JSON } else { 0 }
        })
        .sum()
}

/// A node's new keys: its report, the keys of its channels, the bytes they save, and whether
/// they were taken whatever the bytes (a rotation re-keyed for Blender).
pub(super) struct Rekeyed {
    pub(super) report: NodeReport,
    pub(super) samplers: Vec<Data>,
    pub(super) saved: usize,
    pub(super) forced: bool,
}

/// The groups taken so far for one node, and what they add up to.
#[derive(Clone, Default)]
pub(super) struct Taken {
    pub(super) paths: Vec<Path>,
    keys_before: usize,
    keys_after: usize,
    sampled: f64,
    pub(super) certified: f64,
    samplers: Vec<Data>,
    /// Bytes freed less bytes written.
    pub(super) saved: usize,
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

/// Whether writing `written` bytes in place of `freed` ones gains: a tenth of them at least.
pub(super) fn pays(written: usize, freed: usize) -> bool {
    10 * written <= 9 * freed
}

impl Taken {
    /// The bytes re-keying `paths` frees beyond what the groups taken so far free (accessors
    /// shared with them count once, accessors new keys read, and `also`, not at all).
    pub(super) fn freed(&self, n: &Node, paths: &[Path], also: Option<usize>) -> usize {
        let keep: Vec<usize> = self.reused.iter().copied().chain(also).collect();
        let with: Vec<Path> = self.paths.iter().chain(paths).copied().collect();
        old_bytes(n, &with, &keep).saturating_sub(old_bytes(n, &self.paths, &keep))
    }

    /// What taking `g` would save: the bytes it frees less those it writes.
    pub(super) fn gain(&self, g: &Group, n: &Node) -> i128 {
        let freed = self.freed(n, &g.paths, g.reuses);
        i128::try_from(freed).unwrap_or(i128::MAX)
            - i128::try_from(g.bytes_after).unwrap_or(i128::MAX)
    }

    /// What taking `g` saves where it is taken ([`pays`]), else 0.
    pub(super) fn saves(&self, g: &Group, n: &Node) -> usize {
        if pays(g.bytes_after, self.freed(n, &g.paths, g.reuses)) {
            usize::try_from(self.gain(g, n)).unwrap_or(0)
        } else {
            0
        }
    }

    /// Takes `g` if it gains ([`pays`], counting the accessors it shares with the groups taken
    /// before it); returns whether it did. Keys that are already as good stay exactly as they
    /// are, so passes over a re-keyed file do not add errors up.
    pub(super) fn offer(&mut self, g: Group, n: &Node) -> bool {
        let before = keys_of_paths(n.ch, &g.paths);
        let freed = self.freed(n, &g.paths, g.reuses);
        if !pays(g.bytes_after, freed) {
            return false;
        }
        self.saved += freed - g.bytes_after;
        self.take(g, before);
        true
    }

    /// Takes `g` whatever it saves.
    fn force(&mut self, g: Group, ch: &NodeChannels) {
        let before = keys_of_paths(ch, &g.paths);
        self.take(g, before);
        self.forced = true;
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

    /// Adds an error that keeping a channel costs (Blender's nlerp of its own keys).
    pub(super) fn add_error(&mut self, e: f64) {
        self.certified += e;
        self.sampled += e;
    }

    /// The node's new keys, `None` where nothing is re-keyed.
    fn rekeyed(self, n: &Node) -> Option<Rekeyed> {
        if self.samplers.is_empty() {
            return None;
        }
        Some(Rekeyed {
            report: NodeReport {
                node: n.node,
                name: n.job.graph.nodes[n.node].name.clone(),
                keys_before: self.keys_before,
                keys_after: self.keys_after,
                max_error: self.sampled * n.stretch,
                certified_error: self.certified * n.stretch,
            },
            samplers: self.samplers,
            saved: self.saved,
            forced: self.forced,
        })
    }
}

/// The still channels, then a moving LINEAR scale thinned, each where it gains.
fn take_still_and_scale(n: &Node, taken: &mut Taken, kept: &mut Vec<Kept>) {
    for g in still_groups(n, STILL * n.tolerance) {
        let paths = g.paths.clone();
        if !taken.offer(g, n) {
            kept.push(n.kept(&paths, KeptReason::NotSmaller));
        }
    }
    if taken.paths.contains(&Path::Scale) {
        return;
    }
    match n.ch.scale.as_ref().map(|x| x.1) {
        Some(Sampling::Cubic) => kept.push(n.kept(&[Path::Scale], KeptReason::CubicScale)),
        Some(Sampling::Linear) => {
            let share = SCALE_SHARE * (n.tolerance - taken.certified);
            if let Some(g) = thinned_scale(n, share)
                && !taken.offer(g, n)
            {
                kept.push(n.kept(&[Path::Scale], KeptReason::NotSmaller));
            }
        }
        _ => {}
    }
}

impl<'a> Node<'a> {
    /// Node `node` of `job` with its channels `ch`, re-keyed within `share` of the tolerance
    /// (in scene units).
    fn new(job: NodeJob<'a>, (node, ch): (usize, &'a NodeChannels), share: f64) -> Node<'a> {
        let graph = job.graph;
        let stretch = geometry::stretch(graph, node, job.animated);
        Node {
            job,
            node,
            ch,
            label: graph.label(node),
            corners: geometry::measured_corners(graph, node, job.animated),
            rotation_points: geometry::rotation_points(graph, node, job.animated),
            reach_unscaled: geometry::unscaled_reach(graph, node, job.animated),
            stretch,
            tolerance: share / stretch.max(1e-300),
        }
    }

    /// [`Node::new`] with its still channels and scale taken ([`take_still_and_scale`]), as
    /// every re-keying of a node starts.
    fn with_still(
        job: NodeJob<'a>,
        (node, ch): (usize, &'a NodeChannels),
        share: f64,
        kept: &mut Vec<Kept>,
    ) -> (Node<'a>, Taken) {
        let n = Node::new(job, (node, ch), share);
        let mut taken = Taken::default();
        take_still_and_scale(&n, &mut taken, kept);
        (n, taken)
    }
}

/// One node's own keys with its LINEAR rotation's rounded to 16 bits ([`requantized`]) and its
/// still channels taken as [`rekey_node`] takes them within `share`, every other channel kept
/// as it is; `None` where that does not gain (or there is no such rotation). The per-node
/// bound of the rounding, taken at the farthest points the node moves, is no share of a long
/// chain: the certificate along chains, which adds the nodes' errors as vectors, is what may
/// allow it ([`crate::measure::world`]).
pub(super) fn rounded_rotation(
    job: NodeJob,
    (node, ch): (usize, &NodeChannels),
    share: f64,
    kept: &mut Vec<Kept>,
) -> Option<Rekeyed> {
    let (n, mut taken) = Node::with_still(job, (node, ch), share, kept);
    if taken.paths.contains(&Path::Rotation) {
        return None;
    }
    // Certified within 4 times the node's tolerance at most (a share of a long chain it need
    // not fit), refined to a quarter of that.
    let g = requantized(&n, 4.0 * n.tolerance)?;
    if !taken.offer(g, &n) {
        return None;
    }
    let said = |p: Path| kept.iter().any(|k| k.paths.contains(&p));
    let rest: Vec<Path> = [Path::Translation, Path::Scale]
        .into_iter()
        .filter(|&p| ch.channel(p).is_some() && !taken.paths.contains(&p) && !said(p))
        .collect();
    if !rest.is_empty() {
        kept.push(n.kept(&rest, KeptReason::BesideRounded));
    }
    taken.rekeyed(&n)
}

/// Re-keys one node within `share` of the tolerance (in scene units): returns its new keys,
/// `None` when no group of its channels would gain (the input's own keys are then kept: they
/// play exactly as they do). What stays goes into `kept` with the reason.
pub(super) fn rekey_node(
    job: NodeJob,
    (node, ch): (usize, &NodeChannels),
    share: f64,
    kept: &mut Vec<Kept>,
) -> Option<Rekeyed> {
    let (n, mut taken) = Node::with_still(job, (node, ch), share, kept);
    let mut moving: Vec<Path> = [Path::Translation, Path::Rotation]
        .into_iter()
        .filter(|&p| {
            n.ch.channel(p)
                .is_some_and(|(_, s, _)| s != Sampling::Step && !taken.paths.contains(&p))
        })
        .collect();
    // Rotation keys off unit length, played as stored (three.js draws `n^2 R p + (1 - n^2) p`),
    // move points by more than new keys could follow: they stay, exactly (they then add
    // nothing, played alike in both files).
    let excess = off_unit_excess(&n);
    if moving.contains(&Path::Rotation) && excess > OFF_UNIT_SHARE * n.tolerance {
        moving.retain(|&p| p != Path::Rotation);
        kept.push(n.kept(
            &[Path::Rotation],
            KeptReason::OffUnit {
                excess,
                tolerance: n.tolerance,
            },
        ));
    }
    // Blender plays a LINEAR rotation's own keys by nlerp: keeping them costs what that departs
    // from the input's slerp. Beyond half of what is left, they are re-keyed whatever the bytes;
    // else every plan is placed within what is left beside it.
    let left = n.tolerance - taken.certified;
    let nlerped = if moving.contains(&Path::Rotation) {
        nlerp_departure(&n, left)
    } else {
        0.0
    };
    if nlerped > 0.5 * left && for_blender(&n, &moving, nlerped, &mut taken, kept) {
        return taken.rekeyed(&n);
    }
    take_moving(&n, &moving, (left - nlerped, &mut taken), kept);
    if !taken.paths.contains(&Path::Rotation) {
        taken.add_error(nlerped);
    }
    taken.rekeyed(&n)
}

/// Rotation keys whose length moves points by more than this fraction of the node's tolerance
/// (played as stored) stay as they are.
const OFF_UNIT_SHARE: f64 = 0.5;

/// How far a player that slerps the node's own LINEAR rotation keys as stored (not normalized)
/// may put a point from their unit rotations, at the farthest corner
/// ([`crate::bound::slerp_excess`]); 0 for other rotations.
fn off_unit_excess(n: &Node) -> f64 {
    let Some((_, Sampling::Linear, _, v)) = n.ch.rotation.as_ref() else {
        return 0.0;
    };
    let worst = v
        .windows(2)
        .map(|w| crate::bound::slerp_excess(glam::DVec4::from(w[0]), glam::DVec4::from(w[1])))
        .fold(0.0, f64::max);
    worst * reach(&n.rotation_points)
}

/// How far Blender's nlerp of the node's own LINEAR rotation keys departs from their slerp at
/// the corners (0 for other players or rotations), certified, refined down to a hundredth of
/// `room`.
fn nlerp_departure(n: &Node, room: f64) -> f64 {
    let (_, Some(rot)) = n.ch.tracks() else {
        return 0.0;
    };
    if n.job.opts.player != Player::Blender || rot.sampling != Sampling::Linear {
        return 0.0;
    }
    let (start, end) = (rot.times[0], rot.times[rot.times.len() - 1]);
    let rest = crate::measure::channels::rest(n.job.graph, n.node);
    let path = |l| channel_path(None, Some(&rot), rest, l, (start, end));
    let (slerp, nlerp) = (path(LinearRotation::Slerp), path(LinearRotation::Nlerp));
    crate::bound::certify(&slerp, &nlerp, start, end, &n.rotation_points, 0.01 * room).bound
}

/// New keys for a rotation whose own keys Blender plays too far off, taken whatever the
/// bytes: for it and a moving translation together, or for it alone (the translation's keys
/// kept, then placed alone within what the rotation leaves), whichever writes fewer bytes;
/// any number of keys. Returns whether keys were taken.
fn for_blender(
    n: &Node,
    moving: &[Path],
    departure: f64,
    taken: &mut Taken,
    kept: &mut Vec<Kept>,
) -> bool {
    let left = n.tolerance - taken.certified;
    let mut said = Vec::new();
    // Bytes enough that placement stops only at the most keys a channel may have.
    let any = 100 * MAX_KEYS;
    let mut place =
        |paths: &[Path]| placed(n, paths, (left, any, Interpolation::Linear), &mut said);
    let mut tries = vec![place(moving)];
    if moving.len() == 2 {
        tries.push(place(&[Path::Rotation]));
    }
    let Some(g) = tries
        .into_iter()
        .filter_map(|t| t.ok().flatten())
        .min_by_key(|g| g.bytes_after)
    else {
        return false;
    };
    kept.push(n.kept(
        &[Path::Rotation],
        KeptReason::BlenderForced { departure, left },
    ));
    taken.force(g, n.ch);
    // A translation left as it is, placed alone within what the rotation leaves.
    if moving.contains(&Path::Translation) && !taken.paths.contains(&Path::Translation) {
        let paths = [Path::Translation];
        let (left, freed) = (n.tolerance - taken.certified, taken.freed(n, &paths, None));
        match placed(n, &paths, (left, freed, Interpolation::Linear), kept) {
            Ok(Some(g)) => {
                if !taken.offer(g, n) {
                    kept.push(n.kept(&paths, KeptReason::NotSmaller));
                }
            }
            Ok(None) => {}
            Err(e) => kept.push(n.kept(&paths, KeptReason::Unplaceable(e))),
        }
    }
    true
}
