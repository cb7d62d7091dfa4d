//! A certified error bound: an upper bound, over every time of an interval, on the distance
//! between two rigid motions at given points (docs/bound.md, "Over time").
//!
//! Both motions are [`RigidPath`]s: the exact rational motion ([`ExactPath`]) and what a glTF
//! player draws from keys ([`PlayedPath`]), or any two played paths (re-keying an animation
//! compares two of those). On each interval where both are smooth, the deviation
//! `e(t) = |x1(t) - x2(t)|` at a point is bounded between samples `s_i`, `s_i + h` by
//!
//! ```text
//! e(t) <= (e_i + e_{i+1} + D h) / 2,   D = (|v_i| + |v_{i+1}| + M h) / 2,
//! ```
//!
//! where `v` is the sampled difference of the points' velocities and `M` an upper bound on
//! the difference of their accelerations over the interval, the sum of each path's own bound
//! ([`RigidPath::accel_bound`]: Bernstein coefficients for the exact motion, closed forms for
//! slerp, nlerp and the normalized cubic Hermite). Intervals are halved until the bound is
//! within 10% of the largest deviation sampled.

pub(crate) mod chain;
pub mod channels;
mod exact;
mod played;

use glam::{DMat3, DQuat, DVec3};

pub use exact::ExactPath;
pub use played::{slerp_excess, PlayedPath, RotationSegment, TranslationSegment};

use crate::motion::Side;

/// Samples per interval of the refinement.
const SAMPLES: usize = 16;
/// Refinement stops once the bound is within this factor of the largest deviation sampled.
pub const TIGHT: f64 = 1.1;

/// A rigid motion at one time: the pose, the world angular velocity and the velocity of the
/// origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidState {
    /// Rotation (unit).
    pub rotation: DQuat,
    /// Translation.
    pub translation: DVec3,
    /// Angular velocity, in the frame the translation is in, per second.
    pub angular_velocity: DVec3,
    /// Velocity of the translation, per second.
    pub velocity: DVec3,
}

impl RigidState {
    /// Where the point `y` of the moving frame is.
    #[cfg(test)]
    pub fn point(&self, y: DVec3) -> DVec3 {
        self.rotation * y + self.translation
    }

    /// The velocity of the point `y` of the moving frame.
    #[cfg(test)]
    pub fn point_velocity(&self, y: DVec3) -> DVec3 {
        self.angular_velocity.cross(self.rotation * y) + self.velocity
    }
}

/// A rigid motion over time that can bound its own points' accelerations.
pub trait RigidPath {
    /// The motion at `t`; at a time where it is not smooth, `side` says which limit.
    fn state(&self, t: f64, side: Side) -> RigidState;
    /// The rotation and translation at `t`: [`Self::state`] without the velocities.
    fn pose(&self, t: f64, side: Side) -> (DQuat, DVec3) {
        let s = self.state(t, side);
        (s.rotation, s.translation)
    }
    /// Times strictly inside `(a, b)` where the motion is not smooth (pieces start).
    fn breaks(&self, a: f64, b: f64) -> Vec<f64>;
    /// The times over which the motion moves. Before and after them it holds its first and
    /// last pose, as a glTF player holds an animation's first and last keys: a bound over an
    /// interval that reaches past an end (a key stored at the f32 rounding of the end time)
    /// must see the path stop there.
    fn domain(&self) -> (f64, f64) {
        (f64::NEG_INFINITY, f64::INFINITY)
    }
    /// An upper bound on `|d^2/dt^2 (R(t) y + d(t))|` over `[a, b]`, an interval without
    /// breaks; `+inf` when none can be given.
    fn accel_bound(&self, a: f64, b: f64, y: DVec3) -> f64;
    /// How much farther than its unit-quaternion rotation a player may put the point `y` on
    /// `[a, b]`, as a fraction of `|y|`: a player that slerps keys off unit norm without
    /// normalizing them ([`played::slerp_excess`]).
    fn norm_excess(&self, _a: f64, _b: f64) -> f64 {
        0.0
    }
}

