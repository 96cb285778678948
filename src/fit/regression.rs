//! Multiple regression on the logs of the component colours (paper 5.2, Eq.
//! 1-2): per CMYK channel `D = a_R ln R + a_G ln G + a_B ln B + b`, and the
//! `regression-joint` variant that adds the other pigment's logs and the
//! same-channel cross products (cross-talk between the layers).
//!
//! The log features are collinear by construction (`ln R_mel = -c_m s_m,R`:
//! all three are multiples of one concentration), so ordinary least squares
//! is singular. The solve is ridge regression with an unpenalised intercept
//! and a fixed tiny `λ` ([`RIDGE_LAMBDA`]), solved by QR of the augmented
//! centred design `[X_c; √λ I]` (Hastie, Tibshirani & Friedman, *Elements of
//! Statistical Learning*, 2nd ed., Eq. 3.44 and Ex. 3.12; the SVD only
//! supplies the reported singular values), which is stable at any rank and keeps the
//! exact leave-one-out shortcut: for a linear smoother `ŷ = H y` with a fixed
//! penalty, the residuals of the refits without a fold `F` are
//! `(I − H_FF)⁻¹ e_F` (for one patch `e_i / (1 − h_ii)`; ESL Eq. 7.52).
//! linfa-linear is not used: its QR solve reports nothing about, and does not
//! survive, collinear inputs.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::FitError;
use super::data::{LayerData, PatchInputs};
use super::folds::Folds;
use super::method::{CvPredictions, Method, MethodName, Predictor, Progress};

/// Ridge penalty on the slope coefficients, in squared natural-log units
/// summed over patches. Directions of the design that carry signal have
/// `σ² ≈ 10¹ … 10³` (shrunk by < 10⁻⁷); directions that exist only through
/// rounding have `σ² ≈ 10⁻²⁸` and are removed.
pub const RIDGE_LAMBDA: f64 = 1e-6;

/// Which features a regression uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeatureSet {
    /// `ln R, ln G, ln B` of the layer's own pigment (the paper's).
    Own,
    /// Own logs, the other pigment's logs, and `ln X_own · ln X_other` per channel.
    Joint,
}

impl FeatureSet {
    /// The feature names, in coefficient order.
    pub fn names(self) -> Vec<String> {
        let own = ["ln_r", "ln_g", "ln_b"].map(String::from);
        match self {
            FeatureSet::Own => own.to_vec(),
            FeatureSet::Joint => {
                let mut v = own.to_vec();
                v.extend(["ln_r_other", "ln_g_other", "ln_b_other"].map(String::from));
                v.extend(
                    [
                        "ln_r_x_ln_r_other",
                        "ln_g_x_ln_g_other",
                        "ln_b_x_ln_b_other",
                    ]
                    .map(String::from),
                );
                v
            }
        }
    }

    /// The feature vector of one input.
    pub fn features(self, x: &PatchInputs) -> Vec<f64> {
        let own = x.own.map(f64::ln);
        match self {
            FeatureSet::Own => own.to_vec(),
            FeatureSet::Joint => {
                let other = x.other.map(f64::ln);
                let mut v = own.to_vec();
                v.extend(other);
                v.extend((0..3).map(|c| own[c] * other[c]));
                v
            }
        }
    }
}

/// What the solve saw of the design matrix.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegressionDiagnostics {
    /// Patches and features of the design.
    pub patches: usize,
    pub features: usize,
    /// Singular values of the centred design, largest first.
    pub singular_values: Vec<f64>,
    /// Largest over smallest singular value; `None` when the smallest is 0.
    pub condition_number: Option<f64>,
    /// Singular values above `σ_max · max(n, p) · ε` (numpy's matrix_rank rule).
    pub effective_rank: usize,
    /// The ridge penalty used.
    pub lambda: f64,
}

/// A fitted regression: per CMYK channel an intercept and one slope per feature.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegressionModel {
    pub feature_set: FeatureSet,
    pub feature_names: Vec<String>,
    /// `slopes[channel][feature]`, channels C, M, Y, K.
    pub slopes: [Vec<f64>; 4],
    /// Intercept `b` per channel.
    pub intercepts: [f64; 4],
    pub diagnostics: RegressionDiagnostics,
}

