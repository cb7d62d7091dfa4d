//! Rational motions: curves in the space of dual quaternions and the poses they define.
//!
//! Every motion here is, after Bézier extraction, a [`PiecewiseBezier`] in time (seconds):
//! a rational Bézier motion is one piece, a rational B-spline motion one piece per non-empty
//! knot span. The [`Motion`] trait gives the homogeneous dual quaternion, its time derivative
//! and the pose for any of them, so baking, sampling and verification take any motion.

mod bezier;
mod bspline;
mod control;
mod degeneracy;
mod interpolate;
mod piecewise;
mod reparam;

pub use bezier::BezierMotion;
pub use bspline::BSplineMotion;
pub use control::{control_matrices, point_trajectory, RationalBezierPiece};
pub use degeneracy::DEGENERACY_THRESHOLD;
pub use interpolate::{InterpolatingMotion, Key};
pub use piecewise::{BezierPiece, PiecewiseBezier, Side};
pub use reparam::check_lambda;

use glam::DQuat;

use crate::math::bspline::KnotError;
use crate::math::dual_quat::{qconj, qmul, DualQuat};
use crate::math::pose::{Pose, PoseDeriv};

/// Why a motion cannot be built.
///
/// # Examples
///
/// One pose is too few; a rotation and its negative with equal weights make `Q(t)` vanish
/// half-way:
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::{BezierMotion, Dual, MotionError, Pose};
///
/// let one = BezierMotion::try_new(vec![Pose::IDENTITY], vec![Dual::ONE], 1.0);
/// assert_eq!(one.unwrap_err(), MotionError::TooFewPoses { needed: 2, found: 1 });
///
/// let flipped = Pose::new(-DQuat::IDENTITY, DVec3::ZERO);
/// let e = BezierMotion::try_new(vec![Pose::IDENTITY, flipped], vec![Dual::ONE; 2], 1.0);
/// let e = e.unwrap_err();
/// assert!(matches!(e, MotionError::Degenerate { time, .. } if (time - 0.5).abs() < 1e-3));
/// assert!(e.to_string().contains("undefined near t = 0.5"));
/// ```
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// `Q(t)` vanishes, or comes within `DEGENERACY_THRESHOLD` (1e-6) of vanishing relative to
    /// the weighted control quaternions there (opposite weights or opposite rotations): the
    /// rotation is undefined at that time.
    #[error(
        "the motion is undefined near t = {time:.6} s: |Q(t)| falls to {ratio:.1e} of the \
         control quaternions' scale there (the limit is {limit:.0e}; opposite weights or \
         opposite rotations make Q(t) = 0)",
        limit = DEGENERACY_THRESHOLD
    )]
    Degenerate {
        /// Time in seconds at which `|Q(t)|` is smallest (within the flagged region).
        time: f64,
        /// `|Q(t)| / sum_i B_i(t) |Q_i|` there.
        ratio: f64,
    },
    /// Fewer poses than the motion needs.
    #[error("needs at least {needed} poses, found {found}")]
    TooFewPoses {
        /// The minimum.
        needed: usize,
        /// The number given.
        found: usize,
    },
    /// A weight's real part is zero or a weight is not finite.
    #[error("weight {index} has a zero or non-finite real part; it must be non-zero")]
    Weight {
        /// Index of the pose.
        index: usize,
    },
    /// A degree of zero.
    #[error("degree must be at least 1")]
    Degree,
    /// A duration that is not a positive finite number.
    #[error("duration must be a positive finite number of seconds, found {0}")]
    Duration(f64),
    /// Interpolation times that do not increase strictly.
    #[error("times must increase strictly: pose {index} is at {value} s, not after {previous} s")]
    Times {
        /// Index of the pose.
        index: usize,
        /// Its time.
        value: f64,
        /// The time before it.
        previous: f64,
    },
    /// A knot vector that does not fit.
    #[error(transparent)]
    Knots(#[from] KnotError),
    /// The interpolation system could not be solved.
    #[error("the interpolation system is singular at key {0}")]
    Singular(usize),
    /// A reparameterization factor that is not positive and finite (zero has a message of
    /// its own).
    #[error("{}", lambda_message(*.0))]
    Lambda(f64),
    /// A value that is not finite (for example a huge weight times a huge translation).
    #[error("a control value is not finite")]
    NotFinite,
}

fn lambda_message(lambda: f64) -> String {
    if lambda == 0.0 {
        "lambda must not be 0: it makes every weight but the last zero (w_i -> 0^(n-i) w_i), \
         and the motion collapses onto its end pose"
            .to_string()
    } else {
        format!(
            "lambda must be a positive finite number, found {lambda} (a negative lambda runs \
             the parameter through infinity: another path, not a reparameterization)"
        )
    }
}

/// The checks control poses with weights share: at least `needed` poses, one weight each with
/// a non-zero finite real part, and a positive finite duration.
fn check_controls(
    poses: usize,
    weights: &[crate::math::dual::Dual],
    duration: f64,
    needed: usize,
) -> Result<(), MotionError> {
    if poses < needed {
        return Err(MotionError::TooFewPoses {
            needed,
            found: poses,
        });
    }
    if weights.len() != poses {
        return Err(MotionError::Weight {
            index: weights.len().min(poses),
        });
    }
    if let Some(index) = weights.iter().position(|w| w.re == 0.0 || !w.is_finite()) {
        return Err(MotionError::Weight { index });
    }
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(MotionError::Duration(duration));
    }
    Ok(())
}

