//! Rational Bézier motions (Eq. 14): `Q^(t) = sum_i B_i^n(t) w^_i q^_i`.

use glam::DVec3;

use super::degeneracy::check_nondegenerate;
use super::piecewise::{BezierPiece, PiecewiseBezier};
use super::{check_controls, Motion, MotionError};
use crate::math::bernstein;
use crate::math::dual::Dual;
use crate::math::dual_quat::{qconj, qmul, quat_to_vec4, DualQuat};
use crate::math::pose::Pose;

/// A rational Bézier motion of degree `n = poses - 1` in dual-quaternion space (degree `2n`
/// in its point trajectories), with the parameter `[0, 1]` mapped onto
/// `[start, start + duration]` s (`start` 0 unless [`BezierMotion::delayed`]).
///
/// # Examples
///
/// The paper's Fig. 5 motion built from its control poses is the one its spec file gives; its
/// dual weights add a translation that vanishes at both ends.
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::{BezierMotion, Dual, Motion, Pose, SpecFile};
///
/// let poses = vec![
///     Pose::IDENTITY,
///     Pose::new(DQuat::from_rotation_z(70f64.to_radians()), DVec3::new(6.0, 9.0, 3.0)),
///     Pose::new(
///         DQuat::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), 2.0),
///         DVec3::new(15.0, 7.0, -3.0),
///     ),
///     Pose::new(DQuat::from_xyzw(0.5, 0.5, 0.5, 0.5), DVec3::new(21.0, 0.0, 2.0)),
/// ];
/// let weights = vec![Dual::ONE, Dual::new(1.0, 3.0), Dual::new(1.0, -2.0), Dual::ONE];
/// let m = BezierMotion::try_new(poses, weights, 3.0)?;
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
/// let fig5 = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let d = m.pose(1.2).translation - fig5.pose(1.2).translation;
/// assert!(d.length() < 1e-12);
/// assert!(m.dual_weight_offset(0.0).length() < 1e-12 && m.dual_weight_offset(1.5).length() > 0.1);
/// assert_eq!(m.delayed(1.0).domain(), (1.0, 4.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct BezierMotion {
    poses: Vec<Pose>,
    weights: Vec<Dual>,
    start: f64,
    duration: f64,
    curve: PiecewiseBezier,
}

impl BezierMotion {
    /// Builds the motion from control poses (used as given: the sign of each rotation is the
    /// caller's choice, which the spec makes continuous unless `keep_signs`) and their dual
    /// weights.
    ///
    /// # Errors
    ///
    /// [`MotionError::TooFewPoses`] for fewer than two poses; [`MotionError::Weight`] for a
    /// weight count that is not the pose count, or a weight whose real part is zero or which is
    /// not finite; [`MotionError::Duration`] for a duration that is not positive and finite;
    /// [`MotionError::Degenerate`] where `Q(t)` vanishes or nearly vanishes on the domain.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{BezierMotion, Dual, MotionError, Pose};
    ///
    /// let poses = vec![Pose::IDENTITY; 2];
    /// let zero = vec![Dual::ONE, Dual::new(0.0, 1.0)];
    /// let e = BezierMotion::try_new(poses.clone(), zero, 1.0).unwrap_err();
    /// assert_eq!(e, MotionError::Weight { index: 1 });
    /// let e = BezierMotion::try_new(poses, vec![Dual::ONE; 2], -1.0).unwrap_err();
    /// assert_eq!(e, MotionError::Duration(-1.0));
    /// ```
    pub fn try_new(
        poses: Vec<Pose>,
        weights: Vec<Dual>,
        duration: f64,
    ) -> Result<Self, MotionError> {
        check_controls(poses.len(), &weights, duration, 2)?;
        let controls = poses
            .iter()
            .zip(&weights)
            .map(|(p, &w)| DualQuat::from_pose(p).weighted(w))
            .collect();
        let curve = PiecewiseBezier::new(vec![BezierPiece::new(0.0, duration, controls)]);
        check_nondegenerate(&curve)?;
        Ok(BezierMotion {
            poses,
            weights,
            start: 0.0,
            duration,
            curve,
        })
    }

    /// The same motion starting at `start` seconds instead of 0 (a finite time).
    pub fn delayed(self, start: f64) -> BezierMotion {
        let controls = self.curve.pieces()[0].controls.clone();
        let curve = PiecewiseBezier::new(vec![BezierPiece::new(
            start,
            start + self.duration,
            controls,
        )]);
        BezierMotion {
            start,
            curve,
            ..self
        }
    }

    /// When the motion starts, in seconds.
    pub fn start(&self) -> f64 {
        self.start
    }

    /// The control poses `C_i`.
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// The dual weights `w^_i`.
    pub fn weights(&self) -> &[Dual] {
        &self.weights
    }

    /// The duration in seconds.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The degree `n` in dual-quaternion space.
    pub fn degree(&self) -> usize {
        self.poses.len() - 1
    }

    /// The translation that the dual parts of the weights add (Eqs. 36-37):
    /// `sum_i w0_i B_i^n(s) (q_i Q* - Q q_i*) / (Q Q*)` with `Q = sum_i B_i^n(s) w_i q_i`,
    /// `s = (t - start) / duration`. Zero at both ends.
    pub fn dual_weight_offset(&self, t: f64) -> DVec3 {
        let n = self.degree();
        let s = ((t - self.start) / self.duration).clamp(0.0, 1.0);
        let q: Vec<_> = self
            .poses
            .iter()
            .map(|p| quat_to_vec4(p.rotation))
            .collect();
        let big_q = (0..=n).fold(glam::DVec4::ZERO, |acc, i| {
            acc + bernstein::basis(n, i, s) * self.weights[i].re * q[i]
        });
        let num = (0..=n).fold(glam::DVec4::ZERO, |acc, i| {
            let term = qmul(q[i], qconj(big_q)) - qmul(big_q, qconj(q[i]));
            acc + self.weights[i].du * bernstein::basis(n, i, s) * term
        });
        num.truncate() / big_q.length_squared()
    }
}

impl Motion for BezierMotion {
    fn curve(&self) -> &PiecewiseBezier {
        &self.curve
    }
}
