//! C2 interpolating motions (the paper's Fig. 6): a clamped B-spline in dual-quaternion space
//! through key poses with dual weights at given times.

use super::bspline::BSplineMotion;
use super::piecewise::PiecewiseBezier;
use super::{Motion, MotionError};
use crate::math::banded::BandMatrix;
use crate::math::bspline::{averaged_knots, basis_funs, find_span};
use crate::math::dual::Dual;
use crate::math::dual_quat::DualQuat;
use crate::math::pose::Pose;

/// A key pose: where the motion must be at `time`, with the dual weight of its dual quaternion.
///
/// # Examples
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::{Dual, Key, Pose};
///
/// let key = Key {
///     time: 1.5,
///     pose: Pose::new(DQuat::from_rotation_z(0.5), DVec3::new(2.0, 0.0, 0.0)),
///     weight: Dual::ONE,
/// };
/// assert_eq!(key.pose.transform_point(DVec3::ZERO), DVec3::new(2.0, 0.0, 0.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    /// Time in seconds.
    pub time: f64,
    /// The pose at that time (sign of the rotation as the caller chose).
    pub pose: Pose,
    /// The dual weight `w^_k`.
    pub weight: Dual,
}

/// A motion through key poses: the clamped B-spline of degree `p` whose control dual
/// quaternions `P^_i` solve `sum_i N_{i,p}(t_k) P^_i = w^_k q^_k` for every key, with the key
/// times as parameters and interior knots by averaging (The NURBS Book, Eq. 9.8). It passes
/// through every key pose exactly, and is `C^(p-1)` (C2 for the default cubic).
///
/// # Examples
///
/// Through four keys, each met at its time:
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::{Dual, InterpolatingMotion, Key, Motion, Pose};
///
/// let keys: Vec<Key> = [0.0, 1.0, 2.5, 4.0]
///     .iter()
///     .enumerate()
///     .map(|(i, &time)| Key {
///         time,
///         pose: Pose::new(DQuat::from_rotation_y(0.5 * i as f64), DVec3::new(time, 1.0, 0.0)),
///         weight: Dual::ONE,
///     })
///     .collect();
/// let m = InterpolatingMotion::try_new(keys.clone(), 3)?;
/// assert_eq!(m.domain(), (0.0, 4.0));
/// for k in &keys {
///     assert!((m.pose(k.time).translation - k.pose.translation).length() < 1e-12);
/// }
/// assert_eq!(m.spline().degree(), 3);
/// # Ok::<(), ratmotion::MotionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct InterpolatingMotion {
    keys: Vec<Key>,
    spline: BSplineMotion,
}

impl InterpolatingMotion {
    /// Solves for the spline through `keys` (at least two, times strictly increasing). The
    /// degree is lowered to `keys - 1` when there are fewer keys than `degree + 1`.
    ///
    /// # Errors
    ///
    /// [`MotionError::TooFewPoses`] for fewer than two keys; [`MotionError::Degree`] for
    /// degree 0; [`MotionError::NotFinite`] for a time that is not finite (or a solution that
    /// is not); [`MotionError::Weight`] for a weight whose real part is zero or not finite;
    /// [`MotionError::Times`] for times that do not increase strictly;
    /// [`MotionError::Singular`] when the interpolation system cannot be solved;
    /// [`MotionError::Degenerate`] where the solved spline's `Q(t)` vanishes.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{Dual, InterpolatingMotion, Key, MotionError, Pose};
    ///
    /// let key = |time| Key { time, pose: Pose::IDENTITY, weight: Dual::ONE };
    /// let e = InterpolatingMotion::try_new(vec![key(0.0), key(2.0), key(1.0)], 3).unwrap_err();
    /// assert_eq!(e, MotionError::Times { index: 2, value: 1.0, previous: 2.0 });
    /// // Two keys: the degree falls to 1.
    /// let line = InterpolatingMotion::try_new(vec![key(0.0), key(1.0)], 3)?;
    /// assert_eq!(line.spline().degree(), 1);
    /// # Ok::<(), MotionError>(())
    /// ```
    pub fn try_new(keys: Vec<Key>, degree: usize) -> Result<Self, MotionError> {
        if keys.len() < 2 {
            return Err(MotionError::TooFewPoses {
                needed: 2,
                found: keys.len(),
            });
        }
        if degree == 0 {
            return Err(MotionError::Degree);
        }
        for (index, k) in keys.iter().enumerate() {
            if !k.time.is_finite() {
                return Err(MotionError::NotFinite);
            }
            if k.weight.re == 0.0 || !k.weight.is_finite() {
                return Err(MotionError::Weight { index });
            }
            if index > 0 && k.time <= keys[index - 1].time {
                return Err(MotionError::Times {
                    index,
                    value: k.time,
                    previous: keys[index - 1].time,
                });
            }
        }
        let p = degree.min(keys.len() - 1);
        let m = keys.len();
        let times: Vec<f64> = keys.iter().map(|k| k.time).collect();
        let knots = averaged_knots(&times, p);
        let mut a = BandMatrix::new(m, p, p);
        for (row, &t) in times.iter().enumerate() {
            let span = find_span(&knots, p, m, t);
            for (j, v) in basis_funs(&knots, p, span, t).into_iter().enumerate() {
                let col = span - p + j;
                if v != 0.0 {
                    a.set(row, col, v);
                }
            }
        }
        let mut rhs: Vec<DualQuat> = keys
            .iter()
            .map(|k| DualQuat::from_pose(&k.pose).weighted(k.weight))
            .collect();
        a.solve(&mut rhs).map_err(MotionError::Singular)?;
        let spline = BSplineMotion::from_controls(p, knots, rhs)?;
        Ok(InterpolatingMotion { keys, spline })
    }

    /// The key poses.
    pub fn keys(&self) -> &[Key] {
        &self.keys
    }

    /// The B-spline motion that was solved for.
    pub fn spline(&self) -> &BSplineMotion {
        &self.spline
    }
}

impl Motion for InterpolatingMotion {
    fn curve(&self) -> &PiecewiseBezier {
        self.spline.curve()
    }

    fn breaks(&self, order: usize) -> Vec<f64> {
        self.spline.breaks(order)
    }
}
