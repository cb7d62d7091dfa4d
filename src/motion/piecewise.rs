//! A piecewise Bézier curve of homogeneous dual quaternions over a time domain.

use crate::math::bernstein;
use crate::math::dual_quat::DualQuat;

/// Which piece to use at a breakpoint between two pieces.
///
/// # Examples
///
/// At a knot of multiplicity `degree`, a B-spline motion is only C0: the velocity has a
/// limit from each side.
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::{BSplineMotion, Dual, Motion, Pose, Side};
///
/// let corner = Pose::new(DQuat::IDENTITY, DVec3::new(1.0, 0.0, 0.0));
/// let end = Pose::new(DQuat::IDENTITY, DVec3::new(1.0, 1.0, 0.0));
/// let knots = [0.0, 0.0, 0.5, 1.0, 1.0];
/// let poses = [Pose::IDENTITY, corner, end];
/// let m = BSplineMotion::try_new(&poses, &[Dual::ONE; 3], 1, &knots, 2.0)?;
/// let (_, before) = m.pose_deriv(1.0, Side::Before);
/// let (_, after) = m.pose_deriv(1.0, Side::After);
/// assert!((before.translation - DVec3::X).length() < 1e-12);
/// assert!((after.translation - DVec3::Y).length() < 1e-12);
/// assert_eq!(m.breaks(0), [1.0]);
/// # Ok::<(), ratmotion::MotionError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The piece that ends at the breakpoint (left limit).
    Before,
    /// The piece that starts at the breakpoint (right limit).
    After,
}

/// One Bézier piece on the time interval `[start, end]` (seconds).
///
/// # Examples
///
/// A motion's pieces, evaluated on their own:
///
/// ```
/// use ratmotion::{Motion, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
/// let motion = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let piece = &motion.curve().pieces()[0];
/// assert_eq!((piece.start, piece.end, piece.degree()), (0.0, 3.0, 3));
/// assert_eq!(piece.local(1.5), 0.5);
/// let (q, _dq) = piece.eval(1.5);
/// assert_eq!(q.to_pose(), Some(motion.pose(1.5)));
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct BezierPiece {
    /// Start time.
    pub start: f64,
    /// End time (`> start`).
    pub end: f64,
    /// The weighted control dual quaternions `w^_i q^_i` (degree = `len - 1`).
    pub controls: Vec<DualQuat>,
    hodograph: Vec<DualQuat>,
    /// Power-basis coefficients in the local parameter, for fast batch evaluation (only for
    /// degrees up to [`MONOMIAL_MAX_DEGREE`], where their rounding stays near f64 epsilon).
    monomial: Vec<DualQuat>,
    inv_len: f64,
}

/// Up to this degree the batch path evaluates the power form (Horner); above it, the
/// Bernstein form, whose conditioning does not grow with the degree.
pub const MONOMIAL_MAX_DEGREE: usize = 8;

fn to_monomial(p: &[DualQuat]) -> Vec<DualQuat> {
    // a_k = C(n, k) sum_i (-1)^(k-i) C(k, i) p_i
    let n = p.len() - 1;
    (0..=n)
        .map(|k| {
            let mut acc = DualQuat::ZERO;
            for (i, &pi) in p.iter().enumerate().take(k + 1) {
                let sign = if (k - i) % 2 == 0 { 1.0 } else { -1.0 };
                acc += pi * (sign * bernstein::binomial(k, i));
            }
            acc * bernstein::binomial(n, k)
        })
        .collect()
}

impl BezierPiece {
    /// A piece from its interval and control dual quaternions (at least two).
    pub fn new(start: f64, end: f64, controls: Vec<DualQuat>) -> Self {
        let hodograph = bernstein::hodograph(&controls);
        let monomial = if controls.len() <= MONOMIAL_MAX_DEGREE + 1 {
            to_monomial(&controls)
        } else {
            Vec::new()
        };
        BezierPiece {
            start,
            end,
            controls,
            hodograph,
            monomial,
            inv_len: 1.0 / (end - start),
        }
    }

    /// The degree in dual-quaternion space (`n`; point trajectories have degree `2n`).
    pub fn degree(&self) -> usize {
        self.controls.len() - 1
    }

