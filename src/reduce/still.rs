//! Channels that stay put: an animated translation, rotation or scale whose every reachable
//! value lies within a small distance of its first one plays as that constant, with the
//! distance as an exact bound (the played values stay in the convex hull of what they are
//! interpolated from). Exporters that sample every frame ("Always Sample Animations") write
//! such channels for every bone; each becomes two keys, or no channel at all where it holds
//! the node's own value and no other animation moves it (the node then rests at that value).

use glam::{DQuat, DVec3};

use crate::bound::channels::Sampling;
use crate::measure::geometry::reachable;

/// The first value of a channel (for CUBICSPLINE, of its first key).
fn first<T: Copy>(sampling: Sampling, values: &[T]) -> T {
    match sampling {
        Sampling::Cubic => values[1],
        Sampling::Step | Sampling::Linear => values[0],
    }
}

/// A translation channel's held value (`centre`, or its first value) and the largest
/// distance of any value it plays from it.
pub fn translation(
    sampling: Sampling,
    times: &[f64],
    values: &[DVec3],
    centre: Option<DVec3>,
) -> (DVec3, f64) {
    farthest(sampling, times, values, centre, |d| d.length())
}

/// The held value (`centre`, or the first value) and the largest `distance` of the
/// difference of any value played from it.
fn farthest(
    sampling: Sampling,
    times: &[f64],
    values: &[DVec3],
    centre: Option<DVec3>,
    distance: impl Fn(DVec3) -> f64,
) -> (DVec3, f64) {
    let c = centre.unwrap_or_else(|| first(sampling, values));
    let e = reachable(sampling, times, values)
        .iter()
        .map(|v| distance(*v - c))
        .fold(0.0, f64::max);
    (c, e)
}

/// A scale channel's held value (`centre`, or its first value) and the largest component-wise
/// difference of any value it plays from it (a point `p` then moves by at most that times
/// `|p|`).
pub fn scale(
    sampling: Sampling,
    times: &[f64],
    values: &[DVec3],
    centre: Option<DVec3>,
) -> (DVec3, f64) {
    farthest(sampling, times, values, centre, |d| d.abs().max_element())
}

/// A LINEAR or STEP rotation channel's held value (`centre`, or its first value) and the
/// largest angle (radians) between it and any value it plays; `None` for CUBICSPLINE (its
/// normalized Hermite curve is not held by its keys' cap). Slerp and nlerp between two
/// rotations within a cap of angle below 180 degrees stay in it (the cap is geodesically
/// convex in the quaternion sphere).
pub fn rotation(
    sampling: Sampling,
    values: &[DQuat],
    centre: Option<DQuat>,
) -> Option<(DQuat, f64)> {
    if sampling == Sampling::Cubic {
        return None;
    }
    let c = centre.unwrap_or(values[0]);
    let cn = c.normalize();
    let mut angle = 0.0f64;
    for q in values {
        // The turn from the held value, as twice the angle of `c^-1 q` from its vector part
        // and its `w` (an `acos` of their dot rounds every turn below about 1e-8 to 0).
        let r = cn.conjugate() * q.normalize();
        let half = DVec3::new(r.x, r.y, r.z).length().atan2(r.w.abs());
        angle = angle.max(2.0 * half);
    }
    (angle.is_finite() && angle < std::f64::consts::FRAC_PI_2).then_some((c, angle))
}

/// How far a rotation by at most `angle` moves a point at distance `reach` from its axis'
/// origin.
pub fn turn_distance(angle: f64, reach: f64) -> f64 {
    2.0 * reach * (0.5 * angle).sin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rotation_within_its_cap_moves_points_by_at_most_the_chord() {
        // Two keys 0.02 rad apart about z: the played slerp at its middle, applied to a point
        // at distance 2, moves it from the first key's image by less than the bound.
        let a = DQuat::from_rotation_z(0.3);
        let b = DQuat::from_rotation_z(0.32);
        let (c, angle) = rotation(Sampling::Linear, &[a, b], None).expect("still");
        assert!((angle - 0.02).abs() < 1e-9, "{angle}");
        let p = DVec3::new(2.0, 0.0, 0.0);
        let bound = turn_distance(angle, p.length());
        for k in 0..=10 {
            let q = a.slerp(b, f64::from(k) / 10.0);
            let moved = (q * p - c * p).length();
            assert!(moved <= bound + 1e-12, "{moved} > {bound}");
        }
        // Its bound is reached at the far key: the chord of 0.02 rad at radius 2.
        assert!(((b * p - a * p).length() - bound).abs() < 1e-12);
    }

    #[test]
    fn cubic_translations_count_their_control_points() {
        // Values 0 and 0 with tangents 3 and 0 over one second: the curve rises to 4/9 at
        // t = 1/3, its control point at 1.
        let z = DVec3::ZERO;
        let x = DVec3::X;
        let values = [z, z, x * 3.0, z, z, z];
        let (c, e) = translation(Sampling::Cubic, &[0.0, 1.0], &values, None);
        assert_eq!(c, z);
        assert!((e - 1.0).abs() < 1e-12, "{e}");
        let curve_max = 4.0 / 9.0;
        assert!(e >= curve_max);
    }

    #[test]
    fn the_smallest_turns_are_measured_not_rounded_to_zero() {
        // Found by the reduce fuzz target: a rotation by 1.9e-34 rad beside the identity, under
        // a child 3e34 from it. The dot of the two is 1 in f64, so its acos said no turn, and
        // the channel was held still where it moves that child by 5.8.
        for angle in [1.9e-34, 1e-20, 1e-9, 1e-4, 0.5, 1.5] {
            let q = DQuat::from_rotation_y(angle);
            let (_, a) = rotation(Sampling::Linear, &[DQuat::IDENTITY, q], None).expect("still");
            assert!((a - angle).abs() <= 1e-12 * angle, "{angle}: {a}");
            // The chord at the child matches the points' own move.
            let p = DVec3::new(3e34, 0.0, 0.0);
            let moved = (q * p - p).length();
            let said = turn_distance(a, p.length());
            assert!(
                (moved - said).abs() <= 1e-9 * said,
                "{angle}: {moved} {said}"
            );
        }
    }

    #[test]
    fn cubic_rotations_are_never_still() {
        let q = DQuat::IDENTITY;
        assert!(rotation(Sampling::Cubic, &[q, q, q, q, q, q], None).is_none());
    }
}
