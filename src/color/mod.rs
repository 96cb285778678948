//! Colour science primitives: transfer curves and optical density.
//!
//! Knows nothing about charts, pigments or models.

pub mod density;
pub mod transfer;

pub use density::{DEFAULT_DENSITY_EPS, DensityLut, optical_density};
pub use transfer::Transfer;

/// An error in a colour specification given by the user.
#[derive(Debug, thiserror::Error)]
pub enum ColorError {
    /// A transfer curve name that is not known.
    #[error(
        "unknown transfer '{0}': use 'linear', 'srgb' or 'gamma:G' with G a number between 0.1 and 10 (e.g. gamma:2.2)"
    )]
    UnknownTransfer(String),
}
