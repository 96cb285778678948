//! Concentration levels of the chart's two pigments.

use super::ChartLevels;
use super::spec::{FromImage, LevelsSpec, Spacing};

/// `count` levels from `min` to `max` (both included; one level = `min`).
///
/// Linear: `min + (max - min) t`; square-root: `min + (max - min) t²`, equal
/// steps in `sqrt` of the offset, denser near `min`. `t = i / (count - 1)`.
/// ([`Spacing::Skin`] needs the skin's map: see [`levels_from_map`]; here it is linear.)
pub fn levels(count: usize, min: f64, max: f64, spacing: Spacing) -> Vec<f64> {
    if count <= 1 {
        return vec![min];
    }
    (0..count)
        .map(|i| {
            let t = i as f64 / (count - 1) as f64;
            let t = match spacing {
                Spacing::Linear | Spacing::Skin => t,
                Spacing::Sqrt => t * t,
            };
            min + (max - min) * t
        })
        .collect()
}

/// The levels of one pigment from a skin's map (finite values; NaN masked):
/// the range of [`range_from_percentiles`] over its `[low, high]`
/// percentiles, counted from the printer's white instead of the skin's
/// origin (`white`: the white's concentration in the skin's basis, e.g.
/// the blank patch of a chart read with it; a design level is density
/// above the printer's white, a skin's concentration density above its
/// origin), spaced by `spacing`. With [`Spacing::Skin`] level `i` is
/// the mean of the linear level and the map's quantile at the same rank
/// (`low + t (high − low)` percent), kept inside the range; the levels then
/// crowd where the skin has most pixels and still span its extremes.
/// `None` when every pixel is masked.
pub fn levels_from_map(
    map: &[f32],
    count: usize,
    [low, high]: [f64; 2],
    margin: f64,
    spacing: Spacing,
    white: f64,
) -> Option<(Vec<f64>, [f64; 2])> {
    let mut v: Vec<f64> = map
        .iter()
        .filter(|x| x.is_finite())
        .map(|&x| x as f64)
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_unstable_by(f64::total_cmp);
    let quantile = |p: f64| {
        let r = (p / 100.0).clamp(0.0, 1.0) * (v.len() - 1) as f64;
        let (i, f) = (r.floor() as usize, r.fract());
        v[i] + f * (v[(i + 1).min(v.len() - 1)] - v[i])
    };
    let quantile = |p: f64| quantile(p) - white;
    let (q_low, q_high) = (quantile(low), quantile(high));
    let (min, max) = range_from_percentiles(q_low, q_high, margin);
    let linear = levels(count, min, max, spacing);
    let out = match spacing {
        Spacing::Skin if count > 1 => linear
            .iter()
            .enumerate()
            .map(|(i, &l)| {
                let t = i as f64 / (count - 1) as f64;
                let q = quantile(low + t * (high - low)).clamp(min, max);
                if i == 0 {
                    min
                } else if i == count - 1 {
                    max
                } else {
                    0.5 * (l + q)
                }
            })
            .collect(),
        _ => linear,
    };
    Some((out, [q_low, q_high]))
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

/// A chart's levels taken from a skin's maps by a spec's `from_image` rule.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinLevels {
    /// The levels of both pigments, density units above the printer's white.
    pub levels: ChartLevels,
    /// Per pigment (melanin, hemoglobin), the map's `from.percentiles`
    /// above the printer's white, density units: the range before widening.
    pub quantiles: [[f64; 2]; 2],
}

/// The levels of the spec's `from_image` rule from the skin's maps (the
/// photo `from` names separated with the chart's basis): per pigment
/// [`levels_from_map`] with `from`'s percentiles and margin, `levels`'
/// count and spacing, counted from `from.printer_white` (else from the
/// skin's origin) — or, with `from.design_response`, the designs each
/// pixel's concentrations need through that measured chart
/// ([`DesignResponse::design_of`](super::design_response::DesignResponse::design_of)).
/// What `skincal target --levels-from` and the demo's chart print. `None`
/// when every pixel of a map is masked.
pub fn levels_from_maps(
    levels: &LevelsSpec,
    from: &FromImage,
    melanin: &[f32],
    hemoglobin: &[f32],
) -> Option<SkinLevels> {
    if let Some(response) = &from.design_response {
        let designs: Vec<[f64; 2]> = melanin
            .iter()
            .zip(hemoglobin)
            .map(|(&m, &h)| response.design_of([f64::from(m), f64::from(h)]))
            .collect();
        let map = |k: usize| -> Vec<f32> { designs.iter().map(|d| d[k] as f32).collect() };
        let direct = FromImage {
            design_response: None,
            printer_white: None,
            ..from.clone()
        };
        return levels_from_maps(levels, &direct, &map(0), &map(1));
    }
    let white = from.printer_white.unwrap_or([0.0; 2]);
    let pick = |map: &[f32], count: usize, white: f64| {
        levels_from_map(
            map,
            count,
            from.percentiles,
            from.margin,
            levels.spacing,
            white,
        )
    };
    let (m, qm) = pick(melanin, levels.melanin.count, white[0])?;
    let (h, qh) = pick(hemoglobin, levels.hemoglobin.count, white[1])?;
    Some(SkinLevels {
        levels: ChartLevels {
            melanin: m,
            hemoglobin: h,
        },
        quantiles: [qm, qh],
    })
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
    fn skin_levels_lie_inside_its_range_and_crowd_where_it_has_pixels() {
        // A skin mostly near 0.15 with a dark tail (nevi) to 2.0.
        let mut map: Vec<f32> = (0..10_000)
            .map(|i| 0.1 + 0.1 * (i % 100) as f32 / 100.0)
            .collect();
        map.extend((0..20).map(|i| 0.5 + 1.5 * i as f32 / 19.0));
        map.push(f32::NAN);
        let (l, [q_low, q_high]) =
            levels_from_map(&map, 30, [0.5, 99.9], 0.05, Spacing::Skin, 0.0).unwrap();
        assert_eq!(l.len(), 30);
        assert!(l.windows(2).all(|w| w[1] > w[0]), "{l:?}");
        let (min, max) = range_from_percentiles(q_low, q_high, 0.05);
        assert!(l[0] == min && l[29] == max && q_high > 1.0);
        // More levels in the bulk 0.1..0.2 than a linear spacing puts there.
        let bulk = |v: &[f64]| v.iter().filter(|x| (0.1..0.2).contains(*x)).count();
        let lin = levels(30, min, max, Spacing::Linear);
        assert!(bulk(&l) > bulk(&lin), "{} vs {}", bulk(&l), bulk(&lin));
        assert!(levels_from_map(&[f32::NAN], 30, [0.5, 99.9], 0.05, Spacing::Skin, 0.0).is_none());
        // Counted from a printer white at -0.1: every level 0.1 higher.
        let (shifted, _) =
            levels_from_map(&map, 30, [0.5, 99.9], 0.05, Spacing::Linear, -0.1).unwrap();
        let (plain, _) =
            levels_from_map(&map, 30, [0.5, 99.9], 0.05, Spacing::Linear, 0.0).unwrap();
        assert!((shifted[29] - plain[29] - 0.1).abs() < 1e-9);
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
