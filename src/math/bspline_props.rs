//! Property tests of the B-spline basis on random knot vectors (with repeated knots): the basis
//! functions sum to one and are never negative, and Bézier extraction (knot insertion) gives
//! what the direct sum of basis functions gives.

use proptest::prelude::*;

use super::bspline::{basis_funs, find_span};
use crate::strategies::{bspline, knots};
use crate::{DualQuat, Motion};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn bspline_basis_sums_to_one(p in 1usize..=6, extra in 0usize..=8,
                                 picks in prop::collection::vec(any::<u32>(), 1..8),
                                 s in 0.0..=1.0f64) {
        let controls = p + 1 + extra;
        let k = knots(p, controls, -1.0, 2.0, &picks);
        let u = -1.0 + 3.0 * s;
        let span = find_span(&k, p, controls, u);
        let n = basis_funs(&k, p, span, u);
        let sum: f64 = n.iter().sum();
        prop_assert!((sum - 1.0).abs() < 1e-13, "sum {sum}");
        prop_assert!(n.iter().all(|&v| v >= -1e-15));
    }

    /// Bézier extraction (knot insertion) against the direct sum of basis functions.
    #[test]
    fn bspline_pieces_equal_the_basis_sum((m, k, duration) in bspline(), s in 0.0..=1.0f64) {
        let p = m.degree();
        let (k0, k1) = (k[0], k[k.len() - 1]);
        let u = k0 + s * (k1 - k0);
        let t = s * duration;
        let span = find_span(&k, p, m.controls().len(), u);
        let n = basis_funs(&k, p, span, u);
        let direct = n.iter().enumerate().fold(DualQuat::ZERO, |acc, (j, &v)| {
            acc + m.controls()[span - p + j] * v
        });
        let via_pieces = m.eval(t);
        let scale = m.controls().iter().fold(0.0f64, |a, c| a.max(c.max_abs()));
        prop_assert!((via_pieces - direct).max_abs() < 1e-11 * scale);
    }
}
