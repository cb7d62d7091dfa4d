//! Homogeneous dual quaternions `Q + eps Q0`, stored as two `DVec4` in glTF's `(x, y, z, w)`
//! layout, and the quaternion algebra they need.
//!
//! These are *not* required to be unit or to satisfy the Plücker condition `Q . Q0 = 0`: any
//! dual quaternion with `Q != 0` names a pose (MATH.md, "Conventions"), and `c Q^` names the
//! same pose for every real `c != 0`.

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

use glam::{DQuat, DVec3, DVec4};

use super::dual::Dual;
use super::pose::Pose;

/// Hamilton product of quaternions stored as `(x, y, z, w)`:
/// `(ab).w = aw bw - av.bv`, `(ab).v = aw bv + bw av + av x bv`.
#[inline]
pub(crate) fn qmul(a: DVec4, b: DVec4) -> DVec4 {
    let av = a.truncate();
    let bv = b.truncate();
    let v = a.w * bv + b.w * av + av.cross(bv);
    v.extend(a.w * b.w - av.dot(bv))
}

/// Quaternion conjugate `(-x, -y, -z, w)`.
#[inline]
pub(crate) fn qconj(a: DVec4) -> DVec4 {
    DVec4::new(-a.x, -a.y, -a.z, a.w)
}

/// A pure quaternion `(v, 0)`.
#[inline]
pub(crate) fn pure(v: DVec3) -> DVec4 {
    v.extend(0.0)
}

/// A homogeneous dual quaternion `real + eps dual`.
///
/// # Examples
///
/// A pose's unit dual quaternion names the same pose at any non-zero scale (the motions'
/// controls are weighted this way):
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::{Dual, DualQuat, Pose};
///
/// let pose = Pose::new(DQuat::from_rotation_z(0.5), DVec3::new(1.0, 2.0, 3.0));
/// let q = DualQuat::from_pose(&pose).weighted(Dual::real(4.0));
/// let back = q.to_pose().unwrap();
/// assert!((back.translation - pose.translation).length() < 1e-12);
/// assert!(back.rotation.abs_diff_eq(pose.rotation, 1e-12));
/// assert!(DualQuat::ZERO.to_pose().is_none());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DualQuat {
    /// The real part `Q` (carries the rotation).
    pub real: DVec4,
    /// The dual part `Q0` (carries the translation together with `Q`).
    pub dual: DVec4,
}

impl DualQuat {
    /// The zero dual quaternion (not a pose).
    pub const ZERO: DualQuat = DualQuat {
        real: DVec4::ZERO,
        dual: DVec4::ZERO,
    };

    /// `real + eps dual`.
    pub const fn new(real: DVec4, dual: DVec4) -> Self {
        DualQuat { real, dual }
    }

    /// The unit dual quaternion of a pose: `q + eps 1/2 d q` (Eq. 7).
    pub fn from_pose(pose: &Pose) -> Self {
        let q = quat_to_vec4(pose.rotation);
        DualQuat {
            real: q,
            dual: 0.5 * qmul(pure(pose.translation), q),
        }
    }

    /// The pose this dual quaternion names, or `None` when `|Q|^2` is not a positive finite
    /// number: rotation `Q / |Q|`, translation `2 vec(Q0 Q*) / |Q|^2` (Eq. 8).
    pub fn to_pose(&self) -> Option<Pose> {
        let n2 = self.real.length_squared();
        if !(n2 > 0.0 && n2.is_finite()) {
            return None;
        }
        let r = self.real / n2.sqrt();
        let d = 2.0 * qmul(self.dual, qconj(self.real)).truncate() / n2;
        if !d.is_finite() {
            return None;
        }
        Some(Pose {
            rotation: DQuat::from_vec4(r),
            translation: d,
        })
    }

    /// The pose, for a dual quaternion known to have `Q != 0` (no checks: the batch path).
    #[inline]
    pub fn to_pose_unchecked(&self) -> Pose {
        let (q, d) = (self.real, self.dual);
        let n2 = q.length_squared();
        let inv = 1.0 / n2;
        let r = q * inv.sqrt();
        // vec(Q0 Q*) = q.w d.v - d.w q.v - d.v x q.v
        let (qv, dv) = (q.truncate(), d.truncate());
        let v = q.w * dv - d.w * qv - dv.cross(qv);
        Pose {
            rotation: DQuat::from_vec4(r),
            translation: v * (2.0 * inv),
        }
    }

    /// The translation `2 vec(Q0 Q*) / |Q|^2` alone.
    pub fn translation(&self) -> DVec3 {
        2.0 * qmul(self.dual, qconj(self.real)).truncate() / self.real.length_squared()
    }

    /// The dual-quaternion product `(A + eps A0)(B + eps B0) = AB + eps (A B0 + A0 B)`.
    pub fn mul_dq(&self, o: &DualQuat) -> DualQuat {
        DualQuat {
            real: qmul(self.real, o.real),
            dual: qmul(self.real, o.dual) + qmul(self.dual, o.real),
        }
    }

