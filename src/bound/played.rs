//! What a glTF player draws from keys, as a [`RigidPath`]: per interval between keys, a
//! translation segment and a rotation segment (the two channels may have their keys at other
//! times), with their velocities and closed-form acceleration bounds.
//!
//! Rotations: a unit-quaternion path `q(t)` moves the point `y` to `x = q y q*`, so
//! `x'' = q'' y q* + 2 q' y q'* + q y q''*` and `|x''| <= 2 |y| (|q''| + |q'|^2)`. For
//! `q = A / |A|`, `|q'| <= |A'| / |A|` and `|q''| <= |A''| / |A| + 3 |A'|^2 / |A|^2`. Slerp
//! turns about a fixed axis at the constant rate `w = 2 a / dt`, so `|x''| <= w^2 |y|`
//! exactly; nlerp stays on the same great circle at the rate `2 sin(a) / |A|^2` (per unit of
//! the segment's parameter), whose derivative is `-2 sin(a) (|A|^2)' / |A|^4`.

use glam::{DQuat, DVec3, DVec4};

use super::exact::restrict;
use super::{RigidPath, RigidState};
use crate::math::{bernstein, search};
use crate::motion::Side;

/// How the translation moves between two times.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TranslationSegment {
    /// Held (STEP, or not animated).
    Constant(DVec3),
    /// LINEAR between the keys at `t0` and `t1`.
    Linear {
        /// Key time.
        t0: f64,
        /// Key time.
        t1: f64,
        /// Value at `t0`.
        p0: DVec3,
        /// Value at `t1`.
        p1: DVec3,
    },
    /// CUBICSPLINE between the keys at `t0` and `t1`, as the cubic Bézier controls
    /// `v0, v0 + b0 dt / 3, v1 - a1 dt / 3, v1`.
    Cubic {
        /// Key time.
        t0: f64,
        /// Key time.
        t1: f64,
        /// Bézier controls.
        controls: [DVec3; 4],
    },
}

/// How the rotation moves between two times.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RotationSegment {
    /// Held (STEP, or not animated).
    Constant(DQuat),
    /// The glTF specification's slerp on the short arc (keys normalized).
    Slerp {
        /// Key time.
        t0: f64,
        /// Key time.
        t1: f64,
        /// Rotation at `t0`.
        q0: DQuat,
        /// Rotation at `t1`.
        q1: DQuat,
    },
    /// Component-wise lerp on the short arc, normalized (Blender's importer).
    Nlerp {
        /// Key time.
        t0: f64,
        /// Key time.
        t1: f64,
        /// Rotation at `t0`.
        q0: DQuat,
        /// Rotation at `t1`.
        q1: DQuat,
    },
    /// CUBICSPLINE of the components, normalized; cubic Bézier controls as for translations.
    Cubic {
        /// Key time.
        t0: f64,
        /// Key time.
        t1: f64,
        /// Bézier controls `(x, y, z, w)`.
        controls: [DVec4; 4],
    },
}

fn param(t0: f64, t1: f64, t: f64) -> f64 {
    ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
}

/// Value and derivative (per unit of parameter) of a cubic Bézier at `u`.
fn cubic_at<T: bernstein::Vector>(c: &[T; 4], u: f64) -> (T, T) {
    (
        bernstein::eval(c, u),
        bernstein::eval(&bernstein::hodograph(c), u),
    )
}

/// Bounds of a cubic's `|value|` at `u` and `|first|`, `|second|` derivatives (per unit of
/// the sub-interval's parameter) over `[ua, ub]`.
fn cubic_bounds(c: &[DVec4; 4], ua: f64, ub: f64) -> (f64, f64, f64) {
    let r = restrict(c, ua, ub);
    let d1 = bernstein::hodograph(&r);
    let d2 = bernstein::hodograph(&d1);
    let max = |v: &[DVec4]| v.iter().map(|x| x.length()).fold(0.0, f64::max);
    (bernstein::eval(&r, 0.5).length(), max(&d1), max(&d2))
}

impl TranslationSegment {
    fn at(&self, t: f64) -> (DVec3, DVec3) {
        match *self {
            TranslationSegment::Constant(p) => (p, DVec3::ZERO),
            TranslationSegment::Linear { t0, t1, p0, p1 } => {
                let u = param(t0, t1, t);
                (p0.lerp(p1, u), (p1 - p0) / (t1 - t0))
            }
            TranslationSegment::Cubic { t0, t1, controls } => {
                let (p, d) = cubic_at(&controls, param(t0, t1, t));
                (p, d / (t1 - t0))
            }
        }
    }