impl RegressionModel {
    /// Predicted CMYK per input (not clamped).
    pub fn predict(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        inputs
            .iter()
            .map(|x| {
                let f = self.feature_set.features(x);
                std::array::from_fn(|c| {
                    self.intercepts[c]
                        + self.slopes[c]
                            .iter()
                            .zip(&f)
                            .map(|(a, v)| a * v)
                            .sum::<f64>()
                })
            })
            .collect()
    }
}

/// The ridge solve of one design, shared by the fit and the shortcut.
struct RidgeSolve {
    means: Vec<f64>,
    target_means: [f64; 4],
    /// The top `n` rows of `Q` in the QR of the augmented design: the
    /// centred hat matrix is `Q_top Q_topᵀ`.
    q_top: DMatrix<f64>,
    slopes: [Vec<f64>; 4],
    diagnostics: RegressionDiagnostics,
}

/// Ridge regression by the QR of the augmented design `[X_c; √λ I]`
/// (Golub & Van Loan, *Matrix Computations*, 4th ed., 6.1.4), which is full
/// rank for any `λ > 0` however collinear `X` is. nalgebra's SVD gives wrong
/// singular vectors for exactly rank-deficient matrices (measured: 1.1
/// reconstruction error on this design), so it is used only for the
/// singular values that the diagnostics report.
fn solve(features: &[Vec<f64>], targets: &[[f64; 4]], lambda: f64) -> Result<RidgeSolve, FitError> {
    let n = features.len();
    let p = features.first().map_or(0, Vec::len);
    if n < p + 2 {
        return Err(FitError::Input(format!(
            "a regression on {p} features needs at least {} patches, got {n}",
            p + 2
        )));
    }
    let means: Vec<f64> = (0..p)
        .map(|j| features.iter().map(|f| f[j]).sum::<f64>() / n as f64)
        .collect();
    let target_means: [f64; 4] =
        std::array::from_fn(|c| targets.iter().map(|t| t[c]).sum::<f64>() / n as f64);
    let x = DMatrix::from_fn(n, p, |i, j| features[i][j] - means[j]);
    if x.iter().any(|v| !v.is_finite()) {
        return Err(FitError::Numeric(
            "the regression design has non-finite values".into(),
        ));
    }
    let root = lambda.sqrt();
    let augmented = DMatrix::from_fn(n + p, p, |i, j| {
        if i < n {
            x[(i, j)]
        } else if i - n == j {
            root
        } else {
            0.0
        }
    });
    let qr = augmented.qr();
    let (q, r) = (qr.q(), qr.r());
    let q_top = q.rows(0, n).into_owned();
    let mut slopes: [Vec<f64>; 4] = Default::default();
    for (c, slope) in slopes.iter_mut().enumerate() {
        let y = DVector::from_fn(n, |i, _| targets[i][c] - target_means[c]);
        let qty = q_top.transpose() * y;
        let beta = r.solve_upper_triangular(&qty).ok_or_else(|| {
            FitError::Numeric("the regression is singular: use a ridge penalty above 0".into())
        })?;
        *slope = beta.iter().copied().collect();
    }
    let mut sigma: Vec<f64> = x.singular_values().iter().copied().collect();
    sigma.sort_by(|a, b| b.total_cmp(a));
    let max = sigma.first().copied().unwrap_or(0.0);
    let min = sigma.last().copied().unwrap_or(0.0);
    let tol = max * n.max(p) as f64 * f64::EPSILON;
    let diagnostics = RegressionDiagnostics {
        patches: n,
        features: p,
        condition_number: (min > 0.0).then(|| max / min),
        effective_rank: sigma.iter().filter(|&&s| s > tol).count(),
        singular_values: sigma,
        lambda,
    };
    Ok(RidgeSolve {
        means,
        target_means,
        q_top,
        slopes,
        diagnostics,
    })
}

/// `regression` or `regression-joint`.
#[derive(Clone, Copy, Debug)]
pub struct Regression {
    pub feature_set: FeatureSet,
    /// Ridge penalty (0 < λ <= 1); [`RIDGE_LAMBDA`] by default.
    pub lambda: f64,
}

