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
use crate::capture::homography::PlaneHomography;
use crate::capture::photo_set::load_photo_set;
use crate::chart::manifest::ImagePlacement;
use crate::chart::{ChartError, Manifest};
use crate::closed_loop::{
    AppearanceSettings, ClosedLoopError, JobComparison, Original, compare_job, measure_edge,
    reflectance,
};
use crate::format::FormatError;
use crate::io::{IoError, write_all_atomic};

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
/// `print_dir` with `original` as `skincal compare` does: registered from
/// the job's own marks. The lab's truth (`truth.json`) only measures the
/// registration: returned beside the comparison is the largest distance,
/// photo pixels, between where the registration and the truth put the
/// image (over a 5 × 5 grid of points spanning it).
pub fn compare_photographed(
    print_dir: &Path,
    photo_dir: &Path,
    original: &Original,
) -> Result<(JobComparison, f64), LabError> {
    let (image, radiometry) = load_photo_set(photo_dir, "chart.tiff", "print photo")?;
    let manifest = Manifest::read(&print_dir.join("manifest.json"))?;
    let compared = compare_job(
        &manifest,
        original,
        &image,
        &radiometry,
        &AppearanceSettings::default(),
    )?;
    let truth = read_photo_truth(&photo_dir.join("truth.json"))?;
    let error = registration_error_px(
        |x, y| truth.homography.apply(x, y),
        &compared.registration.homography,
        &compared.placement,
    );
    Ok((compared, error))
}

/// Largest distance, pixels, between where `truth` and `found` (both job
/// millimetres to photo pixels) put the points of a 5 × 5 grid spanning
/// the image at `placement`.
pub fn registration_error_px(
    truth: impl Fn(f64, f64) -> [f64; 2],
    found: &PlaneHomography,
    placement: &ImagePlacement,
) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..5 {
        for j in 0..5 {
            let x = placement.x_mm + placement.width_mm * i as f64 / 4.0;
            let y = placement.y_mm + placement.height_mm * j as f64 / 4.0;
            let [a, b] = truth(x, y);
            let [c, d] = found.apply([x, y]);
            worst = worst.max((a - c).hypot(b - d));
        }
    }
    worst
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
