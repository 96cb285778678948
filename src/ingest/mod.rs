//! Ingest: photos of a printed chart become the measurement table. Every
//! photo is flat-fielded, the chart is found in it (or placed by four
//! corners given by hand), every patch is read and separated into pigments,
//! the photos are merged per patch, and the table (Parquet, CSV, CGATS), the
//! ingest record (`ingest.json`) and an overlay for people are made.
//!
//! Orchestrates [`crate::capture`], [`crate::pigment`] and [`crate::table`];
//! reads no files itself except to hash them.

pub mod record;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::capture::homography::PlaneHomography;
use crate::capture::overlay::render_overlay;
use crate::capture::patches::{
    MergedReading, PatchFlags, ReadOptions, merge_readings, read_patches,
};
use crate::capture::radiometry::densities;
use crate::capture::registration::{Registration, luminance, register};
use crate::capture::{CaptureError, Radiometry, RgbImage};
use crate::chart::Manifest;
use crate::io::{IoError, OutputFile};
use crate::pigment::{DensitySource, PigmentBasis};
use crate::table::{
    TableError, measurements_frame, to_csv, to_parquet, write_layer_ti3, write_ti3,
};

pub use record::{
    INGEST, INGEST_FORMAT, INGEST_SCHEMA_VERSION, IngestProvenance, IngestRecord, InputFile,
    PhotoRecord, RadiometryRecord, table_seal,
};

/// Why ingest failed.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// A photo or reference could not be used.
    #[error(transparent)]
    Capture(#[from] CaptureError),
    /// An input could not be hashed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The chart was not found in a photo.
    #[error("{photo}: {reason}")]
    Registration { photo: String, reason: String },
    /// A photo of another chart, or one whose identity code cannot be read.
    #[error("{photo}: {reason}")]
    Identity { photo: String, reason: String },
    /// `--corners` that do not make a registration.
    #[error("{0}")]
    Corners(String),
    /// The table could not be made.
    #[error(transparent)]
    Table(#[from] TableError),
}

impl IngestError {
    /// True when the user can fix it (everything but the table's encoding).
    pub fn is_user_error(&self) -> bool {
        match self {
            IngestError::Capture(e) => e.is_user_error(),
            IngestError::Table(_) => false,
            _ => true,
        }
    }
}

/// One photo of the chart, loaded, with the path it came from.
pub struct ChartPhoto {
    pub path: PathBuf,
    pub image: RgbImage,
}

/// What ingest reads.
pub struct IngestInputs<'a> {
    /// The chart's manifest and its path.
    pub manifest: &'a Manifest,
    pub manifest_path: &'a Path,
    /// The basis every patch is separated with, and its path.
    pub basis: &'a PigmentBasis,
    pub basis_path: &'a Path,
    /// The references, shared by every photo, and how they were read.
    pub radiometry: &'a Radiometry,
    pub radiometry_record: RadiometryRecord,
    /// The white-reference and dark-frame files, when used (hashed into the record).
    pub white_path: Option<&'a Path>,
    pub dark_path: Option<&'a Path>,
    /// How camera RGB becomes XYZ in the per-layer ArgyllCMS files, and the
    /// camera characterisation file it came from (hashed into the record).
    pub colorimetry: &'a crate::color::camera_model::CameraColorimetry,
    pub camera_path: Option<&'a Path>,
    /// Photo pixel centres of the top-left, top-right, bottom-right and
    /// bottom-left corner fiducials, instead of finding them.
    pub corners: Option<[[f64; 2]; 4]>,
    pub options: ReadOptions,
}

/// What ingest made: the readings, the record and the files to write.
pub struct Ingested {
    /// Per patch, in manifest order, merged over the photos.
    pub merged: Vec<MergedReading>,
    /// `ingest.json`.
    pub record: IngestRecord,
    /// `measurements.{parquet,csv,ti3}`, `measurements-{melanin,hemoglobin}.ti3`, `ingest.json`, `overlay.png` (names only).
    pub files: Vec<(String, Vec<u8>)>,
}

