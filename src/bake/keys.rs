//! Adaptive key placement with a certified error bound.
//!
//! The deviation between the exact and the played motion at a point `y` of the driven frame
//! is `|(R1 - R2) y + (d1 - d2)|`, convex in `y`; its maximum over a mesh is at most its
//! maximum over the 8 corners of a box around the mesh (docs/bound.md). Keys are placed
//! greedily, each segment as long as it can be while its sampled error stays under a margin
//! of the tolerance; then every segment's certified bound over all of its times
//! ([`crate::bound::certify`]) is computed against the keys as stored (f32 times and values),
//! and any segment whose bound exceeds the tolerance is split where the bound is largest
//! until all pass. No key is dropped without that recheck.

use glam::{DMat3, DQuat, DVec3, DVec4};

use super::offcurve;
use super::player::{
    play_segment, played_path, Interpolation, Player, Rotations, SegmentPlay, StoredKey,
};
use crate::bound::{certify_deciding, slerp_excess, Certified, RigidPath, TIGHT};
use crate::math::dual_quat::quat_to_vec4;
use crate::motion::Side;

/// What keys are placed for: a reference motion over its domain (the exact rational motion,
/// or an animation as a glTF player draws it), and how cubic tangents are taken from it.
#[derive(Clone, Copy)]
pub struct Reference<'a> {
    /// The motion.
    pub path: &'a dyn RigidPath,
    /// Its time domain.
    pub domain: (f64, f64),
    /// How CUBICSPLINE tangents are taken.
    pub tangents: Tangents,
    /// Where keys may go, increasing, from the domain's start to its end (a LINEAR
    /// animation's own key times, where LINEAR keys meet it exactly); empty: anywhere.
    pub candidates: &'a [f64],
}

/// How CUBICSPLINE tangents are taken from a reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tangents {
    /// The one-sided time derivatives at the key (a smooth reference).
    Derivative,
    /// The slope of the secant over `t - h` to `t + h` (a reference that is only C0 at its
    /// own keys, such as a LINEAR animation): fitted, not a derivative.
    Secant(f64),
}

/// Samples per segment during placement.
const SEARCH_SAMPLES: usize = 24;
/// The same at candidates, where the samples include every input key (a LINEAR input's
/// kinks, where the deviation is largest): the sampled error is close to the bound.
const CANDIDATE_MARGIN: f64 = 0.97;
/// Even samples per piece between candidates, besides the candidates themselves: LINEAR keys
/// deviate from LINEAR input most at its keys, nearly, and smoothly between them. Placement
/// only aims (the final check certifies): on the benchmark's inputs 1 per piece and 4 per
/// segment at most place the same keys as 6 and 24, in 0.8 of the time.
const PIECE_SAMPLES: usize = 1;
/// And at most over a segment that spans candidates.
const SPAN_SAMPLES: usize = 4;
/// How much wider than the tolerance the segments of the straddled LINEAR placements are
/// placed (straddling halves a segment's deviation at best): first the middle one, then the
/// wider where the final check is predicted to split few of its keys ([`FEW_SPLITS`]), else
/// the narrower. On the paper's motions the best is 1.9, on the long input's faster ones (a
/// rotation placed alone) 1.7 and 1.5.
const SHIFT_WIDEN: Widths = Widths {
    middle: 1.7,
    wider: 1.9,
    narrower: 1.5,
};
/// The same with 16-bit rotations, whose rounding leaves straddling less room.
const SHIFT_WIDEN_SHORT: Widths = Widths {
    middle: 1.5,
    wider: 1.7,
    narrower: 1.3,
};

/// Where the final check adds at most this fraction of a straddled placement's keys, a wider
/// one is tried next, else a narrower one: straddled keys that fail the check are split, and
/// wider segments fail it more.
const FEW_SPLITS: f64 = 0.02;

/// How one straddled placement went.
enum Attempt {
    /// These keys, straddled, and how many the final check is predicted to leave.
    Moved(Vec<StoredKey>, usize),
    /// More keys than are worth placing (before the final check).
    TooMany(KeyError),
    /// Under four keys: a motion that is nearly straight, placed plainly.
    Straight,
    /// No placement.
    Failed,
}

/// The widths a straddled placement tries.
#[derive(Clone, Copy)]
struct Widths {
    middle: f64,
    wider: f64,
    narrower: f64,
}

/// Halvings of the gap between two candidates where a segment may end between them.
const REFINE_HALVINGS: usize = 4;
/// Placement aims at this fraction of the tolerance, so that the final check rarely splits.
const MARGIN: f64 = 0.9;
/// Consecutive rotation keys keep a dot product of at least this (segments below 180 deg).
pub(super) const MIN_DOT: f64 = 0.05;

/// Why keys could not be placed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyError {
    /// The tolerance is finer than what f32 keys can hold there: two keys would round to one
    /// f32 time, or the translation's f32 spacing is coarser than the tolerance.
    #[error(
        "the tolerance {tolerance:.3e} cannot be met near t = {time:.6} s with f32 keys: \
         there f32 times are {time_spacing:.1e} s apart and f32 translations (magnitude \
         {magnitude:.3e}) {value_spacing:.1e} apart; a larger tolerance is needed"
    )]
    TimeResolution {
        /// Where.
        time: f64,
        /// The tolerance asked for (in the frame of the driven node).
        tolerance: f64,
        /// The spacing of f32 values at that time.
        time_spacing: f64,
        /// The largest translation component there.
        magnitude: f64,
        /// The spacing of f32 values at that magnitude.
        value_spacing: f64,
    },
    /// More keys than the limit.
    #[error("more than {0} keys would be needed for one channel (a larger tolerance is needed)")]
    TooMany(usize),
    /// CUBICSPLINE rotation tangents (per second) that 16-bit components cannot hold.
    #[error(
        "16-bit rotations hold CUBICSPLINE tangents in [-1, 1] per second; this rotation's \
         tangents reach {rate:.2} (it turns faster than 2 radians a second)"
    )]
    ShortTangents {
        /// The largest tangent component found.
        rate: f64,
    },
    /// 16-bit rotations round too coarsely for the tolerance.
    #[error(
        "16-bit rotations turn points up to {reach:.3e} from the origin by up to {rounding:.1e} \
         through their rounding alone, too much for the tolerance {tolerance:.3e} here; use \
         float rotations or a larger tolerance"
    )]
    ShortRotations {
        /// The tolerance (in the frame of the driven node).
        tolerance: f64,
        /// The farthest corner's distance from the origin.
        reach: f64,
        /// What the rounding of one key can move it.
        rounding: f64,
    },
}

/// The largest number of keys per channel.
pub const MAX_KEYS: usize = 5_000_000;

