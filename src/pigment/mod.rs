//! Melanin and hemoglobin: the pigment basis, its estimation from a skin
//! region, and the per-pixel decomposition.
//!
//! The skin model (Tsumura, Haneishi & Miyake 1999, JOSA A 16(9); Tsumura et
//! al. 2003, ACM TOG 22(3) "Image-based skin color and texture
//! analysis/synthesis by extracting hemoglobin and melanin information in the
//! skin"): in optical density space, with `v` the linear camera RGB divided by
//! the white reference,
//!
//! ```text
//! d = -ln(v) = c_m s_m + c_h s_h + k (1,1,1) + e
//! ```
//!
//! with `s_m`, `s_h` unit pigment vectors, `c_m`, `c_h` concentrations
//! (density units along the unit vectors), `k` the shading (density units)
//! and `e` the origin of the pigment plane. This module never reads files.

pub mod basis;
pub mod decompose;
pub mod estimate;
mod ica;
pub mod shading_zero;
pub mod summary;

pub use basis::{BASIS_FORMAT, BASIS_SCHEMA_VERSION, BasisFile, PigmentBasis};
pub use decompose::{Component, Decomposer, DensitySource, PigmentMaps};
pub use estimate::{EstimationOptions, EstimationReport, IcaReport, estimate_basis};
pub use shading_zero::ShadingZero;
pub use summary::SeparationSummary;

/// Why a basis could not be estimated, loaded or used.
#[derive(Debug, thiserror::Error)]
pub enum PigmentError {
    /// Too few usable (unmasked) pixels in the region.
    #[error(
        "only {found} usable pixels in the region, at least {needed} are needed: enlarge the ROI or mask, or check exposure (dark and saturated pixels are masked)"
    )]
    TooFewPixels {
        /// Usable pixels found.
        found: usize,
        /// Minimum required.
        needed: usize,
    },
    /// The region's colours hardly vary, so no pigment direction exists.
    #[error(
        "the region is nearly uniform (colour spread {spread:.2e} density units in the skin plane): choose a region of skin with visible variation in pigmentation (freckles, redness)"
    )]
    UniformRegion {
        /// Standard deviation of the in-plane density (natural-log units).
        spread: f64,
    },
    /// The colours vary along only one direction after shading removal.
    #[error(
        "after shading removal the region's colours vary along only one direction (second spread {spread:.2e}): two pigments cannot be separated; choose a region where both melanin and redness vary"
    )]
    SingleDirection {
        /// Standard deviation along the weaker direction.
        spread: f64,
    },
    /// The skin-colour plane contains the shading direction.
    #[error(
        "the skin-colour plane contains the shading direction (1,1,1), so shading cannot be removed: the region is probably grey or its colour varies only in brightness"
    )]
    ShadingInPlane,
    /// Both ICA sources look Gaussian: their directions are not identifiable.
    #[error(
        "the region's colour variation is indistinguishable from Gaussian noise (non-Gaussianity z = {z:.1}, need at least {needed}): ICA cannot find the two pigment directions; choose a larger or more varied skin region"
    )]
    GaussianSources {
        /// The larger of the two sources' non-Gaussianity z-scores.
        z: f64,
        /// Threshold.
        needed: f64,
    },
    /// FastICA itself failed.
    #[error("FastICA failed: {0}")]
    Ica(String),
    /// A basis whose numbers are unusable.
    #[error("invalid pigment basis: {0}")]
    InvalidBasis(String),
    /// A basis file that is not a skincal basis.
    #[error("not a valid basis file: {0}")]
    BasisFormat(String),
}
