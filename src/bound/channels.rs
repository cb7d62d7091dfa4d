//! A node's animation channels, as a glTF player plays them, as a [`PlayedPath`]: pieces on
//! the union of the translation's and the rotation's key times, each channel by its own
//! sampler interpolation (STEP held, LINEAR lerp and slerp or nlerp, CUBICSPLINE Hermite),
//! held before the first key and after the last.

use glam::{DQuat, DVec3, DVec4};

use super::{PlayedPath, RotationSegment, TranslationSegment};

/// A sampler's interpolation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// STEP.
    Step,
    /// LINEAR.
    Linear,
    /// CUBICSPLINE: three values per key (in-tangent, value, out-tangent).
    Cubic,
}

/// How LINEAR rotations are played.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearRotation {
    /// The glTF specification's slerp.
    Slerp,
    /// Blender's component-wise lerp, normalized.
    Nlerp,
}

/// One channel: its interpolation, key times and values.
#[derive(Clone, Copy, Debug)]
pub struct Track<'a, T> {
    /// The interpolation.
    pub sampling: Sampling,
    /// Key times, increasing.
    pub times: &'a [f64],
    /// Values (three per key for CUBICSPLINE).
    pub values: &'a [T],
}

impl<T: PartialEq + Copy + std::ops::Sub<Output = T>> Track<'_, T> {
    /// The value the track holds at every time, where every key has it (and, CUBICSPLINE,
    /// every tangent is zero): its interpolation plays that value between and beyond its keys,
    /// however many there are.
    pub fn held(&self) -> Option<T> {
        let cubic = self.sampling == Sampling::Cubic;
        let first = *self.values.get(usize::from(cubic))?;
        // The zero of `T` (a value not finite has none: such a track holds nothing).
        #[allow(clippy::eq_op)]
        let zero = first - first;
        let held = if cubic {
            self.values
                .chunks(3)
                .all(|k| k.len() == 3 && k[0] == zero && k[1] == first && k[2] == zero)
        } else {
            self.values.iter().all(|&v| v == first)
        };
        held.then_some(first)
    }
}

/// Whether two plays of a channel play alike (`None`: the channel absent, holding `rest`):
/// the same interpolation, times and values, or one value held at every time by both,
/// whatever their keys ([`Track::held`]).
pub fn alike<T: PartialEq + Copy + std::ops::Sub<Output = T>>(
    a: Option<&Track<T>>,
    b: Option<&Track<T>>,
    rest: T,
) -> bool {
    match (a, b) {
        (None, None) => return true,
        (Some(a), Some(b))
            if a.sampling == b.sampling && a.times == b.times && a.values == b.values =>
        {
            return true;
        }
        _ => {}
    }
    let held = |t: Option<&Track<T>>| t.map_or(Some(rest), Track::held);
    matches!((held(a), held(b)), (Some(x), Some(y)) if x == y)
}

impl<T: Copy> Track<'_, T> {
    fn value(&self, k: usize) -> T {
        if self.sampling == Sampling::Cubic {
            self.values[3 * k + 1]
        } else {
            self.values[k]
        }
    }

    /// The key interval `k` that holds `[a, b]`, or the key to hold outside the keys.
    fn locate(&self, a: f64, b: f64) -> Result<usize, usize> {
        let t = self.times;
        if t.len() < 2 || a < t[0] {
            return Err(0);
        }
        if b > t[t.len() - 1] {
            return Err(t.len() - 1);
        }
        let k = t.partition_point(|&x| x <= a).saturating_sub(1);
        if k + 1 < t.len() && b <= t[k + 1] {
            Ok(k)
        } else {
            Err(k)
        }
    }
}

fn translation(c: Option<&Track<DVec3>>, rest: DVec3, a: f64, b: f64) -> TranslationSegment {
    let Some(c) = c else {
        return TranslationSegment::Constant(rest);
    };
    let k = match c.locate(a, b) {
        Ok(k) => k,
        Err(k) => return TranslationSegment::Constant(c.value(k)),
    };
    let v = c.values;
    let (t0, t1) = (c.times[k], c.times[k + 1]);
    match c.sampling {
        Sampling::Step => TranslationSegment::Constant(v[k]),
        Sampling::Linear => TranslationSegment::Linear {
            t0,
            t1,
            p0: v[k],
            p1: v[k + 1],
        },
        Sampling::Cubic => {
            let td = t1 - t0;
            TranslationSegment::Cubic {
                t0,
                t1,
                controls: [
                    v[3 * k + 1],
                    v[3 * k + 1] + v[3 * k + 2] * (td / 3.0),
                    v[3 * k + 4] - v[3 * k + 3] * (td / 3.0),
                    v[3 * k + 4],
                ],
            }
        }
    }
}