/// What to place keys for.
#[derive(Clone, Copy, Debug)]
pub struct KeyJob<'a> {
    /// The corner points (in the frame the pose acts on) at which the deviation is measured.
    pub corners: &'a [DVec3],
    /// The tolerance in that frame.
    pub tolerance: f64,
    /// Sampler interpolation.
    pub interpolation: Interpolation,
    /// Whose playback.
    pub player: Player,
    /// How rotations are stored.
    pub rotations: Rotations,
    /// The most keys worth placing (at most [`MAX_KEYS`]): beyond, placement stops with
    /// [`KeyError::TooMany`] before the final check.
    pub most: usize,
    /// Whether the keys' translations are written (a re-keyed node whose translation is not
    /// animated writes only rotations, so its keys' translations must stay the reference's).
    pub writes_translation: bool,
    /// With 16-bit rotations, each component rounded to the nearest integer rather than the
    /// best of the 16 roundings ([`short_rotation`]): on some keys (a bone's, small turns off
    /// the identity) the bound over a whole placement is the smaller for it.
    pub nearest: bool,
    /// LINEAR keys for a reference with candidates: placed off the curve over continuous time
    /// as well as at the candidates, straddled, and the fewer taken ([`place_keys`]). The
    /// off-curve placement samples every trial segment densely: most of a placement's time.
    pub off_curve: bool,
}

/// Placed keys and their error.
#[derive(Clone, Debug, PartialEq)]
pub struct Keys {
    /// The keys, as stored.
    pub keys: Vec<StoredKey>,
    /// The largest deviation sampled in the final check (frame of the driven node).
    pub max_error: f64,
    /// Where it was sampled.
    pub max_error_time: f64,
    /// The certified bound over every time (frame of the driven node).
    pub certified_error: f64,
    /// Near where the bound is largest.
    pub certified_error_time: f64,
}

/// Segments whose certified bound is below this fraction of the tolerance are not refined
/// further (their bound holds; it need not be tight).
const CERTIFY_FLOOR: f64 = 0.25;

/// The certified bound on one segment, against the keys as stored (their departure from unit
/// norm included, [`crate::bound::RigidPath::norm_excess`]).
fn certified(exact: &dyn RigidPath, job: &KeyJob, k0: &StoredKey, k1: &StoredKey) -> Certified {
    let played = played_path(k0, k1, job.interpolation, job.player);
    // Refined until it decides the check against the tolerance where halving can.
    certify_deciding(
        exact,
        &played,
        (k0.time, k1.time),
        job.corners,
        (CERTIFY_FLOOR * job.tolerance, TIGHT),
        job.tolerance,
    )
}

/// How far the 16-bit rounding of a key ([`short_rotation`], [`nearest_short`]) can move a
/// point at distance `reach` from the origin, as a player that builds its matrix from the key
/// as stored draws it. Rounded to nearest, the key is off by `d` with `|d| <= 2 / 65534`, its radial part
/// `d_r` and the rest `d_p`; its norm `n` has `n^2 - 1 = 2 d_r + |d|^2`. The point moves by at
/// most the chord of the turn, `2 (|d_p| / n) reach <= (2 |d_p| + 4 |d|^2) reach`, plus what
/// the norm does, `2 |n^2 - 1| reach <= (4 |d_r| + 2 |d|^2) reach` ([`slerp_excess`]), in all
/// at most `(2 sqrt(5) |d| + 6 |d|^2) reach`; the rounding chosen moves it no more than that.
pub fn short_rounding(reach: f64) -> f64 {
    let d = 2.0 / 65534.0;
    (2.0 * 5f64.sqrt() * d + 6.0 * d * d) * reach
}

/// The normalized 16-bit rounding of a unit quaternion that moves points least, of the 16
/// ways to round its components down or up: a point at distance `r` moves by the chord of the
/// turn between the rounded rotation and the exact one, `2 sin(a / 2) r`, plus `2 |n^2 - 1| r`
/// for a player that does not normalize the rounded key of norm `n` ([`short_rounding`]).
fn short_rotation(q: DVec4) -> DVec4 {
    let s = 32767.0;
    let v = q.to_array().map(|x| x * s);
    let mut best = (f64::INFINITY, q);
    for m in 0..16u32 {
        let c: [f64; 4] = std::array::from_fn(|i| {
            let x = if m & (1 << i) == 0 {
                v[i].floor()
            } else {
                v[i].ceil()
            };
            x.clamp(-s, s)
        });
        let r = DVec4::from_array(c) / s;
        let n = r.length();
        let d = (r.dot(q) / n).min(1.0);
        let off = 2.0 * (1.0 - d * d).max(0.0).sqrt() + 2.0 * (n * n - 1.0).abs();
        if off < best.0 {
            best = (off, r);
        }
    }
    best.1
}

/// The spacing of f32 numbers near `x`.
fn f32_spacing(x: f64) -> f64 {
    #[allow(clippy::cast_possible_truncation)]
    let v = x.abs() as f32;
    f64::from(f32::from_bits(v.to_bits() + 1) - v)
}

fn resolution_error(r: &Reference, job: &KeyJob, time: f64) -> KeyError {
    let tolerance = job.tolerance;
    if job.rotations == Rotations::Short {
        let reach = job.corners.iter().map(|y| y.length()).fold(0.0, f64::max);
        return KeyError::ShortRotations {
            tolerance,
            reach,
            rounding: short_rounding(reach),
        };
    }
    let (a, b) = r.domain;
    let magnitude = r
        .path
        .state(time.clamp(a, b), Side::After)
        .translation
        .abs()
        .max_element();
    KeyError::TimeResolution {
        time,
        tolerance,
        time_spacing: f32_spacing(time),
        magnitude,
        value_spacing: f32_spacing(magnitude),
    }
}

fn f32_of(x: f64) -> f64 {
    #[allow(clippy::cast_possible_truncation)]
    let v = x as f32;
    f64::from(v)
}

pub(super) fn f32_vec3(v: DVec3) -> DVec3 {
    DVec3::new(f32_of(v.x), f32_of(v.y), f32_of(v.z))
}

fn f32_vec4(v: DVec4) -> DVec4 {
    DVec4::new(f32_of(v.x), f32_of(v.y), f32_of(v.z), f32_of(v.w))
}

/// The quaternion derivative `q' = (0, w) q / 2` of a state, component-wise.
fn rotation_rate(state: &crate::bound::RigidState) -> DVec4 {
    let w = state.angular_velocity;
    quat_to_vec4(DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * state.rotation) * 0.5
}

