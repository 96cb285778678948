//! The versioned calibration file — the workbench's product — and the
//! registry that publishes it. Format documented field by field in
//! `docs/calibration-format.md`.
//!
//! - [`Calibration`]: the file; [`Calibration::load`] verifies the checksum,
//!   the schema version, shapes and ranges; [`Calibration::predict`] turns
//!   `(c_m, c_h)` into both layers' CMYK.
//! - [`build`]: a calibration from a fit directory.
//! - [`registry`]: publish, list, verify a shared registry directory.
//! - [`baked`], [`canonical`]: the baked grid and the checksummed form.
//! - [`stacks`]: several clear stacks in one file, [`Calibration::for_stack`].

pub mod baked;
pub mod build;
pub mod canonical;
pub mod refinement;
pub mod registry;
pub mod stacks;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::chart::spec::StackSpec;
use crate::color::ProfileInfo;
use crate::fit::summary::{InputFile, MethodFigures, TTestTable};
use crate::fit::{FittedModel, Layer, MethodName, PatchInputs, Scheme};
use crate::pigment::PigmentBasis;
use baked::BakedTable;

/// `format` of every calibration file.
pub const FORMAT: &str = "skincal.calibration";
/// The calibration file's format, for [`crate::format`]'s check (the major
/// version of [`SCHEMA_VERSION`] is the one this skincal writes).
pub const CALIBRATION: crate::format::FileFormat = crate::format::FileFormat {
    name: FORMAT,
    version: SCHEMA_VERSION,
    file: "calibration file",
    written_by: "`skincal publish`",
};
/// Schema 1, still read: the same fields, the checksum over skincal's own
/// canonical form instead of RFC 8785 ([`canonical::ChecksumForm`]).
pub const CALIBRATION_V1: crate::format::FileFormat = crate::format::FileFormat {
    name: FORMAT,
    version: "1.0.0",
    file: "calibration file",
    written_by: "`skincal publish`",
};
/// The schema this build writes (checksum over RFC 8785 canonical JSON); it
/// reads every `2.x.y` and `1.x.y`.
pub const SCHEMA_VERSION: &str = "2.7.0";

/// Why a calibration cannot be built, loaded or published.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The file or its inputs are wrong (the message names the problem).
    #[error("{0}")]
    Invalid(String),
    /// The file or a directory cannot be read or written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

fn invalid(m: impl Into<String>) -> CalibrationError {
    CalibrationError::Invalid(m.into())
}

/// Who wrote the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Producer {
    /// `skincal X.Y.Z`.
    pub software: String,
    /// The git commit of the build, when known.
    pub git_commit: Option<String>,
}

/// The printer set-up the calibration is valid for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeviceSetup {
    pub printer: String,
    pub ink_set: String,
    pub clear_ink: String,
    /// Plate resolution (x, y), dpi.
    pub dpi: [u32; 2],
    /// The ICC profile that made the chart's CMYK (description, hashes, intent).
    pub profile: ProfileInfo,
    /// Clear layers n1 (top), n2 (between the pigment layers), n3 (under
    /// hemoglobin) and the white reflector.
    pub stack: StackSpec,
}

/// The two models of one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerModels {
    pub melanin: FittedModel,
    pub hemoglobin: FittedModel,
}

impl LayerModels {
    fn layer(&self, l: Layer) -> &FittedModel {
        match l {
            Layer::Melanin => &self.melanin,
            Layer::Hemoglobin => &self.hemoglobin,
        }
    }
}

/// The calibrated concentration range, density units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub c_m: [f64; 2],
    pub c_h: [f64; 2],
}

/// The validation figures copied from the fit's summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    pub scheme: Scheme,
    pub patches_used: usize,
    pub methods: Vec<MethodFigures>,
    pub t_tests: TTestTable,
}

