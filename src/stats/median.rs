//! The median of `f64` values: one definition for every stage.
//!
//! Values are ordered by [`f64::total_cmp`]. NaN is not skipped: a positive
//! NaN orders above `+∞` and a negative one below `−∞`, so callers drop the
//! non-finite values first when those are not data (every caller does).

/// The median: the middle of the sorted values, for an even count the mean
/// of the two middle values, `0.5 · (a + b)`; `NaN` when there are none.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_unstable_by(f64::total_cmp);
    median_of_sorted(&v)
}

/// [`median`] of values already sorted ascending by [`f64::total_cmp`]
/// (not checked), for a caller that needs them sorted anyway.
pub fn median_of_sorted(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// The high median: the sorted values' element at `⌊n / 2⌋` (0-based) —
/// the [`median`] for an odd count, the upper of the two middle values for
/// an even one (always one of the values); `NaN` when there are none.
///
/// Not a second median: the statistic of the figures that have always been
/// computed this way (an edge's plateau levels, the printer's white), which
/// [`median`] would move for an even count.
pub fn high_median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odd_counts_take_the_middle_value() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[7.5]), 7.5);
        assert_eq!(high_median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(high_median(&[5.0, -1.0, 9.0, 2.0, 4.0]), 4.0);
    }

    #[test]
    fn even_counts_take_the_mean_of_the_two_middle_values() {
        // Sorted 1, 2, 4, 10: (2 + 4) / 2 = 3; the high median is 4.
        assert_eq!(median(&[10.0, 2.0, 1.0, 4.0]), 3.0);
        assert_eq!(median(&[-1.0, 2.0]), 0.5);
        assert_eq!(median_of_sorted(&[1.0, 2.0, 4.0, 10.0]), 3.0);
        assert_eq!(high_median(&[10.0, 2.0, 1.0, 4.0]), 4.0);
        assert_eq!(high_median(&[-1.0, 2.0]), 2.0);
    }

    #[test]
    fn no_values_give_nan_and_nan_orders_by_total_cmp() {
        assert!(median(&[]).is_nan());
        assert!(median_of_sorted(&[]).is_nan());
        assert!(high_median(&[]).is_nan());
        // A positive NaN orders last: the middle of 1, 2, NaN is 2.
        assert_eq!(median(&[f64::NAN, 2.0, 1.0]), 2.0);
        assert_eq!(median(&[f64::INFINITY, 1.0, f64::NEG_INFINITY]), 1.0);
    }
}