    /// The value alone: [`Self::at`]'s first part.
    fn value_at(&self, t: f64) -> DVec3 {
        match *self {
            TranslationSegment::Constant(p) => p,
            TranslationSegment::Linear { t0, t1, p0, p1 } => p0.lerp(p1, param(t0, t1, t)),
            TranslationSegment::Cubic { t0, t1, controls } => {
                bernstein::eval(&controls, param(t0, t1, t))
            }
        }
    }

    fn accel_bound(&self, a: f64, b: f64) -> f64 {
        match *self {
            TranslationSegment::Constant(_) | TranslationSegment::Linear { .. } => 0.0,
            TranslationSegment::Cubic { t0, t1, controls } => {
                let c = controls.map(|p| p.extend(0.0));
                let (_, _, d2) = cubic_bounds(&c, param(t0, t1, a), param(t0, t1, b));
                let dt = b - a;
                if dt <= 0.0 {
                    0.0
                } else {
                    d2 / (dt * dt)
                }
            }
        }
    }
}

/// Per component, bounds over `[a, b]` of a segment's values, first and second derivatives
/// (per second), as magnitudes: what a chain of nodes needs of a translation or a scale
/// ([`super::chain`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct ComponentBounds {
    pub(crate) value: DVec3,
    pub(crate) rate: DVec3,
    pub(crate) accel: DVec3,
}

impl TranslationSegment {
    /// [`ComponentBounds`] over `[a, b]`, inside the segment's piece.
    fn component_bounds(&self, a: f64, b: f64) -> ComponentBounds {
        let most = |v: &[DVec3]| v.iter().fold(DVec3::ZERO, |m, x| m.max(x.abs()));
        match *self {
            TranslationSegment::Constant(p) => ComponentBounds {
                value: p.abs(),
                ..ComponentBounds::default()
            },
            TranslationSegment::Linear { t0, t1, p0, p1 } => ComponentBounds {
                value: p0.abs().max(p1.abs()),
                rate: ((p1 - p0) / (t1 - t0)).abs(),
                accel: DVec3::ZERO,
            },
            TranslationSegment::Cubic { t0, t1, controls } => {
                let (ua, ub) = (param(t0, t1, a), param(t0, t1, b));
                let r = restrict(&controls, ua, ub);
                let d1 = bernstein::hodograph(&r);
                let d2 = bernstein::hodograph(&d1);
                let dt = b - a;
                if dt <= 0.0 {
                    return ComponentBounds {
                        value: most(&r),
                        ..ComponentBounds::default()
                    };
                }
                ComponentBounds {
                    value: most(&r),
                    rate: most(&d1) / dt,
                    accel: most(&d2) / (dt * dt),
                }
            }
        }
    }
}

/// Bounds over `[a, b]`, an interval inside one piece, of a played path's parts, for a chain
/// of such paths ([`super::chain`]): the rotation's `|R'|` and `|R''|` as operator norms (the
/// angular velocity's length, and `2 (|q''| + |q'|^2)`, [`PlayedPath::accel_bound`]'s), and the
/// translation's components.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PieceBounds {
    pub(crate) turn_rate: f64,
    pub(crate) turn_accel: f64,
    pub(crate) translation: ComponentBounds,
}

/// The short-arc, normalized pair.
fn short_arc(q0: DQuat, q1: DQuat) -> (DQuat, DQuat) {
    let (a, b) = (q0.normalize(), q1.normalize());
    (a, if a.dot(b) < 0.0 { -b } else { b })
}

/// Below this angle (radians, of the quaternion arc) the specification's slerp lerps.
const SLERP_LERP: f64 = 1e-6;

/// A slerp segment's constants: its keys normalized on the short arc (`a`, `b`), the angle
/// between them, and the unit `w` orthogonal to `a` in their plane, so that the slerp is
/// `a cos(angle u) + w sin(angle u)` (one sine and cosine per time, no division).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Arc {
    a: DQuat,
    b: DQuat,
    angle: f64,
    w: DVec4,
}

