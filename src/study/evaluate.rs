//! Skin-ness evaluation of printed skin mockups from SD ratings.
//!
//! Nagasawa et al. (2022), J. Imaging 8(3):73, section 7: the ratings of all
//! subjects are factor-analysed (observations = subject × sample, variables =
//! adjective pairs), the factor on which the "skin-like" pair loads is read
//! as *skin-ness*, and each sample's evaluation value is the loading-weighted
//! average of its mean scores on that factor's pairs. Samples are ranked by
//! value and compared pairwise with paired t-tests across subjects.
//!
//! # RatingEvaluation value
//!
//! With `a_j` the loading of pair `j` on the skin-ness factor (factor 1 when
//! no skin-ness factor is found) and `x̄_sj` the mean score of sample `s` on
//! pair `j` over subjects,
//!
//! ```text
//! value_s = Σ_j a_j · x̄_sj / Σ_j |a_j|
//! ```
//!
//! over the analysed pairs. It is on the SD scale (-5..+5): a weighted
//! average of scores in which pairs loading negatively count reversed. A
//! subject's own value uses that subject's scores instead of `x̄_sj`, so the
//! mean of the subjects' values is `value_s`.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::stats::factor::{
    FactorAnalysis, FactorCount, FactorError, FactorOptions, FactorSolution, Rotation,
    correlation_matrix, eigen_contributions, factor_analysis, factors_for_cumulative,
};
use crate::stats::{TTestError, holm, paired};
use crate::study::ratings::{AdjectivePair, Ratings, SKIN_LIKE_PAIR_ID, csv_field};

/// `format` of a serialised [`RatingEvaluation`].
pub const FORMAT: &str = "skincal.evaluation";
/// `schema_version` of a serialised [`RatingEvaluation`].
pub const SCHEMA_VERSION: &str = "1.0.0";
/// Smallest |loading| of the skin-like pair for its factor to be named skin-ness.
pub const SKIN_NESS_MIN_LOADING: f64 = 0.5;
/// Name given to the skin-ness factor.
pub const SKIN_NESS: &str = "skin-ness";

/// Settings of [`evaluate`]. The default is the paper's: as many factors as
/// explain 90 % of the variance, principal-axis extraction, varimax, α = 0.05.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvaluateOptions {
    pub factors: FactorCount,
    pub rotation: Rotation,
    /// Significance level of the Holm-adjusted paired comparisons, in (0, 1).
    pub alpha: f64,
}

impl Default for EvaluateOptions {
    fn default() -> Self {
        Self {
            factors: FactorCount::Cumulative(0.9),
            rotation: Rotation::Varimax,
            alpha: 0.05,
        }
    }
}

/// Why an evaluation could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvaluateError {
    #[error("alpha must lie strictly between 0 and 1 (got {0})")]
    InvalidAlpha(f64),
    #[error(
        "adjective pair `{0}` of the ratings is not in the list of pairs: pass the list the \
         sheet was read with"
    )]
    PairNotDescribed(String),
    #[error(
        "only {} adjective pair(s) vary ({}); the factor analysis needs at least 2. Every \
         rating of {} is the same: drop the column(s) or collect more ratings",
        remaining.len(), names(remaining), names(dropped)
    )]
    TooFewPairs {
        remaining: Vec<String>,
        dropped: Vec<String>,
    },
    #[error(
        "factor analysis of the ratings failed: {0} (observations are subject × sample, \
         variables are adjective pairs)"
    )]
    Factor(#[from] FactorError),
}

fn names(list: &[String]) -> String {
    if list.is_empty() {
        "none".to_string()
    } else {
        list.join(", ")
    }
}

/// An adjective pair as recorded in an [`RatingEvaluation`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PairInfo {
    pub id: String,
    /// The adjective scored -5.
    pub left: String,
    /// The adjective scored +5.
    pub right: String,
}

/// One sample's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleResult {
    pub sample: String,
    /// RatingEvaluation value on the SD scale (see the module documentation).
    pub value: f64,
    /// 1 = highest value; ties keep the sample order.
    pub rank: usize,
    /// Mean score over subjects per pair, in the order of `RatingEvaluation::pairs`.
    pub mean_scores: Vec<f64>,
    /// Mean Thurstone factor score over the sample's observations, per factor
    /// (standard-deviation units of the factor).
    pub factor_scores: Vec<f64>,
}