/// A calibration file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    pub format: String,
    pub schema_version: String,
    /// Registry name.
    pub calibration: String,
    /// Registry version (1, 2, ...; 0 before publishing).
    pub version: u32,
    pub created: String,
    pub producer: Producer,
    pub note: Option<String>,
    pub device: DeviceSetup,
    /// The pigment basis the measurements (and so every skin photo) use.
    pub basis: PigmentBasis,
    /// Input transfer of the chart photos (`linear`, `srgb`, `gamma:G`).
    pub transfer: String,
    pub range: Range,
    /// The method `predict` uses.
    pub selected_method: MethodName,
    /// Every fitted method, both layers.
    pub models: BTreeMap<MethodName, LayerModels>,
    /// The selected method on a grid over `range`.
    pub baked: BakedTable,
    /// What happens to inputs outside `range`.
    pub out_of_range: String,
    pub validation: Validation,
    /// SHA-256 of every input: target manifest, photos, white, measurements, fit summary.
    pub provenance: BTreeMap<String, InputFile>,
    /// Files used although they differ from what the stage that wrote them
    /// recorded, named by `--accept-modified` at `fit` (a measurement table)
    /// or `publish` (a model file), for every stack of the file (absent when
    /// there were none, and in files before schema 2.3.0).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub accepted_modified: Vec<crate::io::AcceptedModified>,
    /// The lightness calibration: the chart's grey balance and the shading
    /// its patches measured (absent in files before schema 2.1.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grey: Option<GreyCalibration>,
    /// The other clear stacks this file is calibrated for, each from its own
    /// chart (absent in files before schema 2.2.0 and in one-stack files);
    /// read one with [`Calibration::for_stack`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stacks: Vec<stacks::StackCalibration>,
    /// The corrections measured on photographed prints of the versions
    /// before (`skincal refine`), oldest first; [`Self::predict`] applies
    /// them to its input, the newest first (absent when there are none, and
    /// in files before schema 2.5.0). They belong to the first stack.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub refinements: Vec<refinement::Refinement>,
    /// The colours the chart printed, as measured: the sheet a calibration
    /// of this design reaches at its stack (`chart::reachable`), copied into
    /// every job rendered with it for `compare`'s gamut floor. Absent in
    /// files before schema 2.6.0 and where the measurement table holds no
    /// camera readings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reachable: Option<crate::chart::reachable::ReachableColours>,
    /// SHA-256 (hex) of the canonical serialisation of every other field.
    pub checksum: String,
}

/// How a calibration sets the print's lightness (see `chart::inks` and
/// `fit::grey_balance`): the design colours' grey balance the chart was
/// printed with, and the shading the chart's patches then measured — what
/// every mockup printed with the calibration carries along the grey axis
/// (0 = as light as the skin without its shading).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GreyCalibration {
    /// Melanin and hemoglobin layers' grey balance, density per unit concentration.
    pub grey_balance: [f64; 2],
    /// The chart's grey offset (neutral density added at every level;
    /// absent when 0, and in files before schema 2.4.0).
    #[serde(default, skip_serializing_if = "crate::chart::spec::is_zero_pair")]
    pub grey_offset: [f64; 2],
    /// That offset's tint (R, G, B; absent = neutral, and in files before
    /// schema 2.7.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grey_offset_tint: Option<[f64; 3]>,
    /// The chart's measured shading.
    pub chart_shading: crate::fit::grey_balance::ShadingFigures,
}

/// The out-of-range rule stated in every file.
pub const OUT_OF_RANGE_RULE: &str = "c_m and c_h are clamped to range before prediction \
    (never extrapolated); predicted CMYK is clamped to 0..1; both are counted";

/// Predictions of many pixels, with the clamping counted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Prediction {
    pub melanin: Vec<[f64; 4]>,
    pub hemoglobin: Vec<[f64; 4]>,
    /// Inputs outside the calibrated range (clamped).
    pub clamped_inputs: usize,
}

impl Calibration {
    /// The canonical checksum of this calibration's content.
    ///
    /// Hashed from the JSON text read back (not from `to_value`), so that
    /// numbers are exactly what a reader of the file sees: an `f32` weight
    /// is written in its shortest form, which `to_value` would widen.
    pub fn compute_checksum(&self) -> String {
        let text = serde_json::to_string(self).expect("a calibration serialises");
        let value: serde_json::Value = serde_json::from_str(&text).expect("its own JSON parses");
        canonical::checksum_of(&value)
    }

