//! Scale channels: re-keying a LINEAR one as a subset of its own keys, and the largest gap
//! between two plays of one scale channel.
//!
//! Between two piecewise-linear functions whose breakpoints are all among the input's key
//! times, the difference is linear from one input key to the next, so its largest value is
//! at an input key: a subset of LINEAR keys has an exact error, computed at every key it
//! drops. A point `p` below the node then moves by at most that error times `|p|`.

use glam::DVec3;

use crate::bound::channels::{Sampling, Track};

/// The largest component-wise deviation, at the keys strictly between `i` and `j`, of the
/// straight line from key `i` to key `j`.
fn span_error(times: &[f64], values: &[DVec3], i: usize, j: usize) -> f64 {
    let (t0, t1) = (times[i], times[j]);
    ((i + 1)..j)
        .map(|k| {
            let u = (times[k] - t0) / (t1 - t0);
            (values[i].lerp(values[j], u) - values[k])
                .abs()
                .max_element()
        })
        .fold(0.0, f64::max)
}

/// The keys of a LINEAR channel to keep (indices, first and last always) so that the kept
/// keys play within `limit` (component-wise) of all of them, and the largest deviation: each
/// span as long as it can be, found by doubling and then halving its length.
pub fn simplify_linear(times: &[f64], values: &[DVec3], limit: f64) -> (Vec<usize>, f64) {
    let n = times.len();
    let mut kept = vec![0];
    let mut worst = 0.0f64;
    let mut i = 0;
    while i + 1 < n {
        let fits = |j: usize| span_error(times, values, i, j) <= limit;
        let mut good = i + 1;
        let mut step = 1;
        let mut bad = None;
        while good < n - 1 {
            let j = (i + 2 * step).min(n - 1);
            if fits(j) {
                good = j;
                step *= 2;
            } else {
                bad = Some(j);
                break;
            }
        }
        if let Some(mut hi) = bad {
            while hi - good > 1 {
                let mid = good + (hi - good) / 2;
                if fits(mid) {
                    good = mid;
                } else {
                    hi = mid;
                }
            }
        }
        worst = worst.max(span_error(times, values, i, good));
        kept.push(good);
        i = good;
    }
    (kept, worst)
}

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
fn value_at(c: &Track<DVec3>, t: f64, before: bool) -> DVec3 {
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
/// LINEAR tracks, and for CUBICSPLINE the spread of the hulls of both.
pub fn gap(a: Option<&Track<DVec3>>, b: Option<&Track<DVec3>>, rest: DVec3) -> f64 {
    let rest = [rest];
    let held = Track {
        sampling: Sampling::Step,
        times: &[0.0],
        values: &rest,
    };
    let (a, b) = (a.unwrap_or(&held), b.unwrap_or(&held));
    if a.sampling == b.sampling && a.times == b.times && a.values == b.values {
        return 0.0;
    }
    if let Some(g) = piecewise_gap(a, b) {
        return g;
    }
    let hull = |c: &Track<DVec3>| {
        super::hull(c.sampling, c.times, c.values).map_or((rest[0], rest[0]), |h| (h.min, h.max))
    };
    let ((amin, amax), (bmin, bmax)) = (hull(a), hull(b));
    (amax - bmin).max(bmax - amin).max_element().max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest component-wise gap between two LINEAR tracks, by sampling densely (and at
    /// `a`'s keys).
    fn sampled_gap(a: &Track<DVec3>, b: &Track<DVec3>) -> f64 {
        let (t0, t1) = (a.times[0], a.times[a.times.len() - 1]);
        (0..=20_000)
            .map(|k| t0 + (t1 - t0) * f64::from(k) / 20_000.0)
            .chain(a.times.iter().copied())
            .map(|t| {
                (value_at(a, t, false) - value_at(b, t, false))
                    .abs()
                    .max_element()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn simplified_scales_stay_within_the_limit_and_their_error_is_the_sampled_one() {
        let times: Vec<f64> = (0..200).map(|k| f64::from(k) / 60.0).collect();
        let values: Vec<DVec3> = times
            .iter()
            .map(|&t| DVec3::new(1.0 + 0.2 * (2.0 * t).sin(), 1.0, 1.0 + 0.05 * t * t))
            .collect();
        let (kept, err) = simplify_linear(&times, &values, 1e-3);
        assert!(kept.len() < 60, "{} keys kept", kept.len());
        assert_eq!((kept[0], *kept.last().unwrap()), (0, 199));
        let kt: Vec<f64> = kept.iter().map(|&k| times[k]).collect();
        let kv: Vec<DVec3> = kept.iter().map(|&k| values[k]).collect();
        let full = Track {
            sampling: Sampling::Linear,
            times: &times,
            values: &values,
        };
        let less = Track {
            sampling: Sampling::Linear,
            times: &kt,
            values: &kv,
        };
        let sampled = sampled_gap(&full, &less);
        assert!(err <= 1e-3);
        assert!((sampled - err).abs() < 1e-9, "{sampled} vs {err}");
        assert!((gap(Some(&full), Some(&less), DVec3::ONE) - err).abs() < 1e-12);
    }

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
