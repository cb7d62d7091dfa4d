//! How glTF consumers play keys back, written from the glTF 2.0 specification (Appendix C,
//! animation sampler interpolation) and from Blender's importer (component-wise rotation
//! curves, normalized): the baker measures its error against these.

use glam::{DQuat, DVec3, DVec4};

use crate::bound::{PlayedPath, RotationSegment, TranslationSegment};

/// Whose playback the tolerance holds for.
///
/// # Examples
///
/// Keys placed for Blender's playback, verified as Blender plays them:
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// let opts = BakeOptions { player: Player::Blender, ..Default::default() };
/// let (doc, report) = bake(teapot.document, &graph, &fig5, "fig5", &opts, &mut |_| {})?;
/// assert_eq!(report.player, "blender");
/// let view = GltfView::new(&doc)?;
/// let baked = Baked { view: &view, bin: &doc.bin };
/// assert!(verify(baked, &graph, &fig5, "fig5", None, Player::Blender)?.passed());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Player {
    /// The glTF specification (three.js, the validator's reference): LINEAR rotations by
    /// slerp on the short arc. The default.
    #[default]
    Gltf,
    /// Blender's importer: LINEAR rotations lerped component-wise, then normalized.
    Blender,
}

/// How rotation key values are stored.
///
/// # Examples
///
/// 16-bit rotations are written as normalized shorts (component type 5122):
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// let opts = BakeOptions { rotations: Rotations::Short, ..Default::default() };
/// let (doc, report) = bake(teapot.document, &graph, &fig5, "fig5", &opts, &mut |_| {})?;
/// assert!(report.within_tolerance);
/// let anim = doc.array("animations").last().unwrap();
/// let channels = anim["channels"].as_array().unwrap();
/// let c = channels.iter().find(|c| c["target"]["path"] == "rotation").unwrap();
/// let output = &anim["samplers"][c["sampler"].as_u64().unwrap() as usize]["output"];
/// let accessor = &doc.array("accessors")[output.as_u64().unwrap() as usize];
/// assert_eq!(accessor["componentType"], 5122);
/// assert_eq!(accessor["normalized"], true);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Rotations {
    /// 32-bit floats. The default.
    #[default]
    Float,
    /// Normalized signed 16-bit integers (core glTF), each key rounded (of the 16 ways) to
    /// move points least, or, for a rotation kept at its own keys, to the nearest integers
    /// where that bounds it closer; the rounding is part of the bound.
    Short,
}

/// The sampler interpolation.
///
/// # Examples
///
/// CUBICSPLINE keys carry tangents and follow a smooth motion with fewer keys:
///
/// ```
/// # use ratmotion::*;
/// # let dir = env!("CARGO_MANIFEST_DIR");
/// # let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// # let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// # let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// # let fig5 = [Placement { place: Place::NewRoot, motion: &spec.motions[0].motion, name: None }];
/// let keys = |interpolation| -> Result<usize, BakeError> {
///     let opts = BakeOptions { interpolation, ..Default::default() };
///     let (_, report) = bake(teapot.document.clone(), &graph, &fig5, "fig5", &opts, &mut |_| {})?;
///     Ok(report.channels[0].keys)
/// };
/// assert!(keys(Interpolation::Cubic)? < keys(Interpolation::Linear)?);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    /// LINEAR samplers. The default.
    #[default]
    Linear,
    /// CUBICSPLINE samplers with in- and out-tangents per key.
    Cubic,
}

/// One key as stored in the file (f32), widened to f64 for playback.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StoredKey {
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

/// What the specification's slerp computes once per pair of keys: the angle `a = acos(|d|)`,
/// `sin(a)` and the sign `s = sign(d)`, for
/// `q = sin(a (1-u))/sin(a) q1 + s sin(a u)/sin(a) q2`, a lerp when `a` is tiny.
#[derive(Clone, Copy, Debug)]
struct SpecArc {
    angle: f64,
    sin: f64,
    sign: f64,
}

impl SpecArc {
    fn new(q1: DVec4, q2: DVec4) -> Self {
        let d = q1.dot(q2);
        let angle = d.abs().min(1.0).acos();
        SpecArc {
            angle,
            sin: angle.sin(),
            sign: if d < 0.0 { -1.0 } else { 1.0 },
        }
    }

    fn at(&self, q1: DVec4, q2: DVec4, u: f64) -> DVec4 {
        let (a, s) = (self.angle, self.sign);
        if a < 1e-6 {
            return (q1 * (1.0 - u) + q2 * (s * u)).normalize();
        }
        q1 * ((a * (1.0 - u)).sin() / self.sin) + q2 * (s * (a * u).sin() / self.sin)
    }
}

/// The playback of the segment between two stored keys, what does not depend on the time
/// computed once (a segment is played at many times while keys are placed).
pub(crate) struct SegmentPlay<'a> {
    k0: &'a StoredKey,
    k1: &'a StoredKey,
    interpolation: Interpolation,
    player: Player,
    arc: Option<SpecArc>,
}

impl<'a> SegmentPlay<'a> {
    /// The segment from `k0` to `k1`.
    pub(crate) fn new(
        k0: &'a StoredKey,
        k1: &'a StoredKey,
        interpolation: Interpolation,
        player: Player,
    ) -> Self {
        let arc = (interpolation == Interpolation::Linear && player == Player::Gltf)
            .then(|| SpecArc::new(k0.rotation, k1.rotation));
        SegmentPlay {
            k0,
            k1,
            interpolation,
            player,
            arc,
        }
    }

