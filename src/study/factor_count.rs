//! How many factors a rating sheet has: the paper's rule "as many factors as
//! bring the cumulative contribution over 90 %" (Nagasawa et al. 2022, §7.1),
//! computed on each of the bases its description fits, so that the output
//! can show them side by side and the evaluation can use the one that
//! reproduces the paper.
//!
//! The two choices the paper leaves open:
//! - **data**: the individual ratings (one observation per subject ×
//!   sample) or the samples' mean ratings over the subjects;
//! - **measure**: the eigenvalues of the pairs' correlation matrix (the
//!   share of the total variance `p` the first `k` principal components
//!   hold) or the common-factor variance of a `k`-factor principal-axis
//!   solution (Σ of its squared loadings over `p`).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::stats::factor::{
    PrincipalAxisOptions, correlation_matrix, eigen_contributions, principal_axis,
};

/// Which observations the cumulative contribution is computed on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CountData {
    /// One observation per subject × sample.
    Observations,
    /// One observation per sample: its mean over the subjects.
    SampleMeans,
}

/// What is accumulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CountMeasure {
    /// Eigenvalues of the correlation matrix, over `p`.
    Eigenvalues,
    /// Common-factor variance of the `k`-factor principal-axis solution, over `p`.
    CommonFactors,
}

/// One basis of the rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CountBasis {
    pub data: CountData,
    pub measure: CountMeasure,
}

impl CountBasis {
    /// The basis that gives the paper's "three factors over 90 %" on a sheet
    /// shaped like its study (11 samples × 13 pairs × 9 subjects; measured
    /// in this module's tests): the eigenvalues of the correlation matrix of
    /// the samples' mean ratings.
    pub const PAPER: CountBasis = CountBasis {
        data: CountData::SampleMeans,
        measure: CountMeasure::Eigenvalues,
    };

    /// All four bases, the paper's first.
    pub const ALL: [CountBasis; 4] = [
        CountBasis::PAPER,
        CountBasis {
            data: CountData::SampleMeans,
            measure: CountMeasure::CommonFactors,
        },
        CountBasis {
            data: CountData::Observations,
            measure: CountMeasure::Eigenvalues,
        },
        CountBasis {
            data: CountData::Observations,
            measure: CountMeasure::CommonFactors,
        },
    ];

    /// For people: "sample means, eigenvalues".
    pub fn label(&self) -> String {
        let data = match self.data {
            CountData::Observations => "individual ratings",
            CountData::SampleMeans => "sample means",
        };
        let measure = match self.measure {
            CountMeasure::Eigenvalues => "eigenvalues of the correlation matrix",
            CountMeasure::CommonFactors => "common-factor variance",
        };
        format!("{data}, {measure}")
    }
}

/// The cumulative contribution on one basis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CumulativeCurve {
    pub basis: CountBasis,
    /// Cumulative contribution (0..1) of the first 1, 2, … factors (for the
    /// common-factor measure, of a separate k-factor solution per entry, so
    /// it need not grow with k); as long
    /// as the basis allows (principal axis: at most `p − 1` factors, and at
    /// most one fewer than the observations).
    pub cumulative: Vec<f64>,
    /// The fewest factors reaching the threshold; `None` when none does.
    pub factors: Option<usize>,
}