/// A paired t-test of two samples' per-subject values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleComparison {
    pub a: String,
    pub b: String,
    /// Mean over subjects of `value(a) - value(b)` (SD scale units).
    pub mean_difference: f64,
    /// The t statistic; `None` when every subject's difference is the same,
    /// so that t is undefined (then `p` is 1 for a zero and 0 for a non-zero
    /// difference, and a warning says so).
    pub t: Option<f64>,
    /// Degrees of freedom, subjects - 1.
    pub df: f64,
    /// Two-sided p-value, 0..1.
    pub p: f64,
    /// Holm-adjusted p-value over all comparisons, 0..1.
    pub p_holm: f64,
    /// `p_holm < alpha`.
    pub significant: bool,
    /// The sample with the higher mean value; `None` when they are equal.
    pub better: Option<String>,
}

/// Everything `skincal evaluate` reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RatingEvaluation {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`SCHEMA_VERSION`].
    pub schema_version: String,
    pub subjects: Vec<String>,
    pub samples: Vec<String>,
    /// All rated pairs, sheet order (the order of `mean_scores`).
    pub pairs: Vec<PairInfo>,
    /// The pairs that entered the factor analysis, the rows of
    /// `factor_solution.loadings` (all pairs less `dropped_pairs`).
    pub analysed_pairs: Vec<String>,
    /// Rows of the factor analysis: subjects × samples.
    pub observations: usize,
    /// The factor solution. The skin-ness factor, if any, is oriented so that
    /// the skin-like pair loads positively, which may break the factor
    /// module's positive-sum sign convention for that one factor.
    pub factor_solution: FactorSolution,
    /// Per factor: "skin-ness" or "factor k" (1-based).
    pub factor_names: Vec<String>,
    /// 0-based index of the skin-ness factor.
    pub skin_ness_factor: Option<usize>,
    /// 0-based index of the factor whose loadings weight the evaluation value
    /// (the skin-ness factor, else 0).
    pub value_factor: usize,
    /// Pairs left out of the factor analysis because every rating was equal.
    pub dropped_pairs: Vec<String>,
    /// Anything the reader should know: dropped pairs, a reduced number of
    /// factors, no skin-ness factor, skipped or degenerate comparisons.
    /// Warnings of the factor analysis itself are in `factor_solution.warnings`.
    pub warnings: Vec<String>,
    /// Per sample, in sample order.
    pub sample_results: Vec<SampleResult>,
    /// Every pair of samples `(a, b)` with `a` before `b` in sample order.
    pub comparisons: Vec<SampleComparison>,
    pub alpha: f64,
}

impl RatingEvaluation {
    /// The sample results sorted by rank (best first).
    pub fn ranking(&self) -> Vec<&SampleResult> {
        let mut ranked: Vec<&SampleResult> = self.sample_results.iter().collect();
        ranked.sort_by_key(|r| r.rank);
        ranked
    }
}

/// The evaluation value `Σ_j a_j x_j / Σ_j |a_j|` of scores `x` under
/// loadings `a` (0 when every loading is 0). Panics if the lengths differ.
pub fn evaluation_value(loadings: &[f64], scores: &[f64]) -> f64 {
    assert_eq!(loadings.len(), scores.len(), "one loading per score");
    let weight: f64 = loadings.iter().map(|a| a.abs()).sum();
    if weight == 0.0 {
        return 0.0;
    }
    loadings.iter().zip(scores).map(|(a, x)| a * x).sum::<f64>() / weight
}

impl RatingEvaluation {
    /// The samples' results, best evaluation value first.
    pub fn ranked(&self) -> Vec<&SampleResult> {
        let mut v: Vec<_> = self.sample_results.iter().collect();
        v.sort_by_key(|r| r.rank);
        v
    }
}

