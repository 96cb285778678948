//! Order statistics and correlation shared by the stages.
//!
//! Knows nothing about pigments, charts or models.

pub mod correlation;
pub mod percentile;

pub use correlation::pearson;
pub use percentile::{Summary, percentile, percentiles};