    /// The translation and rotation played at time `t` (in `[k0.time, k1.time]`).
    pub(crate) fn at(&self, t: f64) -> (DVec3, DQuat) {
        let (k0, k1) = (self.k0, self.k1);
        let td = k1.time - k0.time;
        let u = ((t - k0.time) / td).clamp(0.0, 1.0);
        let (tr, rot) = match self.interpolation {
            Interpolation::Linear => {
                let tr = k0.translation.lerp(k1.translation, u);
                let rot = match (self.player, self.arc) {
                    (Player::Gltf, Some(arc)) => arc.at(k0.rotation, k1.rotation, u),
                    _ => {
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
}

/// The translation and rotation played between two keys at time `t` (in `[k0.time, k1.time]`).
pub(crate) fn play_segment(
    k0: &StoredKey,
    k1: &StoredKey,
    t: f64,
    interpolation: Interpolation,
    player: Player,
) -> (DVec3, DQuat) {
    SegmentPlay::new(k0, k1, interpolation, player).at(t)
}

/// The segment between two stored keys as the certified bound sees it (the same playback as
/// [`play_segment`], keys normalized).
pub(crate) fn played_path(
    k0: &StoredKey,
    k1: &StoredKey,
    interpolation: Interpolation,
    player: Player,
) -> PlayedPath {
    let (t0, t1) = (k0.time, k1.time);
    let (translation, rotation) = match interpolation {
        Interpolation::Linear => {
            let (q0, q1) = (DQuat::from_vec4(k0.rotation), DQuat::from_vec4(k1.rotation));
            (
                TranslationSegment::Linear {
                    t0,
                    t1,
                    p0: k0.translation,
                    p1: k1.translation,
                },
                match player {
                    Player::Gltf => RotationSegment::Slerp { t0, t1, q0, q1 },
                    Player::Blender => RotationSegment::Nlerp { t0, t1, q0, q1 },
                },
            )
        }
        Interpolation::Cubic => {
            let td = t1 - t0;
            (
                TranslationSegment::Cubic {
                    t0,
                    t1,
                    controls: [
                        k0.translation,
                        k0.translation + k0.out_tangent.0 * (td / 3.0),
                        k1.translation - k1.in_tangent.0 * (td / 3.0),
                        k1.translation,
                    ],
                },
                RotationSegment::Cubic {
                    t0,
                    t1,
                    controls: [
                        k0.rotation,
                        k0.rotation + k0.out_tangent.1 * (td / 3.0),
                        k1.rotation - k1.in_tangent.1 * (td / 3.0),
                        k1.rotation,
                    ],
                },
            )
        }
    };
    PlayedPath::new(vec![(t0, translation, rotation)], t1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slerp_spec(q1: DVec4, q2: DVec4, u: f64) -> DVec4 {
        SpecArc::new(q1, q2).at(q1, q2, u)
    }

    fn angle_between(a: DQuat, b: DQuat) -> f64 {
        2.0 * a.dot(b).abs().min(1.0).acos()
    }

    #[test]
    fn slerp_turns_at_constant_speed_on_the_short_arc() {
        let a = DQuat::from_rotation_y(0.2);
        let b = DQuat::from_rotation_y(0.2 + 1.5);
        for u in [0.1, 0.25, 0.5, 0.9] {
            let q = DQuat::from_vec4(slerp_spec(quat_to_v(a), quat_to_v(b), u));
            assert!((angle_between(a, q) - 1.5 * u).abs() < 1e-7);
            // The other sign of the end gives the same rotation (short arc).
            let q2 = DQuat::from_vec4(slerp_spec(quat_to_v(a), -quat_to_v(b), u));
            assert!(angle_between(q, q2) < 1e-7);
        }
    }

    #[test]
    fn blender_nlerp_departs_from_slerp_as_measured() {
        // About 0.9 degrees at most on a 90-degree step, 0.001 on a 10-degree one (GLTF.md).
        for (step, lo, hi) in [(90f64, 0.7, 1.1), (10.0, 0.0005, 0.002)] {
            let a = StoredKey {
                time: 0.0,
                translation: DVec3::ZERO,
                rotation: DVec4::W,
                in_tangent: (DVec3::ZERO, DVec4::ZERO),
                out_tangent: (DVec3::ZERO, DVec4::ZERO),
            };
            let mut b = a;
            b.time = 1.0;
            b.rotation = quat_to_v(DQuat::from_rotation_z(step.to_radians()));
            let worst = (1..100)
                .map(|j| {
                    let t = f64::from(j) / 100.0;
                    let (_, g) = play_segment(&a, &b, t, Interpolation::Linear, Player::Gltf);
                    let (_, n) = play_segment(&a, &b, t, Interpolation::Linear, Player::Blender);
                    angle_between(g, n).to_degrees()
                })
                .fold(0.0, f64::max);
            assert!(worst > lo && worst < hi, "{step} deg step: {worst} deg");
        }
    }

    fn quat_to_v(q: DQuat) -> DVec4 {
        DVec4::new(q.x, q.y, q.z, q.w)
    }
}
