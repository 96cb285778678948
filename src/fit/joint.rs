//! `joint-inversion`: a forward model from both layers' CMYK to the measured
//! pigments of a patch, inverted for the pigments a pixel is to show.
//!
//! The paper's methods (5.1–5.3) map each layer's CMYK from its own pigment
//! alone. But a patch's measured melanin depends on the hemoglobin layer's
//! inks too (cross-talk: the inks are not the pigments' spectra, and light
//! passes both layers), so a per-layer model averages that dependence over
//! the chart. This method models the chart the way the printer makes it:
//!
//! ```text
//! forward:  (CMYK_own, CMYK_other) -> (ln R, ln G, ln B of own, of other)
//! ```
//!
//! a ridge regression on the full quadratic in the 8 ink values
//! (1 + 8 + 36 terms, [`FORWARD_FEATURES`]), and inverts it on the chart's own
//! design: each layer's levels are a curve in CMYK (the chart printed `K` of
//! them), parametrised piecewise linearly by `t` in `[0, K−1]`. For a pixel's
//! component colours `y`, the inversion finds `(t_own, t_other)` minimising
//! `‖F(curve_own(t_own), curve_other(t_other)) − ln y‖²` (the best node of the
//! chart's grid, then damped Gauss–Newton inside the box) and prints
//! `curve_own(t_own)`. A target the printer cannot reach ends on the box's
//! edge: the printable design nearest to it.
//!
//! The grey axis is not a third target: the chart spans two degrees of
//! freedom (its two level indices), so the print's lightness is set by the
//! layers' grey balance (`fit::grey_balance`), and the inversion matches the
//! two pigments.
//!
//! The forward solve is written here rather than shared with `regression`:
//! its cross-validation needs each refit's coefficients (the inversion
//! evaluates the refitted model everywhere, not only at the held-out patch),
//! which the uncentred normal equations `A = ZᵀZ + λP` give exactly by the
//! Sherman–Morrison–Woodbury downdate `β₋F = β − A⁻¹Z_Fᵀ (I − Z_F A⁻¹ Z_Fᵀ)⁻¹ e_F`
//! (Golub & Van Loan, *Matrix Computations*, 4th ed., 2.1.4; for one patch
//! the residual `e_i / (1 − h_ii)` of ESL 2nd ed. Eq. 7.52).

use std::collections::BTreeMap;

use nalgebra::{Cholesky, DMatrix, Dyn};
use serde::{Deserialize, Serialize};

use super::FitError;
use super::data::{LayerData, PatchInputs};
use super::folds::Folds;
use super::method::{CvPredictions, Method, MethodName, Predictor, Progress, per_fold_predictions};

/// Ridge penalty on the forward model's non-constant terms, in squared ink
/// units summed over patches. The chart's CMYK lie on a 2-D surface in the
/// 8-D ink space, so most of the 44 terms are nearly collinear; directions
/// that carry the chart's signal have eigenvalues `≈ 10⁰ … 10³` (shrunk by
/// under 10⁻⁴), the rest are damped instead of fitted to noise.
pub const FORWARD_LAMBDA: f64 = 1e-4;

/// Terms of the forward model: the constant, 8 inks, 36 products.
pub const FORWARD_FEATURES: usize = 45;

/// Most levels a layer's design curve may hold (a chart has 30).
pub const MAX_CURVE_LEVELS: usize = 1024;

/// Outputs of the forward model: ln R, G, B of the own pigment's component
/// colour, then of the other's.
const OUTPUTS: usize = 6;

/// The forward model's leave-one-out figures (exact, from the one solve).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForwardFigures {
    pub patches: usize,
    /// RMS over patches and the 3 channels of the held-out error of the own
    /// pigment's ln component colour (natural-log units; for a channel of
    /// basis value `s` that is `s` times the concentration's error).
    pub rmse_own: f64,
    /// The same for the other pigment.
    pub rmse_other: f64,
    /// Largest per-patch error over the 6 outputs (RMS over them).
    pub max: f64,
}

