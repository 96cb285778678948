//! Colour science primitives: transfer curves, optical density and ICC
//! conversion to printer CMYK.
//!
//! Knows nothing about charts, pigments or models.

pub mod appearance;
pub mod camera_model;
pub mod checker;
pub mod colorimetry;
pub mod density;
pub mod expected;
pub mod icc;
pub mod profile_builder;
pub mod scielab;
pub mod transfer;

pub use density::{DEFAULT_DENSITY_EPS, DensityLut, optical_density};
pub use icc::{CmykConverter, ProfileInfo, RenderingIntent};
pub use transfer::Transfer;

/// An error in a colour specification given by the user.
#[derive(Debug, thiserror::Error)]
pub enum ColorError {
    /// A transfer curve name that is not known.
    #[error(
        "unknown transfer '{0}': use 'linear', 'srgb' or 'gamma:G' with G a number between 0.1 and 10 (e.g. gamma:2.2)"
    )]
    UnknownTransfer(String),
    /// An ICC profile that cannot be read or used.
    #[error("ICC profile '{path}': {reason}; give the printer's CMYK output profile (.icc/.icm)")]
    Profile {
        /// The profile's path.
        path: std::path::PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// An ICC profile whose colour space is not CMYK.
    #[error(
        "ICC profile '{path}' describes a {space} device, not CMYK: give the printer's CMYK output profile"
    )]
    NotCmyk {
        /// The profile's path.
        path: std::path::PathBuf,
        /// Its colour space signature.
        space: String,
    },
}
