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
    AppearanceSettings, ClosedLoopError, ComparisonFile, JobComparison, Original, compare_job,
    measure_edge, reflectance,
};
use crate::format::FormatError;
use crate::io::{IoError, write_all_atomic};
use crate::study::clear::{ObjectiveMeasures, SampleKind, StudySample};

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
    /// A file that is not of the job or photo it was given with.
    #[error("'{path}': {reason}")]
    Unrelated {
        /// The file.
        path: std::path::PathBuf,
        /// Whose it is not, and what to run.
        reason: String,
    },
}

/// How the virtual lab's camera photographs a print job: its frame, its
/// sensor and where the print lands in the frame, as `skincal simulate
/// print-photo` takes them ([`PrintCamera::frame_flags`],
/// [`PrintCamera::rotation_flags`]) and as
/// [`PrintPhotoOptions`] ([`PrintCamera::options`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrintCamera {
    /// The frame, pixels (width, height).
    pub size: (usize, usize),
    /// The 14-bit studio sensor (`--sensor studio`) instead of the 12-bit
    /// industrial one.
    pub studio_sensor: bool,
    /// The print's longer side as a fraction of the frame's shorter side.
    pub fill: f64,
    /// Rotation of the print in the frame, degrees.
    pub rotation_deg: f64,
}

/// How the demo photographs its mockups: 2400 × 1800, the studio sensor the
/// skin photo is taken with (with the 12-bit industrial one at 1600 × 1200
/// the metric's own floor was 2.2 % of the maps' range, above the 1 % the
/// comparison needs), 90 % of the frame, rotated 3°.
pub const MOCKUP_CAMERA: PrintCamera = PrintCamera {
    size: (2400, 1800),
    studio_sensor: true,
    fill: 0.9,
    rotation_deg: 3.0,
};

/// The metric's floor: the same print photographed a second time, rotated
/// this much instead of [`MOCKUP_CAMERA`]'s 3°, with the camera noise of
/// [`floor_photo_seed`].
pub const FLOOR_ROTATION_DEG: f64 = -2.0;

/// The camera-noise seed of the floor's second photo of a print made with
/// `seed` (the print's defects keep `seed`: the same physical print).
pub fn floor_photo_seed(seed: u64) -> u64 {
    seed.wrapping_add(1)
}

/// How the study photographs a sample: 1600 × 1200, the industrial
/// sensor, 90 % of the frame, rotated 3° (`--camera-size 1600x1200
/// --rotation 3 --fill 0.9`).
pub const SAMPLE_CAMERA: PrintCamera = PrintCamera {
    size: (1600, 1200),
    studio_sensor: false,
    ..MOCKUP_CAMERA
};

impl PrintCamera {
    /// The `simulate print-photo` flags of this camera's frame and sensor:
    /// `--camera-size WxH`, `--sensor studio` (when studio), `--fill F`.
    pub fn frame_flags(&self) -> Vec<String> {
        let mut flags = vec![
            "--camera-size".to_string(),
            format!("{}x{}", self.size.0, self.size.1),
        ];
        if self.studio_sensor {
            flags.extend(["--sensor".to_string(), "studio".to_string()]);
        }
        flags.extend(["--fill".to_string(), self.fill.to_string()]);
        flags
    }

    /// The `simulate print-photo` flag of the print's rotation, `--rotation R`.
    pub fn rotation_flags(&self) -> [String; 2] {
        ["--rotation".to_string(), self.rotation_deg.to_string()]
    }

    /// The options `simulate print-photo` builds from this camera's flags
    /// and `--seed seed`.
    pub fn options(&self, seed: u64) -> PrintPhotoOptions {
        let mut options = PrintPhotoOptions {
            seed,
            ..Default::default()
        };
        (options.camera.width, options.camera.height) = self.size;
        if self.studio_sensor {
            options.camera.noise = super::noise::SensorNoise::studio_14bit();
        }
        options.placement.rotation_deg = self.rotation_deg;
        options.placement.fill = self.fill;
        options
    }
}

/// How the study photographs a sample ([`SAMPLE_CAMERA`]).
pub fn mockup_photo_options(seed: u64) -> PrintPhotoOptions {
    SAMPLE_CAMERA.options(seed)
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
        crate::closed_loop::Gamut::Judge,
    )?;
    let error = registration_error(
        photo_dir,
        &compared.registration.homography,
        &compared.placement,
    )?;
    Ok((compared, error))
}

