//! `skincal ingest`: read photos of a printed chart into a measurement table.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use skincal::capture::load_rgb;
use skincal::capture::patches::{PigmentEstimate, ReadOptions};
use skincal::chart::Manifest;
use skincal::ingest::{ChartPhoto, IngestInputs, RadiometryRecord, ingest};
use skincal::io::write_all_atomic;

use super::Failure;
use super::args::RadiometryArgs;
use super::progress::Ui;
use super::separate::load_basis;

/// Read photos of the printed chart: flat-field, find the chart, read and separate every patch.
///
/// Writes measurements.parquet and measurements.csv (one row per patch:
/// design levels and CMYK, camera RGB statistics, measured pigments, flags),
/// measurements.ti3 (CGATS), ingest.json (inputs with SHA-256, homographies,
/// fiducial residuals, flag counts) and overlay.png (the photo with every
/// sampling window; flagged patches in red).
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal ingest --target chart/manifest.json --basis basis.json --photo photos/chart.tiff --white photos/white.tiff --dark photos/dark.tiff -o meas\n  skincal ingest --target chart/manifest.json --basis basis.json --photo a.tiff --photo b.tiff --white w.tiff --corners 410,120,1630,140,1610,1350,395,1330 -o meas"
)]
pub struct IngestArgs {
    /// The target's manifest.json (written by `skincal target`).
    #[arg(long, value_name = "manifest.json")]
    pub target: PathBuf,

    /// Basis file written by `skincal basis`.
    #[arg(long, value_name = "basis.json")]
    pub basis: PathBuf,

    /// A photo of the chart; repeat for several photos of the same chart (merged per patch).
    #[arg(long, value_name = "PHOTO", required = true)]
    pub photo: Vec<PathBuf>,

    #[command(flatten)]
    pub radiometry: RadiometryArgs,

    /// Manual registration: photo pixel centres of the top-left, top-right,
    /// bottom-right and bottom-left corner fiducials, X1,Y1,...,X4,Y4.
    #[arg(long, value_name = "X1,Y1,...,X4,Y4", value_parser = parse_corners)]
    pub corners: Option<[[f64; 2]; 4]>,

    /// The camera's characterisation (camera.json from `skincal camera`): the
    /// per-layer ArgyllCMS files' XYZ through it instead of camera RGB read
    /// as linear sRGB.
    #[arg(long, value_name = "camera.json")]
    pub camera: Option<PathBuf>,

    /// Side of the sampled window as a fraction of the patch side (0.1..1).
    #[arg(long, default_value_t = 0.6, value_parser = parse_window)]
    pub window: f64,

    /// How each patch's window becomes its pigments (the `melanin`,
    /// `hemoglobin`, `shading` columns the fit reads): `area-mean`
    /// decomposes the window's mean linear RGB, as light mixes; `per-pixel`
    /// is the trimmed mean of every pixel's pigments (robust to dust, but
    /// lighter than the patch looks where the camera resolves the dots:
    /// trimming drops them); `density-mean` their plain mean (darker than
    /// it looks there). The table holds all three as `*_area_mean`,
    /// `*_per_pixel` and `*_density_mean`.
    #[arg(long, value_enum, default_value_t = PigmentEstimate::AreaMean)]
    pub pigments: PigmentEstimate,

    /// Output directory.
    #[arg(short, long, value_name = "MEAS_DIR")]
    pub output: PathBuf,
}

/// Runs `skincal ingest`.
pub fn run(args: IngestArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    let manifest = Manifest::read(&args.target)?;
    let basis = load_basis(&args.basis)?;
    let colorimetry = match &args.camera {
        Some(path) => skincal::capture::characterisation::CameraFile::read(path)?.colorimetry(),
        None => skincal::color::camera_model::CameraColorimetry::ApproximateSrgb,
    };
    // The references are read (and the white smoothed) once, with the first photo.
    let (first, radiometry, mut provenance) = args.radiometry.load(&args.photo[0], ui)?;
    provenance.remove("image");
    let mut photos = vec![ChartPhoto {
        path: args.photo[0].clone(),
        image: first,
    }];
    for path in &args.photo[1..] {
        ui.step(&format!("reading {}", path.display()));
        let image = load_rgb(path, "photo")?;
        let bits = photos[0].image.file_bits();
        if image.file_bits() != bits {
            return Err(Failure::user(anyhow::anyhow!(
                "{} is {}-bit but the first photo is {bits}-bit: all photos of one ingest must come from the same camera settings",
                path.display(),
                image.file_bits()
            )));
        }
        photos.push(ChartPhoto {
            path: path.clone(),
            image,
        });
    }
    let inputs = IngestInputs {
        manifest: &manifest,
        manifest_path: &args.target,
        basis: &basis,
        basis_path: &args.basis,
        radiometry: &radiometry,
        radiometry_record: radiometry_record(provenance),
        white_path: args.radiometry.white.as_deref(),
        dark_path: args.radiometry.dark.as_deref(),
        colorimetry: &colorimetry,
        camera_path: args.camera.as_deref(),
        corners: args.corners,
        options: ReadOptions {
            window: args.window,
            pigments: args.pigments,
            ..Default::default()
        },
    };
    let ingested = ingest(&inputs, &photos, &|s| ui.step(s))?;
    let (flagged, total) = (ingested.flagged(), ingested.merged.len());
    let record = ingested.record.clone();
    write_all_atomic(&ingested.files_in(&args.output))?;
    ui.clear();
    for w in &record.warnings {
        ui.warn(w);
    }
    ui.say(&format!(
        "read {total} patches from {} photo(s): {flagged} flagged ({})",
        args.photo.len(),
        record
            .flag_counts
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    ui.say(&format!(
        "wrote {0}/measurements.{{parquet,csv,ti3}}, measurements-{{melanin,hemoglobin}}.ti3 (for ArgyllCMS), ingest.json and overlay.png in {1:.1} s",
        args.output.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// The radiometry provenance of [`RadiometryArgs::load`] as the record's fields.
fn radiometry_record(mut p: std::collections::BTreeMap<String, String>) -> RadiometryRecord {
    RadiometryRecord {
        transfer: p.remove("transfer").unwrap_or_default(),
        white: p.remove("white"),
        white_level: p.remove("white_level"),
        white_smooth_px: p.remove("white_smooth_px"),
        dark: p.remove("dark"),
    }
}

fn parse_corners(s: &str) -> Result<[[f64; 2]; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not eight numbers X1,Y1,...,X4,Y4"))?;
    if v.len() != 8 || v.iter().any(|x| !x.is_finite()) {
        return Err(format!(
            "'{s}': give eight numbers, the pixel centres of the top-left, top-right, bottom-right and bottom-left fiducials"
        ));
    }
    Ok(std::array::from_fn(|i| [v[2 * i], v[2 * i + 1]]))
}

fn parse_window(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(w) if (0.1..=1.0).contains(&w) => Ok(w),
        _ => Err(format!("'{s}' must be a fraction from 0.1 to 1")),
    }
}