    /// The local parameter `u` in `[0, 1]` of time `t`.
    pub fn local(&self, t: f64) -> f64 {
        ((t - self.start) / (self.end - self.start)).clamp(0.0, 1.0)
    }

    /// `Q^` at time `t`, without the derivative: the power form by Horner's rule for low
    /// degrees, the Bernstein form otherwise.
    #[inline]
    pub fn value(&self, t: f64) -> DualQuat {
        let u = ((t - self.start) * self.inv_len).clamp(0.0, 1.0);
        match self.monomial.split_last() {
            Some((&last, rest)) => {
                let mut acc = last;
                for &a in rest.iter().rev() {
                    acc = DualQuat::new(acc.real * u + a.real, acc.dual * u + a.dual);
                }
                acc
            }
            None => bernstein::eval(&self.controls, u),
        }
    }

    /// `Q^` and `dQ^/dt` at time `t`.
    pub fn eval(&self, t: f64) -> (DualQuat, DualQuat) {
        let u = self.local(t);
        let q = bernstein::eval(&self.controls, u);
        let dq = bernstein::eval(&self.hodograph, u) * (1.0 / (self.end - self.start));
        (q, dq)
    }
}

/// Bézier pieces joined end to end in time.
///
/// # Examples
///
/// The interpolating motion of the paper's Fig. 6, a cubic B-spline through five keys, is
/// two pieces that meet at its one interior knot:
///
/// ```
/// use ratmotion::{Motion, Side, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig6.json");
/// let curve = SpecFile::load(path.as_ref())?.motions[0].motion.curve().clone();
/// assert_eq!(curve.domain(), (0.0, 5.0));
/// let breaks: Vec<f64> = curve.breakpoints().collect();
/// assert_eq!((breaks.len(), curve.pieces().len()), (1, 2));
/// let t = breaks[0];
/// assert_eq!(curve.piece_index(t, Side::Before), 0);
/// assert_eq!(curve.piece_index(t, Side::After), 1);
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseBezier {
    pieces: Vec<BezierPiece>,
}

impl PiecewiseBezier {
    /// Joins pieces; each must start where the previous one ends. At least one piece.
    ///
    /// # Panics
    ///
    /// Where `pieces` is empty, or a piece does not start where the one before it ends.
    pub fn new(pieces: Vec<BezierPiece>) -> Self {
        assert!(!pieces.is_empty(), "a piecewise Bezier curve needs a piece");
        assert!(
            pieces.windows(2).all(|w| w[0].end == w[1].start),
            "each piece starts where the one before it ends"
        );
        PiecewiseBezier { pieces }
    }

    /// The pieces, in time order.
    pub fn pieces(&self) -> &[BezierPiece] {
        &self.pieces
    }

    /// `[start, end]` in seconds.
    pub fn domain(&self) -> (f64, f64) {
        (self.pieces[0].start, self.pieces[self.pieces.len() - 1].end)
    }

    /// The times where one piece meets the next.
    pub fn breakpoints(&self) -> impl Iterator<Item = f64> + '_ {
        self.pieces[1..].iter().map(|p| p.start)
    }

    /// The index of the piece holding time `t` (clamped to the domain); at a breakpoint,
    /// `side` chooses.
    pub fn piece_index(&self, t: f64, side: Side) -> usize {
        let n = self.pieces.len();
        // First piece whose end is > t (After) or >= t (Before).
        let idx = self.pieces.partition_point(|p| match side {
            Side::After => p.end <= t,
            Side::Before => p.end < t,
        });
        idx.min(n - 1)
    }

    /// The piece holding `t`, searching forward from `hint` first (cheap for increasing times).
    #[inline]
    pub fn piece_index_near(&self, hint: usize, t: f64) -> usize {
        let n = self.pieces.len();
        let mut i = hint.min(n - 1);
        if self.pieces[i].start <= t {
            while i + 1 < n && self.pieces[i].end <= t {
                i += 1;
                if i > hint + 4 {
                    return self.piece_index(t, Side::After);
                }
            }
            i
        } else {
            self.piece_index(t, Side::After)
        }
    }

    /// `Q^(t)` and `dQ^/dt` per second.
    pub fn eval(&self, t: f64, side: Side) -> (DualQuat, DualQuat) {
        self.pieces[self.piece_index(t, side)].eval(t)
    }
}
