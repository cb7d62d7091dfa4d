//! Rigid poses: a unit rotation and a translation, mapping `x` to `R(q) x + d`.

use glam::{DMat4, DQuat, DVec3};

/// A rigid pose: the model point `x` goes to `rotation * x + translation`.
///
/// # Examples
///
/// ```
/// use glam::{DQuat, DVec3};
/// use ratmotion::Pose;
///
/// let quarter_turn = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
/// let pose = Pose::new(quarter_turn, DVec3::new(10.0, 0.0, 0.0));
/// let p = pose.transform_point(DVec3::X);
/// assert!((p - DVec3::new(10.0, 1.0, 0.0)).length() < 1e-12);
/// assert!((pose.matrix().transform_point3(DVec3::X) - p).length() < 1e-12);
/// assert_eq!(Pose::IDENTITY.transform_point(DVec3::ONE), DVec3::ONE);
/// ```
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
///
/// # Examples
///
/// The derivative of the paper's Fig. 5 motion against a finite difference:
///
/// ```
/// use ratmotion::{Motion, Side, SpecFile};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
/// let motion = &SpecFile::load(path.as_ref())?.motions[0].motion;
/// let (t, h) = (1.2, 1e-6);
/// let (_, d) = motion.pose_deriv(t, Side::After);
/// let fd = (motion.pose(t + h).translation - motion.pose(t - h).translation) / (2.0 * h);
/// assert!((d.translation - fd).length() < 1e-5 * fd.length());
/// # Ok::<(), ratmotion::SpecError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseDeriv {
    /// `d/dt` of the rotation quaternion `Q/|Q|`, component-wise, `(x, y, z, w)`.
    pub rotation: glam::DVec4,
    /// `d/dt` of the translation.
    pub translation: DVec3,
}
