//! `skincal compare`: a photo of a printed job against the skin photo it
//! was rendered from — the closed loop for real prints.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use skincal::capture::characterisation::CameraFile;
use skincal::chart::Manifest;
use skincal::closed_loop::comparison::{AGAINST_ORIGINAL, AGAINST_SECOND_PHOTO};
use skincal::closed_loop::{
    AppearanceSettings, ComparisonFile, Gamut, OriginalFiles, compare_job, job_placement,
    load_original, print_as_original, record_original, side_by_side_images,
};
use skincal::color::camera_model::CameraColorimetry;
use skincal::io::{InputFile, write_all_atomic};

use super::Failure;
use super::args::RadiometryArgs;
use super::progress::Ui;
use super::separate::separation_outputs;

/// Compare a photo of a printed job with the skin photo it was rendered from.
///
/// Finds the job's registration marks in the photo (the code that finds a
/// chart, any rotation, perspective), maps the photographed image into the
/// original's pixel grid, separates it with the job's basis and compares:
/// the pigment maps (RMSE as % of the original's p1-p99 range, mean offset,
/// correlation) and the appearance (S-CIELAB CIEDE2000 for --viewing-distance-cm
/// against the original without its shading, the rim within the filter's
/// support left out). The original photo, its white reference and dark frame
/// come from the job's manifest (checked by SHA-256); --original* override.
/// With --reference-photo the photo is compared with another photo of the
/// same print instead: what the metric reports for a perfect print, its floor.
/// Colour comes through the camera's characterisation with --camera (see
/// `skincal camera`); without it camera RGB relative to white is read as
/// linear sRGB, and the figures are labelled approximate.
///
/// A job rendered with a calibration carries the colours the calibration's
/// chart printed, as measured; against the original, compare also reports
/// the gamut floor: each skin pixel replaced by the nearest of those colours
/// and judged by the same metric, what a perfect calibration of that chart's
/// design would reach. A floor well above 1 says the skin lies beyond the
/// chart: design the next chart from it (`skincal target --levels-from`).
///
/// Writes comparison.json (inputs with SHA-256, the marks' residuals, the
/// figures), original.png, print.png (the print in the original's geometry),
/// print-delta-e00.png and .svg (viridis, the .svg with a colour bar), with
/// the gamut floor gamut-floor-delta-e00.png and .svg (its map on the same
/// scale), and, with --write-maps, maps/ (the print's separated maps in the
/// original's geometry).
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal compare --job print/manifest.json --photo print-photo.tiff --white white.tiff --dark dark.tiff -o cmp\n  skincal compare --job print/manifest.json --photo p.tiff --white w.tiff --original face.tiff --original-white face-white.tiff --viewing-distance-cm 30 -o cmp\n  skincal compare --job print/manifest.json --photo second.tiff --white w.tiff --reference-photo first.tiff -o floor"
)]
pub struct CompareArgs {
    /// The print job's manifest.json (written by `skincal render`).
    #[arg(long, value_name = "PRINT_DIR/manifest.json")]
    pub job: PathBuf,
    /// Photo of the printed job, its registration marks in the frame.
    #[arg(long, value_name = "FILE")]
    pub photo: PathBuf,
    #[command(flatten)]
    pub radiometry: RadiometryArgs,
    /// The original skin photo instead of the one the job records.
    #[arg(long, value_name = "FILE")]
    pub original: Option<PathBuf>,
    /// The original's white reference instead of the recorded one.
    #[arg(long, value_name = "FILE")]
    pub original_white: Option<PathBuf>,
    /// The original's dark frame instead of the recorded one.
    #[arg(long, value_name = "FILE")]
    pub original_dark: Option<PathBuf>,
    /// Compare with this photo of the same print instead of the original
    /// (both through the job's marks): the metric's floor for this camera.
    #[arg(long, value_name = "FILE", conflicts_with = "original")]
    pub reference_photo: Option<PathBuf>,
    /// The white reference of --reference-photo [default: --white].
    #[arg(long, value_name = "FILE", requires = "reference_photo")]
    pub reference_white: Option<PathBuf>,
    /// The dark frame of --reference-photo [default: --dark].
    #[arg(long, value_name = "FILE", requires = "reference_photo")]
    pub reference_dark: Option<PathBuf>,
    /// The camera's characterisation (camera.json from `skincal camera`):
    /// colour through it instead of camera RGB read as linear sRGB.
    #[arg(long, value_name = "camera.json")]
    pub camera: Option<PathBuf>,
    /// Viewing distance the S-CIELAB filter is made for, cm.
    #[arg(long, value_name = "CM", default_value_t = skincal::closed_loop::VIEWING_DISTANCE_MM / 10.0, value_parser = parse_distance)]
    pub viewing_distance_cm: f64,
    /// Also write the print's separated maps, in the original's pixel grid (maps/: TIFF and PNG).
    #[arg(long)]
    pub write_maps: bool,
    /// Output directory.
    #[arg(short, long, value_name = "CMP_DIR")]
    pub output: PathBuf,
}

