//! The serde shapes of the motion spec, with every check that one value can make by itself
//! done while it is read (so serde_json reports the line and column of the value).

use std::fmt;

use glam::{DQuat, DVec3};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

use crate::math::dual::Dual;

/// `"bezier"`, `"bspline"` or `"interpolate"` (displayed as the spec writes it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A rational Bézier motion (Eq. 14).
    #[default]
    Bezier,
    /// A rational B-spline motion (Eq. 15).
    Bspline,
    /// A C2 interpolating motion through key poses.
    Interpolate,
}

impl Kind {
    /// The kind with its article, as a sentence says it: `a bezier`, `an interpolate`.
    pub fn with_article(self) -> &'static str {
        match self {
            Kind::Bezier => "a bezier",
            Kind::Bspline => "a bspline",
            Kind::Interpolate => "an interpolate",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Kind::Bezier => "bezier",
            Kind::Bspline => "bspline",
            Kind::Interpolate => "interpolate",
        })
    }
}

/// One motion object as written, before the checks that span several fields.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMotion {
    pub name: Option<String>,
    pub target: Option<String>,
    pub kind: Option<Kind>,
    /// When a bezier or bspline motion starts, in seconds (default 0).
    pub start: Option<f64>,
    pub duration: Option<f64>,
    pub degree: Option<usize>,
    pub knots: Option<Vec<f64>>,
    pub keep_signs: Option<bool>,
    #[serde(default, deserialize_with = "limited_poses")]
    pub poses: Option<Vec<RawPose>>,
    /// Only at the top level of a file: several motions.
    pub motions: Option<Vec<super::MotionSpec>>,
}

/// The most poses one motion may have: a longer list is refused while it is read, so memory
/// stays bounded whatever the file holds.
pub const MAX_POSES: usize = 1_000_000;

fn limited_poses<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<RawPose>>, D::Error> {
    struct V;
    impl<'de> Visitor<'de> for V {
        type Value = Vec<RawPose>;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a list of poses")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<RawPose>, A::Error> {
            let mut out = Vec::new();
            while let Some(p) = seq.next_element::<RawPose>()? {
                if out.len() == MAX_POSES {
                    return Err(de::Error::custom(format!(
                        "more than {MAX_POSES} poses; the limit is {MAX_POSES} per motion"
                    )));
                }
                out.push(p);
            }
            Ok(out)
        }
    }
    d.deserialize_seq(V).map(Some)
}

/// One pose as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPose {
    pub translation: Option<Translation>,
    pub rotation: Option<Rotation>,
    /// A node of a glTF scene whose rest transform is the pose (never with the two above).
    pub node: Option<String>,
    /// With `node`: a turn in the node's own frame, about its origin.
    pub rotate: Option<Rotation>,
    /// With `node`: a move in the node's own frame, before `rotate`.
    pub translate: Option<Translation>,
    #[serde(default)]
    pub weight: Weight,
    pub time: Option<f64>,
}

/// `[x, y, z]`.
#[derive(Debug, Default, Deserialize)]
#[serde(from = "[f64; 3]")]
pub(crate) struct Translation(pub DVec3);

impl From<[f64; 3]> for Translation {
    fn from(v: [f64; 3]) -> Self {
        Translation(DVec3::from_array(v))
    }
}

/// A unit rotation, from any of the spec's four forms.
#[derive(Debug, Deserialize)]
#[serde(try_from = "RawRotation")]
pub(crate) struct Rotation(pub DQuat);

