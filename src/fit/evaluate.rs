//! Runs the chosen methods on both layers: a model on all patches, the
//! cross-validated predictions, their scores, and paired t-tests between
//! every pair of methods on the same patches' errors.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::FitError;
use super::data::{FitData, Layer, LayerData};
use super::fitted::{AnyMethod, FittedModel};
use super::folds::{Folds, Scheme};
use super::joint::JointInversion;
use super::lut::{Lut, LutIdw};
use super::method::{CvPredictions, MethodName};
use super::mlp::{Mlp, MlpConfig, ValidationCurve};
use super::regression::Regression;
use crate::stats::{TTest, TTestKind, holm, percentile, t_test};

/// What to fit and how to compare.
#[derive(Clone, Debug)]
pub struct FitPlan {
    pub methods: Vec<MethodName>,
    pub scheme: Scheme,
    pub mlp: MlpConfig,
    pub idw: LutIdw,
    pub test: TTestKind,
    /// Significance level of the verdicts (0 < alpha < 1).
    pub alpha: f64,
}

impl Default for FitPlan {
    fn default() -> Self {
        Self {
            methods: MethodName::ALL.to_vec(),
            scheme: Scheme::LeaveOneOut,
            mlp: MlpConfig::default(),
            idw: LutIdw::default(),
            test: TTestKind::Paired,
            alpha: 0.05,
        }
    }
}

impl FitPlan {
    /// Checks every parameter against the data before anything is fitted.
    pub fn validate(&self, patches: usize) -> Result<(), FitError> {
        if self.methods.is_empty() {
            return Err(FitError::Params("no method chosen".into()));
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(FitError::Params(format!(
                "alpha must be in (0, 1), not {}",
                self.alpha
            )));
        }
        if let Scheme::KFold { k, .. } = self.scheme
            && !(2..=patches).contains(&k)
        {
            return Err(FitError::Params(format!(
                "--folds must be between 2 and the {patches} usable patches, not {k}"
            )));
        }
        if self.methods.contains(&MethodName::Mlp) {
            self.mlp.validate()?;
        }
        if self.methods.contains(&MethodName::LutIdw) {
            self.idw.validate()?;
        }
        Ok(())
    }

    fn method(&self, name: MethodName) -> Box<dyn AnyMethod + '_> {
        match name {
            MethodName::Lut => Box::new(Lut),
            MethodName::LutIdw => Box::new(self.idw),
            MethodName::Regression => Box::new(Regression::own()),
            MethodName::RegressionJoint => Box::new(Regression::joint()),
            MethodName::JointInversion => Box::new(JointInversion::default()),
            MethodName::Mlp => Box::new(Mlp {
                config: self.mlp.clone(),
            }),
        }
    }
}

/// Error figures of held-out predictions. Per-patch error = RMSE over the
/// channels (4 for a layer, 8 for both); `rmse` is over all predictions and
/// channels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    pub rmse: f64,
    /// Largest per-patch error.
    pub max: f64,
    /// 95th percentile of the per-patch errors.
    pub p95: f64,
    /// RMSE per channel (C, M, Y, K; for both layers the mean square of the two layers').
    pub per_channel_rmse: [f64; 4],
}

/// One layer's predictions and targets, CMYK per patch.
pub type LayerPairs<'a> = (&'a [[f64; 4]], &'a [[f64; 4]]);

