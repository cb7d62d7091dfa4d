//! Bernstein polynomials: evaluation of Bézier forms, subdivision, and the coefficients of
//! products of two Bézier forms.

use std::ops::{Add, Mul};

/// Values that Bézier forms can have as control points: a real vector space.
pub trait Vector: Copy + Add<Output = Self> + Mul<f64, Output = Self> {}
impl<T: Copy + Add<Output = T> + Mul<f64, Output = T>> Vector for T {}

/// The binomial coefficient `C(n, k)` as an `f64` (exact up to `n = 60` or so, then rounded).
pub fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let k = k.min(n - k);
    let mut c = 1.0;
    for i in 0..k {
        c = c * (n - i) as f64 / (i + 1) as f64;
    }
    c.round()
}

/// The Bernstein basis polynomial `B_i^n(u) = C(n, i) u^i (1-u)^(n-i)`.
pub fn basis(n: usize, i: usize, u: f64) -> f64 {
    binomial(n, i) * powi(u, i) * powi(1.0 - u, n - i)
}

fn powi(x: f64, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, _| acc * x)
}

/// `sum_i B_i^n(u) p_i` for `n = p.len() - 1 >= 0`, by the Horner-like scheme
/// (`O(n)`, no allocation). Accurate for `u` in `[0, 1]`, exact at the ends.
pub fn eval<T: Vector>(p: &[T], u: f64) -> T {
    let n = p.len() - 1;
    if n == 0 {
        return p[0];
    }
    let s = 1.0 - u;
    // Evaluate in the variable whose ratio stays bounded: u/s on [0, 1/2], s/u beyond.
    if u <= 0.5 {
        // s^n sum_i C(n,i) p_i r^i, r = u/s <= 1: Horner from p_n down.
        let r = u / s;
        let mut c = 1.0;
        let mut acc = p[n];
        for (i, &pi) in p.iter().rev().enumerate().skip(1) {
            c = c * (n + 1 - i) as f64 / i as f64;
            acc = acc * r + pi * c;
        }
        acc * powi(s, n)
    } else {
        // u^n sum_i C(n,i) p_i r^(n-i), r = s/u < 1: Horner from p_0 up.
        let r = s / u;
        let mut c = 1.0;
        let mut acc = p[0];
        for (i, &pi) in p.iter().enumerate().skip(1) {
            c = c * (n + 1 - i) as f64 / i as f64;
            acc = acc * r + pi * c;
        }
        acc * powi(u, n)
    }
}

/// The control points of the derivative (hodograph) `n (p_{i+1} - p_i)`, degree `n - 1`.
pub fn hodograph<T: Vector>(p: &[T]) -> Vec<T> {
    let n = (p.len() - 1) as f64;
    p.windows(2).map(|w| (w[1] + w[0] * -1.0) * n).collect()
}

/// Splits a Bézier form at `u` by de Casteljau's algorithm into the forms on `[0, u]` and
/// `[u, 1]` (each reparameterized to `[0, 1]`).
pub fn subdivide<T: Vector>(p: &[T], u: f64) -> (Vec<T>, Vec<T>) {
    let n = p.len();
    let mut work = p.to_vec();
    let mut left = Vec::with_capacity(n);
    let mut right = Vec::with_capacity(n);
    left.push(work[0]);
    right.push(work[n - 1]);
    for level in 1..n {
        for i in 0..n - level {
            work[i] = work[i] * (1.0 - u) + work[i + 1] * u;
        }
        left.push(work[0]);
        right.push(work[n - 1 - level]);
    }
    right.reverse();
    (left, right)
}

/// The Bernstein coefficients (degree `2n`) of the symmetric bilinear form
/// `sum_{i,j} B_i^n B_j^n f(i, j)`: `c_k = sum_{i+j=k} C(n,i) C(n,j) / C(2n,k) f(i, j)`.
pub fn product_coefficients<T: Vector>(n: usize, f: impl Fn(usize, usize) -> T) -> Vec<T> {
    (0..=2 * n)
        .map(|k| {
            let lo = k.saturating_sub(n);
            let hi = k.min(n);
            let denom = binomial(2 * n, k);
            let mut acc = f(lo, k - lo) * (binomial(n, lo) * binomial(n, k - lo) / denom);
            for i in lo + 1..=hi {
                acc = acc + f(i, k - i) * (binomial(n, i) * binomial(n, k - i) / denom);
            }
            acc
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn horner_matches_the_basis_sum() {
        let p = [0.3, -1.2, 2.0, 0.7, 4.1, -0.6];
        for j in 0..=20 {
            let u = j as f64 / 20.0;
            let direct: f64 = (0..p.len()).map(|i| basis(5, i, u) * p[i]).sum();
            assert!((eval(&p, u) - direct).abs() < 1e-13, "u = {u}");
        }
    }

    #[test]
    fn hodograph_matches_a_central_difference() {
        let p = [0.3, -1.2, 2.0, 0.7];
        let d = hodograph(&p);
        let h = 1e-6;
        for u in [0.1, 0.45, 0.8] {
            let fd = (eval(&p, u + h) - eval(&p, u - h)) / (2.0 * h);
            assert!((eval(&d, u) - fd).abs() < 1e-8);
        }
    }

    #[test]
    fn subdivision_halves_reproduce_the_curve() {
        let p = [1.0, 3.0, -2.0, 0.5, 2.0];
        let (l, r) = subdivide(&p, 0.3);
        for j in 0..=10 {
            let s = j as f64 / 10.0;
            assert!((eval(&l, s) - eval(&p, 0.3 * s)).abs() < 1e-13);
            assert!((eval(&r, s) - eval(&p, 0.3 + 0.7 * s)).abs() < 1e-13);
        }
    }

    #[test]
    fn product_coefficients_give_the_product_polynomial() {
        let a = [0.5, -1.0, 2.0];
        let b = [1.5, 0.25, -0.75];
        let c = product_coefficients(2, |i, j| 0.5 * (a[i] * b[j] + a[j] * b[i]));
        for j in 0..=10 {
            let u = j as f64 / 10.0;
            assert!((eval(&c, u) - eval(&a, u) * eval(&b, u)).abs() < 1e-13);
        }
    }
}