impl Default for Rotation {
    fn default() -> Self {
        Rotation(DQuat::IDENTITY)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRotation {
    quaternion: Option<[f64; 4]>,
    axis: Option<[f64; 3]>,
    angle_deg: Option<f64>,
    angle_rad: Option<f64>,
    euler_deg: Option<[f64; 3]>,
}

const ROTATION_FORMS: &str = "one of {\"quaternion\": [x, y, z, w]}, {\"axis\": [x, y, z], \
     \"angle_deg\": a}, {\"axis\": [x, y, z], \"angle_rad\": a}, {\"euler_deg\": [x, y, z]}";

/// A rotation that is not one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub(crate) enum RotationError {
    /// A zero quaternion.
    #[error("the quaternion is zero; a rotation needs a non-zero quaternion")]
    ZeroQuaternion,
    /// A zero axis.
    #[error("the axis is zero; a rotation axis must be non-zero")]
    ZeroAxis,
    /// None of the forms, or two at once.
    #[error("a rotation is {ROTATION_FORMS}")]
    Form,
}

impl TryFrom<RawRotation> for Rotation {
    type Error = RotationError;

    fn try_from(r: RawRotation) -> Result<Self, RotationError> {
        let q = match (r.quaternion, r.axis, r.angle_deg, r.angle_rad, r.euler_deg) {
            (Some(q), None, None, None, None) => {
                let v = glam::DVec4::from_array(q);
                let len = v.length();
                if !(len > 0.0 && len.is_finite()) {
                    return Err(RotationError::ZeroQuaternion);
                }
                let v = v / len;
                DQuat::from_xyzw(v.x, v.y, v.z, v.w)
            }
            (None, Some(axis), deg, rad, None) if deg.is_some() != rad.is_some() => {
                let axis = DVec3::from_array(axis);
                let len = axis.length();
                if !(len > 0.0 && len.is_finite()) {
                    return Err(RotationError::ZeroAxis);
                }
                let angle = rad.unwrap_or_else(|| deg.unwrap_or(0.0).to_radians());
                DQuat::from_axis_angle(axis / len, angle)
            }
            (None, None, None, None, Some([x, y, z])) => {
                // Blender's XYZ Euler mode: R = Rz Ry Rx.
                DQuat::from_rotation_z(z.to_radians())
                    * DQuat::from_rotation_y(y.to_radians())
                    * DQuat::from_rotation_x(x.to_radians())
            }
            _ => return Err(RotationError::Form),
        };
        Ok(Rotation(q))
    }
}

/// A dual weight `w + eps w0`, written `w`, `[w, w0]` or `{"real": w, "dual": w0}`; `w != 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Weight(pub Dual);

impl Default for Weight {
    fn default() -> Self {
        Weight(Dual::ONE)
    }
}

fn checked_weight<E: de::Error>(re: f64, du: f64) -> Result<Weight, E> {
    if re == 0.0 {
        return Err(E::custom(
            "the real part of a weight must be non-zero (w = 0 removes the pose)",
        ));
    }
    Ok(Weight(Dual::new(re, du)))
}

impl<'de> Deserialize<'de> for Weight {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Weight;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a weight: a number w, [w, w0], or {\"real\": w, \"dual\": w0}")
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Weight, E> {
                checked_weight(v, 0.0)
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Weight, E> {
                checked_weight(v as f64, 0.0)
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Weight, E> {
                checked_weight(v as f64, 0.0)
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Weight, A::Error> {
                let re: f64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(0, &"[w, w0]"))?;
                let du: f64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(1, &"[w, w0]"))?;
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(3, &"[w, w0]"));
                }
                checked_weight(re, du)
            }

            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Weight, A::Error> {
                let (mut re, mut du) = (None, None);
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "real" if re.is_none() => re = Some(map.next_value::<f64>()?),
                        "dual" if du.is_none() => du = Some(map.next_value::<f64>()?),
                        "real" | "dual" => return Err(de::Error::duplicate_field("real/dual")),
                        other => return Err(de::Error::unknown_field(other, &["real", "dual"])),
                    }
                }
                let re = re.ok_or_else(|| de::Error::missing_field("real"))?;
                checked_weight(re, du.unwrap_or(0.0))
            }
        }
        d.deserialize_any(V)
    }
}