fn parse_distance(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(d) if d.is_finite() && (5.0..=1000.0).contains(&d) => Ok(d),
        _ => Err(format!("'{s}' must be a distance in cm, 5 to 1000")),
    }
}

/// Runs `skincal compare`.
pub fn run(args: CompareArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    let appearance = AppearanceSettings {
        viewing_distance_mm: args.viewing_distance_cm * 10.0,
        colorimetry: match &args.camera {
            Some(path) => CameraFile::read(path)?.colorimetry(),
            None => CameraColorimetry::ApproximateSrgb,
        },
    };
    let manifest = Manifest::read(&args.job)?;
    job_placement(&manifest)?;
    let render = manifest.render.as_ref().expect("checked by job_placement");
    let (photo, radiometry, _) = args.radiometry.load(&args.photo, ui)?;
    let (original, original_files, against) = match &args.reference_photo {
        None => {
            ui.step("separating the original skin photo");
            let overrides = OriginalFiles {
                photo: args.original.clone().unwrap_or_default(),
                white: args.original_white.clone(),
                dark: args.original_dark.clone(),
            };
            let (original, files) =
                load_original(render.original.as_ref(), &overrides, &manifest.basis)?;
            (original, files, AGAINST_ORIGINAL)
        }
        Some(reference) => {
            ui.step("finding the job in the reference photo");
            let files = OriginalFiles {
                photo: reference.clone(),
                white: args
                    .reference_white
                    .clone()
                    .or_else(|| args.radiometry.white.clone()),
                dark: args
                    .reference_dark
                    .clone()
                    .or_else(|| args.radiometry.dark.clone()),
            };
            let reference_args = RadiometryArgs {
                white: files.white.clone(),
                dark: files.dark.clone(),
                ..args.radiometry.clone()
            };
            let (image, reference_radiometry, _) = reference_args.load(reference, ui)?;
            let original =
                print_as_original(&manifest, &image, &reference_radiometry, render.source_px)?;
            (original, files, AGAINST_SECOND_PHOTO)
        }
    };
    ui.step("finding the job's marks and comparing");
    let gamut = if against == AGAINST_ORIGINAL {
        Gamut::Judge
    } else {
        Gamut::Skip
    };
    let compared = compare_job(
        &manifest,
        &original,
        &photo,
        &radiometry,
        &appearance,
        gamut,
    )?;
    let inputs = input_files(&args, &original_files, against)?;
    let photo_reading = record_original(
        &args.radiometry.original_files(&args.photo),
        &radiometry,
        args.radiometry.white_smooth,
        None,
    )?;
    let file = ComparisonFile::new(
        &compared,
        render,
        inputs,
        photo_reading,
        against,
        &appearance.colorimetry,
    );
    let mut files = vec![(
        args.output.join("comparison.json"),
        serde_json::to_vec_pretty(&file).map_err(Failure::internal)?,
    )];
    files.extend(
        side_by_side_images(&original, &compared.compared, "print")?
            .into_iter()
            .map(|(n, b)| (args.output.join(n), b)),
    );
    if args.write_maps {
        files.extend(
            separation_outputs(
                &args.output.join("maps"),
                &compared.compared.maps,
                &manifest.basis,
                BTreeMap::from([("image".to_string(), args.photo.display().to_string())]),
            )?
            .0,
        );
    }
    write_all_atomic(&files)?;
    ui.clear();
    report(ui, &file, &args.output, started);
    Ok(())
}

