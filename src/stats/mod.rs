//! Order statistics (medians, percentiles), correlation, t-tests and factor analysis shared by the stages.
//!
//! Knows nothing about pigments, charts or models.

pub mod correlation;
pub mod factor;
pub mod median;
pub mod percentile;
pub mod ttest;

#[cfg(test)]
pub(crate) mod test_normals;

pub use correlation::pearson;
pub use median::{high_median, median, median_of_sorted};
pub use percentile::{Summary, percentile, percentiles};
pub use ttest::{TTest, TTestError, TTestKind, holm, paired, t_test, welch};