/// A fitted joint inversion, for one layer (the "own" one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointModel {
    /// The forward model and the chart's design it is inverted on.
    pub inversion: Inversion,
    /// How well the forward model predicts held-out patches.
    pub forward: ForwardFigures,
}

/// A forward model and the design curves it is inverted on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Inversion {
    /// The forward model's coefficients per output (ln R, G, B own, then
    /// other), [`FORWARD_FEATURES`] each, in [`forward_features`]' order.
    pub coefficients: [Vec<f64>; OUTPUTS],
    /// The ridge penalty of the solve.
    pub lambda: f64,
    /// The own layer's chart levels: CMYK (0..1), ordered by the measured
    /// density of the own pigment, lightest first.
    pub own_curve: Vec<[f64; 4]>,
    /// The other layer's levels, likewise.
    pub other_curve: Vec<[f64; 4]>,
}

/// The forward model's terms for one ink pair: 1, the 8 inks (own CMYK,
/// other CMYK), then every product `x_i x_j` with `i <= j`.
pub fn forward_features(own: &[f64; 4], other: &[f64; 4]) -> [f64; FORWARD_FEATURES] {
    let x = [
        own[0], own[1], own[2], own[3], other[0], other[1], other[2], other[3],
    ];
    let mut z = [0.0; FORWARD_FEATURES];
    z[0] = 1.0;
    z[1..9].copy_from_slice(&x);
    let mut k = 9;
    for i in 0..8 {
        for j in i..8 {
            z[k] = x[i] * x[j];
            k += 1;
        }
    }
    z
}

fn observed(x: &PatchInputs) -> [f64; OUTPUTS] {
    [
        x.own[0].ln(),
        x.own[1].ln(),
        x.own[2].ln(),
        x.other[0].ln(),
        x.other[1].ln(),
        x.other[2].ln(),
    ]
}

fn squared_distance(a: &[f64; OUTPUTS], b: &[f64; OUTPUTS]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum()
}

/// CMYK at `t` on a piecewise-linear curve through `nodes` (`t` in `[0, K−1]`).
fn curve_at(nodes: &[[f64; 4]], t: f64) -> [f64; 4] {
    if nodes.len() == 1 {
        return nodes[0];
    }
    let i = (t.floor().max(0.0) as usize).min(nodes.len() - 2);
    let f = (t - i as f64).clamp(0.0, 1.0);
    std::array::from_fn(|c| nodes[i][c] + f * (nodes[i + 1][c] - nodes[i][c]))
}

/// A layer's chart levels: CMYK (0..1) per level, lightest first.
type DesignCurve = Vec<[f64; 4]>;

/// The distinct CMYK of `cmyk`, ordered by the mean of `density` over the
/// patches printed with each (lightest first).
fn design_curve(cmyk: &[[f64; 4]], density: &[f64]) -> DesignCurve {
    let mut levels: BTreeMap<[u64; 4], (f64, usize)> = BTreeMap::new();
    for (c, d) in cmyk.iter().zip(density) {
        let e = levels.entry(c.map(f64::to_bits)).or_insert((0.0, 0));
        e.0 += d;
        e.1 += 1;
    }
    let mut ordered: Vec<([f64; 4], f64)> = levels
        .into_iter()
        .map(|(bits, (sum, n))| (bits.map(f64::from_bits), sum / n as f64))
        .collect();
    ordered.sort_by(|a, b| a.1.total_cmp(&b.1));
    ordered.into_iter().map(|(c, _)| c).collect()
}

/// The solved forward model: `A = ZᵀZ + λP` factorised, `β`, and the design.
struct ForwardSolve {
    design: DMatrix<f64>,
    observations: DMatrix<f64>,
    factor: Cholesky<f64, Dyn>,
    beta: DMatrix<f64>,
}