/// Every file read, by role.
fn input_files(
    args: &CompareArgs,
    original: &OriginalFiles,
    against: &str,
) -> Result<BTreeMap<String, InputFile>, Failure> {
    let mut inputs = BTreeMap::new();
    let role = if against == AGAINST_ORIGINAL {
        ["original", "original_white", "original_dark"]
    } else {
        ["reference_photo", "reference_white", "reference_dark"]
    };
    let roles: [(&str, Option<&Path>); 8] = [
        ("camera", args.camera.as_deref()),
        ("job", Some(&args.job)),
        ("photo", Some(&args.photo)),
        ("white", args.radiometry.white.as_deref()),
        ("dark", args.radiometry.dark.as_deref()),
        (role[0], Some(&original.photo)),
        (role[1], original.white.as_deref()),
        (role[2], original.dark.as_deref()),
    ];
    let given: Vec<(&str, &Path)> = roles
        .iter()
        .filter_map(|(role, path)| path.map(|p| (*role, p)))
        .collect();
    let paths: Vec<&Path> = given.iter().map(|(_, p)| *p).collect();
    for ((role, _), file) in given.iter().zip(InputFile::hashed_all(&paths)?) {
        inputs.insert(role.to_string(), file);
    }
    Ok(inputs)
}

/// Prints the figures.
fn report(ui: &Ui, file: &ComparisonFile, dir: &Path, started: Instant) {
    let c = &file.comparison;
    let r = &file.registration;
    ui.say(&format!(
        "registration: {} marks found, largest residual {:.2} px",
        r.residuals_px.len(),
        r.max_residual_px
    ));
    match &r.identity {
        Some(code) => ui.say(&format!("identity: the photo shows job {code}, this job")),
        None => ui.warn(skincal::closed_loop::NO_IDENTITY_WARNING),
    }
    for (name, a) in [
        ("melanin", &c.maps.melanin),
        ("hemoglobin", &c.maps.hemoglobin),
    ] {
        ui.say(&format!(
            "{name:<11} RMSE {:.1} % of the original's range, mean offset {:+.3}, r = {:.3} ({} pixels)",
            a.rmse_percent_of_range, a.mean_difference, a.correlation, c.maps.pixels
        ));
    }
    match &c.appearance {
        Some(a) => ui.say(&format!(
            "appearance  S-CIELAB CIEDE2000 at {:.0} cm: mean {:.2}, p95 {:.2}, max {:.2} over {} interior pixels ({})",
            a.viewing_distance_mm.unwrap_or(f64::NAN) / 10.0,
            a.mean,
            a.p95,
            a.max,
            a.pixels,
            file.colour
        )),
        None => ui.warn("appearance: no interior pixel of the print overlaps the original unmasked"),
    }
    match (&c.gamut_floor, file.against.as_str()) {
        (Some(f), _) => ui.say(&format!(
            "gamut floor S-CIELAB CIEDE2000 of the nearest colours the calibration's chart printed: mean {:.2}, p95 {:.2}; {:.1} % of the pixels beyond {:.1}",
            f.mean,
            f.p95,
            100.0 * f.share_beyond,
            f.beyond_delta_e00
        )),
        (None, AGAINST_ORIGINAL) => ui.say(
            "gamut floor: not computed (the job carries no measured chart colours: a conventional print, a calibration published before schema 2.6.0, or a stack its chart was not printed at)",
        ),
        (None, _) => {}
    }
    ui.say(&format!(
        "wrote {} in {:.1} s",
        dir.display(),
        started.elapsed().as_secs_f64()
    ));
}
