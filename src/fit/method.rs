//! The `Method` trait every fitting method implements, the method names, and
//! the serialisable fitted models.

use std::fmt;
use std::str::FromStr;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::FitError;
use super::data::{LayerData, PatchInputs};
use super::folds::Folds;
use super::joint::JointModel;
use super::lut::{IdwModel, LutModel};
use super::mlp::MlpModel;
use super::regression::RegressionModel;

/// The methods `skincal fit` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum MethodName {
    /// Nearest-neighbour lookup table (paper 5.1).
    #[serde(rename = "lut")]
    Lut,
    /// Multiple regression on the log component RGB (paper 5.2, Eq. 1-2).
    #[serde(rename = "regression")]
    Regression,
    /// The 3-20-30-20-4 ReLU network trained with Adam (paper 5.3).
    #[serde(rename = "mlp")]
    Mlp,
    /// Inverse-distance interpolation over the k nearest patches.
    #[serde(rename = "lut-idw")]
    LutIdw,
    /// Regression on both pigments' log RGB with cross terms.
    #[serde(rename = "regression-joint")]
    RegressionJoint,
    /// A forward model from both layers' CMYK to both measured pigments,
    /// inverted on the chart's design (`fit::joint`).
    #[serde(rename = "joint-inversion")]
    JointInversion,
}

impl MethodName {
    /// All methods, in the order the paper introduces them, then the variants.
    pub const ALL: [MethodName; 6] = [
        MethodName::Lut,
        MethodName::Regression,
        MethodName::Mlp,
        MethodName::LutIdw,
        MethodName::RegressionJoint,
        MethodName::JointInversion,
    ];

    /// The name used on the command line and in every output file.
    pub fn as_str(self) -> &'static str {
        match self {
            MethodName::Lut => "lut",
            MethodName::Regression => "regression",
            MethodName::Mlp => "mlp",
            MethodName::LutIdw => "lut-idw",
            MethodName::RegressionJoint => "regression-joint",
            MethodName::JointInversion => "joint-inversion",
        }
    }
}

impl fmt::Display for MethodName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for MethodName {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        MethodName::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| {
                let known: Vec<&str> = MethodName::ALL.iter().map(|m| m.as_str()).collect();
                format!("unknown method '{s}' (known: {})", known.join(", "))
            })
    }
}

/// A model fitted on one layer's patches, ready to predict CMYK (0..1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method")]
pub enum FittedModel {
    #[serde(rename = "lut")]
    Lut(LutModel),
    #[serde(rename = "lut-idw")]
    LutIdw(IdwModel),
    #[serde(rename = "regression")]
    Regression(RegressionModel),
    #[serde(rename = "regression-joint")]
    RegressionJoint(RegressionModel),
    #[serde(rename = "mlp")]
    Mlp(MlpModel),
    #[serde(rename = "joint-inversion")]
    JointInversion(JointModel),
}

impl FittedModel {
    /// Which method made it.
    pub fn method(&self) -> MethodName {
        match self {
            FittedModel::Lut(_) => MethodName::Lut,
            FittedModel::LutIdw(_) => MethodName::LutIdw,
            FittedModel::Regression(_) => MethodName::Regression,
            FittedModel::RegressionJoint(_) => MethodName::RegressionJoint,
            FittedModel::Mlp(_) => MethodName::Mlp,
            FittedModel::JointInversion(_) => MethodName::JointInversion,
        }
    }

    /// Predicted CMYK (0..1, not clamped: a regression can leave the range
    /// outside the training data) for each input.
    pub fn predict(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        match self {
            FittedModel::Lut(m) => m.predict(inputs),
            FittedModel::LutIdw(m) => m.predict(inputs),
            FittedModel::Regression(m) | FittedModel::RegressionJoint(m) => m.predict(inputs),
            FittedModel::Mlp(m) => m.predict(inputs),
            FittedModel::JointInversion(m) => m.predict(inputs),
        }
    }
}

/// Held-out predictions of a cross-validation: row `i` was predicted by a
/// model that never saw patch `i`.
#[derive(Clone, Debug, PartialEq)]
pub struct CvPredictions {
    /// One CMYK per patch, in data order.
    pub predictions: Vec<[f64; 4]>,
    /// The cross-validated RMSE after every epoch (iterative methods only).
    pub rmse_per_epoch: Vec<f64>,
}

impl CvPredictions {
    /// Held-out predictions of a method without epochs.
    pub fn new(predictions: Vec<[f64; 4]>) -> Self {
        Self {
            predictions,
            rmse_per_epoch: Vec::new(),
        }
    }
}

/// Progress of a long fit: called with (done, total) work units.
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// A fitting method: fit on some patches, and cross-validate.
pub trait Method: Sync {
    /// The method's name.
    fn name(&self) -> MethodName;

    /// Fits a model on `data` (all its patches).
    fn fit(&self, data: &LayerData) -> Result<FittedModel, FitError>;

    /// Predicts every patch from a model fitted without its fold.
    ///
    /// The default refits once per fold (in parallel); methods with an exact
    /// shortcut override it and must give the same result.
    fn cross_validate(
        &self,
        data: &LayerData,
        folds: &Folds,
        progress: Progress<'_>,
    ) -> Result<CvPredictions, FitError> {
        naive_cross_validation(self, data, folds, progress)
    }
}

/// Cross-validation by refitting once per fold: the reference the fast paths
/// are tested against.
pub fn naive_cross_validation<M: Method + ?Sized>(
    method: &M,
    data: &LayerData,
    folds: &Folds,
    progress: Progress<'_>,
) -> Result<CvPredictions, FitError> {
    per_fold_predictions(data, folds, progress, |f| {
        method.fit(&data.subset(&folds.training(f)))
    })
}

/// Held-out predictions of the folds in parallel: `model_without(f)` gives
/// a model that never saw fold `f`, which then predicts the fold's patches.
pub fn per_fold_predictions<P: Predictor>(
    data: &LayerData,
    folds: &Folds,
    progress: Progress<'_>,
    model_without: impl Fn(usize) -> Result<P, FitError> + Sync,
) -> Result<CvPredictions, FitError> {
    let done = std::sync::atomic::AtomicU64::new(0);
    let total = folds.count() as u64;
    let per_fold: Vec<Vec<(usize, [f64; 4])>> = (0..folds.count())
        .into_par_iter()
        .map(|f| {
            let held_out = folds.held_out(f);
            let model = model_without(f)?;
            let inputs: Vec<PatchInputs> = held_out.iter().map(|&i| data.inputs[i]).collect();
            let predicted = model.predict_cmyk(&inputs);
            progress(
                done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                total,
            );
            Ok(held_out.iter().copied().zip(predicted).collect())
        })
        .collect::<Result<_, FitError>>()?;
    let mut predictions = vec![[f64::NAN; 4]; data.len()];
    for (i, p) in per_fold.into_iter().flatten() {
        predictions[i] = p;
    }
    Ok(CvPredictions::new(predictions))
}

/// Anything that predicts a layer's CMYK from its inputs.
pub trait Predictor {
    /// Predicted CMYK per input (not clamped).
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]>;
}

impl Predictor for FittedModel {
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.predict(inputs)
    }
}
