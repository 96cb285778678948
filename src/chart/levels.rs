//! Concentration levels of the chart's two pigments.

use super::spec::Spacing;

/// `count` levels from `min` to `max` (both included; one level = `min`).
///
/// Linear: `min + (max - min) t`; square-root: `min + (max - min) t²`, equal
/// steps in `sqrt` of the offset, denser near `min`. `t = i / (count - 1)`.
pub fn levels(count: usize, min: f64, max: f64, spacing: Spacing) -> Vec<f64> {
    if count <= 1 {
        return vec![min];
    }
    (0..count)
        .map(|i| {
            let t = i as f64 / (count - 1) as f64;
            let t = match spacing {
                Spacing::Linear => t,
                Spacing::Sqrt => t * t,
            };
            min + (max - min) * t
        })
        .collect()
}

/// The rule of `from_image`: the percentile range `[low, high]` of a map,
/// widened by `margin` times its span on both sides, the lower end clamped
/// at 0 (no negative pigment can be printed). A degenerate span is widened
/// to at least 0.05 density units so that the levels stay distinct.
pub fn range_from_percentiles(low: f64, high: f64, margin: f64) -> (f64, f64) {
    let span = (high - low).max(0.05);
    let min = (low - margin * span).max(0.0);
    let max = (high + margin * span).max(min + 0.05);
    (min, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_and_sqrt_spacing() {
        assert_eq!(levels(3, 0.0, 1.0, Spacing::Linear), vec![0.0, 0.5, 1.0]);
        assert_eq!(levels(3, 0.0, 1.0, Spacing::Sqrt), vec![0.0, 0.25, 1.0]);
        assert_eq!(levels(1, 0.2, 1.0, Spacing::Linear), vec![0.2]);
        let l = levels(30, 0.0, 0.9, Spacing::Linear);
        assert_eq!(l.len(), 30);
        assert!((l[29] - 0.9).abs() < 1e-12);
    }

    #[test]
    fn percentile_rule_widens_and_clamps() {
        let (lo, hi) = range_from_percentiles(0.1, 0.5, 0.1);
        assert!((lo - 0.06).abs() < 1e-12 && (hi - 0.54).abs() < 1e-12);
        assert_eq!(range_from_percentiles(0.01, 0.5, 0.1).0, 0.0);
        let (lo, hi) = range_from_percentiles(0.3, 0.3, 0.0);
        assert!(hi - lo >= 0.05 - 1e-12);
    }
}
