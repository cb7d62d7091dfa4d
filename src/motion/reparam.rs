//! Reparameterization of a rational Bézier motion by its weights (Eqs. 26-29), and of a
//! rational B-spline motion by its weights and knots.

use super::bezier::BezierMotion;
use super::bspline::BSplineMotion;
use super::MotionError;

impl BezierMotion {
    /// The motion with every weight `w^_i` replaced by `lambda^(n-i) w^_i` (Eq. 27): the same
    /// path at another speed, `pose_new(t) = pose_old(s)` with `s = t / (lambda (1 - t) + t)`
    /// in the normalized parameter (MATH.md).
    ///
    /// `lambda` must be positive and finite: for a negative `lambda`, `s` runs from 0 through
    /// infinity to 1, covering the rest of the projective curve, which is another path (and
    /// the paper's identity holds only for `s` in `[0, 1]`).
    ///
    /// # Errors
    ///
    /// [`MotionError::Lambda`] for a `lambda` that is zero, negative or not finite; otherwise
    /// the errors of [`BezierMotion::try_new`] on the new weights (a weight that overflows).
    ///
    /// # Examples
    ///
    /// The same path, reached at other times:
    ///
    /// ```
    /// use ratmotion::{Motion, MotionError, SpecFile, AnyMotion};
    ///
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
    /// let AnyMotion::Bezier(m) = &SpecFile::load(path.as_ref())?.motions[0].motion else {
    ///     unreachable!("fig5 is a bezier motion")
    /// };
    /// let fast = m.reparameterize(2.0)?;
    /// let (t, lambda) = (0.4, 2.0); // normalized time
    /// let s = t / (lambda * (1.0 - t) + t);
    /// let d = fast.pose(3.0 * t).translation - m.pose(3.0 * s).translation;
    /// assert!(d.length() < 1e-9);
    /// assert_eq!(m.reparameterize(0.0).unwrap_err(), MotionError::Lambda(0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn reparameterize(&self, lambda: f64) -> Result<BezierMotion, MotionError> {
        check_lambda(lambda)?;
        let n = self.degree();
        let weights = self
            .weights()
            .iter()
            .enumerate()
            .map(|(i, &w)| w * lambda.powi(i32::try_from(n - i).unwrap_or(i32::MAX)))
            .collect();
        BezierMotion::try_new(self.poses().to_vec(), weights, self.duration())
            .map(|m| m.delayed(self.start()))
    }
}

impl BSplineMotion {
    /// The same path at another speed, by the same rational change of parameter as
    /// [`BezierMotion::reparameterize`] over the knot domain: in normalized time `u`,
    /// `pose_new(u) = pose_old(u / (lambda (1 - u) + u))`. Each knot `k` moves to
    /// `k lambda / (1 - k + k lambda)` and each homogeneous control `i` of degree `p` is scaled
    /// by `prod_{j=i+1}^{i+p} (lambda (1 - k_j) + k_j)` over the new knots `k_j` (real and dual
    /// parts alike). With the knots of a Bézier (`p + 1` zeros, `p + 1` ones) that is
    /// `lambda^(p-i)`, Eq. 27.
    ///
    /// # Errors
    ///
    /// [`MotionError::Lambda`] for a `lambda` that is zero, negative or not finite; otherwise
    /// the errors of [`BSplineMotion::from_controls`] on the new controls.
    ///
    /// # Examples
    ///
    /// ```
    /// use ratmotion::{uniform_knots, BSplineMotion, Dual, Motion, MotionError, Pose};
    /// use glam::{DQuat, DVec3};
    ///
    /// let poses: Vec<Pose> = (0..5)
    ///     .map(|i| Pose::new(DQuat::from_rotation_y(0.3 * i as f64), DVec3::splat(i as f64)))
    ///     .collect();
    /// let m = BSplineMotion::try_new(&poses, &[Dual::ONE; 5], 3, &uniform_knots(3, 5), 2.0)?;
    /// let slow = m.reparameterize(0.5)?;
    /// assert_eq!(slow.domain(), m.domain());
    /// assert!((slow.pose(2.0).translation - m.pose(2.0).translation).length() < 1e-12);
    /// assert_eq!(m.reparameterize(-1.0).unwrap_err(), MotionError::Lambda(-1.0));
    /// # Ok::<(), MotionError>(())
    /// ```
    pub fn reparameterize(&self, lambda: f64) -> Result<BSplineMotion, MotionError> {
        check_lambda(lambda)?;
        let p = self.degree();
        let old = self.knots();
        let (k0, k1) = (old[0], old[old.len() - 1]);
        let normalized: Vec<f64> = old
            .iter()
            .map(|&k| {
                let u = (k - k0) / (k1 - k0);
                (u * lambda / (1.0 - u + u * lambda)).clamp(0.0, 1.0)
            })
            .collect();
        let h = |s: f64| lambda * (1.0 - s) + s;
        let controls = self
            .controls()
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let f: f64 = normalized[i + 1..=i + p].iter().map(|&s| h(s)).product();
                c.weighted(crate::math::dual::Dual::real(f))
            })
            .collect();
        let knots = normalized.iter().map(|&s| k0 + s * (k1 - k0)).collect();
        BSplineMotion::from_controls(p, knots, controls)
    }
}

/// Refuses a reparameterization factor that is zero, negative or not finite.
pub fn check_lambda(lambda: f64) -> Result<(), MotionError> {
    if lambda > 0.0 && lambda.is_finite() {
        Ok(())
    } else {
        Err(MotionError::Lambda(lambda))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dual::Dual;
    use crate::math::pose::Pose;
    use crate::motion::Motion;
    use glam::{DQuat, DVec3};

    #[test]
    fn a_reparameterized_bspline_plays_the_same_poses_at_the_moved_times() {
        // Degree 3, seven controls with dual weights, uneven interior knots over 2 s.
        let poses: Vec<Pose> = (0..7)
            .map(|i| {
                let x = f64::from(i);
                Pose {
                    rotation: DQuat::from_axis_angle(
                        DVec3::new(1.0, x, 2.0 - x).normalize(),
                        0.4 * x,
                    ),
                    translation: DVec3::new(x, (0.7 * x).sin(), 0.2 * x * x),
                }
            })
            .collect();
        let weights: Vec<Dual> = (0..7)
            .map(|i| Dual::new(1.0 + 0.3 * f64::from(i % 3), 0.2 * f64::from(i % 2)))
            .collect();
        let knots = [0.0, 0.0, 0.0, 0.0, 0.15, 0.5, 0.55, 1.0, 1.0, 1.0, 1.0];
        let m = BSplineMotion::try_new(&poses, &weights, 3, &knots, 2.0).unwrap();
        for lambda in [0.25, 0.7, 3.0] {
            let r = m.reparameterize(lambda).unwrap();
            for k in 0..=40 {
                let u = f64::from(k) / 40.0;
                let s = u / (lambda * (1.0 - u) + u);
                let (a, b) = (r.pose(2.0 * u), m.pose(2.0 * s));
                assert!(
                    (a.translation - b.translation).length() < 1e-9,
                    "lambda {lambda}, u {u}: {a:?} vs {b:?}"
                );
                assert!(a.rotation.dot(b.rotation).abs() > 1.0 - 1e-12);
            }
        }
    }
}
