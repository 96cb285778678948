//! Models from measured pigments to the CMYK that printed them, and their
//! comparison by cross-validation.
//!
//! - [`data`]: the training set read from ingest's measurement table.
//! - [`method`]: the [`Method`] trait (fit, cross-validate), each method
//!   with its own model type; [`method_name`]: the methods' names.
//! - [`fitted`]: every method's model in one serialisable [`FittedModel`],
//!   and [`AnyMethod`], a method held by name.
//! - [`lut`], [`regression`], [`mlp`]: the paper's three methods (5.1–5.3)
//!   and the `lut-idw` / `regression-joint` variants.
//! - [`joint`]: `joint-inversion`, a forward model of both layers inverted.
//! - [`folds`]: leave-one-out and k-fold splits.
//! - [`evaluate`]: every method on both layers, scores, and paired t-tests.
//! - [`summary`]: the `summary.json` schema.
//!
//! - [`tables`]: the result files' bytes (`summary.json`, `loo.parquet`,
//!   `loo.csv`, `curves.csv`, `models/`), laid out with `table`'s Parquet
//!   and CSV encoders.
//! - [`grey_balance`]: the grey balance and shading from measured charts;
//!   [`grey_chart`]: those charts and a table's shading read from disk.
//!
//! Writes no files itself: [`tables::fit_files`] returns the result files
//! as bytes and the CLI writes them.

pub mod data;
pub mod evaluate;
pub mod fitted;
pub mod folds;
pub mod grey_balance;
pub mod grey_chart;
pub mod joint;
pub mod lut;
pub mod method;
pub mod method_name;
pub mod mlp;
pub mod model_check;
pub mod regression;
pub mod summary;
pub mod tables;

pub use data::{FitData, Layer, LayerData, PatchInputs, fit_data};
pub use evaluate::{
    FitPlan, MethodComparison, MethodEvaluation, MethodResult, Scores, evaluate_methods,
};
pub use fitted::{AnyMethod, FittedModel};
pub use folds::{Folds, Scheme};
pub use method::{CvPredictions, Method, MethodName, Predictor};

/// Why a fit could not run.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The measurement table is unusable (the message says what to fix).
    #[error("{0}")]
    Input(String),
    /// A method's parameters are out of range.
    #[error("{0}")]
    Params(String),
    /// A numerical step failed.
    #[error("{0}")]
    Numeric(String),
}

impl FitError {
    /// True when the user can fix it (bad table or parameters).
    pub fn is_user_error(&self) -> bool {
        !matches!(self, FitError::Numeric(_))
    }
}
