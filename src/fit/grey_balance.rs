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
//! (clamped to −1..=1, [`GREY_BALANCE_LIMIT`]). Hand-written: a two-parameter least-squares line
//! per level, smaller than any crate's set-up.
//!
//! Where the skin lies ([`refine_grey_balance`]): the single-layer patches
//! of the small charts miss two things the calibration chart has — levels
//! beyond theirs (a skin's melanin reaches 2.6 above the printer's white,
//! the grey charts stop at 0.9) and both layers inked at once. Measured on
//! the demo's skin, the chart printed at the single-layer balance carried a
//! mean `k` of +0.185 (its mockup 3.7 L* darker than the skin). So a chart
//! printed at the skin's levels with that balance is measured, and the
//! balance is refined on all its patches: each patch's `k` is taken as
//! linear in both layers' balance, `k(γ) = k₀ + b_m c_m (γ_m − γ_m₀) +
//! b_h c_h (γ_h − γ_h₀) − b_m (o − o₀)`, with `c` the patch's design levels,
//! `b` the slope per unit level of the grey charts' lines (`β_i ≈ b c_i`,
//! least squares through the origin) and `o` a grey offset of the melanin
//! layer: neutral density added at every level, for a skin darker along the
//! grey axis than the printer's white, which a balance cannot reach (it
//! scales with the level; a unit of neutral design density moves `k` by
//! `−b`). In the melanin layer rather than the hemoglobin one: measured on
//! the very-light skin (seeds 7 and 11), the melanin map's r rose from
//! 0.895–0.898 to 0.974–0.976 and ΔE00 fell from 0.61–0.65 to 0.42–0.44;
//! on the intermediate and brown skins it moved within 0.08.
//! `(γ_m, γ_h, o)` minimises `Σ k²` within the limits (±1 for `γ`, 0..1
//! for `o`): a 3 × 3 least squares with box constraints, solved exactly by
//! trying every set of active bounds. Where the neutral offset runs into
//! its limit (a skin whose lightest pixels are darker than a unit of grey
//! density over the printer's white: the dark tones), the offset is tinted
//! like the skin's origin ([`origin_tint`]; see `chart::inks`), a unit of
//! it moving `k` by its design response `κ` instead of 1, up to the
//! origin's mean density; the chart's blank then is no longer the
//! printer's white, and the refinement predicts where it lies
//! ([`predicted_base`]) for `target --levels-from` to count from. With two or more such charts at
//! different balances the slopes' scale is measured on them instead (a
//! secant), since the grey charts' slope, extrapolated to the skin's
//! levels, is only an estimate.

use serde::{Deserialize, Serialize};

use crate::format::{FileFormat, FormatError};
use crate::pigment::PigmentBasis;

/// The format name of `grey-balance.json`.
pub const GREY_BALANCE_FORMAT: &str = "skincal.grey-balance";
/// Version of its schema.
pub const GREY_BALANCE_SCHEMA_VERSION: &str = "1.3.0";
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
    /// Its design grey offset (melanin, hemoglobin), density.
    pub grey_offset: [f64; 2],
    /// Its grey offset's tint (`chart::spec::ColorSpec::grey_offset_tint`;
    /// `None` = neutral).
    pub grey_offset_tint: Option<[f64; 3]>,
    /// The basis it was designed with (its manifest's).
    pub basis: PigmentBasis,
    /// Its levels (melanin, hemoglobin), design density units.
    pub levels: [Vec<f64>; 2],
    pub patches: Vec<GreyPatch>,
}

impl GreyChart {
    /// What a unit of its grey offset moves by design in its basis,
    /// `(c_m, c_h, k)` ([`offset_response`]).
    pub fn offset_response(&self) -> [f64; 3] {
        offset_response(&self.basis, self.grey_offset_tint)
    }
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
    /// The slope per unit design level, `b` in `dk/dγ ≈ b c` (least squares
    /// through the origin over the levels; absent before schema 1.2.0).
    #[serde(default)]
    pub slope_per_level: f64,
}

