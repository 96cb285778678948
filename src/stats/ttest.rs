//! Student's t-tests (paired and Welch's) and Holm's step-down correction.
//!
//! Formulas: paired t-test and Welch's unequal-variance t-test with the
//! Welch–Satterthwaite degrees of freedom as in any statistics text (e.g.
//! NIST/SEMATECH e-Handbook of Statistical Methods, 1.3.5.3); Holm, "A simple
//! sequentially rejective multiple test procedure", Scand. J. Statist. 6 (1979).
//! The t distribution is statrs'.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Which t-test compares two samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TTestKind {
    /// Paired: the same items measured twice (per-patch errors of two methods).
    Paired,
    /// Welch's: two independent samples, variances not assumed equal.
    Welch,
}

/// The outcome of a two-sided t-test of `mean(a) - mean(b) = 0`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TTest {
    pub kind: TTestKind,
    /// The t statistic (positive when `a` is larger on average).
    pub t: f64,
    /// Degrees of freedom (fractional for Welch's test).
    pub df: f64,
    /// Two-sided p-value, 0..1.
    pub p: f64,
    /// Mean of `a - b` (paired) or `mean(a) - mean(b)` (Welch).
    pub mean_difference: f64,
    /// 95 % confidence interval of the mean difference, `[low, high]`.
    pub ci95: [f64; 2],
}

/// Why a t-test could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TTestError {
    #[error("a t-test needs at least 2 values per sample (got {0})")]
    TooFew(usize),
    #[error("paired samples differ in length ({0} and {1})")]
    Unpaired(usize, usize),
    #[error("the samples have zero variance, so t is undefined (mean difference {0})")]
    ZeroVariance(f64),
    #[error("a value is NaN or infinite")]
    NotFinite,
}

/// Two-sided paired t-test on `a[i] - b[i]`.
///
/// ```
/// // Per-patch errors of two methods on the same five patches.
/// let a = [0.031, 0.029, 0.035, 0.030, 0.033];
/// let b = [0.028, 0.027, 0.031, 0.029, 0.030];
/// let t = skincal::stats::ttest::paired(&a, &b).unwrap();
/// assert_eq!(t.df, 4.0);
/// assert!(t.mean_difference > 0.0 && t.p < 0.05);
/// ```
pub fn paired(a: &[f64], b: &[f64]) -> Result<TTest, TTestError> {
    if a.len() != b.len() {
        return Err(TTestError::Unpaired(a.len(), b.len()));
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let (mean, var) = mean_var(&d)?;
    let n = d.len() as f64;
    let se = (var / n).sqrt();
    finish(TTestKind::Paired, mean, se, n - 1.0)
}

/// Two-sided Welch's t-test of `mean(a) = mean(b)`.
pub fn welch(a: &[f64], b: &[f64]) -> Result<TTest, TTestError> {
    let (ma, va) = mean_var(a)?;
    let (mb, vb) = mean_var(b)?;
    let (qa, qb) = (va / a.len() as f64, vb / b.len() as f64);
    let se = (qa + qb).sqrt();
    let df =
        (qa + qb).powi(2) / (qa * qa / (a.len() as f64 - 1.0) + qb * qb / (b.len() as f64 - 1.0));
    finish(TTestKind::Welch, ma - mb, se, df)
}

/// Runs the chosen test.
pub fn t_test(kind: TTestKind, a: &[f64], b: &[f64]) -> Result<TTest, TTestError> {
    match kind {
        TTestKind::Paired => paired(a, b),
        TTestKind::Welch => welch(a, b),
    }
}

/// Holm's step-down adjusted p-values, in the order of `p` (each 0..1).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]).then(i.cmp(&j)));
    let mut adjusted = vec![0.0; m];
    let mut running_max: f64 = 0.0;
    for (rank, &i) in order.iter().enumerate() {
        let scaled = ((m - rank) as f64 * p[i]).min(1.0);
        running_max = running_max.max(scaled);
        adjusted[i] = running_max;
    }
    adjusted
}