/// A key's rotation as it is stored.
pub(super) fn stored_rotation(job: &KeyJob, q: DVec4) -> DVec4 {
    match job.rotations {
        Rotations::Float => f32_vec4(q),
        Rotations::Short if job.nearest => nearest_short(q),
        Rotations::Short => short_rotation(q),
    }
}

/// A CUBICSPLINE rotation tangent as it is stored: f32, or with 16-bit rotations each component
/// rounded to the nearest integer step and held in `[-1, 1]` (placement refuses rotations
/// whose tangents leave it: [`KeyError::ShortTangents`]).
fn stored_tangent(job: &KeyJob, v: DVec4) -> DVec4 {
    match job.rotations {
        Rotations::Float => f32_vec4(v),
        Rotations::Short => nearest_short(v),
    }
}

/// The 16-bit rounding of a unit quaternion to the nearest integers (the rounding that
/// [`short_rounding`] bounds).
fn nearest_short(q: DVec4) -> DVec4 {
    let s = 32767.0;
    DVec4::from_array(q.to_array().map(|x| (x * s).round().clamp(-s, s))) / s
}

/// A key's translation as it is stored; one that is not written (a rotation placed alone)
/// plays the reference's own, exactly.
fn stored_translation(job: &KeyJob, v: DVec3) -> DVec3 {
    if job.writes_translation {
        f32_vec3(v)
    } else {
        v
    }
}

/// The key at time `t` as it would be stored, with its rotation's sign chosen to continue
/// `prev` (and tangents of the same sign).
pub fn make_key(r: &Reference, job: &KeyJob, t: f64, prev: Option<DVec4>) -> StoredKey {
    // The value is the reference at the time as stored.
    let (a, b) = r.domain;
    let t = f32_of(t).clamp(a, b);
    if job.interpolation == Interpolation::Linear {
        // LINEAR keys have no tangents: the pose alone.
        let (rotation, translation) = r.path.pose(t, Side::Before);
        let mut q = quat_to_vec4(rotation);
        if prev.is_some_and(|p| p.dot(q) < 0.0) {
            q = -q;
        }
        return StoredKey {
            time: f32_of(t),
            translation: stored_translation(job, translation),
            rotation: stored_rotation(job, q),
            in_tangent: (DVec3::ZERO, DVec4::ZERO),
            out_tangent: (DVec3::ZERO, DVec4::ZERO),
        };
    }
    let before = r.path.state(t, Side::Before);
    let after = r.path.state(t, Side::After);
    let mut q = quat_to_vec4(before.rotation);
    let mut sign = 1.0;
    if let Some(p) = prev
        && p.dot(q) < 0.0
    {
        sign = -1.0;
        q = -q;
    }
    let (tin, tout) = match r.tangents {
        Tangents::Derivative => (
            (before.velocity, rotation_rate(&before) * sign),
            (after.velocity, rotation_rate(&after) * sign),
        ),
        Tangents::Secant(h) => {
            let (t0, t1) = ((t - h).max(a), (t + h).min(b));
            let (s0, s1) = (
                r.path.state(t0, Side::After),
                r.path.state(t1, Side::Before),
            );
            let (mut q0, mut q1) = (quat_to_vec4(s0.rotation), quat_to_vec4(s1.rotation));
            if q0.dot(q) < 0.0 {
                q0 = -q0;
            }
            if q1.dot(q) < 0.0 {
                q1 = -q1;
            }
            let dt = (t1 - t0).max(f64::MIN_POSITIVE);
            let tr = (s1.translation - s0.translation) / dt;
            let rot = (q1 - q0) / dt;
            // Tangent to the unit sphere at the key's value.
            let rot = rot - q * q.dot(rot);
            ((tr, rot), (tr, rot))
        }
    };
    StoredKey {
        time: f32_of(t),
        translation: stored_translation(job, before.translation),
        rotation: stored_rotation(job, q),
        in_tangent: (f32_vec3(tin.0), stored_tangent(job, tin.1)),
        out_tangent: (f32_vec3(tout.0), stored_tangent(job, tout.1)),
    }
}

/// The largest deviation over the corners between the exact motion and the played segment,
/// over `samples` interior times (and the ends), with the time where it is largest.
pub fn segment_error(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    k1: &StoredKey,
    samples: usize,
) -> (f64, f64) {
    let times =
        (0..=samples).map(|j| k0.time + (k1.time - k0.time) * (j as f64) / (samples as f64));
    error_at(r, job, k0, k1, times)
}

/// The largest deviation over the corners between the exact motion and the played segment
/// at `times`, with the time where it is largest.
fn error_at(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    k1: &StoredKey,
    times: impl Iterator<Item = f64>,
) -> (f64, f64) {
    let excess = norm_excess(job, k0, k1);
    let (worst, t) = squared_error_at(r, job, k0, k1, times, f64::INFINITY);
    (worst.sqrt() + excess, t)
}

/// Whether the deviation over the corners between the exact motion and the played segment
/// stays within `limit` at `times` ([`error_at`]), stopping at the first time beyond.
fn within_at(
    r: &Reference,
    job: &KeyJob,
    (k0, k1): (&StoredKey, &StoredKey),
    times: impl Iterator<Item = f64>,
    limit: f64,
) -> bool {
    let room = limit - norm_excess(job, k0, k1);
    room >= 0.0 && squared_error_at(r, job, k0, k1, times, room * room).0 <= room * room
}

/// What 16-bit keys' departure from unit norm adds to a segment's deviation where a player
/// slerps them as stored: they lie off it by up to about 1e-4, and the final check adds that
/// (`norm_excess`), so placement counts it too. Float keys' excess is at rounding level.
pub(super) fn norm_excess(job: &KeyJob, k0: &StoredKey, k1: &StoredKey) -> f64 {
    if job.rotations == Rotations::Short && job.player == Player::Gltf {
        let far = job.corners.iter().map(|c| c.length()).fold(0.0, f64::max);
        slerp_excess(k0.rotation, k1.rotation) * far
    } else {
        0.0
    }
}

/// The largest squared deviation over the corners at `times` and the time where it is, or
/// the first one beyond `stop` (squared) and its time.
fn squared_error_at(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    k1: &StoredKey,
    times: impl Iterator<Item = f64>,
    stop: f64,
) -> (f64, f64) {
    let mut worst = (0.0f64, k0.time);
    let play = SegmentPlay::new(k0, k1, job.interpolation, job.player);
    for t in times {
        let (exact_rotation, exact_translation) = r.path.pose(t, Side::After);
        let (tr, rot) = play.at(t);
        // The deviation of the corner `c` is `(R_exact - R_played) c + (d_exact - d_played)`.
        let m = DMat3::from_quat(exact_rotation) - DMat3::from_quat(rot);
        let d = exact_translation - tr;
        for &c in job.corners {
            // Squared, as lengths compare the same way: one square root at the end.
            let e = (m * c + d).length_squared();
            if e > worst.0 || e.is_nan() {
                worst = (if e.is_nan() { f64::INFINITY } else { e }, t);
            }
        }
        if worst.0 > stop {
            break;
        }
    }
    worst
}