/// The balance refined on charts printed at the skin's levels (see the
/// module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GreyRefinement {
    /// The balance of the single-layer patches alone (what the charts
    /// refined on were printed with, when they were made from it).
    pub single_layer_balance: [f64; 2],
    /// `b_m`, `b_h`: `dk/dγ` per unit design level used, density units.
    pub slope_per_level: [f64; 2],
    /// The melanin layer's grey offset chosen, density (0 when the
    /// balances alone null the shading).
    pub grey_offset: f64,
    /// Its tint, when a neutral offset would have passed its limit and the
    /// skin's origin gave one ([`OffsetTint`]; absent = neutral; schema 1.3.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grey_offset_tint: Option<[f64; 3]>,
    /// With a tinted offset, the chart's base at that offset in the charts'
    /// basis, `c_m`, `c_h`: the measured concentrations of design level 0
    /// ([`design_zero`]), predicted along the offset ([`predicted_base`]).
    /// A tinted base is no longer the printer's white: `target
    /// --levels-from` counts a skin's levels from it (schema 1.3.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<[f64; 2]>,
    /// Whether that slope's scale was measured on the charts (two or more
    /// balances among them) rather than taken from the grey charts.
    pub slope_measured: bool,
    /// The charts it was refined on, with the balance each was printed at.
    pub charts: Vec<GreyChartRecord>,
    /// Their unflagged patches used.
    pub patches: usize,
    /// Mean and RMS `k` of those patches as measured on each chart.
    pub measured_mean: Vec<f64>,
    pub measured_rms: Vec<f64>,
    /// Mean and RMS `k` predicted at the refined balance (pooled).
    pub predicted_mean: f64,
    pub predicted_rms: f64,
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
    /// Neutral density added to each layer's design at every level
    /// (`chart::spec::ColorSpec::grey_offset`), set by the refinement
    /// (absent when 0; schema 1.2.0).
    #[serde(default, skip_serializing_if = "crate::chart::spec::is_zero_pair")]
    pub grey_offset: [f64; 2],
    /// That offset's tint (`chart::spec::ColorSpec::grey_offset_tint`;
    /// absent = neutral; schema 1.3.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grey_offset_tint: Option<[f64; 3]>,
    /// Where `target --levels-from` counts a skin's levels from when the
    /// offset is tinted (`GreyRefinement::base`), instead of `white`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<[f64; 2]>,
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
    /// The refinement on charts at the skin's levels (`--chart`), whose
    /// balance `grey_balance` then is (absent without; schema 1.2.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refined: Option<GreyRefinement>,
}

pub use crate::chart::inks::GREY_BALANCE_LIMIT;

/// The minimum of `θᵀ N θ + 2 vᵀ θ` (the normal equations `N θ = −v` of a
/// least squares) with each `θ_i` within `bounds[i]`: for every choice of
/// which variables sit on which bound (3ⁿ, 27 for three), the others solved
/// freely; the best of the choices inside the box is the exact minimum of
/// this convex problem. `None` when `N` is singular (the regressors do not
/// vary independently: no single answer). Hand-written: three variables, smaller
/// than a quadratic-programming crate's set-up.
fn box_least_squares<const N: usize>(
    normal: &[[f64; N]; N],
    v: &[f64; N],
    bounds: &[[f64; 2]; N],
) -> Option<[f64; N]> {
    let cost = |t: &[f64; N]| -> f64 {
        (0..N)
            .map(|i| t[i] * (2.0 * v[i] + (0..N).map(|j| normal[i][j] * t[j]).sum::<f64>()))
            .sum()
    };
    let scale = (0..N).map(|i| normal[i][i]).fold(0.0, f64::max);
    let singular = |a: &nalgebra::DMatrix<f64>| {
        a.determinant().abs() <= 1e-12 * scale.powi(a.nrows() as i32).max(1e-300)
    };
    if singular(&nalgebra::DMatrix::from_fn(N, N, |r, c| normal[r][c])) {
        return None;
    }
    let mut best: Option<([f64; N], f64)> = None;
    for pattern in 0..3usize.pow(N as u32) {
        // Digit i of the pattern: 0 free, 1 on the lower bound, 2 on the upper.
        let state: [usize; N] = std::array::from_fn(|i| pattern / 3usize.pow(i as u32) % 3);
        let mut t = [0.0; N];
        let free: Vec<usize> = (0..N).filter(|&i| state[i] == 0).collect();
        for i in 0..N {
            if state[i] > 0 {
                t[i] = bounds[i][state[i] - 1];
            }
        }
        if !free.is_empty() {
            let m = free.len();
            let a = nalgebra::DMatrix::from_fn(m, m, |r, c| normal[free[r]][free[c]]);
            let rhs = nalgebra::DVector::from_fn(m, |r, _| {
                let i = free[r];
                -v[i]
                    - (0..N)
                        .filter(|j| state[*j] > 0)
                        .map(|j| normal[i][j] * t[j])
                        .sum::<f64>()
            });
            if singular(&a) {
                continue;
            }
            let Some(x) = a.lu().solve(&rhs) else {
                continue;
            };
            for (r, &i) in free.iter().enumerate() {
                t[i] = x[r];
            }
            if free
                .iter()
                .any(|&i| !(bounds[i][0] - 1e-12..=bounds[i][1] + 1e-12).contains(&t[i]))
            {
                continue;
            }
        }
        let c = cost(&t);
        if best.is_none_or(|(_, b)| c < b) {
            best = Some((t, c));
        }
    }
    best.map(|(t, _)| t)
}

/// One input chart of a grey-balance fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GreyChartRecord {
    pub measurements: crate::io::InputFile,
    pub grey_balance: [f64; 2],
}

