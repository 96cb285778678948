//! `skincal demo`: the main job on the embedded default, with no input files.
//!
//! At this stage: a synthetic skin photo with known pigment maps, basis
//! estimation and separation on it, and a comparison with the truth.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;
use skincal::capture::image_file::encode_rgb16_tiff;
use skincal::capture::{Radiometry, Region, Samples, WhiteReference};
use skincal::color::Transfer;
use skincal::io::write_all_atomic;
use skincal::pigment::{BasisFile, EstimationOptions};
use skincal::sim::{SkinOptions, synthesize_skin};
use skincal::stats::pearson;

use super::Failure;
use super::basis::{estimate, print_basis};
use super::progress::Ui;
use super::separate::{separate, separation_outputs};

/// Run the whole pipeline on a built-in synthetic skin photo (no input files needed).
///
/// Synthesises a 640x480 16-bit skin photo with known melanin, hemoglobin and
/// shading (seeded), estimates the pigment basis from it, separates it, and
/// compares the results with the truth.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  skincal demo -o demo-out")]
pub struct DemoArgs {
    /// Output directory.
    #[arg(short, long, value_name = "DIR", default_value = "skincal-demo")]
    pub output: PathBuf,

    /// Seed of the synthetic skin.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
}

/// Runs `skincal demo`.
pub fn run(args: DemoArgs, ui: &Ui) -> Result<(), Failure> {
    let dir = &args.output;
    ui.step("synthesising a skin photo");
    let options = SkinOptions {
        seed: args.seed,
        ..SkinOptions::demo()
    };
    let skin = synthesize_skin(&options);
    let image = &skin.image;
    let mut radiometry = Radiometry::new(Transfer::Linear);
    radiometry.white = WhiteReference::Level([options.exposure; 3]);
    let region = Region::new(image.width, image.height, None, None)?;

    let (basis, report) = estimate(
        image,
        &radiometry,
        &region,
        &EstimationOptions::default(),
        ui,
    )?;
    let maps = separate(image, &radiometry, &basis, ui)?;

    ui.step("writing outputs");
    let white = format!("{}", options.exposure);
    let provenance = BTreeMap::from([
        (
            "image".to_string(),
            dir.join("skin.tiff").display().to_string(),
        ),
        ("transfer".to_string(), "linear".to_string()),
        ("white_level".to_string(), white.clone()),
        ("synthetic_seed".to_string(), args.seed.to_string()),
    ]);
    let (mut files, _) = separation_outputs(&dir.join("maps"), &maps, &basis, provenance.clone())?;
    let Samples::U16 { data, .. } = &image.samples else {
        return Err(Failure::internal(anyhow::anyhow!(
            "the synthetic photo is not 16-bit"
        )));
    };
    files.push((
        dir.join("skin.tiff"),
        encode_rgb16_tiff(image.width, image.height, data)?,
    ));
    files.push((
        dir.join("basis.json"),
        BasisFile::new(basis, Some(report.clone()), provenance)
            .to_json()
            .into_bytes(),
    ));
    let truth = BasisFile::new(
        options.basis,
        None,
        BTreeMap::from([("note".into(), "true basis of the synthetic photo".into())]),
    );
    files.push((dir.join("truth-basis.json"), truth.to_json().into_bytes()));
    write_all_atomic(&files)?;
    ui.clear();

    ui.say(&format!(
        "synthetic skin photo: {}x{} pixels, 12-bit sensor noise, seed {}",
        image.width, image.height, args.seed
    ));
    print_basis(ui, &basis, &report);
    let off = |a: [f64; 3], b: [f64; 3]| {
        let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        dot.clamp(-1.0, 1.0).acos().to_degrees()
    };
    ui.say(&format!(
        "vs truth    melanin vector off by {:.2}°, hemoglobin by {:.2}°",
        off(basis.melanin, options.basis.melanin),
        off(basis.hemoglobin, options.basis.hemoglobin)
    ));
    let r = |a: &[f32], b: &[f32]| pearson(a, b).unwrap_or(f64::NAN);
    ui.say(&format!(
        "            map correlation with the truth: melanin r = {:.4}, hemoglobin r = {:.4}, shading r = {:.4}",
        r(&maps.melanin, &skin.melanin),
        r(&maps.hemoglobin, &skin.hemoglobin),
        r(&maps.shading, &skin.shading)
    ));
    ui.say(&format!(
        "wrote {0}/skin.tiff, {0}/basis.json, {0}/truth-basis.json and {0}/maps/",
        dir.display()
    ));
    ui.say(&format!(
        "the same by hand: skincal basis {0}/skin.tiff --white-level {white} -o basis.json && skincal separate {0}/skin.tiff --basis basis.json --white-level {white} -o maps",
        dir.display()
    ));
    Ok(())
}
