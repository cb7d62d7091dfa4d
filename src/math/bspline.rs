//! B-spline bases over clamped knot vectors: span search, the basis functions (Cox-de Boor,
//! The NURBS Book A2.1-A2.2), knot insertion (Boehm, A5.1), Bézier extraction, and knot
//! placement by averaging (Eq. 9.8).

use super::bernstein::Vector;

/// Why a knot vector does not define a clamped B-spline of the given degree and size.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KnotError {
    /// The vector's length is not `controls + degree + 1`.
    #[error("expected {expected} knots (poses + degree + 1), found {found}")]
    Count {
        /// `controls + degree + 1`.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A knot is not a finite number.
    #[error("knot {index} is not finite")]
    NotFinite {
        /// Index of the knot.
        index: usize,
    },
    /// A knot is smaller than the one before it.
    #[error("knots must not decrease: knot {index} ({value}) is below knot {} ({previous})", index - 1)]
    Decreasing {
        /// Index of the offending knot.
        index: usize,
        /// Its value.
        value: f64,
        /// The value before it.
        previous: f64,
    },
    /// The first or last `degree + 1` knots are not all equal.
    #[error("the knot vector must be clamped: the first and the last {0} knots must be equal")]
    NotClamped(usize),
    /// An interior knot is repeated more than `degree` times (the curve would break apart).
    #[error(
        "interior knot {value} is repeated {multiplicity} times; at most the degree ({degree}) is allowed"
    )]
    Multiplicity {
        /// The knot value.
        value: f64,
        /// How often it appears.
        multiplicity: usize,
        /// The degree.
        degree: usize,
    },
    /// The domain `[first, last]` has zero length.
    #[error("the knot vector spans no interval (first knot equals last)")]
    Empty,
}

/// Checks that `knots` is a clamped, non-decreasing knot vector for `controls` control points
/// of degree `degree`, with interior multiplicities at most `degree`.
pub fn validate_knots(knots: &[f64], degree: usize, controls: usize) -> Result<(), KnotError> {
    let expected = controls + degree + 1;
    if knots.len() != expected {
        return Err(KnotError::Count {
            expected,
            found: knots.len(),
        });
    }
    for (index, k) in knots.iter().enumerate() {
        if !k.is_finite() {
            return Err(KnotError::NotFinite { index });
        }
    }
    for index in 1..knots.len() {
        if knots[index] < knots[index - 1] {
            return Err(KnotError::Decreasing {
                index,
                value: knots[index],
                previous: knots[index - 1],
            });
        }
    }
    let m = knots.len();
    if knots[..=degree].iter().any(|&k| k != knots[0])
        || knots[m - degree - 1..].iter().any(|&k| k != knots[m - 1])
    {
        return Err(KnotError::NotClamped(degree + 1));
    }
    if knots[0] == knots[m - 1] {
        return Err(KnotError::Empty);
    }
    let interior = &knots[degree + 1..m - degree - 1];
    let mut i = 0;
    while i < interior.len() {
        let value = interior[i];
        let multiplicity = interior[i..].iter().take_while(|&&k| k == value).count();
        if multiplicity > degree {
            return Err(KnotError::Multiplicity {
                value,
                multiplicity,
                degree,
            });
        }
        i += multiplicity;
    }
    Ok(())
}

/// The uniform clamped knot vector on `[0, 1]` for `controls` control points of degree `degree`
/// (the knots a `bspline` spec gets when it gives none).
///
/// `controls` must be at least `degree + 1` (a clamped B-spline needs that many).
///
/// # Examples
///
/// ```
/// use ratmotion::uniform_knots;
///
/// assert_eq!(
///     uniform_knots(2, 5),
///     [0.0, 0.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0, 1.0, 1.0]
/// );
/// assert_eq!(uniform_knots(3, 4), [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
/// ```
pub fn uniform_knots(degree: usize, controls: usize) -> Vec<f64> {
    let spans = controls - degree;
    let mut knots = vec![0.0; degree + 1];
    knots.extend((1..spans).map(|i| i as f64 / spans as f64));
    knots.extend(std::iter::repeat_n(1.0, degree + 1));
    knots
}