impl ForwardSolve {
    fn new(data: &LayerData, lambda: f64) -> Result<Self, FitError> {
        let n = data.len();
        if n < FORWARD_FEATURES + 2 {
            return Err(FitError::Input(format!(
                "joint-inversion's forward model has {FORWARD_FEATURES} terms and needs at least {} patches, got {n}",
                FORWARD_FEATURES + 2
            )));
        }
        let rows: Vec<[f64; FORWARD_FEATURES]> = data
            .targets
            .iter()
            .zip(&data.other_targets)
            .map(|(own, other)| forward_features(own, other))
            .collect();
        let design = DMatrix::from_fn(n, FORWARD_FEATURES, |i, j| rows[i][j]);
        let obs: Vec<[f64; OUTPUTS]> = data.inputs.iter().map(observed).collect();
        let observations = DMatrix::from_fn(n, OUTPUTS, |i, j| obs[i][j]);
        if observations.iter().any(|v| !v.is_finite()) {
            return Err(FitError::Input(
                "joint-inversion: a component colour is not positive (its log is not finite)"
                    .into(),
            ));
        }
        let mut normal = design.transpose() * &design;
        for j in 1..FORWARD_FEATURES {
            normal[(j, j)] += lambda;
        }
        let factor = normal.cholesky().ok_or_else(|| {
            FitError::Numeric(
                "joint-inversion: the forward model's normal equations are not positive definite"
                    .into(),
            )
        })?;
        let beta = factor.solve(&(design.transpose() * &observations));
        Ok(Self {
            design,
            observations,
            factor,
            beta,
        })
    }

    /// The coefficients refitted without the patches `rows` (exact downdate),
    /// with the held-out residuals' leave-out errors `(I − H_FF)⁻¹ e_F`.
    fn without(&self, rows: &[usize]) -> Result<(DMatrix<f64>, DMatrix<f64>), FitError> {
        let m = rows.len();
        let z_f = DMatrix::from_fn(m, FORWARD_FEATURES, |a, j| self.design[(rows[a], j)]);
        let a_inv_zt = self.factor.solve(&z_f.transpose());
        let i_minus_h = DMatrix::identity(m, m) - &z_f * &a_inv_zt;
        let residual = DMatrix::from_fn(m, OUTPUTS, |a, c| {
            self.observations[(rows[a], c)] - z_f.row(a).dot(&self.beta.column(c).transpose())
        });
        let held = i_minus_h.lu().solve(&residual).ok_or_else(|| {
            FitError::Numeric(
                "joint-inversion: a fold cannot be held out (the other patches do not determine the forward model)".into(),
            )
        })?;
        Ok((&self.beta - a_inv_zt * &held, held))
    }

    fn leave_one_out_figures(&self) -> Result<ForwardFigures, FitError> {
        let n = self.design.nrows();
        let mut own = 0.0;
        let mut other = 0.0;
        let mut max: f64 = 0.0;
        for i in 0..n {
            let (_, held) = self.without(&[i])?;
            let e: Vec<f64> = held.row(0).iter().map(|v| v * v).collect();
            own += e[..3].iter().sum::<f64>();
            other += e[3..].iter().sum::<f64>();
            max = max.max((e.iter().sum::<f64>() / OUTPUTS as f64).sqrt());
        }
        Ok(ForwardFigures {
            patches: n,
            rmse_own: (own / (3 * n) as f64).sqrt(),
            rmse_other: (other / (3 * n) as f64).sqrt(),
            max,
        })
    }
}

fn coefficients_of(beta: &DMatrix<f64>) -> [Vec<f64>; OUTPUTS] {
    std::array::from_fn(|c| beta.column(c).iter().copied().collect())
}

/// The `joint-inversion` method.
#[derive(Clone, Copy, Debug)]
pub struct JointInversion {
    /// Ridge penalty of the forward model (0 < λ <= 1); [`FORWARD_LAMBDA`] by default.
    pub lambda: f64,
}

impl Default for JointInversion {
    fn default() -> Self {
        Self {
            lambda: FORWARD_LAMBDA,
        }
    }
}

impl JointInversion {
    fn check(&self, data: &LayerData) -> Result<(), FitError> {
        if !(self.lambda > 0.0 && self.lambda <= 1.0) {
            return Err(FitError::Params(format!(
                "the forward model's ridge penalty must be in (0, 1], not {}",
                self.lambda
            )));
        }
        if data.other_targets.len() != data.len() {
            return Err(FitError::Input(
                "joint-inversion needs the other layer's CMYK of every patch".into(),
            ));
        }
        Ok(())
    }

