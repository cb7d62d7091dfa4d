//! A piecewise Bézier curve of homogeneous dual quaternions over a time domain.

use crate::math::bernstein;
use crate::math::dual_quat::DualQuat;

/// Which piece to use at a breakpoint between two pieces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The piece that ends at the breakpoint (left limit).
    Before,
    /// The piece that starts at the breakpoint (right limit).
    After,
}

/// One Bézier piece on the time interval `[start, end]` (seconds).
#[derive(Clone, Debug, PartialEq)]
pub struct BezierPiece {
    /// Start time.
    pub start: f64,
    /// End time (`> start`).
    pub end: f64,
    /// The weighted control dual quaternions `w^_i q^_i` (degree = `len - 1`).
    pub controls: Vec<DualQuat>,
    hodograph: Vec<DualQuat>,
}

impl BezierPiece {
    /// A piece from its interval and control dual quaternions (at least two).
    pub fn new(start: f64, end: f64, controls: Vec<DualQuat>) -> Self {
        let hodograph = bernstein::hodograph(&controls);
        BezierPiece {
            start,
            end,
            controls,
            hodograph,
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

    /// `Q^` and `dQ^/dt` at time `t`.
    pub fn eval(&self, t: f64) -> (DualQuat, DualQuat) {
        let u = self.local(t);
        let q = bernstein::eval(&self.controls, u);
        let dq = bernstein::eval(&self.hodograph, u) * (1.0 / (self.end - self.start));
        (q, dq)
    }
}

/// Bézier pieces joined end to end in time.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseBezier {
    pieces: Vec<BezierPiece>,
}

impl PiecewiseBezier {
    /// Joins pieces; each must start where the previous one ends. At least one piece.
    pub fn new(pieces: Vec<BezierPiece>) -> Self {
        debug_assert!(!pieces.is_empty());
        debug_assert!(pieces.windows(2).all(|w| w[0].end == w[1].start));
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

    /// `Q^(t)` and `dQ^/dt` per second.
    pub fn eval(&self, t: f64, side: Side) -> (DualQuat, DualQuat) {
        self.pieces[self.piece_index(t, side)].eval(t)
    }
}
