//! Skin-ness evaluation of printed skin mockups from SD ratings.
//!
//! Nagasawa et al. (2022), J. Imaging 8(3):73, section 7: the ratings of all
//! subjects are factor-analysed (observations = subject × sample, variables =
//! adjective pairs), the first factor (largest explained variance after
//! rotation) is *skin-ness*, oriented so that the sheet's orienting pair
//! (Artificial–Natural in Table 2) loads positively, and each sample's
//! evaluation value is the loading-weighted
//! average of its mean scores on that factor's pairs. Samples are ranked by
//! value and compared pairwise with paired t-tests across subjects.
//!
//! # RatingEvaluation value
//!
//! With `a_j` the loading of pair `j` on the skin-ness factor and `x̄_sj` the
//! mean score of sample `s` on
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
    factor_analysis,
};
use crate::stats::{TTestError, holm, paired};
use crate::study::factor_count::{CountBasis, CumulativeCurve, cumulative_curve};
use crate::study::ratings::{AdjectivePair, Ratings, csv_field};

/// `format` of a serialised [`RatingEvaluation`].
pub const FORMAT: &str = "skincal.evaluation";
/// `schema_version` of a serialised [`RatingEvaluation`].
pub const SCHEMA_VERSION: &str = "1.0.0";
/// Below this |loading| of the orienting pair on the first factor, a warning
/// says that the first factor may not be skin-ness.
pub const SKIN_NESS_MIN_LOADING: f64 = 0.5;
/// Name given to the skin-ness factor.
pub const SKIN_NESS: &str = "skin-ness";

/// Settings of [`evaluate`]. The default is the paper's: as many factors as
/// explain 90 % of the variance, principal-axis extraction, varimax, α = 0.05.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvaluateOptions {
    pub factors: FactorCount,
    /// What `FactorCount::Cumulative` accumulates (the paper's by default).
    #[serde(default = "paper_basis")]
    pub count_basis: CountBasis,
    pub rotation: Rotation,
    /// Significance level of the Holm-adjusted paired comparisons, in (0, 1).
    pub alpha: f64,
}

fn paper_basis() -> CountBasis {
    CountBasis::PAPER
}