/// The piece starts strictly inside `(a, b)`: where a piecewise path is not smooth.
pub(crate) fn starts_inside(starts: impl Iterator<Item = f64>, a: f64, b: f64) -> Vec<f64> {
    starts.filter(|&s| s > a && s < b).collect()
}

/// What [`certify`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Certified {
    /// An upper bound on the deviation over every time of the interval and every point.
    pub bound: f64,
    /// Near where the bound is largest (the middle of the sample step).
    pub bound_time: f64,
    /// The largest deviation at the samples.
    pub sampled: f64,
    /// Where.
    pub sampled_time: f64,
}

impl Certified {
    const NONE: Certified = Certified {
        bound: 0.0,
        bound_time: 0.0,
        sampled: 0.0,
        sampled_time: 0.0,
    };

    /// The larger of two results, each field on its own.
    pub fn max(self, other: Certified) -> Certified {
        let (bound, bound_time) = if other.bound > self.bound || other.bound.is_nan() {
            (other.bound, other.bound_time)
        } else {
            (self.bound, self.bound_time)
        };
        let (sampled, sampled_time) = if other.sampled > self.sampled {
            (other.sampled, other.sampled_time)
        } else {
            (self.sampled, self.sampled_time)
        };
        Certified {
            bound,
            bound_time,
            sampled,
            sampled_time,
        }
    }
}

fn nan_to_inf(x: f64) -> f64 {
    if x.is_nan() {
        f64::INFINITY
    } else {
        x
    }
}

/// Bounds the deviation between `a` and `b` at `points` over `[t0, t1]`. Refinement stops
/// when the bound is within 10% of the sampled maximum, or at most `floor` (a bound that
/// small needs no refining; 0 for the tightest bound).
pub fn certify(
    a: &dyn RigidPath,
    b: &dyn RigidPath,
    t0: f64,
    t1: f64,
    points: &[DVec3],
    floor: f64,
) -> Certified {
    certify_within(a, b, (t0, t1), points, floor, TIGHT)
}

/// [`certify`], refinement stopping once the bound is within the factor `tight` (above 1) of
/// the largest deviation sampled: closer than [`certify`]'s 10% where a bound within 10% does
/// not decide (the sum of a chain's bounds just above a tolerance that its samples are below).
pub fn certify_within(
    a: &dyn RigidPath,
    b: &dyn RigidPath,
    (t0, t1): (f64, f64),
    points: &[DVec3],
    floor: f64,
    tight: f64,
) -> Certified {
    certify_deciding(a, b, (t0, t1), points, (floor, tight), f64::INFINITY)
}

/// [`certify_within`], refined further wherever the bound is beyond `decide` while every
/// deviation sampled is within it (a segment that its samples say passes a check at `decide`,
/// proven so where halving can).
pub fn certify_deciding(
    a: &dyn RigidPath,
    b: &dyn RigidPath,
    (t0, t1): (f64, f64),
    points: &[DVec3],
    (floor, tight): (f64, f64),
    decide: f64,
) -> Certified {
    certify_profile(a, b, (t0, t1), points, (floor, tight), decide).0
}

/// A certified bound over time: the intervals `(start, end, bound)` that a refinement ended on,
/// in order and covering the interval certified, each bound holding over its closed interval.
pub type Profile = Vec<(f64, f64, f64)>;

/// [`certify_deciding`] with the bound over time: the [`Profile`] of the intervals its
/// refinement ended on (whose largest bound is the result's).
pub fn certify_profile(
    a: &dyn RigidPath,
    b: &dyn RigidPath,
    (t0, t1): (f64, f64),
    points: &[DVec3],
    (floor, tight): (f64, f64),
    decide: f64,
) -> (Certified, Profile) {
    certify_frames(
        &Rigid(a),
        &Rigid(b),
        (t0, t1),
        points,
        (floor, tight),
        decide,
    )
}

