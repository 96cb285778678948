//! `summary.json`: the figures of a fit, for people, reports and the
//! calibration file. Schema documented in `docs/fit-outputs.md`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::data::{Excluded, FitData, Layer};
use super::evaluate::{FitPlan, MethodComparison, MethodEvaluation, Scores};
use super::fitted::FittedModel;
use super::folds::Scheme;
use super::joint::ForwardFigures;
use super::method::MethodName;
use super::mlp::{MlpConfig, ValidationCurve};
use super::regression::RegressionDiagnostics;
use crate::format::SelfCheck;
use crate::io::Seal;
use crate::stats::TTestKind;

/// The format name written in `summary.json`.
pub const SUMMARY_FORMAT: &str = "skincal.fit";
/// Version of the `summary.json` schema.
/// 1.4.0: the summary carries its own seal (`checksum`, see [`crate::record_seal`]).
pub const SUMMARY_SCHEMA_VERSION: &str = "1.4.0";
/// The first schema whose summaries carry their own seal.
pub const SUMMARY_SEALED_SINCE: &str = "1.4.0";
/// `summary.json`'s format, for [`crate::format`]'s check.
pub const SUMMARY: crate::format::FileFormat = crate::format::FileFormat {
    name: SUMMARY_FORMAT,
    version: SUMMARY_SCHEMA_VERSION,
    file: "summary.json",
    written_by: "`skincal fit`",
};

pub use crate::ingest::{IngestProvenance, InputFile};

/// One method on one layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerFigures {
    pub scores: Scores,
    pub fit_seconds: f64,
    pub cv_seconds: f64,
    /// Cross-validated RMSE after every epoch (network only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cv_rmse_per_epoch: Vec<f64>,
}

/// One method: per layer and both layers together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodFigures {
    pub method: MethodName,
    pub melanin: LayerFigures,
    pub hemoglobin: LayerFigures,
    pub both: Scores,
    /// Path of each layer's fitted model, relative to the fit directory.
    pub models: BTreeMap<Layer, String>,
}

/// The t-test table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TTestTable {
    pub kind: TTestKind,
    pub alpha: f64,
    pub correction: String,
    pub comparisons: Vec<MethodComparison>,
}

/// The network's setup and Fig. 8 style curves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlpSection {
    pub config: MlpConfig,
    pub validation: BTreeMap<Layer, ValidationCurve>,
}

/// The whole `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitSummary {
    pub format: String,
    pub schema_version: String,
    pub created: String,
    pub producer: String,
    /// The measurement table and, when found beside it, ingest.json.
    pub inputs: BTreeMap<String, InputFile>,
    /// ingest.json's own inputs (target manifest, photos, white, basis), copied
    /// so a calibration can cite them without the measurement directory.
    #[serde(default)]
    pub ingest_inputs: Option<IngestProvenance>,
    pub scheme: Scheme,
    pub exclude_flagged: bool,
    pub patches_used: usize,
    pub excluded: Vec<Excluded>,
    /// `[min, max]` of the measured concentration per layer's pigment over
    /// the usable patches (density units): where the models are calibrated.
    pub measured_range: BTreeMap<Layer, [f64; 2]>,
    pub methods: Vec<MethodFigures>,
    /// Methods by RMSE over both layers, best first.
    pub ranking: Vec<MethodName>,
    pub best: MethodName,
    pub t_tests: TTestTable,
    /// Per regression method and layer: what the solve saw.
    pub regression_diagnostics: BTreeMap<MethodName, BTreeMap<Layer, RegressionDiagnostics>>,
    pub mlp: Option<MlpSection>,
    pub seconds_total: f64,
    /// The chart's shading (its lightness off the skin's along the grey
    /// axis; see `fit::grey_balance`). Absent in summaries before 1.1.0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shading: Option<crate::fit::grey_balance::ShadingFigures>,
    /// Per layer, how well `joint-inversion`'s forward model predicts a
    /// held-out patch's pigments (absent when it was not fitted, and in
    /// summaries before 1.2.0).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub joint_forward: BTreeMap<Layer, ForwardFigures>,
    /// Every other file the fit wrote (`models/*.json`, `loo.parquet`,
    /// `loo.csv`, `curves.csv`), `path` relative to the fit directory, with
    /// the SHA-256 of the bytes written: the seal `publish` checks each
    /// model against. Absent in summaries before 1.3.0.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outputs: Vec<InputFile>,
    /// Inputs used although they differ from what their writer recorded,
    /// named by `--accept-modified` (absent when there were none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub accepted_modified: Vec<crate::io::AcceptedModified>,
}