fn feasible(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    t: f64,
    samples: usize,
    limit: f64,
) -> Option<StoredKey> {
    let k1 = make_key(r, job, t, Some(k0.rotation));
    if k1.time <= k0.time || k0.rotation.dot(k1.rotation) < MIN_DOT {
        return None;
    }
    (segment_error(r, job, k0, &k1, samples).0 <= limit).then_some(k1)
}

/// Whether a key at `candidates[j]` after `k0` (at `candidates[i]`) keeps the segment within
/// `limit`, sampled at the candidates between them and at `SEARCH_SAMPLES` even times.
fn feasible_at(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    (i, j): (usize, usize),
    limit: f64,
) -> Option<StoredKey> {
    feasible_after(r, job, k0, (i, j), r.candidates[j], limit)
}

/// Whether a key at `t` after `k0` (at `candidates[i]`, with the candidates before `j`
/// inside) keeps the segment within `limit`.
fn feasible_after(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    (i, j): (usize, usize),
    t: f64,
    limit: f64,
) -> Option<StoredKey> {
    let c = r.candidates;
    let k1 = make_key(r, job, t, Some(k0.rotation));
    if k1.time <= k0.time || k0.rotation.dot(k1.rotation) < MIN_DOT {
        return None;
    }
    let (t0, t1) = (k0.time, k1.time);
    // Between candidates the deviation is smooth: a few samples for each piece spanned.
    let samples = (PIECE_SAMPLES * (j - i)).clamp(PIECE_SAMPLES, SPAN_SAMPLES);
    let even = (0..=samples).map(|m| t0 + (t1 - t0) * (m as f64) / (samples as f64));
    // Blender's nlerp meets slerp at a segment's ends and middle and departs from it most near
    // a fifth and four fifths of the way.
    let nlerp: &[f64] = match job.player {
        Player::Blender => &[0.21, 0.79],
        Player::Gltf => &[],
    };
    let times = c[i + 1..j]
        .iter()
        .copied()
        .chain(even)
        .chain(nlerp.iter().map(|u| t0 + (t1 - t0) * u));
    within_at(r, job, (k0, &k1), times, limit).then_some(k1)
}

/// Keys placed only at the reference's candidates: each segment as long as it can be with its
/// sampled error within `limit`, its number of candidates found by doubling and then halving,
/// and its end refined into the gap to the next candidate.
fn greedy_at_candidates(
    r: &Reference,
    job: &KeyJob,
    limit: f64,
) -> Result<Vec<StoredKey>, KeyError> {
    let c = r.candidates;
    let n = c.len();
    let mut keys = vec![make_key(r, job, c[0], None)];
    let (mut i, mut step) = (0, 1);
    while i + 1 < n {
        let k0 = *keys.last().expect("at least one key");
        let mut good: Option<(usize, StoredKey)> = None;
        let mut bad = None;
        let mut j = (i + step).min(n - 1);
        loop {
            if let Some(k) = feasible_at(r, job, &k0, (i, j), limit) {
                good = Some((j, k));
                if j == n - 1 {
                    break;
                }
                j = (i + 2 * (j - i)).min(n - 1);
            } else {
                bad = Some(j);
                break;
            }
        }
        if let Some(mut hi) = bad {
            let mut lo = good.as_ref().map_or(i, |g| g.0);
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                match feasible_at(r, job, &k0, (i, mid), limit) {
                    Some(k) => {
                        good = Some((mid, k));
                        lo = mid;
                    }
                    None => hi = mid,
                }
            }
        }
        // Not even the next candidate (Blender's nlerp over a long piece, 16-bit rounding): a
        // key between, as far as bisection finds one, the next segment starting from it; else
        // the next candidate's key all the same (the final check splits).
        if good.is_none()
            && let Some(k) = into_gap(r, job, &k0, i, limit)
        {
            keys.push(k);
            if keys.len() > job.most.min(MAX_KEYS) {
                return Err(KeyError::TooMany(job.most.min(MAX_KEYS)));
            }
            step = 1;
            continue;
        }
        let (j, mut k) =
            good.unwrap_or_else(|| (i + 1, make_key(r, job, c[i + 1], Some(k0.rotation))));
        // Where the segment spans several candidates, it may end between two: a few halvings
        // of the gap to the next one.
        if j + 1 < n {
            let (mut lo, mut hi) = (c[j], c[j + 1]);
            for _ in 0..REFINE_HALVINGS {
                let mid = 0.5 * (lo + hi);
                if f32_of(mid) >= c[j + 1] || f32_of(mid) <= c[j] {
                    break; // candidates closer than f32 can split
                }
                match feasible_after(r, job, &k0, (i, j + 1), mid, limit) {
                    Some(x) => {
                        k = x;
                        lo = mid;
                    }
                    None => hi = mid,
                }
            }
        }
        if k.time <= k0.time {
            return Err(resolution_error(r, job, c[i + 1]));
        }
        step = j - i;
        keys.push(k);
        i = j;
        if keys.len() > job.most.min(MAX_KEYS) {
            return Err(KeyError::TooMany(job.most.min(MAX_KEYS)));
        }
    }
    Ok(keys)
}

/// The farthest key before `candidates[i + 1]` after `k0` that keeps the segment within
/// `limit`, by bisection down to a thousandth of the gap (`None` where none is found, or
/// where f32 times cannot tell it from `k0`).
fn into_gap(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    i: usize,
    limit: f64,
) -> Option<StoredKey> {
    let (t0, end) = (k0.time, r.candidates[i + 1]);
    let (mut lo, mut hi) = (t0, end);
    let mut good = None;
    while hi - lo > 1e-3 * (end - t0) {
        let mid = 0.5 * (lo + hi);
        match feasible_after(r, job, k0, (i, i + 1), mid, limit) {
            Some(k) => {
                lo = mid;
                good = Some(k);
            }
            None => hi = mid,
        }
    }
    good.filter(|k| k.time > t0 && f32_of(k.time) < end)
}

