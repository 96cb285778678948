//! `ingest.json`: what `skincal ingest` read, how it found the chart in
//! every photo and what it flagged — the provenance that the fit, the
//! calibration file and the report cite. This module owns the format.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::capture::homography::PlaneHomography;
use crate::capture::patches::ReadOptions;
use crate::format::{FileFormat, FormatError};
use crate::pigment::PigmentBasis;

/// The format name of `ingest.json`.
pub const INGEST_FORMAT: &str = "skincal.ingest";
/// Version of the `ingest.json` schema.
pub const INGEST_SCHEMA_VERSION: &str = "1.1.0";
/// `ingest.json`'s format, for [`crate::format`]'s check.
pub const INGEST: FileFormat = FileFormat {
    name: INGEST_FORMAT,
    version: INGEST_SCHEMA_VERSION,
    file: "ingest.json",
    written_by: "`skincal ingest`",
};

pub use crate::io::InputFile;

/// How the photos' code values were turned into light relative to white
/// (paths as given; `None` where not used).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RadiometryRecord {
    /// The dark frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dark: Option<String>,
    /// The transfer curve the photos were read with (`linear`, `srgb`, `gamma:G`).
    pub transfer: String,
    /// The white-reference photo.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub white: Option<String>,
    /// A scalar white level (`R,G,B` as fractions of full scale) instead of a white photo.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub white_level: Option<String>,
    /// Box-filter radius applied to the white photo, pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub white_smooth_px: Option<String>,
}

/// One photo of the chart and where the chart was found in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhotoRecord {
    /// As given.
    pub path: String,
    /// SHA-256 of the file.
    pub sha256: String,
    /// Frame width, pixels.
    pub width: usize,
    /// Frame height, pixels.
    pub height: usize,
    /// Chart millimetres to photo pixels.
    pub homography: PlaneHomography,
    /// Found centre of every fiducial (manifest order), photo pixels.
    pub fiducial_centres_px: Vec<[f64; 2]>,
    /// Reprojection residual of every fiducial centre, pixels.
    pub fiducial_residuals_px: Vec<f64>,
}

impl PhotoRecord {
    /// The largest fiducial residual, pixels (0 without fiducials).
    pub fn worst_residual_px(&self) -> f64 {
        self.fiducial_residuals_px
            .iter()
            .copied()
            .fold(0.0, f64::max)
    }
}

/// The part of `ingest.json` a fit copies into its summary, so that a
/// calibration can cite the chart's inputs without the measurement directory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IngestProvenance {
    /// Role (`target`, `basis`, `white`, `dark`) → file.
    pub inputs: BTreeMap<String, InputFile>,
    pub radiometry: RadiometryRecord,
    /// Every photo of the chart, with its SHA-256.
    pub photos: Vec<InputFile>,
}

/// `ingest.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct IngestRecord {
    /// [`INGEST_FORMAT`].
    pub format: String,
    /// [`INGEST_SCHEMA_VERSION`].
    pub schema_version: String,
    /// UTC, RFC 3339.
    pub created: String,
    /// `skincal VERSION`.
    pub producer: String,
    /// Role (`target`, `basis`, `white`, `dark`) → file.
    pub inputs: BTreeMap<String, InputFile>,
    pub radiometry: RadiometryRecord,
    pub photos: Vec<PhotoRecord>,
    pub read_options: ReadOptions,
    /// Patches in the table.
    pub patches: usize,
    /// Flag name → patches raised.
    pub flag_counts: BTreeMap<String, usize>,
    /// What a person should look at.
    pub warnings: Vec<String>,
    /// The basis every patch was separated with.
    pub basis: PigmentBasis,
}

impl IngestRecord {
    /// Reads and checks an `ingest.json`.
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        INGEST.read_json(path)
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the ingest record serialises") + "\n"
    }

    /// What a fit copies of it.
    pub fn provenance(&self) -> IngestProvenance {
        IngestProvenance {
            inputs: self.inputs.clone(),
            radiometry: self.radiometry.clone(),
            photos: self
                .photos
                .iter()
                .map(|p| InputFile {
                    path: p.path.clone(),
                    sha256: p.sha256.clone(),
                })
                .collect(),
        }
    }
}
