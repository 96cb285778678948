//! The `Method` trait every fitting method implements, and the
//! cross-validation it defaults to.
//!
//! A method's own model type is the trait's associated `Model`; the closed,
//! serialisable set of every method's models is [`super::fitted`], which
//! depends on the methods, never the other way round.

use rayon::prelude::*;

use super::FitError;
use super::data::{LayerData, PatchInputs};
use super::folds::Folds;
pub use super::method_name::MethodName;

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
    /// What a fit makes: the method's own model of a layer's CMYK.
    type Model: Predictor;

    /// The method's name.
    fn name(&self) -> MethodName;

    /// Fits a model on `data` (all its patches).
    fn fit(&self, data: &LayerData) -> Result<Self::Model, FitError>;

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
