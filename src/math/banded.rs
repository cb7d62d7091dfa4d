//! A banded linear solve for B-spline collocation systems.
//!
//! The collocation matrix of a B-spline basis at parameters that satisfy the
//! Schoenberg-Whitney conditions is totally positive, so Gaussian elimination without pivoting
//! is stable for it (de Boor, 1977) and keeps the band: the solve is `O(m p^2)` in time and
//! `O(m p)` in memory for `m` unknowns and bandwidth `p`.

use super::bernstein::Vector;

/// A square matrix stored by rows, each row keeping the columns `first[r] ..` of its window.
#[derive(Clone, Debug)]
pub struct BandMatrix {
    size: usize,
    lower: usize,
    upper: usize,
    // Row r holds columns r - lower ..= r + upper at offsets 0 ..= lower + upper.
    rows: Vec<f64>,
}

impl BandMatrix {
    /// A zero matrix of `size` rows with `lower` sub- and `upper` super-diagonals.
    pub fn new(size: usize, lower: usize, upper: usize) -> Self {
        BandMatrix {
            size,
            lower,
            upper,
            rows: vec![0.0; size * (lower + upper + 1)],
        }
    }

    fn index(&self, r: usize, c: usize) -> Option<usize> {
        if c + self.lower < r || c > r + self.upper || c >= self.size {
            return None;
        }
        Some(r * (self.lower + self.upper + 1) + c + self.lower - r)
    }

    /// Sets entry `(r, c)`; the entry must lie inside the band.
    ///
    /// # Panics
    /// When `(r, c)` is outside the band.
    pub fn set(&mut self, r: usize, c: usize, v: f64) {
        let i = self.index(r, c).expect("entry outside the band");
        self.rows[i] = v;
    }

    fn get(&self, r: usize, c: usize) -> f64 {
        self.index(r, c).map_or(0.0, |i| self.rows[i])
    }

    /// Solves `A x = b` in place of `b` by elimination without pivoting. Returns the row whose
    /// pivot vanished when the system is singular (to working precision).
    pub fn solve<T: Vector>(mut self, b: &mut [T]) -> Result<(), usize> {
        let n = self.size;
        let scale = self.rows.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tiny = scale * 1e-14;
        for k in 0..n {
            let pivot = self.get(k, k);
            if pivot.abs() <= tiny || pivot.is_nan() {
                return Err(k);
            }
            let last_row = (k + self.lower).min(n - 1);
            let last_col = (k + self.upper).min(n - 1);
            for r in k + 1..=last_row {
                let f = self.get(r, k) / pivot;
                if f == 0.0 {
                    continue;
                }
                for c in k..=last_col {
                    let v = self.get(k, c);
                    if let Some(i) = self.index(r, c) {
                        self.rows[i] -= f * v;
                    }
                }
                b[r] = b[r] + b[k] * -f;
            }
        }
        for k in (0..n).rev() {
            let last_col = (k + self.upper).min(n - 1);
            let mut acc = b[k];
            for (c, &bc) in b.iter().enumerate().take(last_col + 1).skip(k + 1) {
                acc = acc + bc * -self.get(k, c);
            }
            b[k] = acc * (1.0 / self.get(k, k));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_tridiagonal_system() {
        // [2 1 0; 1 3 1; 0 1 2] x = [4, 11, 8] -> x = [0.75, 2.5, 2.75]
        let mut a = BandMatrix::new(3, 1, 1);
        for (r, c, v) in [
            (0, 0, 2.),
            (0, 1, 1.),
            (1, 0, 1.),
            (1, 1, 3.),
            (1, 2, 1.),
            (2, 1, 1.),
            (2, 2, 2.),
        ] {
            a.set(r, c, v);
        }
        let mut b = [4.0, 11.0, 8.0];
        a.solve(&mut b).unwrap();
        // Check the residual against the original matrix rows.
        let x = b;
        assert!((2. * x[0] + x[1] - 4.).abs() < 1e-14);
        assert!((x[0] + 3. * x[1] + x[2] - 11.).abs() < 1e-14);
        assert!((x[1] + 2. * x[2] - 8.).abs() < 1e-14);
    }

    #[test]
    fn reports_a_singular_pivot() {
        let a = BandMatrix::new(2, 1, 1);
        let mut b = [1.0, 1.0];
        assert_eq!(a.solve(&mut b), Err(0));
    }
}