impl Default for EvaluateOptions {
    fn default() -> Self {
        Self {
            factors: FactorCount::Cumulative(0.9),
            count_basis: CountBasis::PAPER,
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
    Factor(FactorError),
}

/// By hand, not `#[from]`: the message already holds the factor analysis's,
/// and a source would print it a second time in the error chain.
impl From<FactorError> for EvaluateError {
    fn from(e: FactorError) -> Self {
        EvaluateError::Factor(e)
    }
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
    /// The cumulative contribution on every basis of the factor-count rule
    /// (the one used first), at the requested threshold (0.9 with `--factors`).
    #[serde(default)]
    pub factor_count_rule: Vec<CumulativeCurve>,
    /// The factor solution. The skin-ness factor (the first) is oriented so
    /// that the orienting pair loads positively, which may break the factor
    /// module's positive-sum sign convention for that one factor.
    pub factor_solution: FactorSolution,
    /// Per factor: "skin-ness" or "factor k" (1-based).
    pub factor_names: Vec<String>,
    /// 0-based index of the skin-ness factor: the first (always `Some(0)`;
    /// kept optional for files of earlier skincal versions).
    pub skin_ness_factor: Option<usize>,
    /// 0-based index of the factor whose loadings weight the evaluation value
    /// (the skin-ness factor).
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

    let means_all = ratings.sample_means();
    let means = DMatrix::from_fn(means_all.nrows(), kept.len(), |i, k| {
        means_all[(i, kept[k])]
    });
    let threshold = match opts.factors {
        FactorCount::Cumulative(t) => t,
        FactorCount::Fixed(_) => 0.9,
    };
    let mut bases = vec![opts.count_basis];
    bases.extend(CountBasis::ALL.iter().filter(|b| **b != opts.count_basis));
    let factor_count_rule: Vec<CumulativeCurve> = bases
        .iter()
        .map(|b| cumulative_curve(&x, &means, *b, threshold))
        .collect();
    let factors = factor_count(
        &factor_count_rule[0],
        opts.factors,
        kept.len(),
        &mut warnings,
    );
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

    // The paper (§7.2) defines the first factor as skin-ness. "First" is
    // the order of the rotated solution: by explained variance (sum of
    // squared loadings), largest first. It is oriented so that the sheet's
    // orienting pair (Table 2: Artificial–Natural) loads positively.
    const FIRST: usize = 0;
    let orienting = pairs.iter().find(|p| p.skin_ness).map(|p| p.id.as_str());
    match orienting.and_then(|id| analysed_pairs.iter().position(|p| p == id)) {
        None => warnings.push(format!(
            "the orienting pair {} was not analysed, so the sign of the {SKIN_NESS} factor \
             follows the factor module's convention (positive loading sum)",
            orienting.unwrap_or("(none)")
        )),
        Some(row) => {
            let loading = factor_solution.loadings[row][FIRST];
            if loading < 0.0 {
                flip_factor(&mut factor_solution, &mut scores, FIRST);
            }
            if loading.abs() < SKIN_NESS_MIN_LOADING {
                warnings.push(format!(
                    "the orienting pair {} loads only {:.2} on the first factor (below \
                     {SKIN_NESS_MIN_LOADING}): the first factor may not be what the sheet \
                     calls {SKIN_NESS}",
                    orienting.unwrap_or(""),
                    loading.abs()
                ));
            }
        }
    }
    let (skin_ness_factor, value_factor) = (Some(FIRST), FIRST);
    let factor_names = (0..k)
        .map(|f| {
            if f == FIRST {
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
        factor_count_rule,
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
                .find(|p| &p.id == id)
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
/// The factor count: fixed, or the fewest factors whose cumulative
/// contribution on the chosen basis (`curve`) reaches the threshold, at most
/// `p − 1` (the most principal-axis factoring allows).
fn factor_count(
    curve: &CumulativeCurve,
    requested: FactorCount,
    p: usize,
    warnings: &mut Vec<String>,
) -> FactorCount {
    let FactorCount::Cumulative(threshold) = requested else {
        return requested;
    };
    if !(threshold > 0.0 && threshold <= 1.0) {
        return requested; // factor_analysis reports the invalid threshold
    }
    let most = p.saturating_sub(1).max(1);
    match curve.factors {
        Some(k) if k <= most => FactorCount::Fixed(k),
        _ => {
            warnings.push(format!(
                "explaining {:.0} % on the basis {} would need more than {most} factors; \
                 {most} were extracted (the most principal-axis factoring allows)",
                threshold * 100.0,
                curve.basis.label()
            ));
            FactorCount::Fixed(most)
        }
    }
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
    use crate::study::pairs::{AdjectivePair, parse_pairs};

    /// skincal's stand-in sheet (`patches/pairs-standin.toml`): its first
    /// pair, not skin-like – skin-like, orients the skin-ness factor.
    fn standin() -> Vec<AdjectivePair> {
        parse_pairs(include_str!("../../patches/pairs-standin.toml")).unwrap()
    }

    fn numbered(prefix: &str, n: usize) -> Vec<String> {
        (1..=n).map(|i| format!("{prefix}{i}")).collect()
    }

    fn ids(pairs: &[AdjectivePair]) -> Vec<String> {
        pairs.iter().map(|p| p.id.to_string()).collect()
    }

    /// Which latent each stand-in pair follows: 0 = skin-ness (the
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
            ids(&standin()),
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
            let e = evaluate_ratings(&ratings, &standin(), &fixed).unwrap();
            assert_eq!(e.factor_solution.factors(), 3);
            assert_eq!(e.observations, 270);
            check_latent_model(&e);
            let e = evaluate_ratings(&ratings, &standin(), &EvaluateOptions::default()).unwrap();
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
    fn skin_ness_is_the_first_factor_oriented_by_its_pair_and_a_weak_one_is_flagged() {
        // Only three pairs follow the skin latent, so it is the smallest of
        // the three varimax factors; the first factor (by explained
        // variance) is what the paper calls skin-ness, and the orienting
        // pair barely loads on it: a warning says so.
        let latent_of_pair = [0, 0, 0, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2];
        for seed in [5, 6] {
            let ratings = model_ratings(12, seed, &latent_of_pair, &[1.0; 13]);
            let e = evaluate_ratings(
                &ratings,
                &standin(),
                &EvaluateOptions {
                    factors: FactorCount::Fixed(3),
                    ..EvaluateOptions::default()
                },
            )
            .unwrap();
            assert_eq!(e.skin_ness_factor, Some(0));
            assert_eq!(e.value_factor, 0);
            assert_eq!(e.factor_names, [SKIN_NESS, "factor 2", "factor 3"]);
            let ss = &e.factor_solution.ss_loadings;
            assert!(ss[0] >= ss[1] && ss[1] >= ss[2], "{ss:?}");
            assert!(
                e.warnings.iter().any(|w| w.contains("loads only")),
                "{:?}",
                e.warnings
            );
        }
        // Reversing the orienting pair flips the first factor, not its pairs.
        let mut sign = [1.0; 13];
        sign[0] = -1.0;
        let ratings = model_ratings(30, 1, &LATENT_OF_PAIR, &sign);
        let e = evaluate_ratings(&ratings, &standin(), &EvaluateOptions::default()).unwrap();
        let loadings: Vec<f64> = e.factor_solution.loadings.iter().map(|r| r[0]).collect();
        assert!(loadings[0] > 0.5, "{loadings:?}");
        assert!(loadings[1] < -0.5 && loadings[2] < -0.5, "{loadings:?}");
        let values: Vec<f64> = e.sample_results.iter().map(|r| r.value).collect();
        let reversed: Vec<f64> = SKIN.iter().map(|v| -v).collect();
        assert!(spearman(&values, &reversed) >= 0.9, "{values:?}");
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
        let e = evaluate_ratings(&ratings, &standin(), &EvaluateOptions::default()).unwrap();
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
        let all = standin();
        let pairs = [all[0].clone(), all[1].clone(), all[5].clone()];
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
        let e = evaluate_ratings(&ratings, &standin(), &EvaluateOptions::default()).unwrap();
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
        let e = evaluate_ratings(&ratings, &standin(), &EvaluateOptions::default()).unwrap();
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
        let all = standin();
        let pairs = &all[..3];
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
            evaluate_ratings(&ratings, &standin(), &bad).unwrap_err(),
            EvaluateError::InvalidAlpha(1.0)
        );
        assert!(matches!(
            evaluate_ratings(&ratings, &standin()[..12], &EvaluateOptions::default()).unwrap_err(),
            EvaluateError::PairNotDescribed(id) if id == "dark_light"
        ));
        let threshold = EvaluateOptions {
            factors: FactorCount::Cumulative(1.5),
            ..EvaluateOptions::default()
        };
        assert!(matches!(
            evaluate_ratings(&ratings, &standin(), &threshold).unwrap_err(),
            EvaluateError::Factor(FactorError::InvalidThreshold(_))
        ));
    }

    #[test]
    fn json_round_trip_and_samples_csv() {
        let e = evaluate_ratings(
            &latent_ratings(5, 3),
            &standin(),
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

#[cfg(test)]
mod paper_shaped_tests {
    use super::*;
    use crate::study::factor_count::tests::{LATENT_OF_TABLE_2, paper_shaped};
    use crate::study::pairs::paper_pairs;

    /// Tucker's congruence coefficient of two loading vectors.
    fn congruence(a: &[f64], b: &[f64]) -> f64 {
        let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        dot / (norm(a) * norm(b))
    }

    #[test]
    fn a_sheet_shaped_like_the_papers_gives_three_factors_and_the_planted_skin_ness() {
        let pairs = paper_pairs();
        for seed in 1..=5 {
            let (x, _) = paper_shaped(9, 0.8, 1.2, seed);
            let ratings = Ratings::from_fn(
                (1..=9).map(|u| format!("S{u}")).collect(),
                (1..=11).map(|s| format!("sample{s}")).collect(),
                pairs.iter().map(|p| p.id.clone()).collect(),
                |u, s, j| x[(u * 11 + s, j)],
            );
            let e = evaluate_ratings(&ratings, &pairs, &EvaluateOptions::default()).unwrap();
            assert_eq!(
                e.factor_solution.factors(),
                3,
                "seed {seed}: {:?}",
                e.warnings
            );
            assert_eq!(e.factor_count_rule[0].basis, CountBasis::PAPER);
            // The planted skin-ness latent (five pairs, the most variance)
            // is the first factor, oriented by Artificial–Natural.
            let first: Vec<f64> = e.factor_solution.loadings.iter().map(|r| r[0]).collect();
            let planted: Vec<f64> = LATENT_OF_TABLE_2
                .iter()
                .map(|&l| if l == 0 { 1.0 } else { 0.0 })
                .collect();
            let phi = congruence(&first, &planted);
            assert!(phi >= 0.95, "seed {seed}: congruence {phi}, {first:?}");
            assert!(
                first[12] > 0.5,
                "Artificial–Natural loads positively: {first:?}"
            );
            // Each value is Σ a_j x̄_j / Σ |a_j| of the sample's mean scores.
            let means = ratings.sample_means();
            for (s, r) in e.sample_results.iter().enumerate() {
                let weight: f64 = first.iter().map(|a| a.abs()).sum();
                let want: f64 = (0..13).map(|j| first[j] * means[(s, j)]).sum::<f64>() / weight;
                assert!((r.value - want).abs() < 1e-12, "{} vs {want}", r.value);
            }
        }
    }
}
