//! Dual numbers `a + eps b` with `eps^2 = 0`: the weights of rational motions.

use std::ops::{Add, Mul, Neg, Sub};

/// A dual number `re + eps du`, `eps^2 = 0`.
///
/// As a weight of a control dual quaternion (MATH.md), `re` is the real weight `w` that shapes
/// path and speed and `du` is the dual weight `w0` that adds a translation vanishing at the ends.
///
/// # Examples
///
/// `eps^2 = 0`, and `recip` inverts:
///
/// ```
/// use ratmotion::Dual;
///
/// let eps = Dual::new(0.0, 1.0);
/// assert_eq!(eps * eps, Dual::new(0.0, 0.0));
/// let w = Dual::new(2.0, 3.0);
/// assert_eq!(w * w.recip(), Dual::ONE);
/// assert_eq!(Dual::real(2.0) * 3.0, Dual::new(6.0, 0.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Dual {
    /// Real part.
    pub re: f64,
    /// Dual part (the coefficient of `eps`).
    pub du: f64,
}

impl Dual {
    /// The dual number `1 + eps 0`.
    pub const ONE: Dual = Dual { re: 1.0, du: 0.0 };

    /// `re + eps du`.
    pub const fn new(re: f64, du: f64) -> Self {
        Dual { re, du }
    }

    /// A real number as a dual number (`du = 0`).
    pub const fn real(re: f64) -> Self {
        Dual { re, du: 0.0 }
    }

    /// `1 / self`, defined when `re != 0`: `1/a - eps b/a^2`.
    pub fn recip(self) -> Self {
        Dual {
            re: 1.0 / self.re,
            du: -self.du / (self.re * self.re),
        }
    }

    /// Whether both parts are finite.
    pub fn is_finite(self) -> bool {
        self.re.is_finite() && self.du.is_finite()
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.re + o.re, self.du + o.du)
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.re - o.re, self.du - o.du)
    }
}

impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.re * o.re, self.re * o.du + self.du * o.re)
    }
}

impl Mul<f64> for Dual {
    type Output = Dual;
    fn mul(self, s: f64) -> Dual {
        Dual::new(self.re * s, self.du * s)
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual::new(-self.re, -self.du)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eps_squared_is_zero_and_recip_inverts() {
        let eps = Dual::new(0.0, 1.0);
        assert_eq!(eps * eps, Dual::new(0.0, 0.0));
        let a = Dual::new(2.5, -0.75);
        let one = a * a.recip();
        assert!((one.re - 1.0).abs() < 1e-15 && one.du.abs() < 1e-15);
    }
}
