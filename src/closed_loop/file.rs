//! `closed-loop.json`: the calibrated mockup and the conventional print,
//! each compared with the skin photo they were printed from.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::maps::MockupComparison;
use crate::format::{FileFormat, FormatError, SelfCheck};

/// The format name of `closed-loop.json`.
pub const CLOSED_LOOP_FORMAT: &str = "skincal.closed-loop";
/// Version of the `closed-loop.json` schema.
/// 1.1.0 adds `appearance.method` and `appearance.viewing_distance_mm`
/// (S-CIELAB); 1.2.0 `maps.rim_px` (the rim left out of the map figures),
/// `maps.*.decile_rmse_percent` and `floor`; 1.4.0 `refined` (the mockups
/// after each `skincal refine`); 1.5.0 `gamut_floor` in each comparison.
pub const CLOSED_LOOP_SCHEMA_VERSION: &str = "1.5.0";
/// `closed-loop.json`'s format, for [`crate::format`]'s check.
pub const CLOSED_LOOP: FileFormat = FileFormat {
    name: CLOSED_LOOP_FORMAT,
    version: CLOSED_LOOP_SCHEMA_VERSION,
    file: "closed-loop.json",
    written_by: "`skincal demo`",
};

fn schema_1() -> String {
    // Files written before the field existed are of schema 1.0.0.
    "1.0.0".to_string()
}

/// `closed-loop.json`: the calibrated mockup and the conventional
/// single-layer print, each compared with the original skin photo.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopFile {
    /// [`CLOSED_LOOP_FORMAT`].
    pub format: String,
    /// [`CLOSED_LOOP_SCHEMA_VERSION`].
    #[serde(default = "schema_1")]
    pub schema_version: String,
    /// The calibration the mockup was rendered with.
    pub calibration: String,
    /// Printed width of both mockups, mm.
    pub mockup_width_mm: f64,
    /// The two-layer mockup rendered with the calibration.
    pub comparison: MockupComparison,
    /// The skin photo's sRGB through the ICC profile into one CMYK layer.
    pub conventional: MockupComparison,
    /// The metric's floor: the mockup's photo against a second photo of
    /// the same print (another camera noise and placement). Absent before
    /// schema 1.2.0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor: Option<MockupComparison>,
    /// The mockup printed with each refined version of the calibration
    /// (`skincal refine` of the comparison before), first refinement first.
    /// Absent before schema 1.4.0, and where no refinement was made.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub refined: Vec<RefinedComparison>,
}

/// A mockup printed with a refined version of the calibration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefinedComparison {
    /// The version it was printed with, `NAME@VERSION`.
    pub calibration: String,
    /// Its comparison with the skin.
    pub comparison: MockupComparison,
}

impl ClosedLoopFile {
    /// The file of a closed loop: the mockup printed with `calibration` (how
    /// the file names it) at `mockup_width_mm`, its comparison with the
    /// skin, the conventional print's, and the metric's floor.
    pub fn new(
        calibration: String,
        mockup_width_mm: f64,
        comparison: MockupComparison,
        conventional: MockupComparison,
        floor: Option<MockupComparison>,
    ) -> Self {
        ClosedLoopFile {
            format: CLOSED_LOOP_FORMAT.into(),
            schema_version: CLOSED_LOOP_SCHEMA_VERSION.into(),
            calibration,
            mockup_width_mm,
            comparison,
            conventional,
            floor,
            refined: Vec::new(),
        }
    }

    /// The file's JSON text, pretty-printed.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a closed-loop file serialises")
    }

    /// Writes the file to `path` (atomically).
    pub fn write(&self, path: &Path) -> Result<(), crate::io::IoError> {
        crate::io::write_atomic(path, self.to_json().as_bytes())
    }

    /// Reads and checks a `closed-loop.json` (one of the first release,
    /// without a `schema_version`, reads as 1.0.0).
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        let text = crate::format::read_to_string(path)?;
        let file: Self =
            CLOSED_LOOP.parse_json_or_legacy(path, &text, CLOSED_LOOP_SCHEMA_VERSION)?;
        CLOSED_LOOP.self_check(path, file)
    }
}

impl SelfCheck for ClosedLoopFile {
    fn self_check(&self) -> Result<(), String> {
        if !(self.mockup_width_mm.is_finite() && self.mockup_width_mm > 0.0) {
            return Err(format!(
                "mockup_width_mm is {}, expected a positive width",
                self.mockup_width_mm
            ));
        }
        self.comparison
            .check()
            .map_err(|m| format!("comparison.{m}"))?;
        self.conventional
            .check()
            .map_err(|m| format!("conventional.{m}"))?;
        if let Some(f) = &self.floor {
            f.check().map_err(|m| format!("floor.{m}"))?;
        }
        for (k, r) in self.refined.iter().enumerate() {
            r.comparison
                .check()
                .map_err(|m| format!("refined[{k}].comparison.{m}"))?;
        }
        Ok(())
    }
}
