//! Searching sorted times from a guess: where a path is looked up at many times in order, or
//! its keys are evenly spaced, the answer is nearly always at or beside the guess, and a
//! bisection over thousands of keys is most of a lookup's cost.

/// Whether exactly the first `len` of `xs` satisfy `pred` (which holds on a prefix of them).
pub(crate) fn is_prefix_len(xs: &[f64], pred: impl Fn(f64) -> bool, len: usize) -> bool {
    len <= xs.len() && (len == 0 || pred(xs[len - 1])) && (len == xs.len() || !pred(xs[len]))
}

/// How many of `xs` satisfy `pred`, which holds on a prefix of them: looked for within 4 of
/// `guess` first, else by bisection.
pub(crate) fn prefix_len(xs: &[f64], pred: impl Fn(f64) -> bool, guess: usize) -> usize {
    let n = xs.len();
    let mut g = guess.min(n);
    for _ in 0..4 {
        if g > 0 && !pred(xs[g - 1]) {
            g -= 1;
        } else if g < n && pred(xs[g]) {
            g += 1;
        } else {
            return g;
        }
    }
    xs.partition_point(|&x| pred(x))
}

/// Where `t` would be among `n` evenly spaced steps from `start` over `span`, clamped to
/// `[0, n]` (0 for an empty or reversed span, and for NaN).
pub(crate) fn even_guess(t: f64, start: f64, span: f64, n: usize) -> usize {
    if span > 0.0 {
        // Truncation, clamped, is what is wanted.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let g = ((t - start) / span * n as f64).clamp(0.0, n as f64) as usize;
        g
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prefix_found_from_any_guess_is_the_one_counted() {
        let xs = [0.0, 0.1, 0.15, 0.15, 0.7, 0.71, 1.3, 2.0, 2.05];
        for j in 0..=250 {
            let t = -0.2 + f64::from(j) / 100.0;
            let pred = |x: f64| x <= t;
            let counted = xs.iter().filter(|&&x| pred(x)).count();
            for guess in 0..=xs.len() + 2 {
                assert_eq!(
                    prefix_len(&xs, pred, guess),
                    counted,
                    "t = {t}, guess {guess}"
                );
                assert_eq!(is_prefix_len(&xs, pred, guess), guess == counted, "t = {t}");
            }
        }
        assert_eq!(even_guess(f64::NAN, 0.0, 1.0, 10), 0);
        assert_eq!(even_guess(0.55, 0.0, 1.0, 10), 5);
        assert_eq!(even_guess(3.0, 0.0, 1.0, 10), 10);
        assert_eq!(even_guess(0.5, 0.0, 0.0, 10), 0);
    }
}