    /// The quaternion conjugate of both parts, `Q* + eps Q0*`.
    pub fn conj(&self) -> DualQuat {
        DualQuat {
            real: qconj(self.real),
            dual: qconj(self.dual),
        }
    }

    /// A dual weight times this dual quaternion: `w Q + eps (w Q0 + w0 Q)`.
    pub fn weighted(&self, w: Dual) -> DualQuat {
        DualQuat {
            real: w.re * self.real,
            dual: w.re * self.dual + w.du * self.real,
        }
    }

    /// Eight components `[Q.x, Q.y, Q.z, Q.w, Q0.x, Q0.y, Q0.z, Q0.w]`.
    pub fn to_array(&self) -> [f64; 8] {
        let (a, b) = (self.real, self.dual);
        [a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w]
    }

    /// The largest absolute component.
    pub fn max_abs(&self) -> f64 {
        self.real
            .abs()
            .max_element()
            .max(self.dual.abs().max_element())
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.real.is_finite() && self.dual.is_finite()
    }
}

/// `(x, y, z, w)` of a glam quaternion.
#[inline]
pub(crate) fn quat_to_vec4(q: DQuat) -> DVec4 {
    DVec4::new(q.x, q.y, q.z, q.w)
}

impl Add for DualQuat {
    type Output = DualQuat;
    #[inline]
    fn add(self, o: DualQuat) -> DualQuat {
        DualQuat::new(self.real + o.real, self.dual + o.dual)
    }
}

impl AddAssign for DualQuat {
    #[inline]
    fn add_assign(&mut self, o: DualQuat) {
        self.real += o.real;
        self.dual += o.dual;
    }
}

impl Sub for DualQuat {
    type Output = DualQuat;
    #[inline]
    fn sub(self, o: DualQuat) -> DualQuat {
        DualQuat::new(self.real - o.real, self.dual - o.dual)
    }
}

impl Neg for DualQuat {
    type Output = DualQuat;
    #[inline]
    fn neg(self) -> DualQuat {
        DualQuat::new(-self.real, -self.dual)
    }
}

impl Mul<f64> for DualQuat {
    type Output = DualQuat;
    #[inline]
    fn mul(self, s: f64) -> DualQuat {
        DualQuat::new(self.real * s, self.dual * s)
    }
}

impl Mul<DualQuat> for f64 {
    type Output = DualQuat;
    #[inline]
    fn mul(self, q: DualQuat) -> DualQuat {
        q * self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_matches_glam_on_unit_quaternions() {
        let a = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 0.7);
        let b = DQuat::from_axis_angle(DVec3::new(-0.3, 0.2, 1.0).normalize(), 2.1);
        let ours = qmul(quat_to_vec4(a), quat_to_vec4(b));
        let theirs = quat_to_vec4(a * b);
        assert!((ours - theirs).length() < 1e-15);
    }

    #[test]
    fn pose_round_trip_and_homogeneity() {
        let pose = Pose {
            rotation: DQuat::from_axis_angle(DVec3::new(0.0, 0.6, 0.8), 1.3),
            translation: DVec3::new(1.0, -2.0, 3.5),
        };
        let q = DualQuat::from_pose(&pose);
        // A unit dual quaternion satisfies the Plücker condition.
        assert!(q.real.dot(q.dual).abs() < 1e-15);
        // Any dual weight (non-zero real part) names the same pose.
        let back = q.weighted(Dual::new(-2.5, 7.0)).to_pose().unwrap();
        assert!(back.translation.distance(pose.translation) < 1e-14);
        let point = DVec3::new(0.3, 0.2, -1.0);
        assert!(
            back.transform_point(point)
                .distance(pose.transform_point(point))
                < 1e-14
        );
    }

    #[test]
    fn dual_product_composes_poses() {
        let a = Pose {
            rotation: DQuat::from_rotation_z(0.4),
            translation: DVec3::new(1.0, 0.0, 2.0),
        };
        let b = Pose {
            rotation: DQuat::from_rotation_x(-1.1),
            translation: DVec3::new(0.0, 3.0, -1.0),
        };
        let ab = DualQuat::from_pose(&a)
            .mul_dq(&DualQuat::from_pose(&b))
            .to_pose()
            .unwrap();
        let p = DVec3::new(0.5, -0.25, 2.0);
        let direct = a.transform_point(b.transform_point(p));
        assert!(ab.transform_point(p).distance(direct) < 1e-14);
        // The conjugate of a unit dual quaternion undoes the rotation.
        let qa = DualQuat::from_pose(&a);
        let prod = qa.mul_dq(&qa.conj());
        assert!((prod.real - DVec4::W).length() < 1e-15);
    }

    #[test]
    fn zero_real_part_is_no_pose() {
        assert!(DualQuat::new(DVec4::ZERO, DVec4::ONE).to_pose().is_none());
    }
}
