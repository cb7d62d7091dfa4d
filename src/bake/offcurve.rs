//! LINEAR keys off the curve: each key's value is moved off the reference so that the played
//! segments straddle it rather than lie on one side of it, and the segments are placed that
//! much longer.
//!
//! A chord between two points of a smooth curve lies on one side of it, off by its sag `s` in
//! the middle; the best line over the interval is the chord moved by `s / 2`, off by `s / 2`
//! at the middle and at both ends, so at one tolerance a segment can be `sqrt(2)` longer and
//! `1 / sqrt(2)` of the keys do (issue #27). The keys are shared by the segments beside them,
//! so the move is chosen as the keys are placed, each segment from its start key as already
//! moved:
//!
//! - a trial end key at time `t1` is first taken on the reference, and the segment from the
//!   start key (moved) to it is sampled; where the deviation over the corners is largest, at
//!   the fraction `u` of the segment, the reference differs from the played pose by a rigid
//!   motion (a turn and a shift, which is what the deviation at every corner is, nearly);
//! - the end key is moved by `1 / (1 + u)` of that turn and shift. Moving the end key by `b`
//!   moves the played segment by `u b` at `u`, so the deviation there becomes `w / (1 + u)`
//!   for a deviation `w`, as large as the end key's own (`b`): the segment's deviation is even
//!   between its inside and its end. In the steady state of a smooth curve (the start key moved
//!   by `a`, the chord's sag `s`, `u = 1/2`) the end key moves by `b = (2 s - a) / 3`, which is
//!   `a` where `a = s / 2`: the chord moved by half its sag, as above;
//! - the moved key's segment is sampled again (against the reference poses of the first
//!   sampling), and the trial passes where it is within the placement's limit;
//! - the keys at the domain's ends and at the motion's breaks (where it is only C0) stay on
//!   it: the animation starts and ends at the motion's own poses.
//!
//! In 1-D, with the error `e(u) = 4 s u (1 - u) - (1 - u) a - u b` of a segment with sag `s`
//! whose keys are moved by `a` and `b`, the rule gives `s <= 3/2 L + a/2` for a limit `L`: from
//! a key on the curve (`a = 0`, the first key) a segment of sag `1.5 L`, then `1.83 L`, `1.94 L`
//! and on toward `2 L`, twice the on-curve sag. In 3-D the turn and the shift differ from one
//! segment to the next; each trial is sampled with the start key as it is, so a start key moved
//! for the segment before it leaves the next segment shorter, never beyond the limit.
//!
//! Over continuous time (a bake), the longest trial within the limit is found by a search on
//! the segment's length that models its deviation as `a + c h^2` (the sag grows as the
//! square of the length) from its last two trials, bracketed and bisected where the model
//! leaves the bracket ([`farthest`]): about 3 trials a key instead of 15 by doubling and
//! bisection. Every key is certified afterwards against the keys as stored (the caller's final
//! check): what is placed here only aims.

use glam::{DMat3, DQuat, DVec3};

use super::keys::{make_key, norm_excess, stored_rotation, KeyJob, Reference, MIN_DOT};
use super::player::{SegmentPlay, StoredKey};
use crate::math::dual_quat::quat_to_vec4;
use crate::motion::Side;

/// A trial whose deviation is within the limit and at least this fraction of it ends the
/// search ([`farthest`]): the segment is within 1% of as long as it can be, nearly (the
/// deviation grows as the square of its length).
const AIM: f64 = 0.98;
/// The search also ends where its lengths within and beyond the limit are this close,
/// relatively.
const CLOSE: f64 = 0.004;
/// The most a trial's length grows over the one before (where the model predicts more).
const GROW: f64 = 4.0;
/// A predicted length is kept this fraction of the bracket away from its ends, so that each
/// trial at least shortens the bracket by that much.
const INSIDE: f64 = 0.1;
/// A moved key deviates from the reference at its own time by at most this share of the
/// limit (where the rule would move it farther, it is moved less): the segment after it starts
/// there, and needs room to leave it. In 1-D a share `k` lets a segment's sag reach
/// `(1 + k) L` rather than `2 L`.
const KEY_SHARE: f64 = 0.85;
/// Trials per key at most (the bracket shrinks by [`INSIDE`] at least each time).
const TRIALS: usize = 48;

/// The reference's poses at a trial's sample times (rotation matrix and translation), kept so
/// that the moved end key is played against them without evaluating the reference again.
struct Sampled {
    times: Vec<f64>,
    poses: Vec<(DQuat, DMat3, DVec3)>,
}