/// Per-patch errors (RMSE over channels) of one or more layers' predictions.
pub fn per_patch_errors(layers: &[LayerPairs<'_>]) -> Vec<f64> {
    let n = layers.first().map_or(0, |(p, _)| p.len());
    (0..n)
        .map(|i| {
            let sum: f64 = layers
                .iter()
                .map(|(p, t)| (0..4).map(|c| (p[i][c] - t[i][c]).powi(2)).sum::<f64>())
                .sum();
            (sum / (4 * layers.len()) as f64).sqrt()
        })
        .collect()
}

/// Scores of one or more layers' held-out predictions against their targets.
pub fn scores(layers: &[LayerPairs<'_>]) -> Scores {
    let errors = per_patch_errors(layers);
    let n = errors.len().max(1) as f64;
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    let per_channel_rmse = std::array::from_fn(|c| {
        let sum: f64 = layers
            .iter()
            .flat_map(|(p, t)| p.iter().zip(*t).map(move |(a, b)| (a[c] - b[c]).powi(2)))
            .sum();
        (sum / (n * layers.len() as f64)).sqrt()
    });
    let as_f32: Vec<f32> = errors.iter().map(|&e| e as f32).collect();
    Scores {
        rmse,
        max: errors.iter().copied().fold(0.0, f64::max),
        p95: percentile(&as_f32, 95.0).unwrap_or(f64::NAN),
        per_channel_rmse,
    }
}

/// One method on one layer.
#[derive(Clone, Debug)]
pub struct MethodResult {
    pub method: MethodName,
    pub layer: Layer,
    /// Fitted on every usable patch.
    pub model: FittedModel,
    pub cv: CvPredictions,
    pub scores: Scores,
    /// Wall time of the fit on all patches and of the cross-validation, seconds.
    pub fit_seconds: f64,
    pub cv_seconds: f64,
}

/// A t-test between two methods on one scope (`melanin`, `hemoglobin`, `both`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodComparison {
    pub scope: String,
    pub a: MethodName,
    pub b: MethodName,
    /// `None` with `note` when the test is undefined (e.g. identical errors).
    pub test: Option<TTest>,
    /// Holm-adjusted p within the scope.
    pub p_holm: Option<f64>,
    pub significant: bool,
    /// The method with the smaller mean error when significant.
    pub better: Option<MethodName>,
    pub note: Option<String>,
}

/// Everything a fit produced.
#[derive(Clone, Debug)]
pub struct MethodEvaluation {
    pub scheme: Scheme,
    pub results: Vec<MethodResult>,
    /// Per method, scores of both layers together.
    pub both: Vec<(MethodName, Scores)>,
    pub comparisons: Vec<MethodComparison>,
    /// The network's training/validation curve per layer (when `mlp` ran).
    pub curves: Vec<(Layer, ValidationCurve)>,
}

impl MethodEvaluation {
    /// The result of a method on a layer.
    pub fn result(&self, method: MethodName, layer: Layer) -> Option<&MethodResult> {
        self.results
            .iter()
            .find(|r| r.method == method && r.layer == layer)
    }

    /// Methods ranked by cross-validated RMSE over both layers, best first.
    pub fn ranking(&self) -> Vec<(MethodName, f64)> {
        let mut r: Vec<(MethodName, f64)> = self.both.iter().map(|(m, s)| (*m, s.rmse)).collect();
        r.sort_by(|a, b| a.1.total_cmp(&b.1));
        r
    }
}

/// Progress of an evaluation: `(stage, done, total)`.
pub type EvalProgress<'a> = &'a (dyn Fn(&str, u64, u64) + Sync);

/// Fits and cross-validates every method of the plan on both layers.
pub fn evaluate_methods(
    data: &FitData,
    plan: &FitPlan,
    progress: EvalProgress<'_>,
) -> Result<MethodEvaluation, FitError> {
    plan.validate(data.len())?;
    let folds = Folds::new(plan.scheme, data.len());
    let mut results = Vec::new();
    let mut curves = Vec::new();
    for &name in &plan.methods {
        let method = plan.method(name);
        for layer in Layer::BOTH {
            let layer_data: &LayerData = data.layer(layer);
            let stage = format!("{name} {}", layer.name());
            progress(&stage, 0, 1);
            let started = Instant::now();
            let model = method.fit(layer_data)?;
            let fit_seconds = started.elapsed().as_secs_f64();
            let started = Instant::now();
            let cv = method.cross_validate(layer_data, &folds, &|d, t| progress(&stage, d, t))?;
            let cv_seconds = started.elapsed().as_secs_f64();
            if name == MethodName::Mlp {
                curves.push((
                    layer,
                    Mlp {
                        config: plan.mlp.clone(),
                    }
                    .validation_curve(layer_data)?,
                ));
            }
            let scores = scores(&[(&cv.predictions, &layer_data.targets)]);
            results.push(MethodResult {
                method: name,
                layer,
                model,
                cv,
                scores,
                fit_seconds,
                cv_seconds,
            });
        }
    }
    let pair = |m: MethodName| {
        let get = |l| {
            results
                .iter()
                .find(|r| r.method == m && r.layer == l)
                .expect("fitted")
        };
        (get(Layer::Melanin), get(Layer::Hemoglobin))
    };
    let both: Vec<(MethodName, Scores)> = plan
        .methods
        .iter()
        .map(|&m| {
            let (a, b) = pair(m);
            let s = scores(&[
                (&a.cv.predictions, &data.melanin.targets),
                (&b.cv.predictions, &data.hemoglobin.targets),
            ]);
            (m, s)
        })
        .collect();
    let errors = |m: MethodName, scope: Option<Layer>| -> Vec<f64> {
        let (a, b) = pair(m);
        match scope {
            Some(Layer::Melanin) => per_patch_errors(&[(&a.cv.predictions, &data.melanin.targets)]),
            Some(Layer::Hemoglobin) => {
                per_patch_errors(&[(&b.cv.predictions, &data.hemoglobin.targets)])
            }
            None => per_patch_errors(&[
                (&a.cv.predictions, &data.melanin.targets),
                (&b.cv.predictions, &data.hemoglobin.targets),
            ]),
        }
    };
    let mut comparisons = Vec::new();
    for scope in [None, Some(Layer::Melanin), Some(Layer::Hemoglobin)] {
        comparisons.extend(compare(&plan.methods, scope, plan, &errors));
    }
    Ok(MethodEvaluation {
        scheme: plan.scheme,
        results,
        both,
        comparisons,
        curves,
    })
}

fn compare(
    methods: &[MethodName],
    scope: Option<Layer>,
    plan: &FitPlan,
    errors: &dyn Fn(MethodName, Option<Layer>) -> Vec<f64>,
) -> Vec<MethodComparison> {
    let scope_name = scope.map_or("both", Layer::name).to_string();
    let mut out: Vec<MethodComparison> = Vec::new();
    for (i, &a) in methods.iter().enumerate() {
        for &b in &methods[i + 1..] {
            let (ea, eb) = (errors(a, scope), errors(b, scope));
            let (test, note) = match t_test(plan.test, &ea, &eb) {
                Ok(t) => (Some(t), None),
                Err(e) => (None, Some(e.to_string())),
            };
            out.push(MethodComparison {
                scope: scope_name.clone(),
                a,
                b,
                test,
                p_holm: None,
                significant: false,
                better: None,
                note,
            });
        }
    }
    let defined: Vec<usize> = (0..out.len()).filter(|&i| out[i].test.is_some()).collect();
    let ps: Vec<f64> = defined
        .iter()
        .map(|&i| out[i].test.as_ref().expect("defined").p)
        .collect();
    for (&i, p) in defined.iter().zip(holm(&ps)) {
        let c = &mut out[i];
        c.p_holm = Some(p);
        c.significant = p < plan.alpha;
        let diff = c.test.as_ref().expect("defined").mean_difference;
        c.better = c.significant.then_some(if diff < 0.0 { c.a } else { c.b });
    }
    out
}