impl Ingested {
    /// Patches with any flag raised.
    pub fn flagged(&self) -> usize {
        self.merged.iter().filter(|m| m.reading.flags.any()).count()
    }

    /// The files placed in `dir`.
    pub fn files_in(self, dir: &Path) -> Vec<OutputFile> {
        self.files
            .into_iter()
            .map(|(n, b)| (dir.join(n), b))
            .collect()
    }
}

/// Reads every photo of the chart. `step` is told what is being done.
pub fn ingest(
    inputs: &IngestInputs<'_>,
    photos: &[ChartPhoto],
    step: &dyn Fn(&str),
) -> Result<Ingested, IngestError> {
    let manifest = inputs.manifest;
    let mut per_photo = Vec::new();
    let mut photo_records = Vec::new();
    let mut overlay = None;
    for photo in photos {
        let (image, name) = (&photo.image, photo.path.display().to_string());
        step(&format!("flat-fielding {name}"));
        let dens = densities(image, inputs.radiometry)?;
        step(&format!("finding the chart in {name}"));
        let lum = luminance(&dens, image.width);
        let registration = match inputs.corners {
            Some(c) => manual_registration(manifest, c)?,
            None => {
                register(&lum, image.width, image.height, &manifest.fiducials).map_err(|e| {
                    IngestError::Registration {
                        photo: name.clone(),
                        reason: format!(
                            "{e} (if the marks are in the photo, give the corners by hand with --corners)"
                        ),
                    }
                })?
            }
        };
        step(&format!("reading the chart's identity code in {name}"));
        let identity = match &manifest.identity {
            Some(mark) => Some(
                crate::capture::identity::confirm(
                    &lum,
                    [image.width, image.height],
                    &registration.homography,
                    mark,
                )
                .map_err(|e| IngestError::Identity {
                    photo: name.clone(),
                    reason: e.to_string(),
                })?,
            ),
            None => None,
        };
        step(&format!("reading {} patches", manifest.patches.len()));
        let readings = read_patches(
            &dens,
            image.width,
            image.height,
            &registration.homography,
            &manifest.patches,
            inputs.basis,
            &inputs.options,
        );
        photo_records.push(PhotoRecord {
            path: name,
            sha256: crate::io::sha256_file(&photo.path)?,
            width: image.width,
            height: image.height,
            homography: registration.homography,
            fiducial_centres_px: registration.fiducial_centres_px.clone(),
            fiducial_residuals_px: registration.residuals_px.clone(),
            identity,
        });
        if overlay.is_none() {
            let w = image.width;
            overlay = Some(render_overlay(
                w,
                image.height,
                |x, y| dens.density(y * w + x).map(|d| (-d).exp()),
                &registration.fiducial_centres_px,
                &readings,
            )?);
        }
        per_photo.push(readings);
    }
    let merged = merge_readings(&per_photo);
    let mut warnings = warnings(&merged, &photo_records);
    if manifest.identity.is_none() {
        warnings.push(NO_IDENTITY_WARNING.into());
    }
    let mut record = IngestRecord {
        format: INGEST_FORMAT.into(),
        schema_version: INGEST_SCHEMA_VERSION.into(),
        created: crate::io::utc_timestamp(),
        producer: format!("skincal {}", env!("CARGO_PKG_VERSION")),
        inputs: input_files(inputs)?,
        radiometry: inputs.radiometry_record.clone(),
        photos: photo_records,
        read_options: inputs.options.clone(),
        patches: merged.len(),
        flag_counts: flag_counts(&merged),
        warnings,
        basis: *inputs.basis,
        outputs: Vec::new(),
    };
    let mut df = measurements_frame(&manifest.patches, &merged)?;
    let mut files = vec![
        ("measurements.parquet".to_string(), to_parquet(&mut df)?),
        ("measurements.csv".to_string(), to_csv(&mut df)?),
        (
            "measurements.ti3".to_string(),
            write_ti3(
                &manifest.patches,
                &merged,
                &record.producer,
                &record.created,
            )
            .into_bytes(),
        ),
    ];
    for layer in ["melanin", "hemoglobin"] {
        files.push((
            format!("measurements-{layer}.ti3"),
            write_layer_ti3(
                &manifest.patches,
                &merged,
                layer,
                inputs.colorimetry,
                &record.producer,
                &record.created,
            )
            .into_bytes(),
        ));
    }
    files.push(("overlay.png".to_string(), overlay.unwrap_or_default()));
    // The seal: every file's SHA-256, from the bytes about to be written.
    record.outputs = files
        .iter()
        .map(|(name, bytes)| InputFile {
            path: name.clone(),
            sha256: crate::io::sha256_hex(bytes),
        })
        .collect();
    files.push(("ingest.json".to_string(), record.to_json().into_bytes()));
    Ok(Ingested {
        merged,
        record,
        files,
    })
}

