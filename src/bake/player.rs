//! How glTF consumers play keys back, written from the glTF 2.0 specification (Appendix C,
//! animation sampler interpolation) and from Blender's importer (component-wise rotation
//! curves, normalized): the baker measures its error against these.

use glam::{DQuat, DVec3, DVec4};

/// Whose playback the tolerance holds for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Player {
    /// The glTF specification (three.js, the validator's reference): LINEAR rotations by
    /// slerp on the short arc.
    Gltf,
    /// Blender's importer: LINEAR rotations lerped component-wise, then normalized.
    Blender,
}

/// The sampler interpolation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// LINEAR samplers.
    Linear,
    /// CUBICSPLINE samplers with in- and out-tangents per key.
    Cubic,
}

/// One key as stored in the file (f32), widened to f64 for playback.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StoredKey {
    /// Time, as stored (f32).
    pub time: f64,
    /// Translation.
    pub translation: DVec3,
    /// Rotation `(x, y, z, w)`.
    pub rotation: DVec4,
    /// CUBICSPLINE in-tangents (translation, rotation), per second.
    pub in_tangent: (DVec3, DVec4),
    /// CUBICSPLINE out-tangents (translation, rotation), per second.
    pub out_tangent: (DVec3, DVec4),
}

/// Spec slerp: `a = acos(|d|)`, `s = sign(d)`,
/// `q = sin(a (1-u))/sin(a) q1 + s sin(a u)/sin(a) q2`, lerp when `a` is tiny.
pub fn slerp_spec(q1: DVec4, q2: DVec4, u: f64) -> DVec4 {
    let d = q1.dot(q2);
    let s = if d < 0.0 { -1.0 } else { 1.0 };
    let a = d.abs().min(1.0).acos();
    if a < 1e-6 {
        return (q1 * (1.0 - u) + q2 * (s * u)).normalize();
    }
    let sa = a.sin();
    q1 * ((a * (1.0 - u)).sin() / sa) + q2 * (s * (a * u).sin() / sa)
}

/// The translation and rotation played between two keys at time `t` (in `[k0.time, k1.time]`).
pub fn play_segment(
    k0: &StoredKey,
    k1: &StoredKey,
    t: f64,
    interpolation: Interpolation,
    player: Player,
) -> (DVec3, DQuat) {
    let td = k1.time - k0.time;
    let u = ((t - k0.time) / td).clamp(0.0, 1.0);
    let (tr, rot) = match interpolation {
        Interpolation::Linear => {
            let tr = k0.translation.lerp(k1.translation, u);
            let rot = match player {
                Player::Gltf => slerp_spec(k0.rotation, k1.rotation, u),
                Player::Blender => {
                    // Blender's importer flips neighbours to a positive dot, then each
                    // component is its own F-curve: lerp, normalize.
                    let q2 = if k0.rotation.dot(k1.rotation) < 0.0 {
                        -k1.rotation
                    } else {
                        k1.rotation
                    };
                    k0.rotation.lerp(q2, u)
                }
            };
            (tr, rot)
        }
        Interpolation::Cubic => {
            let (u2, u3) = (u * u, u * u * u);
            let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
            let h10 = u3 - 2.0 * u2 + u;
            let h01 = -2.0 * u3 + 3.0 * u2;
            let h11 = u3 - u2;
            let tr = k0.translation * h00
                + k0.out_tangent.0 * (td * h10)
                + k1.translation * h01
                + k1.in_tangent.0 * (td * h11);
            let rot = k0.rotation * h00
                + k0.out_tangent.1 * (td * h10)
                + k1.rotation * h01
                + k1.in_tangent.1 * (td * h11);
            (tr, rot)
        }
    };
    let n = rot.length();
    let rot = if n > 0.0 { rot / n } else { DVec4::W };
    (tr, DQuat::from_vec4(rot))
}
