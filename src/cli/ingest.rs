//! `skincal ingest`: read photos of a printed chart into a measurement table.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use skincal::capture::homography::PlaneHomography;
use skincal::capture::overlay::render_overlay;
use skincal::capture::patches::{PatchReading, ReadOptions, merge_readings, read_patches};
use skincal::capture::radiometry::densities;
use skincal::capture::registration::{Registration, luminance, register};
use skincal::capture::{Radiometry, load_rgb};
use skincal::io::write_all_atomic;
use skincal::pigment::DensitySource;
use skincal::table::{measurements_frame, to_csv, to_parquet, write_ti3};
use skincal::target::{Manifest, TargetError};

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

    /// Side of the sampled window as a fraction of the patch side (0.1..1).
    #[arg(long, default_value_t = 0.6, value_parser = parse_window)]
    pub window: f64,

    /// Output directory.
    #[arg(short, long, value_name = "MEAS_DIR")]
    pub output: PathBuf,
}

/// Runs `skincal ingest`.
pub fn run(args: IngestArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    let manifest = Manifest::read(&args.target)?;
    let basis = load_basis(&args.basis)?;
    let options = ReadOptions {
        window: args.window,
        ..Default::default()
    };
    let mut per_photo: Vec<Vec<PatchReading>> = Vec::new();
    let mut photos_json = Vec::new();
    let mut overlay = None;
    // The references are read (and the white smoothed) once, with the first photo.
    let mut shared: Option<(u8, Radiometry)> = None;
    let mut radiometry_json = BTreeMap::new();
    for photo in &args.photo {
        let (image, radiometry) = match &shared {
            None => {
                let (image, radiometry, provenance) = args.radiometry.load(photo, ui)?;
                radiometry_json = provenance;
                radiometry_json.remove("image");
                shared = Some((image.file_bits(), radiometry.clone()));
                (image, radiometry)
            }
            Some((bits, radiometry)) => {
                ui.step(&format!("reading {}", photo.display()));
                let image = load_rgb(photo, "photo")?;
                if image.file_bits() != *bits {
                    return Err(Failure::user(anyhow::anyhow!(
                        "{} is {}-bit but the first photo is {bits}-bit: all photos of one ingest must come from the same camera settings",
                        photo.display(),
                        image.file_bits()
                    )));
                }
                (image, radiometry.clone())
            }
        };
        ui.step(&format!("flat-fielding {}", photo.display()));
        let dens = densities(&image, &radiometry)?;
        ui.step(&format!("finding the chart in {}", photo.display()));
        let registration = match args.corners {
            Some(c) => manual_registration(&manifest, c)?,
            None => register(
                &luminance(&dens),
                image.width,
                image.height,
                &manifest.fiducials,
            )
            .map_err(|e| Failure::user(anyhow::anyhow!("{}: {e}", photo.display())))?,
        };
        ui.step(&format!("reading {} patches", manifest.patches.len()));
        let readings = read_patches(
            &dens,
            image.width,
            image.height,
            &registration.homography,
            &manifest.patches,
            &basis,
            &options,
        );
        photos_json.push(serde_json::json!({
            "path": photo.display().to_string(),
            "sha256": sha256_file(photo)?,
            "width": image.width,
            "height": image.height,
            "homography": registration.homography,
            "fiducial_centres_px": registration.fiducial_centres_px,
            "fiducial_residuals_px": registration.residuals_px,
        }));
        if overlay.is_none() {
            let (w, h) = (image.width, image.height);
            let png = render_overlay(
                w,
                h,
                |x, y| dens.density(y * w + x).map(|d| (-d).exp()),
                &registration.fiducial_centres_px,
                &readings,
            )?;
            overlay = Some(png);
        }
        per_photo.push(readings);
    }
    let merged = merge_readings(&per_photo);
    let mut warnings: Vec<String> = Vec::new();
    let flagged = merged.iter().filter(|m| m.reading.flags.any()).count();
    if flagged * 10 > merged.len() {
        warnings.push(format!(
            "{flagged} of {} patches are flagged: look at overlay.png",
            merged.len()
        ));
    }
    for p in &photos_json {
        let worst = p["fiducial_residuals_px"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|v| v.as_f64())
            .fold(0.0, f64::max);
        if worst > 1.0 {
            warnings.push(format!(
                "{}: a fiducial residual of {worst:.2} px: check the registration in overlay.png",
                p["path"].as_str().unwrap_or("?")
            ));
        }
    }
    let mut df = measurements_frame(&manifest.patches, &merged).map_err(Failure::internal)?;
    let created = skincal::io::utc_timestamp();
    let producer = format!("skincal {}", env!("CARGO_PKG_VERSION"));
    let count = |f: &dyn Fn(&skincal::capture::patches::PatchFlags) -> bool| {
        merged.iter().filter(|m| f(&m.reading.flags)).count()
    };
    let flags = BTreeMap::from([
        ("nonuniform", count(&|f| f.nonuniform)),
        ("clipped", count(&|f| f.clipped)),
        ("dark", count(&|f| f.dark)),
        ("outlier", count(&|f| f.outlier)),
        ("missing", count(&|f| f.missing)),
    ]);
    let mut inputs = BTreeMap::new();
    for (role, path) in [
        ("target", Some(&args.target)),
        ("basis", Some(&args.basis)),
        ("white", args.radiometry.white.as_ref()),
        ("dark", args.radiometry.dark.as_ref()),
    ] {
        if let Some(p) = path {
            inputs.insert(
                role,
                serde_json::json!({"path": p.display().to_string(), "sha256": sha256_file(p)?}),
            );
        }
    }
    let ingest = serde_json::json!({
        "format": "skincal.ingest",
        "schema_version": "1.0.0",
        "created": created,
        "producer": producer,
        "inputs": inputs,
        "radiometry": radiometry_json,
        "photos": photos_json,
        "read_options": options,
        "patches": merged.len(),
        "flag_counts": flags,
        "warnings": warnings,
        "basis": basis,
    });
    let out = &args.output;
    let files = vec![
        (
            out.join("measurements.parquet"),
            to_parquet(&mut df).map_err(Failure::internal)?,
        ),
        (
            out.join("measurements.csv"),
            to_csv(&mut df).map_err(Failure::internal)?,
        ),
        (
            out.join("measurements.ti3"),
            write_ti3(&manifest.patches, &merged, &producer, &created).into_bytes(),
        ),
        (
            out.join("ingest.json"),
            (serde_json::to_string_pretty(&ingest).map_err(Failure::internal)? + "\n").into_bytes(),
        ),
        (out.join("overlay.png"), overlay.unwrap_or_default()),
    ];
    write_all_atomic(&files)?;
    ui.clear();
    for w in &warnings {
        ui.warn(w);
    }
    ui.say(&format!(
        "read {} patches from {} photo(s): {flagged} flagged ({})",
        merged.len(),
        args.photo.len(),
        flags
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    ui.say(&format!(
        "wrote {0}/measurements.{{parquet,csv,ti3}}, ingest.json and overlay.png in {1:.1} s",
        out.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// A registration from the four corner fiducial centres given by hand.
fn manual_registration(
    manifest: &Manifest,
    corners: [[f64; 2]; 4],
) -> Result<Registration, Failure> {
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
                    Failure::user(TargetError::Spec(format!(
                        "the manifest has no {name} fiducial"
                    )))
                })
        })
        .collect::<Result<_, _>>()?;
    let homography = PlaneHomography::fit(&plane, &corners).ok_or_else(|| {
        Failure::user(anyhow::anyhow!(
            "--corners: the four points are degenerate (repeated or collinear)"
        ))
    })?;
    let residuals = homography.residuals(&plane, &corners);
    Ok(Registration {
        homography,
        fiducial_centres_px: corners.to_vec(),
        residuals_px: residuals,
    })
}

fn sha256_file(path: &Path) -> Result<String, Failure> {
    Ok(skincal::io::sha256_file(path)?)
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