/// Keys for a reference with candidates ([`place_keys`]): CUBICSPLINE keys at the candidates
/// ([`greedy_at_candidates`]); LINEAR keys at the candidates and straddled
/// ([`straddled_at_candidates`]), or off the curve over continuous time ([`off_curve`], each
/// trial segment sampled at the candidates inside it as well), whichever has fewer keys; the
/// straddled ones alone where the job asks for no placement off the curve
/// ([`KeyJob::off_curve`]). Each placement is certified against the keys as stored.
fn place_at_candidates(r: &Reference, job: &KeyJob) -> Result<Keys, KeyError> {
    if job.interpolation != Interpolation::Linear {
        return plain_at_candidates(r, job);
    }
    let on = straddled_at_candidates(r, job);
    if !job.off_curve {
        return on;
    }
    // Off the curve, only where it has fewer keys.
    let fewer = capped_below(job, on.as_ref().ok());
    let (_, end) = r.domain;
    let off =
        off_curve(r, &fewer, &[end], job.tolerance * MARGIN).and_then(|k| finish(r, &fewer, k));
    match (off, &on) {
        (Ok(off), Err(_)) => Ok(off),
        (Ok(off), Ok(k)) if off.keys.len() < k.keys.len() => Ok(off),
        _ => on,
    }
}

/// `job` with room for fewer keys than `best` (placed so far), or for as many as it has.
fn capped_below<'a>(job: &KeyJob<'a>, best: Option<&Keys>) -> KeyJob<'a> {
    KeyJob {
        most: best.map_or(job.most, |b| job.most.min(b.keys.len().saturating_sub(1))),
        ..*job
    }
}

/// Keys at the candidates, each segment as long as it stays within the tolerance, on the
/// reference.
fn plain_at_candidates(r: &Reference, job: &KeyJob) -> Result<Keys, KeyError> {
    greedy_at_candidates(r, job, job.tolerance * CANDIDATE_MARGIN).and_then(|k| finish(r, job, k))
}

/// LINEAR keys at the reference's candidates ([`greedy_at_candidates`], then [`finish`]):
/// placements are tried first whose segments are placed for a wider tolerance
/// ([`SHIFT_WIDEN`], or [`SHIFT_WIDEN_SHORT`] for 16-bit rotations: the middle width, then
/// the wider where the final check is predicted to split few keys ([`FEW_SPLITS`], by
/// [`failing`]), else the narrower) and whose keys are then moved off the
/// reference to straddle it ([`straddle`]); the one predicted to have fewer keys after the
/// final check is certified (the other where it fails). The plain placement (for the
/// tolerance itself, keys on the reference) is tried where none of those passes, where the
/// middle one has under four keys (a motion that is nearly straight), and with 16-bit
/// rotations. Where the middle and the wider placements' segments already need more keys than
/// are worth placing ([`KeyJob::most`]), narrower ones would need more: placement stops there.
/// The second placement stops once it has as many keys as the first is predicted to have.
/// Every placement kept is certified against the keys as stored.
fn straddled_at_candidates(r: &Reference, job: &KeyJob) -> Result<Keys, KeyError> {
    let capped = |best: Option<&Keys>| capped_below(job, best);
    let greedy = |job: &KeyJob, widen: f64| {
        greedy_at_candidates(r, job, job.tolerance * CANDIDATE_MARGIN * widen)
    };
    let plain = |job: &KeyJob| plain_at_candidates(r, job);
    let widens = match job.rotations {
        Rotations::Float => SHIFT_WIDEN,
        Rotations::Short => SHIFT_WIDEN_SHORT,
    };
    // Each straddled placement's keys before the final check, and how many keys it would
    // have after ([`failing`] predicts the splits: certifying is the costly part, so only
    // the placement predicted fewest is certified, the other where that one fails).
    let attempt = |widen: f64, fewest: Option<usize>| {
        let job = &KeyJob {
            most: fewest.map_or(job.most, |n| job.most.min(n.saturating_sub(1))),
            ..*job
        };
        match greedy(job, widen) {
            Err(e @ KeyError::TooMany(_)) => Attempt::TooMany(e),
            Err(_) => Attempt::Failed,
            Ok(keys) if keys.len() < 4 => Attempt::Straight,
            Ok(keys) => {
                let moved = straddle(r, job, keys);
                let n = moved.len() + failing(r, job, &moved);
                Attempt::Moved(moved, n)
            }
        }
    };
    let first = attempt(widens.middle, None);
    // The second width, and the most keys it may take to be predicted fewer.
    let (width, fewest) = match &first {
        // Narrower segments would need more keys still; wider ones may not.
        Attempt::TooMany(_) => (widens.wider, None),
        Attempt::Straight => (0.0, None),
        // Straddling that the final check barely splits may go wider; else narrower.
        Attempt::Moved(keys, n) if (n - keys.len()) as f64 <= FEW_SPLITS * keys.len() as f64 => {
            (widens.wider, Some(*n))
        }
        Attempt::Moved(_, n) => (widens.narrower, Some(*n)),
        Attempt::Failed => (widens.narrower, None),
    };
    let second = if width > 0.0 {
        attempt(width, fewest)
    } else {
        Attempt::Failed
    };
    if let (Attempt::TooMany(e), Attempt::TooMany(_) | Attempt::Failed) = (&first, &second) {
        return Err(e.clone());
    }
    let moved = |a: Attempt| match a {
        Attempt::Moved(keys, n) => Some((keys, n)),
        _ => None,
    };
    let mut tries: Vec<(Vec<StoredKey>, usize)> =
        [first, second].into_iter().filter_map(moved).collect();
    tries.sort_by_key(|m| m.1);
    let mut best = tries
        .into_iter()
        .find_map(|(keys, _)| finish(r, job, keys).ok());
    // The second width cut short by the first's prediction, where the first fails its check.
    if best.is_none() && fewest.is_some() {
        best = moved(attempt(width, None)).and_then(|(keys, _)| finish(r, job, keys).ok());
    }
    match best {
        // 16-bit rotations' rounding leaves straddling so little room that keys on the input
        // are sometimes fewer; so does Blender's nlerp, which a turn of the keys cannot even
        // out (Blender's spinner: 35 keys on the input, 56 straddled).
        Some(b) if job.rotations == Rotations::Short || job.player == Player::Blender => {
            Ok(plain(&capped(Some(&b))).unwrap_or(b))
        }
        Some(b) => Ok(b),
        None => plain(job),
    }
}

/// How many segments of `keys` deviate beyond the tolerance at the candidates inside them or
/// at [`SPAN_SAMPLES`] even times: the final check splits them (and, rarely, others).
fn failing(r: &Reference, job: &KeyJob, keys: &[StoredKey]) -> usize {
    keys.windows(2)
        .filter(|w| {
            let (t0, t1) = (w[0].time, w[1].time);
            let lo = r.candidates.partition_point(|&c| c <= t0);
            let hi = r.candidates.partition_point(|&c| c < t1);
            let even = (1..SPAN_SAMPLES).map(|j| t0 + (t1 - t0) * j as f64 / SPAN_SAMPLES as f64);
            let times = r.candidates[lo..hi.max(lo)].iter().copied().chain(even);
            !within_at(r, job, (&w[0], &w[1]), times, job.tolerance)
        })
        .count()
}

