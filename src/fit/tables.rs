//! The fit's result tables: `loo.parquet`/`loo.csv` (one row per patch ×
//! method × layer: held-out prediction, target, errors) and `curves.csv`
//! (the network's RMSE per epoch). Columns: `docs/fit-outputs.md`.

use std::path::Path;

use polars::prelude::*;

use super::evaluate::per_patch_errors;
use super::summary::{FitSummary, InputFile, model_path};
use super::{FitData, MethodEvaluation};
use crate::io::OutputFile;
use crate::table::{TableError, to_csv, to_parquet};

const INKS: [&str; 4] = ["c", "m", "y", "k"];

/// Everything `skincal fit` writes into `dir`: `summary.json`,
/// `loo.parquet`, `loo.csv`, `curves.csv` and `models/{method}-{layer}.json`.
/// `summary.outputs` is set to the seal of every other file (its path in
/// the directory and the SHA-256 of the bytes returned) before the summary
/// is encoded.
pub fn fit_files(
    dir: &Path,
    evaluation: &MethodEvaluation,
    data: &FitData,
    summary: &mut FitSummary,
) -> Result<Vec<OutputFile>, TableError> {
    let json =
        |v: Result<Vec<u8>, serde_json::Error>| v.map_err(|e| TableError::Encode(e.to_string()));
    let mut loo = loo_frame(evaluation, data)?;
    let mut curves = curves_frame(evaluation)?;
    let mut named: Vec<(String, Vec<u8>)> = vec![
        ("loo.parquet".into(), to_parquet(&mut loo)?),
        ("loo.csv".into(), to_csv(&mut loo)?),
        ("curves.csv".into(), to_csv(&mut curves)?),
    ];
    for r in &evaluation.results {
        named.push((
            model_path(r.method, r.layer),
            json(serde_json::to_vec(&r.model))?,
        ));
    }
    summary.outputs = named
        .iter()
        .map(|(name, bytes)| InputFile {
            path: name.clone(),
            sha256: crate::io::sha256_hex(bytes),
        })
        .collect();
    let mut files: Vec<OutputFile> = vec![(
        dir.join("summary.json"),
        json(crate::record_seal::sealed_json(&*summary).map(String::into_bytes))?,
    )];
    files.extend(
        named
            .into_iter()
            .map(|(name, bytes)| (dir.join(name), bytes)),
    );
    Ok(files)
}

fn encode(e: PolarsError) -> TableError {
    TableError::Encode(e.to_string())
}

/// One row per usable patch × method × layer with the cross-validated
/// prediction, the target, the per-channel errors (prediction − target) and
/// the per-patch error (RMSE over the 4 channels).
pub fn loo_frame(evaluation: &MethodEvaluation, data: &FitData) -> Result<DataFrame, TableError> {
    let mut id = Vec::new();
    let mut mel_idx = Vec::new();
    let mut hem_idx = Vec::new();
    let mut method = Vec::new();
    let mut layer = Vec::new();
    let mut fold = Vec::new();
    let mut pred: [Vec<f64>; 4] = Default::default();
    let mut target: [Vec<f64>; 4] = Default::default();
    let mut err: [Vec<f64>; 4] = Default::default();
    let mut patch_error = Vec::new();
    let folds = crate::fit::Folds::new(evaluation.scheme, data.len());
    for r in &evaluation.results {
        let targets = &data.layer(r.layer).targets;
        let errors = per_patch_errors(&[(&r.cv.predictions, targets)]);
        for (i, key) in data.keys.iter().enumerate() {
            id.push(key.id);
            mel_idx.push(key.melanin_index);
            hem_idx.push(key.hemoglobin_index);
            method.push(r.method.as_str());
            layer.push(r.layer.name());
            fold.push(folds.fold_of(i) as i64);
            for c in 0..4 {
                pred[c].push(r.cv.predictions[i][c]);
                target[c].push(targets[i][c]);
                err[c].push(r.cv.predictions[i][c] - targets[i][c]);
            }
            patch_error.push(errors[i]);
        }
    }
    let height = id.len();
    let mut cols = vec![
        Column::new("id".into(), id),
        Column::new("melanin_index".into(), mel_idx),
        Column::new("hemoglobin_index".into(), hem_idx),
        Column::new("method".into(), method),
        Column::new("layer".into(), layer),
        Column::new("fold".into(), fold),
    ];
    for (prefix, values) in [("pred", pred), ("target", target), ("err", err)] {
        for (ink, v) in INKS.iter().zip(values) {
            cols.push(Column::new(format!("{prefix}_{ink}").into(), v));
        }
    }
    cols.push(Column::new("patch_error".into(), patch_error));
    DataFrame::new(height, cols).map_err(encode)
}

/// The network's curves: per layer and epoch (1-based) the training and
/// validation RMSE of the hold-out run and the cross-validated RMSE.
pub fn curves_frame(evaluation: &MethodEvaluation) -> Result<DataFrame, TableError> {
    let mut layer = Vec::new();
    let mut epoch = Vec::new();
    let mut train = Vec::new();
    let mut validation = Vec::new();
    let mut cv = Vec::new();
    for (l, curve) in &evaluation.curves {
        let cv_curve = evaluation
            .result(crate::fit::MethodName::Mlp, *l)
            .map(|r| r.cv.rmse_per_epoch.clone())
            .unwrap_or_default();
        for e in 0..curve.train_rmse.len() {
            layer.push(l.name());
            epoch.push(e as i64 + 1);
            train.push(curve.train_rmse[e]);
            validation.push(curve.validation_rmse[e]);
            cv.push(cv_curve.get(e).copied().unwrap_or(f64::NAN));
        }
    }
    let cv_name = match evaluation.scheme {
        crate::fit::Scheme::LeaveOneOut => "loo_rmse",
        crate::fit::Scheme::KFold { .. } => "kfold_rmse",
    };
    let height = layer.len();
    DataFrame::new(
        height,
        vec![
            Column::new("layer".into(), layer),
            Column::new("epoch".into(), epoch),
            Column::new("train_rmse".into(), train),
            Column::new("validation_rmse".into(), validation),
            Column::new(cv_name.into(), cv),
        ],
    )
    .map_err(encode)
}