    /// Both layers' design curves of `data`.
    fn curves(data: &LayerData) -> Result<(DesignCurve, DesignCurve), FitError> {
        let density = |colour: &[f64; 3]| -colour.iter().map(|v| v.ln()).sum::<f64>();
        let own: Vec<f64> = data.inputs.iter().map(|x| density(&x.own)).collect();
        let other: Vec<f64> = data.inputs.iter().map(|x| density(&x.other)).collect();
        let curves = (
            design_curve(&data.targets, &own),
            design_curve(&data.other_targets, &other),
        );
        for (name, curve) in [("own", &curves.0), ("other", &curves.1)] {
            if !(2..=MAX_CURVE_LEVELS).contains(&curve.len()) {
                return Err(FitError::Input(format!(
                    "joint-inversion needs 2..={MAX_CURVE_LEVELS} distinct CMYK levels on each layer; the {name} layer has {}",
                    curve.len()
                )));
            }
        }
        Ok(curves)
    }
}

impl Method for JointInversion {
    type Model = JointModel;

    fn name(&self) -> MethodName {
        MethodName::JointInversion
    }

    fn fit(&self, data: &LayerData) -> Result<JointModel, FitError> {
        self.check(data)?;
        let (own_curve, other_curve) = Self::curves(data)?;
        let solve = ForwardSolve::new(data, self.lambda)?;
        Ok(JointModel {
            inversion: Inversion {
                coefficients: coefficients_of(&solve.beta),
                lambda: self.lambda,
                own_curve,
                other_curve,
            },
            forward: solve.leave_one_out_figures()?,
        })
    }

    /// Exact held-out predictions from one solve: per fold, the forward
    /// model refitted without it (Sherman–Morrison–Woodbury), inverted for
    /// the fold's patches. The design curves are the chart's design (what
    /// was printed), shared by every fold.
    fn cross_validate(
        &self,
        data: &LayerData,
        folds: &Folds,
        progress: Progress<'_>,
    ) -> Result<CvPredictions, FitError> {
        self.check(data)?;
        let (own_curve, other_curve) = Self::curves(data)?;
        let solve = ForwardSolve::new(data, self.lambda)?;
        per_fold_predictions(data, folds, progress, |f| {
            let (beta, _) = solve.without(&folds.held_out(f))?;
            Ok(Inversion {
                coefficients: coefficients_of(&beta),
                lambda: self.lambda,
                own_curve: own_curve.clone(),
                other_curve: other_curve.clone(),
            })
        })
    }
}

/// Gauss–Newton steps at most per inversion.
const MAX_STEPS: usize = 40;

impl JointModel {
    /// Predicted CMYK (0..1) of the own layer per input.
    pub fn predict(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.inversion.predict(inputs)
    }
}

impl Predictor for JointModel {
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.predict(inputs)
    }
}

impl Predictor for Inversion {
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.predict(inputs)
    }
}

impl Inversion {
    /// The forward model's ln component colours (own, other) for an ink pair.
    pub fn forward(&self, own: &[f64; 4], other: &[f64; 4]) -> [f64; OUTPUTS] {
        let z = forward_features(own, other);
        std::array::from_fn(|c| {
            self.coefficients[c]
                .iter()
                .zip(&z)
                .map(|(b, v)| b * v)
                .sum()
        })
    }

    fn forward_at(&self, t: [f64; 2]) -> [f64; OUTPUTS] {
        self.forward(
            &curve_at(&self.own_curve, t[0]),
            &curve_at(&self.other_curve, t[1]),
        )
    }

    /// The forward model at every node pair of the chart, `[a * K_other + b]`.
    fn node_grid(&self) -> Vec<[f64; OUTPUTS]> {
        let mut grid = Vec::with_capacity(self.own_curve.len() * self.other_curve.len());
        for own in &self.own_curve {
            for other in &self.other_curve {
                grid.push(self.forward(own, other));
            }
        }
        grid
    }

