//! Grey balance: the neutral density each layer's design colours give up
//! so that the printed chart, and every mockup printed with its
//! calibration, carries no shading component of its own (`k` = 0 in the
//! skin's basis: as light as the skin whose shading the closed loop
//! removes). The mechanism is described in [`crate::chart::inks`].
//!
//! Fitted from two or more measured charts that differ in their grey
//! balance and share their levels: per layer, the single-layer patches
//! (the other layer at level 0, so the layer is the only ink) give, level
//! by level, the measured `k` against the design's `γ`. Measured on the
//! virtual lab, `k` is close to linear in `γ` (at melanin and hemoglobin
//! index 5: 0.163, 0.035, −0.107 at γ = 0, 0.15, 0.30), so each level gets
//! a straight line `k_i(γ) = α_i + β_i γ` by least squares, and the layer's
//! `γ` is the one that minimises `Σ k_i(γ)²`, `γ = −Σ α_i β_i / Σ β_i²`
//! (clamped to 0..=1). Hand-written: a two-parameter least-squares line
//! per level, smaller than any crate's set-up.

use serde::{Deserialize, Serialize};

use crate::format::{FileFormat, FormatError};

/// The format name of `grey-balance.json`.
pub const GREY_BALANCE_FORMAT: &str = "skincal.grey-balance";
/// Version of its schema.
pub const GREY_BALANCE_SCHEMA_VERSION: &str = "1.1.0";
/// `grey-balance.json`'s format.
pub const GREY_BALANCE: FileFormat = FileFormat {
    name: GREY_BALANCE_FORMAT,
    version: GREY_BALANCE_SCHEMA_VERSION,
    file: "grey-balance.json",
    written_by: "`skincal grey-balance`",
};

/// One patch of a measured chart, as the grey balance sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreyPatch {
    pub melanin_index: usize,
    pub hemoglobin_index: usize,
    /// Measured shading `k`, density units (positive = darker than the skin's origin).
    pub shading: f64,
    /// Measured `c_m` and `c_h`, density units.
    pub pigments: [f64; 2],
    /// Any quality flag raised: the patch is left out.
    pub flagged: bool,
}

/// The printer's white in the charts' basis: the high median
/// ([`crate::stats::high_median`]) over the charts of their blank patch's
/// (both layers at level 0, design 0) `c_m`, `c_h`, `k`; `None` when no
/// chart has an unflagged one.
pub fn printer_white(charts: &[GreyChart]) -> Option<[f64; 3]> {
    let blanks: Vec<[f64; 3]> = charts
        .iter()
        .filter(|c| c.levels[0].first() == Some(&0.0) && c.levels[1].first() == Some(&0.0))
        .flat_map(|c| &c.patches)
        .filter(|p| p.melanin_index == 0 && p.hemoglobin_index == 0 && !p.flagged)
        .map(|p| [p.pigments[0], p.pigments[1], p.shading])
        .collect();
    if blanks.is_empty() {
        return None;
    }
    Some(std::array::from_fn(|k| {
        let v: Vec<f64> = blanks.iter().map(|b| b[k]).collect();
        crate::stats::high_median(&v)
    }))
}

/// One measured chart.
#[derive(Debug, Clone, PartialEq)]
pub struct GreyChart {
    /// The chart's design grey balance (melanin, hemoglobin).
    pub grey_balance: [f64; 2],
    /// Its levels (melanin, hemoglobin), design density units.
    pub levels: [Vec<f64>; 2],
    pub patches: Vec<GreyPatch>,
}

/// What was fitted for one layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayerGreyFit {
    /// The grey balance chosen, density per unit concentration.
    pub grey_balance: f64,
    /// Levels with a line (measured on at least two grey balances).
    pub levels_used: usize,
    /// RMS of the single-layer patches' `k` on each chart, in the order given.
    pub rms_shading_measured: Vec<f64>,
    /// RMS of the lines' `k` at the chosen grey balance (the prediction).
    pub rms_shading_predicted: f64,
    /// Mean slope `dk/dγ` over the levels (how strongly the balance acts).
    pub mean_slope: f64,
}

/// `grey-balance.json`: the fitted balance and what it was fitted from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GreyBalanceFile {
    pub format: String,
    pub schema_version: String,
    pub created: String,
    pub producer: String,
    /// Melanin and hemoglobin: give to `skincal target --grey-balance-from`.
    pub grey_balance: [f64; 2],
    /// The printer's unprinted white (the charts' blank patch, median over
    /// them) in the basis the charts were read with: `c_m`, `c_h`, `k`.
    /// A skin's concentrations count from its own origin, a chart's design
    /// levels from this white: `target --levels-from` subtracts it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub white: Option<[f64; 3]>,
    pub melanin: LayerGreyFit,
    pub hemoglobin: LayerGreyFit,
    /// The measurement tables it was fitted from, with their grey balances.
    pub charts: Vec<GreyChartRecord>,
    /// Tables used although they differ from what `skincal ingest`
    /// recorded, named by `--accept-modified` (absent when there were none;
    /// schema 1.1.0).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub accepted_modified: Vec<crate::io::AcceptedModified>,
}