/// The centre of the box of the corners' deviations of the reference from the played segment
/// at its middle (the shift that best evens them out, nearly).
fn sag(r: &Reference, job: &KeyJob, k0: &StoredKey, k1: &StoredKey) -> DVec3 {
    let t = 0.5 * (k0.time + k1.time);
    let exact = r.path.state(t, Side::After);
    let (tr, rot) = play_segment(k0, k1, t, job.interpolation, job.player);
    let (lo, hi) = job
        .corners
        .iter()
        .map(|&c| exact.rotation * c + exact.translation - (rot * c + tr))
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), e| {
            (lo.min(e), hi.max(e))
        });
    if lo.is_finite() && hi.is_finite() {
        0.5 * (lo + hi)
    } else {
        DVec3::ZERO
    }
}

/// Half the turn from the played segment's rotation to the reference's at its middle (the
/// turn that, given to both keys, best evens the rotation's deviation out, nearly).
fn turn_sag(r: &Reference, job: &KeyJob, k0: &StoredKey, k1: &StoredKey) -> DQuat {
    let t = 0.5 * (k0.time + k1.time);
    let (exact, _) = r.path.pose(t, Side::After);
    let (_, rot) = play_segment(k0, k1, t, job.interpolation, job.player);
    let d = exact * rot.inverse();
    let d = if d.w < 0.0 { -d } else { d };
    DQuat::IDENTITY.slerp(d.normalize(), 0.5)
}

/// Keys of the reference moved off it to straddle it (for [`finish`] to check): a chord
/// between two points of a curve lies on one side of it, and moved by half its sag it
/// straddles it. Each key's rotation is turned by half the turn sag ([`turn_sag`]) of the
/// segments beside it, then, where the translation is written, moved by half their sag
/// ([`sag`]). A key that would then lie beyond the tolerance at its own time (16-bit rounding
/// adds to the move) is moved half as far, or not at all, so that splitting a segment next to
/// it can bring the segment within.
fn straddle(r: &Reference, job: &KeyJob, keys: Vec<StoredKey>) -> Vec<StoredKey> {
    let n = keys.len();
    // The segments on either side of key `i` (the one segment at an end).
    let beside = |i: usize| match i {
        0 => (0, 0),
        _ if i == n - 1 => (n - 2, n - 2),
        _ => (i - 1, i),
    };
    let turns: Vec<DQuat> = keys
        .windows(2)
        .map(|w| turn_sag(r, job, &w[0], &w[1]))
        .collect();
    let turn = |i: usize| {
        let (a, b) = beside(i);
        turns[a].slerp(turns[b], 0.5)
    };
    let turned = |k: &StoredKey, turn: DQuat| {
        let q = quat_to_vec4(turn * DQuat::from_vec4(k.rotation).normalize());
        // The sign the key had, which continues its neighbours'.
        let q = if q.dot(k.rotation) < 0.0 { -q } else { q };
        StoredKey {
            rotation: stored_rotation(job, q),
            ..*k
        }
    };
    let full: Vec<StoredKey> = keys
        .iter()
        .enumerate()
        .map(|(i, k)| turned(k, turn(i)))
        .collect();
    let sags: Vec<DVec3> = if job.writes_translation {
        full.windows(2).map(|w| sag(r, job, &w[0], &w[1])).collect()
    } else {
        vec![DVec3::ZERO; n - 1]
    };
    // Beyond the tolerance a key fails the check; with 16-bit rotations, whose rounding the
    // check adds near the key as well, a little within.
    let limit = match job.rotations {
        Rotations::Float => job.tolerance,
        Rotations::Short => job.tolerance * CANDIDATE_MARGIN,
    };
    keys.iter()
        .enumerate()
        .map(|(i, k)| {
            let (a, b) = beside(i);
            let sag = 0.5 * (sags[a] + sags[b]);
            for share in [1.0, 0.5] {
                let mut m = if share == 1.0 {
                    full[i]
                } else {
                    turned(k, DQuat::IDENTITY.slerp(turn(i), share))
                };
                if job.writes_translation {
                    m.translation = f32_vec3(k.translation + 0.5 * share * sag);
                }
                if key_deviation(r, job, &m) <= limit {
                    return m;
                }
            }
            *k
        })
        .collect()
}

/// How far a key as played lies from the reference at its own time, over the corners, with
/// what its departure from unit norm adds ([`norm_excess`]).
fn key_deviation(r: &Reference, job: &KeyJob, k: &StoredKey) -> f64 {
    let after = StoredKey {
        time: k.time + 1.0,
        ..*k
    };
    error_at(r, job, k, &after, std::iter::once(k.time)).0
}

/// Places keys on `[start, end]` with keys forced at `breaks` (times where the motion is
/// only C0 for linear playback, C0 or C1 for cubic), so that the played motion stays within
/// the tolerance at the corners.
pub fn place_keys(r: &Reference, job: &KeyJob, breaks: &[f64]) -> Result<Keys, KeyError> {
    if job.rotations == Rotations::Short && job.interpolation == Interpolation::Cubic {
        let rate = tangent_rate(r);
        if rate > SHORT_TANGENT {
            return Err(KeyError::ShortTangents { rate });
        }
    }
    if r.candidates.len() >= 2 {
        return place_at_candidates(r, job);
    }
    let (start, end) = r.domain;
    let limit = job.tolerance * MARGIN;
    let mut stops: Vec<f64> = breaks
        .iter()
        .copied()
        .filter(|&b| b > start && b < end)
        .collect();
    stops.push(end);
    if job.interpolation == Interpolation::Linear {
        let limit = job.tolerance * MARGIN;
        let keys = off_curve(r, job, &stops, limit)?;
        return finish(r, job, keys);
    }
    let mut keys = vec![make_key(r, job, start, None)];
    let mut step = (end - start) / 8.0;
    for &stop in &stops {
        loop {
            let k0 = *keys.last().expect("at least one key");
            let cur = k0.time;
            if f32_of(stop) <= cur {
                break;
            }
            if let Some(k) = feasible(r, job, &k0, stop, SEARCH_SAMPLES, limit) {
                keys.push(k);
                break;
            }
            // Grow the step while feasible, then bisect between the last good and first bad.
            let mut good: Option<(f64, StoredKey)> = None;
            let mut bad = stop;
            let mut h = step.min(stop - cur);
            loop {
                let t = cur + h;
                if t >= stop {
                    break;
                }
                match feasible(r, job, &k0, t, SEARCH_SAMPLES, limit) {
                    Some(k) => {
                        good = Some((t, k));
                        h *= 2.0;
                    }
                    None => {
                        bad = t;
                        break;
                    }
                }
            }
            let mut lo = good.as_ref().map_or(cur, |g| g.0);
            for _ in 0..40 {
                let mid = 0.5 * (lo + bad);
                if bad - lo <= 1e-4 * (bad - cur) {
                    break;
                }
                match feasible(r, job, &k0, mid, SEARCH_SAMPLES, limit) {
                    Some(k) => {
                        good = Some((mid, k));
                        lo = mid;
                    }
                    None => bad = mid,
                }
            }
            let Some((t, k)) = good else {
                return Err(resolution_error(r, job, cur));
            };
            step = t - cur;
            keys.push(k);
            if keys.len() > job.most.min(MAX_KEYS) {
                return Err(KeyError::TooMany(job.most.min(MAX_KEYS)));
            }
        }
    }
    // The last key sits exactly at the end.
    finish(r, job, keys)
}

