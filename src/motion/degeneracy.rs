//! Detecting where `Q(t)` vanishes, over the whole domain, before anything is sampled.
//!
//! On a piece with weighted controls `Q_i`, the measure is
//! `rho(t) = |Q(t)| / sum_i B_i^n(t) |Q_i|`, in `[0, 1]`: the size of `Q` against the size its
//! terms could have had. It is scale-free, and unchanged by the reparameterization of Eq. 27
//! (both sides gain the factor `(lambda(1-t)+t)^n`). Rounding in `Q(t)` is about `1e-16` of the
//! denominator, so where `rho` is tiny the rotation is lost in rounding.
//!
//! The test is exact up to rounding: `|Q|^2 - tau^2 (sum B_i |Q_i|)^2` is a polynomial of
//! degree `2n` whose Bernstein coefficients bound it from below; where any is negative the
//! interval is split (de Casteljau) until the polynomial is proven positive or a point where
//! it is negative is found.

use super::piecewise::{BezierPiece, PiecewiseBezier};
use super::MotionError;
use crate::math::bernstein;

/// The smallest accepted `|Q(t)| / sum_i B_i(t) |Q_i|`. Below it a motion is refused as
/// degenerate (the rotation would turn by about a radian per `1e-6` of the piece's time).
pub const DEGENERACY_THRESHOLD: f64 = 1e-6;

/// Checks every piece of a curve; the error names the time at which `rho` is smallest in the
/// first region found below the threshold.
pub fn check_nondegenerate(curve: &PiecewiseBezier) -> Result<(), MotionError> {
    for piece in curve.pieces() {
        if piece.controls.iter().any(|c| !c.is_finite()) {
            return Err(MotionError::NotFinite);
        }
        if let Some(u) = first_low_point(piece) {
            let (u, ratio) = refine_minimum(piece, u);
            return Err(MotionError::Degenerate {
                time: piece.start + u * (piece.end - piece.start),
                ratio,
            });
        }
    }
    Ok(())
}

fn rho(piece: &BezierPiece, u: f64) -> f64 {
    let q: Vec<f64> = piece.controls.iter().map(|c| c.real.length()).collect();
    let denom = bernstein::eval(&q, u);
    let reals: Vec<glam::DVec4> = piece.controls.iter().map(|c| c.real).collect();
    let num = bernstein::eval(&reals, u).length();
    if denom > 0.0 {
        num / denom
    } else {
        0.0
    }
}

/// A local parameter where `rho < tau`, if any.
fn first_low_point(piece: &BezierPiece) -> Option<f64> {
    let n = piece.degree();
    let c = &piece.controls;
    let a: Vec<f64> = c.iter().map(|q| q.real.length()).collect();
    let tau2 = DEGENERACY_THRESHOLD * DEGENERACY_THRESHOLD;
    let coeffs =
        bernstein::product_coefficients(n, |i, j| c[i].real.dot(c[j].real) - tau2 * a[i] * a[j]);
    let scale = bernstein::product_coefficients(n, |i, j| a[i] * a[j]);
    let max_scale = scale.iter().fold(0.0f64, |m, v| m.max(*v));
    if max_scale == 0.0 {
        return Some(0.0);
    }
    search(&coeffs, 0.0, 1.0, 0)
}

fn search(coeffs: &[f64], a: f64, b: f64, depth: u32) -> Option<f64> {
    if coeffs.iter().all(|&c| c >= 0.0) {
        return None;
    }
    if coeffs[0] < 0.0 {
        return Some(a);
    }
    if coeffs[coeffs.len() - 1] < 0.0 {
        return Some(b);
    }
    if depth >= 52 {
        // The interval is at the resolution of f64: its end values are non-negative and the
        // coefficients differ from them only by rounding.
        return None;
    }
    let (left, right) = bernstein::subdivide(coeffs, 0.5);
    let mid = 0.5 * (a + b);
    search(&left, a, mid, depth + 1).or_else(|| search(&right, mid, b, depth + 1))
}

/// The minimum of `rho` near `u` (golden-section search on a small bracket), for the message.
fn refine_minimum(piece: &BezierPiece, u: f64) -> (f64, f64) {
    let h = 1e-3;
    let (mut lo, mut hi) = ((u - h).max(0.0), (u + h).min(1.0));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let x1 = hi - g * (hi - lo);
        let x2 = lo + g * (hi - lo);
        if rho(piece, x1) < rho(piece, x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    [u, 0.5 * (lo + hi)]
        .into_iter()
        .map(|x| (x, rho(piece, x)))
        .fold((u, f64::INFINITY), |m, v| if v.1 < m.1 { v } else { m })
}