impl Arc {
    fn new(q0: DQuat, q1: DQuat) -> Self {
        let (a, b) = short_arc(q0, q1);
        let angle = a.dot(b).min(1.0).acos();
        let (va, vb) = (DVec4::from(a), DVec4::from(b));
        // `b = a cos(angle) + w sin(angle)`; accurate for small angles too (the difference is
        // of the order of the angle, its rounding of the order of f64's).
        let w = if angle < SLERP_LERP {
            DVec4::ZERO
        } else {
            (vb - va * angle.cos()) / angle.sin()
        };
        Arc { a, b, angle, w }
    }
}

impl RotationSegment {
    /// The constants of a slerp segment, computed once for a path played at many times.
    fn arc(&self) -> Option<Arc> {
        match *self {
            RotationSegment::Slerp { q0, q1, .. } => Some(Arc::new(q0, q1)),
            _ => None,
        }
    }

    /// Rotation and its derivative (per second, component-wise); `arc` is [`Self::arc`].
    fn at(&self, arc: Option<&Arc>, t: f64) -> (DQuat, DVec4) {
        match *self {
            RotationSegment::Constant(q) => (q.normalize(), DVec4::ZERO),
            RotationSegment::Slerp { t0, t1, q0, q1 } => {
                let Arc { a, b, angle, w } = arc.copied().unwrap_or_else(|| Arc::new(q0, q1));
                if angle < SLERP_LERP {
                    return nlerp_at(a, b, t0, t1, t);
                }
                let (s, c) = (angle * param(t0, t1, t)).sin_cos();
                let va = DVec4::from(a);
                let q = va * c + w * s;
                let dq = (w * c - va * s) * (angle / (t1 - t0));
                (DQuat::from_vec4(q), dq)
            }
            RotationSegment::Nlerp { t0, t1, q0, q1 } => {
                let (a, b) = short_arc(q0, q1);
                nlerp_at(a, b, t0, t1, t)
            }
            RotationSegment::Cubic { t0, t1, controls } => {
                let (h, dh) = cubic_at(&controls, param(t0, t1, t));
                normalized(h, dh / (t1 - t0))
            }
        }
    }

    /// The rotation alone: [`Self::at`]'s first part, computed the same way.
    fn rotation_at(&self, arc: Option<&Arc>, t: f64) -> DQuat {
        match *self {
            RotationSegment::Constant(q) => q.normalize(),
            RotationSegment::Slerp { t0, t1, q0, q1 } => {
                let Arc { a, b, angle, w } = arc.copied().unwrap_or_else(|| Arc::new(q0, q1));
                let u = param(t0, t1, t);
                let (va, vb) = (DVec4::from(a), DVec4::from(b));
                if angle < SLERP_LERP {
                    return DQuat::from_vec4(va.lerp(vb, u) / va.lerp(vb, u).length());
                }
                let (s, c) = (angle * u).sin_cos();
                DQuat::from_vec4(va * c + w * s)
            }
            RotationSegment::Nlerp { t0, t1, q0, q1 } => {
                let (a, b) = short_arc(q0, q1);
                let h = DVec4::from(a).lerp(DVec4::from(b), param(t0, t1, t));
                DQuat::from_vec4(h / h.length())
            }
            RotationSegment::Cubic { t0, t1, controls } => {
                let h = bernstein::eval(&controls, param(t0, t1, t));
                DQuat::from_vec4(h / h.length())
            }
        }
    }

    /// Bounds of `|q'|` and `|q''|` over `[a, b]`, per second.
    fn derivative_bounds(&self, arc: Option<&Arc>, a: f64, b: f64) -> (f64, f64) {
        let dt = b - a;
        match *self {
            RotationSegment::Constant(_) => (0.0, 0.0),
            RotationSegment::Slerp { t0, t1, q0, q1 } => {
                let Arc {
                    a: qa,
                    b: qb,
                    angle,
                    ..
                } = arc.copied().unwrap_or_else(|| Arc::new(q0, q1));
                if angle < SLERP_LERP {
                    return nlerp_bounds(qa, qb, t0, t1, a, b);
                }
                // A great circle at the constant rate `angle / (t1 - t0)`.
                let rate = angle / (t1 - t0);
                (rate, rate * rate)
            }
            RotationSegment::Nlerp { t0, t1, q0, q1 } => {
                let (qa, qb) = short_arc(q0, q1);
                nlerp_bounds(qa, qb, t0, t1, a, b)
            }
            RotationSegment::Cubic { t0, t1, controls } => {
                if dt <= 0.0 {
                    return (0.0, 0.0);
                }
                let (mid, d1, d2) = cubic_bounds(&controls, param(t0, t1, a), param(t0, t1, b));
                let r = mid - 0.5 * d1;
                if r <= 0.0 {
                    return (f64::INFINITY, f64::INFINITY);
                }
                let (a1, a2) = (d1 / dt, d2 / (dt * dt));
                (a1 / r, a2 / r + 3.0 * a1 * a1 / (r * r))
            }
        }
    }
}