/// Factor-analyses the ratings, names the skin-ness factor, computes each
/// sample's evaluation value, ranks the samples and compares every pair of
/// samples (see the module documentation).
///
/// Pairs whose ratings are all equal are dropped from the factor analysis
/// with a warning (an error when fewer than 2 pairs remain). When the
/// cumulative threshold would need as many factors as pairs, one factor
/// fewer is extracted, with a warning. With a single subject there are no
/// paired comparisons (a warning says so).
pub fn evaluate_ratings(
    ratings: &Ratings,
    pairs: &[AdjectivePair],
    opts: &EvaluateOptions,
) -> Result<RatingEvaluation, EvaluateError> {
    if !(opts.alpha > 0.0 && opts.alpha < 1.0) {
        return Err(EvaluateError::InvalidAlpha(opts.alpha));
    }
    let pair_info = describe_pairs(ratings, pairs)?;
    let mut warnings = Vec::new();

    let x_all = ratings.observation_matrix();
    let (kept, dropped): (Vec<usize>, Vec<usize>) =
        (0..ratings.pairs.len()).partition(|&j| varies(x_all.column(j).iter().copied()));
    let ids = |list: &[usize]| -> Vec<String> {
        list.iter().map(|&j| ratings.pairs[j].clone()).collect()
    };
    let (analysed_pairs, dropped_pairs) = (ids(&kept), ids(&dropped));
    if kept.len() < 2 {
        return Err(EvaluateError::TooFewPairs {
            remaining: analysed_pairs,
            dropped: dropped_pairs,
        });
    }
    for id in &dropped_pairs {
        warnings.push(format!(
            "every rating of {id} is the same ({}); the pair was left out of the factor \
             analysis: drop the column or collect more ratings",
            x_all[(0, ratings.pairs.iter().position(|p| p == id).unwrap_or(0))]
        ));
    }
    let x = DMatrix::from_fn(x_all.nrows(), kept.len(), |i, k| x_all[(i, kept[k])]);

    let factors = factor_count(&x, opts.factors, &mut warnings);
    let FactorAnalysis {
        solution: mut factor_solution,
        mut scores,
        ..
    } = factor_analysis(
        &x,
        &FactorOptions {
            factors,
            rotation: opts.rotation,
            ..FactorOptions::default()
        },
    )?;
    let k = factor_solution.factors();

    let skin_row = analysed_pairs.iter().position(|p| p == SKIN_LIKE_PAIR_ID);
    let skin_ness_factor = skin_row.and_then(|row| {
        let loadings = &factor_solution.loadings[row];
        let best = (0..k).max_by(|&a, &b| loadings[a].abs().total_cmp(&loadings[b].abs()))?;
        (loadings[best].abs() >= SKIN_NESS_MIN_LOADING).then_some(best)
    });
    match (skin_row, skin_ness_factor) {
        (None, _) => warnings.push(format!(
            "the pair {SKIN_LIKE_PAIR_ID} was not analysed, so no factor is named {SKIN_NESS}; \
             the evaluation value uses factor 1"
        )),
        (Some(row), None) => warnings.push(format!(
            "{SKIN_LIKE_PAIR_ID} loads at most {:.2} on any factor (below \
             {SKIN_NESS_MIN_LOADING}), so no factor is named {SKIN_NESS}; the evaluation value \
             uses factor 1",
            factor_solution.loadings[row]
                .iter()
                .fold(0.0_f64, |m, v| m.max(v.abs()))
        )),
        (Some(row), Some(f)) => {
            if f != 0 {
                warnings.push(format!(
                    "{SKIN_LIKE_PAIR_ID} loads most on factor {}, which is named {SKIN_NESS} \
                     and weights the evaluation value",
                    f + 1
                ));
            }
            if factor_solution.loadings[row][f] < 0.0 {
                flip_factor(&mut factor_solution, &mut scores, f);
            }
        }
    }
    let value_factor = skin_ness_factor.unwrap_or(0);
    let factor_names = (0..k)
        .map(|f| {
            if Some(f) == skin_ness_factor {
                SKIN_NESS.to_string()
            } else {
                format!("factor {}", f + 1)
            }
        })
        .collect();

    // Loadings over all pairs; dropped pairs weigh 0.
    let mut weights = vec![0.0; ratings.pairs.len()];
    for (row, &j) in kept.iter().enumerate() {
        weights[j] = factor_solution.loadings[row][value_factor];
    }
    let means = ratings.sample_means();
    let (n_subjects, n_samples) = (ratings.subjects.len(), ratings.samples.len());
    let mut sample_results: Vec<SampleResult> = (0..n_samples)
        .map(|s| {
            let mean_scores: Vec<f64> = means.row(s).iter().copied().collect();
            let factor_scores = (0..k)
                .map(|f| {
                    (0..n_subjects)
                        .map(|u| scores[(u * n_samples + s, f)])
                        .sum::<f64>()
                        / n_subjects as f64
                })
                .collect();
            SampleResult {
                sample: ratings.samples[s].clone(),
                value: evaluation_value(&weights, &mean_scores),
                rank: 0,
                mean_scores,
                factor_scores,
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..n_samples).collect();
    order.sort_by(|&a, &b| {
        sample_results[b]
            .value
            .total_cmp(&sample_results[a].value)
            .then(a.cmp(&b))
    });
    for (rank, &s) in order.iter().enumerate() {
        sample_results[s].rank = rank + 1;
    }

    let subject_values: Vec<Vec<f64>> = (0..n_samples)
        .map(|s| {
            (0..n_subjects)
                .map(|u| {
                    let scores: Vec<f64> = (0..ratings.pairs.len())
                        .map(|j| ratings.score(u, s, j))
                        .collect();
                    evaluation_value(&weights, &scores)
                })
                .collect()
        })
        .collect();
    let comparisons = if n_subjects < 2 {
        if n_samples > 1 {
            warnings.push(format!(
                "only one subject ({}): paired comparisons between samples need at least 2 \
                 subjects and were skipped",
                ratings
                    .subjects
                    .first()
                    .map(String::as_str)
                    .unwrap_or("none")
            ));
        }
        Vec::new()
    } else {
        compare(ratings, &subject_values, opts.alpha, &mut warnings)
    };

    Ok(RatingEvaluation {
        format: FORMAT.to_string(),
        schema_version: SCHEMA_VERSION.to_string(),
        subjects: ratings.subjects.clone(),
        samples: ratings.samples.clone(),
        pairs: pair_info,
        analysed_pairs,
        observations: x.nrows(),
        factor_solution,
        factor_names,
        skin_ness_factor,
        value_factor,
        dropped_pairs,
        warnings,
        sample_results,
        comparisons,
        alpha: opts.alpha,
    })
}

fn describe_pairs(
    ratings: &Ratings,
    pairs: &[AdjectivePair],
) -> Result<Vec<PairInfo>, EvaluateError> {
    ratings
        .pairs
        .iter()
        .map(|id| {
            pairs
                .iter()
                .find(|p| p.id == id)
                .map(|p| PairInfo {
                    id: p.id.to_string(),
                    left: p.left.to_string(),
                    right: p.right.to_string(),
                })
                .ok_or_else(|| EvaluateError::PairNotDescribed(id.clone()))
        })
        .collect()
}

fn varies(mut values: impl Iterator<Item = f64>) -> bool {
    let Some(first) = values.next() else {
        return false;
    };
    values.any(|v| v != first)
}

/// The factor count to request: a cumulative threshold that would need all
/// `p` factors (which principal axis cannot extract) becomes `p - 1`.
fn factor_count(
    x: &DMatrix<f64>,
    requested: FactorCount,
    warnings: &mut Vec<String>,
) -> FactorCount {
    let FactorCount::Cumulative(threshold) = requested else {
        return requested;
    };
    if !(threshold > 0.0 && threshold <= 1.0) {
        return requested; // factor_analysis reports the invalid threshold
    }
    let Ok(r) = correlation_matrix(x) else {
        return requested; // factor_analysis reports the problem
    };
    let p = r.nrows();
    let k = factors_for_cumulative(&eigen_contributions(&r), threshold);
    if k >= p && p >= 2 {
        warnings.push(format!(
            "explaining {:.0} % of the variance would need all {p} factors; {} were extracted \
             (the most principal-axis factoring allows)",
            threshold * 100.0,
            p - 1
        ));
        return FactorCount::Fixed(p - 1);
    }
    requested
}

/// Negates factor `f` in the loadings, the rotation matrix and the scores.
fn flip_factor(solution: &mut FactorSolution, scores: &mut DMatrix<f64>, f: usize) {
    for row in &mut solution.loadings {
        row[f] = -row[f];
    }
    for row in &mut solution.rotation_matrix {
        row[f] = -row[f];
    }
    scores.column_mut(f).neg_mut();
}

fn compare(
    ratings: &Ratings,
    values: &[Vec<f64>],
    alpha: f64,
    warnings: &mut Vec<String>,
) -> Vec<SampleComparison> {
    let n = ratings.samples.len();
    let df = ratings.subjects.len() as f64 - 1.0;
    let mut comparisons = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            let (name_a, name_b) = (&ratings.samples[a], &ratings.samples[b]);
            let differences: Vec<f64> = values[a]
                .iter()
                .zip(&values[b])
                .map(|(x, y)| x - y)
                .collect();
            let mean_difference = differences.iter().sum::<f64>() / differences.len() as f64;
            let (t, p) = match paired(&values[a], &values[b]) {
                Ok(test) => (Some(test.t), test.p),
                Err(TTestError::ZeroVariance(_)) => {
                    let p = if mean_difference == 0.0 { 1.0 } else { 0.0 };
                    warnings.push(format!(
                        "every subject's value difference between {name_a} and {name_b} is \
                         {mean_difference:.3}, so t is undefined; p is set to {p}"
                    ));
                    (None, p)
                }
                Err(error) => {
                    // Unreachable for a complete sheet with >= 2 subjects.
                    warnings.push(format!("{name_a} vs {name_b}: {error}; p is set to 1"));
                    (None, 1.0)
                }
            };
            let better = if mean_difference > 0.0 {
                Some(name_a.clone())
            } else if mean_difference < 0.0 {
                Some(name_b.clone())
            } else {
                None
            };
            comparisons.push(SampleComparison {
                a: name_a.clone(),
                b: name_b.clone(),
                mean_difference,
                t,
                df,
                p,
                p_holm: p,
                significant: false,
                better,
            });
        }
    }
    let adjusted = holm(&comparisons.iter().map(|c| c.p).collect::<Vec<_>>());
    for (comparison, p_holm) in comparisons.iter_mut().zip(adjusted) {
        comparison.p_holm = p_holm;
        comparison.significant = p_holm < alpha;
    }
    comparisons
}