    /// Sets `checksum` and returns the file's bytes (pretty JSON).
    pub fn seal(&mut self) -> Vec<u8> {
        self.checksum = self.compute_checksum();
        serde_json::to_vec_pretty(self).expect("a calibration serialises")
    }

    /// Reads and verifies a calibration file: format, schema version,
    /// checksum, shapes and ranges.
    pub fn load(path: &Path) -> Result<Self, CalibrationError> {
        let text = crate::io::read_text(path)?;
        Self::from_json(&text).map_err(|e| invalid(format!("{}: {e}", path.display())))
    }

    /// Parses and verifies calibration JSON.
    pub fn from_json(text: &str) -> Result<Self, CalibrationError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| invalid(format!("not valid JSON ({e})")))?;
        let version = value["schema_version"].as_str().unwrap_or("");
        let format = match canonical::ChecksumForm::of_schema(version) {
            canonical::ChecksumForm::Skincal1 => CALIBRATION_V1,
            canonical::ChecksumForm::Jcs => CALIBRATION,
        };
        format
            .check_header(value["format"].as_str().unwrap_or(""), version)
            .map_err(|e| match e.kind {
                crate::format::FormatErrorKind::Version { .. } => {
                    invalid(format!("{e}; files of schema 1.x.y are read too"))
                }
                _ => invalid(e.to_string()),
            })?;
        let stated = value["checksum"].as_str().unwrap_or("").to_string();
        let actual = canonical::checksum_of(&value);
        if stated != actual {
            return Err(invalid(format!(
                "checksum mismatch: the file says {stated:.16}…, its content hashes to {actual:.16}… — it was changed after publishing"
            )));
        }
        let cal: Calibration = serde_json::from_value(value).map_err(|e| {
            invalid(format!(
                "does not match schema {SCHEMA_VERSION}: {}",
                crate::format::clip(&e.to_string())
            ))
        })?;
        cal.validate()?;
        Ok(cal)
    }

    /// Shapes and ranges a reader relies on.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        self.validate_models()?;
        self.validate_tables()
    }

    /// What [`Self::predict`] relies on: a finite, non-empty range, the
    /// selected method's models present, every model's shapes and numbers
    /// (checked before a table is baked from them).
    pub fn validate_models(&self) -> Result<(), CalibrationError> {
        let ok_range = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[1] > r[0];
        if !ok_range(self.range.c_m) || !ok_range(self.range.c_h) {
            return Err(invalid(format!(
                "range is empty or not finite: {:?}",
                self.range
            )));
        }
        if !self.models.contains_key(&self.selected_method) {
            return Err(invalid(format!(
                "selected method {} has no models in the file",
                self.selected_method
            )));
        }
        if let Some(r) = &self.reachable {
            r.check().map_err(|p| invalid(format!("reachable: {p}")))?;
        }
        for (k, r) in self.refinements.iter().enumerate() {
            r.validate(&self.range)
                .map_err(|p| invalid(format!("refinements[{k}]: {p}")))?;
        }
        for (m, models) in &self.models {
            for l in Layer::BOTH {
                let model = models.layer(l);
                if model.method() != *m {
                    return Err(invalid(format!(
                        "models.{m}.{} is a {} model",
                        l.name(),
                        model.method()
                    )));
                }
                model
                    .validate()
                    .map_err(|p| invalid(format!("models.{m}.{}: {p}", l.name())))?;
            }
        }
        Ok(())
    }

    /// The rest of [`Self::validate`]: the baked table, basis, device and
    /// validation figures.
    fn validate_tables(&self) -> Result<(), CalibrationError> {
        self.baked.validate().map_err(invalid)?;
        self.basis
            .validate()
            .map_err(|e| invalid(format!("basis: {e}")))?;
        self.device
            .stack
            .check()
            .map_err(|m| invalid(format!("device.stack: {m}")))?;
        let dpi = self.device.dpi;
        if dpi
            .iter()
            .any(|&d| d == 0 || d > crate::chart::spec::MAX_DPI)
        {
            return Err(invalid(format!(
                "device.dpi {dpi:?}: each must be 1..={}",
                crate::chart::spec::MAX_DPI
            )));
        }
        for f in &self.validation.methods {
            let scores = [&f.melanin.scores, &f.hemoglobin.scores, &f.both];
            if scores
                .iter()
                .any(|s| !(s.rmse.is_finite() && s.rmse >= 0.0))
            {
                return Err(invalid(format!(
                    "validation.methods.{}: an RMSE is negative or not finite",
                    f.method
                )));
            }
        }
        self.validate_stacks()
    }

    /// The name as `NAME@VERSION`.
    pub fn id(&self) -> String {
        format!("{}@{}", self.calibration, self.version)
    }

    /// Both layers' CMYK (0..1) for each `(c_m, c_h)`, through the selected
    /// method's models at the target the file's refinements shift it to
    /// ([`refinement::shifted_target`]); inputs outside the range after the
    /// shift are clamped and counted.
    pub fn predict(&self, concentrations: &[(f64, f64)]) -> Prediction {
        self.predict_with(self.selected_method, concentrations)
            .expect("the selected method is validated to exist")
    }

    /// One pixel: the melanin layer's and the hemoglobin layer's CMYK (0..1),
    /// and whether `(c_m, c_h)` was outside the calibrated range (clamped).
    pub fn predict_one(&self, c_m: f64, c_h: f64) -> ([f64; 4], [f64; 4], bool) {
        let p = self.predict(&[(c_m, c_h)]);
        (p.melanin[0], p.hemoglobin[0], p.clamped_inputs > 0)
    }

    /// As [`predict`](Self::predict) with any method in the file.
    pub fn predict_with(
        &self,
        method: MethodName,
        concentrations: &[(f64, f64)],
    ) -> Option<Prediction> {
        let models = self.models.get(&method)?;
        let mut clamped = 0;
        // NaN counts as out of range and goes to the range's low end.
        let clamp = |v: f64, r: [f64; 2]| {
            if v.is_nan() {
                r[0]
            } else {
                v.clamp(r[0], r[1])
            }
        };
        let inputs: Vec<(f64, f64)> = concentrations
            .iter()
            .map(|&(m, h)| {
                let (m, h) = refinement::shifted_target(&self.refinements, m, h);
                let (cm, ch) = (clamp(m, self.range.c_m), clamp(h, self.range.c_h));
                if cm != m || ch != h {
                    clamped += 1;
                }
                (cm, ch)
            })
            .collect();
        let colour = |c: f64, s: &[f64; 3]| s.map(|v| (-c * v).exp());
        let mel_in: Vec<PatchInputs> = inputs
            .iter()
            .map(|&(m, h)| PatchInputs {
                own: colour(m, &self.basis.melanin),
                other: colour(h, &self.basis.hemoglobin),
            })
            .collect();
        let hem_in: Vec<PatchInputs> = mel_in
            .iter()
            .map(|x| PatchInputs {
                own: x.other,
                other: x.own,
            })
            .collect();
        let unit = |v: Vec<[f64; 4]>| {
            v.into_iter()
                .map(|c| c.map(|x| x.clamp(0.0, 1.0)))
                .collect()
        };
        Some(Prediction {
            melanin: unit(models.melanin.predict(&mel_in)),
            hemoglobin: unit(models.hemoglobin.predict(&hem_in)),
            clamped_inputs: clamped,
        })
    }
}

/// `NAME@VERSION`, `NAME` (latest) or a file path.
#[derive(Clone, Debug, PartialEq)]
pub enum CalibrationRef {
    File(PathBuf),
    Registry { name: String, version: Option<u32> },
}

impl CalibrationRef {
    /// A path if it names an existing file or ends in `.json`, else a registry reference.
    pub fn parse(s: &str) -> Result<Self, CalibrationError> {
        if s.ends_with(".json") || Path::new(s).is_file() {
            return Ok(Self::File(PathBuf::from(s)));
        }
        let (name, version) = match s.split_once('@') {
            Some((n, v)) => {
                let v = v.trim_start_matches('v').parse::<u32>().map_err(|_| {
                    invalid(format!(
                        "'{}': the version after @ must be a number, e.g. NAME@3",
                        crate::format::clip(s)
                    ))
                })?;
                (n, Some(v))
            }
            None => (s, None),
        };
        registry::validate_name(name)?;
        Ok(Self::Registry {
            name: name.to_string(),
            version,
        })
    }
}