/// What the certificate samples of a motion of points: at each time the affine map
/// `p -> M p + d` that places them and its rate `p -> N p + v`, with a bound on their
/// accelerations over an interval. A [`RigidPath`] is one (`M` its rotation); so is a chain of
/// a scene's nodes, each a rigid motion with a scale ([`chain::ChainPath`]).
pub(crate) trait MovingFrame {
    /// `(M, d, N, v)` at `t`; at a time where the motion is not smooth, `side` says which
    /// limit.
    fn frame(&self, t: f64, side: Side) -> Frame;
    /// `(M, d)` at `t`: [`Self::frame`] without the rates.
    fn placement(&self, t: f64, side: Side) -> (DMat3, DVec3);
    /// As [`RigidPath::breaks`].
    fn breaks(&self, a: f64, b: f64) -> Vec<f64>;
    /// As [`RigidPath::domain`].
    fn domain(&self) -> (f64, f64);
    /// An upper bound on `|d^2/dt^2 (M(t) y + d(t))|` over `[a, b]`, an interval without
    /// breaks.
    fn accel_bound(&self, a: f64, b: f64, y: DVec3) -> f64;
    /// [`Self::accel_bound`] at each of `points`.
    fn accel_bounds(&self, a: f64, b: f64, points: &[DVec3]) -> Vec<f64> {
        points.iter().map(|&y| self.accel_bound(a, b, y)).collect()
    }
    /// How much farther than the motion a player may put points within `far` of the origin
    /// on `[a, b]` (keys off unit norm), as a fraction of `far`.
    fn norm_excess(&self, a: f64, b: f64, far: f64) -> f64;
    /// How often an interval between breaks is halved at most (of two motions compared, the
    /// fewer).
    fn halvings(&self) -> u32 {
        MAX_HALVINGS
    }
}

/// An affine map of points and its rate: `p -> M p + d`, `p -> N p + v`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frame {
    pub(crate) m: DMat3,
    pub(crate) d: DVec3,
    pub(crate) n: DMat3,
    pub(crate) v: DVec3,
}

/// A rigid path as a moving frame: `M = R`, `N = [w]x R`.
struct Rigid<'a>(&'a dyn RigidPath);

impl MovingFrame for Rigid<'_> {
    fn frame(&self, t: f64, side: Side) -> Frame {
        let x = self.0.state(t, side);
        let m = DMat3::from_quat(x.rotation);
        Frame {
            m,
            d: x.translation,
            n: cross_matrix(x.angular_velocity) * m,
            v: x.velocity,
        }
    }
    fn placement(&self, t: f64, side: Side) -> (DMat3, DVec3) {
        let (r, d) = self.0.pose(t, side);
        (DMat3::from_quat(r), d)
    }
    fn breaks(&self, a: f64, b: f64) -> Vec<f64> {
        self.0.breaks(a, b)
    }
    fn domain(&self) -> (f64, f64) {
        self.0.domain()
    }
    fn accel_bound(&self, a: f64, b: f64, y: DVec3) -> f64 {
        self.0.accel_bound(a, b, y)
    }
    fn norm_excess(&self, a: f64, b: f64, _far: f64) -> f64 {
        self.0.norm_excess(a, b)
    }
}

/// [`certify_profile`] of two moving frames.
pub(crate) fn certify_frames(
    a: &dyn MovingFrame,
    b: &dyn MovingFrame,
    (t0, t1): (f64, f64),
    points: &[DVec3],
    (floor, tight): (f64, f64),
    decide: f64,
) -> (Certified, Profile) {
    let mut cuts = a.breaks(t0, t1);
    cuts.extend(b.breaks(t0, t1));
    // Where either path stops, it is not smooth: it holds its end pose from there on.
    let (da, db) = (a.domain(), b.domain());
    cuts.extend([da.0, da.1, db.0, db.1]);
    cuts.retain(|&c| c > t0 && c < t1);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut ends = vec![t0];
    ends.extend(cuts);
    ends.push(t1);
    let mut out = Certified::NONE;
    out.bound_time = t0;
    out.sampled_time = t0;
    // The first estimate's samples spread over the smooth intervals by their length; the
    // largest deviation they find anywhere is what every interval's bound is refined against
    // (an interval whose deviation stays far below it need not be bounded tightly).
    let seeds: Vec<usize> = ends
        .windows(2)
        .map(|w| {
            let share = (w[1] - w[0]) / (t1 - t0);
            let seeds = (SEED_SAMPLES as f64 * share).ceil();
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let seeds = (seeds as usize).clamp(MIN_SEED_SAMPLES, SEED_SAMPLES);
            seeds
        })
        .collect();
    let mut seen = ends
        .windows(2)
        .zip(&seeds)
        .map(|(w, &n)| seed_max(a, b, (w[0], w[1]), n, points))
        .fold(0.0f64, f64::max);
    // Rounding-level bounds need no refining: the playback's own f64 rounding is larger.
    let scale = points.iter().map(|p| p.length()).fold(1.0, f64::max);
    let floor = floor.max(1e-12 * scale);
    let mut profile = Vec::new();
    for w in ends.windows(2) {
        out = out.max(refine(
            a,
            b,
            (w[0], w[1]),
            points,
            (floor, tight, decide),
            a.halvings().min(b.halvings()),
            (&mut seen, &mut profile),
        ));
    }
    (out, profile)
}

