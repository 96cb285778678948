//! The integration tests: one binary, so that the fixtures every group
//! needs (charts, photos, fits) are built once per run and shared
//! (`common.rs`), and the run links one executable instead of one per file.
//!
//! Each module tests one command or one stage through the `skincal` binary
//! (and, where a stage's inner figures are the point, through the library).

mod common;
mod fuzz_support;
mod probe_support;

mod calibration_cli;
mod camera;
mod characterisation_cli;
mod cli;
mod compare;
mod custody;
mod examples;
mod fit_cli;
mod fuzz_loaders;
mod ingest_cli;
mod probe;
mod refine_cli;
mod registration;
mod report_cli;
mod simulate_cli;
mod study_cli;
mod target_cli;
mod vendor_profile_cli;