impl Sampled {
    fn new(r: &Reference, times: impl Iterator<Item = f64>) -> Sampled {
        let times: Vec<f64> = times.collect();
        let poses = times
            .iter()
            .map(|&t| {
                let (q, d) = r.path.pose(t, Side::After);
                (q, DMat3::from_quat(q), d)
            })
            .collect();
        Sampled { times, poses }
    }
}

/// The largest squared deviation over the corners between the reference at the samples and
/// the segment from `k0` to `k1`, and the sample where it is; stopping at the first sample
/// beyond `stop` (squared).
fn worst(job: &KeyJob, k0: &StoredKey, k1: &StoredKey, s: &Sampled, stop: f64) -> (f64, usize) {
    let play = SegmentPlay::new(k0, k1, job.interpolation, job.player);
    let mut worst = (0.0f64, 0);
    for (i, (&t, (_, m_ref, d_ref))) in s.times.iter().zip(&s.poses).enumerate() {
        let (tr, rot) = play.at(t);
        // The deviation of the corner `c` is `(R_ref - R_played) c + (d_ref - d_played)`.
        let m = *m_ref - DMat3::from_quat(rot);
        let d = *d_ref - tr;
        for &c in job.corners {
            let e = (m * c + d).length_squared();
            if e > worst.0 || e.is_nan() {
                worst = (if e.is_nan() { f64::INFINITY } else { e }, i);
            }
        }
        if worst.0 > stop {
            break;
        }
    }
    worst
}

/// `k1` moved by the fraction `share / (1 + u)` of the rigid motion from the played pose to the
/// reference's at sample `w` of `s` (at the fraction `u` of the segment from `k0`): turned by
/// that part of the turn `q_ref q_played^-1`, and, where the translation is written, shifted
/// by that part of `d_ref - d_played`.
fn moved(
    job: &KeyJob,
    k0: &StoredKey,
    k1: &StoredKey,
    (s, w): (&Sampled, usize),
    share: f64,
) -> StoredKey {
    let t = s.times[w];
    let (tr, rot) = SegmentPlay::new(k0, k1, job.interpolation, job.player).at(t);
    let (q_ref, _, d_ref) = s.poses[w];
    let u = ((t - k0.time) / (k1.time - k0.time)).clamp(0.0, 1.0);
    let f = share / (1.0 + u);
    let turn = q_ref * rot.conjugate();
    let turn = if turn.w < 0.0 { -turn } else { turn };
    let q = DQuat::IDENTITY.slerp(turn.normalize(), f) * DQuat::from_vec4(k1.rotation).normalize();
    let q = quat_to_vec4(q);
    // The sign the key had, which continues its neighbour's.
    let q = if q.dot(k1.rotation) < 0.0 { -q } else { q };
    let translation = if job.writes_translation {
        super::keys::f32_vec3(k1.translation + f * (d_ref - tr))
    } else {
        k1.translation
    };
    StoredKey {
        rotation: stored_rotation(job, q),
        translation,
        ..*k1
    }
}

/// The key at `t` after `k0` (LINEAR), moved off the reference so that the segment straddles
/// it (the module's rule), and the segment's deviation at `times` (those after `k0`), with
/// what 16-bit keys' norm adds; or, where that is smaller, the key on the reference and its
/// deviation. `None` where no key can follow `k0` at `t` (the same f32 time, or a turn of
/// 180 degrees or more). Where the deviation on the reference is beyond `give_up` the key is
/// not moved (the trial fails either way, by far), nor where it is `pinned`.
pub(super) fn straddled(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    t: f64,
    times: impl Iterator<Item = f64>,
    (limit, give_up): (f64, f64),
    pinned: bool,
) -> Option<(StoredKey, f64)> {
    let on = make_key(r, job, t, Some(k0.rotation));
    if on.time <= k0.time || k0.rotation.dot(on.rotation) < MIN_DOT {
        return None;
    }
    let inside = times.filter(|&x| x > k0.time && x < on.time);
    // The key's own time last.
    let s = Sampled::new(r, inside.chain(std::iter::once(on.time)));
    let (e_on, w) = worst(job, k0, &on, &s, f64::INFINITY);
    let on_error = e_on.sqrt() + norm_excess(job, k0, &on);
    if on_error > give_up || pinned {
        return Some((on, on_error));
    }
    let mut off = moved(job, k0, &on, (&s, w), 1.0);
    // The moved key's own deviation, where the next segment starts: kept within a share of
    // the limit, so that the next segment has room to leave it.
    let own = key_deviation(job, &off, &s);
    if own > KEY_SHARE * limit {
        off = moved(job, k0, &on, (&s, w), KEY_SHARE * limit / own);
    }
    if k0.rotation.dot(off.rotation) < MIN_DOT {
        return Some((on, on_error));
    }
    // Stopped once beyond the key on the reference: then that one is kept.
    let (e_off, _) = worst(job, k0, &off, &s, e_on);
    let off_error = e_off.sqrt() + norm_excess(job, k0, &off);
    Some(if off_error < on_error {
        (off, off_error)
    } else {
        (on, on_error)
    })
}