/// The largest deviation between `a` and `b` at `points`, sampled at `seeds + 1` times over
/// `[s, e]`, an interval where both are smooth.
fn seed_max(
    a: &dyn MovingFrame,
    b: &dyn MovingFrame,
    (s, e): (f64, f64),
    seeds: usize,
    points: &[DVec3],
) -> f64 {
    let mut seen = 0.0f64;
    let (along_a, along_b) = (Along::of(a, (s, e)), Along::of(b, (s, e)));
    for i in 0..=seeds {
        let t = s + (e - s) * i as f64 / seeds as f64;
        let side = if i == 0 { Side::After } else { Side::Before };
        let ((ma, da), (mb, db)) = (along_a.pose(a, t, side), along_b.pose(b, t, side));
        // The deviation of `p` is `(M_a - M_b) p + (d_a - d_b)`.
        let (m, d) = (ma - mb, da - db);
        for &p in points {
            seen = seen.max(nan_to_inf((m * p + d).length()));
        }
    }
    seen
}

/// Samples of the first estimate over a whole interval.
const SEED_SAMPLES: usize = 16;
/// And at least, on each smooth piece of it.
const MIN_SEED_SAMPLES: usize = 2;
/// How often an interval is halved at most.
const MAX_HALVINGS: u32 = 10;

/// The bound over `[s, e]`, halved until it is tight enough; each interval it ends on joins
/// `profile` with its bound, in order.
fn refine(
    a: &dyn MovingFrame,
    b: &dyn MovingFrame,
    (s, e): (f64, f64),
    points: &[DVec3],
    (floor, tight, decide): (f64, f64, f64),
    halvings: u32,
    (seen, profile): (&mut f64, &mut Profile),
) -> Certified {
    // A path held still over the whole interval (past an end of its domain) accelerates
    // nowhere in it.
    let along = (Along::of(a, (s, e)), Along::of(b, (s, e)));
    let accel_of = |p: &dyn MovingFrame, held: bool| {
        if held {
            vec![0.0; points.len()]
        } else {
            p.accel_bounds(s, e, points)
        }
    };
    let (aa, ab) = (
        accel_of(a, along.0.is_held()),
        accel_of(b, along.1.is_held()),
    );
    let accel: Vec<f64> = aa.iter().zip(&ab).map(|(x, y)| nan_to_inf(x + y)).collect();
    let mut c = sampled_bound(a, b, (s, e), along, points, &accel, SAMPLES);
    *seen = seen.max(c.sampled);
    // Keys off unit norm: the same on any sub-interval, added to each once refined (the
    // samples do not see it, so refinement decides against what it leaves of `decide`).
    let far = points.iter().map(|p| p.length()).fold(0.0, f64::max);
    let excess = a.norm_excess(s, e, far) + b.norm_excess(s, e, far);
    let excess = if excess.is_nan() {
        f64::INFINITY
    } else if excess > 0.0 {
        excess * far
    } else {
        0.0
    };
    let room = decide - excess;
    // Undecided: the bound beyond what `decide` leaves, every sample within it.
    let undecided = c.bound > room && *seen <= room;
    if (c.bound <= floor.max(tight * *seen) && !undecided) || halvings == 0 {
        c.bound += excess;
        profile.push((s, e, c.bound));
        return c;
    }
    let m = 0.5 * (s + e);
    let settings = (floor, tight, decide);
    let sink = (&mut *seen, &mut *profile);
    let left = refine(a, b, (s, m), points, settings, halvings - 1, sink);
    let right = refine(
        a,
        b,
        (m, e),
        points,
        settings,
        halvings - 1,
        (seen, profile),
    );
    left.max(right)
}