/// LINEAR keys from the domain's start through each of `stops`, moved off the reference to
/// straddle it, each segment as long as its sampled deviation stays within `limit`
/// ([`offcurve::farthest`], the first trial as long as the segment before).
fn off_curve(
    r: &Reference,
    job: &KeyJob,
    stops: &[f64],
    limit: f64,
) -> Result<Vec<StoredKey>, KeyError> {
    let (start, end) = r.domain;
    let mut keys = vec![make_key(r, job, start, None)];
    let mut step = (end - start) / 8.0;
    for &stop in stops {
        loop {
            let k0 = *keys.last().expect("at least one key");
            if f32_of(stop) <= k0.time {
                break;
            }
            let Some(k) = offcurve::farthest(r, job, &k0, (stop, step), SEARCH_SAMPLES, limit)
            else {
                // From a key moved off the curve no segment may fit (its own deviation and what
                // 16-bit keys' norm adds leave no room): it goes back onto the curve, and the
                // placement goes on from there (the segment before it is certified by the
                // final check, and split where it is beyond).
                let n = keys.len();
                let back = (n >= 2).then(|| make_key(r, job, k0.time, Some(keys[n - 2].rotation)));
                match back {
                    Some(b) if b != k0 && b.time == k0.time => {
                        keys[n - 1] = b;
                        continue;
                    }
                    _ => return Err(resolution_error(r, job, k0.time)),
                }
            };
            // A segment cut short by its stop says little of the next one's length.
            if k.time < f32_of(stop) {
                step = k.time - k0.time;
            }
            keys.push(k);
            if keys.len() > job.most.min(MAX_KEYS) {
                return Err(KeyError::TooMany(job.most.min(MAX_KEYS)));
            }
        }
    }
    Ok(keys)
}

/// The largest rotation tangent component that 16-bit CUBICSPLINE keys are placed for (a
/// little below 1: tangents are found at samples, and the bound covers what is stored).
const SHORT_TANGENT: f64 = 0.95;

/// The largest component of the reference's rotation rate `q' = (0, w) q / 2`, at 64 samples
/// per second and at least 256 over its domain.
fn tangent_rate(r: &Reference) -> f64 {
    let (a, b) = r.domain;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = ((b - a) * 64.0).ceil().clamp(256.0, 1e6) as usize;
    (0..=n)
        .map(|i| a + (b - a) * i as f64 / n as f64)
        .flat_map(|t| [Side::Before, Side::After].map(|s| r.path.state(t, s)))
        .map(|s| rotation_rate(&s).abs().max_element())
        .fold(0.0, f64::max)
}

/// Keys at given times (the dense mode), checked like the adaptive ones but never split.
pub fn keys_at(r: &Reference, job: &KeyJob, times: &[f64]) -> Keys {
    let keys = stored_at(r, job, times);
    let c = keys
        .windows(2)
        .map(|w| certified(r.path, job, &w[0], &w[1]))
        .fold(none(keys[0].time), Certified::max);
    keys_of(keys, c)
}

/// The keys at `times` as stored.
fn stored_at(r: &Reference, job: &KeyJob, times: &[f64]) -> Vec<StoredKey> {
    let mut keys: Vec<StoredKey> = Vec::with_capacity(times.len());
    for &t in times {
        let prev = keys.last().map(|k| k.rotation);
        let k = make_key(r, job, t, prev);
        if keys.last().is_some_and(|p| p.time >= k.time) {
            continue; // Two frame times round to one f32 time: keep the first.
        }
        keys.push(k);
    }
    keys
}

/// [`keys_at`], with 16-bit rotations rounded both ways, each key's best of 16 and every
/// component to the nearest integer, the whole channel one way or the other: the keys whose
/// certified bound is the smaller (NaN, nothing certified, counted as beyond). A segment
/// whose two keys round alike both ways is certified once.
pub fn keys_at_closer(r: &Reference, job: &KeyJob, times: &[f64]) -> Keys {
    if job.rotations != Rotations::Short {
        return keys_at(r, job, times);
    }
    let best_job = KeyJob {
        nearest: false,
        ..*job
    };
    let near_job = KeyJob {
        nearest: true,
        ..*job
    };
    let best = stored_at(r, &best_job, times);
    let near = stored_at(r, &near_job, times);
    let first: Vec<Certified> = best
        .windows(2)
        .map(|w| certified(r.path, &best_job, &w[0], &w[1]))
        .collect();
    let second: Vec<Certified> = near
        .windows(2)
        .zip(best.windows(2))
        .zip(&first)
        .map(|((w, b), c)| {
            if w == b {
                *c
            } else {
                certified(r.path, &near_job, &w[0], &w[1])
            }
        })
        .collect();
    let fold = |c: Vec<Certified>, t: f64| c.into_iter().fold(none(t), Certified::max);
    let (first, second) = (fold(first, best[0].time), fold(second, near[0].time));
    let bound = |c: &Certified| {
        if c.bound.is_nan() {
            f64::INFINITY
        } else {
            c.bound
        }
    };
    if bound(&second) < bound(&first) {
        keys_of(near, second)
    } else {
        keys_of(best, first)
    }
}

fn none(t: f64) -> Certified {
    Certified {
        bound: 0.0,
        bound_time: t,
        sampled: 0.0,
        sampled_time: t,
    }
}

fn keys_of(keys: Vec<StoredKey>, c: Certified) -> Keys {
    Keys {
        keys,
        max_error: c.sampled,
        max_error_time: c.sampled_time,
        certified_error: c.bound,
        certified_error_time: c.bound_time,
    }
}