fn rotation(
    c: Option<&Track<DQuat>>,
    rest: DQuat,
    a: f64,
    b: f64,
    linear: LinearRotation,
) -> RotationSegment {
    let Some(c) = c else {
        return RotationSegment::Constant(rest);
    };
    let k = match c.locate(a, b) {
        Ok(k) => k,
        Err(k) => return RotationSegment::Constant(c.value(k)),
    };
    let v = c.values;
    let (t0, t1) = (c.times[k], c.times[k + 1]);
    match c.sampling {
        Sampling::Step => RotationSegment::Constant(v[k]),
        Sampling::Linear => {
            let (q0, q1) = (v[k], v[k + 1]);
            match linear {
                LinearRotation::Slerp => RotationSegment::Slerp { t0, t1, q0, q1 },
                LinearRotation::Nlerp => RotationSegment::Nlerp { t0, t1, q0, q1 },
            }
        }
        Sampling::Cubic => {
            let td = t1 - t0;
            let q = |i: usize| DVec4::from(v[i]);
            RotationSegment::Cubic {
                t0,
                t1,
                controls: [
                    q(3 * k + 1),
                    q(3 * k + 1) + q(3 * k + 2) * (td / 3.0),
                    q(3 * k + 4) - q(3 * k + 3) * (td / 3.0),
                    q(3 * k + 4),
                ],
            }
        }
    }
}

/// The node's played translation and rotation over `[a, b]` (`rest` where a channel is
/// absent).
pub fn channel_path(
    translation_track: Option<&Track<DVec3>>,
    rotation_track: Option<&Track<DQuat>>,
    rest: (DVec3, DQuat),
    linear: LinearRotation,
    (a, b): (f64, f64),
) -> PlayedPath {
    let mut times: Vec<f64> = vec![a, b];
    for t in [
        translation_track.map(|c| c.times),
        rotation_track.map(|c| c.times),
    ]
    .into_iter()
    .flatten()
    {
        times.extend(t.iter().copied().filter(|&x| x > a && x < b));
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    if times.len() < 2 {
        // Every channel one key (or an interval of no length): one piece holds it.
        times.push(b);
    }
    let pieces = times
        .windows(2)
        .map(|w| {
            (
                w[0],
                translation(translation_track, rest.0, w[0], w[1]),
                rotation(rotation_track, rest.1, w[0], w[1], linear),
            )
        })
        .collect();
    PlayedPath::new(pieces, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn track(sampling: Sampling, values: &[DVec3]) -> Option<DVec3> {
        let times: Vec<f64> = (0..values.len()).map(|i| i as f64).collect();
        Track {
            sampling,
            times: &times,
            values,
        }
        .held()
    }

    #[test]
    fn a_track_holds_a_value_only_where_every_key_and_tangent_plays_it() {
        let v = DVec3::new(0.0, 1.4, -1.96e-8);
        let w = DVec3::new(0.0, 1.4, -1.95e-8);
        for s in [Sampling::Linear, Sampling::Step] {
            assert_eq!(track(s, &[v]), Some(v));
            assert_eq!(track(s, &[v; 24]), Some(v));
            assert_eq!(track(s, &[v, v, w, v]), None);
        }
        let z = DVec3::ZERO;
        assert_eq!(track(Sampling::Cubic, &[z, v, z, z, v, z]), Some(v));
        // A tangent moves the value between the keys; so does a second value.
        assert_eq!(track(Sampling::Cubic, &[z, v, DVec3::X, z, v, z]), None);
        assert_eq!(track(Sampling::Cubic, &[z, v, z, z, w, z]), None);
        assert_eq!(track(Sampling::Linear, &[]), None);
        assert_eq!(track(Sampling::Linear, &[DVec3::NAN; 2]), None);
    }
}
