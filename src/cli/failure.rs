//! A command failure with its exit code.

use skincal::capture::CaptureError;
use skincal::io::IoError;
use skincal::pigment::PigmentError;
use skincal::target::TargetError;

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

impl From<CaptureError> for Failure {
    fn from(e: CaptureError) -> Self {
        if e.is_user_error() {
            Self::user(e)
        } else {
            Self::internal(e)
        }
    }
}

impl From<TargetError> for Failure {
    fn from(e: TargetError) -> Self {
        if e.is_user_error() {
            Self::user(e)
        } else {
            Self::internal(e)
        }
    }
}

impl From<PigmentError> for Failure {
    fn from(e: PigmentError) -> Self {
        match e {
            PigmentError::Ica(_) => Self::internal(e),
            _ => Self::user(e),
        }
    }
}

impl From<IoError> for Failure {
    /// Unreadable inputs and unwritable output paths are both the user's to fix.
    fn from(e: IoError) -> Self {
        Self::user(e)
    }
}