/// The deviation over the corners of the key `k` at its own time, the last of `s`.
fn key_deviation(job: &KeyJob, k: &StoredKey, s: &Sampled) -> f64 {
    let (_, m_ref, d_ref) = s.poses[s.poses.len() - 1];
    let m = m_ref - DMat3::from_quat(DQuat::from_vec4(k.rotation).normalize());
    let d = d_ref - k.translation;
    job.corners
        .iter()
        .map(|&c| (m * c + d).length())
        .fold(0.0, f64::max)
}

/// The even sample times of a trial segment from `t0` to `t1` (the end included).
fn even(t0: f64, t1: f64, samples: usize) -> impl Iterator<Item = f64> {
    (1..=samples).map(move |j| t0 + (t1 - t0) * (j as f64) / (samples as f64))
}

/// A trial segment's sample times: [`even`], and the reference's candidates inside it (the
/// keys of an input played as the reference, where its deviation has its corners), in order.
fn trial_times(r: &Reference, (t0, t1): (f64, f64), samples: usize) -> impl Iterator<Item = f64> {
    let lo = r.candidates.partition_point(|&c| c <= t0);
    let hi = r.candidates.partition_point(|&c| c < t1).max(lo);
    let mut times: Vec<f64> = even(t0, t1, samples)
        .chain(r.candidates[lo..hi].iter().copied())
        .collect();
    times.sort_by(f64::total_cmp);
    times.into_iter()
}

/// The farthest key after `k0`, no later than `stop`, whose straddled segment ([`straddled`],
/// `samples` even times) stays within `limit`, found from a first trial `guess` seconds long;
/// `None` where no key after `k0` is found within (f32 times too coarse there). A key at
/// `stop` itself (a break where the motion is only C0, or the domain's end) is the
/// reference's own, on the curve: the animation ends at the motion's last pose, and meets it
/// at its corners.
pub(super) fn farthest(
    r: &Reference,
    job: &KeyJob,
    k0: &StoredKey,
    (stop, guess): (f64, f64),
    samples: usize,
    limit: f64,
) -> Option<StoredKey> {
    let t0 = k0.time;
    let full = stop - t0;
    // Within: (length, key, deviation); beyond: (length, deviation).
    let mut good: Option<(f64, StoredKey, f64)> = None;
    let mut bad: Option<(f64, f64)> = None;
    let mut last: Option<(f64, f64)> = None;
    let mut h = guess.clamp(0.0, full);
    for _ in 0..TRIALS {
        let t = if h >= full { stop } else { t0 + h };
        let limits = (limit, 4.0 * limit);
        let trial = straddled(
            r,
            job,
            k0,
            t,
            trial_times(r, (t0, t), samples),
            limits,
            h >= full,
        );
        let e = trial.as_ref().map_or(f64::INFINITY, |x| x.1);
        match trial {
            Some((k, e)) if e <= limit => {
                good = Some((h, k, e));
                if h >= full || e >= AIM * limit {
                    break;
                }
            }
            _ => bad = Some((h, e)),
        }
        let lo = good.as_ref().map_or(0.0, |g| g.0);
        let hi = bad.map_or(f64::INFINITY, |b| b.0);
        if hi.is_finite() && hi - lo <= CLOSE * hi {
            break;
        }
        let next = predict(last, (h, e), 0.5 * (1.0 + AIM) * limit);
        last = Some((h, e));
        h = bracketed(next, (lo, hi), h).min(full);
    }
    good.map(|g| g.1)
}

