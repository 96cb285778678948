//! `manifest.json`: everything a later stage (ingest, fit, calibration) needs
//! to know about a printed chart, and everything a person needs to check it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::inks::LayerInk;
use super::layout::{Fiducial, Layout};
use super::spec::ChartSpec;
use super::stack::StackDescription;
use crate::color::ProfileInfo;
use crate::pigment::PigmentBasis;

/// The `format` field of every target manifest.
pub const MANIFEST_FORMAT: &str = "skincal.target-manifest";
/// Semver of the manifest format.
/// 1.1.0: a render job records where its image lies (`render.image_mm`),
/// has registration marks around it (`fiducials`) and names its original
/// (`render.original`), for `skincal compare`.
/// 1.2.0: the spec records the screen (`halftone.seed`, `threshold_noise`)
/// and the grey balance (`color.grey_balance`); a render job's
/// `clamped_dots` are compressed softly, no longer clamped.
/// 1.3.0: charts and jobs print an identity code (`identity`).
/// 1.4.0: a calibrated job carries the colours its calibration's chart
/// printed (`render.reachable`), for `compare`'s gamut floor.
pub const MANIFEST_SCHEMA_VERSION: &str = "1.4.0";
/// The manifest's format, for [`crate::format`]'s check.
pub const MANIFEST: crate::format::FileFormat = crate::format::FileFormat {
    name: MANIFEST_FORMAT,
    version: MANIFEST_SCHEMA_VERSION,
    file: "manifest.json",
    written_by: "`skincal target` or `skincal render`",
};

/// One patch with its levels, position and inks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestPatch {
    /// 1-based id (`SAMPLE_ID` of `target.ti1`).
    pub id: usize,
    /// Location label (`SAMPLE_LOC`).
    pub location: String,
    /// Grid row (0-based).
    pub row: usize,
    /// Grid column (0-based).
    pub col: usize,
    /// Top-left corner, mm.
    pub x_mm: f64,
    /// Top-left corner, mm.
    pub y_mm: f64,
    /// Side, mm.
    pub size_mm: f64,
    /// Melanin level index (0-based).
    pub melanin_index: usize,
    /// Hemoglobin level index (0-based).
    pub hemoglobin_index: usize,
    /// The melanin layer: concentration, colour and CMYK (0..1).
    pub melanin: LayerInk,
    /// The hemoglobin layer.
    pub hemoglobin: LayerInk,
}

/// Pixel size of the plates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChartSize {
    /// Chart width, mm.
    pub width_mm: f64,
    /// Chart height, mm.
    pub height_mm: f64,
    /// Printer resolution, dpi (x, y).
    pub dpi: [u32; 2],
    /// Plate width, pixels.
    pub width_px: usize,
    /// Plate height, pixels.
    pub height_px: usize,
}

/// The whole manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`MANIFEST_FORMAT`].
    pub format: String,
    /// See [`MANIFEST_SCHEMA_VERSION`].
    pub schema_version: String,
    /// UTC creation time, ISO 8601.
    pub created: String,
    /// `skincal <version>`.
    pub producer: String,
    /// The spec as used (after command-line overrides).
    pub spec: ChartSpec,
    /// Melanin concentrations of the levels (density units).
    pub melanin_levels: Vec<f64>,
    /// Hemoglobin concentrations of the levels (density units).
    pub hemoglobin_levels: Vec<f64>,
    /// The pigment basis the layer colours come from.
    pub basis: PigmentBasis,
    /// The ICC profile (or fallback) and intent.
    pub profile: ProfileInfo,
    /// Chart and plate size.
    pub chart: ChartSize,
    /// Corner fiducials and the orientation mark (solid K in the melanin layer).
    pub fiducials: Vec<Fiducial>,
    /// The identity code printed along the bottom edge, which `ingest` and
    /// `compare` read to refuse a photo of another chart or job. Absent in
    /// manifests before 1.3.0 and where the frame has no room for it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub identity: Option<super::identity::IdentityMark>,
    /// Every patch, in id order.
    pub patches: Vec<ManifestPatch>,
    /// The stack this chart is printed with, bottom-up and top-down.
    pub stack: StackDescription,
    /// Variants for the clear-thickness study (`--clear-series`), if asked for.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clear_series: Vec<StackDescription>,
    /// Mean dot coverage (0..1) of each halftoned plane.
    pub plane_coverage: BTreeMap<String, f64>,
    /// SHA-256 (hex) of every other file written with this manifest.
    pub files: BTreeMap<String, String>,
    /// Present when `skincal render` made this print job rather than `target`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderInfo>,
}

