//! `comparison.json`: one photographed print job against its original, as
//! `skincal compare` writes it — the files it read (with SHA-256), where
//! it found the job's marks, and the closed-loop figures.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::job::JobComparison;
use super::maps::MockupComparison;
use crate::capture::homography::PlaneHomography;
use crate::chart::manifest::ImagePlacement;
use crate::format::{FileFormat, FormatError, SelfCheck};
use crate::io::InputFile;

/// The format name of `comparison.json`.
pub const COMPARISON_FORMAT: &str = "skincal.comparison";
/// Version of the `comparison.json` schema.
/// 1.2.0: the registration records the job's identity code the photo showed.
/// 1.3.0: how the photo was read (`photo_reading`), so the comparison can be
/// made again from its files (`skincal refine`).
/// 1.4.0: the skin's gamut floor (`comparison.gamut_floor`).
pub const COMPARISON_SCHEMA_VERSION: &str = "1.4.0";
/// `comparison.json`'s format, for [`crate::format`]'s check.
pub const COMPARISON: FileFormat = FileFormat {
    name: COMPARISON_FORMAT,
    version: COMPARISON_SCHEMA_VERSION,
    file: "comparison.json",
    written_by: "`skincal compare`",
};

/// How colour is computed from camera RGB without a camera characterisation.
pub use crate::color::camera_model::APPROXIMATE_COLOUR;

/// `against` of a comparison with the job's original skin photo.
pub const AGAINST_ORIGINAL: &str = "original";
/// `against` of a comparison with a second photo of the same print (the
/// metric's floor).
pub const AGAINST_SECOND_PHOTO: &str = "second photo of the print";

/// Where the job's registration marks were found in the photo.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegistrationRecord {
    /// Job (plate) millimetres to photo pixels (pixel centres at `i + 0.5`).
    pub homography: PlaneHomography,
    /// Found centre of each mark, photo pixels, in the manifest's order.
    pub fiducial_centres_px: Vec<[f64; 2]>,
    /// Distance of each centre from where the fitted homography puts it, pixels.
    pub residuals_px: Vec<f64>,
    /// The largest of them, pixels.
    pub max_residual_px: f64,
    /// The job's identity code as the photo showed it, confirmed against
    /// the manifest's; absent where the job prints none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub identity: Option<String>,
}

/// What was printed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PrintedImage {
    /// The calibration the job names (`NAME@VERSION`, or how it was made).
    pub calibration: String,
    /// Its method (`conventional` for the one-layer print).
    pub method: String,
    /// Where the image lies on the plate.
    pub image_mm: ImagePlacement,
    /// The original's size, pixels.
    pub original_px: [usize; 2],
}

/// `comparison.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComparisonFile {
    /// [`COMPARISON_FORMAT`].
    pub format: String,
    /// [`COMPARISON_SCHEMA_VERSION`].
    pub schema_version: String,
    /// UTC time of the comparison, ISO 8601.
    pub created: String,
    /// `skincal <version>`.
    pub producer: String,
    /// Every file read, by role: `job`, `photo`, `white`, `dark`,
    /// `original`, `original_white`, `original_dark` (those given).
    pub inputs: BTreeMap<String, InputFile>,
    /// The photo of the print, its frames (absolute paths, SHA-256) and
    /// how they were read (absent in files before schema 1.3.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub photo_reading: Option<crate::chart::manifest::OriginalPhoto>,
    /// What the photo was compared with: [`AGAINST_ORIGINAL`] or
    /// [`AGAINST_SECOND_PHOTO`].
    pub against: String,
    /// How colour was computed from camera RGB ([`APPROXIMATE_COLOUR`], or
    /// the camera characterisation used).
    pub colour: String,
    /// The print job.
    pub print: PrintedImage,
    /// Where the marks were found.
    pub registration: RegistrationRecord,
    /// The figures: pigment maps and appearance.
    pub comparison: MockupComparison,
}

impl ComparisonFile {
    /// The file of `job`, with the job's calibration and method, the files
    /// read, what the photo was compared with (`against`) and how colour
    /// was computed from camera RGB.
    pub fn new(
        job: &JobComparison,
        render: &crate::chart::manifest::RenderInfo,
        inputs: BTreeMap<String, InputFile>,
        photo_reading: crate::chart::manifest::OriginalPhoto,
        against: &str,
        colorimetry: &crate::color::camera_model::CameraColorimetry,
    ) -> Self {
        let r = &job.registration;
        ComparisonFile {
            format: COMPARISON_FORMAT.into(),
            schema_version: COMPARISON_SCHEMA_VERSION.into(),
            created: crate::io::utc_timestamp(),
            producer: format!("skincal {}", env!("CARGO_PKG_VERSION")),
            inputs,
            photo_reading: Some(photo_reading),
            against: against.into(),
            colour: colorimetry.describe(),
            print: PrintedImage {
                calibration: render.calibration.clone(),
                method: render.method.clone(),
                image_mm: job.placement,
                original_px: render.source_px,
            },
            registration: RegistrationRecord {
                homography: r.homography,
                fiducial_centres_px: r.fiducial_centres_px.clone(),
                residuals_px: r.residuals_px.clone(),
                max_residual_px: r.residuals_px.iter().copied().fold(0.0, f64::max),
                identity: job.identity.clone(),
            },
            comparison: job.compared.comparison.clone(),
        }
    }

    /// Reads and checks a `comparison.json`.
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        let file: Self = COMPARISON.read_json(path)?;
        COMPARISON.self_check(path, file)
    }
}

impl SelfCheck for ComparisonFile {
    fn self_check(&self) -> Result<(), String> {
        let r = &self.registration;
        if r.residuals_px.iter().any(|v| !(v.is_finite() && *v >= 0.0))
            || !(r.max_residual_px.is_finite() && r.max_residual_px >= 0.0)
        {
            return Err("registration.residuals_px must be finite and >= 0".into());
        }
        let p = &self.print.image_mm;
        if ![p.x_mm, p.y_mm].iter().all(|v| v.is_finite() && *v >= 0.0)
            || ![p.width_mm, p.height_mm]
                .iter()
                .all(|v| v.is_finite() && *v > 0.0)
        {
            return Err("print.image_mm must be a rectangle of positive size".into());
        }
        self.comparison
            .check()
            .map_err(|m| format!("comparison.{m}"))
    }
}