/// The file name of a fitted model inside the fit directory.
pub fn model_path(method: MethodName, layer: Layer) -> String {
    format!("models/{}-{}.json", method.as_str(), layer.name())
}

impl SelfCheck for FitSummary {
    /// The figures a calibration is built from: the measured range (which
    /// sets the calibrated range and the baked grid), the patch count, and
    /// every score and time a non-negative finite number.
    fn self_check(&self) -> Result<(), String> {
        for l in Layer::BOTH {
            let name = format!("measured_range.{}", l.name());
            let Some(&[lo, hi]) = self.measured_range.get(&l) else {
                return Err(format!("{name} is missing"));
            };
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!(
                    "{name} is [{lo}, {hi}]: expected finite numbers with min < max (density units)"
                ));
            }
        }
        if self.patches_used == 0 {
            return Err("patches_used is 0: a fit needs patches".into());
        }
        if self.methods.is_empty() {
            return Err("methods is empty".into());
        }
        if let Scheme::KFold { k, .. } = self.scheme
            && !(2..=self.patches_used).contains(&k)
        {
            return Err(format!(
                "scheme.k is {k}, expected 2..={} (the patches used)",
                self.patches_used
            ));
        }
        let non_negative = |name: String, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "{name} is {v}: expected a non-negative finite number"
                ))
            }
        };
        for f in &self.methods {
            let m = f.method;
            for (layer, scores) in [
                ("melanin", &f.melanin.scores),
                ("hemoglobin", &f.hemoglobin.scores),
                ("both", &f.both),
            ] {
                let at = |what: &str| format!("methods.{m}.{layer}.{what}");
                non_negative(at("rmse"), scores.rmse)?;
                non_negative(at("max"), scores.max)?;
                non_negative(at("p95"), scores.p95)?;
                for (c, v) in scores.per_channel_rmse.iter().enumerate() {
                    non_negative(at(&format!("per_channel_rmse[{c}]")), *v)?;
                }
            }
            for (layer, figures) in [("melanin", &f.melanin), ("hemoglobin", &f.hemoglobin)] {
                let at = |what: &str| format!("methods.{m}.{layer}.{what}");
                non_negative(at("fit_seconds"), figures.fit_seconds)?;
                non_negative(at("cv_seconds"), figures.cv_seconds)?;
            }
        }
        if !self.methods.iter().any(|f| f.method == self.best) {
            return Err(format!(
                "best is {}, which is not among the methods",
                self.best
            ));
        }
        let alpha = self.t_tests.alpha;
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(format!("t_tests.alpha is {alpha}: expected 0 < alpha < 1"));
        }
        if let Some(mlp) = &self.mlp {
            mlp.config
                .validate()
                .map_err(|e| format!("mlp.config: {e}"))?;
        }
        non_negative("seconds_total".into(), self.seconds_total)
    }
}

/// Assembles the summary of an evaluation.
pub struct SummaryContext {
    pub created: String,
    pub producer: String,
    pub inputs: BTreeMap<String, InputFile>,
    pub ingest_inputs: Option<IngestProvenance>,
    pub exclude_flagged: bool,
    pub seconds_total: f64,
    pub shading: Option<crate::fit::grey_balance::ShadingFigures>,
    pub accepted_modified: Vec<crate::io::AcceptedModified>,
}

