//! The closed loop's judge held against colorimetric truth.
//!
//! `skincal compare` sees the skin and the print through the camera's
//! sensitivities and its characterisation, not through the eye's: a print
//! can match the skin for the camera and not for a person (metamerism). The
//! lab knows both spectra. For each of compare's verification regions (the
//! 6 × 4 grid of `comparison.json`), this takes the print's mean spectral
//! reflectance over the region's footprint on the plate (the print exactly
//! as `simulate print-photo` printed it: same printer, stack, defects and
//! seed, from the photo's `truth.json`) and the skin's mean shading-free
//! spectral reflectance over the same pixels (from the skin's truth maps and
//! model), and computes their CIEDE2000 under D50, D65 and illuminant A
//! (2° observer), beside compare's camera-based figure for the region.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::lab::LabError;
use super::photo_files::{SKIN_TRUTH, read_photo_truth};
use super::print_photo::{Sheet, print_reflectance, read_manifest, read_planes};
use super::skin::SkinMaps;
use super::skin_fit::lab_d50;
use super::skin_model::SkinModel;
use super::skin_render::skin_region_spectra;
use super::spectral::{BANDS, Spectrum};
use crate::capture::image_file::load_map;
use crate::closed_loop::ComparisonFile;
use crate::color::appearance::delta_e00;
use crate::color::colorimetry::{D50, D65, illuminant_a, lab_under};

/// Largest difference between the camera's region mean ΔE00 and the
/// spectral one (D50) for which the judge is called within its error.
pub const JUDGE_TOLERANCE: f64 = 0.5;

/// `spectral.json`'s format, for [`crate::format`]'s check.
pub const SPECTRAL_JUDGEMENT: crate::format::FileFormat = crate::format::FileFormat {
    name: "skincal.spectral-judgement",
    version: "1.0.0",
    file: "spectral.json",
    written_by: "`skincal simulate judge`",
};

/// One region's spectra and differences.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RegionSpectra {
    /// The region's label in `comparison.json` (`A1` top left).
    pub label: String,
    /// The skin's mean shading-free reflectance over the region, 400..700 nm.
    pub skin: Spectrum,
    /// The print's mean reflectance over the region's footprint.
    pub print: Spectrum,
    /// CIEDE2000 between them under D50.
    pub delta_e00_d50: f64,
    /// Under D65.
    pub delta_e00_d65: f64,
    /// Under illuminant A.
    pub delta_e00_a: f64,
    /// Compare's camera-based CIEDE2000 of the region.
    pub camera_delta_e00: f64,
    /// CIEDE2000 between compare's reading of the skin (camera, D50) and the
    /// skin's spectral CIELAB (D50).
    pub camera_skin_error: f64,
    /// The same for the print.
    pub camera_print_error: f64,
}

/// The regions' spectral differences beside the camera's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SpectralJudgement {
    /// Always `skincal.spectral-judgement`.
    pub format: String,
    /// Semver.
    pub schema_version: String,
    /// The regions.
    pub regions: Vec<RegionSpectra>,
    /// Mean over the regions: spectral CIEDE2000 under D50.
    pub mean_d50: f64,
    /// Under D65.
    pub mean_d65: f64,
    /// Under A.
    pub mean_a: f64,
    /// Compare's camera-based region mean.
    pub camera_mean: f64,
    /// `camera_mean - mean_d50`: the judge's own error on this print.
    pub judge_error: f64,
    /// Mean over the regions of [`RegionSpectra::camera_skin_error`]: how
    /// far the camera reads the skin from its spectra.
    pub camera_skin_error: f64,
    /// Mean of [`RegionSpectra::camera_print_error`].
    pub camera_print_error: f64,
}

