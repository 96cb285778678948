//! `skincal camera`: characterise the camera from a photographed colour checker.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use skincal::capture::characterisation::{CameraFile, CheckerReference};
use skincal::capture::checker::read_checker;
use skincal::closed_loop::PhotoLight;
use skincal::color::camera_model::fit_all;
use skincal::io::{InputFile, write_all_atomic};

use super::Failure;
use super::args::RadiometryArgs;
use super::progress::Ui;

/// A patch window more uneven than this (relative standard deviation) is warned about.
const UNEVEN_PATCH: f64 = 0.05;

/// Characterise the camera from a photo of a ColorChecker Classic.
///
/// Finds the checker (any rotation, moderate perspective; it must lie on a
/// lighter surface such as a grey card, or give --corners), reads its 24
/// patches in linear light relative to the white reference, and fits camera
/// RGB -> CIE XYZ (D50) two ways: a 3x3 matrix and a root-polynomial of
/// degree 2 (Finlayson et al. 2015), by least squares against the
/// reference. Each is scored by CIEDE2000 on the patches (the fit's own
/// error and the leave-one-out error, what a colour off the checker can
/// expect); the one with the lower leave-one-out mean is selected.
/// `skincal compare --camera camera.json` then computes the appearance
/// figures through it. Photograph the checker with the same camera, light
/// and exposure as the prints and the skin.
///
/// Writes camera.json (inputs with SHA-256, corners, both models with their
/// scores, each patch's reading, reference and ΔE00).
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal simulate checker-photo -o checker\n  skincal camera --photo checker/checker.tiff --white checker/white.tiff --dark checker/dark.tiff -o camera\n  skincal camera --photo cc.tiff --white w.tiff --reference /usr/share/color/argyll/ref/ColorChecker.cie -o camera\n  skincal compare --job print/manifest.json --photo p.tiff --white w.tiff --camera camera/camera.json -o cmp"
)]
pub struct CameraArgs {
    /// Photo of the colour checker.
    #[arg(long, value_name = "FILE")]
    pub photo: PathBuf,
    #[command(flatten)]
    pub radiometry: RadiometryArgs,
    /// The checker's reference: "builtin" (the ColorChecker Classic from
    /// published spectra) or a CGATS file with SAMPLE_ID A1..D6 and LAB_L
    /// LAB_A LAB_B (D50) or XYZ_X XYZ_Y XYZ_Z, as X-Rite and ArgyllCMS ship it.
    #[arg(long, value_name = "builtin|FILE.cie", default_value = "builtin")]
    pub reference: String,
    /// The checker's corners in photo pixels instead of finding them: A1's
    /// (dark skin) corner first, then clockwise: X1,Y1,X2,Y2,X3,Y3,X4,Y4.
    #[arg(long, value_name = "X1,Y1,...,X4,Y4", value_parser = parse_corners)]
    pub corners: Option<[[f64; 2]; 4]>,
    /// Output directory.
    #[arg(short, long, value_name = "CAMERA_DIR")]
    pub output: PathBuf,
}

/// Runs `skincal camera`.
pub fn run(args: CameraArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    let reference = match args.reference.as_str() {
        "builtin" => CheckerReference::builtin(),
        path => CheckerReference::read(Path::new(path))
            .map_err(|e| Failure::user(anyhow::anyhow!(e)))?,
    };
    let (photo, radiometry, _) = args.radiometry.load(&args.photo, ui)?;
    let light = PhotoLight::of(&photo, &radiometry)?;
    ui.step("finding the checker");
    let reading = read_checker(
        &light.rgb,
        light.width,
        light.height,
        args.corners,
        &reference.lab_array(),
    )?;
    ui.step("fitting the camera's colour transforms");
    let rgb: Vec<[f64; 3]> = reading.patches.iter().map(|p| p.rgb).collect();
    let (models, selected) = fit_all(&rgb, &reference.lab_d50)?;
    let file = CameraFile::new(&reading, &reference, models, selected, inputs(&args)?);
    write_all_atomic(&[(args.output.join("camera.json"), file.to_json().into_bytes())])?;
    ui.clear();
    for p in file
        .patches
        .iter()
        .filter(|p| p.relative_std > UNEVEN_PATCH)
    {
        ui.warn(&format!(
            "patch {} ({}) is uneven (relative standard deviation {:.1} %): glare, dust or a misplaced window? check the corners in camera.json",
            p.label,
            p.name,
            100.0 * p.relative_std
        ));
    }
    ui.say(&format!(
        "checker found (corners {}), colours correlate with the reference at r = {:.4}",
        file.corners_px
            .iter()
            .map(|c| format!("({:.0}, {:.0})", c[0], c[1]))
            .collect::<Vec<_>>()
            .join(" "),
        file.correlation
    ));
    ui.say(&format!(
        "{:<18} {:>22} {:>24}",
        "model", "fit ΔE00 mean / max", "leave-one-out mean / max"
    ));
    for m in &file.models {
        ui.say(&format!(
            "{:<18} {:>15.2} / {:<5.2} {:>17.2} / {:<5.2}{}",
            m.transform.kind.name(),
            m.fit_delta_e00.mean,
            m.fit_delta_e00.max,
            m.loo_delta_e00.mean,
            m.loo_delta_e00.max,
            if m.transform.kind == file.selected {
                "  selected"
            } else {
                ""
            }
        ));
    }
    let worst = file
        .patches
        .iter()
        .max_by(|a, b| a.delta_e00.total_cmp(&b.delta_e00))
        .expect("24 patches");
    ui.say(&format!(
        "worst patch {} ({}) ΔE00 {:.2}; reference: {}",
        worst.label, worst.name, worst.delta_e00, file.reference
    ));
    ui.say(&format!(
        "wrote {} in {:.1} s",
        args.output.join("camera.json").display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// The files read, by role, with SHA-256.
fn inputs(args: &CameraArgs) -> Result<BTreeMap<String, InputFile>, Failure> {
    let mut inputs = BTreeMap::new();
    let reference = (args.reference != "builtin").then(|| PathBuf::from(&args.reference));
    for (role, path) in [
        ("photo", Some(args.photo.clone())),
        ("white", args.radiometry.white.clone()),
        ("dark", args.radiometry.dark.clone()),
        ("reference", reference),
    ] {
        if let Some(p) = path {
            inputs.insert(role.to_string(), InputFile::hashed(&p)?);
        }
    }
    Ok(inputs)
}

fn parse_corners(s: &str) -> Result<[[f64; 2]; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not 8 numbers separated by commas"))?;
    match v.as_slice() {
        [a, b, c, d, e, f, g, h] if v.iter().all(|x| x.is_finite()) => {
            Ok([[*a, *b], [*c, *d], [*e, *f], [*g, *h]])
        }
        _ => Err(format!(
            "'{s}': give the four corners as X1,Y1,X2,Y2,X3,Y3,X4,Y4 in photo pixels"
        )),
    }
}