/// How a path plays over an interval that the certificate has cut at its domain's ends (so
/// that the interval lies inside the domain or wholly past one end): moving, or held still at
/// an end, whose state (pose, no velocity) is the same at every time of it.
#[derive(Clone, Copy)]
enum Along {
    Moving,
    Held(Frame),
}

impl Along {
    /// How `path` plays over `[s, e]`: held past the end of its domain at or before `s`, or
    /// before its start at or after `e` (the end's placement, as the path reaches it from
    /// inside, with no rate: the path's own rate there may still carry the end's).
    fn of(path: &dyn MovingFrame, (s, e): (f64, f64)) -> Along {
        let (d0, d1) = path.domain();
        let held = |end: f64, inward: Side| {
            Along::Held(Frame {
                n: DMat3::ZERO,
                v: DVec3::ZERO,
                ..path.frame(end, inward)
            })
        };
        if s >= d1 {
            held(d1, Side::Before)
        } else if e <= d0 {
            held(d0, Side::After)
        } else {
            Along::Moving
        }
    }

    fn is_held(self) -> bool {
        matches!(self, Along::Held(_))
    }

    /// The frame at `t` on `side`.
    fn frame(self, path: &dyn MovingFrame, t: f64, side: Side) -> Frame {
        match self {
            Along::Moving => path.frame(t, side),
            Along::Held(frame) => frame,
        }
    }

    /// The placement at `t` on `side`.
    fn pose(self, path: &dyn MovingFrame, t: f64, side: Side) -> (DMat3, DVec3) {
        match self {
            Along::Moving => path.placement(t, side),
            Along::Held(frame) => (frame.m, frame.d),
        }
    }
}

/// The matrix of `w x`.
pub(crate) fn cross_matrix(w: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, w.z, -w.y),
        DVec3::new(-w.z, 0.0, w.x),
        DVec3::new(w.y, -w.x, 0.0),
    )
}

fn sampled_bound(
    a: &dyn MovingFrame,
    b: &dyn MovingFrame,
    (s, e): (f64, f64),
    (along_a, along_b): (Along, Along),
    points: &[DVec3],
    accel: &[f64],
    n: usize,
) -> Certified {
    let h = (e - s) / n as f64;
    let mut out = Certified {
        bound: 0.0,
        bound_time: s,
        sampled: 0.0,
        sampled_time: s,
    };
    // Per point: the deviation and the velocity difference at the previous sample.
    let mut prev: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for i in 0..=n {
        let t = if i == n { e } else { s + h * i as f64 };
        let side = if i == 0 { Side::After } else { Side::Before };
        let (x, y) = (along_a.frame(a, t, side), along_b.frame(b, t, side));
        // The deviation of `p` is `M p + d`, its rate `N p + v`, with `M = M_x - M_y`,
        // `N = N_x - N_y` (for rigid paths `N = [w]x R`, what [`RigidState::point`] and
        // [`RigidState::point_velocity`] give, once per sample rather than per point).
        let m = x.m - y.m;
        let n_rate = x.n - y.n;
        let (d, v) = (x.d - y.d, x.v - y.v);
        for (k, &p) in points.iter().enumerate() {
            let err = nan_to_inf((m * p + d).length());
            let vel = nan_to_inf((n_rate * p + v).length());
            if err > out.sampled {
                out.sampled = err;
                out.sampled_time = t;
            }
            if i > 0 {
                let (e0, v0) = prev[k];
                let d = 0.5 * (v0 + vel + accel[k] * h);
                let bound = 0.5 * (e0 + err + d * h);
                if bound > out.bound || bound.is_nan() {
                    out.bound = nan_to_inf(bound);
                    out.bound_time = t - 0.5 * h;
                }
                prev[k] = (err, vel);
            } else {
                prev.push((err, vel));
            }
        }
    }
    out.bound = out.bound.max(out.sampled);
    out
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod certified_props;