impl crate::format::SelfCheck for SpectralJudgement {
    /// Every ΔE00 finite and ≥ 0, at least one region, and the means the
    /// regions' means (within rounding).
    fn self_check(&self) -> Result<(), String> {
        if self.regions.is_empty() {
            return Err("regions is empty".into());
        }
        let fields = |r: &RegionSpectra| {
            [
                r.delta_e00_d50,
                r.delta_e00_d65,
                r.delta_e00_a,
                r.camera_delta_e00,
                r.camera_skin_error,
                r.camera_print_error,
            ]
        };
        if let Some(r) = self
            .regions
            .iter()
            .find(|r| fields(r).iter().any(|v| !(v.is_finite() && *v >= 0.0)))
        {
            return Err(format!(
                "region {}: a CIEDE2000 that is not a finite number >= 0",
                crate::format::clip_to(&r.label, 20)
            ));
        }
        let mean = |k: usize| {
            self.regions.iter().map(|r| fields(r)[k]).sum::<f64>() / self.regions.len() as f64
        };
        let stated = [
            ("mean_d50", self.mean_d50, mean(0)),
            ("mean_d65", self.mean_d65, mean(1)),
            ("mean_a", self.mean_a, mean(2)),
            ("camera_mean", self.camera_mean, mean(3)),
            ("camera_skin_error", self.camera_skin_error, mean(4)),
            ("camera_print_error", self.camera_print_error, mean(5)),
            ("judge_error", self.judge_error, mean(3) - mean(0)),
        ];
        for (name, value, from_regions) in stated {
            let agrees = (value - from_regions).abs() <= 1e-9 * (1.0 + from_regions.abs());
            if !agrees {
                return Err(format!(
                    "{name} is {value}, but its regions give {from_regions}"
                ));
            }
        }
        Ok(())
    }
}

impl SpectralJudgement {
    /// Reads and checks a `spectral.json`.
    pub fn read(path: &Path) -> Result<Self, crate::format::FormatError> {
        let judged: Self = SPECTRAL_JUDGEMENT.read_json(path)?;
        SPECTRAL_JUDGEMENT.self_check(path, judged)
    }

    /// Whether the camera-based figure is within [`JUDGE_TOLERANCE`] of the spectral truth.
    pub fn within_tolerance(&self) -> bool {
        self.judge_error.abs() <= JUDGE_TOLERANCE
    }
}

/// The skin truth's parts this needs.
#[derive(Deserialize)]
struct SkinTruth {
    model: SkinModel,
    mm_per_pixel: f64,
}