impl GreyBalanceFile {
    /// Reads and checks a `grey-balance.json`: its format, and that its
    /// balance, offset and tint lie within their limits
    /// (`chart::spec::ColorSpec::check_grey`) and its white and base are
    /// finite.
    pub fn read(path: &std::path::Path) -> Result<Self, FormatError> {
        let file: Self = GREY_BALANCE.read_json(path)?;
        let colour = crate::chart::spec::ColorSpec {
            grey_balance: file.grey_balance,
            grey_offset: file.grey_offset,
            grey_offset_tint: file.grey_offset_tint,
            ..Default::default()
        };
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        colour
            .check_grey()
            .and_then(|()| match (&file.white, &file.base) {
                (Some(w), _) if !finite(w) => Err(format!("white {w:?} is not finite")),
                (_, Some(b)) if !finite(b) => Err(format!("base {b:?} is not finite")),
                _ => Ok(()),
            })
            .map_err(|e| GREY_BALANCE.invalid(path, e))?;
        Ok(file)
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
            (-num / den).clamp(-GREY_BALANCE_LIMIT, GREY_BALANCE_LIMIT)
        } else {
            0.0
        };
        let predicted = (lines
            .iter()
            .map(|(a, b)| (a + b * gamma).powi(2))
            .sum::<f64>()
            / lines.len() as f64)
            .sqrt();
        // β_i ≈ b c_i through the origin, over the levels with a line.
        let (num, den) = points
            .iter()
            .zip(levels)
            .filter_map(|(pts, &c)| line(pts).map(|(_, b)| (b * c, c * c)))
            .fold((0.0, 0.0), |(n, d), (bc, cc)| (n + bc, d + cc));
        Ok(LayerGreyFit {
            grey_balance: gamma,
            levels_used: lines.len(),
            rms_shading_measured: measured,
            rms_shading_predicted: predicted,
            mean_slope: lines.iter().map(|l| l.1).sum::<f64>() / lines.len() as f64,
            slope_per_level: if den > 0.0 { num / den } else { 0.0 },
        })
    };
    Ok([fit(0)?, fit(1)?])
}

