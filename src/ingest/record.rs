//! `ingest.json`: what `skincal ingest` read, how it found the chart in
//! every photo and what it flagged — the provenance that the fit, the
//! calibration file and the report cite. This module owns the format.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::capture::homography::PlaneHomography;
use crate::capture::patches::ReadOptions;
use crate::format::{FileFormat, FormatError};
use crate::io::Seal;
use crate::pigment::PigmentBasis;

/// The format name of `ingest.json`.
pub const INGEST_FORMAT: &str = "skincal.ingest";
/// Version of the `ingest.json` schema.
/// 1.3.0: each photo records the identity code it showed
/// (`photos[].identity`); the record carries its own seal (`checksum`, see
/// [`crate::record_seal`]).
pub const INGEST_SCHEMA_VERSION: &str = "1.3.0";
/// The first schema whose records carry their own seal.
pub const INGEST_SEALED_SINCE: &str = "1.3.0";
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
    /// The identity code read from the photo and confirmed against the
    /// manifest's (`capture::identity`); absent where the manifest prints
    /// none (before 1.3.0 of the manifest and this record).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub identity: Option<String>,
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
    /// Every other file this ingest wrote beside `ingest.json` (the
    /// measurement tables, the CGATS files, the overlay), `path` relative
    /// to its directory, with the SHA-256 of the bytes written: the seal
    /// that `fit`, `grey-balance` and `report` check a table against.
    /// Absent in records before schema 1.2.0.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outputs: Vec<InputFile>,
}

impl IngestRecord {
    /// Reads and checks an `ingest.json`.
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        let text = crate::format::read_to_string(path)?;
        let record = INGEST.parse_json(path, &text)?;
        crate::record_seal::check_seal(&INGEST, path, &text, INGEST_SEALED_SINCE)?;
        Ok(record)
    }

    /// Pretty JSON text with the record's own seal.
    pub fn to_json(&self) -> String {
        crate::record_seal::sealed_json(self).expect("the ingest record serialises")
    }

    /// The seal of `file`, a file in the directory of this record (read
    /// from `record_path`): its recorded SHA-256, or why there is none.
    pub fn seal_of(&self, record_path: &Path, file: &Path) -> Seal {
        let name = file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        match self.outputs.iter().find(|o| o.path == name) {
            Some(o) => Seal::Recorded {
                sha256: o.sha256.clone(),
                record: record_path.to_path_buf(),
                writer: "skincal ingest",
            },
            None if self.outputs.is_empty() => Seal::Unrecorded(format!(
                "its {} (schema {}, from an older skincal) records no SHA-256 of the files it wrote (re-run `skincal ingest` to seal them)",
                record_path.display(),
                self.schema_version
            )),
            None => Seal::Unrecorded(format!(
                "the {} beside it records no file of this name (it records {})",
                record_path.display(),
                self.outputs
                    .iter()
                    .map(|o| o.path.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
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

/// The `ingest.json` beside a measurement table (read and checked), when
/// there is one, and the table's seal: what the record says of it, or, for a
/// table with no `ingest.json` beside it (made by another tool), why its
/// custody cannot be checked.
pub fn table_seal(table: &Path) -> Result<(Seal, Option<IngestRecord>), FormatError> {
    let record_path = table.with_file_name("ingest.json");
    if !record_path.is_file() {
        return Ok((
            Seal::Unrecorded(
                "no ingest.json beside it (not a table `skincal ingest` wrote)".into(),
            ),
            None,
        ));
    }
    let record = IngestRecord::read(&record_path)?;
    Ok((record.seal_of(&record_path, table), Some(record)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(outputs: Vec<InputFile>) -> IngestRecord {
        IngestRecord {
            format: INGEST_FORMAT.into(),
            schema_version: INGEST_SCHEMA_VERSION.into(),
            created: "2026-12-23T00:00:00Z".into(),
            producer: "skincal test".into(),
            inputs: BTreeMap::new(),
            radiometry: RadiometryRecord::default(),
            photos: Vec::new(),
            read_options: ReadOptions::default(),
            patches: 0,
            flag_counts: BTreeMap::new(),
            warnings: Vec::new(),
            basis: PigmentBasis {
                melanin: [0.0, 0.6, 0.8],
                hemoglobin: [0.6, 0.8, 0.0],
                origin: [0.0; 3],
            },
            outputs,
        }
    }

    #[test]
    fn a_table_is_sealed_by_its_name_beside_the_record() {
        let dir = tempfile::tempdir().unwrap();
        let table = dir.path().join("measurements.parquet");
        std::fs::write(&table, b"rows").unwrap();
        // No ingest.json: unrecorded, with the reason.
        let (seal, found) = table_seal(&table).unwrap();
        assert!(found.is_none());
        assert!(matches!(seal, Seal::Unrecorded(ref why) if why.contains("no ingest.json")));
        // A record that seals it: its SHA-256, wherever the directory lies.
        let sealed = InputFile {
            path: "measurements.parquet".into(),
            sha256: crate::io::sha256_hex(b"rows"),
        };
        let record_path = dir.path().join("ingest.json");
        std::fs::write(&record_path, record(vec![sealed.clone()]).to_json()).unwrap();
        let (seal, found) = table_seal(&table).unwrap();
        assert!(found.is_some());
        assert_eq!(
            seal,
            Seal::Recorded {
                sha256: sealed.sha256.clone(),
                record: record_path.clone(),
                writer: "skincal ingest",
            }
        );
        // A file it does not name, and a record from before the seal.
        let other = dir.path().join("renamed.parquet");
        assert!(matches!(
            record(vec![sealed]).seal_of(&record_path, &other),
            Seal::Unrecorded(ref why) if why.contains("records no file of this name")
        ));
        assert!(matches!(
            record(Vec::new()).seal_of(&record_path, &table),
            Seal::Unrecorded(ref why) if why.contains("older skincal")
        ));
    }
}
