//! The largest gap between two plays of one scale channel (a point `p` below the node moves
//! by at most that gap times `|p|`): exact between STEP and LINEAR tracks, whose difference is
//! linear between the union of their key times, and for CUBICSPLINE the spread of the hulls.

use glam::DVec3;

use crate::bound::channels::{alike, Sampling, Track};

/// The value at each piece of the union of both tracks' key times, for tracks that hold
/// still or move linearly: `None` when either is CUBICSPLINE.
fn piecewise_gap(a: &Track<DVec3>, b: &Track<DVec3>) -> Option<f64> {
    if a.sampling == Sampling::Cubic || b.sampling == Sampling::Cubic {
        return None;
    }
    let mut times: Vec<f64> = a.times.iter().chain(b.times).copied().collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    // STEP jumps at its keys: both sides of each key count.
    let worst = times
        .iter()
        .flat_map(|&t| [value_at(a, t, false), value_at(a, t, true)].map(|va| (va, t)))
        .map(|(va, t)| {
            [value_at(b, t, false), value_at(b, t, true)]
                .iter()
                .map(|vb| (va - *vb).abs().max_element())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    Some(worst)
}

/// A STEP or LINEAR track's value at `t` (the limit from the left when `before`).
pub(crate) fn value_at(c: &Track<DVec3>, t: f64, before: bool) -> DVec3 {
    let ts = c.times;
    let n = ts.len();
    if t <= ts[0] {
        return c.values[0];
    }
    if t >= ts[n - 1] {
        return if before && c.sampling == Sampling::Step && t == ts[n - 1] && n > 1 {
            c.values[n - 2]
        } else {
            c.values[n - 1]
        };
    }
    let k = ts
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(n.saturating_sub(2));
    match c.sampling {
        Sampling::Step => {
            if before && ts[k] == t && k > 0 {
                c.values[k - 1]
            } else {
                c.values[k]
            }
        }
        _ => {
            let u = (t - ts[k]) / (ts[k + 1] - ts[k]);
            c.values[k].lerp(c.values[k + 1], u)
        }
    }
}

/// An upper bound on the component-wise gap between two plays of a scale channel (`None`:
/// the channel is absent there, its rest value `rest` held) at every time: exact for STEP and
/// LINEAR tracks (0 where both hold one value), and for CUBICSPLINE the spread of the hulls of
/// both.
pub fn gap(a: Option<&Track<DVec3>>, b: Option<&Track<DVec3>>, rest: DVec3) -> f64 {
    // Alike, one value held by both among them (interpolating it would round).
    if alike(a, b, rest) {
        return 0.0;
    }
    let rest = [rest];
    let held = Track {
        sampling: Sampling::Step,
        times: &[0.0],
        values: &rest,
    };
    let (a, b) = (a.unwrap_or(&held), b.unwrap_or(&held));
    if let Some(g) = piecewise_gap(a, b) {
        return g;
    }
    let hull = |c: &Track<DVec3>| {
        super::geometry::hull(c.sampling, c.times, c.values)
            .map_or((rest[0], rest[0]), |h| (h.min, h.max))
    };
    let ((amin, amax), (bmin, bmax)) = (hull(a), hull(b));
    (amax - bmin).max(bmax - amin).max_element().max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_track_against_a_linear_one_counts_both_sides_of_its_jumps() {
        let times = [0.0, 1.0, 2.0];
        let step_values = [DVec3::ONE, DVec3::splat(2.0), DVec3::splat(2.0)];
        let lin_values = [DVec3::ONE, DVec3::ONE, DVec3::splat(2.0)];
        let s = Track {
            sampling: Sampling::Step,
            times: &times,
            values: &step_values,
        };
        let l = Track {
            sampling: Sampling::Linear,
            times: &times,
            values: &lin_values,
        };
        // Just after t = 1 the step plays 2 and the line 1.
        assert!((gap(Some(&s), Some(&l), DVec3::ONE) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn one_value_held_by_both_is_no_gap_however_many_keys_hold_it() {
        // A value whose interpolation rounds (0.99999994 (1 - u) + 0.99999994 u is not always
        // 0.99999994 in f64): 24 keys of it against 2, and against it held at rest.
        let v = DVec3::new(1.0, 1.0, f64::from(0.999_999_94_f32));
        let many_t: Vec<f64> = (1..=24).map(|i| f64::from(i) / 24.0).collect();
        let many_v = vec![v; 24];
        let many = Track {
            sampling: Sampling::Linear,
            times: &many_t,
            values: &many_v,
        };
        let two_t = [many_t[0], 1.0];
        let two_v = [v, v];
        let two = Track {
            sampling: Sampling::Linear,
            times: &two_t,
            values: &two_v,
        };
        assert_eq!(gap(Some(&many), Some(&two), DVec3::ONE), 0.0);
        assert_eq!(gap(Some(&many), None, v), 0.0);
        // Held by one only: the gap is the other's departure.
        let mut moved = many_v.clone();
        moved[5].z = 1.5;
        let moving = Track {
            values: &moved,
            ..many
        };
        let g = gap(Some(&moving), Some(&two), DVec3::ONE);
        assert!((g - (1.5 - v.z)).abs() < 1e-12, "{g}");
    }

    #[test]
    fn an_absent_channel_plays_its_rest_value() {
        let times = [0.0, 1.0];
        let values = [DVec3::ONE, DVec3::new(1.0, 1.5, 1.0)];
        let t = Track {
            sampling: Sampling::Linear,
            times: &times,
            values: &values,
        };
        assert!((gap(Some(&t), None, DVec3::ONE) - 0.5).abs() < 1e-12);
    }
}