/// Refines the balance on `charts` measured at the skin's levels (see the
/// module documentation), from the grey charts' fits `single` (their
/// balance and slope per level). Returns the refined balance (each layer
/// within ±[`GREY_BALANCE_LIMIT`]) and the record of the refinement, `charts` left for
/// the caller to fill in. Errors say what to print: no usable patch, a
/// chart whose levels do not move the shading (all at 0).
pub fn refine_grey_balance(
    single: &[LayerGreyFit; 2],
    charts: &[GreyChart],
    tint: Option<OffsetTint>,
) -> Result<([f64; 2], GreyRefinement), String> {
    // Per patch: design levels (c_m, c_h), printed balance, measured k,
    // the shading its melanin offset brings by design (offset · response k).
    let mut rows: Vec<([f64; 2], [f64; 2], f64, f64)> = Vec::new();
    let mut measured_mean = Vec::new();
    let mut measured_rms = Vec::new();
    for (n, chart) in charts.iter().enumerate() {
        if chart.grey_offset[1] != 0.0 {
            return Err(format!(
                "chart {} (--chart) has a hemoglobin grey offset: the refinement sets only the melanin layer's",
                n + 1
            ));
        }
        let used: Vec<_> = chart
            .patches
            .iter()
            .filter(|p| !p.flagged && p.shading.is_finite())
            .filter_map(|p| {
                let c_m = *chart.levels[0].get(p.melanin_index)?;
                let c_h = *chart.levels[1].get(p.hemoglobin_index)?;
                Some((
                    [c_m, c_h],
                    chart.grey_balance,
                    p.shading,
                    chart.grey_offset[0] * chart.offset_response()[2],
                ))
            })
            .collect();
        if used.is_empty() {
            return Err(format!(
                "chart {} (--chart) has no unflagged patch with a shading reading: look at its ingest overlay",
                n + 1
            ));
        }
        let (mean, rms) = mean_and_rms(used.iter().map(|r| r.2));
        measured_mean.push(mean);
        measured_rms.push(rms);
        rows.extend(used);
    }
    let mut slope = [single[0].slope_per_level, single[1].slope_per_level];
    // Two or more balances among the charts: the slopes' common scale from
    // them (least squares of k's change against the predicted change over
    // the patches the charts share by design; where they share none, a
    // tinted base having moved the levels, over all their patches).
    let balances: Vec<[f64; 2]> = charts.iter().map(|c| c.grey_balance).collect();
    let distinct = balances
        .iter()
        .any(|b| (b[0] - balances[0][0]).abs() + (b[1] - balances[0][1]).abs() > 1e-9);
    let mut slope_measured = false;
    if distinct {
        let mut by_design: std::collections::BTreeMap<[u64; 2], Vec<usize>> = Default::default();
        for (i, r) in rows.iter().enumerate() {
            by_design.entry(r.0.map(f64::to_bits)).or_default().push(i);
        }
        let (mut num, mut den) = (0.0, 0.0);
        for same in by_design.values() {
            for (a, &i) in same.iter().enumerate() {
                for &j in &same[a + 1..] {
                    let (ri, rj) = (&rows[i], &rows[j]);
                    let predicted = slope[0] * ri.0[0] * (rj.1[0] - ri.1[0])
                        + slope[1] * ri.0[1] * (rj.1[1] - ri.1[1])
                        - slope[0] * (rj.3 - ri.3);
                    num += predicted * (rj.2 - ri.2);
                    den += predicted * predicted;
                }
            }
        }
        let scale = if den > 1e-12 {
            Some(num / den)
        } else {
            scale_over_all_patches(&rows, slope)
        };
        if let Some(scale) = scale.filter(|s| s.is_finite() && *s > 0.0) {
            slope = slope.map(|b| b * scale);
            slope_measured = true;
        }
    }
    // r = y + x·θ with x = (b_m c_m, b_h c_h, −b_m κ), θ = (γ_m, γ_h, o),
    // κ the shading a unit of the offset brings by design (1 neutral) and
    // y = k − x·θ₀: the normal equations N θ = −v.
    let regressors =
        |c: &[f64; 2], kappa: f64| [slope[0] * c[0], slope[1] * c[1], -slope[0] * kappa];
    let solve = |kappa: f64, limit: f64| {
        let mut normal = [[0.0; 3]; 3];
        let mut v = [0.0; 3];
        for (c, g, k, o) in &rows {
            let x = regressors(c, kappa);
            let y = k - x[0] * g[0] - x[1] * g[1] + slope[0] * o;
            for i in 0..3 {
                v[i] += x[i] * y;
                for j in 0..3 {
                    normal[i][j] += x[i] * x[j];
                }
            }
        }
        let bounds = [
            [-GREY_BALANCE_LIMIT, GREY_BALANCE_LIMIT],
            [-GREY_BALANCE_LIMIT, GREY_BALANCE_LIMIT],
            [0.0, limit],
        ];
        box_least_squares(&normal, &v, &bounds)
    };
    let refused = || {
        "the charts given with --chart do not tell the layers' balance apart (their levels do not vary, or the grey charts' slopes are 0): print them with `target --levels-from`"
            .to_string()
    };
    // Tinted once any chart was printed tinted, or once a neutral offset
    // runs into its limit (see `chart::inks`).
    let printed_tinted = charts
        .iter()
        .any(|c| c.grey_offset_tint.is_some() && c.grey_offset[0] > 0.0);
    let mut chosen = tint.filter(|_| printed_tinted);
    let neutral = (1.0, crate::chart::inks::GREY_OFFSET_LIMIT);
    let mut theta = match chosen {
        Some(t) => solve(t.response[2], t.limit),
        None => solve(neutral.0, neutral.1),
    }
    .ok_or_else(refused)?;
    if let Some(t) = tint.filter(|_| chosen.is_none() && theta[2] >= neutral.1 - 1e-9) {
        theta = solve(t.response[2], t.limit).ok_or_else(refused)?;
        chosen = Some(t);
    }
    let kappa = chosen.map_or(neutral.0, |t| t.response[2]);
    let gamma = [theta[0], theta[1]];
    let predicted: Vec<f64> = rows
        .iter()
        .map(|(c, g, k, o)| {
            let x = regressors(c, kappa);
            k + x[0] * (theta[0] - g[0]) + x[1] * (theta[1] - g[1])
                - slope[0] * (kappa * theta[2] - o)
        })
        .collect();
    let (predicted_mean, predicted_rms) = mean_and_rms(predicted.iter().copied());
    Ok((
        gamma,
        GreyRefinement {
            single_layer_balance: [single[0].grey_balance, single[1].grey_balance],
            slope_per_level: slope,
            grey_offset: theta[2],
            grey_offset_tint: chosen.map(|t| t.tint),
            base: chosen.and_then(|t| predicted_base(charts, &t, theta[2])),
            slope_measured,
            charts: Vec::new(),
            patches: rows.len(),
            measured_mean,
            measured_rms,
            predicted_mean,
            predicted_rms,
        },
    ))
}

/// The slopes' common scale `s` from charts that share no design:
/// `k = a₀ + a_m c_m + a_h c_h + s · p` by least squares over every patch,
/// `p` the shading the chart's balance and offset bring by the slopes
/// (`b_m c_m γ_m + b_h c_h γ_h − b_m · offset shading`), the plane the
/// shading of the undesigned print. Measured on the dark skin's two skin
/// charts: s = 0.85 (0.84 and 0.85 fitted apart for the balance and the
/// offset), RMS residual 0.022. `None` when `p` does not vary apart from
/// the plane. Hand-written: four coefficients, solved by nalgebra's SVD.
fn scale_over_all_patches(rows: &[([f64; 2], [f64; 2], f64, f64)], slope: [f64; 2]) -> Option<f64> {
    let n = rows.len();
    if n < 5 {
        return None;
    }
    let a = nalgebra::DMatrix::from_fn(n, 4, |i, j| {
        let (c, g, _, o) = &rows[i];
        match j {
            0 => 1.0,
            1 => c[0],
            2 => c[1],
            _ => slope[0] * c[0] * g[0] + slope[1] * c[1] * g[1] - slope[0] * o,
        }
    });
    let b = nalgebra::DVector::from_iterator(n, rows.iter().map(|r| r.2));
    let svd = a.svd(true, true);
    if svd.rank(1e-9 * svd.singular_values.max()) < 4 {
        return None;
    }
    svd.solve(&b, 1e-12).ok().map(|x| x[3])
}