/// The length at which the deviation reaches `target`, by the model `e = a + c h^2` through
/// the trials `last` and `now` (lengths and deviations), or `e = c h^2` through `now` alone.
fn predict(last: Option<(f64, f64)>, now: (f64, f64), target: f64) -> f64 {
    let (h, e) = now;
    if !e.is_finite() {
        return 0.5 * h;
    }
    if let Some((h0, e0)) = last.filter(|l| l.1.is_finite() && (l.0 - h).abs() > 1e-3 * h) {
        let c = (e - e0) / (h * h - h0 * h0);
        if c > 0.0 {
            let a = e - c * h * h;
            let h2 = (target - a) / c;
            if h2 > 0.0 {
                return h2.sqrt();
            }
        }
    }
    if e > 0.0 {
        h * (target / e).sqrt()
    } else {
        h * GROW
    }
}

/// `next` kept within the growth limit from `h` and inside the bracket `(lo, hi)`, away from
/// its ends.
fn bracketed(next: f64, (lo, hi): (f64, f64), h: f64) -> f64 {
    let next = next.clamp(h / GROW, h * GROW);
    if hi.is_finite() {
        let room = INSIDE * (hi - lo);
        next.clamp(lo + room, hi - room)
    } else if next <= lo * (1.0 + INSIDE) {
        // The model sees no growth (the deviation near the start key, not the sag): double.
        2.0 * lo
    } else {
        next
    }
}

#[cfg(test)]
mod tests {
    //! Off-curve LINEAR placement on random exact motions and random sampled inputs (LINEAR
    //! keys played as a reference), checked two ways against the keys as placed: the certified
    //! bound of each segment (built here from the keys) and 10,000 samples per segment of a
    //! playback written here from the glTF specification's formulas, against the reference
    //! evaluated on its own (the motion's pose, or the sampled keys played the same way).

    use glam::{DQuat, DVec3, DVec4};
    use proptest::prelude::*;

    use super::super::keys::{place_keys, KeyJob, Reference, Tangents, MAX_KEYS};
    use super::super::player::{Interpolation, Player, Rotations, StoredKey};
    use crate::bound::{
        certify_deciding, ExactPath, PlayedPath, RigidPath, RotationSegment, TranslationSegment,
        TIGHT,
    };
    use crate::motion::Motion;
    use crate::{BezierMotion, Dual, Pose};

    /// Samples of the played keys per segment.
    const DENSE: usize = 10_000;
    /// The tolerance of every case, for corners about 0.6 from the origin.
    const TOLERANCE: f64 = 1e-3;

    fn corners() -> Vec<DVec3> {
        let h = DVec3::new(0.5, 0.3, 0.4);
        (0..8)
            .map(|i| {
                let s = |b: usize| if i & b == 0 { -1.0 } else { 1.0 };
                DVec3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
            })
            .collect()
    }

    /// The glTF specification's slerp of two stored keys (`a = acos(|d|)`, `s = sign(d)`),
    /// or Blender's component-wise lerp, normalized.
    fn spec_rotation(q0: DVec4, q1: DVec4, u: f64, player: Player) -> DQuat {
        let d = q0.dot(q1);
        let s = if d < 0.0 { -1.0 } else { 1.0 };
        let q = match player {
            Player::Blender => q0 * (1.0 - u) + q1 * s * u,
            Player::Gltf => {
                let cos = (d.abs() / (q0.length() * q1.length())).min(1.0);
                let a = cos.acos();
                if a < 1e-9 {
                    q0 * (1.0 - u) + q1 * s * u
                } else {
                    q0 * ((a * (1.0 - u)).sin() / a.sin()) + q1 * (s * (a * u).sin() / a.sin())
                }
            }
        };
        DQuat::from_vec4(q.normalize())
    }

    /// The pose played between two LINEAR keys at `t`, from the specification.
    fn spec_play(k0: (f64, DVec3, DVec4), k1: (f64, DVec3, DVec4), t: f64, p: Player) -> Pose {
        let u = ((t - k0.0) / (k1.0 - k0.0)).clamp(0.0, 1.0);
        Pose::new(spec_rotation(k0.2, k1.2, u, p), k0.1 + (k1.1 - k0.1) * u)
    }

    /// The largest deviation over the corners between two poses.
    fn deviation(a: &Pose, b: &Pose, corners: &[DVec3]) -> f64 {
        corners
            .iter()
            .map(|&c| (a.rotation * c + a.translation).distance(b.rotation * c + b.translation))
            .fold(0.0, f64::max)
    }