/// One row per sample: `sample,value,rank,factor1_score,...,factorK_score,
/// <pair id>_mean,...` (header first, pairs in `RatingEvaluation::pairs` order,
/// samples in sample order), a plain CSV for spreadsheets and pandas.
pub fn samples_csv(e: &RatingEvaluation) -> String {
    let mut header = vec![
        "sample".to_string(),
        "value".to_string(),
        "rank".to_string(),
    ];
    header.extend((1..=e.factor_names.len()).map(|f| format!("factor{f}_score")));
    header.extend(e.pairs.iter().map(|p| format!("{}_mean", p.id)));
    let mut csv = header
        .iter()
        .map(|h| csv_field(h))
        .collect::<Vec<_>>()
        .join(",");
    csv.push('\n');
    for r in &e.sample_results {
        let mut row = vec![
            csv_field(&r.sample),
            r.value.to_string(),
            r.rank.to_string(),
        ];
        row.extend(r.factor_scores.iter().map(f64::to_string));
        row.extend(r.mean_scores.iter().map(f64::to_string));
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_normals::Normals;
    use crate::study::ratings::DEFAULT_PAIRS;

    fn numbered(prefix: &str, n: usize) -> Vec<String> {
        (1..=n).map(|i| format!("{prefix}{i}")).collect()
    }

    fn ids(pairs: &[AdjectivePair]) -> Vec<String> {
        pairs.iter().map(|p| p.id.to_string()).collect()
    }

    /// Which latent each DEFAULT_PAIRS entry follows: 0 = skin-ness (the
    /// first five: skin-like, natural, translucent, deep, healthy), 1 =
    /// surface (glossy, moist, soft, smooth), 2 = colour (vivid, ruddy, warm,
    /// light).
    const LATENT_OF_PAIR: [usize; 13] = [0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2];

    /// Skin-ness of the nine samples; the true ranking is by this value.
    const SKIN: [f64; 9] = [-0.4, 1.6, -2.0, 0.8, 2.0, -1.2, 0.0, 1.2, -0.8];
    const SURFACE: [f64; 9] = [1.0, -1.5, 0.5, 1.5, -0.5, 0.0, -1.0, 0.8, -0.8];
    const COLOUR: [f64; 9] = [-1.0, 0.0, 1.2, -0.6, 0.6, 1.6, -1.4, -0.2, 0.4];

    /// `subjects` × 9 samples × 13 pairs from the three-latent model:
    /// each observation's latents are the sample's plus subject noise, each
    /// score `sign_j` × 1.6 × latent + noise, rounded and clamped to -5..5.
    fn model_ratings(
        subjects: usize,
        seed: u64,
        latent_of_pair: &[usize; 13],
        sign: &[f64; 13],
    ) -> Ratings {
        let mut rng = Normals::new(seed);
        let latents = [SKIN, SURFACE, COLOUR];
        let mut cube = vec![vec![vec![0.0; 13]; 9]; subjects];
        for plane in cube.iter_mut() {
            for (s, row) in plane.iter_mut().enumerate() {
                let observed: Vec<f64> =
                    latents.iter().map(|l| l[s] + 0.4 * rng.normal()).collect();
                for (j, score) in row.iter_mut().enumerate() {
                    let value = sign[j] * 1.6 * observed[latent_of_pair[j]] + 0.6 * rng.normal();
                    *score = value.round().clamp(-5.0, 5.0);
                }
            }
        }
        Ratings::from_fn(
            numbered("S", subjects),
            numbered("sample", 9),
            ids(&DEFAULT_PAIRS),
            |u, s, j| cube[u][s][j],
        )
    }

    fn latent_ratings(subjects: usize, seed: u64) -> Ratings {
        model_ratings(subjects, seed, &LATENT_OF_PAIR, &[1.0; 13])
    }

    fn ranks_of(values: &[f64]) -> Vec<f64> {
        let mut order: Vec<usize> = (0..values.len()).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let mut ranks = vec![0.0; values.len()];
        for (r, &i) in order.iter().enumerate() {
            ranks[i] = r as f64;
        }
        ranks
    }

    fn spearman(a: &[f64], b: &[f64]) -> f64 {
        let (ra, rb) = (ranks_of(a), ranks_of(b));
        let n = a.len() as f64;
        let d2: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - y).powi(2)).sum();
        1.0 - 6.0 * d2 / (n * (n * n - 1.0))
    }

    fn check_latent_model(e: &RatingEvaluation) {
        let f = e.skin_ness_factor.expect("skin-ness factor found");
        assert_eq!(e.factor_names[f], SKIN_NESS);
        assert_eq!(e.value_factor, f);
        assert!(
            e.factor_solution.factors() >= 3,
            "{:?}",
            e.factor_solution.ss_loadings
        );
        let loadings: Vec<f64> = e
            .factor_solution
            .loadings
            .iter()
            .map(|row| row[f])
            .collect();
        assert!(
            loadings[0] > 0.5,
            "skin-like pair oriented positively: {loadings:?}"
        );
        let skin_min = (0..13)
            .filter(|&j| LATENT_OF_PAIR[j] == 0)
            .map(|j| loadings[j].abs())
            .fold(f64::INFINITY, f64::min);
        let other_max = (0..13)
            .filter(|&j| LATENT_OF_PAIR[j] != 0)
            .map(|j| loadings[j].abs())
            .fold(0.0, f64::max);
        assert!(skin_min > other_max, "{loadings:?}");
        let values: Vec<f64> = e.sample_results.iter().map(|r| r.value).collect();
        let rho = spearman(&values, &SKIN);
        assert!(rho >= 0.95, "Spearman {rho}: {values:?}");
        // The two most skin-like latents (sample5: 2.0, sample2: 1.6) on top,
        // the least (sample3: -2.0) at the bottom.
        let ranking = e.ranking();
        let mut top: Vec<&str> = ranking[..2].iter().map(|r| r.sample.as_str()).collect();
        top.sort_unstable();
        assert_eq!(top, ["sample2", "sample5"], "{values:?}");
        assert_eq!(ranking[8].sample, "sample3", "{values:?}");
        let ranks: Vec<usize> = ranking.iter().map(|r| r.rank).collect();
        assert_eq!(ranks, (1..=9).collect::<Vec<_>>());
        // The skin-ness factor scores rank the samples too.
        let scores: Vec<f64> = e
            .sample_results
            .iter()
            .map(|r| r.factor_scores[f])
            .collect();
        assert!(spearman(&scores, &SKIN) >= 0.95, "{scores:?}");
    }

    /// 30 subjects: the neighbouring samples' skin-ness differs by 0.4, about
    /// four standard errors of a 30-subject mean difference, so the ranking
    /// is determined by the data (with 12 subjects neighbours swap by chance:
    /// the factor-score ranking missed rho >= 0.95 in 1 of 40 seeds).
    #[test]
    fn latent_model_finds_skin_ness_and_its_ranking() {
        for seed in [1, 2, 3] {
            let ratings = latent_ratings(30, seed);
            let fixed = EvaluateOptions {
                factors: FactorCount::Fixed(3),
                ..EvaluateOptions::default()
            };
            let e = evaluate_ratings(&ratings, &DEFAULT_PAIRS, &fixed).unwrap();
            assert_eq!(e.factor_solution.factors(), 3);
            assert_eq!(e.observations, 270);
            check_latent_model(&e);
            let e =
                evaluate_ratings(&ratings, &DEFAULT_PAIRS, &EvaluateOptions::default()).unwrap();
            check_latent_model(&e);
            // Extreme samples differ significantly after Holm.
            let c = e
                .comparisons
                .iter()
                .find(|c| c.a == "sample3" && c.b == "sample5")
                .unwrap();
            assert!(
                c.significant && c.better.as_deref() == Some("sample5"),
                "{c:?}"
            );
            assert!(c.p_holm >= c.p && c.t.unwrap() < 0.0);
            assert_eq!(e.comparisons.len(), 36);
        }
    }

    #[test]
    fn skin_ness_is_found_on_a_later_factor_and_oriented() {
        // Only three pairs follow skin-ness, so it is the smallest of the
        // three varimax factors, and the skin-like pair is reversed, so under
        // the positive-sum convention it loads negatively until the factor is
        // oriented.
        let latent_of_pair = [0, 0, 0, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2];
        let mut sign = [1.0; 13];
        sign[0] = -1.0;
        for seed in [5, 6] {
            let ratings = model_ratings(12, seed, &latent_of_pair, &sign);
            let e = evaluate_ratings(
                &ratings,
                &DEFAULT_PAIRS,
                &EvaluateOptions {
                    factors: FactorCount::Fixed(3),
                    ..EvaluateOptions::default()
                },
            )
            .unwrap();
            assert_eq!(
                e.skin_ness_factor,
                Some(2),
                "{:?}",
                e.factor_solution.loadings
            );
            assert_eq!(e.factor_names, ["factor 1", "factor 2", SKIN_NESS]);
            assert_eq!(e.value_factor, 2);
            let loadings: Vec<f64> = e.factor_solution.loadings.iter().map(|r| r[2]).collect();
            assert!(loadings[0] > 0.5, "{loadings:?}");
            assert!(loadings[1] < -0.5 && loadings[2] < -0.5, "{loadings:?}");
            assert!(
                e.warnings
                    .iter()
                    .any(|w| w.contains("loads most on factor 3"))
            );
            // Oriented by the skin-like pair: the reversed pair says the
            // latent's low end is skin-like, so values follow -SKIN.
            let values: Vec<f64> = e.sample_results.iter().map(|r| r.value).collect();
            let reversed: Vec<f64> = SKIN.iter().map(|v| -v).collect();
            assert!(spearman(&values, &reversed) >= 0.9, "{values:?}");
            let scores: Vec<f64> = e
                .sample_results
                .iter()
                .map(|r| r.factor_scores[2])
                .collect();
            assert!(spearman(&scores, &reversed) >= 0.9, "{scores:?}");
        }
    }

    #[test]
    fn value_formula_by_hand() {
        // a = (0.8, -0.4, 0.2), x = (3, -1, 2): (2.4 + 0.4 + 0.4) / 1.4.
        let v = evaluation_value(&[0.8, -0.4, 0.2], &[3.0, -1.0, 2.0]);
        assert!((v - 3.2 / 1.4).abs() < 1e-15, "{v}");
        assert_eq!(evaluation_value(&[0.0, 0.0], &[1.0, 2.0]), 0.0);
        // All-positive loadings of equal size: the plain mean.
        assert_eq!(evaluation_value(&[0.5, 0.5], &[4.0, -2.0]), 1.0);

        // In evaluate: each value is the formula on the sample means with
        // the value factor's loadings, and the mean of the per-subject values.
        let ratings = latent_ratings(4, 9);
        let e = evaluate_ratings(&ratings, &DEFAULT_PAIRS, &EvaluateOptions::default()).unwrap();
        let f = e.value_factor;
        let a: Vec<f64> = e
            .factor_solution
            .loadings
            .iter()
            .map(|row| row[f])
            .collect();
        let means = ratings.sample_means();
        for (s, result) in e.sample_results.iter().enumerate() {
            let x: Vec<f64> = means.row(s).iter().copied().collect();
            assert!((result.value - evaluation_value(&a, &x)).abs() < 1e-12);
            assert_eq!(result.mean_scores, x);
        }
        let (a0, b0) = (&e.sample_results[0], &e.sample_results[1]);
        let c = &e.comparisons[0];
        assert_eq!((c.a.as_str(), c.b.as_str()), ("sample1", "sample2"));
        assert!((c.mean_difference - (a0.value - b0.value)).abs() < 1e-12);
        assert_eq!(c.df, 3.0);
    }

    #[test]
    fn tiny_case_value_and_ranks_by_hand() {
        // Two pairs that move together and one opposed: every loading on
        // factor 1 has the same magnitude up to sign, so the value is the
        // mean of (x0, x1, -x2).
        let x = [
            // subject 1: samples A, B, C
            [[1.0, 1.0, -1.0], [3.0, 3.0, -3.0], [-2.0, -2.0, 2.0]],
            // subject 2
            [[2.0, 2.0, -2.0], [4.0, 4.0, -4.0], [-1.0, -1.0, 1.0]],
        ];
        let pairs = [DEFAULT_PAIRS[0], DEFAULT_PAIRS[1], DEFAULT_PAIRS[5]];
        let ratings = Ratings::from_fn(
            numbered("S", 2),
            vec!["A".into(), "B".into(), "C".into()],
            ids(&pairs),
            |u, s, j| x[u][s][j],
        );
        let e = evaluate_ratings(
            &ratings,
            &pairs,
            &EvaluateOptions {
                factors: FactorCount::Fixed(1),
                ..EvaluateOptions::default()
            },
        )
        .unwrap();
        assert_eq!(e.skin_ness_factor, Some(0));
        let values: Vec<f64> = e.sample_results.iter().map(|r| r.value).collect();
        for (v, want) in values.iter().zip([1.5, 3.5, -1.5]) {
            assert!((v - want).abs() < 1e-9, "{values:?}");
        }
        let ranks: Vec<usize> = e.sample_results.iter().map(|r| r.rank).collect();
        assert_eq!(ranks, [2, 1, 3]);
        // Per-subject differences A-B are (-2, -2): t undefined, p = 0.
        let ab = &e.comparisons[0];
        assert_eq!((ab.t, ab.p, ab.better.as_deref()), (None, 0.0, Some("B")));
        assert!(e.warnings.iter().any(|w| w.contains("t is undefined")));
    }

    #[test]
    fn one_subject_gives_no_comparisons_and_a_note() {
        let ratings = latent_ratings(1, 4);
        let e = evaluate_ratings(&ratings, &DEFAULT_PAIRS, &EvaluateOptions::default()).unwrap();
        assert!(e.comparisons.is_empty());
        assert!(
            e.warnings.iter().any(|w| w.contains("only one subject")),
            "{:?}",
            e.warnings
        );
        assert_eq!(e.sample_results.len(), 9);
        assert!(e.sample_results.iter().all(|r| r.value.is_finite()));
    }

    #[test]
    fn constant_pair_is_dropped_with_a_warning() {
        let base = latent_ratings(12, 7);
        let ratings = Ratings::from_fn(
            base.subjects.clone(),
            base.samples.clone(),
            base.pairs.clone(),
            |u, s, j| if j == 7 { 2.0 } else { base.score(u, s, j) },
        );
        let e = evaluate_ratings(&ratings, &DEFAULT_PAIRS, &EvaluateOptions::default()).unwrap();
        assert_eq!(e.dropped_pairs, ["hard_soft"]);
        assert_eq!(e.analysed_pairs.len(), 12);
        assert!(!e.analysed_pairs.contains(&"hard_soft".to_string()));
        assert_eq!(e.factor_solution.loadings.len(), 12);
        assert!(
            e.warnings
                .iter()
                .any(|w| w.contains("every rating of hard_soft is the same")),
            "{:?}",
            e.warnings
        );
        assert!(e.sample_results.iter().all(|r| r.mean_scores[7] == 2.0));
        assert!(e.skin_ness_factor.is_some());

        // Fewer than two varying pairs is an error naming the constant ones.
        let pairs = &DEFAULT_PAIRS[..3];
        let flat = Ratings::from_fn(
            base.subjects.clone(),
            base.samples.clone(),
            ids(pairs),
            |u, s, j| {
                if j == 0 { base.score(u, s, 0) } else { 1.0 }
            },
        );
        let error = evaluate_ratings(&flat, pairs, &EvaluateOptions::default()).unwrap_err();
        let message = error.to_string();
        assert!(
            message.contains("artificial_natural, opaque_translucent"),
            "{message}"
        );
        assert!(message.contains("drop the column"), "{message}");
    }

    #[test]
    fn rejects_bad_options_and_undescribed_pairs() {
        let ratings = latent_ratings(3, 2);
        let bad = EvaluateOptions {
            alpha: 1.0,
            ..EvaluateOptions::default()
        };
        assert_eq!(
            evaluate_ratings(&ratings, &DEFAULT_PAIRS, &bad).unwrap_err(),
            EvaluateError::InvalidAlpha(1.0)
        );
        assert!(matches!(
            evaluate_ratings(&ratings, &DEFAULT_PAIRS[..12], &EvaluateOptions::default()).unwrap_err(),
            EvaluateError::PairNotDescribed(id) if id == "dark_light"
        ));
        let threshold = EvaluateOptions {
            factors: FactorCount::Cumulative(1.5),
            ..EvaluateOptions::default()
        };
        assert!(matches!(
            evaluate_ratings(&ratings, &DEFAULT_PAIRS, &threshold).unwrap_err(),
            EvaluateError::Factor(FactorError::InvalidThreshold(_))
        ));
    }

    #[test]
    fn json_round_trip_and_samples_csv() {
        let e = evaluate_ratings(
            &latent_ratings(5, 3),
            &DEFAULT_PAIRS,
            &EvaluateOptions::default(),
        )
        .unwrap();
        let json = serde_json::to_string(&e).unwrap();
        assert!(json.contains("\"format\":\"skincal.evaluation\""));
        assert!(json.contains("\"schema_version\":\"1.0.0\""));
        let back: RatingEvaluation = serde_json::from_str(&json).unwrap();
        assert_eq!(back, e);
        let csv = samples_csv(&e);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 10);
        let header: Vec<&str> = lines[0].split(',').collect();
        let k = e.factor_names.len();
        assert_eq!(&header[..4], ["sample", "value", "rank", "factor1_score"]);
        assert_eq!(header[3 + k], "not_skin_like_skin_like_mean");
        assert_eq!(header.len(), 3 + k + 13);
        let first: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(first.len(), header.len());
        assert_eq!(first[0], "sample1");
        assert_eq!(first[1].parse::<f64>().unwrap(), e.sample_results[0].value);
    }
}
