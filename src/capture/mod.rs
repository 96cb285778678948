//! From image files to optical densities: loading (PNG, TIFF, JPEG), the
//! transfer curve, dark-frame and white-reference correction, regions of
//! interest, and writing result images.
//!
//! Fits nothing.

pub mod characterisation;
pub mod checker;
pub mod complete;
pub mod components;
pub mod dust;
pub mod edge;
pub mod homography;
pub mod identity;
pub mod image_file;
pub mod overlay;
pub mod patches;
pub mod photo_set;
pub mod radiometry;
pub mod region;
pub mod registration;

pub use crate::roi::{Roi, RoiParseError};
pub use image_file::{RgbImage, Samples, load_rgb};
pub use radiometry::{Densities, Radiometry, WhiteReference};
pub use region::Region;

use std::path::PathBuf;

/// A problem with an input image or its use.
#[derive(Debug, thiserror::Error)]
pub enum CaptureError {
    /// The file could not be opened.
    #[error("cannot open {what} '{path}': {reason}")]
    Open {
        /// Role of the file (image, white reference, ...).
        what: &'static str,
        /// Its path.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// The file is not a readable PNG, TIFF or JPEG.
    #[error(
        "cannot decode {what} '{path}' ({reason}): is it a PNG, TIFF or JPEG file, and complete?"
    )]
    Decode {
        /// Role of the file.
        what: &'static str,
        /// Its path.
        path: PathBuf,
        /// The decoder's reason.
        reason: String,
    },
    /// The image has no colour channels.
    #[error("{what} '{path}' is a greyscale image: pigment separation needs an RGB photo")]
    NotRgb {
        /// Role of the file.
        what: &'static str,
        /// Its path.
        path: PathBuf,
    },
    /// Two images that must match in size do not.
    #[error(
        "{what} is {found_w}x{found_h} pixels but the image is {want_w}x{want_h}: use a reference taken with the same camera settings and crop"
    )]
    SizeMismatch {
        /// Role of the mismatching file.
        what: &'static str,
        /// Its width.
        found_w: usize,
        /// Its height.
        found_h: usize,
        /// The image's width.
        want_w: usize,
        /// The image's height.
        want_h: usize,
    },
    /// A region of interest that is malformed or outside the image.
    #[error("{0}")]
    Region(String),
    /// A white reference (or dark frame) that cannot be used.
    #[error("{0}")]
    Reference(String),
    /// A setting of how to read a photo that cannot be used (e.g. an
    /// unknown transfer curve).
    #[error("{0}")]
    Setting(String),
    /// An output image could not be encoded.
    #[error("cannot encode {what}: {reason}")]
    Encode {
        /// Which output.
        what: String,
        /// The encoder's reason.
        reason: String,
    },
}

impl From<RoiParseError> for CaptureError {
    fn from(e: RoiParseError) -> Self {
        CaptureError::Region(e.to_string())
    }
}

impl CaptureError {
    /// True when the user can fix it (everything but an encoder failure).
    pub fn is_user_error(&self) -> bool {
        !matches!(self, CaptureError::Encode { .. })
    }
}
