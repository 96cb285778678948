//! `skincal refine`: a calibration's next version from a photographed print
//! of it. The comparison (`comparison.json` of `skincal compare`) is made
//! again from the files it recorded — each checked against its SHA-256, the
//! figures checked against the recorded ones — for the per-pixel maps it
//! summarised; the print's response to its targets is fitted on them and
//! inverted ([`super::response`]), and the damped shift is added to the
//! calibration ([`crate::calibration::refinement`]), whose table is baked
//! again through it.
//!
//! Refused, naming what does not match: a comparison against a second
//! photo (the metric's floor), one whose photo was not confirmed to be of
//! the job (no identity code) or whose registration is not trusted, files
//! that changed since, a job printed with another calibration (or another
//! version, or another stack of it).

use std::path::{Path, PathBuf};

use crate::calibration::baked::BakedTable;
use crate::calibration::refinement::{RefinedFrom, Refinement};
use crate::calibration::{Calibration, CalibrationError};
use crate::capture::characterisation::CameraFile;
use crate::capture::{CaptureError, Radiometry, RgbImage, load_rgb};
use crate::chart::manifest::OriginalPhoto;
use crate::chart::{ChartError, Manifest};
use crate::color::camera_model::CameraColorimetry;
use crate::format::FormatError;
use crate::io::{InputFile, IoError};
use crate::render::SOFT_KNEE_SHARE;

use super::comparison::AGAINST_ORIGINAL;
use super::job::{JobComparison, compare_job};
use super::original::{OriginalFiles, load_original, original_radiometry};
use super::photo::{ClosedLoopError, Original};
use super::response::Response;
use super::{AppearanceSettings, ComparisonFile, OriginalError, VIEWING_DISTANCE_MM};

/// Share of the measured correction a refinement applies by default.
pub const DEFAULT_DAMPING: f64 = 0.7;

/// The largest mark residual, photo pixels, of a registration a refinement
/// trusts: beyond it a pixel of the print is not where the comparison
/// looked, and the per-pixel response would mix neighbours.
pub const MAX_REGISTRATION_RESIDUAL_PX: f64 = 1.0;

/// Relative difference allowed between a recorded figure and the one the
/// comparison made again gives (the same code on the same files; only the
/// summation order of parallel sums may differ).
const SAME_FIGURE: f64 = 1e-6;