fn normalized(h: DVec4, dh: DVec4) -> (DQuat, DVec4) {
    let n = h.length();
    let q = h / n;
    (DQuat::from_vec4(q), (dh - q * q.dot(dh)) / n)
}

fn nlerp_at(a: DQuat, b: DQuat, t0: f64, t1: f64, t: f64) -> (DQuat, DVec4) {
    let u = param(t0, t1, t);
    let (va, vb) = (DVec4::from(a), DVec4::from(b));
    normalized(va.lerp(vb, u), (vb - va) / (t1 - t0))
}

/// `|q'|` and `|q''|` of a normalized lerp from unit `a` to unit `b` (dot >= 0) over the
/// times `[ta, tb]` of the segment `[t0, t1]`: a great circle, where `|q'| = psi'` and
/// `|q''| = sqrt(psi'^4 + psi''^2)` with `psi' = sin(al) / |A|^2`,
/// `psi'' = -sin(al) (|A|^2)' / |A|^4`, `|A|^2 = 1 - 2 u (1 - u) (1 - c)`,
/// `(|A|^2)' = 2 (2u - 1) (1 - c)`.
fn nlerp_bounds(a: DQuat, b: DQuat, t0: f64, t1: f64, ta: f64, tb: f64) -> (f64, f64) {
    let c = a.dot(b).clamp(-1.0, 1.0);
    let sin = (1.0 - c * c).max(0.0).sqrt();
    let (ua, ub) = (param(t0, t1, ta), param(t0, t1, tb));
    let n2 = |u: f64| 1.0 - 2.0 * u * (1.0 - u) * (1.0 - c);
    // |A|^2 is smallest at u = 1/2, else at the end nearer to it.
    let n2_min = if ua <= 0.5 && ub >= 0.5 {
        n2(0.5)
    } else {
        n2(ua).min(n2(ub))
    };
    let slope = 2.0 * (2.0 * ua - 1.0).abs().max((2.0 * ub - 1.0).abs()) * (1.0 - c);
    let dt = t1 - t0;
    let psi1 = sin / n2_min / dt;
    let psi2 = sin * slope / (n2_min * n2_min) / (dt * dt);
    (psi1, (psi1.powi(4) + psi2 * psi2).sqrt())
}

/// How much farther than the normalized slerp of two keys `q0`, `q1` (norms `n0`, `n1`) a
/// player that slerps them as stored may put a point, as a fraction of its distance from the
/// origin:
/// - the norm. The played quaternion's squared norm `N^2` stays within `max |n^2 - 1|` of 1
///   (its weights `s`, `t` have `s^2 + t^2 <= 1`). A player that builds the matrix from it
///   (three.js's `compose`, glam's `from_quat`) draws `N^2 R p + (1 - N^2) p`, off by
///   `|N^2 - 1| |R p - p| <= 2 sin(phi / 2) |N^2 - 1| |p|` for a turn by `phi`, where
///   `sin(phi / 2)` is the length of the vector part, largest where `|w|` is least along the
///   arc (0 where `w` changes sign, else at an end); one that applies `q p q*` scales by
///   `N^2`, off by `|N^2 - 1| |p|`;
/// - the timing. The angle is taken from the stored keys' dot `n0 n1 cos a`, not from the
///   normalized keys' `cos a`, and the keys' weights are off by their norms. The played
///   direction is `psi = atan2(r sin a, 1 + r cos a)` along the arc, with `r` the ratio of the
///   weights; `|d psi / d ln r| <= tan(a / 2) / 2`, and `ln r` is off by `|ln(n1 / n0)|` plus
///   at most `0.41 (pi / 2) |n0 n1 - 1|` (from `h = ln sin(u x) - ln sin((1 - u) x)`, whose
///   derivative is at most `0.41 x` for `x <= pi / 2`, over `x^2 / 2` moved by at most
///   `pi / 2` times `cos` is). The turn is twice `psi`.
pub fn slerp_excess(q0: DVec4, q1: DVec4) -> f64 {
    let (n0, n1) = (q0.length(), q1.length());
    let norm = (n0 * n0 - 1.0).abs().max((n1 * n1 - 1.0).abs());
    let dot = q0.dot(q1);
    let (w0, w1) = (q0.w / n0, if dot < 0.0 { -q1.w } else { q1.w } / n1);
    let vector = if w0 * w1 <= 0.0 {
        1.0
    } else {
        (1.0 - w0.abs().min(w1.abs()).powi(2)).max(0.0).sqrt()
    };
    let norm = norm * (2.0 * vector).max(1.0);
    let cos = (dot / (n0 * n1)).abs().min(1.0);
    // tan(a / 2) from cos a.
    let tan_half = ((1.0 - cos) / (1.0 + cos)).sqrt();
    let timing = tan_half * ((n1 / n0).ln().abs() + 0.65 * (n0 * n1 - 1.0).abs());
    norm + timing
}

