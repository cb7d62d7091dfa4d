//! Rational B-spline motions (Eq. 15): `Q^(t) = sum_i N_{i,p}(t) w^_i q^_i` over a clamped,
//! non-decreasing knot vector.

use super::degeneracy::check_nondegenerate;
use super::piecewise::{BezierPiece, PiecewiseBezier};
use super::{check_controls, Motion, MotionError};
use crate::math::bspline::{extract_bezier, validate_knots};
use crate::math::dual::Dual;
use crate::math::dual_quat::DualQuat;
use crate::math::pose::Pose;

/// A rational B-spline motion of degree `p` in dual-quaternion space (a NURBS motion of degree
/// `2p`). Its knots are kept in seconds: the spec's knot domain is mapped linearly onto
/// `[0, duration]`.
///
/// # Examples
///
/// A cubic through six control poses on uniform knots: one Bézier piece per knot span, and
/// C2 at the interior knots:
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::{uniform_knots, BSplineMotion, Dual, Motion, Pose};
///
/// let poses: Vec<Pose> = (0..6)
///     .map(|i| Pose::new(DQuat::from_rotation_z(0.4 * i as f64), DVec3::new(i as f64, 0.0, 0.0)))
///     .collect();
/// let knots = uniform_knots(3, 6); // interior knots 1/3 and 2/3
/// let m = BSplineMotion::try_new(&poses, &[Dual::ONE; 6], 3, &knots, 3.0)?;
/// assert_eq!(m.curve().pieces().len(), 3);
/// assert_eq!(m.knots()[4], 1.0); // knots in seconds
/// assert_eq!(m.continuity_at(1.0), Some(2));
/// assert!((m.pose(3.0).translation.x - 5.0).abs() < 1e-12);
/// # Ok::<(), ratmotion::MotionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct BSplineMotion {
    degree: usize,
    knots: Vec<f64>,
    controls: Vec<DualQuat>,
    curve: PiecewiseBezier,
}

impl BSplineMotion {
    /// A B-spline motion from control poses with dual weights, a knot vector (any clamped
    /// domain), and a duration onto which the knot domain is mapped.
    ///
    /// # Errors
    ///
    /// [`MotionError::Degree`] for degree 0; [`MotionError::TooFewPoses`] for fewer than
    /// `degree + 1` poses; [`MotionError::Weight`] and [`MotionError::Duration`] as for
    /// [`BezierMotion::try_new`](crate::BezierMotion::try_new); [`MotionError::Knots`] for a
    /// knot vector that is not clamped and non-decreasing with `poses + degree + 1` knots;
    /// [`MotionError::Degenerate`] where `Q(t)` vanishes.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{BSplineMotion, Dual, MotionError, Pose};
    ///
    /// let poses = [Pose::IDENTITY; 4];
    /// let short = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]; // 6 knots; degree 2 needs 7
    /// let e = BSplineMotion::try_new(&poses, &[Dual::ONE; 4], 2, &short, 1.0).unwrap_err();
    /// assert!(matches!(e, MotionError::Knots(_)));
    /// let e = BSplineMotion::try_new(&poses, &[Dual::ONE; 4], 0, &short, 1.0).unwrap_err();
    /// assert_eq!(e, MotionError::Degree);
    /// ```
    pub fn try_new(
        poses: &[Pose],
        weights: &[Dual],
        degree: usize,
        knots: &[f64],
        duration: f64,
    ) -> Result<Self, MotionError> {
        if degree == 0 {
            return Err(MotionError::Degree);
        }
        check_controls(poses.len(), weights, duration, degree + 1)?;
        validate_knots(knots, degree, poses.len())?;
        let (k0, k1) = (knots[0], knots[knots.len() - 1]);
        let time_knots: Vec<f64> = knots
            .iter()
            .map(|&k| (k - k0) / (k1 - k0) * duration)
            .collect();
        let controls = poses
            .iter()
            .zip(weights)
            .map(|(p, &w)| DualQuat::from_pose(p).weighted(w))
            .collect();
        Self::from_controls(degree, time_knots, controls)
    }