/// The record's inputs: the target, the basis and the references, hashed.
fn input_files(inputs: &IngestInputs<'_>) -> Result<BTreeMap<String, InputFile>, IoError> {
    let mut files = BTreeMap::new();
    for (role, path) in [
        ("target", Some(inputs.manifest_path)),
        ("basis", Some(inputs.basis_path)),
        ("white", inputs.white_path),
        ("dark", inputs.dark_path),
        ("camera", inputs.camera_path),
    ] {
        if let Some(p) = path {
            files.insert(role.to_string(), InputFile::hashed(p)?);
        }
    }
    Ok(files)
}

/// Flag name → patches that raise it.
fn flag_counts(merged: &[MergedReading]) -> BTreeMap<String, usize> {
    let count =
        |f: &dyn Fn(&PatchFlags) -> bool| merged.iter().filter(|m| f(&m.reading.flags)).count();
    BTreeMap::from([
        ("nonuniform".to_string(), count(&|f| f.nonuniform)),
        ("clipped".to_string(), count(&|f| f.clipped)),
        ("dark".to_string(), count(&|f| f.dark)),
        ("outlier".to_string(), count(&|f| f.outlier)),
        ("missing".to_string(), count(&|f| f.missing)),
    ])
}

/// The warning of a chart whose manifest prints no identity code.
pub const NO_IDENTITY_WARNING: &str = "the chart's manifest carries no identity code (made before manifest 1.3.0): the photos could not be confirmed to be of this chart";

/// What a person should look at: many flagged patches, a poor registration.
fn warnings(merged: &[MergedReading], photos: &[PhotoRecord]) -> Vec<String> {
    let mut warnings = Vec::new();
    let flagged = merged.iter().filter(|m| m.reading.flags.any()).count();
    if flagged * 10 > merged.len() {
        warnings.push(format!(
            "{flagged} of {} patches are flagged: look at overlay.png",
            merged.len()
        ));
    }
    for p in photos {
        let worst = p.worst_residual_px();
        if worst > 1.0 {
            warnings.push(format!(
                "{}: a fiducial residual of {worst:.2} px: check the registration in overlay.png",
                p.path
            ));
        }
    }
    warnings
}

/// A registration from the four corner fiducial centres given by hand.
pub fn manual_registration(
    manifest: &Manifest,
    corners: [[f64; 2]; 4],
) -> Result<Registration, IngestError> {
    let order = ["top-left", "top-right", "bottom-right", "bottom-left"];
    let plane: Vec<[f64; 2]> = order
        .iter()
        .map(|name| {
            manifest
                .fiducials
                .iter()
                .find(|f| f.name == *name)
                .map(|f| [f.x_mm + f.size_mm / 2.0, f.y_mm + f.size_mm / 2.0])
                .ok_or_else(|| {
                    IngestError::Corners(format!("chart spec: the manifest has no {name} fiducial"))
                })
        })
        .collect::<Result<_, _>>()?;
    let homography = PlaneHomography::fit(&plane, &corners).ok_or_else(|| {
        IngestError::Corners(
            "--corners: the four points are degenerate (repeated or collinear)".into(),
        )
    })?;
    let residuals = homography.residuals(&plane, &corners);
    Ok(Registration {
        homography,
        fiducial_centres_px: corners.to_vec(),
        residuals_px: residuals,
    })
}