impl Regression {
    /// The paper's regression on the layer's own log RGB.
    pub fn own() -> Self {
        Self {
            feature_set: FeatureSet::Own,
            lambda: RIDGE_LAMBDA,
        }
    }

    /// Both pigments' log RGB and their cross products.
    pub fn joint() -> Self {
        Self {
            feature_set: FeatureSet::Joint,
            lambda: RIDGE_LAMBDA,
        }
    }

    fn validate(&self) -> Result<(), FitError> {
        if !(self.lambda > 0.0 && self.lambda <= 1.0) {
            return Err(FitError::Params(format!(
                "the ridge penalty must be in (0, 1], not {}",
                self.lambda
            )));
        }
        Ok(())
    }

    fn design(&self, data: &LayerData) -> Vec<Vec<f64>> {
        data.inputs
            .iter()
            .map(|x| self.feature_set.features(x))
            .collect()
    }
}

impl Predictor for RegressionModel {
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.predict(inputs)
    }
}

impl Method for Regression {
    type Model = RegressionModel;

    fn name(&self) -> MethodName {
        match self.feature_set {
            FeatureSet::Own => MethodName::Regression,
            FeatureSet::Joint => MethodName::RegressionJoint,
        }
    }

    /// The model's `feature_set` says which method made it (`regression`
    /// or `regression-joint`).
    fn fit(&self, data: &LayerData) -> Result<RegressionModel, FitError> {
        self.validate()?;
        let s = solve(&self.design(data), &data.targets, self.lambda)?;
        let intercepts: [f64; 4] = std::array::from_fn(|c| {
            s.target_means[c]
                - s.slopes[c]
                    .iter()
                    .zip(&s.means)
                    .map(|(a, m)| a * m)
                    .sum::<f64>()
        });
        Ok(RegressionModel {
            feature_set: self.feature_set,
            feature_names: self.feature_set.names(),
            slopes: s.slopes,
            intercepts,
            diagnostics: s.diagnostics,
        })
    }