/// What `skincal render` printed and how much of it needed clamping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RenderInfo {
    /// `NAME@VERSION` (or the file) of the calibration used.
    pub calibration: String,
    /// Its checksum.
    pub calibration_checksum: String,
    /// The method behind its baked table.
    pub method: String,
    /// The source photo (path) and its size in pixels.
    pub source: String,
    pub source_px: [usize; 2],
    /// Printer dots in all and how many of them are background (no ink).
    pub dots: usize,
    pub masked_dots: usize,
    /// Dots whose concentrations were outside the calibrated range: since
    /// 1.2.0 compressed softly into it (`render::soft_compress`), before
    /// clamped to it (the name is kept for readers of older jobs).
    pub clamped_dots: usize,
    /// Where the image lies on the plate; the registration marks
    /// (`fiducials`) lie around it. Absent in jobs of schema 1.0.0, whose
    /// image filled the plate and which had no marks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image_mm: Option<ImagePlacement>,
    /// The skin photo the job was rendered from and how it was read, so
    /// that `skincal compare` can compare a photo of the print with it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub original: Option<OriginalPhoto>,
    /// The colours the calibration's chart printed at the job's stack, as
    /// measured (`chart::reachable`): what `skincal compare` judges the
    /// skin's gamut floor against. Absent for a conventional print, an edge
    /// test, a calibration published before schema 2.6.0, or a job printed
    /// on a stack whose chart was not measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reachable: Option<super::reachable::ReachableColours>,
}

/// A rectangle of the plate, mm from the plate's top-left corner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImagePlacement {
    /// Left edge, mm.
    pub x_mm: f64,
    /// Top edge, mm.
    pub y_mm: f64,
    /// Width, mm.
    pub width_mm: f64,
    /// Height, mm.
    pub height_mm: f64,
}

/// The skin photo of a render job: its files and how they were read
/// (the options of `skincal render`'s radiometry).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OriginalPhoto {
    /// The photo (absolute path) and its SHA-256.
    pub photo: crate::io::InputFile,
    /// Its white-reference photo, if one was given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub white: Option<crate::io::InputFile>,
    /// Its dark frame, if one was given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dark: Option<crate::io::InputFile>,
    /// Linear value of white as a fraction of full scale (R, G, B), when
    /// given instead of a white photo.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub white_level: Option<[f32; 3]>,
    /// Transfer curve the photo was read with (`linear`, `srgb`, `gamma:G`).
    pub transfer: String,
    /// Box-filter radius on the white photo, pixels.
    pub white_smooth_px: usize,
    /// Reflectance factor of the white reference (0..1].
    pub white_reflectance: f32,
    /// Saturation threshold, fraction of full scale.
    pub saturation: f32,
    /// The rectangle of the photo that was printed, `[x, y, w, h]` pixels
    /// (`render --roi`); absent: the whole photo.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roi: Option<[usize; 4]>,
}

impl Manifest {
    /// Patch entries from the layout and the layer inks.
    pub fn patches(
        layout: &Layout,
        melanin: &[LayerInk],
        hemoglobin: &[LayerInk],
    ) -> Vec<ManifestPatch> {
        layout
            .patches
            .iter()
            .map(|p| ManifestPatch {
                id: p.id,
                location: p.location.clone(),
                row: p.row,
                col: p.col,
                x_mm: p.x_mm,
                y_mm: p.y_mm,
                size_mm: p.size_mm,
                melanin_index: p.melanin_index,
                hemoglobin_index: p.hemoglobin_index,
                melanin: melanin[p.melanin_index],
                hemoglobin: hemoglobin[p.hemoglobin_index],
            })
            .collect()
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("manifest serialises") + "\n"
    }

    /// Reads and checks a `manifest.json`: its format tag and major version,
    /// then its contents ([`super::manifest_check`]).
    pub fn read(path: &std::path::Path) -> Result<Self, super::ChartError> {
        let err = |reason: String| super::ChartError::Manifest {
            path: path.to_path_buf(),
            reason,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        let manifest: Manifest = MANIFEST
            .parse_json_text(&text)
            .map_err(|e| err(e.to_string()))?;
        super::manifest_check::check_manifest(&manifest).map_err(err)?;
        Ok(manifest)
    }
}