/// Judges the print of `job` (its manifest), photographed into
/// `photo_dir` by `simulate print-photo` and compared into `comparison`,
/// against the skin of `skin_dir` (`simulate skin`'s output).
pub fn judge(
    job: &Path,
    photo_dir: &Path,
    skin_dir: &Path,
    comparison: &Path,
) -> Result<SpectralJudgement, LabError> {
    let manifest = read_manifest(job)?;
    let planes = read_planes(&manifest, job.parent().unwrap_or(Path::new("")))?;
    let options = read_photo_truth(&photo_dir.join("truth.json"))?.settings;
    let file = ComparisonFile::read(comparison)?;
    // The comparison must be of this job, this photo and this skin photo:
    // compare recorded each by its SHA-256.
    for (role, path) in [
        ("job", job.to_path_buf()),
        ("photo", photo_dir.join("chart.tiff")),
        ("original", skin_dir.join("skin.tiff")),
    ] {
        let recorded = file.inputs.get(role).map(|i| i.sha256.as_str());
        let actual = crate::io::sha256_file(&path)?;
        if recorded != Some(actual.as_str()) {
            return Err(LabError::Unrelated {
                path: comparison.to_path_buf(),
                reason: format!(
                    "it is not a comparison of {} ({role} SHA-256 {actual}, the comparison records {}): run `skincal compare` on this {role}",
                    path.display(),
                    recorded.unwrap_or("none")
                ),
            });
        }
    }
    let regions = file
        .comparison
        .appearance
        .as_ref()
        .map(|a| a.regions.clone())
        .unwrap_or_default();
    let truth: SkinTruth = SKIN_TRUTH.read_json(&skin_dir.join("truth.json"))?;
    let (w, h, melanin) = load_map(&skin_dir.join("truth-melanin.tiff"), "true melanin map")?;
    let (_, _, hemoglobin) = load_map(
        &skin_dir.join("truth-hemoglobin.tiff"),
        "true hemoglobin map",
    )?;
    let maps = SkinMaps {
        melanin,
        hemoglobin,
        shading: vec![0.0; w * h],
        mm_per_pixel: truth.mm_per_pixel,
        spots: Vec::new(),
    };
    let bounds: Vec<[usize; 4]> = regions.iter().map(|r| r.bounds_px).collect();
    let skin = skin_region_spectra(&maps, w, h, &truth.model, &bounds);
    // The regions' footprints on the plate, mm.
    let place = &file.print.image_mm;
    let [ow, oh] = file.print.original_px;
    let footprint: Vec<[f64; 4]> = bounds
        .iter()
        .map(|b| {
            let x = |px: usize| place.x_mm + place.width_mm * px as f64 / ow.max(1) as f64;
            let y = |px: usize| place.y_mm + place.height_mm * px as f64 / oh.max(1) as f64;
            [x(b[0]), y(b[1]), x(b[2]), y(b[3])]
        })
        .collect();
    let cell = options.printer.cell_mm;
    let (_, rows) = print_reflectance(&Sheet::of(&manifest), &planes, &options, |y, row| {
        let y_mm = (y as f64 + 0.5) * cell;
        footprint
            .iter()
            .map(|f| {
                let mut sum = [0.0f64; BANDS];
                let mut n = 0usize;
                if y_mm >= f[1] && y_mm < f[3] {
                    for (x, spectrum) in row.iter().enumerate() {
                        let x_mm = (x as f64 + 0.5) * cell;
                        if x_mm >= f[0] && x_mm < f[2] {
                            for b in 0..BANDS {
                                sum[b] += spectrum[b];
                            }
                            n += 1;
                        }
                    }
                }
                (sum, n)
            })
            .collect::<Vec<_>>()
    });
    let mut print = vec![([0.0f64; BANDS], 0usize); footprint.len()];
    for row in rows {
        for (acc, (sum, n)) in print.iter_mut().zip(row) {
            for (total, v) in acc.0.iter_mut().zip(sum) {
                *total += v;
            }
            acc.1 += n;
        }
    }
    let a = illuminant_a();
    let differences = |s: &Spectrum, p: &Spectrum, ill: &Spectrum| {
        delta_e00(lab_under(s, ill), lab_under(p, ill))
    };
    let regions: Vec<RegionSpectra> = regions
        .iter()
        .zip(skin)
        .zip(print)
        .map(|((r, skin), (sum, n))| {
            let print = sum.map(|v| v / n.max(1) as f64);
            RegionSpectra {
                label: r.label.clone(),
                delta_e00_d50: differences(&skin, &print, &D50),
                delta_e00_d65: differences(&skin, &print, &D65),
                delta_e00_a: differences(&skin, &print, &a),
                camera_delta_e00: r.delta_e00,
                camera_skin_error: delta_e00(r.reference_lab, lab_d50(&skin)),
                camera_print_error: delta_e00(r.print_lab, lab_d50(&print)),
                skin,
                print,
            }
        })
        .collect();
    let mean = |f: fn(&RegionSpectra) -> f64| {
        regions.iter().map(f).sum::<f64>() / regions.len().max(1) as f64
    };
    let (mean_d50, camera_mean) = (mean(|r| r.delta_e00_d50), mean(|r| r.camera_delta_e00));
    Ok(SpectralJudgement {
        format: SPECTRAL_JUDGEMENT.name.into(),
        schema_version: SPECTRAL_JUDGEMENT.version.into(),
        mean_d65: mean(|r| r.delta_e00_d65),
        mean_a: mean(|r| r.delta_e00_a),
        judge_error: camera_mean - mean_d50,
        camera_skin_error: mean(|r| r.camera_skin_error),
        camera_print_error: mean(|r| r.camera_print_error),
        mean_d50,
        camera_mean,
        regions,
    })
}
