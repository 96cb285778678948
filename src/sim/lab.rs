//! A session in the virtual lab with a print job: print and photograph it as
//! `skincal simulate print-photo` would, and measure the photo — the closed
//! loop against the skin photo and the edge spread of an edge test print —
//! placing the print with the lab's own homography (`truth.json`).

use std::path::Path;

use super::photo_files::{print_and_photograph_job, print_photo_files, read_photo_truth};
use super::print_photo::{PrintPhotoOptions, SimError};
use super::printer::PrinterDefects;
use crate::capture::CaptureError;
use crate::capture::edge::EdgeSpread;
use crate::capture::photo_set::load_photo_set;
use crate::chart::{ChartError, Manifest};
use crate::closed_loop::{
    ClosedLoopError, ComparedPrint, Original, compare_print, measure_edge, reflectance,
};
use crate::format::FormatError;
use crate::io::{IoError, write_all_atomic};
use crate::pigment::PigmentBasis;

/// Why a lab session failed.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Capture(#[from] CaptureError),
    #[error(transparent)]
    Format(#[from] FormatError),
    #[error(transparent)]
    Chart(#[from] ChartError),
    #[error(transparent)]
    ClosedLoop(#[from] ClosedLoopError),
    #[error(transparent)]
    Io(#[from] IoError),
}

/// The camera's frame for mockups and samples, pixels.
const PRINT_PHOTO_SIZE: (usize, usize) = (1600, 1200);

/// How the demo and the study photograph a mockup or a sample: 1600 × 1200,
/// rotated 3°, filling 90 % of the frame (`--camera-size 1600x1200
/// --rotation 3 --fill 0.9`).
pub fn mockup_photo_options(seed: u64) -> PrintPhotoOptions {
    let mut options = PrintPhotoOptions {
        seed,
        ..Default::default()
    };
    (options.camera.width, options.camera.height) = PRINT_PHOTO_SIZE;
    options.placement.rotation_deg = 3.0;
    options.placement.fill = 0.9;
    options
}

/// How the study photographs an edge test print: 1600 × 1200, at
/// `simulate print-photo`'s default rotation (7°), filling 90 %, without the
/// printer's defects (`--camera-size 1600x1200 --fill 0.9 --no-defects`).
pub fn edge_photo_options(seed: u64) -> PrintPhotoOptions {
    let mut options = mockup_photo_options(seed);
    options.placement.rotation_deg = super::camera::Placement::default().rotation_deg;
    options.printer.defects = PrinterDefects::none();
    options
}

/// Prints and photographs the job `print_dir/manifest.json` into `photo_dir`
/// (the files `simulate print-photo` writes).
pub fn photograph_job(
    print_dir: &Path,
    photo_dir: &Path,
    options: &PrintPhotoOptions,
) -> Result<(), LabError> {
    let (_, photo) = print_and_photograph_job(&print_dir.join("manifest.json"), options)?;
    write_all_atomic(&print_photo_files(
        photo_dir,
        &photo,
        options.camera.exposure,
    )?)?;
    Ok(())
}

/// Compares the lab's photo (in `photo_dir`) of the print job in
/// `print_dir` with `original`.
pub fn compare_photographed(
    print_dir: &Path,
    photo_dir: &Path,
    original: &Original,
    basis: &PigmentBasis,
) -> Result<ComparedPrint, LabError> {
    let (image, radiometry) = load_photo_set(photo_dir, "chart.tiff", "print photo")?;
    let truth = read_photo_truth(&photo_dir.join("truth.json"))?;
    let chart = Manifest::read(&print_dir.join("manifest.json"))?.chart;
    Ok(compare_print(
        original,
        &image,
        &radiometry,
        basis,
        [chart.width_mm, chart.height_mm],
        |x, y| truth.homography.apply(x, y),
    )?)
}

/// The edge spread of the lab's photo (in `photo_dir`) of the edge test
/// print in `print_dir`.
pub fn measure_edge_photo(
    print_dir: &Path,
    photo_dir: &Path,
) -> Result<Option<EdgeSpread>, LabError> {
    let (image, radiometry) = load_photo_set(photo_dir, "chart.tiff", "edge photo")?;
    let rgb = reflectance(&image, &radiometry)?;
    let truth = read_photo_truth(&photo_dir.join("truth.json"))?;
    let chart = Manifest::read(&print_dir.join("manifest.json"))?.chart;
    Ok(measure_edge(
        &rgb,
        image.width,
        image.height,
        [chart.width_mm, chart.height_mm],
        |x, y| truth.homography.apply(x, y),
    ))
}