/// A tint the refinement may give the melanin layer's grey offset once a
/// neutral one runs into its limit (see `chart::inks`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetTint {
    /// Density per unit of offset, R, G, B (averaging 1).
    pub tint: [f64; 3],
    /// What a unit of it moves by design in the basis, `(c_m, c_h, k)`
    /// ([`offset_response`]).
    pub response: [f64; 3],
    /// The largest offset, density: where the design's blank reaches the
    /// skin's origin, within [`TINTED_GREY_OFFSET_LIMIT`](crate::chart::inks::TINTED_GREY_OFFSET_LIMIT).
    pub limit: f64,
}

/// The skin's origin as a tint: `origin / mean(origin)`, up to
/// `mean(origin)` (at which the design's blank patch is the origin's
/// density, the skin's lightest pixels). `None` when a channel of the
/// origin is not above the printer's white or the origin's mean is within
/// the neutral limit (a neutral offset reaches as far).
pub fn origin_tint(basis: &PigmentBasis) -> Option<OffsetTint> {
    let origin = basis.origin;
    let mean = origin.iter().sum::<f64>() / 3.0;
    if !origin.iter().all(|&o| o > 0.0) || mean <= crate::chart::inks::GREY_OFFSET_LIMIT {
        return None;
    }
    let tint = origin.map(|o| o / mean);
    Some(OffsetTint {
        tint,
        response: offset_response(basis, Some(tint)),
        limit: mean.min(crate::chart::inks::TINTED_GREY_OFFSET_LIMIT),
    })
}

/// What a unit of grey offset of `tint` (R, G, B density; `None` =
/// neutral) moves by design in `basis`: `M⁻¹ · tint` (Tsumura et al. 2003,
/// eq. 3), `(c_m, c_h, k)`. Exactly `(0, 0, 1)` for a neutral offset, the
/// shading direction itself.
pub fn offset_response(basis: &PigmentBasis, tint: Option<[f64; 3]>) -> [f64; 3] {
    match tint {
        None => [0.0, 0.0, 1.0],
        Some(w) => crate::pigment::Decomposer::new(basis)
            .concentrations_f64(std::array::from_fn(|i| basis.origin[i] + w[i])),
    }
}

/// A chart's measured `c_m`, `c_h` at design level 0 of both layers: the
/// intercept of a plane through its unflagged patches' measured
/// concentrations against their design levels ([`plane_fit`]; a skin
/// chart's lowest hemoglobin level is not 0). `None` with fewer than 4
/// usable patches.
pub fn design_zero(chart: &GreyChart) -> Option<[f64; 2]> {
    let used: Vec<([f64; 2], [f64; 2])> = chart
        .patches
        .iter()
        .filter(|p| !p.flagged)
        .filter_map(|p| {
            let d = [
                *chart.levels[0].get(p.melanin_index)?,
                *chart.levels[1].get(p.hemoglobin_index)?,
            ];
            Some((d, p.pigments))
        })
        .collect();
    let design = |k: usize| used.iter().map(|u| u.0[k]).collect::<Vec<_>>();
    let measured = |k: usize| used.iter().map(|u| u.1[k]).collect::<Vec<_>>();
    let (x1, x2) = (design(0), design(1));
    let m = plane_fit(&x1, &x2, &measured(0))?;
    let h = plane_fit(&x1, &x2, &measured(1))?;
    Some([m.0[0], h.0[0]])
}

/// The base of a chart printed at `offset` of `tint`: the charts' measured
/// design zero ([`design_zero`]) as a line in their offset, fitted over
/// the charts printed neutral at offset 0 or at this tint; with one offset
/// among them, its slope is the tint's design response. `None` when no
/// chart gives a design zero.
pub fn predicted_base(charts: &[GreyChart], tint: &OffsetTint, offset: f64) -> Option<[f64; 2]> {
    let points: Vec<(f64, [f64; 2])> = charts
        .iter()
        .filter(|c| c.grey_offset[0] == 0.0 || c.grey_offset_tint == Some(tint.tint))
        .filter_map(|c| Some((c.grey_offset[0], design_zero(c)?)))
        .collect();
    if points.is_empty() {
        return None;
    }
    let n = points.len() as f64;
    let mean_o = points.iter().map(|p| p.0).sum::<f64>() / n;
    let s_oo: f64 = points.iter().map(|p| (p.0 - mean_o).powi(2)).sum();
    Some(std::array::from_fn(|k| {
        let mean = points.iter().map(|p| p.1[k]).sum::<f64>() / n;
        let slope = if s_oo > 1e-12 {
            points
                .iter()
                .map(|p| (p.0 - mean_o) * (p.1[k] - mean))
                .sum::<f64>()
                / s_oo
        } else {
            tint.response[k]
        };
        mean + slope * (offset - mean_o)
    }))
}