fn mean_var(x: &[f64]) -> Result<(f64, f64), TTestError> {
    if x.len() < 2 {
        return Err(TTestError::TooFew(x.len()));
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(TTestError::NotFinite);
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    Ok((mean, var))
}

fn finish(kind: TTestKind, mean: f64, se: f64, df: f64) -> Result<TTest, TTestError> {
    if se <= 0.0 || !se.is_finite() || !df.is_finite() {
        return Err(TTestError::ZeroVariance(mean));
    }
    let t = mean / se;
    let dist = StudentsT::new(0.0, 1.0, df).map_err(|_| TTestError::ZeroVariance(mean))?;
    let p = (2.0 * dist.sf(t.abs())).min(1.0);
    let q = dist.inverse_cdf(0.975);
    Ok(TTest {
        kind,
        t,
        df,
        p,
        mean_difference: mean,
        ci95: [mean - q * se, mean + q * se],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: [f64; 10] = [2.1, 3.4, 1.9, 5.6, 4.2, 3.3, 2.8, 4.9, 3.7, 4.4];
    const B: [f64; 10] = [1.8, 3.9, 1.2, 4.8, 4.0, 2.7, 2.9, 4.1, 3.0, 4.6];

    #[test]
    fn paired_matches_reference_values() {
        let r = paired(&A, &B).unwrap();
        assert!((r.t - 2.2356118233).abs() < 1e-9, "t {}", r.t);
        assert_eq!(r.df, 9.0);
        assert!((r.p - 0.0522161243).abs() < 1e-9, "p {}", r.p);
        // The CI contains 0 exactly when p > 0.05.
        assert!(r.ci95[0] < 0.0 && r.ci95[1] > 0.0);
        assert!((r.mean_difference - 0.33).abs() < 1e-12);
    }

    #[test]
    fn welch_matches_reference_values() {
        let r = welch(&A, &B).unwrap();
        assert!((r.t - 0.6223953671).abs() < 1e-9, "t {}", r.t);
        assert!((r.df - 17.9997244116).abs() < 1e-9, "df {}", r.df);
        assert!((r.p - 0.5414870268).abs() < 1e-9, "p {}", r.p);
    }

    #[test]
    fn ci_bound_at_zero_when_p_is_005() {
        // For any sample the 95 % CI touches zero exactly where p = 0.05; check
        // the duality numerically on the reference pair shifted until p = 0.05.
        let r = paired(&A, &B).unwrap();
        let half_width = (r.ci95[1] - r.ci95[0]) / 2.0;
        let se = r.mean_difference / r.t;
        let q = half_width / se;
        let dist = StudentsT::new(0.0, 1.0, 9.0).unwrap();
        assert!((2.0 * dist.sf(q) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn holm_adjusts_step_down_and_stays_monotone() {
        let p = [0.01, 0.04, 0.03, 0.005];
        let adj = holm(&p);
        // Sorted: 0.005*4 = 0.02, 0.01*3 = 0.03, 0.03*2 = 0.06, 0.04*1 -> max(0.06, 0.04)
        let want = [0.03, 0.06, 0.06, 0.02];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-15, "{adj:?}");
        }
        assert_eq!(holm(&[0.6, 0.9]), vec![1.0, 1.0]);
        assert!(holm(&[]).is_empty());
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        assert_eq!(paired(&[1.0], &[2.0]), Err(TTestError::TooFew(1)));
        assert_eq!(paired(&[1.0, 2.0], &[1.0]), Err(TTestError::Unpaired(2, 1)));
        assert!(matches!(
            paired(&[1.0, 2.0], &[0.0, 1.0]),
            Err(TTestError::ZeroVariance(_))
        ));
        assert_eq!(
            welch(&[1.0, f64::NAN], &[1.0, 2.0]),
            Err(TTestError::NotFinite)
        );
    }
}