/// One input chart of a grey-balance fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GreyChartRecord {
    pub measurements: crate::io::InputFile,
    pub grey_balance: [f64; 2],
}

impl GreyBalanceFile {
    /// Reads and checks a `grey-balance.json`.
    pub fn read(path: &std::path::Path) -> Result<Self, FormatError> {
        GREY_BALANCE.read_json(path)
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the grey balance serialises") + "\n"
    }
}

/// Fits both layers' grey balance (see the module documentation). Errors
/// say what to measure: fewer than two grey balances for a layer, levels
/// that differ between the charts.
pub fn fit_grey_balance(charts: &[GreyChart]) -> Result<[LayerGreyFit; 2], String> {
    if charts.len() < 2 {
        return Err(format!(
            "{} measured chart(s): the grey balance needs at least two, printed with different --grey-balance",
            charts.len()
        ));
    }
    let fit = |layer: usize| -> Result<LayerGreyFit, String> {
        let name = ["melanin", "hemoglobin"][layer];
        let levels = &charts[0].levels[layer];
        if let Some(i) = charts.iter().position(|c| c.levels[layer] != *levels) {
            return Err(format!(
                "chart {} has other {name} levels than chart 1: print every grey-balance chart from one spec",
                i + 1
            ));
        }
        let gammas: Vec<f64> = charts.iter().map(|c| c.grey_balance[layer]).collect();
        if gammas.iter().all(|g| (g - gammas[0]).abs() < 1e-12) {
            return Err(format!(
                "every chart has the {name} grey balance {}: print at least two different ones (e.g. --grey-balance 0,0 and 0.3,0.3)",
                gammas[0]
            ));
        }
        // Level index -> (γ, k) of its single-layer patches over the charts.
        let single = |p: &GreyPatch| {
            let (own, other) = if layer == 0 {
                (p.melanin_index, p.hemoglobin_index)
            } else {
                (p.hemoglobin_index, p.melanin_index)
            };
            (other == 0 && own > 0 && !p.flagged && p.shading.is_finite()).then_some(own)
        };
        let mut points: Vec<Vec<(f64, f64)>> = vec![Vec::new(); levels.len()];
        let mut measured = Vec::new();
        for (chart, &g) in charts.iter().zip(&gammas) {
            let mut sum = (0.0, 0usize);
            for p in &chart.patches {
                if let Some(i) = single(p).filter(|&i| i < levels.len()) {
                    points[i].push((g, p.shading));
                    sum = (sum.0 + p.shading * p.shading, sum.1 + 1);
                }
            }
            measured.push((sum.0 / sum.1.max(1) as f64).sqrt());
        }
        let lines: Vec<(f64, f64)> = points.iter().filter_map(|pts| line(pts)).collect();
        if lines.is_empty() {
            return Err(format!(
                "no {name} level was measured on two grey balances (the single-layer patches are flagged or missing)"
            ));
        }
        let (num, den) = lines
            .iter()
            .fold((0.0, 0.0), |(n, d), (a, b)| (n + a * b, d + b * b));
        let gamma = if den > 0.0 {
            (-num / den).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let predicted = (lines
            .iter()
            .map(|(a, b)| (a + b * gamma).powi(2))
            .sum::<f64>()
            / lines.len() as f64)
            .sqrt();
        Ok(LayerGreyFit {
            grey_balance: gamma,
            levels_used: lines.len(),
            rms_shading_measured: measured,
            rms_shading_predicted: predicted,
            mean_slope: lines.iter().map(|l| l.1).sum::<f64>() / lines.len() as f64,
        })
    };
    Ok([fit(0)?, fit(1)?])
}

/// The least-squares line `k = α + β γ` through `(γ, k)` points, when they
/// hold two distinct `γ`.
fn line(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = points.len() as f64;
    let (mg, mk) = points
        .iter()
        .fold((0.0, 0.0), |(g, k), p| (g + p.0 / n, k + p.1 / n));
    let sgg: f64 = points.iter().map(|p| (p.0 - mg).powi(2)).sum();
    if points.len() < 2 || sgg < 1e-12 {
        return None;
    }
    let sgk: f64 = points.iter().map(|p| (p.0 - mg) * (p.1 - mk)).sum();
    let beta = sgk / sgg;
    Some((mk - beta * mg, beta))
}

/// The shading a measured chart's patches carry: how far its print's
/// lightness is off the skin's along the grey axis (0 = calibrated
/// lightness), and its linear dependence on the measured pigments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShadingFigures {
    /// Patches used.
    pub patches: usize,
    /// Mean and RMS of `k`, density units.
    pub mean: f64,
    pub rms: f64,
    /// `k ≈ intercept + melanin c_m + hemoglobin c_h`, least squares.
    pub model: [f64; 3],
    /// RMS residual of that model.
    pub model_rmse: f64,
}

