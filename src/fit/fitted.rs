//! The closed set of fitted models: every method's own model in one
//! serialisable enum (the form `models/*.json` and calibration files hold,
//! tagged by `"method"`), and [`AnyMethod`], the object-safe face of
//! [`Method`] that holds a method by name and gives its model in this form.
//!
//! This file depends on the method modules, never they on it: adding a
//! method adds a variant and a `From` here, a [`MethodName`], and the plan's
//! dispatch in `evaluate`, not an edit to `method`.

use serde::{Deserialize, Serialize};

use super::FitError;
use super::data::{LayerData, PatchInputs};
use super::folds::Folds;
use super::joint::JointModel;
use super::lut::{IdwModel, LutModel};
use super::method::{CvPredictions, Method, MethodName, Predictor, Progress};
use super::mlp::MlpModel;
use super::regression::{FeatureSet, RegressionModel};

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

impl Predictor for FittedModel {
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.predict(inputs)
    }
}

impl From<LutModel> for FittedModel {
    fn from(m: LutModel) -> Self {
        FittedModel::Lut(m)
    }
}

impl From<IdwModel> for FittedModel {
    fn from(m: IdwModel) -> Self {
        FittedModel::LutIdw(m)
    }
}

/// `regression` or `regression-joint`, by the model's feature set.
impl From<RegressionModel> for FittedModel {
    fn from(m: RegressionModel) -> Self {
        match m.feature_set {
            FeatureSet::Own => FittedModel::Regression(m),
            FeatureSet::Joint => FittedModel::RegressionJoint(m),
        }
    }
}

impl From<MlpModel> for FittedModel {
    fn from(m: MlpModel) -> Self {
        FittedModel::Mlp(m)
    }
}

impl From<JointModel> for FittedModel {
    fn from(m: JointModel) -> Self {
        FittedModel::JointInversion(m)
    }
}

/// A [`Method`] whose model is one of the [`FittedModel`]s, callable
/// through `dyn` (a `Method` is not: its model type varies). Every such
/// method is one by the blanket impl; the results are the method's own,
/// its model converted.
pub trait AnyMethod: Sync {
    /// The method's name.
    fn name(&self) -> MethodName;

    /// [`Method::fit`], the model as a [`FittedModel`].
    fn fit(&self, data: &LayerData) -> Result<FittedModel, FitError>;

    /// [`Method::cross_validate`].
    fn cross_validate(
        &self,
        data: &LayerData,
        folds: &Folds,
        progress: Progress<'_>,
    ) -> Result<CvPredictions, FitError>;
}

impl<M> AnyMethod for M
where
    M: Method,
    M::Model: Into<FittedModel>,
{
    fn name(&self) -> MethodName {
        Method::name(self)
    }

    fn fit(&self, data: &LayerData) -> Result<FittedModel, FitError> {
        Method::fit(self, data).map(Into::into)
    }

    fn cross_validate(
        &self,
        data: &LayerData,
        folds: &Folds,
        progress: Progress<'_>,
    ) -> Result<CvPredictions, FitError> {
        Method::cross_validate(self, data, folds, progress)
    }
}
