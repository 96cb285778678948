//! `skincal report`: a fit (and what it was made from) as one self-contained
//! HTML file, structured like a notebook: per section a heading, a sentence on
//! what it shows, the plot or table, and the numbers behind it.
//!
//! Plots are drawn with plotters as inline SVG and also returned one per file
//! (for slides). Every number in a table carries its exact value in
//! `data-value` and a `data-key` naming it, so tests and scripts can check
//! the report against `summary.json` without parsing rounded text.

mod font;
pub mod html;
pub mod plots;
mod sections;
pub mod sources;

pub use sources::{Locations, Sources};

use crate::io::IoError;

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A missing or malformed input: the user's to fix.
    #[error("{0}")]
    Input(String),
    /// No usable font for the plots' labels.
    #[error("{0}")]
    Font(String),
    /// plotters failed to draw.
    #[error("cannot draw a plot: {0}")]
    Plot(String),
    #[error(transparent)]
    Io(#[from] IoError),
}

impl ReportError {
    /// Whether the user can fix it (exit code 2).
    pub fn is_user_error(&self) -> bool {
        !matches!(self, ReportError::Plot(_))
    }
}

/// A plot written on its own: file name (e.g. `04-loo-rmse.svg`) and SVG text.
pub struct PlotFile {
    pub name: String,
    pub svg: String,
}

/// The report: the HTML document and each of its plots as a separate SVG.
pub struct Report {
    pub html: String,
    pub plots: Vec<PlotFile>,
}

/// The section ids every report has, in order (the closed loop only with `--closed-loop`).
pub const SECTIONS: [&str; 7] = [
    "inputs",
    "chart",
    "separation",
    "methods",
    "network",
    "statistics",
    "calibration",
];

/// The id of the `--comparison` section.
pub use sections::COMPARISON_SECTION;

/// The id of the closed-loop section.
pub const CLOSED_LOOP_SECTION: &str = "closed-loop";

/// The id of the verification section (with a closed loop, a comparison or a camera).
pub use sections::VERIFICATION_SECTION;

/// What a verification set must meet: DisplayCAL's default tolerances for
/// a profile verification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// The largest mean CIEDE2000 that passes.
    pub mean_delta_e00: f64,
    /// The largest single CIEDE2000 that passes.
    pub max_delta_e00: f64,
}

impl Default for Tolerances {
    /// Mean ΔE00 ≤ 1.5, max ≤ 4.
    fn default() -> Self {
        Self {
            mean_delta_e00: 1.5,
            max_delta_e00: 4.0,
        }
    }
}

/// Builds the report of `sources`.
pub fn build(sources: &Sources) -> Result<Report, ReportError> {
    sections::build(sources)
}