impl FitSummary {
    /// The seal of the fit's file `rel` (a path relative to the fit
    /// directory, as `methods[].models` name them), this summary read from
    /// `summary_path`: its recorded SHA-256, else [`Seal::Missing`] saying
    /// why (`skincal fit` seals every file it writes).
    pub fn seal_of(&self, summary_path: &std::path::Path, rel: &str) -> Seal {
        match self.outputs.iter().find(|o| o.path == rel) {
            Some(o) => Seal::Recorded {
                sha256: o.sha256.clone(),
                record: summary_path.to_path_buf(),
                writer: "skincal fit",
            },
            None if self.outputs.is_empty() => Seal::Missing(format!(
                "its {} (schema {}, from an older skincal) records no SHA-256 of the files the fit wrote: re-run `skincal fit` to seal them",
                summary_path.display(),
                self.schema_version
            )),
            None => Seal::Missing(format!(
                "its {} does not record this file among the ones the fit wrote: re-run `skincal fit`",
                summary_path.display()
            )),
        }
    }

    /// Parses and checks `summary.json` text (`path` names it in messages):
    /// the header, the layout, its own seal, then the figures ([`SelfCheck`]), so that a
    /// damaged summary is refused naming the field before a calibration or
    /// a report is built from it.
    pub fn parse(path: &std::path::Path, text: &str) -> Result<Self, crate::format::FormatError> {
        let summary: FitSummary = SUMMARY.parse_json(path, text)?;
        crate::record_seal::check_seal(&SUMMARY, path, text, SUMMARY_SEALED_SINCE)?;
        SUMMARY.self_check(path, summary)
    }

    /// The summary of `evaluation` of `data` under `plan`.
    pub fn new(
        evaluation: &MethodEvaluation,
        data: &FitData,
        plan: &FitPlan,
        ctx: SummaryContext,
    ) -> Self {
        let figures = |m: MethodName, l: Layer| {
            let r = evaluation
                .result(m, l)
                .expect("every method ran on both layers");
            LayerFigures {
                scores: r.scores.clone(),
                fit_seconds: r.fit_seconds,
                cv_seconds: r.cv_seconds,
                cv_rmse_per_epoch: r.cv.rmse_per_epoch.clone(),
            }
        };
        let methods = evaluation
            .both
            .iter()
            .map(|(m, both)| MethodFigures {
                method: *m,
                melanin: figures(*m, Layer::Melanin),
                hemoglobin: figures(*m, Layer::Hemoglobin),
                both: both.clone(),
                models: Layer::BOTH
                    .iter()
                    .map(|&l| (l, model_path(*m, l)))
                    .collect(),
            })
            .collect();
        let ranking: Vec<MethodName> = evaluation.ranking().into_iter().map(|(m, _)| m).collect();
        let mut regression_diagnostics: BTreeMap<
            MethodName,
            BTreeMap<Layer, RegressionDiagnostics>,
        > = BTreeMap::new();
        let mut joint_forward = BTreeMap::new();
        for r in &evaluation.results {
            match &r.model {
                FittedModel::Regression(m) | FittedModel::RegressionJoint(m) => {
                    regression_diagnostics
                        .entry(r.method)
                        .or_default()
                        .insert(r.layer, m.diagnostics.clone());
                }
                FittedModel::JointInversion(m) => {
                    joint_forward.insert(r.layer, m.forward.clone());
                }
                _ => {}
            }
        }
        let mlp = (!evaluation.curves.is_empty()).then(|| MlpSection {
            config: plan.mlp.clone(),
            validation: evaluation.curves.iter().cloned().collect(),
        });
        FitSummary {
            format: SUMMARY_FORMAT.into(),
            schema_version: SUMMARY_SCHEMA_VERSION.into(),
            created: ctx.created,
            producer: ctx.producer,
            inputs: ctx.inputs,
            ingest_inputs: ctx.ingest_inputs,
            scheme: evaluation.scheme,
            exclude_flagged: ctx.exclude_flagged,
            patches_used: data.len(),
            measured_range: Layer::BOTH
                .iter()
                .map(|&l| (l, data.measured_range(l)))
                .collect(),
            excluded: data.excluded.clone(),
            methods,
            best: ranking[0],
            ranking,
            t_tests: TTestTable {
                kind: plan.test,
                alpha: plan.alpha,
                correction: "holm".into(),
                comparisons: evaluation.comparisons.clone(),
            },
            regression_diagnostics,
            mlp,
            seconds_total: ctx.seconds_total,
            shading: ctx.shading,
            joint_forward,
            outputs: Vec::new(),
            accepted_modified: ctx.accepted_modified,
        }
    }
}