/// Knots by averaging the parameters (The NURBS Book, Eq. 9.8): clamped at the first and last
/// parameter, interior knot `j` the mean of `params[j..j + degree]`.
pub fn averaged_knots(params: &[f64], degree: usize) -> Vec<f64> {
    let m = params.len();
    let mut knots = vec![params[0]; degree + 1];
    for j in 1..m - degree {
        let sum: f64 = params[j..j + degree].iter().sum();
        knots.push(sum / degree as f64);
    }
    knots.extend(std::iter::repeat_n(params[m - 1], degree + 1));
    knots
}

/// The span index `k` with `knots[k] <= u < knots[k+1]` (the last non-empty span for `u` at
/// the right end), for a clamped vector of `controls` control points. `u` is clamped to the
/// domain.
pub fn find_span(knots: &[f64], degree: usize, controls: usize, u: f64) -> usize {
    let n = controls - 1;
    if u >= knots[n + 1] {
        // The last span of positive length.
        let mut k = n;
        while k > degree && knots[k] == knots[k + 1] {
            k -= 1;
        }
        return k;
    }
    if u <= knots[degree] {
        let mut k = degree;
        while k < n && knots[k + 1] == knots[k] {
            k += 1;
        }
        return k;
    }
    // Binary search in [degree, n].
    let (mut lo, mut hi) = (degree, n + 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if u < knots[mid] {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// The `degree + 1` non-zero basis functions `N_{span-degree..=span, degree}(u)` (A2.2).
pub fn basis_funs(knots: &[f64], degree: usize, span: usize, u: f64) -> Vec<f64> {
    let mut n = vec![0.0; degree + 1];
    let mut left = vec![0.0; degree + 1];
    let mut right = vec![0.0; degree + 1];
    n[0] = 1.0;
    for j in 1..=degree {
        left[j] = u - knots[span + 1 - j];
        right[j] = knots[span + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            let temp = n[r] / (right[r + 1] + left[j - r]);
            n[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        n[j] = saved;
    }
    n
}

/// A Bézier piece of a B-spline: its parameter interval and its `degree + 1` control points.
#[derive(Clone, Debug, PartialEq)]
pub struct BezierSegment<T> {
    /// Start of the parameter interval.
    pub start: f64,
    /// End of the parameter interval.
    pub end: f64,
    /// Control points on that interval.
    pub points: Vec<T>,
}

/// Splits a clamped B-spline into its Bézier pieces, one per non-empty span, by inserting every
/// interior knot up to multiplicity `degree` (The NURBS Book, A5.6: each span's controls are
/// computed from the previous span's as the knots are inserted, in time linear in the number
/// of spans). The knots must pass [`validate_knots`].
pub fn extract_bezier<T: Vector>(
    knots: &[f64],
    degree: usize,
    ctrl: &[T],
) -> Vec<BezierSegment<T>> {
    let p = degree;
    let m = knots.len() - 1;
    let mut out = Vec::new();
    let mut q: Vec<T> = ctrl[..=p].to_vec();
    let (mut a, mut b) = (p, p + 1);
    let mut alphas = vec![0.0; p];
    while b < m {
        let i = b;
        while b < m && knots[b + 1] == knots[b] {
            b += 1;
        }
        let mult = b - i + 1;
        let mut next = vec![q[p]; p + 1];
        if mult < p {
            let numer = knots[b] - knots[a];
            for j in (mult + 1..=p).rev() {
                alphas[j - mult - 1] = numer / (knots[a + j] - knots[a]);
            }
            let r = p - mult;
            for j in 1..=r {
                let save = r - j;
                let s = mult + j;
                for k in (s..=p).rev() {
                    let alpha = alphas[k - s];
                    q[k] = q[k] * alpha + q[k - 1] * (1.0 - alpha);
                }
                next[save] = q[p];
            }
        }
        out.push(BezierSegment {
            start: knots[a],
            end: knots[b],
            points: q,
        });
        if b < m {
            // The next span's last controls are the spline's own.
            for (k, x) in next.iter_mut().enumerate().skip(p.saturating_sub(mult)) {
                *x = ctrl[b - p + k];
            }
            a = b;
            b += 1;
        }
        q = next;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_matches_the_nurbs_book_example() {
        // The NURBS Book Ex. 2.3: U = {0,0,0,1,2,3,4,4,5,5,5}, p = 2, u = 5/2.
        let knots = [0., 0., 0., 1., 2., 3., 4., 4., 5., 5., 5.];
        let span = find_span(&knots, 2, 8, 2.5);
        assert_eq!(span, 4);
        let n = basis_funs(&knots, 2, span, 2.5);
        let expected = [1.0 / 8.0, 6.0 / 8.0, 1.0 / 8.0];
        for (a, b) in n.iter().zip(expected) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn bezier_pieces_equal_the_basis_sum_at_every_multiplicity() {
        // Interior knots of every multiplicity up to the degree, spans of uneven lengths; each
        // piece at its own parameters against the sum of the basis functions (A2.2).
        for p in 1..=4usize {
            let mut knots = vec![0.0; p + 1];
            for (i, &u) in [0.1, 0.35, 0.4, 0.8].iter().enumerate() {
                knots.extend(std::iter::repeat_n(u, 1 + i % p));
            }
            knots.extend(std::iter::repeat_n(1.0, p + 1));
            let n = knots.len() - p - 1;
            let ctrl: Vec<f64> = (0..n).map(|i| ((i * 7 + 3) % 11) as f64 - 5.0).collect();
            let pieces = extract_bezier(&knots, p, &ctrl);
            assert_eq!(pieces.len(), 5, "degree {p}");
            for piece in &pieces {
                for j in 0..=8 {
                    let v = f64::from(j) / 8.0;
                    let u = piece.start + (piece.end - piece.start) * v;
                    let span = find_span(&knots, p, n, u);
                    let basis = basis_funs(&knots, p, span, u);
                    let sum: f64 = (0..=p).map(|k| basis[k] * ctrl[span - p + k]).sum();
                    let got = crate::math::bernstein::eval(&piece.points, v);
                    assert!(
                        (got - sum).abs() < 1e-12,
                        "degree {p} at {u}: {got} vs {sum}"
                    );
                }
            }
        }
    }

    #[test]
    fn spans_at_the_ends_and_at_repeated_knots() {
        let knots = [0., 0., 0., 1., 1., 2., 2., 2.];
        assert_eq!(find_span(&knots, 2, 5, 0.0), 2);
        assert_eq!(find_span(&knots, 2, 5, 1.0), 4);
        assert_eq!(find_span(&knots, 2, 5, 2.0), 4);
        assert_eq!(find_span(&knots, 2, 5, 0.999), 2);
    }

    #[test]
    fn knot_errors() {
        assert!(matches!(
            validate_knots(&[0., 0., 1., 1.], 1, 3),
            Err(KnotError::Count { expected: 5, .. })
        ));
        assert!(matches!(
            validate_knots(&[0., 0., 0.7, 0.5, 1., 1.], 1, 4),
            Err(KnotError::Decreasing { index: 3, .. })
        ));
        assert!(matches!(
            validate_knots(&[0., 0.1, 0.5, 1., 1.], 1, 3),
            Err(KnotError::NotClamped(2))
        ));
        assert!(matches!(
            validate_knots(&[0., 0., 0.5, 0.5, 1., 1.], 1, 4),
            Err(KnotError::Multiplicity { .. })
        ));
        assert!(validate_knots(&uniform_knots(3, 7), 3, 7).is_ok());
    }

    #[test]
    fn averaging_knots_follow_eq_9_8() {
        let k = averaged_knots(&[0.0, 1.0, 3.0, 4.0, 7.0], 3);
        assert_eq!(k, vec![0., 0., 0., 0., 8.0 / 3.0, 7., 7., 7., 7.]);
    }
}