/// The final check of every segment against the stored keys, by the certified bound;
/// failing segments are split where their bound is largest until every one passes.
fn finish(r: &Reference, job: &KeyJob, mut keys: Vec<StoredKey>) -> Result<Keys, KeyError> {
    let mut i = 0;
    let mut worst = none(keys[0].time);
    while i + 1 < keys.len() {
        let c = certified(r.path, job, &keys[i], &keys[i + 1]);
        let ok_dot = keys[i].rotation.dot(keys[i + 1].rotation) >= MIN_DOT;
        if c.bound <= job.tolerance && ok_dot {
            worst = worst.max(c);
            i += 1;
            continue;
        }
        let t = c.bound_time;
        let split = if t > keys[i].time && t < keys[i + 1].time {
            t
        } else {
            0.5 * (keys[i].time + keys[i + 1].time)
        };
        let k = make_key(r, job, split, Some(keys[i].rotation));
        if k.time <= keys[i].time || k.time >= keys[i + 1].time {
            return Err(resolution_error(r, job, split));
        }
        keys.insert(i + 1, k);
        // Signs after the split continue from it.
        for j in i + 2..keys.len() {
            if keys[j - 1].rotation.dot(keys[j].rotation) < 0.0 {
                let k = &mut keys[j];
                k.rotation = -k.rotation;
                k.in_tangent.1 = -k.in_tangent.1;
                k.out_tangent.1 = -k.out_tangent.1;
            } else {
                break;
            }
        }
        if keys.len() > job.most.min(MAX_KEYS) {
            return Err(KeyError::TooMany(job.most.min(MAX_KEYS)));
        }
    }
    Ok(keys_of(keys, worst))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Where players that use a stored key as it is (not normalized) put `p`: three.js builds
    /// the matrix from it by `Matrix4.compose`'s formula, written out here; others apply
    /// `q p q*`.
    fn applied(q: DVec4, p: DVec3) -> [DVec3; 2] {
        let (x, y, z, w) = (q.x, q.y, q.z, q.w);
        let (x2, y2, z2) = (x + x, y + y, z + z);
        let (xx, xy, xz) = (x * x2, x * y2, x * z2);
        let (yy, yz, zz) = (y * y2, y * z2, z * z2);
        let (wx, wy, wz) = (w * x2, w * y2, w * z2);
        let compose = DVec3::new(
            (1.0 - (yy + zz)) * p.x + (xy - wz) * p.y + (xz + wy) * p.z,
            (xy + wz) * p.x + (1.0 - (xx + zz)) * p.y + (yz - wx) * p.z,
            (xz - wy) * p.x + (yz + wx) * p.y + (1.0 - (xx + yy)) * p.z,
        );
        let q = DQuat::from_xyzw(x, y, z, w);
        let v = q * DQuat::from_xyzw(p.x, p.y, p.z, 0.0) * q.conjugate();
        [compose, DVec3::new(v.x, v.y, v.z)]
    }

    /// three.js's `Quaternion.slerpFlat` of two stored keys, as its source writes it.
    fn three_slerp(q0: DVec4, q1: DVec4, t: f64) -> DVec4 {
        if t == 0.0 || q0 == q1 {
            return q0;
        }
        if t == 1.0 {
            return q1;
        }
        let (mut s, mut t) = (1.0 - t, t);
        let cos = q0.dot(q1);
        let dir = if cos >= 0.0 { 1.0 } else { -1.0 };
        let sqr_sin = 1.0 - cos * cos;
        if sqr_sin > f64::EPSILON {
            let sin = sqr_sin.sqrt();
            let len = sin.atan2(cos * dir);
            s = (s * len).sin() / sin;
            t = (t * len).sin() / sin;
        }
        let q = q0 * s + q1 * (t * dir);
        if s == 1.0 - t {
            q / q.length()
        } else {
            q
        }
    }

    proptest! {
        #[test]
        fn keys_off_unit_norm_play_within_their_stated_excess(
            axis in prop::array::uniform3(-1.0f64..1.0),
            angle in -3.2f64..3.2,
            step in 0.0f64..6.3,
            off0 in prop::array::uniform4(-1e-4f64..1e-4),
            off1 in prop::array::uniform4(-1e-4f64..1e-4),
            flip in any::<bool>(),
            p in prop::array::uniform3(-5.0f64..5.0),
            u in 0.0f64..1.0,
        ) {
            let axis = DVec3::from_array(axis);
            prop_assume!(axis.length() > 1e-3);
            let a = DQuat::from_axis_angle(axis.normalize(), angle);
            let b = DQuat::from_axis_angle(axis.normalize().any_orthonormal_vector(), step) * a;
            let b = if flip { -b } else { b };
            let q0 = DVec4::from(a) + DVec4::from_array(off0);
            let q1 = DVec4::from(b) + DVec4::from_array(off1);
            // What three.js draws (and a `q p q*` player), against the slerp of the normalized
            // keys on the short arc (glam's).
            let p = DVec3::from_array(p);
            let (a, b) = (DQuat::from_vec4(q0.normalize()), DQuat::from_vec4(q1.normalize()));
            let exact = a.slerp(b, u) * p;
            let bound = slerp_excess(q0, q1) * p.length();
            for drawn in applied(three_slerp(q0, q1, u), p) {
                let moved = (drawn - exact).length();
                prop_assert!(moved <= bound * (1.0 + 1e-6) + 1e-12, "{moved} > {bound}");
            }
        }

        #[test]
        fn short_rotations_are_16_bit_and_move_points_within_the_stated_rounding(
            axis in prop::array::uniform3(-1.0f64..1.0),
            angle in -3.2f64..3.2,
            p in prop::array::uniform3(-5.0f64..5.0),
        ) {
            let axis = DVec3::from_array(axis);
            prop_assume!(axis.length() > 1e-3);
            let q = DQuat::from_axis_angle(axis.normalize(), angle);
            let exact = DVec4::new(q.x, q.y, q.z, q.w);
            // Both roundings: the best of 16 and the nearest integers.
            for r in [short_rotation(exact), nearest_short(exact)] {
                for x in r.to_array() {
                    let i = x * 32767.0;
                    prop_assert!((i - i.round()).abs() < 1e-9 && i.abs() <= 32767.0, "{x}");
                }
                // What the messages state, measured on the point as a player applies the key.
                let p = DVec3::from_array(p);
                let stated = short_rounding(p.length());
                for drawn in applied(r, p) {
                    let moved = (drawn - q * p).length();
                    prop_assert!(moved <= stated * (1.0 + 1e-9) + 1e-15, "{moved} > {stated}");
                }
            }
        }
    }
}