/// Mean and RMS of `values` (NaN for none).
fn mean_and_rms(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (n, sum, squares) =
        values.fold((0usize, 0.0, 0.0), |(n, s, q), v| (n + 1, s + v, q + v * v));
    (sum / n as f64, (squares / n as f64).sqrt())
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

/// [`ShadingFigures`] of the patches with finite `(c_m, c_h, k)`
/// ([`plane_fit`]); `None` with fewer than 4.
pub fn shading_figures(c_m: &[f64], c_h: &[f64], k: &[f64]) -> Option<ShadingFigures> {
    let (model, model_rmse, used) = plane_fit(c_m, c_h, k)?;
    let n = used.len();
    let used = nalgebra::DVector::from_vec(used);
    Some(ShadingFigures {
        patches: n,
        mean: used.mean(),
        rms: (used.norm_squared() / n as f64).sqrt(),
        model,
        model_rmse,
    })
}

/// `y ≈ a + b x₁ + c x₂` by least squares over the rows where all three
/// are finite: `([a, b, c], RMS residual, the y used)`; `None` with fewer
/// than 4 rows. Solved by nalgebra's SVD: smaller than setting up a linfa
/// dataset.
fn plane_fit(x1: &[f64], x2: &[f64], y: &[f64]) -> Option<([f64; 3], f64, Vec<f64>)> {
    let rows: Vec<[f64; 3]> = (0..y.len().min(x1.len()).min(x2.len()))
        .map(|i| [x1[i], x2[i], y[i]])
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
    Some((
        [x[0], x[1], x[2]],
        (residual.norm_squared() / n as f64).sqrt(),
        rows.iter().map(|r| r[2]).collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chart whose single-layer patches measure `k = a_layer · c (1 − γ / g0)`:
    /// the balance that nulls it is `g0` for every level.
    fn chart(gamma: [f64; 2], g0: [f64; 2]) -> GreyChart {
        let levels = [0.0, 0.2, 0.4, 0.6];
        let k = |layer: usize, i: usize| 0.4 * levels[i] * (1.0 - gamma[layer] / g0[layer]);
        grid_chart(gamma, levels, [0.1, 0.2], |m, h| {
            k(0, m) + k(1, h) + 0.01 * (m * h) as f64
        })
    }

    /// A 4 × 4 chart at `levels` (both layers) printed at `gamma`, patch
    /// `(m, h)` measuring `shading(m, h)` and pigments `levels − below`.
    fn grid_chart(
        gamma: [f64; 2],
        levels: [f64; 4],
        below: [f64; 2],
        shading: impl Fn(usize, usize) -> f64,
    ) -> GreyChart {
        let mut patches = Vec::new();
        for m in 0..4 {
            for h in 0..4 {
                patches.push(GreyPatch {
                    melanin_index: m,
                    hemoglobin_index: h,
                    shading: shading(m, h),
                    pigments: [levels[m] - below[0], levels[h] - below[1]],
                    flagged: false,
                });
            }
        }
        GreyChart {
            grey_balance: gamma,
            grey_offset: [0.0; 2],
            grey_offset_tint: None,
            basis: dark_basis(),
            levels: [levels.to_vec(), levels.to_vec()],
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

    /// A chart at the skin's levels whose every patch measures
    /// `k = c_m (0.3 + s b γ_m) + c_h (0.2 + s b γ_h)` with `b = −1.5`:
    /// nulled at `γ = (0.2, 0.1333…)` whatever the scale `s`.
    fn skin_chart(gamma: [f64; 2], scale: f64) -> GreyChart {
        skin_chart_with(gamma, scale, [0.3, 0.2])
    }

    /// As [`skin_chart`] with `k = c_m (k0_m + s b γ_m) + c_h (k0_h + s b γ_h)`.
    fn skin_chart_with(gamma: [f64; 2], scale: f64, k0: [f64; 2]) -> GreyChart {
        let levels = [0.0, 0.5, 1.0, 1.5];
        let b = -1.5 * scale;
        grid_chart(gamma, levels, [0.0; 2], |m, h| {
            levels[m] * (k0[0] + b * gamma[0]) + levels[h] * (k0[1] + b * gamma[1])
        })
    }

    fn single_fits(slope: f64) -> [LayerGreyFit; 2] {
        let fit = LayerGreyFit {
            grey_balance: 0.1,
            levels_used: 3,
            rms_shading_measured: vec![0.1],
            rms_shading_predicted: 0.0,
            mean_slope: slope,
            slope_per_level: slope,
        };
        [fit.clone(), fit]
    }

    #[test]
    fn the_refinement_nulls_the_shading_of_a_chart_at_the_skins_levels() {
        let want = [0.2, 0.2 / 1.5];
        // The grey charts' slope right: one chart is enough.
        let (g, r) =
            refine_grey_balance(&single_fits(-1.5), &[skin_chart([0.1, 0.1], 1.0)], None).unwrap();
        for k in 0..2 {
            assert!((g[k] - want[k]).abs() < 1e-9, "{g:?}");
        }
        assert!(r.predicted_rms < 1e-9 && r.measured_rms[0] > 0.1 && !r.slope_measured);
        assert_eq!(r.patches, 16);
        // The grey charts' slope 25 % too steep (the chart's is −1.2, its
        // null at 0.3 / 1.2, 0.2 / 1.2): one chart falls short of the balance…
        let want = [0.25, 0.2 / 1.2];
        let (g, _) =
            refine_grey_balance(&single_fits(-1.5), &[skin_chart([0.1, 0.1], 0.8)], None).unwrap();
        assert!(g[0] < want[0] - 0.01 && g[0] > 0.1, "{g:?}");
        // …two at different balances measure the scale and hit it.
        let two = [skin_chart([0.1, 0.1], 0.8), skin_chart([0.15, 0.12], 0.8)];
        let (g, r) = refine_grey_balance(&single_fits(-1.5), &two, None).unwrap();
        assert!(r.slope_measured);
        for k in 0..2 {
            assert!((g[k] - want[k]).abs() < 1e-9, "{g:?}");
        }
        assert!((r.slope_per_level[0] + 1.2).abs() < 1e-9);
    }

    #[test]
    fn charts_that_share_no_design_measure_the_scale_over_all_their_patches() {
        // As above (the chart's slope −1.2, the grey charts' −1.5), the
        // second chart at other levels: no design in common.
        let want = [0.25, 0.2 / 1.2];
        let levels = [0.1, 0.6, 1.1, 1.7];
        let gamma = [0.15, 0.12];
        let other = grid_chart(gamma, levels, [0.0; 2], |m, h| {
            levels[m] * (0.3 - 1.2 * gamma[0]) + levels[h] * (0.2 - 1.2 * gamma[1])
        });
        let two = [skin_chart([0.1, 0.1], 0.8), other];
        let (g, r) = refine_grey_balance(&single_fits(-1.5), &two, None).unwrap();
        assert!(r.slope_measured, "{r:?}");
        assert!((r.slope_per_level[0] + 1.2).abs() < 1e-9, "{r:?}");
        for k in 0..2 {
            assert!((g[k] - want[k]).abs() < 1e-9, "{g:?}");
        }
    }

    #[test]
    fn a_balance_beyond_the_limit_ends_on_the_boxs_best_edge() {
        // The hemoglobin layer would need γ_h = −2 / 1.5 = −1.33.
        let chart = skin_chart_with([0.1, 0.1], 1.0, [0.3, -2.0]);
        let (g, r) =
            refine_grey_balance(&single_fits(-1.5), std::slice::from_ref(&chart), None).unwrap();
        assert_eq!(g[1], -GREY_BALANCE_LIMIT);
        // The offset takes up part of what the balance cannot.
        assert!(r.grey_offset > 0.0, "{r:?}");
        // No point of the box does better (a 41 × 41 × 21 grid).
        let rms = |gamma: [f64; 2], offset: f64| {
            let k: Vec<f64> = chart
                .patches
                .iter()
                .map(|p| {
                    let c = [
                        chart.levels[0][p.melanin_index],
                        chart.levels[1][p.hemoglobin_index],
                    ];
                    p.shading - 1.5 * c[0] * (gamma[0] - 0.1) - 1.5 * c[1] * (gamma[1] - 0.1)
                        + 1.5 * offset
                })
                .collect();
            (k.iter().map(|v| v * v).sum::<f64>() / k.len() as f64).sqrt()
        };
        assert!((rms(g, r.grey_offset) - r.predicted_rms).abs() < 1e-12);
        for i in 0..=40 {
            for j in 0..=40 {
                for o in 0..=20 {
                    let p = [i as f64 / 20.0 - 1.0, j as f64 / 20.0 - 1.0];
                    let o = o as f64 / 20.0;
                    assert!(
                        rms(p, o) >= r.predicted_rms - 1e-12,
                        "{p:?} {o} beats {g:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_skin_darker_than_the_white_gets_a_grey_offset() {
        // k = −0.3 + c_m (0.3 − 1.5 γ_m) + c_h (0.2 − 1.5 γ_h) + 1.5 o: the
        // balances null the slopes, the offset o = 0.2 the intercept.
        let mut chart = skin_chart([0.1, 0.1], 1.0);
        chart.patches.iter_mut().for_each(|p| p.shading -= 0.3);
        let (g, r) = refine_grey_balance(&single_fits(-1.5), &[chart], None).unwrap();
        assert!(
            (g[0] - 0.2).abs() < 1e-9 && (g[1] - 0.2 / 1.5).abs() < 1e-9,
            "{g:?}"
        );
        assert!(
            (r.grey_offset - 0.2).abs() < 1e-9 && r.predicted_rms < 1e-9,
            "{r:?}"
        );
    }

    /// The lab's dark skin's basis (seed 2026).
    fn dark_basis() -> PigmentBasis {
        PigmentBasis::new(
            [0.7958, 0.5049, 0.3345],
            [0.5957, 0.7174, 0.3613],
            [1.964, 2.464, 2.803],
        )
        .unwrap()
    }

    #[test]
    fn an_offset_past_the_neutral_limit_is_tinted_and_its_base_predicted() {
        // k = −2 + … + 1.5 κ o: a neutral offset would need 1.33, past its
        // limit of 1; the skin's origin as a tint nulls it at 2 / (1.5 κ).
        let mut chart = skin_chart([0.1, 0.1], 1.0);
        chart.patches.iter_mut().for_each(|p| p.shading -= 2.0);
        let (_, neutral) =
            refine_grey_balance(&single_fits(-1.5), std::slice::from_ref(&chart), None).unwrap();
        assert_eq!(neutral.grey_offset, crate::chart::inks::GREY_OFFSET_LIMIT);
        assert!(neutral.predicted_rms > 0.1 && neutral.grey_offset_tint.is_none());
        assert_eq!(neutral.base, None);
        let tint = origin_tint(&dark_basis()).unwrap();
        let kappa = tint.response[2];
        assert!(kappa > 1.0 && 2.0 / (1.5 * kappa) < tint.limit, "{tint:?}");
        let (_, r) =
            refine_grey_balance(&single_fits(-1.5), std::slice::from_ref(&chart), Some(tint))
                .unwrap();
        assert_eq!(r.grey_offset_tint, Some(tint.tint));
        assert!((r.grey_offset - 2.0 / (1.5 * kappa)).abs() < 1e-9, "{r:?}");
        assert!(r.predicted_rms < 1e-9, "{r:?}");
        // One offset measured (0, design zero at 0): the base moves by the
        // tint's design response.
        let base = r.base.unwrap();
        for k in 0..2 {
            assert!(
                (base[k] - tint.response[k] * r.grey_offset).abs() < 1e-9,
                "{base:?}"
            );
        }
        // A chart printed at that tint, its design zero measured at
        // (−0.4, 0.08) at offset 1: the line through both measurements.
        let mut tinted = skin_chart([0.1, 0.1], 1.0);
        tinted.grey_offset = [1.0, 0.0];
        tinted.grey_offset_tint = Some(tint.tint);
        for p in &mut tinted.patches {
            p.pigments[0] -= 0.4;
            p.pigments[1] += 0.08;
        }
        let base = predicted_base(&[chart.clone(), tinted.clone()], &tint, 1.5).unwrap();
        assert!(
            (base[0] + 0.6).abs() < 1e-9 && (base[1] - 0.12).abs() < 1e-9,
            "{base:?}"
        );
        // A chart printed tinted keeps the refinement tinted, even where a
        // neutral offset would do.
        let mut light = tinted.clone();
        light
            .patches
            .iter_mut()
            .for_each(|p| p.shading += 1.5 * kappa);
        let (_, r) =
            refine_grey_balance(&single_fits(-1.5), std::slice::from_ref(&light), Some(tint))
                .unwrap();
        assert_eq!(r.grey_offset_tint, Some(tint.tint));
        assert!(
            r.grey_offset.abs() < 1e-9 && r.predicted_rms < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn a_dark_skins_origin_gives_a_tint_and_a_light_ones_none() {
        let dark = dark_basis();
        let t = origin_tint(&dark).unwrap();
        let mean = (1.964 + 2.464 + 2.803) / 3.0;
        assert!((t.tint.iter().sum::<f64>() - 3.0).abs() < 1e-12);
        assert!((t.limit - mean).abs() < 1e-12);
        // The response rebuilds the tint: c_m s_m + c_h s_h + k (1, 1, 1).
        for i in 0..3 {
            let d = t.response[0] * dark.melanin[i]
                + t.response[1] * dark.hemoglobin[i]
                + t.response[2];
            assert!((d - t.tint[i]).abs() < 1e-9, "{i}: {d}");
        }
        assert_eq!(offset_response(&dark, None), [0.0, 0.0, 1.0]);
        let light = PigmentBasis {
            origin: [0.8, 0.9, 1.2],
            ..dark
        };
        assert_eq!(origin_tint(&light), None);
    }

    #[test]
    fn a_refinement_without_levels_or_readings_is_refused() {
        let mut flat = skin_chart([0.1, 0.1], 1.0);
        flat.levels = [vec![0.0; 4], vec![0.0; 4]];
        let e = refine_grey_balance(&single_fits(-1.5), &[flat], None).unwrap_err();
        assert!(e.contains("--levels-from"), "{e}");
        let mut dark = skin_chart([0.1, 0.1], 1.0);
        dark.patches.iter_mut().for_each(|p| p.flagged = true);
        let e = refine_grey_balance(&single_fits(-1.5), &[dark], None).unwrap_err();
        assert!(e.contains("no unflagged patch"), "{e}");
    }

    #[test]
    fn the_slope_per_level_is_fitted_through_the_origin() {
        let g0 = [0.18, 0.22];
        let [m, _] = fit_grey_balance(&[chart([0.0, 0.0], g0), chart([0.3, 0.3], g0)]).unwrap();
        // k = 0.4 c (1 − γ / 0.18): dk/dγ = −0.4 c / 0.18.
        assert!((m.slope_per_level + 0.4 / 0.18).abs() < 1e-9, "{m:?}");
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
