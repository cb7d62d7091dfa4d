//! Rigid poses: a unit rotation and a translation, mapping `x` to `R(q) x + d`.

use glam::{DMat4, DQuat, DVec3};

/// A rigid pose: the model point `x` goes to `rotation * x + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Unit rotation quaternion (either sign).
    pub rotation: DQuat,
    /// Translation.
    pub translation: DVec3,
}

impl Pose {
    /// The identity pose.
    pub const IDENTITY: Pose = Pose {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// A pose from a rotation and a translation.
    pub fn new(rotation: DQuat, translation: DVec3) -> Self {
        Pose {
            rotation,
            translation,
        }
    }

    /// `R(q) x + d`.
    pub fn transform_point(&self, x: DVec3) -> DVec3 {
        self.rotation * x + self.translation
    }

    /// The 4x4 homogeneous matrix of the pose.
    pub fn matrix(&self) -> DMat4 {
        DMat4::from_rotation_translation(self.rotation, self.translation)
    }
}

/// The time derivative of a pose: of the rotation quaternion's components (not an angular
/// velocity) and of the translation, both per second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseDeriv {
    /// `d/dt` of the rotation quaternion `Q/|Q|`, component-wise, `(x, y, z, w)`.
    pub rotation: glam::DVec4,
    /// `d/dt` of the translation.
    pub translation: DVec3,
}
