//! The affine control structure of a rational motion (Eqs. 13, 16-18): the control matrices
//! `H_k` and the point trajectories they give, exact rational Bézier curves of degree `2n`.

use glam::{DMat4, DVec3, DVec4};

use super::piecewise::{BezierPiece, PiecewiseBezier};
use crate::math::bernstein;
use crate::math::dual_quat::{qconj, qmul, DualQuat};

/// The bilinear form `F(A^, B^) P = A P B* + P4 (A0 B* - A B0*)` on the homogeneous point
/// `P = (p, P4)` stored as the quaternion `(p, P4)`. On `A^ = B^ = Q^` it gives the displaced
/// point times `|Q|^2` and, in `w`, the weight `P4 |Q|^2`.
fn bilinear(a: &DualQuat, b: &DualQuat, p: DVec4) -> DVec4 {
    qmul(qmul(a.real, p), qconj(b.real))
        + p.w * (qmul(a.dual, qconj(b.real)) - qmul(a.real, qconj(b.dual)))
}

/// The `2n + 1` control matrices `H_k = sum_{i+j=k} C(n,i) C(n,j) / C(2n,k) F(Q^_i, Q^_j)` of a
/// Bézier piece with weighted controls `Q^_i` (Eq. 18). They act on `(x, y, z, 1)`; the last
/// row gives the weight.
pub fn control_matrices(controls: &[DualQuat]) -> Vec<DMat4> {
    let n = controls.len() - 1;
    bernstein::product_coefficients(n, |i, j| {
        let cols = [DVec4::X, DVec4::Y, DVec4::Z, DVec4::W]
            .map(|e| bilinear(&controls[i], &controls[j], e));
        DMat4::from_cols(cols[0], cols[1], cols[2], cols[3])
    })
}

/// One piece of a point trajectory: a rational Bézier curve on `[start, end]` seconds with
/// homogeneous control points `(w x, w y, w z, w)`.
#[derive(Clone, Debug, PartialEq)]
pub struct RationalBezierPiece {
    /// Start time in seconds.
    pub start: f64,
    /// End time in seconds.
    pub end: f64,
    /// Homogeneous control points `H_k P`.
    pub points: Vec<DVec4>,
}

impl RationalBezierPiece {
    /// The degree (`2n`).
    pub fn degree(&self) -> usize {
        self.points.len() - 1
    }

    /// The Cartesian point at time `t` (clamped to the piece).
    pub fn eval(&self, t: f64) -> DVec3 {
        let u = ((t - self.start) / (self.end - self.start)).clamp(0.0, 1.0);
        let h = bernstein::eval(&self.points, u);
        h.truncate() / h.w
    }
}

fn piece_trajectory(piece: &BezierPiece, point: DVec3) -> RationalBezierPiece {
    let p = point.extend(1.0);
    RationalBezierPiece {
        start: piece.start,
        end: piece.end,
        points: control_matrices(&piece.controls)
            .into_iter()
            .map(|h| h * p)
            .collect(),
    }
}

/// The exact trajectory of the model point `point` under a motion: one rational Bézier piece
/// of degree `2n` per Bézier piece of the motion.
pub fn point_trajectory(curve: &PiecewiseBezier, point: DVec3) -> Vec<RationalBezierPiece> {
    curve
        .pieces()
        .iter()
        .map(|piece| piece_trajectory(piece, point))
        .collect()
}