/// The error of a registration of the lab's photo in `photo_dir`: the
/// largest distance, photo pixels, between where `found` (job millimetres
/// to photo pixels, what the job's marks gave) and the lab's truth
/// (`truth.json`) put the image at `placement` (see [`registration_error_px`]).
pub fn registration_error(
    photo_dir: &Path,
    found: &PlaneHomography,
    placement: &ImagePlacement,
) -> Result<f64, LabError> {
    let truth = read_photo_truth(&photo_dir.join("truth.json"))?;
    Ok(registration_error_px(
        |x, y| truth.homography.apply(x, y),
        found,
        placement,
    ))
}

/// What `skincal compare` wrote into `compare_dir` (`comparison.json`) for
/// the lab's photo in `photo_dir`, and the error of its registration
/// against the lab's truth ([`registration_error`]).
pub fn read_comparison(
    compare_dir: &Path,
    photo_dir: &Path,
) -> Result<(ComparisonFile, f64), LabError> {
    let file = ComparisonFile::read(&compare_dir.join("comparison.json"))?;
    let error = registration_error(
        photo_dir,
        &file.registration.homography,
        &file.print.image_mm,
    )?;
    Ok((file, error))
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

/// Prints and photographs every sample written under `study_dir` (and a
/// two-layer sample's edge print) with the virtual lab (photos beside
/// them, `samples/<id>-photo`, `samples/<id>-edge-photo`, camera seed
/// `seed`) and measures it: the closed loop against `original`, and the
/// edge spread.
pub fn measure_samples(
    study_dir: &Path,
    samples: &[StudySample],
    original: &Original,
    seed: u64,
    progress: &dyn Fn(&str, u64, u64),
) -> Result<Vec<ObjectiveMeasures>, LabError> {
    let root = study_dir.join("samples");
    let mut out = Vec::new();
    for (i, sample) in samples.iter().enumerate() {
        progress(
            &format!("printing and photographing sample {}", sample.id),
            i as u64,
            samples.len() as u64,
        );
        let (print, photo) = (
            root.join(&sample.id),
            root.join(format!("{}-photo", sample.id)),
        );
        photograph_job(&print, &photo, &mockup_photo_options(seed))?;
        let (compared, _) = compare_photographed(&print, &photo, original)?;
        let edge_spread = match sample.kind {
            SampleKind::TwoLayer => {
                let edge = print.join("edge");
                let edge_photo = root.join(format!("{}-edge-photo", sample.id));
                photograph_job(&edge, &edge_photo, &edge_photo_options(seed))?;
                measure_edge_photo(&edge, &edge_photo)?
            }
            SampleKind::Conventional => None,
        };
        out.push(ObjectiveMeasures {
            sample: sample.id.clone(),
            closed_loop: compared.compared.comparison,
            edge_spread,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_print_camera_states_its_flags_and_options_alike() {
        let flags = MOCKUP_CAMERA.frame_flags();
        assert_eq!(
            flags,
            [
                "--camera-size",
                "2400x1800",
                "--sensor",
                "studio",
                "--fill",
                "0.9"
            ]
        );
        assert_eq!(MOCKUP_CAMERA.rotation_flags(), ["--rotation", "3"]);
        let floor = PrintCamera {
            rotation_deg: FLOOR_ROTATION_DEG,
            ..MOCKUP_CAMERA
        };
        assert_eq!(floor.rotation_flags(), ["--rotation", "-2"]);
        let o = MOCKUP_CAMERA.options(7);
        assert_eq!((o.camera.width, o.camera.height, o.seed), (2400, 1800, 7));
        assert_eq!(o.camera.noise.bits, 14);
        assert_eq!((o.placement.fill, o.placement.rotation_deg), (0.9, 3.0));
        let sample = mockup_photo_options(1);
        assert_eq!((sample.camera.width, sample.camera.height), (1600, 1200));
        assert_eq!(sample.camera.noise.bits, 12);
        assert_eq!(
            SAMPLE_CAMERA.frame_flags(),
            ["--camera-size", "1600x1200", "--fill", "0.9"]
        );
    }
}
