//! Reparameterization of a rational Bézier motion by its weights (Eqs. 26-29).

use super::bezier::BezierMotion;
use super::MotionError;

impl BezierMotion {
    /// The motion with every weight `w^_i` replaced by `lambda^(n-i) w^_i` (Eq. 27): the same
    /// path at another speed, `pose_new(t) = pose_old(s)` with `s = t / (lambda (1 - t) + t)`
    /// in the normalized parameter (MATH.md).
    ///
    /// `lambda` must be positive and finite: for a negative `lambda`, `s` runs from 0 through
    /// infinity to 1, covering the rest of the projective curve, which is another path (and
    /// the paper's identity holds only for `s` in `[0, 1]`).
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
