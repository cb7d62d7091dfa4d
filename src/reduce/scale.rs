//! Scale channels: re-keying a LINEAR one as a subset of its own keys.
//!
//! Between two piecewise-linear functions whose breakpoints are all among the input's key
//! times, the difference is linear from one input key to the next, so its largest value is
//! at an input key: a subset of LINEAR keys has an exact error, computed at every key it
//! drops. A point `p` below the node then moves by at most that error times `|p|`.

use glam::DVec3;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bound::channels::{Sampling, Track};
    use crate::measure::scale_gap::{gap, value_at};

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
}