/// The cumulative contribution of `x` (observations × pairs, the pairs'
/// columns already free of constant ones) on `basis`; `means` are the
/// samples' mean ratings (samples × the same pairs).
pub fn cumulative_curve(
    x: &DMatrix<f64>,
    means: &DMatrix<f64>,
    basis: CountBasis,
    threshold: f64,
) -> CumulativeCurve {
    let data = match basis.data {
        CountData::Observations => x,
        CountData::SampleMeans => means,
    };
    let cumulative: Vec<f64> = correlation_matrix(data)
        .map(|r| {
            let p = r.nrows() as f64;
            match basis.measure {
                CountMeasure::Eigenvalues => eigen_contributions(&r)
                    .iter()
                    .scan(0.0, |sum, l| {
                        *sum += l.max(0.0) / p;
                        Some(*sum)
                    })
                    .collect(),
                CountMeasure::CommonFactors => {
                    let most = (r.nrows() - 1).min(data.nrows().saturating_sub(1));
                    (1..=most)
                        .map_while(|k| {
                            principal_axis(&r, k, &PrincipalAxisOptions::default())
                                .ok()
                                .and_then(|s| s.cumulative_contribution.last().copied())
                        })
                        .collect()
                }
            }
        })
        .unwrap_or_default();
    // The same slack as the factor module's rule (rounding of a share that
    // reaches the threshold exactly).
    let factors = cumulative
        .iter()
        .position(|&c| c >= threshold - 1e-12)
        .map(|i| i + 1);
    CumulativeCurve {
        basis,
        cumulative,
        factors,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::stats::test_normals::Normals;

    /// Which of three latents each of Table 2's pairs follows: 0 = skin-ness
    /// (elastic, wet, soft, transparent, natural), 1 = surface (smooth,
    /// slippery ×2, glossy), 2 = colour (bright, brilliant, light, hot).
    pub(crate) const LATENT_OF_TABLE_2: [usize; 13] = [1, 1, 1, 2, 2, 1, 2, 0, 0, 0, 2, 0, 0];

    /// A sheet shaped like the paper's study: 11 samples × 13 pairs ×
    /// `subjects`, three planted latents per sample, each observation's
    /// latents the sample's plus subject noise (sd `subject_sd`), each score
    /// 1.6 × latent + rating noise (sd 0.6), rounded and clamped to -5..5.
    /// Returns (observations × pairs, samples × pairs means).
    pub(crate) fn paper_shaped(
        subjects: usize,
        subject_sd: f64,
        rating_sd: f64,
        seed: u64,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut rng = Normals::new(seed);
        let latents: Vec<[f64; 3]> = (0..11)
            .map(|_| [rng.normal(), rng.normal(), rng.normal()].map(|v| 1.2 * v))
            .collect();
        let mut x = DMatrix::zeros(subjects * 11, 13);
        for u in 0..subjects {
            for (s, latent) in latents.iter().enumerate() {
                let seen: Vec<f64> = latent
                    .iter()
                    .map(|l| l + subject_sd * rng.normal())
                    .collect();
                for j in 0..13 {
                    let v = 1.6 * seen[LATENT_OF_TABLE_2[j]] + rating_sd * rng.normal();
                    x[(u * 11 + s, j)] = v.round().clamp(-5.0, 5.0);
                }
            }
        }
        let means = DMatrix::from_fn(11, 13, |s, j| {
            (0..subjects).map(|u| x[(u * 11 + s, j)]).sum::<f64>() / subjects as f64
        });
        (x, means)
    }

    /// Measured (10 seeds at each of five noise levels, subject sd / rating
    /// sd from 0.4 / 0.6 to 1.5 / 2.0): on sample means the eigenvalue rule
    /// gives 3 factors in 49 of 50 sheets and the common-factor rule in 47;
    /// on individual ratings the count follows the noise (5–8 factors by
    /// eigenvalues once the rating noise reaches 1.2; the common-factor
    /// variance of individual ratings mostly never reaches 90 %). Only the
    /// sample means fit "three factors over 90 %".
    #[test]
    fn on_a_sheet_shaped_like_the_papers_only_sample_means_give_three_factors() {
        for (subject_sd, rating_sd) in [(0.8, 1.2), (1.2, 1.5)] {
            let mut paper = 0;
            let mut individual_more = 0;
            for seed in 1..=10 {
                let (x, means) = paper_shaped(9, subject_sd, rating_sd, seed);
                let curve = |b| cumulative_curve(&x, &means, b, 0.9);
                if curve(CountBasis::PAPER).factors == Some(3) {
                    paper += 1;
                }
                let individual = CountBasis {
                    data: CountData::Observations,
                    measure: CountMeasure::Eigenvalues,
                };
                if curve(individual).factors.is_some_and(|k| k > 3) {
                    individual_more += 1;
                }
            }
            assert!(paper >= 9, "{subject_sd}/{rating_sd}: {paper} of 10");
            assert!(
                individual_more >= 9,
                "{subject_sd}/{rating_sd}: {individual_more} of 10"
            );
        }
    }

    #[test]
    fn curves_rise_to_one_and_the_count_is_where_they_pass_the_threshold() {
        let (x, means) = paper_shaped(9, 0.8, 1.2, 3);
        for basis in CountBasis::ALL {
            let c = cumulative_curve(&x, &means, basis, 0.9);
            assert!(!c.cumulative.is_empty(), "{basis:?}");
            // Eigenvalue shares accumulate; each common-factor share is a
            // separate k-factor extraction and need not grow with k.
            if basis.measure == CountMeasure::Eigenvalues {
                assert!(
                    c.cumulative.windows(2).all(|w| w[1] >= w[0] - 1e-9),
                    "{c:?}"
                );
            }
            assert!(
                c.cumulative.iter().all(|v| (0.0..=1.0 + 1e-9).contains(v)),
                "{c:?}"
            );
            if let Some(k) = c.factors {
                assert!(c.cumulative[k - 1] >= 0.9 - 1e-12);
                assert!(k == 1 || c.cumulative[k - 2] < 0.9);
            }
        }
    }
}