    /// The design `(t_own, t_other)` whose forward prediction is nearest to
    /// the observed ln colours `y`, inside `[0, K−1]²`.
    fn invert(&self, grid: &[[f64; OUTPUTS]], y: &[f64; OUTPUTS]) -> [f64; 2] {
        let k_other = self.other_curve.len();
        let best = grid
            .iter()
            .enumerate()
            .map(|(i, g)| (i, squared_distance(g, y)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(0, |(i, _)| i);
        let upper = [
            (self.own_curve.len() - 1) as f64,
            (self.other_curve.len() - 1) as f64,
        ];
        let mut t = [(best / k_other) as f64, (best % k_other) as f64];
        let mut value = self.forward_at(t);
        let mut cost = squared_distance(&value, y);
        let mut damping = 1e-3;
        const H: f64 = 1e-4;
        for _ in 0..MAX_STEPS {
            // Central differences, one-sided at the box's edges.
            let jacobian: [[f64; OUTPUTS]; 2] = std::array::from_fn(|k| {
                let mut lo = t;
                let mut hi = t;
                lo[k] = (t[k] - H).max(0.0);
                hi[k] = (t[k] + H).min(upper[k]);
                let (a, b) = (self.forward_at(lo), self.forward_at(hi));
                std::array::from_fn(|c| (b[c] - a[c]) / (hi[k] - lo[k]))
            });
            let r: [f64; OUTPUTS] = std::array::from_fn(|c| value[c] - y[c]);
            let dot = |a: &[f64; OUTPUTS], b: &[f64; OUTPUTS]| -> f64 {
                a.iter().zip(b).map(|(p, q)| p * q).sum()
            };
            let (j0, j1) = (&jacobian[0], &jacobian[1]);
            let (a00, a01, a11) = (dot(j0, j0), dot(j0, j1), dot(j1, j1));
            let (g0, g1) = (dot(j0, &r), dot(j1, &r));
            let mut improved = false;
            while damping < 1e8 {
                let (m00, m11) = (a00 * (1.0 + damping) + 1e-15, a11 * (1.0 + damping) + 1e-15);
                let det = m00 * m11 - a01 * a01;
                let step = [(-g0 * m11 + g1 * a01) / det, (-g1 * m00 + g0 * a01) / det];
                let next = [
                    (t[0] + step[0]).clamp(0.0, upper[0]),
                    (t[1] + step[1]).clamp(0.0, upper[1]),
                ];
                let next_value = self.forward_at(next);
                let next_cost = squared_distance(&next_value, y);
                if next_cost < cost {
                    let moved = (next[0] - t[0]).abs() + (next[1] - t[1]).abs();
                    (t, value, cost) = (next, next_value, next_cost);
                    damping = (damping * 0.3).max(1e-9);
                    improved = moved > 1e-10;
                    break;
                }
                damping *= 10.0;
            }
            if !improved {
                break;
            }
        }
        t
    }

    /// The design position `(t_own, t_other)` of each input (chart level
    /// units, 0 = the lightest level).
    pub fn design_positions(&self, inputs: &[PatchInputs]) -> Vec<[f64; 2]> {
        let grid = self.node_grid();
        inputs
            .iter()
            .map(|x| self.invert(&grid, &observed(x)))
            .collect()
    }

    /// Predicted CMYK (0..1) of the own layer per input.
    pub fn predict(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.design_positions(inputs)
            .into_iter()
            .map(|t| curve_at(&self.own_curve, t[0]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::data::Layer;
    use crate::fit::method::naive_cross_validation;
    use crate::fit::regression::Regression;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Basis colours of the two pigments (per unit concentration).
    const S_M: [f64; 3] = [0.74, 0.56, 0.37];
    const S_H: [f64; 3] = [0.23, 0.72, 0.66];

    /// A layer's CMYK at design value `s` (0..1): a nonlinear curve.
    fn inks_m(s: f64) -> [f64; 4] {
        [0.1 * s, 0.35 * s + 0.1 * s * s, 0.5 * s, 0.08 * s * s]
    }
    fn inks_h(s: f64) -> [f64; 4] {
        [0.05 * s, 0.6 * s, 0.35 * s + 0.1 * s * s, 0.0]
    }

    /// The virtual printer of these tests: what a patch printed at design
    /// `(s_m, s_h)` measures, with known cross-talk (each layer's inks add
    /// to the other pigment) and a saturating response.
    fn printed(s_m: f64, s_h: f64) -> (f64, f64) {
        let c_m = 1.2 * s_m - 0.25 * s_m * s_m + 0.30 * s_h;
        let c_h = 1.0 * s_h - 0.15 * s_h * s_h + 0.25 * s_m + 0.1 * s_m * s_h;
        (c_m, c_h)
    }

    fn colours(c_m: f64, c_h: f64) -> ([f64; 3], [f64; 3]) {
        (S_M.map(|s| (-c_m * s).exp()), S_H.map(|s| (-c_h * s).exp()))
    }

    /// Both layers' training data of a `k × k` chart with measurement noise.
    fn chart(k: usize, noise: f64, seed: u64) -> (LayerData, LayerData) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let normal = Normal::new(0.0, noise.max(1e-300)).unwrap();
        let mut mel = LayerData {
            layer: Layer::Melanin,
            inputs: Vec::new(),
            targets: Vec::new(),
            other_targets: Vec::new(),
        };
        let mut hem = mel.clone();
        hem.layer = Layer::Hemoglobin;
        for i in 0..k {
            for j in 0..k {
                let (s_m, s_h) = (i as f64 / (k - 1) as f64, j as f64 / (k - 1) as f64);
                let (c_m, c_h) = printed(s_m, s_h);
                let (c_m, c_h) = (c_m + normal.sample(&mut rng), c_h + normal.sample(&mut rng));
                let (own_m, own_h) = colours(c_m, c_h);
                mel.inputs.push(PatchInputs {
                    own: own_m,
                    other: own_h,
                });
                hem.inputs.push(PatchInputs {
                    own: own_h,
                    other: own_m,
                });
                mel.targets.push(inks_m(s_m));
                mel.other_targets.push(inks_h(s_h));
                hem.targets.push(inks_h(s_h));
                hem.other_targets.push(inks_m(s_m));
            }
        }
        (mel, hem)
    }

    /// The design value whose CMYK on the layer's curve is nearest `cmyk`.
    fn design_of(cmyk: &[f64; 4], inks: fn(f64) -> [f64; 4]) -> f64 {
        (0..=10_000)
            .map(|i| i as f64 / 10_000.0)
            .min_by(|a, b| {
                let d = |s: f64| {
                    let c = inks(s);
                    (0..4).map(|k| (c[k] - cmyk[k]).powi(2)).sum::<f64>()
                };
                d(*a).total_cmp(&d(*b))
            })
            .unwrap()
    }

    /// The closed loop of these tests: each target `(c_m, c_h)` through both
    /// layers' models to CMYK, printed by the virtual printer, measured; the
    /// RMS error of the measured pigments against the targets.
    fn closed_loop_rmse<P: Predictor>(mel: &P, hem: &P, targets: &[(f64, f64)]) -> f64 {
        let mut sum = 0.0;
        for &(c_m, c_h) in targets {
            let (own_m, own_h) = colours(c_m, c_h);
            let m = mel.predict_cmyk(&[PatchInputs {
                own: own_m,
                other: own_h,
            }])[0];
            let h = hem.predict_cmyk(&[PatchInputs {
                own: own_h,
                other: own_m,
            }])[0];
            let (p_m, p_h) = printed(design_of(&m, inks_m), design_of(&h, inks_h));
            sum += (p_m - c_m).powi(2) + (p_h - c_h).powi(2);
        }
        (sum / (2 * targets.len()) as f64).sqrt()
    }

    /// Targets inside the printer's gamut: printed designs off the chart's nodes.
    fn reachable_targets() -> Vec<(f64, f64)> {
        let mut v = Vec::new();
        for i in 0..7 {
            for j in 0..7 {
                let (s_m, s_h) = (0.07 + 0.13 * i as f64, 0.05 + 0.14 * j as f64);
                v.push(printed(s_m, s_h));
            }
        }
        v
    }

    #[test]
    fn features_are_the_constant_the_inks_and_their_products() {
        let z = forward_features(&[0.1, 0.2, 0.3, 0.4], &[0.5, 0.6, 0.7, 0.8]);
        assert_eq!(z[0], 1.0);
        assert_eq!(z[1..9], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]);
        assert!((z[9] - 0.01).abs() < 1e-15); // c_own²
        assert!((z[10] - 0.02).abs() < 1e-15); // c_own m_own
        assert!((z[44] - 0.64).abs() < 1e-15); // k_other²
    }

    #[test]
    fn inverting_the_forward_model_recovers_the_printed_design() {
        let (mel, _) = chart(12, 0.0, 1);
        let model = JointInversion::default().fit(&mel).unwrap();
        assert_eq!(model.inversion.own_curve.len(), 12);
        assert_eq!(
            model.inversion.own_curve[0],
            inks_m(0.0),
            "lightest level first"
        );
        // A design between the nodes (t = 11 s): its measurement inverts to it.
        for (s_m, s_h) in [(0.33, 0.71), (0.05, 0.95), (0.8, 0.2)] {
            let (c_m, c_h) = printed(s_m, s_h);
            let (own, other) = colours(c_m, c_h);
            let t = model
                .inversion
                .design_positions(&[PatchInputs { own, other }])[0];
            assert!(
                (t[0] / 11.0 - s_m).abs() < 0.01 && (t[1] / 11.0 - s_h).abs() < 0.01,
                "design ({s_m}, {s_h}) inverted to {:?}",
                [t[0] / 11.0, t[1] / 11.0]
            );
        }
        assert!(model.forward.rmse_own < 0.01, "{:?}", model.forward);
    }

    #[test]
    fn a_target_out_of_gamut_ends_on_the_chart_edge() {
        let (mel, _) = chart(10, 0.0, 2);
        let model = JointInversion::default().fit(&mel).unwrap();
        let (own, other) = colours(5.0, -1.0);
        let t = model
            .inversion
            .design_positions(&[PatchInputs { own, other }])[0];
        assert_eq!(t, [9.0, 0.0]);
        let p = model.predict(&[PatchInputs { own, other }])[0];
        assert_eq!(p, inks_m(1.0));
    }

    #[test]
    fn downdated_cross_validation_equals_refitting() {
        let (mel, _) = chart(10, 0.01, 3);
        let none = |_: u64, _: u64| {};
        let method = JointInversion::default();
        for folds in [
            Folds::leave_one_out(mel.len()),
            Folds::k_fold(mel.len(), 7, 2),
        ] {
            let fast = method.cross_validate(&mel, &folds, &none).unwrap();
            let slow = naive_cross_validation(&method, &mel, &folds, &none).unwrap();
            let worst = fast
                .predictions
                .iter()
                .zip(&slow.predictions)
                .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
                .fold(0.0, f64::max);
            // Measured: 3e-14.
            assert!(worst < 1e-9, "{worst:e}");
        }
    }

    #[test]
    fn with_cross_talk_the_joint_inversion_closes_the_loop_better_than_per_layer_regression() {
        let (mel, hem) = chart(30, 0.003, 4);
        let targets = reachable_targets();
        let joint = JointInversion::default();
        let per_layer = Regression::own();
        let joint_error = closed_loop_rmse(
            &joint.fit(&mel).unwrap(),
            &joint.fit(&hem).unwrap(),
            &targets,
        );
        let regression_error = closed_loop_rmse(
            &per_layer.fit(&mel).unwrap(),
            &per_layer.fit(&hem).unwrap(),
            &targets,
        );
        // Measured: joint 0.00037, regression 0.067 (density units): the
        // per-layer model cannot know the other layer's share of its pigment.
        assert!(
            joint_error < 0.5 * regression_error,
            "joint {joint_error:.4}, regression {regression_error:.4}"
        );
        assert!(joint_error < 0.01, "joint {joint_error:.4}");
    }
}
