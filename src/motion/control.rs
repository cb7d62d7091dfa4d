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
///
/// # Panics
/// When `controls` is empty.
///
/// # Examples
///
/// A cubic motion has 7 control matrices; the first maps a point to where the motion puts
/// it at the start, times the weight in the last row:
///
/// ```
/// use glam::{DVec3, DVec4};
/// use ratmotion::{control_matrices, Motion, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
/// let motion = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let h = control_matrices(&motion.curve().pieces()[0].controls);
/// assert_eq!(h.len(), 7);
/// let p = DVec3::new(1.0, 2.0, 3.0);
/// let hp = h[0] * DVec4::new(p.x, p.y, p.z, 1.0);
/// let start = motion.pose(0.0).transform_point(p);
/// assert!((hp.truncate() / hp.w - start).length() < 1e-12);
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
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
///
/// # Examples
///
/// ```
/// use glam::DVec3;
/// use ratmotion::{point_trajectory, Motion, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
/// let motion = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let piece = &point_trajectory(motion.curve(), DVec3::ZERO)[0];
/// assert_eq!((piece.start, piece.end, piece.degree()), (0.0, 3.0, 6));
/// let end = piece.points[6].truncate() / piece.points[6].w;
/// assert!((end - DVec3::new(21.0, 0.0, 2.0)).length() < 1e-12); // the last control pose's
/// assert!((piece.eval(3.0) - end).length() < 1e-12);
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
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
///
/// # Examples
///
/// The exact rational curve and the pose applied to the point are two routes to one path:
///
/// ```
/// use glam::DVec3;
/// use ratmotion::{point_trajectory, Motion, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig6.json");
/// let motion = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let p = DVec3::new(0.5, -1.0, 2.0);
/// let trajectory = point_trajectory(motion.curve(), p);
/// for t in [0.3, 1.7, 2.5, 4.9] {
///     let piece = trajectory.iter().find(|c| c.start <= t && t <= c.end).unwrap();
///     let direct = motion.pose(t).transform_point(p);
///     assert!((piece.eval(t) - direct).length() < 1e-9);
/// }
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
pub fn point_trajectory(curve: &PiecewiseBezier, point: DVec3) -> Vec<RationalBezierPiece> {
    curve
        .pieces()
        .iter()
        .map(|piece| piece_trajectory(piece, point))
        .collect()
}