/// Why a calibration cannot be refined from a comparison.
#[derive(Debug, thiserror::Error)]
pub enum RefineError {
    /// The comparison, its files or the calibration do not fit together.
    #[error("{0}")]
    Mismatch(String),
    #[error(transparent)]
    Format(#[from] FormatError),
    #[error(transparent)]
    Chart(#[from] ChartError),
    #[error(transparent)]
    Original(#[from] OriginalError),
    #[error(transparent)]
    ClosedLoop(#[from] ClosedLoopError),
    #[error(transparent)]
    Capture(#[from] CaptureError),
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    #[error(transparent)]
    Io(#[from] IoError),
}

impl RefineError {
    /// True when the user can fix it (the inputs), false for an internal fault.
    pub fn is_user_error(&self) -> bool {
        match self {
            RefineError::Mismatch(_)
            | RefineError::Format(_)
            | RefineError::Calibration(_)
            | RefineError::Io(_) => true,
            RefineError::Chart(e) => e.is_user_error(),
            RefineError::Original(e) => e.is_user_error(),
            RefineError::ClosedLoop(e) => e.is_user_error(),
            RefineError::Capture(e) => e.is_user_error(),
        }
    }
}

fn mismatch(m: impl Into<String>) -> RefineError {
    RefineError::Mismatch(m.into())
}

/// A comparison made again from its files.
pub struct Reopened {
    /// The file as read.
    pub file: ComparisonFile,
    /// It, hashed.
    pub comparison: InputFile,
    /// The print job it compared.
    pub manifest: Manifest,
    /// The skin photo, as the comparison saw it.
    pub original: Original,
    /// The comparison, per pixel.
    pub compared: JobComparison,
}

/// The recorded file of `role`, still there with its SHA-256.
fn recorded(file: &InputFile, role: &str) -> Result<PathBuf, RefineError> {
    let path = PathBuf::from(&file.path);
    if !path.is_file() {
        return Err(mismatch(format!(
            "the comparison's {role} {} is missing: refine where compare ran, with its files in place",
            file.path
        )));
    }
    if crate::io::sha256_file(&path)? != file.sha256 {
        return Err(mismatch(format!(
            "the comparison's {role} {} has changed since compare read it (SHA-256 differs): compare the print again",
            file.path
        )));
    }
    Ok(path)
}

/// The photo of the print as `reading` records it: the image and its radiometry.
fn load_photo(reading: &OriginalPhoto) -> Result<(RgbImage, Radiometry), RefineError> {
    let path = recorded(&reading.photo, "photo")?;
    let frame = |f: &Option<InputFile>, role| f.as_ref().map(|f| recorded(f, role)).transpose();
    let files = OriginalFiles {
        photo: path.clone(),
        white: frame(&reading.white, "white reference")?,
        dark: frame(&reading.dark, "dark frame")?,
    };
    let image = load_rgb(&path, "photo of the print")?;
    let radiometry = original_radiometry(Some(reading), &files, &image)?;
    Ok((image, radiometry))
}

/// Reads `comparison.json` at `path`, checks that it can be refined from,
/// and makes the comparison again from the files it recorded.
pub fn reopen(path: &Path) -> Result<Reopened, RefineError> {
    let file = ComparisonFile::read(path)?;
    let comparison = InputFile::hashed(path)?;
    if file.against != AGAINST_ORIGINAL {
        return Err(mismatch(format!(
            "{} compares the print with another photo of it ({}), which measures the metric's floor: refine from a comparison with the original skin photo",
            path.display(),
            file.against
        )));
    }
    let r = &file.registration;
    if r.identity.is_none() {
        return Err(mismatch(format!(
            "{}: the photo was not confirmed to be of the job (the job prints no identity code): render the mockup again and compare a photo of it",
            path.display()
        )));
    }
    if r.max_residual_px > MAX_REGISTRATION_RESIDUAL_PX {
        return Err(mismatch(format!(
            "{}: the registration's largest mark residual is {:.2} px (at most {MAX_REGISTRATION_RESIDUAL_PX} px is trusted): the photo's geometry is off; photograph the print again, flat and in focus",
            path.display(),
            r.max_residual_px
        )));
    }
    let reading = file.photo_reading.as_ref().ok_or_else(|| {
        mismatch(format!(
            "{} was written before comparison schema 1.3.0 and does not record how its photo was read: run `skincal compare` again",
            path.display()
        ))
    })?;
    let input = |role: &str| {
        file.inputs.get(role).ok_or_else(|| {
            mismatch(format!(
                "{} records no {role} file: is it written by `skincal compare`?",
                path.display()
            ))
        })
    };
    let manifest = Manifest::read(&recorded(input("job")?, "print job")?)?;
    let render = manifest
        .render
        .as_ref()
        .ok_or_else(|| mismatch("the comparison's job is a chart, not a print job"))?;
    // The reading's paths are absolute, the inputs' as given: the same
    // file is the same bytes.
    if reading.photo.sha256 != input("photo")?.sha256 {
        return Err(mismatch(format!(
            "{}: its photo_reading and inputs.photo name different files",
            path.display()
        )));
    }
    let (photo, radiometry) = load_photo(reading)?;
    let optional = |role: &str| file.inputs.get(role).map(|f| recorded(f, role)).transpose();
    let overrides = OriginalFiles {
        photo: recorded(input("original")?, "original skin photo")?,
        white: optional("original_white")?,
        dark: optional("original_dark")?,
    };
    let (original, _) = load_original(render.original.as_ref(), &overrides, &manifest.basis)?;
    let colorimetry = match optional("camera")? {
        Some(p) => CameraFile::read(&p)?.colorimetry(),
        None => CameraColorimetry::ApproximateSrgb,
    };
    let viewing_distance_mm = file
        .comparison
        .appearance
        .as_ref()
        .and_then(|a| a.viewing_distance_mm)
        .unwrap_or(VIEWING_DISTANCE_MM);
    let appearance = AppearanceSettings {
        viewing_distance_mm,
        colorimetry,
    };
    // The refinement reads the maps; the gamut floor is not made again.
    let compared = compare_job(
        &manifest,
        &original,
        &photo,
        &radiometry,
        &appearance,
        super::job::Gamut::Skip,
    )?;
    same_figures(&file, &compared, path)?;
    Ok(Reopened {
        file,
        comparison,
        manifest,
        original,
        compared,
    })
}

/// The comparison made again gives the recorded figures.
fn same_figures(
    file: &ComparisonFile,
    compared: &JobComparison,
    path: &Path,
) -> Result<(), RefineError> {
    let (was, is) = (&file.comparison, &compared.compared.comparison);
    let close = |a: f64, b: f64| (a - b).abs() <= SAME_FIGURE * a.abs().max(b.abs()).max(1e-9);
    let mut same = was.maps.pixels == is.maps.pixels
        && close(
            was.maps.melanin.rmse_percent_of_range,
            is.maps.melanin.rmse_percent_of_range,
        )
        && close(
            was.maps.hemoglobin.rmse_percent_of_range,
            is.maps.hemoglobin.rmse_percent_of_range,
        );
    if let (Some(a), Some(b)) = (&was.appearance, &is.appearance) {
        same &= close(a.mean, b.mean);
    }
    if same {
        Ok(())
    } else {
        Err(mismatch(format!(
            "{}: the comparison made again from its files gives melanin RMSE {:.3} %, hemoglobin {:.3} % over {} pixels, not the recorded {:.3} %, {:.3} % over {}: the file was edited, or made by another skincal",
            path.display(),
            is.maps.melanin.rmse_percent_of_range,
            is.maps.hemoglobin.rmse_percent_of_range,
            is.maps.pixels,
            was.maps.melanin.rmse_percent_of_range,
            was.maps.hemoglobin.rmse_percent_of_range,
            was.maps.pixels
        )))
    }
}

/// (target `[c_m, c_h]`, printed `[c_m, c_h, k]`) at every original pixel
/// the comparison's maps compared (outside the rim, finite in both).
fn target_print_pairs(reopened: &Reopened) -> Vec<([f64; 2], [f64; 3])> {
    let (original, print) = (&reopened.original.maps, &reopened.compared.compared.maps);
    let rim = reopened
        .compared
        .compared
        .comparison
        .maps
        .rim_px
        .unwrap_or(0);
    let (w, h) = (original.width, original.height);
    let mut pairs = Vec::new();
    for y in rim..h.saturating_sub(rim) {
        for x in rim..w.saturating_sub(rim) {
            let i = y * w + x;
            let t = [original.melanin[i], original.hemoglobin[i]].map(f64::from);
            let p = [print.melanin[i], print.hemoglobin[i], print.shading[i]].map(f64::from);
            if t.iter().chain(&p).all(|v| v.is_finite()) {
                pairs.push((t, p));
            }
        }
    }
    pairs
}

/// What a refinement measured and did.
#[derive(Clone, Debug)]
pub struct RefineReport {
    /// Pixels compared in all, and those whose targets lay inside the
    /// calibrated range (away from the soft knee), which the response was
    /// fitted on.
    pub compared_pixels: usize,
    pub fitted_pixels: usize,
    /// The pixels' mean target `[c_m, c_h]`, and what the fitted response
    /// prints there, `[c_m, c_h, k]` (a faithful print: the target, k = 0).
    pub centre: [f64; 2],
    pub printed_at_centre: [f64; 3],
    /// `∂ printed / ∂ target` there (rows: melanin, hemoglobin, shading).
    pub gain: [[f64; 2]; 3],
    /// Grid nodes whose correction met the bound.
    pub bounded_nodes: usize,
}

/// `calibration` with the correction measured by `reopened` added (its
/// table baked again through it): the file to publish as its next
/// version. `damping` is the share of the correction applied, (0, 1].
pub fn refine(
    calibration: &Calibration,
    reopened: &Reopened,
    damping: f64,
) -> Result<(Calibration, RefineReport), RefineError> {
    if !(damping > 0.0 && damping <= 1.0) {
        return Err(mismatch(format!("--damping {damping} is not in (0, 1]")));
    }
    let render = reopened
        .manifest
        .render
        .as_ref()
        .expect("checked by reopen");
    if render.calibration_checksum != calibration.checksum {
        return Err(mismatch(format!(
            "the comparison's job was printed with {} (checksum {:.12}…), not with {} ({:.12}…): refine the calibration the job was rendered with",
            render.calibration,
            render.calibration_checksum,
            calibration.id(),
            calibration.checksum
        )));
    }
    let (job, own) = (&reopened.manifest.spec.stack, &calibration.device.stack);
    if [job.n1, job.n2, job.n3] != [own.n1, own.n2, own.n3] {
        return Err(mismatch(format!(
            "the job was printed with clear stack {},{},{}, {}'s first stack is {},{},{}: a refinement holds for the first stack only",
            job.n1,
            job.n2,
            job.n3,
            calibration.id(),
            own.n1,
            own.n2,
            own.n3
        )));
    }
    let pairs = target_print_pairs(reopened);
    let inside = |v: f64, [lo, hi]: [f64; 2]| {
        let knee = SOFT_KNEE_SHARE * (hi - lo);
        v >= lo + knee && v <= hi - knee
    };
    let range = calibration.range;
    let samples: Vec<([f64; 2], [f64; 3])> = pairs
        .iter()
        .copied()
        .filter(|(t, _)| inside(t[0], range.c_m) && inside(t[1], range.c_h))
        .collect();
    let response = Response::fit(&samples).map_err(mismatch)?;
    let (shift, bounded_nodes) = response.correction(&range, damping);
    let figures = &reopened.file.comparison;
    let mut refined = calibration.clone();
    refined.refinements.push(Refinement {
        refines: calibration.id(),
        refines_checksum: calibration.checksum.clone(),
        comparison: reopened.comparison.clone(),
        job: reopened.file.inputs["job"].clone(),
        photo: reopened.file.inputs["photo"].clone(),
        measured: RefinedFrom {
            melanin_rmse_percent: figures.maps.melanin.rmse_percent_of_range,
            hemoglobin_rmse_percent: figures.maps.hemoglobin.rmse_percent_of_range,
            delta_e00_mean: figures.appearance.as_ref().map(|a| a.mean),
        },
        damping,
        pixels: response.pixels,
        response_rms: response.rms,
        shift,
    });
    refined.validate_models()?;
    let baked = &calibration.baked;
    let table = BakedTable::bake(baked.c_m, baked.c_h, |nodes| {
        let p = refined.predict(nodes);
        p.melanin.into_iter().zip(p.hemoglobin).collect()
    });
    refined.baked = table;
    refined.provenance.insert(
        format!("refinement_{}_comparison", refined.refinements.len()),
        reopened.comparison.clone(),
    );
    refined.validate()?;
    Ok((
        refined,
        RefineReport {
            compared_pixels: pairs.len(),
            fitted_pixels: response.pixels,
            centre: response.centre(),
            printed_at_centre: response.at_centre(),
            gain: response.gain_at_centre(),
            bounded_nodes,
        },
    ))
}