    /// A B-spline motion from homogeneous control dual quaternions and knots in seconds.
    ///
    /// # Errors
    ///
    /// [`MotionError::Degree`] for degree 0; [`MotionError::TooFewPoses`] for fewer than
    /// `degree + 1` controls; [`MotionError::Knots`] for knots that do not fit;
    /// [`MotionError::NotFinite`] for a control that is not finite;
    /// [`MotionError::Degenerate`] where `Q(t)` vanishes.
    ///
    /// # Examples
    ///
    /// Rebuilt from another spline's controls and knots, the same motion:
    ///
    /// ```
    /// use ratmotion::{BSplineMotion, Motion, SpecFile};
    ///
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig6.json");
    /// let ratmotion::AnyMotion::Interpolate(m) = &SpecFile::load(path.as_ref())?.motions[0].motion
    /// else {
    ///     unreachable!("fig6 is an interpolating motion")
    /// };
    /// let s = m.spline();
    /// let (knots, controls) = (s.knots().to_vec(), s.controls().to_vec());
    /// let copy = BSplineMotion::from_controls(s.degree(), knots, controls)?;
    /// assert_eq!(copy.pose(2.0), s.pose(2.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_controls(
        degree: usize,
        knots: Vec<f64>,
        controls: Vec<DualQuat>,
    ) -> Result<Self, MotionError> {
        if degree == 0 {
            return Err(MotionError::Degree);
        }
        if controls.len() < degree + 1 {
            return Err(MotionError::TooFewPoses {
                needed: degree + 1,
                found: controls.len(),
            });
        }
        validate_knots(&knots, degree, controls.len())?;
        if controls.iter().any(|c| !c.is_finite()) {
            return Err(MotionError::NotFinite);
        }
        let pieces = extract_bezier(&knots, degree, &controls)
            .into_iter()
            .map(|s| BezierPiece::new(s.start, s.end, s.points))
            .collect();
        let curve = PiecewiseBezier::new(pieces);
        check_nondegenerate(&curve)?;
        Ok(BSplineMotion {
            degree,
            knots,
            controls,
            curve,
        })
    }

    /// The same motion with its knots moved by `start - knots[0]` seconds, so that it starts
    /// at `start` (a finite time).
    pub fn delayed(self, start: f64) -> BSplineMotion {
        let shift = start - self.knots[0];
        let knots = self.knots.iter().map(|k| k + shift).collect();
        let pieces = self
            .curve
            .pieces()
            .iter()
            .map(|p| BezierPiece::new(p.start + shift, p.end + shift, p.controls.clone()))
            .collect();
        BSplineMotion {
            knots,
            curve: PiecewiseBezier::new(pieces),
            ..self
        }
    }

    /// The degree `p` in dual-quaternion space.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The knot vector, in seconds.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The homogeneous control dual quaternions `w^_i q^_i`.
    pub fn controls(&self) -> &[DualQuat] {
        &self.controls
    }

    /// The continuity order at time `t` if it is a knot of multiplicity `m` inside the domain:
    /// `C^(p - m)`; `None` when `t` is not an interior knot.
    pub fn continuity_at(&self, t: f64) -> Option<usize> {
        let p = self.degree;
        let interior = &self.knots[p + 1..self.knots.len() - p - 1];
        // The knots do not decrease: the run equal to `t`, by bisection.
        let m = interior.partition_point(|&k| k <= t) - interior.partition_point(|&k| k < t);
        (m > 0).then(|| p - m)
    }
}

impl Motion for BSplineMotion {
    fn curve(&self) -> &PiecewiseBezier {
        &self.curve
    }

    fn breaks(&self, order: usize) -> Vec<f64> {
        let mut out: Vec<f64> = self
            .curve
            .breakpoints()
            .filter(|&t| self.continuity_at(t).is_some_and(|c| c <= order))
            .collect();
        out.dedup();
        out
    }
}
