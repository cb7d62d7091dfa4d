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
#[derive(Clone, Debug, PartialEq)]
pub struct InterpolatingMotion {
    keys: Vec<Key>,
    spline: BSplineMotion,
}

impl InterpolatingMotion {
    /// Solves for the spline through `keys` (at least two, times strictly increasing). The
    /// degree is lowered to `keys - 1` when there are fewer keys than `degree + 1`.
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