/// A rigid-body motion over a time domain, given as a curve of homogeneous dual quaternions.
///
/// Implementors give [`Motion::curve`] (and [`Motion::breaks`] where they are not smooth);
/// everything else follows from it. Baking, sampling and verification take any `Motion`.
///
/// # Examples
///
/// A two-pose Bézier motion (the identity, then 4 units along x), one pose at a time and a
/// batch at once:
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::{BezierMotion, Dual, Motion, Pose};
///
/// let end = Pose::new(DQuat::IDENTITY, DVec3::new(4.0, 0.0, 0.0));
/// let m = BezierMotion::try_new(vec![Pose::IDENTITY, end], vec![Dual::ONE; 2], 2.0)?;
/// assert_eq!(m.domain(), (0.0, 2.0));
/// assert!((m.pose(1.0).translation.x - 2.0).abs() < 1e-12);
/// assert_eq!(m.pose(5.0), m.pose(2.0)); // clamped to the domain
///
/// let times = [0.0, 0.5, 1.0, 1.5, 2.0];
/// let mut out = [Pose::IDENTITY; 5];
/// m.poses_into(&times, &mut out);
/// assert!((out[4].translation - end.translation).length() < 1e-12);
/// # Ok::<(), ratmotion::MotionError>(())
/// ```
pub trait Motion {
    /// The motion as Bézier pieces in time (seconds).
    fn curve(&self) -> &PiecewiseBezier;

    /// The time domain `[start, end]` in seconds.
    fn domain(&self) -> (f64, f64) {
        self.curve().domain()
    }

    /// Times inside the domain where the motion is only `C^k` for some `k <= order`: where
    /// a key must sit (order 0, the corners, for LINEAR keys; order 1 for CUBICSPLINE keys,
    /// whose tangents jump there). Default: none, the motion is smooth.
    fn breaks(&self, order: usize) -> Vec<f64> {
        let _ = order;
        Vec::new()
    }

    /// The homogeneous dual quaternion `Q^(t)` (time clamped to the domain).
    fn eval(&self, t: f64) -> DualQuat {
        self.curve().eval(t, Side::After).0
    }

    /// `Q^(t)` and `dQ^/dt` per second; at a breakpoint, `side` picks the piece.
    fn eval_deriv(&self, t: f64, side: Side) -> (DualQuat, DualQuat) {
        self.curve().eval(t, side)
    }

    /// The pose at time `t` (clamped to the domain).
    fn pose(&self, t: f64) -> Pose {
        pose_of(&self.eval(t))
    }

    /// The poses at many times, written into `out` (which must be as long as `times`), without
    /// allocating. Fastest for increasing times.
    ///
    /// # Panics
    /// When `out` is shorter than `times`.
    fn poses_into(&self, times: &[f64], out: &mut [Pose]) {
        assert!(out.len() >= times.len(), "out is shorter than times");
        let curve = self.curve();
        let pieces = curve.pieces();
        let mut hint = 0;
        for (&t, o) in times.iter().zip(out.iter_mut()) {
            hint = curve.piece_index_near(hint, t);
            // Construction checked |Q| > 0 on the whole domain.
            *o = pieces[hint].value(t).to_pose_unchecked();
        }
    }

    /// [`Motion::poses_into`] on all cores for large batches (chunks of 16384 times; the
    /// result is the same whatever the thread count).
    fn poses_into_par(&self, times: &[f64], out: &mut [Pose])
    where
        Self: Sync,
    {
        use rayon::prelude::*;
        const CHUNK: usize = 16384;
        assert!(out.len() >= times.len(), "out is shorter than times");
        if times.len() <= CHUNK {
            return self.poses_into(times, out);
        }
        out[..times.len()]
            .par_chunks_mut(CHUNK)
            .zip(times.par_chunks(CHUNK))
            .for_each(|(o, t)| self.poses_into(t, o));
    }

    /// The pose and its time derivative (MATH.md, "Derivatives").
    fn pose_deriv(&self, t: f64, side: Side) -> (Pose, PoseDeriv) {
        let (q, dq) = self.eval_deriv(t, side);
        pose_and_deriv(&q, &dq)
    }
}

/// The pose of a dual quaternion that a motion's construction checked to be non-degenerate.
fn pose_of(q: &DualQuat) -> Pose {
    q.to_pose()
        .expect("motion invariant: |Q(t)| > 0 on the domain, checked when it was built")
}

/// Pose and pose derivative from `Q^`, `Q^'`:
/// `u' = (Q' - (u.Q') u) / |Q|`,
/// `d' = 2 vec(Q0' Q* + Q0 Q'*) / (Q.Q) - 2 (Q.Q') d / (Q.Q)`.
pub fn pose_and_deriv(q: &DualQuat, dq: &DualQuat) -> (Pose, PoseDeriv) {
    let pose = pose_of(q);
    let n2 = q.real.length_squared();
    let n = n2.sqrt();
    let u = q.real / n;
    let du = (dq.real - u.dot(dq.real) * u) / n;
    let d = pose.translation;
    let dd = 2.0 * (qmul(dq.dual, qconj(q.real)) + qmul(q.dual, qconj(dq.real))).truncate() / n2
        - 2.0 * q.real.dot(dq.real) * d / n2;
    (
        pose,
        PoseDeriv {
            rotation: du,
            translation: dd,
        },
    )
}

/// Negates each quaternion whose dot product with the previous one (as already adjusted) is
/// negative: the short way round between consecutive controls (MATH.md).
pub fn continuous_signs(rotations: &mut [DQuat]) {
    for i in 1..rotations.len() {
        if rotations[i].dot(rotations[i - 1]) < 0.0 {
            rotations[i] = -rotations[i];
        }
    }
}