/// A piece of a played path: its start, translation and rotation.
pub type Piece = (f64, TranslationSegment, RotationSegment);

/// The played motion over an interval: pieces `(start, translation, rotation)` in time order,
/// each up to the next one's start (the last up to `end`).
#[derive(Clone, Debug, PartialEq)]
pub struct PlayedPath {
    /// The pieces (private: the caches below are made from them).
    pieces: Vec<Piece>,
    /// The end of the last piece.
    end: f64,
    /// Each piece's [`RotationSegment::arc`].
    arcs: Vec<Option<Arc>>,
    /// Each piece's start (searched on its own: the pieces are large).
    starts: Vec<f64>,
    /// The piece last found ([`Hint`]).
    hint: Hint,
}

/// The index of the piece a path last found. The certificate samples each interval between
/// breaks many times over, all in one piece, so the piece found last is nearly always the
/// one looked for, and is tried first. Only a guess: any value gives the same answer. It is
/// shared by the threads that read one path (relaxed loads and stores: no order is needed).
#[derive(Debug, Default)]
struct Hint(std::sync::atomic::AtomicUsize);

impl Hint {
    fn get(&self) -> usize {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }

    fn set(&self, k: usize) {
        self.0.store(k, std::sync::atomic::Ordering::Relaxed);
    }
}

impl Clone for Hint {
    fn clone(&self) -> Self {
        Hint(self.get().into())
    }
}

impl PartialEq for Hint {
    /// Hints are no part of the path.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl PlayedPath {
    /// The path of `pieces` (at least one, in time order) up to `end`.
    pub fn new(pieces: Vec<Piece>, end: f64) -> Self {
        let arcs = pieces.iter().map(|p| p.2.arc()).collect();
        let starts = pieces.iter().map(|p| p.0).collect();
        PlayedPath {
            pieces,
            end,
            arcs,
            starts,
            hint: Hint::default(),
        }
    }

    fn index(&self, t: f64, side: Side) -> usize {
        match side {
            Side::After => self.index_within(t, |s| s <= t),
            Side::Before => self.index_within(t, |s| s < t),
        }
    }

    /// The last piece whose start is `within`, or the first where none is: the piece found
    /// last first, else looked for near where `t` would be if the pieces were of equal length
    /// (sampled animations).
    fn index_within(&self, t: f64, within: impl Fn(f64) -> bool + Copy) -> usize {
        let n = self.pieces.len();
        let h = self.hint.get();
        let found = |len: usize| search::is_prefix_len(&self.starts, within, len);
        if h < n && (found(h + 1) || (h == 0 && found(0))) {
            return h;
        }
        let (s0, span) = (self.starts[0], self.end - self.starts[0]);
        let guess = search::even_guess(t, s0, span, n);
        let k = search::prefix_len(&self.starts, within, guess);
        let k = k.saturating_sub(1).min(n - 1);
        self.hint.set(k);
        k
    }

    fn piece(&self, t: f64, side: Side) -> &Piece {
        &self.pieces[self.index(t, side)]
    }

    /// The rotation a piece over `[a, b]` holds, as written (not normalized), where it holds one.
    pub(crate) fn held_rotation(&self, a: f64, b: f64) -> Option<DQuat> {
        match self.piece(0.5 * (a + b), Side::After).2 {
            RotationSegment::Constant(q) => Some(q),
            _ => None,
        }
    }