/// [`ShadingFigures`] of the patches with finite `(c_m, c_h, k)`; `None`
/// with fewer than 4. The three-coefficient least squares is solved by
/// nalgebra's SVD: smaller than setting up a linfa dataset.
pub fn shading_figures(c_m: &[f64], c_h: &[f64], k: &[f64]) -> Option<ShadingFigures> {
    let rows: Vec<[f64; 3]> = (0..k.len().min(c_m.len()).min(c_h.len()))
        .map(|i| [c_m[i], c_h[i], k[i]])
        .filter(|r| r.iter().all(|v| v.is_finite()))
        .collect();
    let n = rows.len();
    if n < 4 {
        return None;
    }
    let a = nalgebra::DMatrix::from_fn(n, 3, |i, j| if j == 0 { 1.0 } else { rows[i][j - 1] });
    let b = nalgebra::DVector::from_iterator(n, rows.iter().map(|r| r[2]));
    let x = a.clone().svd(true, true).solve(&b, 1e-12).ok()?;
    let residual = &a * &x - &b;
    Some(ShadingFigures {
        patches: n,
        mean: b.mean(),
        rms: (b.norm_squared() / n as f64).sqrt(),
        model: [x[0], x[1], x[2]],
        model_rmse: (residual.norm_squared() / n as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chart whose single-layer patches measure `k = a_layer · c (1 − γ / g0)`:
    /// the balance that nulls it is `g0` for every level.
    fn chart(gamma: [f64; 2], g0: [f64; 2]) -> GreyChart {
        let levels = vec![0.0, 0.2, 0.4, 0.6];
        let mut patches = Vec::new();
        for m in 0..4 {
            for h in 0..4 {
                let k = |layer: usize, i: usize| 0.4 * levels[i] * (1.0 - gamma[layer] / g0[layer]);
                patches.push(GreyPatch {
                    melanin_index: m,
                    hemoglobin_index: h,
                    shading: k(0, m) + k(1, h) + 0.01 * (m * h) as f64,
                    pigments: [levels[m] - 0.1, levels[h] - 0.2],
                    flagged: false,
                });
            }
        }
        GreyChart {
            grey_balance: gamma,
            levels: [levels.clone(), levels],
            patches,
        }
    }

    #[test]
    fn two_charts_find_the_balance_that_nulls_the_shading() {
        let g0 = [0.18, 0.22];
        let [m, h] = fit_grey_balance(&[chart([0.0, 0.0], g0), chart([0.3, 0.3], g0)]).unwrap();
        assert!((m.grey_balance - 0.18).abs() < 1e-9, "{m:?}");
        assert!((h.grey_balance - 0.22).abs() < 1e-9, "{h:?}");
        assert!(m.rms_shading_predicted < 1e-9 && m.levels_used == 3);
        assert!(m.mean_slope < 0.0 && m.rms_shading_measured[0] > 0.1);
        let white = printer_white(&[chart([0.0, 0.0], g0), chart([0.3, 0.3], g0)]).unwrap();
        assert_eq!([white[0], white[1]], [-0.1, -0.2]);
    }

    #[test]
    fn one_balance_or_other_levels_are_refused_with_what_to_print() {
        let g0 = [0.2, 0.2];
        let e = fit_grey_balance(&[chart([0.1, 0.1], g0), chart([0.1, 0.1], g0)]).unwrap_err();
        assert!(e.contains("at least two different"), "{e}");
        let e = fit_grey_balance(&[chart([0.1, 0.1], g0)]).unwrap_err();
        assert!(e.contains("at least two"), "{e}");
        let mut other = chart([0.3, 0.3], g0);
        other.levels[0][3] = 0.7;
        let e = fit_grey_balance(&[chart([0.0, 0.0], g0), other]).unwrap_err();
        assert!(e.contains("other melanin levels"), "{e}");
    }

    #[test]
    fn a_linear_shading_is_recovered() {
        let c_m: Vec<f64> = (0..30).map(|i| i as f64 * 0.03).collect();
        let c_h: Vec<f64> = (0..30).map(|i| ((i * 7) % 30) as f64 * 0.02).collect();
        let k: Vec<f64> = c_m
            .iter()
            .zip(&c_h)
            .map(|(m, h)| 0.01 + 0.3 * m + 0.4 * h)
            .collect();
        let f = shading_figures(&c_m, &c_h, &k).unwrap();
        for (got, want) in f.model.iter().zip([0.01, 0.3, 0.4]) {
            assert!((got - want).abs() < 1e-9, "{:?}", f.model);
        }
        assert!(f.model_rmse < 1e-9 && f.rms > f.mean.abs() * 0.99 && f.patches == 30);
        assert!(shading_figures(&[0.1], &[0.1], &[0.1]).is_none());
    }
}