    /// Places off-curve LINEAR keys for `reference` (with `candidates`, the input's key times,
    /// as `reduce` places them: at the candidates, straddled, or off the curve over continuous
    /// time, whichever has fewer keys) and checks them: every segment's certified bound, and
    /// its deviation at [`DENSE`] times, within the tolerance.
    fn check(
        (path, candidates): (&dyn RigidPath, &[f64]),
        domain: (f64, f64),
        reference: &dyn Fn(f64) -> Pose,
        (player, rotations): (Player, Rotations),
    ) -> Result<usize, TestCaseError> {
        let corners = corners();
        let r = Reference {
            path,
            domain,
            tangents: Tangents::Derivative,
            candidates,
        };
        let job = KeyJob {
            corners: &corners,
            tolerance: TOLERANCE,
            interpolation: Interpolation::Linear,
            player,
            rotations,
            most: MAX_KEYS,
            writes_translation: true,
            nearest: false,
            off_curve: true,
        };
        let placed = place_keys(&r, &job, &[]).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(placed.certified_error <= TOLERANCE);
        let keys = &placed.keys;
        prop_assert_eq!(keys[0].time, domain.0);
        for w in keys.windows(2) {
            let (k0, k1): (&StoredKey, &StoredKey) = (&w[0], &w[1]);
            prop_assert!(k1.time > k0.time);
            let (t0, t1) = (k0.time, k1.time);
            let (q0, q1) = (DQuat::from_vec4(k0.rotation), DQuat::from_vec4(k1.rotation));
            let rotation = match player {
                Player::Gltf => RotationSegment::Slerp { t0, t1, q0, q1 },
                Player::Blender => RotationSegment::Nlerp { t0, t1, q0, q1 },
            };
            let translation = TranslationSegment::Linear {
                t0,
                t1,
                p0: k0.translation,
                p1: k1.translation,
            };
            let played = PlayedPath::new(vec![(t0, translation, rotation)], t1);
            let c = certify_deciding(
                path,
                &played,
                (t0, t1),
                &corners,
                (1e-3 * TOLERANCE, TIGHT),
                TOLERANCE,
            );
            prop_assert!(
                c.bound <= TOLERANCE,
                "[{t0}, {t1}]: certified {:e}",
                c.bound
            );
            let a = (k0.time, k0.translation, k0.rotation);
            let b = (k1.time, k1.translation, k1.rotation);
            for j in 0..=DENSE {
                let t = t0 + (t1 - t0) * j as f64 / DENSE as f64;
                let e = deviation(&reference(t), &spec_play(a, b, t, player), &corners);
                prop_assert!(e <= c.bound + 1e-12, "at {t}: {e:e} beyond {:e}", c.bound);
            }
        }
        prop_assert!((keys[keys.len() - 1].time - domain.1).abs() <= 1e-6 * (1.0 + domain.1));
        // The ends are the reference's own poses, to the rounding of the stored keys.
        let rounding = match rotations {
            Rotations::Float => 1e-5,
            Rotations::Short => 1e-4,
        };
        for k in [&keys[0], &keys[keys.len() - 1]] {
            let stored = Pose::new(DQuat::from_vec4(k.rotation).normalize(), k.translation);
            let e = deviation(&reference(k.time), &stored, &corners);
            prop_assert!(
                e <= rounding,
                "the key at {} is {e:e} off the reference",
                k.time
            );
        }
        Ok(keys.len())
    }