    /// [`PieceBounds`] over `[a, b]`, an interval without breaks.
    pub(crate) fn piece_bounds(&self, a: f64, b: f64) -> PieceBounds {
        let k = self.index(0.5 * (a + b), Side::After);
        let (_, tr, rot) = &self.pieces[k];
        let (q1, q2) = rot.derivative_bounds(self.arcs[k].as_ref(), a, b);
        PieceBounds {
            turn_rate: 2.0 * q1,
            turn_accel: 2.0 * (q2 + q1 * q1),
            translation: tr.component_bounds(a, b),
        }
    }
}

impl RigidPath for PlayedPath {
    fn norm_excess(&self, a: f64, b: f64) -> f64 {
        let (_, _, rot) = self.piece(0.5 * (a + b), Side::After);
        match rot {
            RotationSegment::Slerp { q0, q1, .. } => {
                slerp_excess(DVec4::from(*q0), DVec4::from(*q1))
            }
            _ => 0.0,
        }
    }

    fn state(&self, t: f64, side: Side) -> RigidState {
        let k = self.index(t, side);
        let (_, tr, rot) = &self.pieces[k];
        let (p, v) = tr.at(t);
        let (q, dq) = rot.at(self.arcs[k].as_ref(), t);
        let w = DQuat::from_vec4(dq) * q.conjugate();
        RigidState {
            rotation: q,
            translation: p,
            angular_velocity: 2.0 * DVec3::new(w.x, w.y, w.z),
            velocity: v,
        }
    }

    fn pose(&self, t: f64, side: Side) -> (DQuat, DVec3) {
        let k = self.index(t, side);
        let (_, tr, rot) = &self.pieces[k];
        (rot.rotation_at(self.arcs[k].as_ref(), t), tr.value_at(t))
    }

    fn domain(&self) -> (f64, f64) {
        (self.starts[0], self.end)
    }

    fn breaks(&self, a: f64, b: f64) -> Vec<f64> {
        // The starts are in time order: those inside, found by bisection (a long animation's
        // path has thousands, and short intervals of it are certified many times).
        let lo = self.starts.partition_point(|&s| s <= a);
        let hi = self.starts.partition_point(|&s| s < b);
        self.starts[lo..hi.max(lo)].to_vec()
    }

    fn accel_bound(&self, a: f64, b: f64, y: DVec3) -> f64 {
        let k = self.index(0.5 * (a + b), Side::After);
        let (_, tr, rot) = &self.pieces[k];
        let (q1, q2) = rot.derivative_bounds(self.arcs[k].as_ref(), a, b);
        let r = y.length();
        if r == 0.0 {
            return tr.accel_bound(a, b);
        }
        // For slerp (`|q''| = |q'|^2`) this is `w^2 |y|` with `w = 2 |q'|`: exact.
        tr.accel_bound(a, b) + 2.0 * r * (q2 + q1 * q1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The piece a time falls in, by the rule [`PlayedPath::index`] follows, counted over
    /// every start: the last piece starting at or before `t` (`After`) or before it (`Before`),
    /// the first piece for earlier times.
    fn counted(starts: &[f64], t: f64, side: Side) -> usize {
        let k = starts
            .iter()
            .filter(|&&s| match side {
                Side::After => s <= t,
                Side::Before => s < t,
            })
            .count();
        k.saturating_sub(1)
    }

    #[test]
    fn the_piece_found_is_the_one_counted_whatever_was_found_before() {
        // Uneven pieces (the guess by equal lengths misses), one of zero length.
        let starts = [0.0, 0.1, 0.15, 0.15, 0.7, 0.71, 1.3, 2.0, 2.05];
        let still = TranslationSegment::Constant(DVec3::ZERO);
        let held = RotationSegment::Constant(DQuat::IDENTITY);
        let path = PlayedPath::new(starts.iter().map(|&s| (s, still, held)).collect(), 2.5);
        let mut times: Vec<f64> = starts.to_vec();
        times.extend([
            -1.0,
            0.05,
            0.12,
            0.5,
            0.705,
            1.0,
            1.99,
            2.01,
            2.3,
            2.5,
            9.0,
            f64::NAN,
        ]);
        // In order, backwards and jumping about, so the piece found last is every kind of guess.
        let mut order: Vec<f64> = times.clone();
        order.extend(times.iter().rev());
        order.extend(
            times
                .iter()
                .step_by(3)
                .chain(times.iter().skip(1).step_by(2)),
        );
        for &t in &order {
            for side in [Side::After, Side::Before] {
                assert_eq!(
                    path.index(t, side),
                    counted(&starts, t, side),
                    "t = {t}, {side:?}"
                );
            }
        }
    }
}