    /// Exact held-out predictions from one solve: per fold `F`,
    /// `y_F − (I − H_FF)⁻¹ e_F`, with `H = 11ᵀ/n + Q_top Q_topᵀ`.
    fn cross_validate(
        &self,
        data: &LayerData,
        folds: &Folds,
        progress: Progress<'_>,
    ) -> Result<CvPredictions, FitError> {
        self.validate()?;
        let features = self.design(data);
        let s = solve(&features, &data.targets, self.lambda)?;
        let n = data.len();
        let fitted: Vec<[f64; 4]> = features
            .iter()
            .map(|f| {
                std::array::from_fn(|c| {
                    s.target_means[c]
                        + s.slopes[c]
                            .iter()
                            .zip(f.iter().zip(&s.means))
                            .map(|(a, (v, m))| a * (v - m))
                            .sum::<f64>()
                })
            })
            .collect();
        let hat = |i: usize, j: usize| 1.0 / n as f64 + s.q_top.row(i).dot(&s.q_top.row(j));
        let mut predictions = vec![[f64::NAN; 4]; n];
        for f in 0..folds.count() {
            let rows = folds.held_out(f);
            let m = rows.len();
            let i_minus_h = DMatrix::from_fn(m, m, |a, b| {
                let delta = if a == b { 1.0 } else { 0.0 };
                delta - hat(rows[a], rows[b])
            });
            let lu = i_minus_h.lu();
            for c in 0..4 {
                let e = DVector::from_fn(m, |a, _| data.targets[rows[a]][c] - fitted[rows[a]][c]);
                let held = lu.solve(&e).ok_or_else(|| {
                    FitError::Numeric(format!(
                        "fold {f} cannot be held out: the other patches do not determine the regression"
                    ))
                })?;
                for (a, &i) in rows.iter().enumerate() {
                    predictions[i][c] = data.targets[i][c] - held[a];
                }
            }
        }
        progress(1, 1);
        Ok(CvPredictions::new(predictions))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::data::Layer;
    use crate::fit::method::naive_cross_validation;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Patches whose component colours are exact functions of one
    /// concentration each (as the table's are), with nonlinear CMYK targets.
    fn collinear_data(n: usize, seed: u64) -> LayerData {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let s_own = [0.75, 0.55, 0.35];
        let s_other = [0.2, 0.7, 0.68];
        let mut inputs = Vec::new();
        let mut targets = Vec::new();
        for _ in 0..n {
            let c: f64 = rng.gen_range(0.05..2.0);
            let h: f64 = rng.gen_range(0.05..2.0);
            inputs.push(PatchInputs {
                own: s_own.map(|s| (-c * s).exp()),
                other: s_other.map(|s| (-h * s).exp()),
            });
            targets.push([
                0.1 + 0.3 * c,
                0.05 + 0.2 * c * c,
                0.4 * c + 0.05 * h,
                0.01 + rng.gen_range(0.0..0.02),
            ]);
        }
        LayerData {
            layer: Layer::Melanin,
            inputs,
            targets,
            other_targets: Vec::new(),
        }
    }

    #[test]
    fn hat_matrix_loo_equals_naive_refits() {
        let data = collinear_data(120, 1);
        let none = |_: u64, _: u64| {};
        for method in [Regression::own(), Regression::joint()] {
            for folds in [Folds::leave_one_out(120), Folds::k_fold(120, 7, 2)] {
                let fast = method.cross_validate(&data, &folds, &none).unwrap();
                let slow = naive_cross_validation(&method, &data, &folds, &none).unwrap();
                let worst = fast
                    .predictions
                    .iter()
                    .zip(&slow.predictions)
                    .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
                    .fold(0.0, f64::max);
                assert!(worst < 1e-9, "{}: {worst:e}", method.name());
            }
        }
    }

    #[test]
    fn collinear_design_is_reported_and_does_not_blow_up() {
        let data = collinear_data(200, 2);
        let model = Regression::own().fit(&data).unwrap();
        // Three log features that are multiples of one concentration: rank 1.
        assert_eq!(model.diagnostics.effective_rank, 1);
        assert!(model.diagnostics.condition_number.is_none_or(|c| c > 1e10));
        let max_slope = model
            .slopes
            .iter()
            .flatten()
            .fold(0.0f64, |m, a| m.max(a.abs()));
        assert!(max_slope < 10.0, "slopes blew up: {max_slope}");
        // Channel C is exactly linear in c, so the fit is exact.
        let pred = model.predict(&data.inputs);
        for (p, t) in pred.iter().zip(&data.targets) {
            assert!((p[0] - t[0]).abs() < 1e-6);
        }
    }

    #[test]
    fn joint_regression_sees_the_other_pigment() {
        // Channel Y depends on the other pigment: only the joint model fits it.
        let data = collinear_data(200, 3);
        let rmse_y = |m: &RegressionModel| {
            let p = m.predict(&data.inputs);
            (p.iter()
                .zip(&data.targets)
                .map(|(a, b)| (a[2] - b[2]).powi(2))
                .sum::<f64>()
                / 200.0)
                .sqrt()
        };
        let own = rmse_y(&Regression::own().fit(&data).unwrap());
        let joint = rmse_y(&Regression::joint().fit(&data).unwrap());
        assert!(joint < 1e-6 && own > 0.01, "own {own}, joint {joint}");
    }

    #[test]
    fn full_rank_design_matches_ordinary_least_squares() {
        // Independent features: with λ → 0 the ridge equals OLS.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let inputs: Vec<PatchInputs> = (0..50)
            .map(|_| PatchInputs {
                own: [0; 3].map(|_| rng.gen_range(0.1..1.0)),
                other: [1.0; 3],
            })
            .collect();
        let targets: Vec<[f64; 4]> = inputs
            .iter()
            .map(|x| {
                let l = x.own.map(f64::ln);
                [0.5 + 0.1 * l[0] - 0.2 * l[1] + 0.05 * l[2]; 4]
            })
            .collect();
        let data = LayerData {
            layer: Layer::Hemoglobin,
            inputs,
            targets,
            other_targets: Vec::new(),
        };
        let m = Regression::own().fit(&data).unwrap();
        assert_eq!(m.diagnostics.effective_rank, 3);
        for (a, want) in m.slopes[0].iter().zip([0.1, -0.2, 0.05]) {
            assert!((a - want).abs() < 1e-6, "{:?}", m.slopes[0]);
        }
        assert!((m.intercepts[0] - 0.5).abs() < 1e-6);
    }
}
