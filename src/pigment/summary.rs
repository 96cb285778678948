//! `separation.json`: what a separation produced, for people and for tools.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::basis::PigmentBasis;
use super::decompose::PigmentMaps;
use crate::stats::Summary;

/// The `format` field of every `separation.json`.
pub const SEPARATION_FORMAT: &str = "skincal.separation";
/// Semver of the separation summary format.
pub const SEPARATION_SCHEMA_VERSION: &str = "1.0.0";

/// Value ranges and percentiles of the three maps of one separation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeparationSummary {
    /// Always [`SEPARATION_FORMAT`].
    pub format: String,
    /// See [`SEPARATION_SCHEMA_VERSION`].
    pub schema_version: String,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels masked (dark, saturated or outside the white reference): NaN in the maps.
    pub masked_pixels: usize,
    /// Units of the map values.
    pub units: String,
    /// The basis used.
    pub basis: PigmentBasis,
    /// Melanin concentration `c_m` (`None` when every pixel is masked).
    pub melanin: Option<Summary>,
    /// Hemoglobin concentration `c_h`.
    pub hemoglobin: Option<Summary>,
    /// Shading `k`.
    pub shading: Option<Summary>,
    /// Output files by role (map or preview) and name.
    pub files: BTreeMap<String, String>,
    /// Inputs: image, transfer, references.
    pub provenance: BTreeMap<String, String>,
}

impl SeparationSummary {
    /// Summarises maps made with `basis`.
    pub fn new(
        maps: &PigmentMaps,
        basis: &PigmentBasis,
        files: BTreeMap<String, String>,
        provenance: BTreeMap<String, String>,
    ) -> Self {
        Self {
            format: SEPARATION_FORMAT.into(),
            schema_version: SEPARATION_SCHEMA_VERSION.into(),
            width: maps.width,
            height: maps.height,
            masked_pixels: maps.masked_count(),
            units: "optical density, natural log; NaN = masked".into(),
            basis: *basis,
            melanin: Summary::of(&maps.melanin),
            hemoglobin: Summary::of(&maps.hemoglobin),
            shading: Summary::of(&maps.shading),
            files,
            provenance,
        }
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("summary serialises") + "\n"
    }
}
