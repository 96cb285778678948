//! A command failure with its exit code, and the one place that decides the
//! code of every library error.
//!
//! The convention: exit code 2 when the user can fix it by changing the
//! command line or its input files — an invalid argument or input, a missing
//! or unreadable input file, an output location that cannot be written —
//! and exit code 1 for everything else (an encoder or a numerical method
//! failing, a bug). Each module's error type says which of its variants are
//! the user's (`is_user_error`); this file maps that to the code.

use skincal::calibration::CalibrationError;
use skincal::capture::CaptureError;
use skincal::capture::checker::CheckerError;
use skincal::chart::ChartError;
use skincal::closed_loop::refine::RefineError;
use skincal::closed_loop::{ClosedLoopError, OriginalError};
use skincal::color::camera_model::FitError as CameraFitError;
use skincal::color::profile_builder::ProfileBuildError;
use skincal::fit::FitError;
use skincal::format::FormatError;
use skincal::ingest::IngestError;
use skincal::io::IoError;
use skincal::pigment::PigmentError;
use skincal::render::RenderError;
use skincal::report::ReportError;
use skincal::sim::SimError;
use skincal::sim::lab::LabError;
use skincal::table::TableError;

/// Exit code of a user mistake: something the user can fix in the command or its inputs.
pub const USER_ERROR: u8 = 2;
/// Exit code of an internal failure.
pub const INTERNAL_ERROR: u8 = 1;

/// An error and the exit code it ends the process with.
#[derive(Debug)]
pub struct Failure {
    /// 1 or 2.
    pub code: u8,
    /// What went wrong, with context.
    pub error: anyhow::Error,
}

impl Failure {
    /// A user mistake (exit code 2).
    pub fn user(error: impl Into<anyhow::Error>) -> Self {
        Self {
            code: USER_ERROR,
            error: error.into(),
        }
    }

    /// An internal failure (exit code 1).
    pub fn internal(error: impl Into<anyhow::Error>) -> Self {
        Self {
            code: INTERNAL_ERROR,
            error: error.into(),
        }
    }
}

/// Whose fault a library error is.
trait Blame {
    /// True when the user can fix it (exit code 2).
    fn is_user_error(&self) -> bool;
}

impl<E: Blame + std::error::Error + Send + Sync + 'static> From<E> for Failure {
    fn from(e: E) -> Self {
        if e.is_user_error() {
            Failure::user(e)
        } else {
            Failure::internal(e)
        }
    }
}

/// Errors that are the user's to fix in every variant: unreadable or
/// malformed inputs, unwritable outputs, invalid settings.
macro_rules! always_the_users {
    ($($t:ty),* $(,)?) => {
        $(impl Blame for $t {
            fn is_user_error(&self) -> bool {
                true
            }
        })*
    };
}
always_the_users!(
    IoError,
    FormatError,
    CalibrationError,
    SimError,
    CheckerError,
    CameraFitError,
);

/// Errors that say themselves which variants are the user's.
macro_rules! as_the_error_says {
    ($($t:ty),* $(,)?) => {
        $(impl Blame for $t {
            fn is_user_error(&self) -> bool {
                <$t>::is_user_error(self)
            }
        })*
    };
}
as_the_error_says!(
    CaptureError,
    ChartError,
    FitError,
    ReportError,
    IngestError,
    ClosedLoopError,
    OriginalError,
    RefineError,
    TableError,
    ProfileBuildError,
);

impl Blame for PigmentError {
    /// Everything but FastICA failing to converge.
    fn is_user_error(&self) -> bool {
        !matches!(self, PigmentError::Ica(_))
    }
}

impl Blame for RenderError {
    fn is_user_error(&self) -> bool {
        match self {
            RenderError::Invalid(_) => true,
            RenderError::Target(t) => t.is_user_error(),
            RenderError::Capture(c) => c.is_user_error(),
            RenderError::Calibration(_) => true,
        }
    }
}

impl Blame for LabError {
    fn is_user_error(&self) -> bool {
        match self {
            LabError::Sim(e) => e.is_user_error(),
            LabError::Capture(e) => e.is_user_error(),
            LabError::Format(e) => e.is_user_error(),
            LabError::Chart(e) => e.is_user_error(),
            LabError::ClosedLoop(e) => e.is_user_error(),
            LabError::Io(e) => e.is_user_error(),
            LabError::Unrelated { .. } => true,
        }
    }
}