    fn rotation(turn: f64) -> impl Strategy<Value = DQuat> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -turn..turn)
            .prop_filter("an axis", |(x, y, z, _)| x * x + y * y + z * z > 0.01)
            .prop_map(|(x, y, z, a)| DQuat::from_axis_angle(DVec3::new(x, y, z).normalize(), a))
    }

    fn pose(turn: f64, reach: f64) -> impl Strategy<Value = Pose> {
        (rotation(turn), -reach..reach, -reach..reach, -reach..reach)
            .prop_map(|(q, x, y, z)| Pose::new(q, DVec3::new(x, y, z)))
    }

    fn how() -> impl Strategy<Value = (Player, Rotations)> {
        prop_oneof![
            Just((Player::Gltf, Rotations::Float)),
            Just((Player::Gltf, Rotations::Short)),
            Just((Player::Blender, Rotations::Float)),
        ]
    }

    fn short_way(mut poses: Vec<Pose>) -> Vec<Pose> {
        for i in 1..poses.len() {
            if poses[i].rotation.dot(poses[i - 1].rotation) < 0.0 {
                poses[i].rotation = -poses[i].rotation;
            }
        }
        poses
    }

    /// A LINEAR animation (glTF's slerp) of `poses` at the times `gaps` apart, placed off the
    /// curve and checked ([`check`]), with its key times as candidates where `at_keys`.
    fn sampled_input(
        poses: Vec<Pose>,
        gaps: &[f64],
        how: (Player, Rotations),
        at_keys: bool,
    ) -> Result<usize, TestCaseError> {
        // A LINEAR animation (glTF's slerp) of random nearby poses at uneven times.
        let poses = short_way(poses);
        let mut times = vec![0.0];
        for g in &gaps[..poses.len() - 1] {
            times.push(times[times.len() - 1] + g);
        }
        let key = |i: usize| {
            (
                times[i],
                poses[i].translation,
                DVec4::from(poses[i].rotation),
            )
        };
        let pieces = (0..poses.len() - 1)
            .map(|i| {
                let (t0, t1) = (times[i], times[i + 1]);
                let (q0, q1) = (poses[i].rotation, poses[i + 1].rotation);
                let (p0, p1) = (poses[i].translation, poses[i + 1].translation);
                (
                    t0,
                    TranslationSegment::Linear { t0, t1, p0, p1 },
                    RotationSegment::Slerp { t0, t1, q0, q1 },
                )
            })
            .collect();
        let end = times[times.len() - 1];
        let input = PlayedPath::new(pieces, end);
        let reference = |t: f64| {
            let i = times.partition_point(|&x| x <= t).clamp(1, times.len() - 1) - 1;
            spec_play(key(i), key(i + 1), t, Player::Gltf)
        };
        let candidates: &[f64] = if at_keys { &times } else { &[] };
        check((&input, candidates), (0.0, end), &reference, how)
    }

    #[test]
    fn off_curve_keys_of_a_sampled_input_found_by_the_property_test() {
        // A case the property test below drew (Blender's nlerp, float rotations, the key
        // times as candidates). The input ends at 0.634398984, its last key stored at the f32
        // time 0.634398997 just after. Over that last 1.3e-8 s the input holds its end pose
        // while its path's state still carried the end's rate, and no break was cut there: the
        // placed segment [0.63428646, 0.63439900] was certified 4.86103e-8, below the
        // deviation 4.86117e-8 at t = 0.63439336. The bound now cuts at each path's ends and
        // holds it still past them (`RigidPath::domain`).
        let q =
            |x: f64, y: f64, z: f64, w: f64| Pose::new(DQuat::from_xyzw(x, y, z, w), DVec3::ZERO);
        let poses = vec![
            q(0.0, 0.0, 0.0, 1.0),
            q(0.0, 0.0, 0.0, 1.0),
            q(0.0, 0.0, -0.0, 1.0),
            q(0.0, 0.0, 0.20733440488070312, 0.9782701286213152),
            q(-0.0, -0.0, -0.281311977309599, 0.9596163667956917),
            q(
                0.14180834892723618,
                -0.15737419552502407,
                0.18526040590248297,
                0.959584460463085,
            ),
            q(
                -0.06760684528036928,
                0.1191522776566564,
                0.17124943391653671,
                0.9756565382263027,
            ),
        ];
        let gaps = [
            0.02,
            0.2507832469542236,
            0.2084019802239624,
            0.02,
            0.02,
            0.11521375685838268,
            0.02,
            0.02,
            0.02,
            0.02,
            0.02,
        ];
        sampled_input(poses, &gaps, (Player::Blender, Rotations::Float), true).unwrap();
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        #[test]
        fn off_curve_keys_of_exact_motions_are_within_the_tolerance(
            poses in prop::collection::vec(pose(1.5, 1.0), 2..=5),
            weights in prop::collection::vec((0.5..2.0f64, -1.0..1.0f64), 5),
            duration in 1.0..3.0f64,
            how in how(),
        ) {
            let n = poses.len();
            let weights = weights[..n].iter().map(|&(w, w0)| Dual::new(w, w0)).collect();
            let Ok(m) = BezierMotion::try_new(short_way(poses), weights, duration) else {
                return Ok(());
            };
            let path = ExactPath::new(&m);
            check((&path, &[]), m.domain(), &|t| m.pose(t), how)?;
        }

        #[test]
        fn off_curve_keys_of_sampled_inputs_are_within_the_tolerance(
            poses in prop::collection::vec(pose(0.6, 0.3), 3..=12),
            gaps in prop::collection::vec(0.02..0.3f64, 11),
            how in how(),
            at_keys in any::<bool>(),
        ) {
            sampled_input(poses, &gaps, how, at_keys)?;
        }
    }
}
